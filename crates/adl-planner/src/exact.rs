//! Exact reference search: depth-first branch and bound over learn sets, for small n.
//!
//! For a fixed set L of learned tasks the best plan is known in closed form: every task outside
//! L independently takes the cheaper of delegating and acting with the best skill among the
//! pretrained library and L (acting and delegating do not change the library). So the optimum is
//! the minimum over the 2^n learn sets, which this search enumerates task by task (branch: learn
//! task k or not), carrying the best success probability of every later task as state.
//!
//! Pruning, all exact (it never removes every optimal plan):
//! * bound: the cost so far plus `sum over later tasks of min(c_hum, c_demo, act cost with the
//!   best probability any learn set could give)` is a lower bound; a branch that cannot beat the
//!   incumbent strictly is cut;
//! * not learning k is cut when `min(c_hum, act cost) >= c_demo` on k (learning costs no more on
//!   k and only grows the library);
//! * learning k is cut when no later task's probability improves and `c_demo >` the cost of not
//!   learning k (at least one branch always remains).

use crate::PlanError;
use crate::baselines;
use crate::evaluate::{Action, Library, best_actions_for_learn_set, evaluate};
use crate::problem::Problem;

/// The largest n the exact search accepts.
pub const EXACT_MAX_TASKS: usize = 20;

/// Result of the exact search.
#[derive(Debug, Clone)]
pub struct ExactResult {
    /// An optimal action sequence.
    pub actions: Vec<Action>,
    /// Its expected cost (computed by [`crate::evaluate()`]), in the user's cost unit.
    pub expected_cost: f64,
    /// Number of search nodes visited (grows exponentially with n in the worst case).
    pub nodes: u64,
}

struct Search<'a> {
    problem: &'a Problem,
    /// `lower[k]`: lower bound on the cost of tasks k..n.
    lower: Vec<f64>,
    best_cost: f64,
    best_learned: Vec<bool>,
    learned: Vec<bool>,
    /// Current best probability of every task, given the learn decisions so far.
    p: Vec<f64>,
    nodes: u64,
    /// False: visit all 2^n learn sets (no bound, no dominance), to show the raw growth.
    prune: bool,
}

impl Search<'_> {
    fn dfs(&mut self, k: usize, cost: f64) {
        self.nodes += 1;
        let n = self.problem.n();
        if self.prune && cost + self.lower[k] >= self.best_cost {
            return;
        }
        if k == n {
            if cost >= self.best_cost {
                return;
            }
            self.best_cost = cost;
            self.best_learned.clone_from(&self.learned);
            return;
        }
        let c = self.problem.task_costs(k);
        let skip_cost = c.hum.min(c.act(self.p[k]));
        let improves = (k + 1..n).any(|i| self.problem.transfer(k, i) > self.p[i]);
        let try_learn = !self.prune || improves || c.demo <= skip_cost;
        let try_skip = !self.prune || skip_cost < c.demo;
        // Cheaper branch first, so that a good incumbent is found early.
        let learn_first = c.demo <= skip_cost;
        for learn in [learn_first, !learn_first] {
            if learn && try_learn {
                let saved: Vec<(usize, f64)> = (k + 1..n)
                    .filter(|&i| self.problem.transfer(k, i) > self.p[i])
                    .map(|i| (i, self.p[i]))
                    .collect();
                for &(i, _) in &saved {
                    self.p[i] = self.problem.transfer(k, i);
                }
                self.learned[k] = true;
                self.dfs(k + 1, cost + c.demo);
                self.learned[k] = false;
                for (i, old) in saved {
                    self.p[i] = old;
                }
            } else if !learn && try_skip {
                self.dfs(k + 1, cost + skip_cost);
            }
        }
    }
}

/// Find an optimal plan by branch and bound over learn sets; refuses n > [`EXACT_MAX_TASKS`].
pub fn exact_search(problem: &Problem) -> Result<ExactResult, PlanError> {
    search(problem, true)
}

/// The same search without any pruning: visits all 2^n learn sets (2^(n+1) - 1 nodes), to show
/// how plain enumeration grows; refuses n > [`EXACT_MAX_TASKS`].
pub fn exhaustive_search(problem: &Problem) -> Result<ExactResult, PlanError> {
    search(problem, false)
}

fn search(problem: &Problem, prune: bool) -> Result<ExactResult, PlanError> {
    let n = problem.n();
    if n > EXACT_MAX_TASKS {
        return Err(PlanError::TooLarge {
            n,
            max: EXACT_MAX_TASKS,
        });
    }
    // Lower bound per task: the cheapest of delegate, learn, and act with the best probability
    // that any learn set could give it.
    let mut lower = vec![0.0; n + 1];
    for i in (0..n).rev() {
        let c = problem.task_costs(i);
        let p_max = (0..i)
            .map(|j| problem.transfer(j, i))
            .fold(problem.rho_pre(i), f64::max);
        lower[i] = lower[i + 1] + c.hum.min(c.demo).min(c.act(p_max));
    }
    // Incumbent: the best of the empty learn set and ALM's learn set (each completed optimally).
    let mut best_learned = vec![false; n];
    let mut best_cost =
        evaluate(problem, &best_actions_for_learn_set(problem, &best_learned))?.expected_cost;
    let alm: Vec<bool> = baselines::act_learn_myopic(problem)
        .iter()
        .map(|&a| a == Action::Learn)
        .collect();
    let alm_cost = evaluate(problem, &best_actions_for_learn_set(problem, &alm))?.expected_cost;
    if alm_cost < best_cost {
        best_cost = alm_cost;
        best_learned = alm;
    }
    let library = Library::new(problem);
    let mut search = Search {
        problem,
        lower,
        // Slightly above the incumbent so that a plan of equal cost found by the search (the
        // incumbent itself) is accepted; rounding can make the two sums differ in the last bit.
        best_cost: best_cost + 1e-9 * (1.0 + best_cost.abs()),
        best_learned: best_learned.clone(),
        learned: vec![false; n],
        p: (0..n).map(|i| library.best(i).0).collect(),
        nodes: 0,
        prune,
    };
    search.dfs(0, 0.0);
    let actions = best_actions_for_learn_set(problem, &search.best_learned);
    let expected_cost = evaluate(problem, &actions)?.expected_cost;
    Ok(ExactResult {
        actions,
        expected_cost,
        nodes: search.nodes,
    })
}

/// The exact search with a free order (n <= [`EXACT_MAX_TASKS`]): depth-first branch and bound
/// over learn sets, where a learned task's skill serves every other task (the learned tasks run
/// first, see [`crate::mip::solve_adl_ordered`]).
///
/// A task not learned takes, at the leaf, the cheaper of delegating and acting with the best
/// skill of the whole learn set, so a decision on task k can still lower the cost of a task
/// decided earlier. The bound at a node deciding task k is therefore, per task, the cheapest it
/// could still get: learned tasks pay `c_demo`; a task decided not learned pays at least
/// `min(c_hum, c_act(p))` with p the best probability from the tasks learned so far or still
/// undecided; an undecided task also has learning itself as an option. Not learning k is cut when
/// even the best probability any learn set could give k makes `min(c_hum, c_act)` at least
/// `c_demo(k)` (learning k then costs no more on k and only grows the library). The incumbent
/// starts from the empty learn set and the greedy's.
pub fn exact_search_free(problem: &Problem) -> Result<ExactResult, PlanError> {
    let n = problem.n();
    if n > EXACT_MAX_TASKS {
        return Err(PlanError::TooLarge {
            n,
            max: EXACT_MAX_TASKS,
        });
    }
    // undecided_max[k][i]: best transfer to task i from a task j >= k, j != i.
    let mut undecided_max = vec![vec![0.0f64; n]; n + 1];
    for k in (0..n).rev() {
        let (head, tail) = undecided_max.split_at_mut(k + 1);
        for (i, (best, &after)) in head[k].iter_mut().zip(&tail[0]).enumerate() {
            let t = if k == i {
                0.0
            } else {
                problem.transfer_to(k, i)
            };
            *best = after.max(t);
        }
    }
    let mut best_learned = vec![false; n];
    let (_, mut best_cost) =
        crate::evaluate::plan_for_learn_set(problem, crate::Order::Free, &best_learned)?;
    let greedy = crate::greedy::greedy(problem, crate::Order::Free)?;
    if greedy.expected_cost < best_cost {
        best_cost = greedy.expected_cost;
        best_learned = greedy.actions.iter().map(|&a| a == Action::Learn).collect();
    }
    let mut search = FreeSearch {
        problem,
        undecided_max,
        best_cost: best_cost + 1e-9 * (1.0 + best_cost.abs()),
        best_learned,
        learned: vec![false; n],
        p: (0..n).map(|i| problem.rho_pre(i)).collect(),
        nodes: 0,
    };
    search.dfs(0, 0.0);
    let (actions, run) =
        crate::evaluate::best_free_actions_for_learn_set(problem, &search.best_learned);
    let expected_cost = crate::evaluate::evaluate_in_order(problem, &run, &actions)?.expected_cost;
    Ok(ExactResult {
        actions,
        expected_cost,
        nodes: search.nodes,
    })
}

struct FreeSearch<'a> {
    problem: &'a Problem,
    undecided_max: Vec<Vec<f64>>,
    best_cost: f64,
    best_learned: Vec<bool>,
    learned: Vec<bool>,
    /// Best probability of every task from the pretrained library and the tasks learned so far.
    p: Vec<f64>,
    nodes: u64,
}

impl FreeSearch<'_> {
    /// Lower bound on the cost of every completion of the decisions on tasks `0..k`, where
    /// `demos` is what the tasks learned so far pay.
    fn bound(&self, k: usize, demos: f64) -> f64 {
        let mut total = demos;
        for i in 0..self.problem.n() {
            if i < k && self.learned[i] {
                continue;
            }
            let c = self.problem.task_costs(i);
            let p = self.p[i].max(self.undecided_max[k][i]);
            let mut cheapest = c.hum.min(c.act(p));
            if i >= k {
                cheapest = cheapest.min(c.demo);
            }
            total += cheapest;
        }
        total
    }

    fn dfs(&mut self, k: usize, demos: f64) {
        self.nodes += 1;
        let n = self.problem.n();
        if self.bound(k, demos) >= self.best_cost {
            return;
        }
        if k == n {
            // At a leaf the bound is the plan's cost.
            self.best_cost = self.bound(k, demos);
            self.best_learned.clone_from(&self.learned);
            return;
        }
        let c = self.problem.task_costs(k);
        let p_any = self.p[k].max(self.undecided_max[0][k]);
        let try_skip = c.hum.min(c.act(p_any)) < c.demo;
        // Learn first: it raises the other tasks' probabilities, finding good incumbents early.
        let saved: Vec<(usize, f64)> = (0..n)
            .filter(|&i| i != k && self.problem.transfer_to(k, i) > self.p[i])
            .map(|i| (i, self.p[i]))
            .collect();
        for &(i, _) in &saved {
            self.p[i] = self.problem.transfer_to(k, i);
        }
        self.learned[k] = true;
        self.dfs(k + 1, demos + c.demo);
        self.learned[k] = false;
        for (i, old) in saved {
            self.p[i] = old;
        }
        if try_skip {
            self.dfs(k + 1, demos);
        }
    }
}

//! The facility-location greedy: a fast plan with a proved approximation ratio, for instances
//! too large for the MIP.
//!
//! For a fixed learn set every other task takes its cheapest option, so ADL is a facility-location
//! problem: *facilities* are the tasks that may be learned (opening cost `c_demo(j)`), *clients*
//! are all tasks. Facility j serves client j itself at cost 0 (the demonstration completes it)
//! and client i at `c_act(i, T[j][i])` when its skill may serve i (free order: any i != j; given
//! order: i > j). Every client can also be served alone, without any facility, at
//! `b_i = min(c_hum(i), c_act(i, rho_pre(i)))` (delegate, or act with the pretrained library).
//!
//! Greedy (Hochbaum's for facility location, a set cover over *stars*): repeatedly choose the
//! star, a facility j with a set S of still unserved clients (or one client served alone), of
//! smallest cost per client served, `(f_j + sum_{i in S} s_{ji}) / |S|` with `f_j = c_demo(j)`
//! until j is opened and 0 after; open j and mark S served. For one facility the best S is a
//! prefix of its clients sorted by service cost, so each evaluation is linear. A star's ratio
//! can only grow as clients are served (except when its facility opens, when it is evaluated
//! afresh), so stars wait in a lazy priority queue and are re-evaluated only when on top.
//! Finally the opened facilities are the learn set and every other task takes its cheapest
//! option ([`crate::evaluate()`]), which costs no more than the stars paid.
//!
//! **Guarantee.** The greedy set-cover argument: when r clients remain unserved, the optimal
//! plan's stars cover them at total cost at most OPT, so the chosen star pays at most OPT / r
//! per client; summing, the plan costs at most `H_n OPT` with `H_n = 1 + 1/2 + ... + 1/n`
//! (about `ln n + 0.58`). Pairs with `s_{ji} >= b_i` are never in a cheapest star (serving i
//! alone is no dearer), so they are not generated; that keeps the work proportional to the
//! useful pairs.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

use crate::evaluate::{Action, plan_for_learn_set};
use crate::problem::Problem;
use crate::{Order, PlanError};

/// The greedy's plan with its certificates.
#[derive(Debug, Clone)]
pub struct GreedyResult {
    /// The actions, in task order.
    pub actions: Vec<Action>,
    /// Their expected cost, in the user's cost unit (computed by [`crate::evaluate()`] or
    /// [`crate::evaluate_in_order`]).
    pub expected_cost: f64,
    /// What the chosen stars paid (>= `expected_cost`, <= `guarantee` x the optimum).
    pub cover_cost: f64,
    /// The approximation factor proved for this instance, `H_n`.
    pub guarantee: f64,
    /// A lower bound on the optimal cost: the larger of `cover_cost / H_n` and
    /// [`per_task_lower_bound`].
    pub lower_bound: f64,
    /// Number of (facility, client) pairs generated.
    pub pairs: usize,
}

/// The harmonic number `H_n = 1 + 1/2 + ... + 1/n` (0 for n = 0).
pub fn harmonic(n: usize) -> f64 {
    (1..=n).map(|k| 1.0 / k as f64).sum()
}

/// A lower bound on any plan's cost: every task pays at least the cheapest of delegating,
/// learning it and acting with the best skill any learn set could give it.
pub fn per_task_lower_bound(problem: &Problem, order: Order) -> f64 {
    let n = problem.n();
    // Row by row (the table is stored by source task), keeping every task's best probability.
    let mut p: Vec<f64> = (0..n).map(|i| problem.rho_pre(i)).collect();
    for j in 0..n {
        let start = match order {
            Order::Given => j + 1,
            Order::Free => 0,
        };
        for (i, t) in problem.transfer_row(j).filter(|&(i, _)| i >= start) {
            if i != j && t > p[i] {
                p[i] = t;
            }
        }
    }
    p.iter()
        .enumerate()
        .map(|(i, &p)| {
            let c = problem.task_costs(i);
            c.hum.min(c.demo).min(c.act(p))
        })
        .sum()
}

/// A priority-queue entry: smaller ratio first, then clients served alone, then index.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    ratio: f64,
    facility: bool,
    index: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Entry) -> Ordering {
        self.ratio
            .total_cmp(&other.ratio)
            .then(self.facility.cmp(&other.facility))
            .then(self.index.cmp(&other.index))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Entry) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Plan `problem` with the facility-location greedy (see the module documentation).
pub fn greedy(problem: &Problem, order: Order) -> Result<GreedyResult, PlanError> {
    let n = problem.n();
    let alone: Vec<f64> = (0..n)
        .map(|i| {
            let c = problem.task_costs(i);
            c.hum.min(c.act(problem.rho_pre(i)))
        })
        .collect();
    // clients[j]: (service cost, client) for the useful pairs of facility j, cheapest first.
    let mut clients: Vec<Vec<(f64, usize)>> = vec![Vec::new(); n];
    let costs: Vec<_> = (0..n).map(|i| problem.task_costs(i)).collect();
    for (j, list) in clients.iter_mut().enumerate() {
        if alone[j] > 0.0 {
            list.push((0.0, j));
        }
        let start = match order {
            Order::Given => j + 1,
            Order::Free => 0,
        };
        for (i, t) in problem.transfer_row(j).filter(|&(i, _)| i >= start) {
            if i != j {
                let s = costs[i].act(t);
                if s < alone[i] {
                    list.push((s, i));
                }
            }
        }
    }
    let pairs = clients.iter().map(Vec::len).sum();
    for list in &mut clients {
        list.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }
    let mut opened = vec![false; n];
    let mut served = vec![false; n];
    let mut unserved = n;
    let mut cover_cost = 0.0;

    // The cheapest star of facility j: (ratio, clients in it); compacts j's list.
    let best_star = |j: usize, opened: &[bool], served: &[bool], list: &mut Vec<(f64, usize)>| {
        list.retain(|&(_, i)| !served[i]);
        let mut sum = if opened[j] {
            0.0
        } else {
            problem.task_costs(j).demo
        };
        let mut best: Option<(f64, usize)> = None;
        for (m, &(s, _)) in list.iter().enumerate() {
            if best.is_some_and(|(r, _)| s >= r) {
                break;
            }
            sum += s;
            best = Some((sum / (m + 1) as f64, m + 1));
        }
        best
    };

    let mut heap: BinaryHeap<Reverse<Entry>> = BinaryHeap::with_capacity(2 * n);
    for i in 0..n {
        heap.push(Reverse(Entry {
            ratio: alone[i],
            facility: false,
            index: i,
        }));
        if let Some((ratio, _)) = best_star(i, &opened, &served, &mut clients[i]) {
            heap.push(Reverse(Entry {
                ratio,
                facility: true,
                index: i,
            }));
        }
    }
    while unserved > 0 {
        let Some(Reverse(top)) = heap.pop() else {
            break; // unreachable: every unserved client has its entry for being served alone
        };
        let i = top.index;
        if !top.facility {
            if !served[i] {
                served[i] = true;
                unserved -= 1;
                cover_cost += alone[i];
            }
            continue;
        }
        let Some((ratio, m)) = best_star(i, &opened, &served, &mut clients[i]) else {
            continue;
        };
        let next = heap.peek().map_or(f64::INFINITY, |Reverse(e)| e.ratio);
        if ratio > next {
            // Stale key: the star got dearer; wait for its turn.
            heap.push(Reverse(Entry { ratio, ..top }));
            continue;
        }
        cover_cost += ratio * m as f64;
        opened[i] = true;
        for &(_, k) in &clients[i][..m] {
            served[k] = true;
        }
        unserved -= m;
        if let Some((ratio, _)) = best_star(i, &opened, &served, &mut clients[i]) {
            heap.push(Reverse(Entry { ratio, ..top }));
        }
    }
    let (actions, expected_cost) = plan_for_learn_set(problem, order, &opened)?;
    let guarantee = harmonic(n);
    let lower_bound = if n == 0 {
        0.0
    } else {
        (cover_cost / guarantee).max(per_task_lower_bound(problem, order))
    };
    Ok(GreedyResult {
        actions,
        expected_cost,
        cover_cost,
        guarantee,
        lower_bound,
        pairs,
    })
}

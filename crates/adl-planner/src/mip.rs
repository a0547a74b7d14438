//! The ADL mixed-integer program, linearised, solved by HiGHS through good_lp.
//!
//! HiGHS is chosen by name (`good_lp::solvers::highs::highs`). good_lp's own `solve()` reports
//! neither the objective bound nor the gap, so the model is built with good_lp, turned into the
//! underlying `highs::Model` (`HighsProblem::try_into_inner`), and options and solve are
//! driven on that model directly: `output_flag = false`, `threads` and `random_seed` fixed
//! (deterministic), `mip_rel_gap` (default 0), `mip_abs_gap = 1e-6`, optional `time_limit`;
//! afterwards HiGHS's `mip_dual_bound` and `mip_gap` info values are read. The `highs` crate is
//! not a direct dependency, so its model status is read by its variant name (`Optimal`,
//! `ReachedTimeLimit`, ...), which is stable for the pinned good_lp 1.15.3 / highs 2.4.0.

use std::time::Instant;

use good_lp::solvers::highs::highs;
use good_lp::{Expression, ProblemVariables, SolverModel, Variable, VariableDefinition, variable};

use crate::evaluate::{Action, learned_first, plan_for_learn_set};
use crate::problem::Problem;
use crate::{Order, PlanError, SolveStatus, SolverOptions, baselines};

/// Absolute optimality tolerance given to HiGHS (`mip_abs_gap`), in the user's cost unit.
pub const MIP_ABS_GAP: f64 = 1e-6;

/// Turn a good_lp HiGHS problem into HiGHS's own model, set the planner's options on it (no
/// output; `threads` and `random_seed`; `mip_rel_gap`; `mip_abs_gap` = [`MIP_ABS_GAP`]; the time
/// limit when `Some`) and any further `"option" => value` pairs, and solve it. Evaluates to
/// `(solved model, its model status by variant name, mip_dual_bound)`; each failure returns a
/// [`PlanError::Solver`] naming its step. A macro, not a function, because the `highs` crate's
/// types are not nameable here (good_lp does not re-export them). Used by [`crate::mip`] and
/// [`crate::certify`].
macro_rules! highs_solve {
    ($model:expr, threads: $threads:expr, seed: $seed:expr, rel_gap: $rel_gap:expr,
     time_limit: $time_limit:expr $(, $key:literal => $value:expr)* $(,)?) => {{
        let solver_err = |what: &str, e: &dyn std::fmt::Debug| {
            $crate::PlanError::Solver(format!("{what}: {e:?}"))
        };
        let mut inner = $model
            .try_into_inner()
            .map_err(|e| solver_err("cannot build the HiGHS model", &e))?;
        let options: [(&str, Result<(), _>); 5] = [
            ("output_flag", inner.try_set_option("output_flag", false)),
            ("threads", inner.try_set_option("threads", $threads as i32)),
            ("random_seed", inner.try_set_option("random_seed", $seed)),
            ("mip_rel_gap", inner.try_set_option("mip_rel_gap", $rel_gap)),
            ("mip_abs_gap", inner.try_set_option("mip_abs_gap", $crate::mip::MIP_ABS_GAP)),
        ];
        for (key, set) in options {
            set.map_err(|e| solver_err(&format!("cannot set HiGHS option {key}"), &e))?;
        }
        if let Some(limit) = $time_limit {
            inner
                .try_set_option("time_limit", limit)
                .map_err(|e| solver_err("cannot set HiGHS option time_limit", &e))?;
        }
        $(
            inner
                .try_set_option($key, $value)
                .map_err(|e| solver_err(concat!("cannot set HiGHS option ", $key), &e))?;
        )*
        let solved = inner
            .try_solve()
            .map_err(|e| solver_err("HiGHS failed", &e))?;
        let status = format!("{:?}", solved.status());
        let dual_bound = solved
            .double_info_value(c"mip_dual_bound")
            .map_err(|e| solver_err("cannot read mip_dual_bound", &e))?;
        (solved, status, dual_bound)
    }};
}
pub(crate) use highs_solve;

/// The outcome of the MIP.
#[derive(Debug, Clone)]
pub struct MipResult {
    /// The decoded action sequence (learn where x_i = 1, delegate where y_i = 1, else act).
    pub actions: Vec<Action>,
    /// HiGHS's status, mapped; `Optimal` only when HiGHS proved optimality within
    /// [`MIP_ABS_GAP`].
    pub status: SolveStatus,
    /// The plan's cost, in the user's cost unit: HiGHS's objective value of its optimum; for a
    /// stopped solve, the expected cost of the best of HiGHS's incumbent and the fallback plans
    /// (no learning, ALM's learn set, the Lagrangian policy's, itself never dearer than the
    /// greedy's).
    pub objective: f64,
    /// HiGHS's dual (lower) bound on the optimal cost (`mip_dual_bound`); for a stopped solve,
    /// the larger of it and the Lagrangian policy's certified bound ([`crate::lagrange()`]).
    pub bound: f64,
    /// Relative gap `(objective - bound) / max(1, |objective|)`, from HiGHS's objective and
    /// dual bound (HiGHS's own `mip_gap` info is not used, so that the fallback plan of a
    /// solve stopped without incumbent is covered too).
    pub gap: f64,
    /// Number of assignment variables a_{s,i} left after pruning.
    pub assignments: usize,
    /// The execution order (0-based task indices): the given order, or with
    /// [`Order::Free`] the learned tasks first ([`learned_first`]).
    pub order: Vec<usize>,
    /// Wall-clock time of model building and solving, in milliseconds.
    pub solve_ms: f64,
}

/// One way of acting on a task: with the pretrained library (`from: None`) or with the skill
/// learned on task `j` (`from: Some(j)`).
#[derive(Debug, Clone, Copy)]
struct SourceVar {
    from: Option<usize>,
    var: Variable,
}

/// Solve the ADL program. Tasks are 0-based below; costs in the user's cost unit.
///
/// ```text
/// minimise    sum_i [ c_demo(i) x_i + c_hum(i) y_i + sum_{s in S_i} c_act(i,s) a_{s,i} ]
/// subject to  x_i + y_i + sum_{s in S_i} a_{s,i} = 1      for every task i   (one way per task)
///             a_{j,i} <= x_j                              for every learned source j in S_i
///             x_i, y_i in {0,1},  a_{s,i} in [0,1]
/// with        c_act(i,0) = c_rob(i) + (1 - rho_pre(i)) c_fail(i)          (pretrained, s = 0)
///             c_act(i,j) = c_rob(i) + (1 - T[j][i])   c_fail(i)          (learned on j < i)
/// ```
///
/// x_i = learn i, y_i = delegate i, and the paper's z_i = 1 - x_i - y_i = sum_s a_{s,i}: task i
/// is acted on with exactly one source s, which must be the pretrained library or a learned task.
///
/// **Why this equals the paper's max.** Fix the learn set (the binary x). What remains separates
/// per task: choose y_i = 1 or one available source (s = 0, or j < i with x_j = 1). The act cost
/// `c_rob + (1 - p) c_fail` is non-increasing in p (c_fail >= 0), so the cheapest available
/// source is the one of highest probability, `p_i = max(rho_pre(i), max_j T[j][i] x_j)`, which is
/// exactly the paper's `w_i = 1 - max{rho_0, rho_j x_j, ...}` term. The per-task problem is a
/// linear program over a simplex whose vertices put the whole unit on one option, so the a
/// variables may be continuous: an optimum with integral x, y and a always exists, and at any
/// solution the plan is decoded from x and y alone, acting with the max-probability skill
/// (recomputed by [`crate::evaluate()`]), which costs no more than the solver's assignment.
/// (The paper also lists `rho_i(tau_i) x_i` in the max: a demonstration completes its own task,
/// so a learned task pays `c_demo` and no failure cost, as here.)
///
/// **Pruning (exact).** a_{j,i} is dropped when T\[j\]\[i\] <= rho_pre(i): the pretrained source
/// is always available and costs no more. Any a_{s,i} is dropped when c_act(i,s) >=
/// min(c_hum(i), c_demo(i)): delegating is always available and costs no more; learning i is
/// always available, costs no more on i and only grows the library, so it is never worse for
/// later tasks. Both replacements keep a plan feasible without raising its cost, so the optimum
/// value is unchanged.
pub fn solve_adl(problem: &Problem, options: &SolverOptions) -> Result<MipResult, PlanError> {
    solve_adl_ordered(problem, Order::Given, options)
}

/// The ADL program in the given order ([`solve_adl`]) or with a free order.
///
/// **Free order.** The planner also chooses the order in which the tasks are executed; a skill
/// learned on task j serves every task executed after j. Running the learned tasks first gives
/// every other task the whole learn set and costs nothing (a learned task pays `c_demo` wherever
/// it runs), so the program is the one above with the sources of task i being the pretrained
/// library and every learned task j != i (T\[j\]\[i\] for j > i too): an uncapacitated
/// facility-location problem (facilities = learned tasks, opening cost `c_demo`). The same
/// pruning applies; the plan runs the learned tasks first ([`learned_first`]).
pub fn solve_adl_ordered(
    problem: &Problem,
    order: Order,
    options: &SolverOptions,
) -> Result<MipResult, PlanError> {
    let start = Instant::now();
    let n = problem.n();
    let mut vars = ProblemVariables::new();
    // good_lp numbers columns in the order variables are added; `add` returns that column.
    let mut col_cost: Vec<f64> = Vec::new();
    let mut add = |vars: &mut ProblemVariables, def: VariableDefinition, cost: f64| {
        col_cost.push(cost);
        (vars.add(def), col_cost.len() - 1)
    };
    // x_i (learn) is column i, y_i (delegate) is column n + i.
    let x: Vec<Variable> = (0..n)
        .map(|i| add(&mut vars, variable().binary(), problem.task_costs(i).demo).0)
        .collect();
    let y: Vec<Variable> = (0..n)
        .map(|i| add(&mut vars, variable().binary(), problem.task_costs(i).hum).0)
        .collect();

    // The useful learned sources of every task, found row by row (the table is stored by
    // source task), each list in increasing j.
    let useful = |i: usize, p: f64| {
        let c = problem.task_costs(i);
        c.act(p) < c.hum.min(c.demo)
    };
    let mut learned_sources: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for j in 0..n {
        let start = match order {
            Order::Given => j + 1,
            Order::Free => 0,
        };
        for (i, t) in problem.transfer_row(j).filter(|&(i, _)| i >= start) {
            if i != j && t > problem.rho_pre(i) && useful(i, t) {
                learned_sources[i].push((j, t));
            }
        }
    }

    let kept: usize = learned_sources.iter().map(Vec::len).sum::<usize>()
        + (0..n).filter(|&i| useful(i, problem.rho_pre(i))).count();
    if let Some(max) = options.max_assignments
        && kept > max
    {
        return Err(PlanError::ModelTooLarge {
            assignments: kept,
            max,
        });
    }

    // S_i after pruning, and the objective.
    let mut sources: Vec<Vec<SourceVar>> = Vec::with_capacity(n);
    let mut objective = Expression::with_capacity(4 * n);
    for i in 0..n {
        let c = problem.task_costs(i);
        let mut s_i = Vec::new();
        let rho = problem.rho_pre(i);
        if useful(i, rho) {
            let (var, _) = add(&mut vars, variable().min(0.0).max(1.0), c.act(rho));
            objective.add_mul(c.act(rho), var);
            s_i.push(SourceVar { from: None, var });
        }
        for &(j, t) in &learned_sources[i] {
            let (var, _) = add(&mut vars, variable().min(0.0).max(1.0), c.act(t));
            objective.add_mul(c.act(t), var);
            s_i.push(SourceVar { from: Some(j), var });
        }
        objective.add_mul(c.demo, x[i]);
        objective.add_mul(c.hum, y[i]);
        sources.push(s_i);
    }
    let assignments = sources.iter().map(Vec::len).sum();

    let mut model = vars.minimise(objective).using(highs);
    for i in 0..n {
        // x_i + y_i + sum_s a_{s,i} = 1
        let mut one_way: Expression = x[i] + y[i];
        for s in &sources[i] {
            one_way.add_mul(1.0, s.var);
        }
        model.add_constraint(one_way.eq(1.0));
        // a_{j,i} <= x_j
        for s in &sources[i] {
            if let Some(j) = s.from {
                model.add_constraint((s.var - x[j]).leq(0.0));
            }
        }
    }

    // No MIP start is passed: with HiGHS 1.16 (highs-sys 1.16.0), after `setSolution` the
    // solution read back could be the start while the objective was the optimum's. A stopped
    // solve without an incumbent falls back to the start plan below instead.
    let (solved, highs_status, bound) = highs_solve!(
        model,
        threads: options.threads,
        seed: options.seed,
        rel_gap: options.mip_rel_gap,
        time_limit: options.time_limit_s,
    );
    let stopped = match highs_status.as_str() {
        "Optimal" => None,
        "ReachedTimeLimit" => Some(SolveStatus::TimeLimit),
        s if s.starts_with("Reached") || s.starts_with("Objective") => Some(SolveStatus::Stopped),
        other => {
            return Err(PlanError::Solver(format!(
                "HiGHS ended with model status {other}"
            )));
        }
    };
    let feasible = format!("{:?}", solved.primal_solution_status()) == "Feasible";
    let incumbent = if feasible {
        let values = solved.get_solution();
        let values = values.columns();
        // Guard against a solution that does not match the reported objective.
        let objective = solved.objective_value();
        let recomputed: f64 = values.iter().zip(&col_cost).map(|(v, c)| v * c).sum();
        if (recomputed - objective).abs() > 1e-6 * (1.0 + objective.abs()) {
            return Err(PlanError::Solver(format!(
                "HiGHS reported objective {objective} for a solution of cost {recomputed}"
            )));
        }
        let actions: Vec<Action> = (0..n)
            .map(|i| {
                if values[i] > 0.5 {
                    Action::Learn
                } else if values[n + i] > 0.5 {
                    Action::Delegate
                } else {
                    Action::Act
                }
            })
            .collect();
        Some((actions, objective))
    } else {
        None
    };
    let mut bound = bound;
    let (actions, objective) = match (incumbent, stopped) {
        (Some(incumbent), None) => incumbent,
        (incumbent, Some(_)) => {
            // Stopped: the best of HiGHS's incumbent (if any), "learn nothing", ALM's learn set
            // and the Lagrangian policy's (local search from the greedy's and more), each
            // completed with the best act/delegate choice for the order and compared by
            // expected cost. On large instances these often beat the incumbent HiGHS has when
            // the time runs out (1,000 random tasks: HiGHS 55,666 after 60 s, the Lagrangian
            // policy 55,303 in under a second), and the Lagrangian bound can be the larger.
            let learned_of = |actions: &[Action]| -> Vec<bool> {
                actions.iter().map(|&a| a == Action::Learn).collect()
            };
            let mut candidates = vec![
                vec![false; n],
                learned_of(&baselines::act_learn_myopic(problem)),
            ];
            let lagrangian = crate::lagrange::lagrange(problem, order)?;
            bound = bound.max(lagrangian.lower_bound);
            candidates.push(learned_of(&lagrangian.actions));
            if let Some((actions, _)) = &incumbent {
                candidates.insert(0, learned_of(actions));
            }
            let mut best = (Vec::new(), f64::INFINITY);
            for learned in candidates {
                let (actions, cost) = plan_for_learn_set(problem, order, &learned)?;
                if cost < best.1 {
                    best = (actions, cost);
                }
            }
            best
        }
        (None, None) => {
            return Err(PlanError::Solver(format!(
                "HiGHS reported {highs_status} without a feasible plan"
            )));
        }
    };
    // HiGHS's definition of the relative gap, recomputed so that it also covers the fallback.
    let gap = ((objective - bound) / objective.abs().max(1.0)).max(0.0);
    let status = match stopped {
        Some(s) => s,
        None if objective - bound <= MIP_ABS_GAP + 1e-9 * objective.abs() => SolveStatus::Optimal,
        None => SolveStatus::GapLimit,
    };
    let run = match order {
        Order::Given => (0..n).collect(),
        Order::Free => learned_first(
            &actions
                .iter()
                .map(|&a| a == Action::Learn)
                .collect::<Vec<_>>(),
        ),
    };
    Ok(MipResult {
        actions,
        status,
        objective,
        bound,
        gap,
        assignments,
        order: run,
        solve_ms: start.elapsed().as_secs_f64() * 1e3,
    })
}

//! Certified plans for large instances: the Lagrangian policy's plan and bound
//! ([`crate::lagrange()`]), reduced-cost fixing at its best multipliers ([`crate::fixing`]),
//! and HiGHS on what is left, told to look only for plans cheaper than the Lagrangian one.
//!
//! **The reduced MIP.** On the facility-location network of the order, with the fixings:
//!
//! ```text
//! minimise    sum_j f_j x_j + sum_i b_i z_i + sum_(j,i) s_ji a_ji
//! subject to  x_i + z_i + sum_j a_ji = 1     for every task i
//!             a_ji <= x_j                     for every arc left
//!             x_j in {0, 1} (fixed ones fixed), z_i, a_ji in [0, 1]
//! ```
//!
//! (the variables fixed to 0 are left out). For fixed x the rest is a linear program whose
//! vertices are integral, so only x is binary. HiGHS gets the Lagrangian plan's cost as its
//! `objective_bound`: it prunes every node that cannot beat it, and "infeasible" means that no
//! plan is cheaper (within HiGHS's tolerances, as for the `adl` policy).
//!
//! **The bound.** Let U be the Lagrangian plan's cost and D HiGHS's dual bound on the reduced
//! MIP's plans cheaper than U (U itself when HiGHS proves there is none). An optimal plan
//! costing less than U survives every fixing ([`crate::fixing`]) and is such a plan, so the
//! optimum is at least `min(U, D)`; the certified bound is the larger of that and the
//! Lagrangian policy's own. The plan is the cheaper of the Lagrangian one and HiGHS's
//! incumbent (evaluated exactly), so never dearer than [`crate::lagrange()`]'s.
//!
//! **Limits.** HiGHS stops at [`CertifyOptions::max_nodes`] branch-and-bound nodes (the same
//! answer on every machine) or at the time left of [`SolverOptions::time_limit_s`] after the
//! Lagrangian step, whichever comes first (only the second depends on the machine); one
//! thread and a fixed seed by default. It is skipped when the Lagrangian bound already proves
//! the plan optimal, and when the reduced MIP would have more variables than
//! [`SolverOptions::max_assignments`].

use std::time::Instant;

use good_lp::solvers::highs::highs;
use good_lp::{Expression, ProblemVariables, SolverModel, Variable, variable};

use crate::evaluate::{Action, plan_for_learn_set};
use crate::fixing::{Fixing, FixingCounts, Learn};
use crate::lagrange::lagrange_parts;
use crate::mip::{MIP_ABS_GAP, highs_solve};
use crate::network::Network;
use crate::problem::Problem;
use crate::{Order, PlanError, SolveStatus, SolverOptions};

/// The settings of [`certify()`] (default: [`SolverOptions::default()`], no node limit).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CertifyOptions {
    /// HiGHS's time limit (the time left of it after the Lagrangian step), threads, seed and
    /// the largest reduced MIP to build (`max_assignments`, counting every variable).
    pub solver: SolverOptions,
    /// Branch-and-bound nodes HiGHS may explore (`mip_max_nodes`; `None`: no limit).
    pub max_nodes: Option<u64>,
}

/// What HiGHS did with the reduced MIP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branching {
    /// Not run: the Lagrangian bound already proved the plan optimal.
    NotNeeded,
    /// Not run: the reduced MIP has this many variables, above `max_assignments`.
    TooLarge(usize),
    /// Not run: no time left after the Lagrangian step.
    NoTime,
    /// Run, with HiGHS's status mapped (`Optimal` when it finished).
    Ran(SolveStatus),
}

/// The plan and the bounds of [`certify()`].
#[derive(Debug, Clone)]
pub struct CertifyResult {
    /// The actions, in task order.
    pub actions: Vec<Action>,
    /// Their expected cost ([`crate::evaluate()`] or [`crate::evaluate_in_order`]).
    pub expected_cost: f64,
    /// The lower bound on the optimum (see the module documentation).
    pub lower_bound: f64,
    /// `Optimal` when `expected_cost - lower_bound` is within HiGHS's absolute gap
    /// ([`MIP_ABS_GAP`], plus a relative 1e-9), else `Heuristic`.
    pub status: SolveStatus,
    /// The Lagrangian policy's cost and bound (the starting point).
    pub lagrange_cost: f64,
    /// The Lagrangian policy's certified bound.
    pub lagrange_bound: f64,
    /// What the fixing left.
    pub fixing: FixingCounts,
    /// What HiGHS did.
    pub branching: Branching,
}

/// Plan `problem` in `order` and certify the plan (see the module documentation).
pub fn certify(
    problem: &Problem,
    order: Order,
    options: &CertifyOptions,
) -> Result<CertifyResult, PlanError> {
    let start = Instant::now();
    let parts = lagrange_parts(problem, order)?;
    let lagr = &parts.result;
    let best = lagr.expected_cost;
    let fixing = &parts.fixing;
    let counts = lagr.fixing;
    let proved = |cost: f64, bound: f64| cost - bound <= MIP_ABS_GAP + 1e-9 * cost.abs();
    let mut result = CertifyResult {
        actions: lagr.actions.clone(),
        expected_cost: best,
        lower_bound: lagr.lower_bound,
        status: SolveStatus::Heuristic,
        lagrange_cost: best,
        lagrange_bound: lagr.lower_bound,
        fixing: counts,
        branching: Branching::NotNeeded,
    };
    if proved(best, lagr.lower_bound) {
        result.status = SolveStatus::Optimal;
        return Ok(result);
    }
    let variables = counts.learn_free
        + counts.learn_always
        + (problem.n() - counts.alone_fixed)
        + counts.arcs_left;
    if let Some(max) = options.solver.max_assignments
        && variables > max
    {
        result.branching = Branching::TooLarge(variables);
        return Ok(result);
    }
    let time_left = options
        .solver
        .time_limit_s
        .map(|t| t - start.elapsed().as_secs_f64());
    if time_left.is_some_and(|t| t <= 0.0) {
        result.branching = Branching::NoTime;
        return Ok(result);
    }
    let branched = branch(&parts.net, fixing, best, options, time_left)?;
    result.branching = Branching::Ran(branched.status);
    if let Some(open) = &branched.open {
        let (actions, cost) = plan_for_learn_set(problem, order, open)?;
        if cost < result.expected_cost {
            result.actions = actions;
            result.expected_cost = cost;
        }
    }
    result.lower_bound = result.lower_bound.max(branched.bound.min(best));
    if proved(result.expected_cost, result.lower_bound) {
        result.status = SolveStatus::Optimal;
    }
    Ok(result)
}

/// HiGHS's answer on the reduced MIP.
struct Branched {
    /// Its incumbent's learn set, when it found a plan cheaper than the cutoff.
    open: Option<Vec<bool>>,
    /// A lower bound on every plan of the reduced MIP cheaper than the objective bound given.
    bound: f64,
    /// HiGHS's status (`Optimal` when it finished, with or without a cheaper plan).
    status: SolveStatus,
}

/// Solve the reduced MIP of `net` and `fixing` for plans cheaper than `best` (see the module
/// documentation).
fn branch(
    net: &Network,
    fixing: &Fixing,
    best: f64,
    options: &CertifyOptions,
    time_left_s: Option<f64>,
) -> Result<Branched, PlanError> {
    let n = net.n;
    let mut vars = ProblemVariables::new();
    let mut objective = Expression::with_capacity(3 * n);
    // Rows: the terms of "task i is served once".
    let mut rows: Vec<Expression> = (0..n).map(|_| Expression::with_capacity(4)).collect();
    let mut terms = vec![0usize; n];
    let x: Vec<Option<Variable>> = (0..n)
        .map(|j| {
            let def = match fixing.learn[j] {
                Learn::Never => return None,
                Learn::Free => variable().binary(),
                Learn::Always => variable().integer().min(1.0).max(1.0),
            };
            let v = vars.add(def);
            objective.add_mul(net.open_cost[j], v);
            rows[j].add_mul(1.0, v);
            terms[j] += 1;
            Some(v)
        })
        .collect();
    for (i, row) in rows.iter_mut().enumerate() {
        if fixing.alone[i] {
            let z = vars.add(variable().min(0.0).max(1.0));
            objective.add_mul(net.alone[i], z);
            row.add_mul(1.0, z);
            terms[i] += 1;
        }
    }
    let mut links: Vec<(Variable, Variable)> = Vec::new();
    let mut k = 0;
    for (i, row) in rows.iter_mut().enumerate() {
        for (j, s) in net.customer(i) {
            if fixing.arc[k]
                && let Some(xj) = x[j]
            {
                let a = vars.add(variable().min(0.0).max(1.0));
                objective.add_mul(s, a);
                row.add_mul(1.0, a);
                terms[i] += 1;
                links.push((a, xj));
            }
            k += 1;
        }
    }
    let mut model = vars.minimise(objective).using(highs);
    for (i, row) in rows.into_iter().enumerate() {
        if terms[i] == 0 {
            return Err(PlanError::Solver(format!(
                "reduced-cost fixing left task {i} no way of being served"
            )));
        }
        model.add_constraint(row.eq(1.0));
    }
    for (a, xj) in links {
        model.add_constraint((a - xj).leq(0.0));
    }

    let (solved, highs_status, dual_bound) = highs_solve!(
        model,
        threads: options.solver.threads,
        seed: options.solver.seed,
        rel_gap: 0.0,
        time_limit: time_left_s,
        "objective_bound" => best,
        // HiGHS's own default is i32::MAX nodes
        "mip_max_nodes" => options
            .max_nodes
            .map_or(i32::MAX, |n| i32::try_from(n).unwrap_or(i32::MAX)),
    );
    let (status, bound) = match highs_status.as_str() {
        // No plan cheaper than `best`: the objective bound is a lower bound.
        "Infeasible" => (SolveStatus::Optimal, best - MIP_ABS_GAP),
        "Optimal" => (SolveStatus::Optimal, dual_bound),
        "ReachedTimeLimit" => (SolveStatus::TimeLimit, dual_bound),
        s if s.starts_with("Reached") => (SolveStatus::Stopped, dual_bound),
        other => {
            return Err(PlanError::Solver(format!(
                "HiGHS ended the reduced MIP with model status {other}"
            )));
        }
    };
    let feasible = format!("{:?}", solved.primal_solution_status()) == "Feasible";
    let open = (feasible && highs_status != "Infeasible").then(|| {
        let values = solved.get_solution();
        let values = values.columns();
        // x's columns come first, in task order, skipping the learn variables fixed to 0.
        let mut col = 0;
        (0..n)
            .map(|j| match fixing.learn[j] {
                Learn::Never => false,
                _ => {
                    col += 1;
                    values[col - 1] > 0.5
                }
            })
            .collect()
    });
    Ok(Branched {
        open,
        bound: if bound.is_nan() {
            f64::NEG_INFINITY
        } else {
            bound
        },
        status,
    })
}

//! The MIP's optimum equals the exact search's on hundreds of seeded random instances, and the
//! exact search equals brute force over all 3^n action sequences for small n.

use adl_planner::generate::{clustered, varied};
use adl_planner::{
    Action, Order, Policy, Problem, SolveStatus, SolverOptions, evaluate, exact_search, plan,
    solve_adl,
};

mod common;
use common::{all_action_sequences, close};

/// Minimum of `evaluate` over all 3^n action sequences.
fn brute_force(problem: &Problem) -> f64 {
    let n = problem.n();
    let mut best = f64::INFINITY;
    for actions in all_action_sequences(n) {
        best = best.min(evaluate(problem, &actions).unwrap().expected_cost);
    }
    best
}

#[test]
fn mip_equals_exact_on_250_random_instances() {
    let options = SolverOptions::default();
    let mut learned_somewhere = 0;
    for seed in 0..250u64 {
        let n = 1 + (seed as usize) % 10;
        let problem = varied(n, seed);
        problem.validate().unwrap();
        let exact = exact_search(&problem).unwrap();
        let mip = solve_adl(&problem, &options).unwrap();
        let mip_cost = evaluate(&problem, &mip.actions).unwrap().expected_cost;
        assert_eq!(mip.status, SolveStatus::Optimal, "seed {seed}");
        assert!(
            close(mip_cost, exact.expected_cost),
            "seed {seed} n {n}: mip {mip_cost} exact {}",
            exact.expected_cost
        );
        assert!(
            mip.bound <= mip_cost + 1e-6,
            "seed {seed}: bound above cost"
        );
        assert!(
            close(mip.objective, mip_cost) || mip_cost < mip.objective,
            "seed {seed}"
        );
        if exact.actions.contains(&Action::Learn) {
            learned_somewhere += 1;
        }
        // The optimum is no worse than any baseline.
        for policy in Policy::all(n, Order::Given) {
            let p = plan(&problem, &policy, &options).unwrap();
            assert!(
                mip_cost <= p.expected_cost + 1e-6,
                "seed {seed}: {policy} beats adl"
            );
        }
    }
    // The generator must exercise learning, not only act/delegate.
    assert!(
        learned_somewhere >= 50,
        "only {learned_somewhere} instances learn"
    );
}

#[test]
fn exact_equals_brute_force_for_small_n() {
    for seed in 1000..1150u64 {
        let n = 1 + (seed as usize) % 7;
        let problem = varied(n, seed);
        let exact = exact_search(&problem).unwrap();
        let brute = brute_force(&problem);
        let exhaustive = adl_planner::exhaustive_search(&problem).unwrap();
        assert!(
            close(exhaustive.expected_cost, brute),
            "seed {seed}: exhaustive"
        );
        assert_eq!(exhaustive.nodes, (1u64 << (n + 1)) - 1);
        assert!(
            close(exact.expected_cost, brute),
            "seed {seed}: exact {} brute {brute}",
            exact.expected_cost
        );
    }
}

#[test]
fn mip_equals_exact_on_clustered_instances() {
    for seed in 0..10u64 {
        let problem = clustered(16, seed);
        let exact = exact_search(&problem).unwrap();
        let adl = plan(&problem, &Policy::Adl, &SolverOptions::default()).unwrap();
        assert!(close(adl.expected_cost, exact.expected_cost), "seed {seed}");
    }
}

#[test]
fn stopped_solves_are_never_called_optimal() {
    let problem = clustered(300, 7);
    let options = SolverOptions {
        time_limit_s: Some(0.0),
        ..SolverOptions::default()
    };
    for (policy, greedy, lagrange) in [
        (Policy::Adl, Policy::Greedy, Policy::Lagrange),
        (
            Policy::AdlFreeOrder,
            Policy::GreedyFreeOrder,
            Policy::LagrangeFreeOrder,
        ),
    ] {
        let p = plan(&problem, &policy, &options).unwrap();
        assert_eq!(p.status, SolveStatus::TimeLimit);
        assert_eq!(p.decisions.len(), 300);
        if let Some(bound) = p.bound {
            assert!(bound <= p.expected_cost + 1e-6);
        }
        // A stopped solve keeps the best plan it knows, the greedy's and the Lagrangian
        // policy's among them, and the larger bound.
        let g = plan(&problem, &greedy, &options).unwrap();
        assert!(p.expected_cost <= g.expected_cost + 1e-6, "{policy}");
        let l = plan(&problem, &lagrange, &options).unwrap();
        assert!(p.expected_cost <= l.expected_cost + 1e-6, "{policy}");
        assert!(p.bound.unwrap() >= l.bound.unwrap(), "{policy}");
    }
    // A generous gap: HiGHS may stop early; only a closed gap may be called optimal.
    let options = SolverOptions {
        mip_rel_gap: 0.5,
        ..SolverOptions::default()
    };
    let p = plan(&problem, &Policy::Adl, &options).unwrap();
    let bound = p.bound.unwrap();
    assert!(bound <= p.expected_cost + 1e-6);
    assert!(matches!(
        p.status,
        SolveStatus::Optimal | SolveStatus::GapLimit
    ));
    if p.status == SolveStatus::Optimal {
        assert!(p.expected_cost - bound <= 1e-5, "optimal with a gap: {p:?}");
    }
}

#[test]
fn a_mip_above_the_assignment_limit_is_refused_with_a_one_line_error() {
    let problem = clustered(50, 1);
    let options = SolverOptions {
        max_assignments: Some(10),
        ..SolverOptions::default()
    };
    let err = plan(&problem, &Policy::Adl, &options).unwrap_err();
    let text = err.to_string();
    assert!(matches!(
        err,
        adl_planner::PlanError::ModelTooLarge { max: 10, .. }
    ));
    assert!(text.starts_with("the MIP would have "), "{text}");
    assert!(!text.contains('\n'));
}

#[test]
fn deterministic() {
    let problem = clustered(100, 3);
    let a = plan(&problem, &Policy::Adl, &SolverOptions::default()).unwrap();
    let b = plan(&problem, &Policy::Adl, &SolverOptions::default()).unwrap();
    assert_eq!(a.decisions, b.decisions);
}

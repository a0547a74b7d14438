//! `certify` (the Lagrangian plan, reduced-cost fixing and HiGHS on what is left) against the
//! MIP's proved optimum: its bound never exceeds the optimum, its plan never beats it and never
//! costs more than the Lagrangian policy's; without limits it proves every plan optimal; with
//! a node limit the answer is the same every time.

#[allow(dead_code)] // each test file uses its own part of the helpers
mod common;
use adl_planner::generate::random;
use adl_planner::{
    Action, Branching, CertifyOptions, Order, Problem, SolveStatus, SolverOptions, certify,
    evaluate, evaluate_in_order, lagrange, learned_first,
};
use common::{instance, proved_optimum};

/// Counts over a set of instances.
#[derive(Default, Debug)]
struct Tally {
    checked: usize,
    proved: usize,
    branched: usize,
    bound_raised: usize,
    plan_improved: usize,
    fixed_learn: usize,
    learn: usize,
}

fn check(problem: &Problem, order: Order, tag: &str, tally: &mut Tally) {
    let optimum = proved_optimum(problem, order, tag);
    let r = certify(problem, order, &CertifyOptions::default()).unwrap();
    let l = lagrange(problem, order).unwrap();
    let tol = 1e-9 * (1.0 + optimum);
    assert!(
        r.lower_bound <= optimum + tol,
        "{tag}: bound {} above the optimum {optimum}",
        r.lower_bound
    );
    assert!(r.lower_bound >= l.lower_bound, "{tag}");
    let evaluated = match order {
        Order::Given => evaluate(problem, &r.actions).unwrap(),
        Order::Free => {
            let learned: Vec<bool> = r.actions.iter().map(|&a| a == Action::Learn).collect();
            evaluate_in_order(problem, &learned_first(&learned), &r.actions).unwrap()
        }
    };
    assert_eq!(evaluated.expected_cost, r.expected_cost, "{tag}");
    assert!(r.expected_cost >= optimum - tol, "{tag}: beats the optimum");
    assert!(
        r.expected_cost <= l.expected_cost,
        "{tag}: dearer than the Lagrangian plan"
    );
    assert_eq!(
        (r.lagrange_cost, r.lagrange_bound),
        (l.expected_cost, l.lower_bound)
    );
    if r.status == SolveStatus::Optimal {
        assert!(
            (r.expected_cost - optimum).abs() <= 1e-6 + tol,
            "{tag}: proved {} but the optimum is {optimum}",
            r.expected_cost
        );
    }
    assert_eq!(r.fixing, l.fixing, "{tag}");
    tally.checked += 1;
    tally.proved += usize::from(r.status == SolveStatus::Optimal);
    tally.branched += usize::from(matches!(r.branching, Branching::Ran(_)));
    tally.bound_raised += usize::from(r.lower_bound > l.lower_bound + tol);
    tally.plan_improved += usize::from(r.expected_cost < l.expected_cost - tol);
    tally.fixed_learn += r.fixing.learn_never + r.fixing.learn_always;
    tally.learn += problem.n();
}

#[test]
fn the_certified_bound_never_exceeds_the_optimum_and_every_plan_is_proved() {
    let mut tally = Tally::default();
    for seed in 0..120u64 {
        let n = 1 + (seed as usize) % 16;
        let (problem, name) = instance(seed, n);
        for order in [Order::Given, Order::Free] {
            let tag = format!("{name} n {n} seed {seed} {order:?}");
            check(&problem, order, &tag, &mut tally);
        }
    }
    for seed in 0..40u64 {
        let n = 30 + (seed as usize * 7) % 51;
        let (problem, name) = instance(2000 + seed, n);
        for order in [Order::Given, Order::Free] {
            let tag = format!("{name} n {n} seed {} {order:?}", 2000 + seed);
            check(&problem, order, &tag, &mut tally);
        }
    }
    eprintln!("{tally:?}");
    assert_eq!(tally.checked, 320);
    // Without limits HiGHS finishes: every plan is proved optimal (and equals the MIP's).
    assert_eq!(tally.proved, tally.checked, "{tally:?}");
    // The branching is not idle: it runs where the Lagrangian bound does not close the gap,
    // and raises the bound there; fixing fixes learn variables.
    assert!(tally.branched > 0 && tally.bound_raised > 0, "{tally:?}");
    assert!(tally.fixed_learn > 0, "{tally:?}");
}

#[test]
fn with_a_node_limit_the_answer_is_the_same_every_time_and_never_dearer() {
    let problem = random(150, 7, 20);
    for order in [Order::Given, Order::Free] {
        let options = CertifyOptions {
            max_nodes: Some(3),
            ..CertifyOptions::default()
        };
        let a = certify(&problem, order, &options).unwrap();
        let b = certify(&problem, order, &options).unwrap();
        assert_eq!(a.actions, b.actions);
        assert_eq!(a.expected_cost, b.expected_cost);
        assert_eq!(a.lower_bound.to_bits(), b.lower_bound.to_bits());
        assert_eq!(a.branching, b.branching);
        assert!(
            matches!(a.branching, Branching::Ran(_)),
            "{:?}",
            a.branching
        );
        assert!(a.expected_cost <= a.lagrange_cost && a.lower_bound >= a.lagrange_bound);
        // A reduced MIP too large for the limit is not built: the Lagrangian answer stands.
        let small = CertifyOptions {
            solver: SolverOptions {
                max_assignments: Some(10),
                ..SolverOptions::default()
            },
            ..options
        };
        let c = certify(&problem, order, &small).unwrap();
        assert!(matches!(c.branching, Branching::TooLarge(v) if v > 10));
        assert_eq!(
            (c.expected_cost, c.lower_bound),
            (a.lagrange_cost, a.lagrange_bound)
        );
    }
}

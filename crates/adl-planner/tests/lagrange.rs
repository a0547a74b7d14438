//! The Lagrangian policy against the MIP's proved optimum: its certified bound never exceeds
//! the optimum, its plan never beats it and never costs more than the greedy's, in both orders
//! and on every generator, on hundreds of small and medium instances; same seed, same result.

#[allow(dead_code)] // each test file uses its own part of the helpers
mod common;
use adl_planner::generate::random;
use adl_planner::{
    Action, Order, Policy, Problem, SolveStatus, SolverOptions, evaluate, evaluate_in_order,
    greedy, lagrange, learned_first, plan, plan_all,
};
use common::{instance, proved_optimum};

/// Counts over a set of instances.
#[derive(Default, Debug)]
struct Tally {
    checked: usize,
    plan_optimal: usize,
    bound_tight: usize,
    bound_above_greedys: usize,
    better_than_greedy: usize,
}

/// Check one (instance, order) against the MIP's proved optimum.
fn check(problem: &Problem, order: Order, tag: &str, tally: &mut Tally) {
    let optimum = proved_optimum(problem, order, tag);
    let r = lagrange(problem, order).unwrap();
    let g = greedy(problem, order).unwrap();
    // The bound is certified: never above the optimum (up to the rounding of evaluate's sum of
    // the optimal plan, far below the tolerance).
    let tol = 1e-9 * (1.0 + optimum);
    assert!(
        r.lagrangian_bound <= optimum + tol,
        "{tag}: Lagrangian bound {} above the optimum {optimum}",
        r.lagrangian_bound
    );
    assert!(r.lower_bound <= optimum + tol, "{tag}: bound above optimum");
    assert!(r.lower_bound >= g.lower_bound && r.lower_bound >= r.lagrangian_bound);
    // The plan: its cost is what evaluate says, never below the optimum, never above the greedy.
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
        r.expected_cost <= g.expected_cost,
        "{tag}: dearer than the greedy"
    );
    assert_eq!(r.greedy_cost, g.expected_cost);
    tally.checked += 1;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * (1.0 + b.abs());
    tally.plan_optimal += usize::from(close(r.expected_cost, optimum));
    tally.bound_tight += usize::from(close(r.lower_bound, optimum));
    tally.bound_above_greedys += usize::from(r.lagrangian_bound > g.lower_bound + tol);
    tally.better_than_greedy += usize::from(r.expected_cost < g.expected_cost - tol);
}

#[test]
fn the_bound_never_exceeds_the_optimum_on_400_small_instances() {
    let mut tally = Tally::default();
    for seed in 0..200u64 {
        let n = 1 + (seed as usize) % 16;
        let (problem, name) = instance(seed, n);
        for order in [Order::Given, Order::Free] {
            check(
                &problem,
                order,
                &format!("{name} n {n} seed {seed} {order:?}"),
                &mut tally,
            );
        }
    }
    eprintln!("small: {tally:?}");
    assert_eq!(tally.checked, 400);
    // The checks can fail: the bound and the plan are not trivially the greedy's.
    assert!(tally.bound_above_greedys > 0 && tally.better_than_greedy > 0);
}

#[test]
fn the_bound_never_exceeds_the_optimum_on_160_medium_instances() {
    let mut tally = Tally::default();
    for seed in 0..80u64 {
        let n = 30 + (seed as usize * 7) % 31;
        let (problem, name) = instance(1000 + seed, n);
        for order in [Order::Given, Order::Free] {
            check(
                &problem,
                order,
                &format!("{name} n {n} seed {} {order:?}", 1000 + seed),
                &mut tally,
            );
        }
    }
    eprintln!("medium: {tally:?}");
    assert_eq!(tally.checked, 160);
    assert!(tally.bound_above_greedys > 0 && tally.better_than_greedy > 0);
}

#[test]
fn the_policies_plan_in_their_order_with_their_bound_and_the_same_result_every_time() {
    let problem = random(300, 4, 20);
    let options = SolverOptions::default();
    for (policy, order) in [
        (Policy::Lagrange, Order::Given),
        (Policy::LagrangeFreeOrder, Order::Free),
    ] {
        let a = plan(&problem, &policy, &options).unwrap();
        let b = plan(&problem, &policy, &options).unwrap();
        assert_eq!(a.decisions, b.decisions);
        assert_eq!(a.bound, b.bound);
        assert_eq!(a.status, SolveStatus::Heuristic);
        assert_eq!(a.order.is_some(), order == Order::Free);
        let r = lagrange(&problem, order).unwrap();
        assert_eq!(a.bound, Some(r.lower_bound));
        assert_eq!(a.expected_cost, r.expected_cost);
        let gap = (r.expected_cost - r.lower_bound) / r.expected_cost;
        assert_eq!(a.gap, Some(gap));
        // With both, the greedy reports the larger bound of its order, the Lagrangian's here.
        let greedy_policy = Policy::Greedy.in_order(order).unwrap();
        let both = plan_all(&problem, &[greedy_policy, policy], &options).unwrap();
        assert!(greedy(&problem, order).unwrap().lower_bound < r.lower_bound);
        assert_eq!(both[0].bound, Some(r.lower_bound));
        assert_eq!(both[1].bound, Some(r.lower_bound));
    }
}

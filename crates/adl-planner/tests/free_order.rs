//! Free order and the greedy: the free-order MIP equals the free-order exact search, which
//! equals brute force over every order and action sequence; a free order never costs more than
//! the given one; the greedy never beats the optimum and stays within its proved factor H_n.

use adl_planner::generate::{clustered, random, varied};
use adl_planner::{
    Action, Order, Policy, Problem, SolveStatus, SolverOptions, evaluate, evaluate_in_order,
    exact_search, exact_search_free, greedy, plan, solve_adl_ordered,
};

mod common;
use common::{all_action_sequences, close};

/// Every permutation of `0..n` (Heap's algorithm).
fn permutations(n: usize) -> Vec<Vec<usize>> {
    fn heap(k: usize, a: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if k <= 1 {
            out.push(a.clone());
            return;
        }
        for i in 0..k {
            heap(k - 1, a, out);
            let j = if k.is_multiple_of(2) { i } else { 0 };
            a.swap(j, k - 1);
        }
    }
    let mut out = Vec::new();
    heap(n, &mut (0..n).collect(), &mut out);
    out
}

/// Minimum of `evaluate_in_order` over every order and every one of the 3^n action sequences:
/// nothing assumed about which orders are best.
fn brute_force_free(problem: &Problem) -> f64 {
    let n = problem.n();
    let orders = permutations(n);
    let mut best = f64::INFINITY;
    for actions in all_action_sequences(n) {
        for order in &orders {
            let cost = evaluate_in_order(problem, order, &actions)
                .unwrap()
                .expected_cost;
            best = best.min(cost);
        }
    }
    best
}

#[test]
fn free_order_exact_search_equals_brute_force_over_all_orders() {
    for seed in 0..120u64 {
        let n = 1 + (seed as usize) % 5;
        let problem = varied(n, 7000 + seed);
        let exact = exact_search_free(&problem).unwrap();
        let brute = brute_force_free(&problem);
        assert!(
            close(exact.expected_cost, brute),
            "seed {seed} n {n}: exact {} brute {brute}",
            exact.expected_cost
        );
    }
}

#[test]
fn free_order_mip_equals_exact_search_on_300_random_instances() {
    let options = SolverOptions::default();
    let mut strictly_better = 0;
    for seed in 0..300u64 {
        let n = 1 + (seed as usize) % 12;
        let problem = if seed % 3 == 0 {
            clustered(n, seed)
        } else {
            varied(n, seed)
        };
        let exact = exact_search_free(&problem).unwrap();
        let mip = solve_adl_ordered(&problem, Order::Free, &options).unwrap();
        assert_eq!(mip.status, SolveStatus::Optimal, "seed {seed}");
        let mip_cost = evaluate_in_order(&problem, &mip.order, &mip.actions)
            .unwrap()
            .expected_cost;
        assert!(
            close(mip_cost, exact.expected_cost),
            "seed {seed} n {n}: mip {mip_cost} exact {}",
            exact.expected_cost
        );
        assert!(
            mip.bound <= mip_cost + 1e-6,
            "seed {seed}: bound above cost"
        );
        // A free order never costs more than the given one.
        let given = exact_search(&problem).unwrap();
        assert!(
            exact.expected_cost <= given.expected_cost + 1e-9,
            "seed {seed}: free {} > given {}",
            exact.expected_cost,
            given.expected_cost
        );
        if exact.expected_cost < given.expected_cost - 1e-6 {
            strictly_better += 1;
        }
    }
    // The instances must exercise the order: a free order helps on many of them.
    assert!(
        strictly_better >= 50,
        "free order helps on only {strictly_better}"
    );
}

#[test]
fn greedy_never_beats_the_optimum_and_stays_within_h_n() {
    let options = SolverOptions::default();
    let mut worst_ratio: f64 = 1.0;
    let mut not_optimal = 0;
    for seed in 0..300u64 {
        let n = 1 + (seed as usize) % 15;
        let problem = match seed % 3 {
            0 => clustered(n, seed),
            1 => random(n, seed, 5),
            _ => varied(n, seed),
        };
        for order in [Order::Given, Order::Free] {
            let g = greedy(&problem, order).unwrap();
            let opt = solve_adl_ordered(&problem, order, &options).unwrap();
            assert_eq!(opt.status, SolveStatus::Optimal);
            let opt_cost = match order {
                Order::Given => evaluate(&problem, &opt.actions).unwrap().expected_cost,
                Order::Free => {
                    evaluate_in_order(&problem, &opt.order, &opt.actions)
                        .unwrap()
                        .expected_cost
                }
            };
            let tag = format!("seed {seed} n {n} {order:?}");
            assert!(
                g.expected_cost >= opt_cost - 1e-6,
                "{tag}: greedy beats the optimum"
            );
            assert!(
                g.cover_cost >= g.expected_cost - 1e-6,
                "{tag}: cover below plan"
            );
            assert!(
                g.expected_cost <= g.guarantee * opt_cost + 1e-6,
                "{tag}: greedy {} above H_n {} x optimum {opt_cost}",
                g.expected_cost,
                g.guarantee
            );
            assert!(
                g.lower_bound <= opt_cost + 1e-6,
                "{tag}: lower bound above the optimum"
            );
            if opt_cost > 0.0 {
                worst_ratio = worst_ratio.max(g.expected_cost / opt_cost);
            }
            if g.expected_cost > opt_cost + 1e-6 {
                not_optimal += 1;
            }
        }
    }
    // The check must be able to fail: the greedy is not optimal everywhere.
    assert!(not_optimal >= 10, "greedy optimal on all but {not_optimal}");
    assert!(worst_ratio > 1.0);
}

#[test]
fn free_order_plans_list_the_learned_tasks_first() {
    let problem = clustered(12, 3);
    for policy in [
        Policy::AdlFreeOrder,
        Policy::GreedyFreeOrder,
        Policy::LagrangeFreeOrder,
        Policy::ExactFreeOrder,
    ] {
        let p = plan(&problem, &policy, &SolverOptions::default()).unwrap();
        let order = p.order.as_ref().expect("free-order plans list their order");
        assert_eq!(order.len(), problem.n());
        let learned: Vec<&str> = p
            .decisions
            .iter()
            .filter(|d| d.action == Action::Learn)
            .map(|d| d.task.as_str())
            .collect();
        let first: Vec<&str> = order[..learned.len()]
            .iter()
            .map(|&i| p.decisions[i].task.as_str())
            .collect();
        assert_eq!(first, learned, "{policy}");
        // Decisions stay in task order.
        let ids: Vec<&str> = p.decisions.iter().map(|d| d.task.as_str()).collect();
        let tasks: Vec<&str> = problem.tasks.iter().map(|t| t.id.as_str()).collect();
        assert_eq!(ids, tasks);
    }
    let given = plan(&problem, &Policy::Adl, &SolverOptions::default()).unwrap();
    assert!(given.order.is_none());
}

#[test]
fn rules_without_an_order_choice_refuse_a_free_order() {
    for (name, ok) in [
        ("adl", true),
        ("greedy", true),
        ("lagrange", true),
        ("exact", true),
        ("ad", true),
        ("delegate", true),
        ("alm", false),
        ("cba:0.5", false),
    ] {
        let p: Policy = name.parse().unwrap();
        let r = p.in_order(Order::Free);
        assert_eq!(r.is_ok(), ok, "{name}");
        if let Err(e) = r {
            assert_eq!(
                e.to_string(),
                format!(
                    "order: policy {name} follows the given order; a free order applies to adl, greedy, lagrange and exact"
                )
            );
        }
    }
}

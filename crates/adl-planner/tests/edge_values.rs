//! The planner at its edge values, each with the result the README documents ("Edge
//! values"): no task, one task, probabilities exactly 0 and 1, costs 0 and 1e12, every task
//! identical.

use adl_planner::{
    Action, Costs, Order, Plan, Policy, Problem, SolveStatus, SolverOptions, exact_search, plan_all,
};

fn all_plans(problem: &Problem) -> Vec<Plan> {
    let mut plans = Vec::new();
    for order in [Order::Given, Order::Free] {
        plans.extend(
            plan_all(
                problem,
                &Policy::all(problem.n(), order),
                &SolverOptions::default(),
            )
            .unwrap(),
        );
    }
    plans
}

fn problem(costs: Costs, rho_pre: Vec<f64>, transfer: Vec<Vec<f64>>) -> Problem {
    Problem::from_tables(costs, rho_pre, transfer, None, None).unwrap()
}

/// The plan's actions in the order of execution (task order, or a free-order plan's `order`).
fn actions(plan: &Plan) -> Vec<Action> {
    match &plan.order {
        None => plan.decisions.iter().map(|d| d.action).collect(),
        Some(order) => order.iter().map(|&i| plan.decisions[i].action).collect(),
    }
}

#[test]
fn no_task_costs_nothing_under_every_policy() {
    let empty = Problem::from_json_str(
        r#"{"costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200}, "tasks": []}"#,
    )
    .unwrap();
    for p in all_plans(&empty) {
        assert_eq!(p.expected_cost, 0.0, "{}", p.policy);
        // Not -0 (the empty sum of f64's `Sum`), which JSON writes as `-0.0`.
        assert!(p.expected_cost.is_sign_positive(), "{}", p.policy);
        let text = serde_json::to_value(p.named(&[])).unwrap();
        assert_eq!(text["expected_cost"].to_string(), "0.0", "{}", p.policy);
        assert!(p.decisions.is_empty(), "{}", p.policy);
        if p.policy.starts_with("adl") || p.policy.starts_with("exact") {
            assert_eq!(p.status, SolveStatus::Optimal, "{}", p.policy);
            assert_eq!(p.bound, Some(0.0), "{}", p.policy);
        }
        if p.policy.ends_with("free-order") {
            assert_eq!(p.order.as_deref(), Some(&[][..]), "{}", p.policy);
        }
    }
}

#[test]
fn one_task_gets_the_cheapest_of_its_three_actions() {
    // Act 10 + 0.4 * 100 = 50, delegate 60, learn 45: learning completes the task cheapest.
    for (demo, rho, want) in [
        (45.0, 0.6, Action::Learn),
        (200.0, 0.6, Action::Act),
        (200.0, 0.3, Action::Delegate),
    ] {
        let costs = Costs {
            rob: 10.0,
            hum: 60.0,
            fail: 100.0,
            demo,
        };
        let p = problem(costs, vec![rho], vec![vec![0.0]]);
        let cheapest = [costs.act(rho), costs.hum, costs.demo]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        for plan in all_plans(&p) {
            if [
                "adl",
                "adl-free-order",
                "exact",
                "exact-free-order",
                "greedy",
            ]
            .contains(&plan.policy.as_str())
            {
                assert_eq!(actions(&plan), [want], "{} with demo {demo}", plan.policy);
                assert!(
                    (plan.expected_cost - cheapest).abs() < 1e-9,
                    "{}",
                    plan.policy
                );
            }
            assert!(plan.expected_cost >= cheapest - 1e-9, "{}", plan.policy);
        }
    }
}

#[test]
fn probabilities_of_exactly_one_and_zero() {
    // A library that always works: every task acted on at c_rob.
    let p = problem(Costs::PAPER, vec![1.0; 4], vec![vec![0.0; 4]; 4]);
    for plan in all_plans(&p) {
        if plan.policy != "delegate" && !plan.policy.starts_with("cba") {
            assert_eq!(actions(&plan), [Action::Act; 4], "{}", plan.policy);
            assert_eq!(plan.expected_cost, 40.0, "{}", plan.policy);
        }
    }
    // No library, and a first skill that works everywhere: learn once, act on the rest.
    let mut transfer = vec![vec![0.0; 4]; 4];
    transfer[0] = vec![0.0, 1.0, 1.0, 1.0];
    let p = problem(Costs::PAPER, vec![0.0; 4], transfer);
    let adl = &plan_all(&p, &[Policy::Adl], &SolverOptions::default()).unwrap()[0];
    assert_eq!(
        actions(adl),
        [Action::Learn, Action::Act, Action::Act, Action::Act]
    );
    assert_eq!(adl.expected_cost, 230.0);
    // Probability 0 everywhere: acting always fails, so nothing is acted on and nothing learned.
    let p = problem(Costs::PAPER, vec![0.0; 3], vec![vec![0.0; 3]; 3]);
    let adl = &plan_all(&p, &[Policy::Adl], &SolverOptions::default()).unwrap()[0];
    assert_eq!(actions(adl), [Action::Delegate; 3]);
}

#[test]
fn costs_of_zero_and_of_a_trillion() {
    // Every cost 0: every plan costs 0.
    let zero = Costs {
        rob: 0.0,
        hum: 0.0,
        fail: 0.0,
        demo: 0.0,
    };
    let p = problem(
        zero,
        vec![0.3, 0.0, 0.9],
        vec![vec![0.0, 0.5, 0.5], vec![0.0; 3], vec![0.0; 3]],
    );
    for plan in all_plans(&p) {
        assert_eq!(plan.expected_cost, 0.0, "{}", plan.policy);
    }
    // Costs of 1e12 (with a free robot attempt): the MIP is optimal and equals the exact search
    // to 1e-9 relative.
    let big = Costs {
        rob: 0.0,
        hum: 1e12,
        fail: 1e12,
        demo: 2e12,
    };
    let mut transfer = vec![vec![0.0; 6]; 6];
    for (j, row) in transfer.iter_mut().enumerate() {
        for (i, t) in row.iter_mut().enumerate() {
            if j < i {
                *t = ((i * 7 + j * 3) % 10) as f64 / 10.0;
            }
        }
    }
    let p = problem(big, vec![0.0, 0.2, 0.5, 0.0, 0.9, 1.0], transfer);
    let exact = exact_search(&p).unwrap().expected_cost;
    let plans = plan_all(
        &p,
        &[Policy::Adl, Policy::Greedy],
        &SolverOptions::default(),
    )
    .unwrap();
    assert_eq!(plans[0].status, SolveStatus::Optimal);
    assert!(
        (plans[0].expected_cost - exact).abs() <= 1e-9 * exact,
        "{} vs {exact}",
        plans[0].expected_cost
    );
    assert!(plans[1].expected_cost >= plans[0].expected_cost * (1.0 - 1e-9));
    // A task the library always does, at a robot cost of 0: acted on for nothing.
    assert_eq!(plans[0].decisions[5].action, Action::Act);
    assert_eq!(plans[0].decisions[5].expected_cost, 0.0);
}

#[test]
fn identical_tasks_are_learned_once() {
    // Six copies of one task: a skill learned on any one works on the others with 0.9; the
    // first task executed is learned (in a free order, any of the six may come first).
    let n = 6;
    let transfer: Vec<Vec<f64>> = (0..n)
        .map(|j| (0..n).map(|i| if i == j { 0.0 } else { 0.9 }).collect())
        .collect();
    let p = problem(Costs::PAPER, vec![0.0; n], transfer);
    for plan in all_plans(&p) {
        if ["adl", "adl-free-order", "exact", "greedy"].contains(&plan.policy.as_str()) {
            let a = actions(&plan);
            assert_eq!(a[0], Action::Learn, "{}", plan.policy);
            assert_eq!(
                a.iter().filter(|x| **x == Action::Learn).count(),
                1,
                "{}",
                plan.policy
            );
            // 200 for the demonstration, 10 + 0.1 * 100 for each of the other five.
            assert!((plan.expected_cost - 300.0).abs() < 1e-9, "{}", plan.policy);
        }
    }
}

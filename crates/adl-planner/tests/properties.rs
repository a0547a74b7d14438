//! Property tests of the planner on random problems (proptest, a fixed seed so that every run
//! checks the same cases; `PROPTEST_CASES` sets how many): the MIP is never dearer than any
//! baseline and never cheaper than the exact optimum, the greedy never cheaper than the MIP,
//! the free order never dearer than the given one, a plan's reported cost is `evaluate` of its
//! decisions, and scaling every cost by k scales the optimum by k.

use adl_planner::{
    Action, CostOverrides, Costs, Order, Plan, Policy, Problem, SolverOptions, evaluate,
    evaluate_in_order, exact_search, exact_search_free, plan_all,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// `cases` cases (or `PROPTEST_CASES`), from a fixed seed, no regression files.
fn config(cases: u32) -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    Config {
        cases,
        rng_seed: RngSeed::Fixed(20_260_419),
        failure_persistence: None,
        ..Config::default()
    }
}

/// A probability: often exactly 0 or 1, else uniform.
fn probability() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 1 => Just(1.0), 4 => 0.0..=1.0f64]
}

/// A cost: often exactly 0 or 1, else up to 1,000.
fn cost() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 1 => Just(1.0), 4 => 0.0..1000.0f64]
}

fn costs() -> impl Strategy<Value = Costs> {
    (cost(), cost(), cost(), cost()).prop_map(|(rob, hum, fail, demo)| Costs {
        rob,
        hum,
        fail,
        demo,
    })
}

fn overrides() -> impl Strategy<Value = CostOverrides> {
    prop_oneof![
        3 => Just(CostOverrides::default()),
        1 => (prop::option::of(cost()), prop::option::of(cost()), prop::option::of(cost()), prop::option::of(cost()))
            .prop_map(|(rob, hum, fail, demo)| CostOverrides { rob, hum, fail, demo }),
    ]
}

/// A valid problem of 0 to `max_n` tasks; transfer entries are 0 half of the time (sparse
/// tables, as the model's are) and otherwise any probability.
fn problem(max_n: usize) -> impl Strategy<Value = Problem> {
    (0..=max_n).prop_flat_map(|n| {
        let entry = prop_oneof![1 => Just(0.0), 1 => probability()];
        (
            costs(),
            prop::collection::vec(probability(), n),
            prop::collection::vec(prop::collection::vec(entry, n), n),
            prop::collection::vec(overrides(), n),
        )
            .prop_map(|(costs, rho_pre, transfer, overrides)| {
                Problem::from_tables(costs, rho_pre, transfer, None, Some(overrides))
                    .expect("a valid problem")
            })
    })
}

/// Equal up to the solver's tolerance (relative 1e-6, absolute 1e-6).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0)
}

/// `a <= b` up to the solver's tolerance.
fn at_most(a: f64, b: f64) -> bool {
    a <= b + 1e-6 * a.abs().max(b.abs()).max(1.0)
}

fn cost_of<'a>(plans: &'a [Plan], name: &str) -> &'a Plan {
    plans
        .iter()
        .find(|p| p.policy == name)
        .unwrap_or_else(|| panic!("no plan of {name}"))
}

/// The cost `evaluate` gives a plan's decisions (in its order, for a free-order plan).
fn evaluated(problem: &Problem, plan: &Plan) -> f64 {
    let actions: Vec<Action> = plan.decisions.iter().map(|d| d.action).collect();
    match &plan.order {
        None => evaluate(problem, &actions).unwrap().expected_cost,
        Some(run) => {
            evaluate_in_order(problem, run, &actions)
                .unwrap()
                .expected_cost
        }
    }
}

/// Every cost of `problem` times `k`.
fn scaled(problem: &Problem, k: f64) -> Problem {
    let mut p = problem.clone();
    let c = &mut p.costs;
    (c.rob, c.hum, c.fail, c.demo) = (c.rob * k, c.hum * k, c.fail * k, c.demo * k);
    for t in &mut p.tasks {
        let o = &mut t.costs;
        for v in [&mut o.rob, &mut o.hum, &mut o.fail, &mut o.demo]
            .into_iter()
            .flatten()
        {
            *v *= k;
        }
    }
    p.validate().expect("a scaled problem is valid");
    p
}

proptest! {
    #![proptest_config(config(192))]

    /// Every policy in both orders on one problem: the orderings of their costs.
    #[test]
    fn the_mip_is_never_dearer_than_a_baseline_nor_the_greedy_cheaper_than_the_mip(
        problem in problem(8),
        theta in probability(),
    ) {
        let options = SolverOptions::default();
        let mut policies = Policy::all(problem.n(), Order::Free);
        policies.push(Policy::Cba { theta });
        let plans = plan_all(&problem, &policies, &options).unwrap();
        let adl = cost_of(&plans, "adl").expected_cost;
        let free = cost_of(&plans, "adl-free-order").expected_cost;
        let exact = cost_of(&plans, "exact").expected_cost;
        let exact_free = cost_of(&plans, "exact-free-order").expected_cost;
        prop_assert!(close(adl, exact), "MIP {adl}, exact optimum {exact}");
        prop_assert!(close(free, exact_free), "free-order MIP {free}, exact {exact_free}");
        prop_assert!(at_most(free, adl), "free order {free} dearer than the given one {adl}");
        for baseline in ["ad", "cba:0.5", "cba:0.2", "alm", "delegate", &format!("cba:{theta}")] {
            let b = cost_of(&plans, baseline).expected_cost;
            prop_assert!(at_most(adl, b), "MIP {adl} dearer than {baseline} {b}");
        }
        let greedy = cost_of(&plans, "greedy").expected_cost;
        let greedy_free = cost_of(&plans, "greedy-free-order").expected_cost;
        prop_assert!(at_most(adl, greedy), "greedy {greedy} cheaper than the MIP {adl}");
        prop_assert!(at_most(free, greedy_free), "free greedy {greedy_free} below {free}");
        // Bounds are lower bounds of the optimum of their order.
        for p in &plans {
            if let Some(bound) = p.bound {
                let optimum = if p.order.is_some() { exact_free } else { exact };
                prop_assert!(at_most(bound, optimum), "{}: bound {bound} above {optimum}", p.policy);
            }
        }
    }

    /// A plan's reported cost is exactly `evaluate` of its decisions, for every policy.
    #[test]
    fn a_plans_reported_cost_is_evaluate_of_its_decisions(problem in problem(8)) {
        let options = SolverOptions::default();
        let plans = plan_all(&problem, &Policy::all(problem.n(), Order::Free), &options)
            .unwrap();
        for p in &plans {
            prop_assert_eq!(p.decisions.len(), problem.n());
            prop_assert_eq!(p.expected_cost, evaluated(&problem, p), "{}", &p.policy);
            let sum: f64 = p.decisions.iter().map(|d| d.expected_cost).sum();
            prop_assert!(close(sum, p.expected_cost), "{}: decisions sum to {sum}", &p.policy);
        }
    }

    /// Scaling every cost by k scales the optimum (exact search and MIP) by k.
    #[test]
    fn scaling_every_cost_by_k_scales_the_optimum_by_k(
        problem in problem(7),
        k in prop_oneof![Just(0.0), Just(1e-3), Just(7.0), Just(1e6), 0.01..100.0f64],
    ) {
        let big = scaled(&problem, k);
        let exact = exact_search(&problem).unwrap().expected_cost;
        let exact_k = exact_search(&big).unwrap().expected_cost;
        prop_assert!(close(exact_k, k * exact), "exact: {exact_k} for k = {k}, k * {exact} expected");
        let free = exact_search_free(&problem).unwrap().expected_cost;
        let free_k = exact_search_free(&big).unwrap().expected_cost;
        prop_assert!(close(free_k, k * free), "free exact: {free_k}, k * {free} expected");
        let options = SolverOptions::default();
        let mip = plan_all(&big, &[Policy::Adl, Policy::AdlFreeOrder], &options).unwrap();
        prop_assert!(close(mip[0].expected_cost, exact_k), "MIP {} for k = {k}, exact {exact_k}", mip[0].expected_cost);
        prop_assert!(close(mip[1].expected_cost, free_k), "free MIP {} for k = {k}, exact {free_k}", mip[1].expected_cost);
    }
}

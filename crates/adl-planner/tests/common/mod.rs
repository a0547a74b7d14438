//! Helpers shared by the planner's integration tests: a tolerance, every action sequence, a
//! seeded instance of each generator and the MIP's proved optimum.

use adl_planner::generate::{KgClass, clustered, korkel_ghosh, random, varied};
use adl_planner::{
    Action, Order, Problem, SolveStatus, SolverOptions, evaluate_in_order, solve_adl_ordered,
};

/// Equal up to a relative tolerance of 1e-6.
pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * (1.0 + a.abs().max(b.abs()))
}

/// All 3^n action sequences of n tasks.
pub fn all_action_sequences(n: usize) -> impl Iterator<Item = Vec<Action>> {
    (0..3usize.pow(n as u32)).map(move |code| {
        let mut c = code;
        (0..n)
            .map(|_| {
                let a = [Action::Act, Action::Delegate, Action::Learn][c % 3];
                c /= 3;
                a
            })
            .collect()
    })
}

/// Instance `seed` of n tasks, the generator chosen by `seed % 4` (clustered, random, varied,
/// Körkel-Ghosh class A), with the generator's name.
#[allow(dead_code)] // used by some of the test files that include this module
pub fn instance(seed: u64, n: usize) -> (Problem, &'static str) {
    match seed % 4 {
        0 => (clustered(n, seed), "clustered"),
        1 => (random(n, seed, 5), "random"),
        2 => (varied(n, seed), "varied"),
        _ => (korkel_ghosh(n, seed, KgClass::A), "kg-a"),
    }
}

/// The optimum of `problem` in `order`: the MIP's plan, which must be proved optimal, evaluated
/// exactly.
#[allow(dead_code)] // used by some of the test files that include this module
pub fn proved_optimum(problem: &Problem, order: Order, tag: &str) -> f64 {
    let mip = solve_adl_ordered(problem, order, &SolverOptions::default()).unwrap();
    assert_eq!(mip.status, SolveStatus::Optimal, "{tag}");
    evaluate_in_order(problem, &mip.order, &mip.actions)
        .unwrap()
        .expected_cost
}

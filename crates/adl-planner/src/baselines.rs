//! The paper's baselines (AD, CBA(theta), ALM) and always-delegate: one-pass rules over the same
//! probability tables as the MIP. Each returns an action sequence; its cost is computed by
//! [`crate::evaluate()`].

use crate::evaluate::{Action, Library};
use crate::problem::Problem;

/// Act-Delegate: the library never grows; act when `c_rob + (1 - rho_pre) c_fail <= c_hum`,
/// else delegate.
pub fn act_delegate(problem: &Problem) -> Vec<Action> {
    (0..problem.n())
        .map(|i| {
            let c = problem.task_costs(i);
            if c.act(problem.rho_pre(i)) <= c.hum {
                Action::Act
            } else {
                Action::Delegate
            }
        })
        .collect()
}

/// Confidence-Based Autonomy: act when the current best success probability is `> theta`
/// (`theta` in [0, 1]), else learn.
pub fn confidence_based(problem: &Problem, theta: f64) -> Vec<Action> {
    myopic(problem, |_, p| p > theta)
}

/// Act-Learn Myopic: act when `c_rob + (1 - p) c_fail <= c_demo` for the current library's best
/// success probability p, else learn.
pub fn act_learn_myopic(problem: &Problem) -> Vec<Action> {
    myopic(problem, |i, p| {
        let c = problem.task_costs(i);
        c.act(p) <= c.demo
    })
}

/// Always delegate.
pub fn always_delegate(problem: &Problem) -> Vec<Action> {
    vec![Action::Delegate; problem.n()]
}

/// Act where `act(i, p)` holds for the current best probability p, else learn (and grow the
/// library).
fn myopic(problem: &Problem, act: impl Fn(usize, f64) -> bool) -> Vec<Action> {
    let mut library = Library::new(problem);
    (0..problem.n())
        .map(|i| {
            if act(i, library.best(i).0) {
                Action::Act
            } else {
                library.learn(problem, i);
                Action::Learn
            }
        })
        .collect()
}

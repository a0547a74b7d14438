//! Helpers shared by the planner's integration tests: a tolerance and every action sequence.

use adl_planner::Action;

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

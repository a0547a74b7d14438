//! Reduced-cost fixing on a facility-location [`Network`]: with Lagrange multipliers u, a
//! certified value `L <= L(u)` and a cutoff above the best plan's cost, every learn variable,
//! "served alone" variable and (skill, task) arc whose reduced cost proves that no plan costing
//! at most the cutoff can use it (or, for a learn variable, do without it) is fixed.
//!
//! **Why it is exact.** The relaxed problem of [`crate::lagrange`] separates: one block per
//! facility j (open it at the bracket `beta_j = f_j - u_j + sum_i min(0, s_ji - u_i)`, or not
//! at 0) and one per task i (serve it alone at `b_i - u_i`, or not), so `L(u)` is the sum of
//! `sum_i u_i` and each block's minimum. Forcing one variable changes one block's minimum only,
//! and by a known amount, its *reduced cost*:
//!
//! * x_j = 1 (learn j): `max(0, beta_j)`; x_j = 0: `max(0, -beta_j)`;
//! * a_ji = 1 (i served by j; j must be open): `max(0, beta_j) + max(0, s_ji - u_i)`;
//! * z_i = 1 (i served alone): `max(0, b_i - u_i)`.
//!
//! The restricted relaxation is still a relaxation of the restricted problem, so every plan
//! with the forced value costs at least `L(u) + reduced cost`. When that exceeds the cutoff the
//! opposite value is fixed: every plan costing at most the cutoff satisfies it, and so do all
//! the fixings together (each holds for each such plan). The optimal plan of the network costs
//! at most the best plan found, below the cutoff, so it survives every fixing.
//!
//! In floating point every quantity that must be a lower bound is computed rounded down
//! (`next_down` after each operation, as the bound itself), and the bracket used for
//! "x_j = 0 costs `-beta_j` more" rounded up, so the tests are conservative: a fixing can only
//! be missed by rounding, never made wrongly.

use crate::network::Network;

/// `a + b` rounded down.
fn add_down(a: f64, b: f64) -> f64 {
    (a + b).next_down()
}

/// `a - b` rounded down.
fn sub_down(a: f64, b: f64) -> f64 {
    (a - b).next_down()
}

/// `a + b` rounded up.
fn add_up(a: f64, b: f64) -> f64 {
    (a + b).next_up()
}

/// `a - b` rounded up.
fn sub_up(a: f64, b: f64) -> f64 {
    (a - b).next_up()
}

/// The cutoff for a plan of cost `best`: a relative 1e-9 above it, more than the rounding of
/// [`crate::evaluate()`]'s sum of at most 2^32 terms at the `f64` precision, so a plan of exact
/// cost `best` is never cut off.
pub(crate) fn cutoff(best: f64) -> f64 {
    best + 1e-9 * (1.0 + best.abs())
}

/// What reduced-cost fixing decided for one learn variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Learn {
    /// Not fixed.
    Free,
    /// Fixed to 0: no plan within the cutoff learns this task.
    Never,
    /// Fixed to 1: every plan within the cutoff learns this task.
    Always,
}

/// The fixings of a network (see the module documentation).
#[derive(Clone, Debug)]
pub(crate) struct Fixing {
    /// Per facility (task).
    pub learn: Vec<Learn>,
    /// Per task: may it still be served alone.
    pub alone: Vec<bool>,
    /// Per arc, in the network's by-customer order ([`Network::customer`]): may it still serve
    /// its customer (false too for the arcs of a facility fixed [`Learn::Never`]).
    pub arc: Vec<bool>,
}

/// How much reduced-cost fixing left of a network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FixingCounts {
    /// Learn variables not fixed.
    pub learn_free: usize,
    /// Learn variables fixed to 0.
    pub learn_never: usize,
    /// Learn variables fixed to 1.
    pub learn_always: usize,
    /// Tasks that may no longer be served alone.
    pub alone_fixed: usize,
    /// Arcs of the network.
    pub arcs: usize,
    /// Arcs not fixed to 0.
    pub arcs_left: usize,
}

impl Fixing {
    /// Nothing fixed.
    pub fn none(net: &Network) -> Fixing {
        Fixing {
            learn: vec![Learn::Free; net.n],
            alone: vec![true; net.n],
            arc: vec![true; net.arcs()],
        }
    }

    /// The counts of what is left.
    pub fn counts(&self) -> FixingCounts {
        let count = |l: Learn| self.learn.iter().filter(|&&x| x == l).count();
        FixingCounts {
            learn_free: count(Learn::Free),
            learn_never: count(Learn::Never),
            learn_always: count(Learn::Always),
            alone_fixed: self.alone.iter().filter(|&&a| !a).count(),
            arcs: self.arc.len(),
            arcs_left: self.arc.iter().filter(|&&a| a).count(),
        }
    }
}

/// Fix what the multipliers `u` prove, given `lower <= L(u)` (a certified value, as
/// [`crate::lagrange`]'s) and `cutoff` (see the module documentation).
pub(crate) fn fix(net: &Network, u: &[f64], lower: f64, cutoff: f64) -> Fixing {
    let n = net.n;
    let mut fixing = Fixing::none(net);
    if !lower.is_finite() {
        return fixing;
    }
    // The brackets rounded down and up.
    let mut down: Vec<f64> = (0..n).map(|j| sub_down(net.open_cost[j], u[j])).collect();
    let mut up: Vec<f64> = (0..n).map(|j| sub_up(net.open_cost[j], u[j])).collect();
    for (i, &ui) in u.iter().enumerate() {
        for (j, s) in net.customer(i) {
            if s >= ui {
                break;
            }
            down[j] = add_down(down[j], sub_down(s, ui));
            up[j] = add_up(up[j], sub_up(s, ui).min(0.0));
        }
    }
    let exceeds = |reduced: f64| add_down(lower, reduced) > cutoff;
    for j in 0..n {
        if down[j] > 0.0 && exceeds(down[j]) {
            fixing.learn[j] = Learn::Never;
        } else if up[j] < 0.0 && exceeds(-up[j]) {
            fixing.learn[j] = Learn::Always;
        }
    }
    for (i, &ui) in u.iter().enumerate() {
        if net.alone[i] > ui && exceeds(sub_down(net.alone[i], ui)) {
            fixing.alone[i] = false;
        }
    }
    let mut k = 0;
    for (i, &ui) in u.iter().enumerate() {
        for (j, s) in net.customer(i) {
            let reduced = add_down(down[j].max(0.0), sub_down(s, ui).max(0.0));
            if fixing.learn[j] == Learn::Never || exceeds(reduced) {
                fixing.arc[k] = false;
            }
            k += 1;
        }
    }
    fixing
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Order;
    use crate::generate::{KgClass, clustered, korkel_ghosh, random, varied};
    use crate::lagrange::{Dual, lagrange_parts};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Whether learn set `open` and its cheapest assignment (every tie) respect `fixing`, and
    /// that assignment's network cost.
    fn check_learn_set(net: &Network, fixing: &Fixing, open: &[bool]) -> (f64, bool) {
        let mut total = 0.0;
        let mut respects = true;
        let mut k0 = 0;
        for i in 0..net.n {
            let arcs: Vec<(usize, f64)> = net.customer(i).collect();
            let range = k0..k0 + arcs.len();
            k0 = range.end;
            match fixing.learn[i] {
                Learn::Never if open[i] => respects = false,
                Learn::Always if !open[i] => respects = false,
                _ => {}
            }
            if open[i] {
                total += net.open_cost[i];
                continue;
            }
            let best = arcs
                .iter()
                .filter(|(j, _)| open[*j])
                .map(|&(_, s)| s)
                .fold(net.alone[i], f64::min);
            total += best;
            // Every option attaining the minimum must be allowed.
            if net.alone[i] == best && !fixing.alone[i] {
                respects = false;
            }
            for (k, &(j, s)) in range.zip(&arcs) {
                if open[j] && s == best && !fixing.arc[k] {
                    respects = false;
                }
            }
        }
        (total, respects)
    }

    /// Brute force over every learn set: each one whose network cost is at most the cutoff
    /// respects every fixing, at the search's multipliers with cutoffs from the best plan's
    /// cost up, and at random multipliers; and the fixings are not empty.
    #[test]
    fn every_learn_set_within_the_cutoff_survives_the_fixing() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut within, mut fixed_learn, mut fixed_arcs, mut checked) = (0, 0, 0, 0);
        for seed in 0..40u64 {
            let n = 4 + (seed as usize) % 9;
            let problem = match seed % 4 {
                0 => clustered(n, seed),
                1 => random(n, seed, 3),
                2 => varied(n, seed),
                _ => korkel_ghosh(n, seed, KgClass::A),
            };
            for order in [Order::Given, Order::Free] {
                let parts = lagrange_parts(&problem, order).unwrap();
                let net = &parts.net;
                let best = parts.result.expected_cost;
                let mut cases: Vec<(Vec<f64>, f64, f64)> = [0.0, 0.002, 0.01, 0.05]
                    .iter()
                    .map(|&slack| {
                        (
                            parts.u.clone(),
                            parts.result.lagrangian_bound,
                            cutoff(best * (1.0 + slack)),
                        )
                    })
                    .collect();
                let mut dual = Dual::new(net);
                for _ in 0..4 {
                    let u: Vec<f64> = dual
                        .upper
                        .iter()
                        .map(|&hi| rng.random_range(0.3..1.0) * hi)
                        .collect();
                    let l = dual.value(&u);
                    cases.push((u, l, cutoff(best)));
                }
                for (u, lower, cut) in cases {
                    let fixing = fix(net, &u, lower, cut);
                    let c = fixing.counts();
                    fixed_learn += c.learn_never + c.learn_always;
                    fixed_arcs += c.arcs - c.arcs_left;
                    for mask in 0..1u32 << n {
                        let open: Vec<bool> = (0..n).map(|k| mask >> k & 1 == 1).collect();
                        let (cost, respects) = check_learn_set(net, &fixing, &open);
                        if cost <= cut {
                            within += 1;
                            assert!(
                                respects,
                                "seed {seed} {order:?} cutoff {cut}: learn set {mask:b} of \
                                 cost {cost} violates the fixing {fixing:?}"
                            );
                        }
                    }
                    checked += 1;
                }
            }
        }
        eprintln!(
            "{checked} fixings, {within} learn sets within their cutoff, {fixed_learn} learn \
             variables and {fixed_arcs} arcs fixed"
        );
        assert!(within >= checked, "the optimum is within every cutoff");
        assert!(
            fixed_learn > 0 && fixed_arcs > 0,
            "the fixings are not empty"
        );
    }
}

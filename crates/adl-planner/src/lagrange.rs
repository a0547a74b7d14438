//! The `lagrange` policies: a certified Lagrangian lower bound (volume algorithm) and a plan
//! from local search on the learn set, started from the greedy's plan and from the
//! Lagrangian's near-feasible solutions, for instances far beyond the MIP.
//!
//! **The relaxation.** On the facility-location [`Network`] of the order (arcs by the exact
//! rules there), with x_j = learn j, z_i = serve i alone and a_ji = serve i from j, the
//! problem is `min sum_j f_j x_j + sum_i b_i z_i + sum_(j,i) s_ji a_ji` subject to
//! `x_i + z_i + sum_j a_ji = 1` for every task i and `a_ji <= x_j`. Relaxing the first
//! constraints with multipliers u_i gives
//!
//! ```text
//! L(u) = sum_i u_i + sum_i min(0, b_i - u_i) + sum_j min(0, f_j - u_j + sum_i min(0, s_ji - u_i))
//! ```
//!
//! (facility j, opened in the relaxed problem when its bracket is negative, serves itself and
//! every i with `s_ji < u_i`). `L(u)` is a lower bound on the optimum for *every* u (weak
//! duality): an optimal plan is feasible for the relaxed problem (it drops constraints only)
//! and there its relaxed terms `u_i (1 - x_i - z_i - sum_j a_ji)` are all 0, so its cost is
//! the relaxed objective at a feasible point, at least the relaxed minimum `L(u)`; and the
//! network keeps an optimal plan of the problem ([`Network`]'s arc rules). So the
//! bound is certified by evaluating it at the multipliers reported, in floating point rounded
//! down: every addition and subtraction is followed by `next_down`, and every step is monotone
//! in its inputs, so the computed value is at most the exact `L(u)` of the `f64` costs that
//! [`crate::evaluate()`] charges. The same formula serves both orders: in the given order a
//! facility j has arcs to later tasks only, and the relaxation still decomposes by facility.
//!
//! **Maximising L.** The volume algorithm (Barahona and Anbil 2000; Barahona and Chudak for
//! facility location): steps from the best multipliers along the constraint residual of a
//! running average of the relaxed solutions, `u <- clamp(u_best + step (1 - r_avg))` with
//! `step = lambda (UB - L_best) / |1 - r_avg|^2`, UB the best plan's cost; lambda grows by
//! 1.1 after an improving step in an ascent direction and shrinks by 0.66 after 20 steps without
//! improvement. Multipliers stay in `[0, U_i]`, `U_i = min(b_i, f_i, min_j f_j + s_ji)`: the
//! linear program's dual optimum lies there, and arcs with `s_ji >= U_i` never enter L. The
//! search stops when the bound meets the plan (relative 1e-9), after [`MAX_ITERATIONS`], or
//! when lambda falls below 1e-6: deterministic, no clock involved.
//!
//! **Plans.** Local search ([`LocalSearch`]) from the greedy's learn set, every
//! [`HEURISTIC_EVERY`] iterations from the learn set of the relaxed solution at the best
//! multipliers (the facilities with a negative bracket), and at the end from the rounding of
//! the averaged relaxed solution (facilities open in at least half of it). The best learn sets
//! by network cost are evaluated exactly with [`crate::evaluate()`] /
//! [`crate::evaluate_in_order`]; the greedy's plan is among the candidates, so the result never
//! costs more than the greedy's.

use crate::evaluate::{Action, plan_for_learn_set};
use crate::fixing::{Fixing, FixingCounts, cutoff, fix};
use crate::greedy::greedy;
use crate::local_search::LocalSearch;
use crate::network::Network;
use crate::problem::Problem;
use crate::{Order, PlanError};

/// Iteration limit of the volume algorithm.
pub const MAX_ITERATIONS: usize = 3000;

/// Local search from the relaxed solution every this many iterations.
pub const HEURISTIC_EVERY: usize = 100;

/// The plan and the bounds of the `lagrange` policies.
#[derive(Debug, Clone)]
pub struct LagrangeResult {
    /// The actions, in task order.
    pub actions: Vec<Action>,
    /// Their expected cost ([`crate::evaluate()`] or [`crate::evaluate_in_order`]).
    pub expected_cost: f64,
    /// The certified lower bound on the optimum: the larger of the Lagrangian bound and the
    /// greedy's certified bound.
    pub lower_bound: f64,
    /// The Lagrangian bound alone (rounded down).
    pub lagrangian_bound: f64,
    /// The greedy's expected cost (the plan never costs more).
    pub greedy_cost: f64,
    /// Volume iterations made.
    pub iterations: usize,
    /// Arcs of the facility-location network.
    pub arcs: usize,
    /// Local-search moves applied, over every start.
    pub moves: usize,
    /// What reduced-cost fixing at the best multipliers leaves of the network, with the plan's
    /// cost as the cutoff ([`crate::fixing`]).
    pub fixing: FixingCounts,
}

/// The Lagrangian policy's result with its network and the reduced-cost fixing at the best
/// multipliers (whose counts are `result.fixing`), for the branching of [`crate::certify()`].
pub(crate) struct LagrangeParts {
    pub result: LagrangeResult,
    pub net: Network,
    /// The multipliers of the best bound (the fixing's tests start from them).
    #[cfg(test)]
    pub u: Vec<f64>,
    pub fixing: Fixing,
}

/// `a + b` rounded down (at most the exact sum).
fn add_down(a: f64, b: f64) -> f64 {
    (a + b).next_down()
}

/// `a - b` rounded down.
fn sub_down(a: f64, b: f64) -> f64 {
    (a - b).next_down()
}

/// The Lagrangian function of a network, with its scratch space.
pub(crate) struct Dual<'a> {
    net: &'a Network,
    /// Upper end of each multiplier's range.
    pub upper: Vec<f64>,
    /// Per facility: the bracket `f_j - u_j + sum_i min(0, s_ji - u_i)` (rounded down).
    bracket: Vec<f64>,
    /// The relaxed solution of the last evaluation: facility open, and per task the left-hand
    /// side of its relaxed constraint (`x_i + z_i + sum_j a_ji`).
    open: Vec<bool>,
    row: Vec<f64>,
}

impl<'a> Dual<'a> {
    pub fn new(net: &'a Network) -> Dual<'a> {
        let n = net.n;
        let upper = (0..n)
            .map(|i| {
                let via = net
                    .customer(i)
                    .map(|(j, s)| net.open_cost[j] + s)
                    .fold(f64::INFINITY, f64::min);
                net.alone[i].min(net.open_cost[i]).min(via).max(0.0)
            })
            .collect();
        Dual {
            net,
            upper,
            bracket: vec![0.0; n],
            open: vec![false; n],
            row: vec![0.0; n],
        }
    }

    /// A certified lower bound on `L(u)` (see the module documentation); fills the relaxed
    /// solution.
    pub fn value(&mut self, u: &[f64]) -> f64 {
        let net = self.net;
        let n = net.n;
        for ((b, &f), &uj) in self.bracket.iter_mut().zip(&net.open_cost).zip(u) {
            *b = sub_down(f, uj);
        }
        for (i, &ui) in u.iter().enumerate() {
            for (j, s) in net.customer(i) {
                if s >= ui {
                    break;
                }
                self.bracket[j] = add_down(self.bracket[j], sub_down(s, ui));
            }
        }
        let mut total = 0.0;
        for &ui in u {
            total = add_down(total, ui);
        }
        for (i, &ui) in u.iter().enumerate() {
            total = add_down(total, sub_down(net.alone[i], ui).min(0.0));
        }
        for j in 0..n {
            self.open[j] = self.bracket[j] < 0.0;
            total = add_down(total, self.bracket[j].min(0.0));
        }
        for (i, &ui) in u.iter().enumerate() {
            let mut r = f64::from(u8::from(net.alone[i] < ui)) + f64::from(u8::from(self.open[i]));
            for (j, s) in net.customer(i) {
                if s >= ui {
                    break;
                }
                if self.open[j] {
                    r += 1.0;
                }
            }
            self.row[i] = r;
        }
        total
    }
}

/// Plan `problem` in `order` with the Lagrangian bound and local search (see the module
/// documentation).
pub fn lagrange(problem: &Problem, order: Order) -> Result<LagrangeResult, PlanError> {
    lagrange_parts(problem, order).map(|parts| parts.result)
}

/// [`lagrange()`] with its network and its reduced-cost fixing.
pub(crate) fn lagrange_parts(problem: &Problem, order: Order) -> Result<LagrangeParts, PlanError> {
    let n = problem.n();
    let g = greedy(problem, order)?;
    let greedy_open: Vec<bool> = g.actions.iter().map(|&a| a == Action::Learn).collect();
    let net = Network::new(problem, order);
    let mut moves = 0;

    // Learn sets found by local search, with their network costs.
    let mut found: Vec<(f64, Vec<bool>)> = Vec::new();
    let mut search = |start: &[bool], found: &mut Vec<(f64, Vec<bool>)>| -> (f64, Vec<f64>) {
        let mut ls = LocalSearch::new(&net, start);
        let cost = ls.run();
        moves += ls.moves;
        let shares = ls.shares();
        if !found.iter().any(|(_, o)| o == ls.open()) {
            found.push((cost, ls.open().to_vec()));
        }
        (cost, shares)
    };
    let (ls_cost, shares) = search(&greedy_open, &mut found);
    let mut upper_bound = g.expected_cost.min(ls_cost);

    // The volume algorithm.
    let mut dual = Dual::new(&net);
    let mut u_best: Vec<f64> = shares
        .iter()
        .zip(&dual.upper)
        .map(|(&s, &hi)| s.clamp(0.0, hi))
        .collect();
    let mut l_best = dual.value(&u_best);
    let mut open_best = dual.open.clone();
    let mut r_avg = dual.row.clone();
    let mut x_avg: Vec<f64> = dual.open.iter().map(|&o| f64::from(u8::from(o))).collect();
    let mut lambda = 0.1;
    let mut reds = 0;
    let mut iterations = 0;
    let mut u = vec![0.0; n];
    let mut last_start: Option<Vec<bool>> = None;
    while iterations < MAX_ITERATIONS {
        let gap = upper_bound - l_best;
        if gap <= 1e-9 * (1.0 + upper_bound.abs()) || lambda < 1e-6 {
            break;
        }
        iterations += 1;
        let norm2: f64 = r_avg.iter().map(|r| (1.0 - r) * (1.0 - r)).sum();
        if norm2 <= 1e-18 {
            break;
        }
        let step = lambda * gap / norm2;
        for i in 0..n {
            u[i] = (u_best[i] + step * (1.0 - r_avg[i])).clamp(0.0, dual.upper[i]);
        }
        let l = dual.value(&u);
        // alpha minimising |(1 - alpha) v + alpha g| over [0.01, 0.1] (v = 1 - r_avg, g = 1 - row).
        let (mut num, mut den) = (0.0, 0.0);
        for (&r, &row) in r_avg.iter().zip(&dual.row) {
            let (v, d) = (1.0 - r, row - r);
            num -= v * d;
            den += d * d;
        }
        let alpha = if den > 0.0 {
            (num / den).clamp(0.01, 0.1)
        } else {
            0.1
        };
        let ascent: f64 = (0..n).map(|i| (1.0 - r_avg[i]) * (1.0 - dual.row[i])).sum();
        for i in 0..n {
            r_avg[i] = alpha * dual.row[i] + (1.0 - alpha) * r_avg[i];
            x_avg[i] = alpha * f64::from(u8::from(dual.open[i])) + (1.0 - alpha) * x_avg[i];
        }
        if l > l_best {
            if ascent >= 0.0 {
                lambda = (lambda * 1.1).min(2.0);
            }
            u_best.copy_from_slice(&u);
            l_best = l;
            open_best.clone_from(&dual.open);
            reds = 0;
        } else {
            reds += 1;
            if reds >= 20 {
                lambda *= 0.66;
                reds = 0;
            }
        }
        if iterations % HEURISTIC_EVERY == 0 && last_start.as_ref() != Some(&open_best) {
            let (cost, _) = search(&open_best, &mut found);
            upper_bound = upper_bound.min(cost);
            last_start = Some(open_best.clone());
        }
    }
    // Final starts: the relaxed solution at the best multipliers, the rounded average.
    if last_start.as_ref() != Some(&open_best) {
        search(&open_best, &mut found);
    }
    let rounded: Vec<bool> = x_avg.iter().map(|&x| x >= 0.5).collect();
    search(&rounded, &mut found);

    // The best learn sets by network cost, evaluated exactly, against the greedy's plan.
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = (g.actions.clone(), g.expected_cost);
    for (_, open) in found.iter().take(3) {
        let (actions, cost) = plan_for_learn_set(problem, order, open)?;
        if cost < best.1 {
            best = (actions, cost);
        }
    }
    let lagrangian_bound = if n == 0 { 0.0 } else { l_best };
    let fixing = fix(&net, &u_best, lagrangian_bound, cutoff(best.1));
    let result = LagrangeResult {
        actions: best.0,
        expected_cost: best.1,
        lower_bound: lagrangian_bound.max(g.lower_bound),
        lagrangian_bound,
        greedy_cost: g.expected_cost,
        iterations,
        arcs: net.arcs(),
        moves,
        fixing: fixing.counts(),
    };
    Ok(LagrangeParts {
        result,
        net,
        #[cfg(test)]
        u: u_best,
        fixing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{KgClass, korkel_ghosh, random, varied};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Weak duality on every learn set: L(u) at arbitrary multipliers (inside and outside the
    /// range the search uses) is at most the network cost of each of the 2^n learn sets.
    #[test]
    fn the_dual_value_is_below_every_learn_sets_cost_at_any_multipliers() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut tight = 0;
        for seed in 0..24u64 {
            let n = 4 + (seed as usize) % 6;
            let problem = match seed % 3 {
                0 => varied(n, seed),
                1 => random(n, seed, 3),
                _ => korkel_ghosh(n, seed, KgClass::A),
            };
            for order in [Order::Given, Order::Free] {
                let net = Network::new(&problem, order);
                let optimum = (0..1u32 << n)
                    .map(|mask| net.cost(&(0..n).map(|k| mask >> k & 1 == 1).collect::<Vec<_>>()))
                    .fold(f64::INFINITY, f64::min);
                let mut dual = Dual::new(&net);
                let mut best = f64::NEG_INFINITY;
                for _ in 0..50 {
                    let u: Vec<f64> = dual
                        .upper
                        .iter()
                        .map(|&hi| rng.random_range(-0.2..1.5) * hi)
                        .collect();
                    let l = dual.value(&u);
                    assert!(
                        l <= optimum,
                        "seed {seed} {order:?}: L {l} > optimum {optimum}"
                    );
                    best = best.max(l);
                }
                let r = lagrange(&problem, order).unwrap();
                assert!(r.lagrangian_bound <= optimum);
                if r.lagrangian_bound >= optimum - 1e-6 * (1.0 + optimum) {
                    tight += 1;
                }
            }
        }
        // The search itself reaches the optimum's value on some of these small instances.
        assert!(tight > 0);
    }

    /// On integer data and integer multipliers every exact sum is an f64, so the naive value is
    /// exact: the certified value is at most it and within a few ulps of it.
    #[test]
    fn the_certified_value_rounds_down_and_only_by_rounding() {
        let problem = korkel_ghosh(30, 2, KgClass::B);
        // KG service costs are integers up to rounding; take a table of exact integers instead.
        let mut net = Network::new(&problem, Order::Free);
        for c in net.cust_cost.iter_mut().chain(net.fac_cost.iter_mut()) {
            *c = c.round();
        }
        let mut dual = Dual::new(&net);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..20 {
            let u: Vec<f64> = (0..net.n)
                .map(|_| f64::from(rng.random_range(900..2500u32)))
                .collect();
            let certified = dual.value(&u);
            // Naive evaluation, exact here.
            let mut bracket: Vec<f64> = (0..net.n).map(|j| net.open_cost[j] - u[j]).collect();
            for (i, &ui) in u.iter().enumerate() {
                for (j, s) in net.customer(i) {
                    bracket[j] += (s - ui).min(0.0);
                }
            }
            let exact: f64 = u.iter().sum::<f64>()
                + (0..net.n)
                    .map(|i| (net.alone[i] - u[i]).min(0.0))
                    .sum::<f64>()
                + bracket.iter().map(|b| b.min(0.0)).sum::<f64>();
            assert!(certified < exact, "{certified} {exact}");
            assert!(
                exact - certified < 1e-9 * exact.abs(),
                "{certified} {exact}"
            );
        }
    }
}

//! Local search on the learn set of a facility-location [`Network`]: add, drop and swap moves
//! with incremental costs (every task keeps its best and second-best server).
//!
//! State: the open facilities (learned tasks) and, for every customer i, its cheapest server
//! `(c1, w1)` and second cheapest `(c2, w2)` among serving itself (cost 0, when open), being
//! served alone (`b_i`, always there) and the open facilities of its kept arcs. From them:
//!
//! * `add[k] = f_k - sum_i max(0, c1_i - s_ki)` (k serving itself at 0 included): the change of
//!   cost when closed facility k opens;
//! * `drop[k] = -f_k + sum_{i: w1_i = k} (c2_i - c1_i)`: the change when open facility k closes;
//! * a swap (open k, close o) changes the cost by `add[k] + drop[o] + extra(k, o)` with
//!   `extra(k, o) = sum over the customers i with w1_i = o and s_ki < c2_i of
//!   (max(s_ki, c1_i) - c2_i)` (Whitaker; Resende and Werneck), so only the facilities k that
//!   serve a customer of o more cheaply than its second server need a look.
//!
//! Both tables are updated whenever a customer's servers change (its arcs by cost, stopping at
//! the first that cannot matter). The search applies the best add or drop while one improves by
//! more than a relative 1e-9, then makes one pass of swaps over the open facilities (the best
//! swap of each, if it improves), and repeats until nothing improves: a local optimum for all
//! three moves. Every move lowers the network cost, so the search ends.

use crate::network::Network;

/// "Served alone" as a server.
const ALONE: u32 = u32::MAX;

/// The search's state; see the module documentation.
pub(crate) struct LocalSearch<'a> {
    net: &'a Network,
    open: Vec<bool>,
    c1: Vec<f64>,
    w1: Vec<u32>,
    c2: Vec<f64>,
    add: Vec<f64>,
    drop: Vec<f64>,
    cost: f64,
    /// Scratch for the swap evaluation: `extra[k]`, and the facilities touched.
    extra: Vec<f64>,
    touched: Vec<usize>,
    /// Moves applied.
    pub moves: usize,
}

impl<'a> LocalSearch<'a> {
    /// The state of the learn set `open` (one flag per task).
    pub fn new(net: &'a Network, open: &[bool]) -> LocalSearch<'a> {
        let n = net.n;
        let mut s = LocalSearch {
            net,
            open: open.to_vec(),
            c1: vec![0.0; n],
            w1: vec![ALONE; n],
            c2: vec![f64::INFINITY; n],
            add: vec![0.0; n],
            drop: vec![0.0; n],
            cost: 0.0,
            extra: vec![0.0; n],
            touched: Vec::new(),
            moves: 0,
        };
        for i in 0..n {
            let (c1, w1, c2) = s.best_two(i);
            s.c1[i] = c1;
            s.w1[i] = w1;
            s.c2[i] = c2;
        }
        s.refresh();
        s
    }

    /// Recompute `add`, `drop` and the cost from the servers.
    fn refresh(&mut self) {
        let net = self.net;
        let mut cost = 0.0;
        for k in 0..net.n {
            self.add[k] = net.open_cost[k] - self.c1[k];
            self.drop[k] = -net.open_cost[k];
            if self.open[k] {
                cost += net.open_cost[k];
            }
        }
        for i in 0..net.n {
            cost += self.c1[i];
            if self.w1[i] != ALONE {
                self.drop[self.w1[i] as usize] += self.c2[i] - self.c1[i];
            }
            for (k, s) in net.customer(i) {
                if s >= self.c1[i] {
                    break;
                }
                self.add[k] -= self.c1[i] - s;
            }
        }
        self.cost = cost;
    }

    /// The current learn set.
    pub fn open(&self) -> &[bool] {
        &self.open
    }

    /// What each task pays when the opening cost of each open facility is shared equally among
    /// the tasks it serves (itself included): a starting point for the Lagrange multipliers.
    pub fn shares(&self) -> Vec<f64> {
        let n = self.net.n;
        let mut served = vec![0usize; n];
        for &w in &self.w1 {
            if w != ALONE {
                served[w as usize] += 1;
            }
        }
        (0..n)
            .map(|i| match self.w1[i] {
                ALONE => self.c1[i],
                w => self.c1[i] + self.net.open_cost[w as usize] / served[w as usize] as f64,
            })
            .collect()
    }

    /// Customer i's cheapest and second-cheapest servers: (c1, w1, c2).
    fn best_two(&self, i: usize) -> (f64, u32, f64) {
        let (mut c1, mut w1, mut c2) = (self.net.alone[i], ALONE, f64::INFINITY);
        if self.open[i] {
            (c1, w1, c2) = (0.0, i as u32, c1);
        }
        for (j, s) in self.net.customer(i) {
            if s >= c2 {
                break;
            }
            if self.open[j] {
                if s < c1 {
                    (c2, c1, w1) = (c1, s, j as u32);
                } else {
                    c2 = s;
                }
            }
        }
        (c1, w1, c2)
    }

    /// Customer i's servers become (c1, w1, c2): update `drop`, `add` and the cost.
    fn set(&mut self, i: usize, c1: f64, w1: u32, c2: f64) {
        let (old1, oldw, old2) = (self.c1[i], self.w1[i], self.c2[i]);
        if oldw != ALONE {
            self.drop[oldw as usize] -= old2 - old1;
        }
        if w1 != ALONE {
            self.drop[w1 as usize] += c2 - c1;
        }
        if c1 != old1 {
            let top = c1.max(old1);
            self.add[i] += old1 - c1;
            for (k, s) in self.net.customer(i) {
                if s >= top {
                    break;
                }
                self.add[k] += (old1 - s).max(0.0) - (c1 - s).max(0.0);
            }
            self.cost += c1 - old1;
        }
        self.c1[i] = c1;
        self.w1[i] = w1;
        self.c2[i] = c2;
    }

    /// Open facility j (learn task j).
    fn open_facility(&mut self, j: usize) {
        debug_assert!(!self.open[j]);
        self.open[j] = true;
        self.cost += self.net.open_cost[j];
        self.moves += 1;
        // Task j now serves itself at 0; its old best server becomes its second.
        let c1 = self.c1[j];
        self.set(j, 0.0, j as u32, c1);
        let net = self.net;
        for (i, s) in net.facility(j) {
            let (c1, w1, c2) = (self.c1[i], self.w1[i], self.c2[i]);
            if s < c1 {
                self.set(i, s, j as u32, c1);
            } else if s < c2 {
                self.set(i, c1, w1, s);
            }
        }
    }

    /// Close facility j.
    fn close_facility(&mut self, j: usize) {
        debug_assert!(self.open[j]);
        self.open[j] = false;
        self.cost -= self.net.open_cost[j];
        self.moves += 1;
        let (c1, w1, c2) = self.best_two(j);
        self.set(j, c1, w1, c2);
        let net = self.net;
        for (i, s) in net.facility(j) {
            // j was i's first or second server only if s <= c2_i.
            if s <= self.c2[i] {
                let (c1, w1, c2) = self.best_two(i);
                self.set(i, c1, w1, c2);
            }
        }
    }

    /// The best swap that closes `out`: (change of cost, facility to open).
    fn best_swap(&mut self, out: usize) -> Option<(f64, usize)> {
        let net = self.net;
        let mut customers: Vec<usize> = Vec::new();
        if self.w1[out] as usize == out {
            customers.push(out);
        }
        customers.extend(
            net.facility(out)
                .map(|(i, _)| i)
                .filter(|&i| self.w1[i] as usize == out),
        );
        for &i in &customers {
            let (c1, c2) = (self.c1[i], self.c2[i]);
            if i != out && !self.open[i] {
                if self.extra[i] == 0.0 {
                    self.touched.push(i);
                }
                self.extra[i] += c1 - c2;
            }
            for (k, s) in net.customer(i) {
                if s >= c2 {
                    break;
                }
                if !self.open[k] {
                    if self.extra[k] == 0.0 {
                        self.touched.push(k);
                    }
                    self.extra[k] += s.max(c1) - c2;
                }
            }
        }
        let mut best: Option<(f64, usize)> = None;
        self.touched.sort_unstable();
        self.touched.dedup();
        for &k in &self.touched {
            let delta = self.add[k] + self.drop[out] + self.extra[k];
            if best.is_none_or(|(d, _)| delta < d) {
                best = Some((delta, k));
            }
            self.extra[k] = 0.0;
        }
        self.touched.clear();
        best
    }

    /// Run to a local optimum for add, drop and swap moves; returns the final cost.
    pub fn run(&mut self) -> f64 {
        let n = self.net.n;
        loop {
            let eps = 1e-9 * (1.0 + self.cost.abs());
            // Adds and drops, best first.
            loop {
                let mut best: Option<(f64, usize)> = None;
                for k in 0..n {
                    let delta = if self.open[k] {
                        self.drop[k]
                    } else {
                        self.add[k]
                    };
                    if delta < -eps && best.is_none_or(|(d, _)| delta < d) {
                        best = Some((delta, k));
                    }
                }
                match best {
                    Some((_, k)) if self.open[k] => self.close_facility(k),
                    Some((_, k)) => self.open_facility(k),
                    None => break,
                }
            }
            // One pass of swaps.
            let outs: Vec<usize> = (0..n).filter(|&k| self.open[k]).collect();
            let mut swapped = false;
            for out in outs {
                if !self.open[out] {
                    continue;
                }
                if let Some((delta, k)) = self.best_swap(out)
                    && delta < -eps
                {
                    self.open_facility(k);
                    self.close_facility(out);
                    swapped = true;
                }
            }
            if !swapped {
                break;
            }
        }
        // Drift of the incremental sums: recompute the cost exactly.
        self.refresh();
        self.cost
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Order;
    use crate::generate::{KgClass, korkel_ghosh, random, varied};

    /// The incremental tables equal a recomputation after every kind of move, and the local
    /// optimum admits no improving add, drop or swap (checked by brute force).
    #[test]
    fn incremental_tables_match_recomputation_and_the_result_is_a_local_optimum() {
        for seed in 0..30u64 {
            let problem = match seed % 3 {
                0 => varied(14, seed),
                1 => random(14, seed, 4),
                _ => korkel_ghosh(14, seed, KgClass::B),
            };
            for order in [Order::Given, Order::Free] {
                let net = Network::new(&problem, order);
                let start: Vec<bool> = (0..14)
                    .map(|k| (k * 7 + seed as usize).is_multiple_of(5))
                    .collect();
                let mut ls = LocalSearch::new(&net, &start);
                ls.run();
                let fresh = LocalSearch::new(&net, ls.open());
                assert!((fresh.cost - ls.cost).abs() < 1e-9 * (1.0 + ls.cost));
                assert!((net.cost(ls.open()) - ls.cost).abs() < 1e-9 * (1.0 + ls.cost));
                for k in 0..14 {
                    let t = if ls.open[k] { ls.drop[k] } else { ls.add[k] };
                    let f = if ls.open[k] {
                        fresh.drop[k]
                    } else {
                        fresh.add[k]
                    };
                    assert!((t - f).abs() < 1e-6, "seed {seed} {order:?} k {k}");
                }
                // Brute force over every add, drop and swap.
                let base = net.cost(ls.open());
                let tol = 1e-9 * (1.0 + base) + 1e-9;
                for a in 0..14 {
                    let mut o = ls.open().to_vec();
                    o[a] = !o[a];
                    assert!(
                        net.cost(&o) >= base - tol,
                        "seed {seed} {order:?}: flip {a}"
                    );
                    for b in 0..14 {
                        if ls.open[a] && !ls.open[b] {
                            let mut o = ls.open().to_vec();
                            o[a] = false;
                            o[b] = true;
                            assert!(net.cost(&o) >= base - tol, "seed {seed}: swap {a} {b}");
                        }
                    }
                }
            }
        }
    }
}

//! The facility-location view of a problem in an order, shared by the Lagrangian bound and the
//! local search: opening costs, the cost of serving each task alone and the useful (skill,
//! task) arcs, held both by task and by skill.
//!
//! For a fixed learn set every other task takes its cheapest option, so ADL is uncapacitated
//! facility location (see [`crate::mip::solve_adl_ordered`]): facility j = "learn task j",
//! opened at `f_j = c_demo(j)`, which also serves task j itself (cost 0 beyond `f_j`); task i is
//! served alone at `b_i = min(c_hum(i), c_act(i, rho_pre(i)))` (delegate, or act with the
//! pretrained library), or by an open facility j at `s_ji = c_act(i, T[j][i])` where j may serve
//! i: every j != i in the free order, j < i in the given order. All values are the `f64` costs
//! that [`crate::evaluate()`] charges.
//!
//! **Arcs kept (exact).** An arc (j, i) is kept when `s_ji < b_i` and `s_ji <= f_k + s_ki` for
//! every other way k != j of serving i through a facility, learning i itself included
//! (`f_i + 0`). Dropping the others leaves the optimum unchanged: in a plan that serves i by a
//! dropped arc, take the k* minimising `f_k + s_ki` over every facility that may serve i and i
//! itself; the arc (k*, i) is kept, and opening k* (if closed) and serving i from it costs no
//! more (k* itself is then served at 0). Each such step removes one dropped arc from the plan
//! without raising its cost. The first rule is the MIP's pruning; the second extends its
//! `c_act >= c_demo` rule (k = i) to every facility, which matters on dense tables.

use crate::Order;
use crate::problem::Problem;

/// A facility-location instance: `n` facilities and `n` customers (both the tasks).
#[derive(Debug, Clone)]
pub(crate) struct Network {
    pub n: usize,
    /// Opening cost of facility j, `c_demo(j)`.
    pub open_cost: Vec<f64>,
    /// Cost of serving customer i alone.
    pub alone: Vec<f64>,
    /// Arcs by customer: `cust_fac[cust_start[i]..cust_start[i + 1]]` are the facilities that
    /// may serve i, cheapest first (ties by facility), at `cust_cost[..]`.
    pub cust_start: Vec<usize>,
    pub cust_fac: Vec<u32>,
    pub cust_cost: Vec<f64>,
    /// Arcs by facility: the customers facility j may serve, in increasing customer index.
    pub fac_start: Vec<usize>,
    pub fac_cust: Vec<u32>,
    pub fac_cost: Vec<f64>,
}

impl Network {
    /// The instance of `problem` in `order` (arcs kept as in the module documentation).
    pub fn new(problem: &Problem, order: Order) -> Network {
        let n = problem.n();
        assert!(u32::try_from(n).is_ok(), "more than 2^32 tasks");
        let costs: Vec<_> = (0..n).map(|i| problem.task_costs(i)).collect();
        let open_cost: Vec<f64> = costs.iter().map(|c| c.demo).collect();
        let alone: Vec<f64> = (0..n)
            .map(|i| costs[i].hum.min(costs[i].act(problem.rho_pre(i))))
            .collect();
        let allowed = |j: usize, i: usize| match order {
            Order::Given => j < i,
            Order::Free => j != i,
        };
        // First pass: candidate arcs (s < b_i) by facility, and for every customer the two
        // smallest f_k + s_ki over the ways of serving it through a facility (learning itself
        // included), with the facility attaining the smallest.
        let mut best: Vec<(f64, usize, f64)> =
            (0..n).map(|i| (open_cost[i], i, f64::INFINITY)).collect();
        let mut fac_start = Vec::with_capacity(n + 1);
        let mut fac_cust: Vec<u32> = Vec::new();
        let mut fac_cost: Vec<f64> = Vec::new();
        fac_start.push(0);
        for (j, &f_j) in open_cost.iter().enumerate() {
            for (i, t) in problem.transfer_row(j) {
                if !allowed(j, i) {
                    continue;
                }
                let s = costs[i].act(t);
                if s < alone[i] {
                    fac_cust.push(i as u32);
                    fac_cost.push(s);
                    let via = f_j + s;
                    let b = &mut best[i];
                    if via < b.0 {
                        *b = (via, j, b.0);
                    } else if via < b.2 {
                        b.2 = via;
                    }
                }
            }
            fac_start.push(fac_cust.len());
        }
        // Second pass: keep s_ji <= min over k != j of f_k + s_ki.
        let mut kept = 0;
        let mut start = 0;
        for j in 0..n {
            let end = fac_start[j + 1];
            for k in start..end {
                let i = fac_cust[k] as usize;
                let s = fac_cost[k];
                let (m1, arg, m2) = best[i];
                let limit = if arg == j { m2 } else { m1 };
                if s <= limit {
                    fac_cust[kept] = fac_cust[k];
                    fac_cost[kept] = s;
                    kept += 1;
                }
            }
            start = end;
            fac_start[j + 1] = kept;
        }
        fac_cust.truncate(kept);
        fac_cost.truncate(kept);
        fac_cust.shrink_to_fit();
        fac_cost.shrink_to_fit();
        // By customer: counting sort, then each customer's arcs by cost.
        let mut cust_start = vec![0usize; n + 1];
        for &i in &fac_cust {
            cust_start[i as usize + 1] += 1;
        }
        for i in 0..n {
            cust_start[i + 1] += cust_start[i];
        }
        let mut fill = cust_start.clone();
        let mut cust_fac = vec![0u32; kept];
        let mut cust_cost = vec![0.0; kept];
        for j in 0..n {
            for k in fac_start[j]..fac_start[j + 1] {
                let i = fac_cust[k] as usize;
                cust_fac[fill[i]] = j as u32;
                cust_cost[fill[i]] = fac_cost[k];
                fill[i] += 1;
            }
        }
        let mut pairs: Vec<(f64, u32)> = Vec::new();
        for i in 0..n {
            let range = cust_start[i]..cust_start[i + 1];
            pairs.clear();
            pairs.extend(
                cust_cost[range.clone()]
                    .iter()
                    .zip(&cust_fac[range.clone()])
                    .map(|(&c, &j)| (c, j)),
            );
            pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for (k, &(c, j)) in range.zip(&pairs) {
                cust_cost[k] = c;
                cust_fac[k] = j;
            }
        }
        Network {
            n,
            open_cost,
            alone,
            cust_start,
            cust_fac,
            cust_cost,
            fac_start,
            fac_cust,
            fac_cost,
        }
    }

    /// Number of arcs kept.
    pub fn arcs(&self) -> usize {
        self.cust_fac.len()
    }

    /// The arcs of customer i: (facility, cost), cheapest first.
    pub fn customer(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.cust_start[i]..self.cust_start[i + 1];
        self.cust_fac[r.clone()]
            .iter()
            .zip(&self.cust_cost[r])
            .map(|(&j, &c)| (j as usize, c))
    }

    /// The arcs of facility j: (customer, cost).
    pub fn facility(&self, j: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.fac_start[j]..self.fac_start[j + 1];
        self.fac_cust[r.clone()]
            .iter()
            .zip(&self.fac_cost[r])
            .map(|(&i, &c)| (i as usize, c))
    }

    /// The network's cost of opening `open`: opening costs plus each customer's cheapest option
    /// (alone, itself when open, or an open facility by a kept arc). At least the expected cost
    /// of the plan of that learn set, which may also use dropped arcs.
    #[cfg(test)]
    pub fn cost(&self, open: &[bool]) -> f64 {
        let mut total = 0.0;
        for i in 0..self.n {
            if open[i] {
                total += self.open_cost[i];
                continue;
            }
            let served = self
                .customer(i)
                .find(|&(j, _)| open[j])
                .map_or(f64::INFINITY, |(_, c)| c);
            total += served.min(self.alone[i]);
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluate::plan_for_learn_set;
    use crate::generate::{KgClass, korkel_ghosh, varied};

    #[test]
    fn the_network_cost_of_a_learn_set_bounds_its_plan_and_equals_it_without_dropped_arcs() {
        let mut dropped_somewhere = 0;
        for seed in 0..40u64 {
            let problem = if seed % 4 == 0 {
                korkel_ghosh(12, seed, KgClass::A)
            } else {
                varied(12, seed)
            };
            for order in [Order::Given, Order::Free] {
                let net = Network::new(&problem, order);
                // The arcs by customer and by facility are the same set.
                let mut a: Vec<(usize, usize)> = (0..net.n)
                    .flat_map(|i| net.customer(i).map(move |(j, _)| (j, i)))
                    .collect();
                let mut b: Vec<(usize, usize)> = (0..net.n)
                    .flat_map(|j| net.facility(j).map(move |(i, _)| (j, i)))
                    .collect();
                a.sort_unstable();
                b.sort_unstable();
                assert_eq!(a, b);
                for mask in [0u32, 0b1, 0b101, 0b1100_0011, 0xfff, 0b1010_1010_1010] {
                    let open: Vec<bool> = (0..12).map(|k| mask >> k & 1 == 1).collect();
                    let (_, cost) = plan_for_learn_set(&problem, order, &open).unwrap();
                    let net_cost = net.cost(&open);
                    assert!(net_cost >= cost - 1e-9, "seed {seed} {order:?}");
                    if net_cost > cost + 1e-9 {
                        dropped_somewhere += 1;
                    }
                }
            }
        }
        // The second rule drops arcs that a fixed learn set could use.
        assert!(dropped_somewhere > 0);
    }
}

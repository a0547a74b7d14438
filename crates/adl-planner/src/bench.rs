//! The planner benchmark (`cargo xtask bench plan`): the MIP, the greedy, the Lagrangian policy
//! and the exact searches in both orders on seeded instances of the
//! [`generate`](crate::generate) generators, one row of medians per (size, generator, order,
//! policy).
//!
//! Peak memory is measured by the caller ([`MemoryProbe`]: reading the process's memory is the
//! operating system's business, not the planner's); rows are handed to `on_row` as they are
//! measured, so a long run shows its progress.

use std::str::FromStr;
use std::time::Instant;

use serde::Serialize;

use crate::generate::{KgClass, clustered_with, korkel_ghosh, random, random_sparse};
use crate::{
    CertifyOptions, EXACT_MAX_TASKS, FixingCounts, Order, PlanError, Problem, SolveStatus,
    SolverOptions, certify, evaluate_in_order, exact_search, exact_search_free, exhaustive_search,
    greedy, lagrange, solve_adl_ordered,
};

/// What the benchmark's generators are and what its columns mean.
pub const DESCRIPTION: &str = "Generators (adl_planner::generate), costs rob 10, hum 100, fail 100, demo 200, \
rho_pre ~ U(0, 0.6): clustered = ceil(n/P) clusters (P = --tasks-per-cluster), a uniform cluster \
and u ~ U(0,1) per task, T[j][i] = 0.95 exp(-|u_i - u_j|/0.3) within a cluster, else U(0, 0.1); \
random = each T[j][i] ~ U(0,1) with probability --degree/(n-1), else 0 (no structure; with \
--sparse held as transfer_sparse, without the n x n table); kg-a, kg-b, kg-c = Koerkel-Ghosh \
facility-location families (dense, own costs: service 1000-2000, opening 100-200 / 1000-2000 / \
10000-20000, mapped onto ADL as in adl_planner::generate::korkel_ghosh). \
Rows: adl = the MIP (HiGHS, 1 thread, seed 0, mip_rel_gap 0, --time-limit), greedy = the \
facility-location greedy (within H_n of the optimum), lagrange = local search from the greedy \
and from the Lagrangian's solutions, with the certified Lagrangian bound (volume algorithm), \
certify = the Lagrangian plan, reduced-cost fixing at its multipliers and HiGHS on the reduced \
MIP for a cheaper plan (1 thread, seed 0, the time left of --time-limit, --max-nodes), \
exact = branch and bound over learn sets, 2^n = the given-order search without pruning. \
Columns: median wall time; status (adl: how many proved optimal, else time-limited; searches: \
agreement with adl's cost; lagrange: how often its cost equals adl's proved optimum; certify: \
how many proved optimal, gap within 1e-6 + 1e-9 relative); median \
cost; median best bound = the largest lower bound known on that order's optimum (the MIP's dual \
bound, the greedy's and the Lagrangian's certified bounds, and for the given order also the \
free order's); median gap = (cost - best bound) / cost; size = variables (adl: 2n binaries + \
assignments kept), useful pairs (greedy), arcs (lagrange, certify) or search nodes; left \
(lagrange, certify) = learn variables not fixed / arcs not fixed by reduced-cost fixing with the \
Lagrangian plan's cost as the cutoff; peak RSS of the process during the solve, the problem's \
table included (dense: n^2 x 8 bytes).";

/// An instance generator of the benchmark.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Generator {
    /// [`clustered_with`](crate::generate::clustered_with).
    #[serde(rename = "clustered")]
    Clustered,
    /// [`random`](crate::generate::random).
    #[serde(rename = "random")]
    Random,
    /// [`korkel_ghosh`](crate::generate::korkel_ghosh), class A.
    #[serde(rename = "kg-a")]
    KgA,
    /// [`korkel_ghosh`](crate::generate::korkel_ghosh), class B.
    #[serde(rename = "kg-b")]
    KgB,
    /// [`korkel_ghosh`](crate::generate::korkel_ghosh), class C.
    #[serde(rename = "kg-c")]
    KgC,
}

impl FromStr for Generator {
    type Err = PlanError;
    fn from_str(s: &str) -> Result<Generator, PlanError> {
        match s {
            "clustered" => Ok(Generator::Clustered),
            "random" => Ok(Generator::Random),
            "kg-a" => Ok(Generator::KgA),
            "kg-b" => Ok(Generator::KgB),
            "kg-c" => Ok(Generator::KgC),
            _ => Err(PlanError::invalid(
                "generators",
                format!("unknown generator `{s}` (expected clustered, random, kg-a, kg-b or kg-c)"),
            )),
        }
    }
}

impl Generator {
    /// The generator's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Generator::Clustered => "clustered",
            Generator::Random => "random",
            Generator::KgA => "kg-a",
            Generator::KgB => "kg-b",
            Generator::KgC => "kg-c",
        }
    }
}

/// A planner the benchmark can run at every size (the exact searches run at `exact_sizes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchPolicy {
    /// The MIP.
    Adl,
    /// The facility-location greedy.
    Greedy,
    /// The Lagrangian policy.
    Lagrange,
    /// The Lagrangian policy with reduced-cost fixing and HiGHS on what is left
    /// ([`certify()`]).
    Certify,
}

impl BenchPolicy {
    /// All of them.
    pub const ALL: [BenchPolicy; 4] = [
        BenchPolicy::Adl,
        BenchPolicy::Greedy,
        BenchPolicy::Lagrange,
        BenchPolicy::Certify,
    ];
}

impl FromStr for BenchPolicy {
    type Err = PlanError;
    fn from_str(s: &str) -> Result<BenchPolicy, PlanError> {
        match s {
            "adl" => Ok(BenchPolicy::Adl),
            "greedy" => Ok(BenchPolicy::Greedy),
            "lagrange" => Ok(BenchPolicy::Lagrange),
            "certify" => Ok(BenchPolicy::Certify),
            _ => Err(PlanError::invalid(
                "policies",
                format!("unknown policy `{s}` (expected adl, greedy, lagrange or certify)"),
            )),
        }
    }
}

/// The benchmark's settings (the command line's flags and defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchConfig {
    /// Numbers of tasks for the MIP and the greedy.
    pub sizes: Vec<usize>,
    /// Numbers of tasks for the exact searches too (at most [`EXACT_MAX_TASKS`]).
    pub exact_sizes: Vec<usize>,
    /// The instance generators.
    pub generators: Vec<Generator>,
    /// The task orders.
    pub orders: Vec<Order>,
    /// Seeded instances per size below `large` (seeds `seed`, `seed + 1`, ...).
    pub instances: u64,
    /// Sizes from this n on get `large_instances` instances.
    pub large: usize,
    /// Seeded instances per size from `large` on.
    pub large_instances: u64,
    /// First seed.
    pub seed: u64,
    /// HiGHS time limit per solve, seconds (certify: of the whole run).
    pub time_limit_s: f64,
    /// Branch-and-bound nodes of certify's HiGHS solve (`None`: no limit).
    pub max_nodes: Option<u64>,
    /// Mean tasks per cluster of the clustered generator.
    pub tasks_per_cluster: usize,
    /// Mean number of tasks a skill transfers to in the random generator.
    pub degree: usize,
    /// Skip the MIP (status `too large`) above this many assignment variables (`None`: no limit).
    pub max_assignments: Option<usize>,
    /// The planners run at every size.
    pub policies: Vec<BenchPolicy>,
    /// Hold the random generator's tables sparsely ([`random_sparse`]).
    pub sparse: bool,
    /// Measure each instance's problem file: the bytes of its JSON ([`json_bytes`]).
    pub json_size: bool,
}

impl BenchConfig {
    /// Check the settings; the error names the flag.
    pub fn validate(&self) -> Result<(), PlanError> {
        if self.tasks_per_cluster == 0 {
            return Err(PlanError::invalid(
                "tasks-per-cluster",
                "must be at least 1",
            ));
        }
        if self.instances == 0 || self.large_instances == 0 {
            return Err(PlanError::invalid(
                "instances and large-instances",
                "must be at least 1",
            ));
        }
        if let Some(&n) = self.exact_sizes.iter().find(|&&n| n > EXACT_MAX_TASKS) {
            return Err(PlanError::invalid(
                "exact-sizes",
                format!("{n} is above the exact search's limit of {EXACT_MAX_TASKS} tasks"),
            ));
        }
        if !(self.time_limit_s.is_finite() && self.time_limit_s >= 0.0) {
            return Err(PlanError::invalid(
                "time-limit",
                format!(
                    "{} is not a non-negative number of seconds",
                    self.time_limit_s
                ),
            ));
        }
        Ok(())
    }
}

/// Peak-memory measurement around each solve, provided by the caller.
pub trait MemoryProbe {
    /// Reset the peak to the current resident memory; false when that is not possible.
    fn reset(&self) -> bool;
    /// The peak resident memory since the last reset, MiB.
    fn peak_mib(&self) -> Option<f64>;
}

/// A probe that measures nothing.
pub struct NoMemoryProbe;

impl MemoryProbe for NoMemoryProbe {
    fn reset(&self) -> bool {
        false
    }
    fn peak_mib(&self) -> Option<f64> {
        None
    }
}

/// One row of the benchmark: medians over the instances of one size and generator.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchRow {
    /// Number of tasks.
    pub n: usize,
    /// The generator.
    pub generator: Generator,
    /// The task order.
    pub order: Order,
    /// `adl`, `greedy`, `lagrange`, `certify`, `exact` or `2^n`.
    pub policy: &'static str,
    /// Median wall time, ms.
    pub median_ms: f64,
    /// `k/K optimal` or `too large` (adl), `heuristic` (greedy), `k/K = optimum` (lagrange: its
    /// cost equals adl's on k of the K instances adl proved optimal; `heuristic` when there
    /// are none), `k/K = adl` (searches; `exact` when the MIP did not run).
    pub status: String,
    /// Median expected cost (NaN when the MIP was too large to build).
    pub median_cost: f64,
    /// Median of the best lower bound known on the order's optimum.
    pub best_bound: f64,
    /// Median relative gap `(cost - best bound) / cost` (NaN without a cost).
    pub median_gap: f64,
    /// Median size: MIP variables, useful pairs (greedy), arcs (lagrange, certify) or search
    /// nodes.
    pub size: f64,
    /// Lagrange and certify: the median numbers of learn variables and of arcs that
    /// reduced-cost fixing left free ([`FixingCounts`]).
    pub left: Option<(f64, f64)>,
    /// Median peak RSS during the solve, MiB, when the probe measures it.
    pub rss_mib: Option<f64>,
    /// Median size of the instances' problem files (JSON, as `adl plan --problem` reads them),
    /// MiB, when [`BenchConfig::json_size`] asks for it.
    pub json_mib: Option<f64>,
}

/// One solve's measurements.
struct Solved {
    ms: f64,
    cost: f64,
    bound: f64,
    optimal: bool,
    size: f64,
    rss: Option<f64>,
    /// Learn variables and arcs left by reduced-cost fixing.
    left: Option<(f64, f64)>,
}

/// [`Solved::left`] of fixing counts.
fn left_of(c: &FixingCounts) -> Option<(f64, f64)> {
    Some((c.learn_free as f64, c.arcs_left as f64))
}

/// The length in bytes of `problem` serialized as JSON (the problem file format), counted
/// without holding the text.
pub fn json_bytes(problem: &Problem) -> Result<u64, PlanError> {
    struct Count(u64);
    impl std::io::Write for Count {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0 += buf.len() as u64;
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut count = Count(0);
    serde_json::to_writer(&mut count, problem)
        .map_err(|e| PlanError::invalid("problem", format!("cannot serialize: {e}")))?;
    Ok(count.0)
}

/// Time `f`, with the process's peak memory during it.
fn measured(
    probe: &dyn MemoryProbe,
    f: impl FnOnce() -> Result<(f64, f64, bool, f64), PlanError>,
) -> Result<Solved, PlanError> {
    let reset = probe.reset();
    let start = Instant::now();
    let (cost, bound, optimal, size) = f()?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let rss = if reset { probe.peak_mib() } else { None };
    Ok(Solved {
        ms,
        cost,
        bound,
        optimal,
        size,
        rss,
        left: None,
    })
}

/// Run the benchmark; each row goes to `on_row` as it is measured, and all of them are returned.
pub fn run(
    config: &BenchConfig,
    probe: &dyn MemoryProbe,
    on_row: &mut dyn FnMut(&BenchRow),
) -> Result<Vec<BenchRow>, PlanError> {
    config.validate()?;
    let median = |v: Vec<f64>| adl_stats::median(&v);
    let options = SolverOptions {
        time_limit_s: Some(config.time_limit_s),
        max_assignments: config.max_assignments,
        ..SolverOptions::default()
    };
    let certify_options = CertifyOptions {
        solver: options,
        max_nodes: config.max_nodes,
    };
    let mut sizes: Vec<(usize, bool)> = config.exact_sizes.iter().map(|&n| (n, true)).collect();
    sizes.extend(config.sizes.iter().map(|&n| (n, false)));
    // Sizes with the exact search first, so that dedup keeps them.
    sizes.sort_by_key(|&(n, exact)| (n, !exact));
    sizes.dedup_by_key(|s| s.0);
    let mut out = Vec::new();
    // Sizes outermost and increasing: memory a larger instance leaves with the allocator would
    // otherwise inflate the peak RSS of the smaller ones after it.
    for &(n, with_exact) in &sizes {
        for &generator in &config.generators {
            let count = if n >= config.large {
                config.large_instances
            } else {
                config.instances
            };
            // rows[(order, policy)] = one Solved per instance
            let mut rows: Vec<(Order, &'static str, Vec<Solved>)> = Vec::new();
            let mut push = |order: Order, policy: &'static str, s: Solved| match rows
                .iter_mut()
                .find(|(o, p, _)| *o == order && *p == policy)
            {
                Some((_, _, v)) => v.push(s),
                None => rows.push((order, policy, vec![s])),
            };
            let mut best_bounds: Vec<Vec<f64>> = vec![vec![0.0; count as usize]; 2];
            let mut json_mib: Vec<f64> = Vec::new();
            for (k, seed) in (config.seed..config.seed + count).enumerate() {
                let problem: Problem = match generator {
                    Generator::Clustered => clustered_with(n, seed, config.tasks_per_cluster),
                    Generator::Random if config.sparse => random_sparse(n, seed, config.degree),
                    Generator::Random => random(n, seed, config.degree),
                    Generator::KgA => korkel_ghosh(n, seed, KgClass::A),
                    Generator::KgB => korkel_ghosh(n, seed, KgClass::B),
                    Generator::KgC => korkel_ghosh(n, seed, KgClass::C),
                };
                if config.json_size {
                    json_mib.push(json_bytes(&problem)? as f64 / (1024.0 * 1024.0));
                }
                let runs = |p: BenchPolicy| config.policies.contains(&p);
                for &order in &config.orders {
                    let o = usize::from(order == Order::Free);
                    if runs(BenchPolicy::Adl) {
                        let mip = measured(probe, || {
                            match solve_adl_ordered(&problem, order, &options) {
                                Ok(r) => {
                                    let cost = evaluate_in_order(&problem, &r.order, &r.actions)?
                                        .expected_cost;
                                    let vars = (2 * n + r.assignments) as f64;
                                    Ok((cost, r.bound, r.status == SolveStatus::Optimal, vars))
                                }
                                // Too large to build: a row without cost or bound.
                                Err(PlanError::ModelTooLarge { assignments, .. }) => {
                                    Ok((f64::NAN, 0.0, false, (2 * n + assignments) as f64))
                                }
                                Err(e) => Err(e),
                            }
                        })?;
                        best_bounds[o][k] = best_bounds[o][k].max(mip.bound);
                        push(order, "adl", mip);
                    }
                    if runs(BenchPolicy::Greedy) {
                        let g = measured(probe, || {
                            let r = greedy(&problem, order)?;
                            Ok((r.expected_cost, r.lower_bound, false, r.pairs as f64))
                        })?;
                        best_bounds[o][k] = best_bounds[o][k].max(g.bound);
                        push(order, "greedy", g);
                    }
                    if runs(BenchPolicy::Lagrange) {
                        let mut left = None;
                        let mut l = measured(probe, || {
                            let r = lagrange(&problem, order)?;
                            left = left_of(&r.fixing);
                            Ok((r.expected_cost, r.lower_bound, false, r.arcs as f64))
                        })?;
                        l.left = left;
                        best_bounds[o][k] = best_bounds[o][k].max(l.bound);
                        push(order, "lagrange", l);
                    }
                    if runs(BenchPolicy::Certify) {
                        let mut left = None;
                        let mut c = measured(probe, || {
                            let r = certify(&problem, order, &certify_options)?;
                            left = left_of(&r.fixing);
                            let proved = r.status == SolveStatus::Optimal;
                            Ok((r.expected_cost, r.lower_bound, proved, r.fixing.arcs as f64))
                        })?;
                        c.left = left;
                        best_bounds[o][k] = best_bounds[o][k].max(c.bound);
                        push(order, "certify", c);
                    }
                    if with_exact {
                        let exact = measured(probe, || {
                            let r = match order {
                                Order::Given => exact_search(&problem)?,
                                Order::Free => exact_search_free(&problem)?,
                            };
                            Ok((r.expected_cost, r.expected_cost, true, r.nodes as f64))
                        })?;
                        best_bounds[o][k] = best_bounds[o][k].max(exact.bound);
                        push(order, "exact", exact);
                        if order == Order::Given {
                            let all = measured(probe, || {
                                let r = exhaustive_search(&problem)?;
                                Ok((r.expected_cost, r.expected_cost, true, r.nodes as f64))
                            })?;
                            push(order, "2^n", all);
                        }
                    }
                }
                // The free order's optimum is at most the given order's: its bounds hold for
                // the given order too.
                best_bounds[0][k] = best_bounds[0][k].max(best_bounds[1][k]);
            }
            let mip_of = |order: Order| {
                rows.iter()
                    .find(|(o2, p, _)| *o2 == order && *p == "adl")
                    .map(|(_, _, v)| v)
            };
            for (order, policy, solved) in &rows {
                let o = usize::from(*order == Order::Free);
                let bounds = &best_bounds[o];
                let gaps: Vec<f64> = solved
                    .iter()
                    .zip(bounds)
                    .map(|(s, b)| {
                        if s.cost.is_nan() {
                            f64::NAN
                        } else {
                            (s.cost - b).max(0.0) / s.cost.max(1.0)
                        }
                    })
                    .collect();
                let status = match *policy {
                    "adl" if solved.iter().any(|s| s.cost.is_nan()) => "too large".to_string(),
                    "adl" => {
                        let optimal = solved.iter().filter(|s| s.optimal).count();
                        format!("{optimal}/{} optimal", solved.len())
                    }
                    "greedy" => "heuristic".to_string(),
                    "certify" => {
                        let proved = solved.iter().filter(|s| s.optimal).count();
                        format!("{proved}/{} proved", solved.len())
                    }
                    "lagrange" => {
                        let proved: Vec<(f64, f64)> = mip_of(*order)
                            .map(|m| {
                                m.iter()
                                    .zip(solved.iter())
                                    .filter(|(a, _)| a.optimal)
                                    .map(|(a, b)| (a.cost, b.cost))
                                    .collect()
                            })
                            .unwrap_or_default();
                        if proved.is_empty() {
                            "heuristic".to_string()
                        } else {
                            let equal = proved
                                .iter()
                                .filter(|(a, b)| (a - b).abs() <= 1e-6 * (1.0 + a))
                                .count();
                            format!("{equal}/{} = optimum", proved.len())
                        }
                    }
                    _ => match mip_of(*order) {
                        // Without the MIP there is nothing to agree with.
                        None => "exact".to_string(),
                        Some(m) => {
                            let agree = m
                                .iter()
                                .zip(solved.iter())
                                .filter(|(a, b)| (a.cost - b.cost).abs() <= 1e-6 * (1.0 + a.cost))
                                .count();
                            format!("{agree}/{} = adl", solved.len())
                        }
                    },
                };
                let rss: Vec<f64> = solved.iter().filter_map(|s| s.rss).collect();
                let left: Vec<(f64, f64)> = solved.iter().filter_map(|s| s.left).collect();
                let row = BenchRow {
                    n,
                    generator,
                    order: *order,
                    policy,
                    median_ms: median(solved.iter().map(|s| s.ms).collect()),
                    status,
                    median_cost: median(solved.iter().map(|s| s.cost).collect()),
                    best_bound: median(bounds.clone()),
                    median_gap: median(gaps),
                    size: median(solved.iter().map(|s| s.size).collect()),
                    left: (!left.is_empty()).then(|| {
                        (
                            median(left.iter().map(|l| l.0).collect()),
                            median(left.iter().map(|l| l.1).collect()),
                        )
                    }),
                    rss_mib: (!rss.is_empty()).then(|| median(rss)),
                    json_mib: (!json_mib.is_empty()).then(|| median(json_mib.clone())),
                };
                on_row(&row);
                out.push(row);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_run_has_every_row_and_the_searches_agree_with_the_mip() {
        let config = BenchConfig {
            sizes: vec![10],
            exact_sizes: vec![8],
            generators: vec![Generator::Clustered, Generator::Random],
            orders: vec![Order::Given, Order::Free],
            instances: 2,
            large: 1000,
            large_instances: 1,
            seed: 0,
            time_limit_s: 10.0,
            max_nodes: None,
            tasks_per_cluster: 5,
            degree: 4,
            max_assignments: None,
            policies: BenchPolicy::ALL.to_vec(),
            sparse: false,
            json_size: false,
        };
        let mut seen = 0;
        let rows = run(&config, &NoMemoryProbe, &mut |_| seen += 1).unwrap();
        assert_eq!(seen, rows.len());
        // n = 8: adl, greedy, lagrange, certify, exact, 2^n given + adl, greedy, lagrange,
        // certify, exact free; n = 10: 2 x 2 x 4.
        assert_eq!(rows.len(), 2 * 11 + 2 * 8);
        for r in &rows {
            match r.policy {
                "adl" => assert_eq!(r.status, "2/2 optimal", "{r:?}"),
                "exact" | "2^n" => assert_eq!(r.status, "2/2 = adl", "{r:?}"),
                "lagrange" => assert!(r.status.ends_with("/2 = optimum"), "{r:?}"),
                // Small enough for HiGHS to finish: certified optimal, at the MIP's cost.
                "certify" => {
                    assert_eq!(r.status, "2/2 proved", "{r:?}");
                    assert!(r.median_gap < 1e-6, "{r:?}");
                }
                _ => assert_eq!(r.status, "heuristic"),
            }
            assert!(r.median_gap >= 0.0 && r.rss_mib.is_none());
            let lagrangian = matches!(r.policy, "lagrange" | "certify");
            assert_eq!(r.left.is_some(), lagrangian, "{r:?}");
        }
        // Without the MIP, the Lagrangian rows are heuristic; the sparse random tables give
        // the same costs as the dense ones.
        let quick = BenchConfig {
            exact_sizes: vec![],
            generators: vec![Generator::Random, Generator::KgA],
            policies: vec![BenchPolicy::Lagrange],
            json_size: true,
            ..config.clone()
        };
        let dense = run(&quick, &NoMemoryProbe, &mut |_| {}).unwrap();
        let sparse = run(
            &BenchConfig {
                sparse: true,
                ..quick.clone()
            },
            &NoMemoryProbe,
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(dense.len(), 4);
        for (a, b) in dense.iter().zip(&sparse) {
            assert_eq!((a.policy, a.status.as_str()), ("lagrange", "heuristic"));
            assert_eq!(a.median_cost, b.median_cost);
            // Only the random generator has a sparse form.
            let (da, sb) = (a.json_mib.unwrap(), b.json_mib.unwrap());
            assert_eq!(a.generator == Generator::Random, sb != da, "{a:?} {b:?}");
        }
        // The count is the length of the JSON text. At 200 tasks and about 4 entries a row the
        // dense table is at least 4 bytes an entry ("0.0,"), 160,000 bytes, and the sparse one
        // at most about 30 bytes a triple (`[j,i,p],`), some 24,000 (at 10 tasks the sparse
        // file is not smaller: a zero is shorter than a triple).
        let dense = random(200, 1, 4);
        let sparse = dense.clone().into_sparse();
        for p in [&dense, &sparse] {
            assert_eq!(
                json_bytes(p).unwrap(),
                serde_json::to_string(p).unwrap().len() as u64
            );
        }
        assert!(json_bytes(&sparse).unwrap() * 5 < json_bytes(&dense).unwrap());
        let bad = BenchConfig {
            exact_sizes: vec![30],
            ..config
        };
        assert!(
            run(&bad, &NoMemoryProbe, &mut |_| {})
                .unwrap_err()
                .to_string()
                .contains("exact-sizes")
        );
    }
}

//! Seeded random problem generators (ChaCha8), for the benchmark and the tests: clustered,
//! random (dense or sparse table), varied (awkward costs for correctness tests) and a
//! Koerkel-Ghosh imitation (dense facility-location instances).

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::problem::{CostOverrides, Costs, Problem, SparseTransfer, Task};

/// Mean number of tasks per cluster in [`clustered`].
pub const TASKS_PER_CLUSTER: usize = 10;

/// The benchmark generator: structured transfer from clustered tasks.
///
/// * costs: the paper's rob 10, hum 100, fail 100, demo 200 for every task;
/// * K = ceil(n / 10) clusters; task i gets a cluster uniformly at random and a parameter
///   u_i ~ U(0, 1);
/// * rho_pre(i) ~ U(0, 0.6);
/// * T\[j\]\[i\] = 0.95 exp(-|u_i - u_j| / 0.3) when i and j share a cluster, else ~ U(0, 0.1).
pub fn clustered(n: usize, seed: u64) -> Problem {
    clustered_with(n, seed, TASKS_PER_CLUSTER)
}

/// [`clustered`] with ceil(n / `tasks_per_cluster`) clusters (larger clusters: more useful
/// transfer pairs, a larger and harder MIP).
pub fn clustered_with(n: usize, seed: u64, tasks_per_cluster: usize) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = n.div_ceil(tasks_per_cluster.max(1)).max(1);
    let cluster: Vec<usize> = (0..n).map(|_| rng.random_range(0..k)).collect();
    let u: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
    let tasks = benchmark_tasks(n, &mut rng);
    let transfer = (0..n)
        .map(|j| {
            (0..n)
                .map(|i| {
                    if cluster[i] == cluster[j] {
                        0.95 * (-(u[i] - u[j]).abs() / 0.3).exp()
                    } else {
                        0.1 * rng.random::<f64>()
                    }
                })
                .collect()
        })
        .collect();
    Problem {
        costs: Costs::PAPER,
        tasks,
        transfer,
        transfer_sparse: None,
    }
}

/// The unstructured benchmark generator: skills transfer to random tasks.
///
/// * costs: the paper's rob 10, hum 100, fail 100, demo 200 for every task;
/// * rho_pre(i) ~ U(0, 0.6);
/// * each T\[j\]\[i\] (j != i) is ~ U(0, 1) with probability `min(1, degree / (n - 1))`, else 0,
///   so a skill transfers to about `degree` tasks, with no cluster or similarity structure
///   (`degree >= n - 1`: a dense table).
pub fn random(n: usize, seed: u64, degree: usize) -> Problem {
    let mut transfer = vec![vec![0.0; n]; n];
    let tasks = random_entries(n, seed, degree, |j, i, t| transfer[j][i] = t);
    Problem {
        costs: Costs::PAPER,
        tasks,
        transfer,
        transfer_sparse: None,
    }
}

/// [`random`] with the table held sparsely (`transfer_sparse`, the nonzero entries only): the
/// same problem, drawn without ever holding the n x n table (about 24 bytes per entry instead
/// of 8 n^2 bytes).
pub fn random_sparse(n: usize, seed: u64, degree: usize) -> Problem {
    let mut entries = Vec::new();
    let tasks = random_entries(n, seed, degree, |j, i, t| entries.push((j, i, t)));
    Problem {
        costs: Costs::PAPER,
        tasks,
        transfer: Vec::new(),
        transfer_sparse: Some(SparseTransfer::new(entries)),
    }
}

/// The draws of [`random`]: the tasks, then every nonzero T\[j\]\[i\] handed to `entry` row by
/// row.
fn random_entries(
    n: usize,
    seed: u64,
    degree: usize,
    mut entry: impl FnMut(usize, usize, f64),
) -> Vec<Task> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let density = if n <= 1 {
        0.0
    } else {
        (degree as f64 / (n - 1) as f64).min(1.0)
    };
    let tasks = benchmark_tasks(n, &mut rng);
    for j in 0..n {
        for i in 0..n {
            if i != j && rng.random_bool(density) {
                entry(j, i, rng.random::<f64>());
            }
        }
    }
    tasks
}

/// The opening-cost class of [`korkel_ghosh`]: the three ranges of the Koerkel-Ghosh families.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KgClass {
    /// Opening costs ~ U{100..200} (many facilities open).
    A,
    /// Opening costs ~ U{1000..2000}.
    B,
    /// Opening costs ~ U{10000..20000} (few facilities open).
    C,
}

impl KgClass {
    /// The range of the opening costs, inclusive.
    pub fn opening_range(self) -> (u32, u32) {
        match self {
            KgClass::A => (100, 200),
            KgClass::B => (1000, 2000),
            KgClass::C => (10_000, 20_000),
        }
    }
}

/// Cost of a failed attempt in [`korkel_ghosh`]: large enough that no task is ever served
/// alone (without a learned skill) in an optimal plan.
pub const KG_FAIL: f64 = 1e6;

/// A dense generator imitating the Koerkel-Ghosh benchmark families of the uncapacitated
/// facility-location literature (Koerkel 1989; Ghosh 2003; UflLib's `ga` asymmetric
/// instances): n facilities and n customers at the same n sites, every service cost
/// c(j, i) ~ U{1000..2000} (integers, drawn independently for every ordered pair, j = i
/// included), every opening cost f(j) ~ U of the class's range ([`KgClass`]).
///
/// **Mapping onto ADL.** Facility j is "learn task j", customer i is task i. ADL has no separate
/// facility and customer at one site: learning j costs `c_demo(j)` and completes task j, so
/// `c_demo(j) = f(j) + c(j, j)` (open j and serve its own customer). Task i acting with the
/// skill learned on j costs `c_rob + (1 - T[j][i]) c_fail`, so with `c_rob = 1000` and
/// `c_fail = 10^6` ([`KG_FAIL`]), `T[j][i] = 1 - (c(j, i) - 1000) / 10^6` (in [0.999, 1]) gives
/// exactly the service cost c(j, i) (up to rounding, below 1e-9). Facility location has no way
/// to serve a customer without a facility, ADL has two (delegate, or act with the pretrained
/// library): `rho_pre = 0` and `c_hum = 1000 + 10^6` make both cost 1,001,000, more than opening
/// any facility and serving every customer from it, so no optimal plan uses them and the
/// optimum is the facility-location optimum. In the free order the instance is the
/// Koerkel-Ghosh problem itself; in the given order task i may only use skills learned on
/// earlier tasks, a restriction facility location does not have.
pub fn korkel_ghosh(n: usize, seed: u64, class: KgClass) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = class.opening_range();
    let rob = 1000.0;
    let tasks = (0..n)
        .map(|j| {
            let f = f64::from(rng.random_range(lo..=hi));
            let own = f64::from(rng.random_range(1000..=2000u32));
            Task {
                id: format!("t{}", j + 1),
                rho_pre: 0.0,
                costs: CostOverrides {
                    demo: Some(f + own),
                    ..CostOverrides::default()
                },
                pre_skill: None,
            }
        })
        .collect();
    let transfer = (0..n)
        .map(|j| {
            (0..n)
                .map(|i| {
                    if i == j {
                        0.0
                    } else {
                        let c = f64::from(rng.random_range(1000..=2000u32));
                        1.0 - (c - rob) / KG_FAIL
                    }
                })
                .collect()
        })
        .collect();
    Problem {
        costs: Costs {
            rob,
            hum: rob + KG_FAIL,
            fail: KG_FAIL,
            demo: rob + KG_FAIL,
        },
        tasks,
        transfer,
        transfer_sparse: None,
    }
}

/// Tasks `t1..tn` with the default costs and rho_pre ~ U(0, 0.6), drawn in order from `rng`.
fn benchmark_tasks(n: usize, rng: &mut ChaCha8Rng) -> Vec<Task> {
    (0..n)
        .map(|i| Task {
            id: format!("t{}", i + 1),
            rho_pre: 0.6 * rng.random::<f64>(),
            costs: CostOverrides::default(),
            pre_skill: None,
        })
        .collect()
}

/// A deliberately awkward generator for correctness tests: per-task cost overrides drawn from a
/// small set (with zeros and ties, c_demo sometimes below c_hum), probabilities often exactly 0,
/// 0.5 or 1, otherwise uniform.
pub fn varied(n: usize, seed: u64) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    const VALUES: [f64; 8] = [0.0, 1.0, 10.0, 50.0, 100.0, 150.0, 200.0, 300.0];
    let cost = |rng: &mut ChaCha8Rng| VALUES[rng.random_range(0..VALUES.len())];
    let prob = |rng: &mut ChaCha8Rng| match rng.random_range(0..6) {
        0 => 0.0,
        1 => 1.0,
        2 => 0.5,
        _ => rng.random::<f64>(),
    };
    let costs = Costs {
        rob: [0.0, 1.0, 10.0][rng.random_range(0..3)],
        hum: cost(&mut rng).max(1.0),
        fail: cost(&mut rng),
        demo: cost(&mut rng),
    };
    let tasks = (0..n)
        .map(|i| {
            let mut o = CostOverrides::default();
            if rng.random_bool(0.4) {
                o.hum = Some(cost(&mut rng));
            }
            if rng.random_bool(0.4) {
                o.demo = Some(cost(&mut rng));
            }
            if rng.random_bool(0.2) {
                o.fail = Some(cost(&mut rng));
            }
            if rng.random_bool(0.2) {
                o.rob = Some(cost(&mut rng));
            }
            let rho_pre = if rng.random_bool(0.3) {
                0.0
            } else {
                prob(&mut rng)
            };
            Task {
                id: format!("task-{i}"),
                rho_pre,
                costs: o,
                pre_skill: None,
            }
        })
        .collect();
    let transfer = (0..n)
        .map(|_| (0..n).map(|_| prob(&mut rng)).collect())
        .collect();
    Problem {
        costs,
        tasks,
        transfer,
        transfer_sparse: None,
    }
}

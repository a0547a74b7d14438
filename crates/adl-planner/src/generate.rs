//! Seeded random problem generators (ChaCha8), for the benchmark and the tests.

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::problem::{CostOverrides, Costs, Problem, Task};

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
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let density = if n <= 1 {
        0.0
    } else {
        (degree as f64 / (n - 1) as f64).min(1.0)
    };
    let tasks = benchmark_tasks(n, &mut rng);
    let transfer = (0..n)
        .map(|j| {
            (0..n)
                .map(|i| {
                    if i != j && rng.random_bool(density) {
                        rng.random::<f64>()
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    Problem {
        costs: Costs::PAPER,
        tasks,
        transfer,
    }
}

/// Tasks `t1..tn` with the default costs and rho_pre ~ U(0, 0.6), drawn in order from `rng`.
fn benchmark_tasks(n: usize, rng: &mut ChaCha8Rng) -> Vec<Task> {
    (0..n)
        .map(|i| Task {
            id: format!("t{}", i + 1),
            rho_pre: 0.6 * rng.random::<f64>(),
            costs: CostOverrides::default(),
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
    }
}

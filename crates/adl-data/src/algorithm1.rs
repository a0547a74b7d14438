//! Algorithm 1 of the paper, `GetTrainingData(m, n)`, generic over any [`Domain`].
//!
//! ```text
//! procedure GetTrainingData(m, n)
//!     X <- {}, Y <- {}
//!     S <- sample m tasks from D
//!     for i in 1..n
//!         sample tau from D
//!         pi <- learn policy for tau
//!         for tau' in S
//!             x <- (tau, tau');  y <- evaluate pi on tau'
//!             X.insert(x), Y.insert(y)
//!     return X, Y
//! ```
//!
//! Each outer iteration is independent given its index, which is what makes the loop parallel,
//! resumable and shardable: iteration `i` draws its training task, its learning seed and the
//! execution noise of every trial from seeds derived from `(seed, i, ...)` alone
//! ([`adl_domain::derive_seed`]). "Evaluate" runs the skill `trials` times on tau', each with
//! fresh execution noise, and keeps the number of successes, so both a binary label and a
//! success rate are available.
//!
//! "Sample from D" is [`draw_task`]: independent draws for a continuous distribution (block
//! insertion); for a domain with a finite ground set (Lego: 150 part images) a draw without
//! replacement, so that m = n = the ground set's size uses every task once, as the paper does.

use std::time::Instant;

use adl_domain::{Domain, derive_seed};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Parameters of Algorithm 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Params {
    /// Number of test tasks m (the set S).
    pub m: usize,
    /// Number of training tasks n (outer iterations, one learned skill each).
    pub n: usize,
    /// Executions of a skill per (skill, test task) pair, each with fresh execution noise.
    pub trials: u32,
    /// Base seed; every random choice derives from it.
    pub seed: u64,
}

/// Seed streams, one per kind of random choice (first element of the derivation path).
pub(crate) mod stream {
    pub const TEST_TASK: u64 = 0;
    pub const TRAIN_TASK: u64 = 1;
    pub const LEARN: u64 = 2;
    pub const EVALUATE: u64 = 3;
    pub const OWN_TASK: u64 = 4;
}

/// A task together with what the data set records of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskEntry<T> {
    /// Stable task id (`Domain::task_id`).
    pub id: String,
    /// Task family (`Domain::task_family`).
    pub family: String,
    /// Feature vector (`Domain::features`).
    pub features: Vec<f64>,
    /// The task itself, as the domain serializes it.
    pub task: T,
}

impl<T> TaskEntry<T> {
    /// Describe `task` with the domain's id, family and features.
    pub fn new<D: Domain<Task = T>>(domain: &D, task: T) -> Self {
        Self {
            id: domain.task_id(&task),
            family: domain.task_family(&task),
            features: domain.features(&task),
            task,
        }
    }
}

/// The result of one outer iteration `i` of Algorithm 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Iteration<T, S> {
    /// The iteration index i (0-based).
    pub train_idx: usize,
    /// The training task tau.
    pub train: TaskEntry<T>,
    /// The skill pi learned for tau.
    pub skill: S,
    /// Successes of pi on each test task of S (in S's order), out of `trials`.
    pub successes: Vec<u32>,
    /// Successes of pi on its own training task, out of `trials` (a sanity check of learning).
    pub own_successes: u32,
    /// Seconds spent learning pi.
    pub learn_s: f64,
    /// Seconds spent evaluating pi (all test tasks and the own-task check).
    pub evaluate_s: f64,
    /// Skill executions performed in this iteration.
    pub rollouts: u64,
}

/// Task `idx` of the `count` tasks that seed stream `stream` samples from D: an independent
/// draw (`Domain::sample_task`) for a continuous distribution; for a domain with a ground set,
/// the `idx`-th (in ground-set order) of `count` tasks drawn without replacement, which is the
/// whole ground set when `count` is its size (beyond its size, independent draws again; gen-data
/// refuses such counts).
pub fn draw_task<D: Domain>(
    domain: &D,
    seed: u64,
    stream: u64,
    idx: usize,
    count: usize,
) -> D::Task {
    let independent = || domain.sample_task(derive_seed(seed, &[stream, idx as u64]));
    match domain.ground_set() {
        Some(ground) if count <= ground.len() && idx < count => {
            let chosen = ground_subset(ground.len(), count, derive_seed(seed, &[stream]));
            ground[chosen[idx]].clone()
        }
        _ => independent(),
    }
}

/// `count` distinct indices of `0..len` drawn uniformly from `seed` (a partial Fisher-Yates
/// shuffle), sorted ascending; all of `0..len` when `count == len`.
pub fn ground_subset(len: usize, count: usize, seed: u64) -> Vec<usize> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut order: Vec<usize> = (0..len).collect();
    let count = count.min(len);
    for i in 0..count {
        let j = rng.random_range(i..len);
        order.swap(i, j);
    }
    let mut chosen = order[..count].to_vec();
    chosen.sort_unstable();
    chosen
}

/// `S <- sample m tasks from D` (see [`draw_task`]).
pub fn sample_test_tasks<D: Domain>(domain: &D, params: &Params) -> Vec<TaskEntry<D::Task>> {
    (0..params.m)
        .map(|j| {
            TaskEntry::new(
                domain,
                draw_task(domain, params.seed, stream::TEST_TASK, j, params.m),
            )
        })
        .collect()
}

/// `y <- evaluate pi on tau'`: the number of successes in `trials` executions, trial `t` with
/// execution noise from `derive_seed(seed, path ++ [t])`.
pub fn evaluate<D: Domain>(
    domain: &D,
    skill: &D::Skill,
    task: &D::Task,
    trials: u32,
    seed: u64,
    path: &[u64],
) -> u32 {
    (0..trials)
        .map(|t| {
            let mut trial_path = path.to_vec();
            trial_path.push(t as u64);
            u32::from(domain.execute(skill, task, derive_seed(seed, &trial_path)))
        })
        .sum()
}

/// One outer iteration: sample tau, learn pi for tau, evaluate pi on every tau' in S.
pub fn iteration<D: Domain>(
    domain: &D,
    params: &Params,
    test_tasks: &[TaskEntry<D::Task>],
    i: usize,
) -> Iteration<D::Task, D::Skill> {
    let seed = params.seed;
    let i64 = i as u64;
    let tau = draw_task(domain, seed, stream::TRAIN_TASK, i, params.n);
    let started = Instant::now();
    let pi = domain.learn_skill(&tau, derive_seed(seed, &[stream::LEARN, i64]));
    let learn_s = started.elapsed().as_secs_f64();

    let started = Instant::now();
    let successes: Vec<u32> = test_tasks
        .par_iter()
        .enumerate()
        .map(|(j, tau_prime)| {
            evaluate(
                domain,
                &pi,
                &tau_prime.task,
                params.trials,
                seed,
                &[stream::EVALUATE, i64, j as u64],
            )
        })
        .collect();
    let own_successes = evaluate(
        domain,
        &pi,
        &tau,
        params.trials,
        seed,
        &[stream::OWN_TASK, i64],
    );
    let evaluate_s = started.elapsed().as_secs_f64();

    Iteration {
        train_idx: i,
        train: TaskEntry::new(domain, tau),
        skill: pi,
        successes,
        own_successes,
        learn_s,
        evaluate_s,
        rollouts: (test_tasks.len() as u64 + 1) * params.trials as u64,
    }
}

/// Called as each outer iteration finishes (from a worker thread).
pub type OnDone<'a, T, S> = dyn Fn(&Iteration<T, S>) + Sync + 'a;

/// `GetTrainingData(m, n)` restricted to the outer iterations `indices` (all of `0..n` for a
/// whole run; a shard's or the unfinished ones' otherwise). Iterations run in parallel;
/// `on_done` is called as each finishes (from a worker thread, in any order), and the result is
/// in the order of `indices` whatever the number of threads.
pub fn get_training_data<D: Domain>(
    domain: &D,
    params: &Params,
    test_tasks: &[TaskEntry<D::Task>],
    indices: &[usize],
    on_done: &OnDone<'_, D::Task, D::Skill>,
) -> Vec<Iteration<D::Task, D::Skill>> {
    indices
        .par_iter()
        .map(|&i| {
            let it = iteration(domain, params, test_tasks, i);
            on_done(&it);
            it
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use adl_domain::toy::Toy;

    fn run(threads: usize, params: &Params) -> Vec<Iteration<[u8; 2], [u8; 2]>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let s = sample_test_tasks(&Toy::default(), params);
            let idx: Vec<usize> = (0..params.n).collect();
            get_training_data(&Toy::default(), params, &s, &idx, &|_| {})
        })
    }

    fn strip_timing(mut its: Vec<Iteration<[u8; 2], [u8; 2]>>) -> Vec<Iteration<[u8; 2], [u8; 2]>> {
        for it in &mut its {
            it.learn_s = 0.0;
            it.evaluate_s = 0.0;
        }
        its
    }

    #[test]
    fn same_seed_same_outcomes_for_any_thread_count() {
        let params = Params {
            m: 7,
            n: 9,
            trials: 5,
            seed: 3,
        };
        let one = strip_timing(run(1, &params));
        assert_eq!(one, strip_timing(run(2, &params)));
        assert_eq!(one, strip_timing(run(4, &params)));
        assert_eq!(one.len(), 9);
        assert!(
            one.iter()
                .all(|it| it.successes.len() == 7 && it.rollouts == 8 * 5)
        );
        // Another seed gives another data set.
        assert_ne!(one, strip_timing(run(1, &Params { seed: 4, ..params })));
    }

    #[test]
    fn an_iteration_depends_only_on_its_index() {
        let params = Params {
            m: 5,
            n: 6,
            trials: 4,
            seed: 11,
        };
        let s = sample_test_tasks(&Toy::default(), &params);
        let all = strip_timing(get_training_data(
            &Toy::default(),
            &params,
            &s,
            &[0, 1, 2, 3, 4, 5],
            &|_| {},
        ));
        let some = strip_timing(get_training_data(
            &Toy::default(),
            &params,
            &s,
            &[4, 1],
            &|_| {},
        ));
        assert_eq!(some, vec![all[4].clone(), all[1].clone()]);
    }

    #[test]
    fn a_ground_set_is_drawn_without_replacement_and_whole_at_its_size() {
        let ground = Toy::with_ground_set().ground_set().unwrap();
        let whole = Params {
            m: 16,
            n: 16,
            trials: 1,
            seed: 3,
        };
        let s: Vec<[u8; 2]> = sample_test_tasks(&Toy::with_ground_set(), &whole)
            .into_iter()
            .map(|e| e.task)
            .collect();
        assert_eq!(
            s, ground,
            "m = |ground set| takes every task once, in order"
        );
        let train: Vec<[u8; 2]> = (0..16)
            .map(|i| draw_task(&Toy::with_ground_set(), 3, stream::TRAIN_TASK, i, 16))
            .collect();
        assert_eq!(train, ground);
        let some = Params { m: 6, ..whole };
        let s: Vec<[u8; 2]> = sample_test_tasks(&Toy::with_ground_set(), &some)
            .into_iter()
            .map(|e| e.task)
            .collect();
        let mut distinct = s.clone();
        distinct.dedup();
        assert_eq!(distinct.len(), 6);
        assert_ne!(
            s,
            ground[..6].to_vec(),
            "a random subset, not the first six"
        );
        // Without a ground set, draws are the independent ones they always were.
        assert_eq!(
            draw_task(&Toy::default(), 3, stream::TEST_TASK, 2, 5),
            Toy::default().sample_task(derive_seed(3, &[stream::TEST_TASK, 2]))
        );
    }

    #[test]
    fn own_task_outcome_reflects_the_domain() {
        // In the toy domain a skill succeeds on its own task with probability 0.9 and on the far
        // corner with 0.9 / 7: over many trials the own-task rate must be clearly higher.
        let params = Params {
            m: 1,
            n: 1,
            trials: 400,
            seed: 5,
        };
        let it = iteration(
            &Toy::default(),
            &params,
            &[TaskEntry::new(&Toy::default(), [3, 3])],
            0,
        );
        let own = it.own_successes as f64 / 400.0;
        assert!((own - 0.9).abs() < 0.06, "own-task success {own}");
        if it.train.task != [3, 3] {
            assert!(it.successes[0] < it.own_successes);
        }
    }
}

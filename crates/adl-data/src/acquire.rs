//! Active Algorithm 1 (`gen-data --acquire R`): the same n skills and m test tasks as
//! [`crate::algorithm1`], but at most R of the n m trials executions are labelled, chosen in
//! batches where the precondition model's ensemble is least sure.
//!
//! Every draw is uniform Algorithm 1's: skill i is learned on the same task with the same seed
//! (and checked on its own task the same way), and trial t of skill i on test task j uses the
//! execution noise of `derive_seed(seed, [EVALUATE, i, j, t])`, so a labelled pair's outcomes
//! are the first trials of the same pair in the uniform data set of the same n, m, trials and
//! seed. What differs is which pairs are labelled and how often:
//!
//! - batch 0 spreads its share of the budget evenly: one trial per pair, skill by skill in
//!   turn, each skill's test tasks in an order drawn from the seed;
//! - batch b >= 1 trains the precondition model (the default deep ensemble, its seed drawn from
//!   the seed and b) on every label of the batches before it, predicts every pair, and gives
//!   one execution each to the pairs where it would tell the most about the success rate
//!   ([`trial_value`], [`choose`]), at most `trials` per pair over all batches.
//!
//! A plan's expected cost is linear in each success rate it uses (a failed act costs the
//! fix), so the variance of a rate is the variance of the cost term it enters: the batch
//! spends its trials where they reduce that variance most. The variance of a rate under the
//! model is the ensemble's disagreement carried from logits to rates, `(p (1 - p) sd)^2`
//! (`sd`: the members' logit standard deviation); one more execution is a Bernoulli draw of
//! variance `p (1 - p)`, and a Gaussian update gives the variance left after k more.
//!
//! A batch depends only on the seed and the batches before it (training is deterministic
//! whatever the number of threads), which makes a batch the unit of resumption.

use adl_domain::{Domain, derive_seed};
use anyhow::{Result, ensure};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::algorithm1::{Params, stream};

/// Batches when none is given: one spread evenly, three the model chooses.
pub const DEFAULT_BATCHES: usize = 4;

/// Seed streams of active Algorithm 1 (beyond [`crate::algorithm1`]'s).
mod acquire_stream {
    /// Each skill's order of test tasks in the first batch.
    pub const ORDER: u64 = 16;
    /// The seed of the model that chooses batch b.
    pub const TRAIN: u64 = 17;
}

/// How active Algorithm 1 spends its labels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Acquire {
    /// Labelled executions in all (the budget R), fewer than n m trials.
    pub rollouts: u64,
    /// Batches the budget is spent in (at least 2: the first spread evenly).
    pub batches: usize,
    /// Ensemble members of the model that chooses each batch.
    pub ensemble: usize,
    /// Its maximum epochs (`None`: training's default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_epochs: Option<usize>,
}

impl Acquire {
    /// A budget of `rollouts` in `batches`, chosen by the default ensemble.
    pub fn new(rollouts: u64, batches: usize) -> Acquire {
        Acquire {
            rollouts,
            batches,
            ensemble: crate::model::DEFAULT_ENSEMBLE,
            max_epochs: None,
        }
    }

    /// Check the budget against Algorithm 1's parameters.
    pub fn validate(&self, params: &Params) -> Result<()> {
        let grid = params.n as u64 * params.m as u64 * u64::from(params.trials);
        ensure!(
            self.batches >= 2,
            "--batches {} must be at least 2 (the first spread evenly, then at least one the model chooses)",
            self.batches
        );
        ensure!(
            self.rollouts >= self.batches as u64,
            "--acquire {} is fewer rollouts than the {} batches",
            self.rollouts,
            self.batches
        );
        ensure!(
            self.rollouts < grid,
            "--acquire {} labels every one of the n m trials = {grid} executions, which is uniform gen-data: leave --acquire out or lower it",
            self.rollouts
        );
        ensure!(
            params.n >= 2,
            "--acquire needs at least 2 skills (--n), for the model's validation split"
        );
        ensure!(
            (1..=adl_precond::MAX_ENSEMBLE).contains(&self.ensemble),
            "the acquiring model's ensemble must have 1 to {} members",
            adl_precond::MAX_ENSEMBLE
        );
        Ok(())
    }

    /// Labelled executions of batch `b`: the budget cut into `batches` nearly equal parts.
    pub fn batch_rollouts(&self, b: usize) -> u64 {
        let (r, k) = (self.rollouts as u128, self.batches as u128);
        let b = b as u128;
        (r * (b + 1) / k - r * b / k) as u64
    }

    /// The seed of the model that chooses batch `b`.
    pub fn train_seed(params: &Params, b: usize) -> u64 {
        derive_seed(params.seed, &[acquire_stream::TRAIN, b as u64])
    }
}

/// Executions asked of one pair in one batch: trials `first_trial..first_trial + trials` of
/// skill `skill` on test task `task`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Request {
    /// The skill (outer iteration i).
    pub skill: usize,
    /// The test task (index j into S).
    pub task: usize,
    /// Index of the first trial (the trials the pair already has).
    pub first_trial: u32,
    /// Trials asked.
    pub trials: u32,
}

/// A request and its outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Label {
    /// The skill (outer iteration i).
    pub skill: usize,
    /// The test task (index j into S).
    pub task: usize,
    /// Index of the first trial.
    pub first_trial: u32,
    /// Trials executed.
    pub trials: u32,
    /// Successes among them.
    pub successes: u32,
}

impl Label {
    /// `request` executed, with `successes` among its trials.
    pub fn of(request: &Request, successes: u32) -> Label {
        Label {
            skill: request.skill,
            task: request.task,
            first_trial: request.first_trial,
            trials: request.trials,
            successes,
        }
    }
}

/// Trials and successes of every pair so far: entry `i * m + j` for skill i on test task j.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Counts {
    /// Test tasks m (the row length).
    pub m: usize,
    /// Trials of each pair.
    pub trials: Vec<u32>,
    /// Successes of each pair.
    pub successes: Vec<u32>,
}

impl Counts {
    /// No labels for n skills on m test tasks.
    pub fn new(n: usize, m: usize) -> Counts {
        Counts {
            m,
            trials: vec![0; n * m],
            successes: vec![0; n * m],
        }
    }

    /// Add a batch's labels (each must continue its pair's trials).
    pub fn add(&mut self, labels: &[Label]) -> Result<()> {
        for l in labels {
            ensure!(
                l.task < self.m && l.skill * self.m + l.task < self.trials.len(),
                "label of skill {} on test task {} is out of range",
                l.skill,
                l.task
            );
            let k = l.skill * self.m + l.task;
            ensure!(
                l.first_trial == self.trials[k] && l.successes <= l.trials,
                "label of skill {} on test task {}: trials from {} (the pair has {}), {} successes in {}",
                l.skill,
                l.task,
                l.first_trial,
                self.trials[k],
                l.successes,
                l.trials
            );
            self.trials[k] += l.trials;
            self.successes[k] += l.successes;
        }
        Ok(())
    }

    /// Labelled executions in all.
    pub fn total(&self) -> u64 {
        self.trials.iter().map(|&t| u64::from(t)).sum()
    }
}

/// Requests of `budget` trials, at most `max_trials` per pair in all, spread evenly: a round
/// gives every skill in turn one trial on the next of its test tasks (each skill's own order,
/// drawn from `seed`), pairs already at `max_trials` skipped.
pub fn spread_evenly(counts: &Counts, max_trials: u32, budget: u64, seed: u64) -> Vec<Request> {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    let m = counts.m;
    let n = counts.trials.len() / m.max(1);
    let orders: Vec<Vec<usize>> = (0..n)
        .map(|i| {
            let mut order: Vec<usize> = (0..m).collect();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(derive_seed(
                seed,
                &[acquire_stream::ORDER, i as u64],
            ));
            order.shuffle(&mut rng);
            order
        })
        .collect();
    let mut added = vec![0u32; n * m];
    let mut left = budget;
    // After m max_trials rounds every pair is at the cap.
    'rounds: for round in 0..m * max_trials as usize {
        for (i, order) in orders.iter().enumerate() {
            if left == 0 {
                break 'rounds;
            }
            let k = i * m + order[round % m];
            if counts.trials[k] + added[k] < max_trials {
                added[k] += 1;
                left -= 1;
            }
        }
    }
    requests_of(counts, &added)
}

/// The requests that add `added[k]` trials to pair k, in pair order.
fn requests_of(counts: &Counts, added: &[u32]) -> Vec<Request> {
    let m = counts.m;
    added
        .iter()
        .enumerate()
        .filter(|(_, a)| **a > 0)
        .map(|(k, &a)| Request {
            skill: k / m,
            task: k % m,
            first_trial: counts.trials[k],
            trials: a,
        })
        .collect()
}

/// What the model says of one pair: the predicted success `p` and the ensemble members'
/// standard deviation in logits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Belief {
    /// Predicted success probability.
    pub p: f64,
    /// The members' logit standard deviation.
    pub member_sd: f64,
}

/// How much the `k+1`-th execution of a pair in this batch reduces the variance of its success
/// rate: `V_k - V_{k+1}` with `V_k = V a / (a + k V)`, `V = (p (1 - p) sd)^2` the model's
/// variance of the rate (at most `a / 3`, a Beta prior of mean p worth two executions, as
/// unsure as a uniform prior at p = 1/2) and `a = p (1 - p)` one execution's. Decreasing in k.
pub fn trial_value(belief: Belief, k: u32) -> f64 {
    let p = belief.p.clamp(0.0, 1.0);
    let a = p * (1.0 - p);
    let v = (a * belief.member_sd).powi(2).min(a / 3.0);
    if !(a > 0.0 && v > 0.0 && v.is_finite()) {
        return 0.0;
    }
    let left = |k: u32| v * a / (a + f64::from(k) * v);
    left(k) - left(k + 1)
}

/// Requests of `budget` trials: one execution each for the pairs of highest first-execution
/// [`trial_value`] (ties to the lower pair index) among those below `max_trials`;
/// `beliefs[k]` is the model's of pair k. A batch gives a pair at most one execution: a label
/// on another pair teaches the model more than a second one on the same pair (measured: a
/// greedy choice by [`trial_value`] that piled up to `max_trials` on the most disputed pairs
/// did worse on held-out skills than one execution each, and worse than uniform at 6,144).
/// When fewer pairs than `budget` are of positive value, the rest is spread evenly
/// ([`spread_evenly`]).
pub fn choose(
    counts: &Counts,
    beliefs: &[Belief],
    max_trials: u32,
    budget: u64,
    seed: u64,
) -> Vec<Request> {
    let mut order: Vec<(f64, usize)> = beliefs
        .iter()
        .enumerate()
        .filter(|&(k, _)| counts.trials[k] < max_trials)
        .map(|(k, &b)| (trial_value(b, 0), k))
        .filter(|&(v, _)| v > 0.0)
        .collect();
    order.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    let mut added = vec![0u32; counts.trials.len()];
    let taken = order
        .len()
        .min(usize::try_from(budget).unwrap_or(usize::MAX));
    for &(_, k) in &order[..taken] {
        added[k] = 1;
    }
    let left = budget - taken as u64;
    if left == 0 {
        return requests_of(counts, &added);
    }
    let mut so_far = counts.clone();
    so_far
        .trials
        .iter_mut()
        .zip(&added)
        .for_each(|(t, a)| *t += a);
    let rest = spread_evenly(&so_far, max_trials, left, seed);
    merge_requests(counts, &added, &rest)
}

/// `added` plus the requests `rest` (made on top of it), as one request per pair.
fn merge_requests(counts: &Counts, added: &[u32], rest: &[Request]) -> Vec<Request> {
    let mut all = added.to_vec();
    for r in rest {
        all[r.skill * counts.m + r.task] += r.trials;
    }
    requests_of(counts, &all)
}

/// Execute `requests` (in parallel; the result in their order): trial t of skill i on test
/// task j with the execution noise of uniform Algorithm 1's same trial.
pub fn execute<D: Domain>(
    domain: &D,
    params: &Params,
    skills: &[D::Skill],
    test_tasks: &[D::Task],
    requests: &[Request],
) -> Vec<Label> {
    requests
        .par_iter()
        .map(|r| {
            let successes = (r.first_trial..r.first_trial + r.trials)
                .map(|t| {
                    let seed = derive_seed(
                        params.seed,
                        &[
                            stream::EVALUATE,
                            r.skill as u64,
                            r.task as u64,
                            u64::from(t),
                        ],
                    );
                    u32::from(domain.execute(&skills[r.skill], &test_tasks[r.task], seed))
                })
                .sum();
            Label::of(r, successes)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm1::{TaskEntry, evaluate, iteration, sample_test_tasks};
    use adl_domain::toy::Toy;

    fn params() -> Params {
        Params {
            m: 5,
            n: 4,
            trials: 3,
            seed: 7,
        }
    }

    #[test]
    fn budgets_and_parameters_are_checked() {
        let p = params();
        assert!(Acquire::new(59, 4).validate(&p).is_ok());
        assert!(Acquire::new(60, 4).validate(&p).is_err(), "the whole grid");
        assert!(Acquire::new(10, 1).validate(&p).is_err(), "one batch");
        assert!(
            Acquire::new(3, 4).validate(&p).is_err(),
            "fewer than batches"
        );
        assert!(Acquire::new(5, 2).validate(&Params { n: 1, ..p }).is_err());
        let a = Acquire::new(10, 4);
        let parts: Vec<u64> = (0..4).map(|b| a.batch_rollouts(b)).collect();
        assert_eq!(parts, vec![2, 3, 2, 3]);
        assert_eq!(parts.iter().sum::<u64>(), 10);
    }

    #[test]
    fn the_even_spread_gives_each_skill_its_turn_and_respects_the_trial_cap() {
        let counts = Counts::new(4, 5);
        let r = spread_evenly(&counts, 3, 10, 1);
        let per_skill: Vec<u32> = (0..4)
            .map(|i| r.iter().filter(|q| q.skill == i).map(|q| q.trials).sum())
            .collect();
        assert_eq!(per_skill, vec![3, 3, 2, 2]);
        assert!(r.iter().all(|q| q.trials == 1 && q.first_trial == 0));
        // The whole grid but one execution: every pair at the cap but one.
        let r = spread_evenly(&counts, 3, 59, 1);
        let mut c = counts.clone();
        c.add(&r.iter().map(|q| Label::of(q, 0)).collect::<Vec<_>>())
            .unwrap();
        assert_eq!(c.total(), 59);
        assert!(c.trials.iter().all(|&t| t <= 3));
        assert_eq!(c.trials.iter().filter(|&&t| t == 2).count(), 1);
        // Another seed, another order.
        assert_ne!(
            spread_evenly(&counts, 3, 10, 1),
            spread_evenly(&counts, 3, 10, 2)
        );
    }

    #[test]
    fn a_trial_is_worth_most_where_the_ensemble_disagrees_and_less_each_time() {
        let sure = Belief {
            p: 0.5,
            member_sd: 0.05,
        };
        let unsure = Belief {
            p: 0.5,
            member_sd: 1.0,
        };
        assert!(trial_value(unsure, 0) > trial_value(sure, 0));
        assert!(trial_value(unsure, 0) > trial_value(unsure, 1));
        assert!(trial_value(unsure, 1) > trial_value(unsure, 5));
        // A rate the model puts at 0 or 1 with no disagreement tells nothing.
        assert_eq!(
            trial_value(
                Belief {
                    p: 1.0,
                    member_sd: 1.0
                },
                0
            ),
            0.0
        );
        assert_eq!(
            trial_value(
                Belief {
                    p: 0.3,
                    member_sd: 0.0
                },
                0
            ),
            0.0
        );
        // The variance left after k more is V a / (a + k V); all of it is spent eventually.
        // No rate is less known than under a uniform prior: beyond it, disagreement adds nothing.
        let very = |sd: f64| {
            trial_value(
                Belief {
                    p: 0.5,
                    member_sd: sd,
                },
                0,
            )
        };
        assert_eq!(very(5.0), very(50.0));
        let (p, sd): (f64, f64) = (0.3, 0.8);
        let v = (p * (1.0 - p) * sd).powi(2);
        let spent: f64 = (0..10_000)
            .map(|k| trial_value(Belief { p, member_sd: sd }, k))
            .sum();
        assert!((spent - v).abs() < 1e-3 * v, "{spent} vs {v}");
    }

    #[test]
    fn choosing_goes_to_the_unsure_pairs_and_never_past_the_cap() {
        let mut counts = Counts::new(2, 3);
        counts
            .add(&[Label {
                skill: 0,
                task: 0,
                first_trial: 0,
                trials: 2,
                successes: 1,
            }])
            .unwrap();
        let beliefs = [
            Belief {
                p: 0.5,
                member_sd: 2.0,
            },
            Belief {
                p: 0.5,
                member_sd: 0.1,
            },
            Belief {
                p: 0.5,
                member_sd: 1.0,
            },
            Belief {
                p: 0.99,
                member_sd: 0.0,
            },
            Belief {
                p: 0.5,
                member_sd: 0.1,
            },
            Belief {
                p: 0.5,
                member_sd: 0.1,
            },
        ];
        let r = choose(&counts, &beliefs, 3, 3, 1);
        let mut c = counts.clone();
        c.add(&r.iter().map(|q| Label::of(q, 0)).collect::<Vec<_>>())
            .unwrap();
        // The two disputed pairs first, then the first of the equally sure ones; one each.
        assert_eq!(c.trials, vec![3, 1, 1, 0, 0, 0]);
        let r = choose(&counts, &beliefs, 2, 3, 1);
        assert!(
            r.iter().all(|q| q.skill * 3 + q.task != 0),
            "pair 0 is at the cap"
        );
        // A budget beyond the pairs of positive value is spread over the rest, to the cap.
        let r = choose(&counts, &beliefs, 3, 16, 1);
        let mut c = counts.clone();
        c.add(&r.iter().map(|q| Label::of(q, 0)).collect::<Vec<_>>())
            .unwrap();
        assert_eq!(c.total(), 18);
        assert!(c.trials.iter().all(|&t| t == 3));
        assert_eq!(
            r.len(),
            r.iter()
                .map(|q| (q.skill, q.task))
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        );
    }

    #[test]
    fn labels_are_the_first_trials_of_uniform_algorithm_1s_pairs() {
        let p = params();
        let toy = Toy::default();
        let s: Vec<TaskEntry<[u8; 2]>> = sample_test_tasks(&toy, &p);
        let uniform = iteration(&toy, &p, &s, 2);
        let tasks: Vec<[u8; 2]> = s.iter().map(|e| e.task).collect();
        let skills = [uniform.skill; 3];
        // Trials `first..first + trials` of skill 2 on test task 3.
        let run = |first_trial: u32, trials: u32| {
            execute(
                &toy,
                &p,
                &skills,
                &tasks,
                &[Request {
                    skill: 2,
                    task: 3,
                    first_trial,
                    trials,
                }],
            )[0]
        };
        let all = [run(0, 3)];
        assert_eq!(all[0].successes, uniform.successes[3]);
        // In two requests, the same outcomes.
        let (first, rest) = ([run(0, 1)], [run(1, 2)]);
        assert_eq!(first[0].successes + rest[0].successes, uniform.successes[3]);
        assert_eq!(
            first[0].successes,
            evaluate(
                &toy,
                &uniform.skill,
                &tasks[3],
                1,
                p.seed,
                &[stream::EVALUATE, 2, 3]
            )
        );
    }
}

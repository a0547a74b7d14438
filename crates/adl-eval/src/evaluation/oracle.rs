//! The oracle's measurements: the success rate of every pool skill and every sequence task's
//! skill on every (later) task of its sequence, measured in the simulator with rollouts of
//! their own noise stream, and screened (a pair whose first outcomes agree keeps their rate).
//! The oracle plans ADL on these rates ([`Rates::tables`]) instead of the model's predictions.

use std::sync::atomic::{AtomicU64, Ordering};

use adl_domain::{Domain, derive_seed};
use rayon::prelude::*;

use super::config::EvaluationConfig;
use super::sequences::Sequence;
use super::skills::TaskSkills;
use super::stream;
use crate::tables::Tables;
use adl_domain::Progress;

/// Success rates of one sequence measured in the simulator for the oracle:
/// `pool[p][i]` of pool skill p on task i, `seq[j][i]` of the skill learned on task j on task i
/// (j < i; 0 otherwise).
pub(crate) struct Rates {
    /// `pool[p][i]`.
    pub pool: Vec<Vec<f64>>,
    /// `seq[j][i]`.
    pub seq: Vec<Vec<f64>>,
}

impl Rates {
    fn zeros(pool: usize, n: usize) -> Rates {
        Rates {
            pool: vec![vec![0.0; n]; pool],
            seq: vec![vec![0.0; n]; n],
        }
    }

    /// The measured rate of pool skill `p` on task `i`.
    pub fn pool_rate(&self, p: usize, i: usize) -> Option<f64> {
        self.pool.get(p)?.get(i).copied()
    }

    /// The measured rate on task `i` of the skill learned on task `j` (measured for j < i).
    pub fn learned_rate(&self, j: usize, i: usize) -> Option<f64> {
        if j < i {
            self.seq.get(j)?.get(i).copied()
        } else {
            None
        }
    }

    /// The oracle's tables at level k: `model` (level k's tables from the model: ids, costs,
    /// library names) with the measured rates of the level's library and of the sequence's
    /// skills in place of the predictions.
    pub fn tables(&self, k: usize, model: &Tables) -> Tables {
        Tables {
            pre: self.pool[..k].to_vec(),
            transfer: self.seq.clone(),
            ..model.clone()
        }
    }
}

/// One sequence's measurement: the screened rates the oracle plans on, the unscreened ones
/// when [`super::ORACLE_FULL`] runs too, and the work it took.
pub(crate) struct Measured {
    /// The rates the oracle plans on.
    pub screened: Rates,
    /// Every pair over all its rollouts, when [`super::ORACLE_FULL`] runs.
    pub full: Option<Rates>,
    /// Pairs measured.
    pub pairs: usize,
    /// Rollouts run.
    pub rollouts: usize,
    /// Rollouts the screened rates read.
    pub screened_rollouts: usize,
}

/// The rollouts of one pair to run and the rates they give: `outcomes` is rollout t's
/// success for t = 0, 1, ... (each its own noise draw), of which the screen looks at the
/// first `screen`; returns (screened rate, rollouts the screened rate used).
///
/// A pair whose `screen` outcomes agree keeps their rate (0 or 1); one whose outcomes
/// disagree is measured over all `rollouts`. `screen` 0 or at least `rollouts` is no screen.
fn screened_rate(
    outcomes: &mut dyn FnMut(usize) -> bool,
    screen: usize,
    rollouts: usize,
) -> (f64, usize) {
    let screen = if screen == 0 {
        rollouts
    } else {
        screen.min(rollouts)
    };
    let ok = (0..screen).filter(|&t| outcomes(t)).count();
    if ok == 0 || ok == screen {
        return (ok as f64 / screen as f64, screen);
    }
    let ok = ok + (screen..rollouts).filter(|&t| outcomes(t)).count();
    (ok as f64 / rollouts as f64, rollouts)
}

/// Measure, for every sequence, the success rate of each pool skill and each learned skill on
/// each (later) task with up to `config.oracle_rollouts` rollouts of their own noise stream,
/// screened by `config.oracle_screen` (and, with `full`, unscreened too, from the same
/// rollouts: the screened rate then reads a prefix of the unscreened one's outcomes).
pub(crate) fn measure<D: Domain>(
    domain: &D,
    sequences: &[Sequence<D>],
    skills: &TaskSkills<D>,
    config: &EvaluationConfig,
    full: bool,
    on_progress: &Progress<'_>,
) -> Vec<Measured> {
    let n = config.n_tasks;
    // (sequence, source, task): source p < pool size is pool skill p, pool size + j is task j's.
    let jobs: Vec<(usize, usize, usize)> = sequences
        .iter()
        .enumerate()
        .filter(|(s, _)| config.is_active(*s))
        .flat_map(|(s, seq)| {
            let pool = seq.pool_skills.len();
            (0..pool + n).flat_map(move |src| {
                let first = if src < pool { 0 } else { src - pool + 1 };
                (first..n).map(move |i| (s, src, i))
            })
        })
        .collect();
    let total = jobs.len() as u64;
    let done = AtomicU64::new(0);
    let r = config.oracle_rollouts;
    // Per pair: (screened rate, unscreened rate when asked, rollouts run, rollouts screened).
    let rates: Vec<(f64, Option<f64>, usize, usize)> = jobs
        .par_iter()
        .map(|&(s, src, i)| {
            let seq = &sequences[s];
            let pool = seq.pool_skills.len();
            let skill = if src < pool {
                &seq.pool_skills[src]
            } else {
                skills.get(s, src - pool)
            };
            let run = |t: usize| {
                domain.execute(
                    skill,
                    &seq.tasks[i].task,
                    derive_seed(
                        config.seed,
                        &[
                            stream::ORACLE_MEASURE,
                            s as u64,
                            src as u64,
                            i as u64,
                            t as u64,
                        ],
                    ),
                )
            };
            let out = if full {
                let outcomes: Vec<bool> = (0..r).map(run).collect();
                let (screened, used) = screened_rate(&mut |t| outcomes[t], config.oracle_screen, r);
                let ok = outcomes.iter().filter(|&&o| o).count();
                (screened, Some(ok as f64 / r as f64), r, used)
            } else {
                let (screened, used) = screened_rate(&mut |t| run(t), config.oracle_screen, r);
                (screened, None, used, used)
            };
            on_progress(
                "measure success rates (oracle)",
                done.fetch_add(1, Ordering::Relaxed) + 1,
                total,
            );
            out
        })
        .collect();
    let mut out: Vec<Measured> = sequences
        .iter()
        .map(|seq| Measured {
            screened: Rates::zeros(seq.pool_skills.len(), n),
            full: full.then(|| Rates::zeros(seq.pool_skills.len(), n)),
            pairs: 0,
            rollouts: 0,
            screened_rollouts: 0,
        })
        .collect();
    for (&(s, src, i), (screened, unscreened, run, used)) in jobs.iter().zip(rates) {
        let m = &mut out[s];
        m.pairs += 1;
        m.rollouts += run;
        m.screened_rollouts += used;
        let pool = m.screened.pool.len();
        let set = |rates: &mut Rates, v: f64| {
            if src < pool {
                rates.pool[src][i] = v;
            } else {
                rates.seq[src - pool][i] = v;
            }
        };
        set(&mut m.screened, screened);
        if let (Some(f), Some(v)) = (m.full.as_mut(), unscreened) {
            set(f, v);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_screen_stops_a_pair_whose_first_outcomes_agree() {
        let run = |f: &dyn Fn(usize) -> bool, screen: usize, rollouts: usize| {
            let mut asked = Vec::new();
            let got = screened_rate(
                &mut |t| {
                    asked.push(t);
                    f(t)
                },
                screen,
                rollouts,
            );
            (got, asked)
        };
        // Agreeing screens stop after `screen` rollouts, asked in order.
        assert_eq!(run(&|_| false, 5, 20), ((0.0, 5), (0..5).collect()));
        assert_eq!(run(&|_| true, 5, 20), ((1.0, 5), (0..5).collect()));
        // A screen that disagrees measures every rollout: t = 0, 3, ..., 18 succeed.
        assert_eq!(
            run(&|t| t % 3 == 0, 5, 20),
            ((7.0 / 20.0, 20), (0..20).collect())
        );
        // Successes after the screen are not seen: that is the screen's bet.
        assert_eq!(run(&|t| t >= 5, 5, 20).0, (0.0, 5));
        // No screen (0, or at least the rollouts): every rollout.
        assert_eq!(run(&|t| t >= 5, 0, 20).0, (15.0 / 20.0, 20));
        assert_eq!(run(&|t| t >= 5, 20, 20).0, (15.0 / 20.0, 20));
        assert_eq!(run(&|t| t >= 5, 30, 20).0, (15.0 / 20.0, 20));
    }
}

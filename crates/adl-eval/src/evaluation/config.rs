//! The evaluation's settings, the names of the policies it runs besides the planner's, and
//! how those names resolve into what runs ([`Policies`]).

use adl_data::gen_data::Shard;
use adl_planner::{Costs, Policy};
use anyhow::{Result, ensure};
use serde::{Deserialize, Serialize};

use crate::beliefs::UpdatePrior;
use crate::session::{REPLAN, REPLAN_FREE_ORDER};

/// Policy name of the oracle reference: ADL planned on success probabilities measured in the
/// simulator instead of the model's predictions, then executed like every other plan.
pub const ORACLE: &str = "adl-oracle";

/// Policy name of the oracle measured without screening: every (skill, task) pair over all
/// `oracle_rollouts` rollouts, whatever `oracle_screen` says. The check of the screened oracle:
/// run beside [`ORACLE`], both see the same rollouts (the screened one a prefix of them).
pub const ORACLE_FULL: &str = "adl-oracle-full";

/// Prefix of the policy name of ADL planned at a quantile of each prediction:
/// `adl-quantile:0.25` plans on `sigmoid(logit(p) + z sd)`, `z` the quantile of the standard
/// normal and `sd` the prediction's spread ([`crate::tables::Tables::at_quantile`]); a plan
/// cautious (below 0.5) or bold (above) about acts, made once and followed.
pub const QUANTILE_PREFIX: &str = "adl-quantile:";

/// Policy name of receding-horizon ADL whose estimates never move (re-planned as the library
/// grows, with the model's predictions throughout).
pub const REPLAN_FIXED: &str = "adl-replan-fixed";

/// Settings of the evaluation (no defaults here: the commands resolve them, each in one
/// place).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationConfig {
    /// Numbers of pre-trained skills to compare.
    pub pretrained_levels: Vec<usize>,
    /// Random task sequences per level.
    pub sequences: usize,
    /// Tasks per sequence (the paper's 20).
    pub n_tasks: usize,
    /// Costs (the paper's: [`Costs::PAPER`]).
    pub costs: Costs,
    /// Policies to compare, by name: the planner's (`adl`, `ad`, `cba:0.5`, ...), the oracle
    /// ([`ORACLE`], [`ORACLE_FULL`]), and the re-planning ones of [`crate::session`]
    /// (`adl-replan`, `adl-replan-free-order`, and [`REPLAN_FIXED`], which re-plans with the
    /// library as it grows but never updates the estimates).
    pub policies: Vec<String>,
    /// Rollouts per (skill, task) pair that measure the oracle's success probabilities (the
    /// most a pair gets when `oracle_screen` is set).
    pub oracle_rollouts: usize,
    /// The oracle's screen (0 turns it off): every pair first gets this many rollouts, and only
    /// a pair whose outcomes disagree (some success, some failure) gets the rest of
    /// `oracle_rollouts`. A pair that failed (or succeeded) every screening rollout keeps that
    /// rate, 0 (or 1). See the crate README for why and for the check against the unscreened
    /// oracle ([`ORACLE_FULL`]).
    #[serde(default)]
    pub oracle_screen: usize,
    /// CBA thresholds to grid-search (may be empty): CBA(θ) is also run for each θ here, on
    /// the same sequences, and [`crate::evaluation::EvaluationReport::cba_grid`] names the best.
    #[serde(default)]
    pub cba_grid: Vec<f64>,
    /// Base seed.
    pub seed: u64,
    /// The prior of the re-planning policies' update from outcomes ([`crate::beliefs`]); the
    /// commands read it from the model's `metrics.json`.
    #[serde(default = "default_update")]
    pub update: UpdatePrior,
    /// How the world of the evaluation differs from the one that trained the model, if it does
    /// (written as the user wrote it: `noise=0.0045`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shift: Option<adl_domain::Shift>,
    /// Evaluate only the sequences of this shard (sequence s when `s % count == index`); the
    /// shards' reports are joined by [`crate::evaluation::merge_shards`] into the whole run's,
    /// byte for byte.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

fn default_update() -> UpdatePrior {
    UpdatePrior::DEFAULT
}

impl EvaluationConfig {
    /// Check the settings; a message names the field.
    pub fn check(&self) -> Result<()> {
        ensure!(self.sequences > 0, "sequences: must be at least 1");
        ensure!(self.n_tasks > 0, "n_tasks: must be at least 1");
        ensure!(
            !self.pretrained_levels.is_empty(),
            "pretrained_levels: needs at least one level"
        );
        for &theta in &self.cba_grid {
            ensure!(
                (0.0..=1.0).contains(&theta),
                "cba_grid: {theta} is not a threshold in [0, 1]"
            );
        }
        ensure!(
            !self.policies.iter().any(|p| is_oracle(p)) || self.oracle_rollouts > 0,
            "oracle_rollouts: must be at least 1 when the oracle runs"
        );
        Ok(())
    }

    /// The largest pretraining level (the size of every sequence's pretraining pool).
    pub fn max_level(&self) -> usize {
        self.pretrained_levels.iter().copied().max().unwrap_or(0)
    }

    /// Whether sequence `s` is evaluated by this run (all, or the shard's).
    pub fn is_active(&self, s: usize) -> bool {
        self.shard.is_none_or(|shard| shard.contains(s))
    }
}

/// The cost settings of the paper's sensitivity study: `c_demo` in {100, 200, 400} and `c_hum`
/// in {50, 100, 200}, the other costs at the paper's values ([`Costs::PAPER`]); the paper's
/// own setting once, first.
pub fn cost_sweep() -> Vec<Costs> {
    let paper = Costs::PAPER;
    let mut out = vec![paper];
    for demo in [100.0, 400.0] {
        out.push(Costs { demo, ..paper });
    }
    for hum in [50.0, 200.0] {
        out.push(Costs { hum, ..paper });
    }
    out
}

/// Policy name of CBA with threshold `theta`, as the planner parses it.
pub fn cba_name(theta: f64) -> String {
    format!("cba:{theta}")
}

/// Whether `name` is an oracle's.
pub(crate) fn is_oracle(name: &str) -> bool {
    name == ORACLE || name == ORACLE_FULL
}

/// The session policy and update of a re-planning evaluation policy, if `name` is one.
pub(crate) fn replanning(
    name: &str,
    update: UpdatePrior,
) -> Option<(&'static str, Option<UpdatePrior>)> {
    match name {
        REPLAN => Some((REPLAN, Some(update))),
        REPLAN_FREE_ORDER => Some((REPLAN_FREE_ORDER, Some(update))),
        REPLAN_FIXED => Some((REPLAN, None)),
        _ => None,
    }
}

/// How one evaluation policy runs.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Runs {
    /// A planner's policy, planned once on the model's tables.
    Planned(Policy),
    /// An oracle: ADL planned on measured rates (the unscreened ones with `full`).
    Oracle {
        /// Planned on the unscreened rates.
        full: bool,
    },
    /// A re-planning session with this session policy and update.
    Replanning(&'static str, Option<UpdatePrior>),
    /// ADL planned once on the tables at this quantile of each prediction.
    Quantile(f64),
}

/// The policies an evaluation runs, in the order of its reports: the compared ones, then the
/// CBA grid's thresholds not among them.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Policies {
    /// Each policy's name and how it runs.
    pub runs: Vec<(String, Runs)>,
}

impl Policies {
    /// The policies of `config` (checked: an unknown name is an error).
    pub fn of(config: &EvaluationConfig) -> Result<Policies> {
        let mut names = config.policies.clone();
        for &theta in &config.cba_grid {
            let name = cba_name(theta);
            if !names.contains(&name) {
                names.push(name);
            }
        }
        let runs = names
            .into_iter()
            .map(|name| {
                let runs = if is_oracle(&name) {
                    Runs::Oracle {
                        full: name == ORACLE_FULL,
                    }
                } else if let Some(q) = name.strip_prefix(QUANTILE_PREFIX) {
                    let q: f64 = q.parse().ok().filter(|q| *q > 0.0 && *q < 1.0).ok_or_else(|| {
                        anyhow::anyhow!(
                            "policy {name:?}: the quantile must be a number in (0, 1), as in {QUANTILE_PREFIX}0.25"
                        )
                    })?;
                    Runs::Quantile(q)
                } else if let Some((policy, update)) = replanning(&name, config.update) {
                    Runs::Replanning(policy, update)
                } else {
                    Runs::Planned(name.parse::<Policy>().map_err(|e| anyhow::anyhow!("{e}"))?)
                };
                Ok((name, runs))
            })
            .collect::<Result<_>>()?;
        Ok(Policies { runs })
    }

    /// Whether an oracle runs.
    pub fn oracle(&self) -> bool {
        self.runs
            .iter()
            .any(|(_, r)| matches!(r, Runs::Oracle { .. }))
    }

    /// Whether the unscreened oracle runs.
    pub fn full_oracle(&self) -> bool {
        self.runs
            .iter()
            .any(|(_, r)| matches!(r, Runs::Oracle { full: true }))
    }
}

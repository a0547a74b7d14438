//! Evaluation: plans built from the precondition model, executed in the domain's simulator.
//!
//! This reproduces the paper's block-insertion experiment (total cost of 20 tasks against the
//! number of pre-trained skills). For each of `sequences` random task sequences and each
//! pretraining level k:
//!
//! 1. the robot's library holds the skills learned on the first k tasks of a pretraining pool
//!    sampled from D (levels are nested, so a higher level only adds skills);
//! 2. the precondition model fills the planning tables: `rho_pre(i)` is the best predicted
//!    success of a pretrained skill on task i, and `T[j][i]` the predicted success on task i of
//!    the skill a demonstration on task j would teach;
//! 3. every policy plans on those tables;
//! 4. each plan is executed in the simulator: a learn runs the skill learner on the task (and
//!    costs `demo`), a delegate costs `hum`, an act runs the chosen skill once with fresh
//!    execution noise and costs `rob`, plus `fail` when it fails.
//!
//! Comparisons are paired: all policies and levels see the same sequences, a task learned by two
//! policies yields the same skill, and acting on task i of a sequence draws the same execution
//! noise whatever the policy, so differences between policies come from their decisions alone.
//! Generic over [`Domain`]: a second domain is evaluated by the same code.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::OnceLock;

use adl_data::gen_data::Shard;
use adl_domain::{Domain, derive_seed};
use adl_planner::{Action, Costs, PRETRAINED, Plan, Policy, Problem, SolverOptions, plan};
use adl_precond::Predictor;
use anyhow::{Context, Result, bail, ensure};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use adl_data::algorithm1::TaskEntry;

use crate::beliefs::UpdatePrior;
use crate::plan::{best_source, model_tables, position_id, problem_from_features};
use crate::session::{REPLAN, REPLAN_FREE_ORDER, Session, Tables};

/// Seed streams of the evaluation.
mod stream {
    pub const PRETRAIN_TASK: u64 = 10;
    pub const PRETRAIN_LEARN: u64 = 11;
    pub const SEQUENCE_TASK: u64 = 12;
    pub const SEQUENCE_LEARN: u64 = 13;
    pub const EXECUTE: u64 = 14;
    pub const ORACLE_MEASURE: u64 = 15;
}

/// Policy name of the oracle reference: ADL planned on success probabilities measured in the
/// simulator instead of the model's predictions, then executed like every other plan.
pub const ORACLE: &str = "adl-oracle";

/// Policy name of the oracle measured without screening: every (skill, task) pair over all
/// `oracle_rollouts` rollouts, whatever `oracle_screen` says. The check of the screened oracle:
/// run beside [`ORACLE`], both see the same rollouts (the screened one a prefix of them).
pub const ORACLE_FULL: &str = "adl-oracle-full";

/// Policy name of receding-horizon ADL whose estimates never move (re-planned as the library
/// grows, with the model's predictions throughout).
pub const REPLAN_FIXED: &str = "adl-replan-fixed";

/// The session policy and update of a re-planning evaluation policy, if `name` is one.
fn replanning(name: &str, update: UpdatePrior) -> Option<(&'static str, Option<UpdatePrior>)> {
    match name {
        REPLAN => Some((REPLAN, Some(update))),
        REPLAN_FREE_ORDER => Some((REPLAN_FREE_ORDER, Some(update))),
        REPLAN_FIXED => Some((REPLAN, None)),
        _ => None,
    }
}

/// Settings of the evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationConfig {
    /// Numbers of pre-trained skills to compare (default 0, 2, 4, 6, 8, 10).
    pub pretrained_levels: Vec<usize>,
    /// Random task sequences per level (default 28).
    pub sequences: usize,
    /// Tasks per sequence (default 20, as in the paper).
    pub n_tasks: usize,
    /// Costs (default the paper's: rob 10, hum 100, fail 100, demo 200).
    pub costs: Costs,
    /// Policies to compare, by name (default adl, ad, cba:0.5, cba:0.2, alm, adl-replan,
    /// adl-oracle): the planner's, the oracle, and the re-planning ones of
    /// [`crate::session`] (`adl-replan`, `adl-replan-free-order`, and `adl-replan-fixed`, which
    /// re-plans with the library as it grows but never updates the estimates).
    pub policies: Vec<String>,
    /// Rollouts per (skill, task) pair that measure the oracle's success probabilities
    /// (default 20; the most a pair gets when `oracle_screen` is set).
    pub oracle_rollouts: usize,
    /// The oracle's screen (default 5; 0 turns it off): every pair first gets this many
    /// rollouts, and only a pair whose outcomes disagree (some success, some failure) gets the
    /// rest of `oracle_rollouts`. A pair that failed (or succeeded) every screening rollout keeps
    /// that rate, 0 (or 1). See the crate README for why and for the check against the
    /// unscreened oracle ([`ORACLE_FULL`]).
    #[serde(default)]
    pub oracle_screen: usize,
    /// CBA thresholds to grid-search (default none): CBA(θ) is also run for each θ here, on
    /// the same sequences, and [`EvaluationReport::cba_grid`] names the best.
    #[serde(default)]
    pub cba_grid: Vec<f64>,
    /// Base seed.
    pub seed: u64,
    /// The prior of the re-planning policies' update from outcomes ([`crate::beliefs`]); the
    /// commands read it from the model's `metrics.json`.
    #[serde(default = "default_update")]
    pub update: UpdatePrior,
    /// How the world of the evaluation differs from the one that trained the model (as the
    /// user named it: `noise=0.0045`), if it does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shift: Option<adl_domain::Shift>,
    /// Evaluate only the sequences of this shard (sequence s when `s % count == index`); the
    /// shards' reports are joined by [`merge_shards`] into the whole run's, byte for byte.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

fn default_update() -> UpdatePrior {
    UpdatePrior::DEFAULT
}

impl Default for EvaluationConfig {
    fn default() -> Self {
        Self {
            pretrained_levels: vec![0, 2, 4, 6, 8, 10],
            sequences: 60,
            n_tasks: 20,
            costs: Costs {
                rob: 10.0,
                hum: 100.0,
                fail: 100.0,
                demo: 200.0,
            },
            policies: ["adl", "ad", "cba:0.5", "cba:0.2", "alm", REPLAN, ORACLE]
                .map(String::from)
                .to_vec(),
            oracle_rollouts: 20,
            oracle_screen: 5,
            cba_grid: Vec::new(),
            seed: 1,
            update: UpdatePrior::DEFAULT,
            shift: None,
            shard: None,
        }
    }
}

/// The outcome of executing one plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Execution {
    /// Sequence index.
    pub sequence: usize,
    /// Number of pre-trained skills.
    pub pretrained: usize,
    /// Policy name.
    pub policy: String,
    /// The plan's expected cost under the model's tables.
    pub expected_cost: f64,
    /// The cost realised in the simulator.
    pub realised_cost: f64,
    /// Demonstrations asked for.
    pub demos: usize,
    /// Tasks delegated.
    pub delegations: usize,
    /// Tasks the robot attempted.
    pub attempts: usize,
    /// Attempts that failed (each cost a human fix).
    pub failures: usize,
}

/// One task of an executed plan, as the viewer's timeline shows it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceStep {
    /// The task's position in its sequence (0-based).
    pub index: usize,
    /// What the policy chose.
    pub action: Action,
    /// For `act`: the skill acted with, `pretrained:<pool task id>` or the position id
    /// (`NN:<task id>`) of the sequence task it was learned on; `None` for an empty library.
    pub skill: Option<String>,
    /// For `act`: the success the policy counted on (the model's prediction; the oracle's
    /// measured rate; a re-planning policy's estimate at that moment).
    pub predicted: Option<f64>,
    /// For `act`: the skill's success rate on this task measured by the oracle's rollouts
    /// (when the oracle ran and measured that pair).
    pub measured: Option<f64>,
    /// For `act`: whether it succeeded.
    pub success: Option<bool>,
    /// What the task cost.
    pub cost: f64,
    /// The running cost of the sequence after this task.
    pub total: f64,
}

/// The tasks of one executed plan in the order they were done.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecutionTrace {
    /// Number of pre-trained skills.
    pub pretrained: usize,
    /// Policy name.
    pub policy: String,
    /// Every task, in the order of execution; the last step's `total` is the execution's
    /// realised cost.
    pub steps: Vec<TraceStep>,
}

/// One sequence of an evaluation as the viewer shows it: its tasks, the model's and the
/// simulator's success tables, and every executed plan task by task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceTrace {
    /// Sequence index.
    pub sequence: usize,
    /// The tasks' ids in the domain, in sequence order.
    pub tasks: Vec<String>,
    /// The pretraining pool's task ids (level k pre-trains the first k).
    pub pool: Vec<String>,
    /// `model_pool[p][i]`: the model's predicted success of pool skill p on task i.
    pub model_pool: Vec<Vec<f64>>,
    /// `model_transfer[j][i]`: the model's predicted success on task i of the skill learned on
    /// task j (the diagonal 0).
    pub model_transfer: Vec<Vec<f64>>,
    /// The oracle's measured `model_pool` (when the oracle ran; the rates it planned on, so a
    /// pair its screen stopped holds the 0 or 1 of its screening rollouts).
    pub measured_pool: Option<Vec<Vec<f64>>>,
    /// The oracle's measured `model_transfer`, for j < i (0 elsewhere: not measured).
    pub measured_transfer: Option<Vec<Vec<f64>>>,
    /// Every plan executed on this sequence, by level then policy (the order of
    /// [`EvaluationReport::executions`]).
    pub executions: Vec<ExecutionTrace>,
}

/// What a figure's `trace.json` holds: the evaluation's settings and each sequence task by task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationTrace {
    /// The settings (those of `report.json`).
    pub config: EvaluationConfig,
    /// The sequences, in order.
    pub sequences: Vec<SequenceTrace>,
}

/// Mean figures of one policy at one pretraining level, over the sequences.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Number of pre-trained skills.
    pub pretrained: usize,
    /// Policy name.
    pub policy: String,
    /// Number of sequences averaged.
    pub sequences: usize,
    /// Mean realised total cost.
    pub mean_cost: f64,
    /// Standard error of the mean realised cost.
    pub sem_cost: f64,
    /// 95 % confidence interval of the mean realised cost (Student's t), low end.
    pub ci95_low: f64,
    /// The high end.
    pub ci95_high: f64,
    /// Mean over sequences of this policy's realised cost minus ADL's on the same sequence
    /// (paired; empty for ADL itself or when ADL was not run).
    pub diff_vs_adl: Option<f64>,
    /// 95 % confidence interval of that paired difference, low end.
    pub diff_ci95_low: Option<f64>,
    /// The high end.
    pub diff_ci95_high: Option<f64>,
    /// Mean expected total cost (model tables).
    pub mean_expected_cost: f64,
    /// Mean demonstrations per sequence.
    pub mean_demos: f64,
    /// Mean delegations per sequence.
    pub mean_delegations: f64,
    /// Mean failed attempts per sequence.
    pub mean_failures: f64,
}

/// Everything the evaluation produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationReport {
    /// The settings.
    pub config: EvaluationConfig,
    /// Mean figures, by level then policy (the figure's data).
    pub points: Vec<Point>,
    /// Every executed plan.
    pub executions: Vec<Execution>,
    /// The CBA threshold grid search, when [`EvaluationConfig::cba_grid`] is not empty.
    pub cba_grid: Option<CbaGrid>,
    /// What each re-planning policy recovers at each level (when one ran beside ADL).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub replan: Vec<ReplanGain>,
    /// Each evaluated sequence task by task, in sequence order (what `view figure` shows; the
    /// figure writes it to `trace.json`, beside a `report.json` without it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trace: Vec<SequenceTrace>,
    /// The simulator work of each sequence: skills learned, oracle rollouts (shared by every
    /// cost setting of a cost study, so the same in each of its reports).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub work: Vec<SequenceWork>,
}

/// The simulator work one sequence of an evaluation took.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SequenceWork {
    /// Sequence index.
    pub sequence: usize,
    /// Skills learned (pretraining pool and sequence tasks; each at most once, whichever
    /// policies, levels and cost settings use it).
    pub learns: usize,
    /// (skill, task) pairs the oracle measured.
    pub oracle_pairs: usize,
    /// Rollouts the oracle ran on them (all `oracle_rollouts` per pair when the unscreened
    /// oracle ran too).
    pub oracle_rollouts: usize,
    /// Of those, the rollouts the screened oracle's rates read.
    pub oracle_screened_rollouts: usize,
}

impl EvaluationReport {
    /// The work summed over the sequences (`sequence`: how many).
    pub fn total_work(&self) -> SequenceWork {
        self.work.iter().fold(
            SequenceWork {
                sequence: self.work.len(),
                ..SequenceWork::default()
            },
            |t, w| SequenceWork {
                sequence: t.sequence,
                learns: t.learns + w.learns,
                oracle_pairs: t.oracle_pairs + w.oracle_pairs,
                oracle_rollouts: t.oracle_rollouts + w.oracle_rollouts,
                oracle_screened_rollouts: t.oracle_screened_rollouts + w.oracle_screened_rollouts,
            },
        )
    }
}

/// At one level: how far ADL's model is off, and how much of that a re-planning policy
/// recovers (paired differences over the same sequences).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplanGain {
    /// Number of pre-trained skills.
    pub pretrained: usize,
    /// The re-planning policy.
    pub policy: String,
    /// ADL's mean expected cost (on the model's tables).
    pub adl_expected: f64,
    /// ADL's mean realised cost.
    pub adl_realised: f64,
    /// The re-planning policy's realised cost minus ADL's: mean and 95 % interval.
    pub minus_adl: (f64, f64, f64),
    /// The oracle's realised cost minus ADL's, when the oracle ran.
    pub oracle_minus_adl: Option<(f64, f64, f64)>,
    /// The share of ADL's distance to the oracle the re-plan closes,
    /// `(ADL - replan) / (ADL - oracle)`, when the oracle is cheaper than ADL.
    pub closed: Option<f64>,
}

/// The [`ReplanGain`]s of a report's points.
fn replan_gains(points: &[Point]) -> Vec<ReplanGain> {
    let diff = |p: &Point| match (p.diff_vs_adl, p.diff_ci95_low, p.diff_ci95_high) {
        (Some(d), Some(lo), Some(hi)) => Some((d, lo, hi)),
        _ => None,
    };
    points
        .iter()
        .filter(|p| replanning(&p.policy, UpdatePrior::DEFAULT).is_some())
        .filter_map(|p| {
            let at = |name: &str| {
                points
                    .iter()
                    .find(|q| q.pretrained == p.pretrained && q.policy == name)
            };
            let adl = at("adl")?;
            let oracle = at(ORACLE).and_then(diff);
            let minus_adl = diff(p)?;
            Some(ReplanGain {
                pretrained: p.pretrained,
                policy: p.policy.clone(),
                adl_expected: adl.mean_expected_cost,
                adl_realised: adl.mean_cost,
                minus_adl,
                oracle_minus_adl: oracle,
                closed: oracle.filter(|o| o.0 < 0.0).map(|o| minus_adl.0 / o.0),
            })
        })
        .collect()
}

/// CBA(θ) over a grid of thresholds, as the paper's grid search (which found θ = 0.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CbaGrid {
    /// The thresholds, ascending.
    pub thetas: Vec<f64>,
    /// Mean realised cost of each threshold (rows) at each level (columns, as
    /// `EvaluationConfig::pretrained_levels` sorted ascending).
    pub mean_cost: Vec<Vec<f64>>,
    /// The pretraining levels of the columns.
    pub levels: Vec<usize>,
    /// The threshold with the lowest mean cost averaged over the levels.
    pub best_theta: f64,
    /// The best threshold at each level.
    pub best_theta_per_level: Vec<f64>,
}

/// Policy name of CBA with threshold `theta`, as the planner parses it.
pub fn cba_name(theta: f64) -> String {
    format!("cba:{theta}")
}

fn cba_grid(config: &EvaluationConfig, points: &[Point]) -> Option<CbaGrid> {
    if config.cba_grid.is_empty() {
        return None;
    }
    let mut thetas = config.cba_grid.clone();
    thetas.sort_by(f64::total_cmp);
    thetas.dedup();
    let mut levels = config.pretrained_levels.clone();
    levels.sort_unstable();
    levels.dedup();
    let cost = |theta: f64, level: usize| {
        points
            .iter()
            .find(|p| p.pretrained == level && p.policy == cba_name(theta))
            .map_or(f64::NAN, |p| p.mean_cost)
    };
    let mean_cost: Vec<Vec<f64>> = thetas
        .iter()
        .map(|&th| levels.iter().map(|&l| cost(th, l)).collect())
        .collect();
    let argmin = |values: Vec<f64>| {
        (0..values.len())
            .min_by(|&a, &b| values[a].total_cmp(&values[b]))
            .map_or(f64::NAN, |i| thetas[i])
    };
    let best_theta = argmin(
        mean_cost
            .iter()
            .map(|row| row.iter().sum::<f64>() / row.len().max(1) as f64)
            .collect(),
    );
    let best_theta_per_level = (0..levels.len())
        .map(|c| argmin(mean_cost.iter().map(|row| row[c]).collect()))
        .collect();
    Some(CbaGrid {
        thetas,
        mean_cost,
        levels,
        best_theta,
        best_theta_per_level,
    })
}

/// A sequence with its pretraining pool.
struct Sequence<D: Domain> {
    pool: Vec<TaskEntry<D::Task>>,
    pool_skills: Vec<D::Skill>,
    tasks: Vec<TaskEntry<D::Task>>,
}

/// The planning problem of `sequence` with its first `k` pool skills pretrained, tables from the
/// model. Also returns, per task, the index of the pretrained skill attaining `rho_pre`.
fn problem_for<D: Domain>(
    seq: &Sequence<D>,
    k: usize,
    model: &Predictor,
    costs: &Costs,
) -> Result<(Problem, Vec<Option<usize>>)> {
    let pool: Vec<Vec<f64>> = seq.pool[..k].iter().map(|t| t.features.clone()).collect();
    let tasks: Vec<(String, Vec<f64>)> = seq
        .tasks
        .iter()
        .enumerate()
        .map(|(i, t)| (position_id(i, &t.id), t.features.clone()))
        .collect();
    problem_from_features(&pool, &tasks, model, costs)
}

/// Run the evaluation of `policies` for `domain` with `model` filling the tables.
///
/// `on_progress(done, total)` is called after each phase step (learning, executing).
pub fn evaluate<D: Domain>(
    domain: &D,
    model: &Predictor,
    config: &EvaluationConfig,
    on_progress: &(dyn Fn(&str, u64, u64) + Sync),
) -> Result<EvaluationReport> {
    let mut reports = evaluate_costs(domain, model, config, &[config.costs], on_progress)?;
    reports.pop().context("one cost setting, one report")
}

/// [`evaluate`] under several cost settings at once: the sequences, the skills (pretrained,
/// demonstrated, the oracle's) and the oracle's measured rates are shared, and acting on task i
/// of a sequence draws the same noise under every setting; only the plans (and so what is
/// learned and executed) differ. One report per setting, with `config.costs` set to it.
pub fn evaluate_costs<D: Domain>(
    domain: &D,
    model: &Predictor,
    config: &EvaluationConfig,
    cost_settings: &[Costs],
    on_progress: &(dyn Fn(&str, u64, u64) + Sync),
) -> Result<Vec<EvaluationReport>> {
    ensure!(config.sequences > 0, "--sequences must be at least 1");
    ensure!(config.n_tasks > 0, "--tasks must be at least 1");
    ensure!(
        !config.pretrained_levels.is_empty(),
        "--pretrained needs at least one level"
    );
    for &theta in &config.cba_grid {
        ensure!(
            (0.0..=1.0).contains(&theta),
            "--cba-grid: {theta} is not a threshold in [0, 1]"
        );
    }
    // The policies run: the compared ones, then the grid's thresholds not among them.
    let mut names = config.policies.clone();
    for &theta in &config.cba_grid {
        let name = cba_name(theta);
        if !names.contains(&name) {
            names.push(name);
        }
    }
    let is_oracle = |p: &str| p == ORACLE || p == ORACLE_FULL;
    let with_oracle = names.iter().any(|p| is_oracle(p));
    let with_full = names.iter().any(|p| p == ORACLE_FULL);
    ensure!(
        !with_oracle || config.oracle_rollouts > 0,
        "--oracle-rollouts must be at least 1"
    );
    let policies: Vec<Policy> = names
        .iter()
        .filter(|p| !is_oracle(p) && replanning(p, config.update).is_none())
        .map(|p| p.parse::<Policy>().map_err(|e| anyhow::anyhow!("{e}")))
        .collect::<Result<_>>()?;
    let max_k = *config.pretrained_levels.iter().max().unwrap_or(&0);
    let seed = config.seed;
    // The sequences this run evaluates (all, or a shard's): each depends on its index alone.
    let active: Vec<bool> = (0..config.sequences)
        .map(|s| config.shard.is_none_or(|shard| shard.contains(s)))
        .collect();

    // Sample the sequences and pretraining pools; learn the pool skills (in parallel).
    let mut sequences: Vec<Sequence<D>> = (0..config.sequences)
        .map(|s| {
            let sample = |stream: u64, i: usize| {
                domain.sample_task(derive_seed(seed, &[stream, s as u64, i as u64]))
            };
            Sequence {
                pool: (0..max_k)
                    .map(|p| TaskEntry::new(domain, sample(stream::PRETRAIN_TASK, p)))
                    .collect(),
                pool_skills: Vec::new(),
                tasks: (0..config.n_tasks)
                    .map(|i| TaskEntry::new(domain, sample(stream::SEQUENCE_TASK, i)))
                    .collect(),
            }
        })
        .collect();
    let pool_jobs: Vec<(usize, usize)> = (0..config.sequences)
        .filter(|&s| active[s])
        .flat_map(|s| (0..max_k).map(move |p| (s, p)))
        .collect();
    let total = pool_jobs.len() as u64;
    let done = std::sync::atomic::AtomicU64::new(0);
    let pool_skills: Vec<D::Skill> = pool_jobs
        .par_iter()
        .map(|&(s, p)| {
            let skill = domain.learn_skill(
                &sequences[s].pool[p].task,
                derive_seed(seed, &[stream::PRETRAIN_LEARN, s as u64, p as u64]),
            );
            on_progress(
                "learn pretrained skills",
                done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                total,
            );
            skill
        })
        .collect();
    for ((s, _), skill) in pool_jobs.iter().zip(pool_skills) {
        sequences[*s].pool_skills.push(skill);
    }

    // Learn the skills of sequence tasks `(s, i)` in parallel, with progress under `phase`.
    let learn_seqs = |jobs: &[(usize, usize)], phase: &str| -> Vec<((usize, usize), D::Skill)> {
        let total = jobs.len() as u64;
        let done = std::sync::atomic::AtomicU64::new(0);
        jobs.par_iter()
            .map(|&(s, i)| {
                let skill = domain.learn_skill(
                    &sequences[s].tasks[i].task,
                    derive_seed(seed, &[stream::SEQUENCE_LEARN, s as u64, i as u64]),
                );
                on_progress(
                    phase,
                    done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                    total,
                );
                ((s, i), skill)
            })
            .collect()
    };
    // Every sequence task's skill, learned at most once whoever needs it (a plan's learn, a
    // re-planning session, the oracle): the same seed gives the same skill.
    let cache: HashMap<(usize, usize), OnceLock<D::Skill>> = (0..config.sequences)
        .flat_map(|s| (0..config.n_tasks).map(move |i| ((s, i), OnceLock::new())))
        .collect();
    let learn_into_cache = |keys: Vec<(usize, usize)>, phase: &str| {
        let keys: Vec<(usize, usize)> = keys
            .into_iter()
            .filter(|k| cache[k].get().is_none())
            .collect();
        for (key, skill) in learn_seqs(&keys, phase) {
            let _ = cache[&key].set(skill);
        }
    };
    let learned_skill = |s: usize, i: usize| -> &D::Skill {
        cache[&(s, i)].get_or_init(|| {
            domain.learn_skill(
                &sequences[s].tasks[i].task,
                derive_seed(seed, &[stream::SEQUENCE_LEARN, s as u64, i as u64]),
            )
        })
    };
    // The oracle needs every sequence task's skill and measured success rates.
    let mut measured: Vec<Measured> = Vec::new();
    if with_oracle {
        let jobs: Vec<(usize, usize)> = (0..config.sequences)
            .filter(|&s| active[s])
            .flat_map(|s| (0..config.n_tasks).map(move |i| (s, i)))
            .collect();
        learn_into_cache(jobs, "learn every task's skill (oracle)");
        measured = measure(
            domain,
            &sequences,
            &active,
            &|s, i| learned_skill(s, i),
            config,
            with_full,
            on_progress,
        );
    }
    // The model's tables of each sequence (the whole pool as the library), for the trace.
    let model_tables: Vec<Option<Tables>> = sequences
        .iter()
        .enumerate()
        .map(|(s, seq)| {
            active[s]
                .then(|| tables_for(seq, max_k, model, &config.costs))
                .transpose()
        })
        .collect::<Result<_>>()?;
    let mut reports = Vec::with_capacity(cost_settings.len());
    for costs in cost_settings {
        // Plan every (sequence, level, policy), in the order of `config.policies`; a
        // re-planning policy gets its tables and plans as it goes.
        let mut jobs: Vec<(usize, usize, Job)> = Vec::new();
        for (s, seq) in sequences.iter().enumerate().filter(|(s, _)| active[*s]) {
            for &k in &config.pretrained_levels {
                let (problem, best_pre) = problem_for(seq, k, model, costs)?;
                let mut planned = policies.iter();
                for name in &names {
                    if is_oracle(name) {
                        let rates = match name.as_str() {
                            ORACLE => &measured[s].screened,
                            _ => measured[s]
                                .full
                                .as_ref()
                                .context("unscreened rates measured")?,
                        };
                        let (problem, best) = rates.problem(k, &problem);
                        let mut p = plan(&problem, &Policy::Adl, &SolverOptions::default())
                            .with_context(|| format!("oracle plan of sequence {s}, level {k}"))?;
                        p.policy = name.clone();
                        jobs.push((s, k, Job::Planned(p, best)));
                    } else if let Some((policy, update)) = replanning(name, config.update) {
                        let tables = tables_for(seq, k, model, costs)?;
                        let session =
                            Session::new(tables, policy, update, SolverOptions::default())
                                .with_context(|| format!("{name} on sequence {s}, level {k}"))?;
                        jobs.push((s, k, Job::Session(name.clone(), Box::new(session))));
                    } else {
                        let policy = planned.next().context("policy list out of step")?;
                        let p =
                        plan(&problem, policy, &SolverOptions::default()).with_context(|| {
                            format!(
                                "planning sequence {s} with {k} pretrained skills, policy {policy}"
                            )
                        })?;
                        jobs.push((s, k, Job::Planned(p, best_pre.clone())));
                    }
                }
            }
        }

        // Learn every sequence task that some plan asks a demonstration for (once each).
        let needed: BTreeSet<(usize, usize)> = jobs
            .iter()
            .filter_map(|(s, _, job)| match job {
                Job::Planned(p, _) => Some((*s, p)),
                Job::Session(..) => None,
            })
            .flat_map(|(s, p)| {
                p.decisions
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| d.action == Action::Learn)
                    .map(move |(i, _)| (s, i))
            })
            .collect();
        learn_into_cache(needed.into_iter().collect(), "learn demonstrated skills");

        // Execute every plan; run every session.
        let sessions = jobs
            .iter()
            .filter(|(_, _, j)| matches!(j, Job::Session(..)))
            .count() as u64;
        let run = std::sync::atomic::AtomicU64::new(0);
        let done: Vec<(Execution, ExecutionTrace)> = jobs
            .into_par_iter()
            .map(|(s, k, job)| match job {
                Job::Planned(p, best_pre) => execute_plan(
                    domain,
                    &sequences[s],
                    s,
                    k,
                    &p,
                    &best_pre,
                    &|i| cache[&(s, i)].get(),
                    measured.get(s).map(|m| &m.screened),
                    costs,
                    seed,
                ),
                Job::Session(name, session) => {
                    let e = run_session(
                        domain,
                        &sequences[s],
                        s,
                        k,
                        &name,
                        *session,
                        &|i| learned_skill(s, i),
                        measured.get(s).map(|m| &m.screened),
                        seed,
                    );
                    on_progress(
                        "re-plan and execute",
                        run.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                        sessions,
                    );
                    e
                }
            })
            .collect::<Result<_>>()?;
        let (executions, traces): (Vec<Execution>, Vec<ExecutionTrace>) = done.into_iter().unzip();
        let trace = sequences
            .iter()
            .enumerate()
            .filter_map(|(s, seq)| {
                let tables = model_tables[s].as_ref()?;
                Some(SequenceTrace {
                    sequence: s,
                    tasks: seq.tasks.iter().map(|t| t.id.clone()).collect(),
                    pool: seq.pool.iter().map(|t| t.id.clone()).collect(),
                    model_pool: tables.pre.clone(),
                    model_transfer: tables.transfer.clone(),
                    measured_pool: measured.get(s).map(|m| m.screened.pool.clone()),
                    measured_transfer: measured.get(s).map(|m| m.screened.seq.clone()),
                    executions: executions
                        .iter()
                        .zip(&traces)
                        .filter(|(e, _)| e.sequence == s)
                        .map(|(_, t)| t.clone())
                        .collect(),
                })
            })
            .collect();
        let config = EvaluationConfig {
            costs: *costs,
            ..config.clone()
        };
        reports.push(EvaluationReport::summarised(
            config,
            executions,
            trace,
            Vec::new(),
        ));
    }
    // What the simulator did for each sequence, over every cost setting.
    let work: Vec<SequenceWork> = (0..config.sequences)
        .filter(|&s| active[s])
        .map(|s| {
            let m = measured.get(s);
            SequenceWork {
                sequence: s,
                learns: max_k
                    + (0..config.n_tasks)
                        .filter(|&i| cache[&(s, i)].get().is_some())
                        .count(),
                oracle_pairs: m.map_or(0, |m| m.pairs),
                oracle_rollouts: m.map_or(0, |m| m.rollouts),
                oracle_screened_rollouts: m.map_or(0, |m| m.screened_rollouts),
            }
        })
        .collect();
    for r in &mut reports {
        r.work = work.clone();
    }
    Ok(reports)
}

/// One policy's work on one (sequence, level): a plan to execute, or a session that plans as
/// it executes.
enum Job {
    /// A plan, with the pool skill attaining each task's `rho_pre`.
    Planned(Plan, Vec<Option<usize>>),
    /// A re-planning session, and the evaluation policy's name.
    Session(String, Box<Session>),
}

/// The tables of `sequence` with its first `k` pool skills as the library, from the model.
fn tables_for<D: Domain>(
    seq: &Sequence<D>,
    k: usize,
    model: &Predictor,
    costs: &Costs,
) -> Result<Tables> {
    let pool: Vec<Vec<f64>> = seq.pool[..k].iter().map(|t| t.features.clone()).collect();
    let names = seq.pool[..k].iter().map(|t| t.id.clone()).collect();
    let tasks: Vec<(String, Vec<f64>)> = seq
        .tasks
        .iter()
        .enumerate()
        .map(|(i, t)| (position_id(i, &t.id), t.features.clone()))
        .collect();
    model_tables(&pool, names, &tasks, model, costs)
}

/// Drive `session` through the sequence: a learn teaches the task's skill (`learned(i)`), an
/// act runs the skill the session chose once, with the execution noise every policy draws on
/// that task, and its outcome goes back to the session before it plans the next task.
#[allow(clippy::too_many_arguments)]
fn run_session<'a, D: Domain>(
    domain: &D,
    seq: &'a Sequence<D>,
    s: usize,
    k: usize,
    name: &str,
    mut session: Session,
    learned: &(dyn Fn(usize) -> &'a D::Skill + Sync),
    measured: Option<&Rates>,
    seed: u64,
) -> Result<(Execution, ExecutionTrace)> {
    let mut steps = Vec::new();
    let mut total = 0.0;
    let mut e = Execution {
        sequence: s,
        pretrained: k,
        policy: name.to_string(),
        expected_cost: 0.0,
        realised_cost: 0.0,
        demos: 0,
        delegations: 0,
        attempts: 0,
        failures: 0,
    };
    while let Some(d) = session.next()? {
        let outcome = match d.action {
            Action::Learn => {
                learned(d.index);
                e.demos += 1;
                None
            }
            Action::Delegate => {
                e.delegations += 1;
                None
            }
            Action::Act => {
                e.attempts += 1;
                let skill = d.skill_index.map(|j| {
                    if j < k {
                        &seq.pool_skills[j]
                    } else {
                        learned(j - k)
                    }
                });
                let success = skill.is_some_and(|skill| {
                    domain.execute(
                        skill,
                        &seq.tasks[d.index].task,
                        derive_seed(seed, &[stream::EXECUTE, s as u64, d.index as u64]),
                    )
                });
                if !success {
                    e.failures += 1;
                }
                Some(success)
            }
        };
        let step = session.observe(&d.task, outcome)?;
        total += step.cost;
        let measured = d.skill_index.and_then(|j| {
            let m = measured?;
            if j < k {
                m.pool_rate(j, d.index)
            } else {
                m.learned_rate(j - k, d.index)
            }
        });
        steps.push(TraceStep {
            index: d.index,
            action: d.action,
            skill: d.skill,
            predicted: d.success,
            measured,
            success: outcome,
            cost: step.cost,
            total,
        });
    }
    e.realised_cost = session.total_cost();
    e.expected_cost = session.initial_expected_cost.unwrap_or(0.0);
    let trace = ExecutionTrace {
        pretrained: k,
        policy: name.to_string(),
        steps,
    };
    Ok((e, trace))
}

impl EvaluationReport {
    /// The report of `executions` under `config`: the points, the CBA grid and what the
    /// re-planning policies recover, all summarised from the executions.
    fn summarised(
        config: EvaluationConfig,
        executions: Vec<Execution>,
        trace: Vec<SequenceTrace>,
        work: Vec<SequenceWork>,
    ) -> EvaluationReport {
        let points = summarize(&executions);
        EvaluationReport {
            cba_grid: cba_grid(&config, &points),
            replan: replan_gains(&points),
            config,
            points,
            executions,
            work,
            trace,
        }
    }

    /// The report's trace with its settings (what `trace.json` holds).
    pub fn trace_file(&self) -> EvaluationTrace {
        EvaluationTrace {
            config: self.config.clone(),
            sequences: self.trace.clone(),
        }
    }

    /// The report without its trace (what `report.json` holds).
    pub fn without_trace(&self) -> EvaluationReport {
        EvaluationReport {
            trace: Vec::new(),
            ..self.clone()
        }
    }
}

/// Join the reports of the shards of one evaluation (each a list with one report per cost
/// setting, from [`evaluate_costs`] with [`EvaluationConfig::shard`] set) into the reports of the
/// whole run: the executions of every sequence, in sequence order, summarised again. The result
/// is the one-machine run's, equal in every field. Shards of different runs, a sequence missing
/// or evaluated twice, are errors.
pub fn merge_shards(shards: &[Vec<EvaluationReport>]) -> Result<Vec<EvaluationReport>> {
    ensure!(!shards.is_empty(), "no shards to merge");
    let whole = |r: &EvaluationReport| EvaluationConfig {
        shard: None,
        ..r.config.clone()
    };
    let first = &shards[0];
    let mut merged = Vec::with_capacity(first.len());
    for (c, head) in first.iter().enumerate() {
        let config = whole(head);
        let mut executions: Vec<Execution> = Vec::new();
        let mut work: Vec<SequenceWork> = Vec::new();
        let mut trace: Vec<SequenceTrace> = Vec::new();
        let mut seen: BTreeSet<usize> = BTreeSet::new();
        for (k, shard) in shards.iter().enumerate() {
            ensure!(
                shard.len() == first.len(),
                "shard {k} holds {} cost settings, shard 0 {}",
                shard.len(),
                first.len()
            );
            let r = &shard[c];
            ensure!(
                whole(r) == config,
                "shard {k} is of another evaluation (its settings differ from shard 0's)"
            );
            let mine: BTreeSet<usize> = r.executions.iter().map(|e| e.sequence).collect();
            if let Some(s) = mine.intersection(&seen).next() {
                bail!("sequence {s} is in two shards");
            }
            seen.extend(mine);
            executions.extend(r.executions.iter().cloned());
            work.extend(r.work.iter().cloned());
            trace.extend(r.trace.iter().cloned());
        }
        let missing: Vec<usize> = (0..config.sequences)
            .filter(|s| !seen.contains(s))
            .collect();
        ensure!(
            missing.is_empty(),
            "sequences {missing:?} of {} are in no shard; run the missing shards first",
            config.sequences
        );
        // One machine lists the executions by sequence, then level and policy: a stable sort by
        // sequence restores that order.
        executions.sort_by_key(|e| e.sequence);
        work.sort_by_key(|w| w.sequence);
        trace.sort_by_key(|t| t.sequence);
        merged.push(EvaluationReport::summarised(
            config, executions, trace, work,
        ));
    }
    Ok(merged)
}

/// Success rates of one sequence measured in the simulator for the oracle:
/// `pool[p][i]` of pool skill p on task i, `seq[j][i]` of the skill learned on task j on task i
/// (j < i; 0 otherwise).
struct Rates {
    pool: Vec<Vec<f64>>,
    seq: Vec<Vec<f64>>,
}

impl Rates {
    fn zeros(pool: usize, n: usize) -> Rates {
        Rates {
            pool: vec![vec![0.0; n]; pool],
            seq: vec![vec![0.0; n]; n],
        }
    }

    /// The measured rate of pool skill `p` on task `i`.
    fn pool_rate(&self, p: usize, i: usize) -> Option<f64> {
        self.pool.get(p)?.get(i).copied()
    }

    /// The measured rate on task `i` of the skill learned on task `j` (measured for j < i).
    fn learned_rate(&self, j: usize, i: usize) -> Option<f64> {
        if j < i {
            self.seq.get(j)?.get(i).copied()
        } else {
            None
        }
    }

    /// The oracle's problem at level k: `model_problem` (ids, costs) with measured tables, and
    /// the pool skill attaining each task's `rho_pre`.
    fn problem(&self, k: usize, model_problem: &Problem) -> (Problem, Vec<Option<usize>>) {
        let mut problem = model_problem.clone();
        let mut best = vec![None; problem.n()];
        for (i, t) in problem.tasks.iter_mut().enumerate() {
            let (rho, arg) = best_source(&self.pool[..k], i);
            t.rho_pre = rho;
            best[i] = arg;
        }
        problem.transfer = self.seq.clone();
        problem.transfer_sparse = None;
        (problem, best)
    }
}

/// One sequence's measurement: the screened rates the oracle plans on, the unscreened ones
/// when [`ORACLE_FULL`] runs too, and the work it took.
struct Measured {
    screened: Rates,
    full: Option<Rates>,
    pairs: usize,
    rollouts: usize,
    screened_rollouts: usize,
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
#[allow(clippy::too_many_arguments)]
fn measure<'a, D: Domain>(
    domain: &D,
    sequences: &'a [Sequence<D>],
    active: &[bool],
    learned: &(dyn Fn(usize, usize) -> &'a D::Skill + Sync),
    config: &EvaluationConfig,
    full: bool,
    on_progress: &(dyn Fn(&str, u64, u64) + Sync),
) -> Vec<Measured> {
    let n = config.n_tasks;
    // (sequence, source, task): source p < pool size is pool skill p, pool size + j is task j's.
    let jobs: Vec<(usize, usize, usize)> = sequences
        .iter()
        .enumerate()
        .filter(|(s, _)| active[*s])
        .flat_map(|(s, seq)| {
            let pool = seq.pool_skills.len();
            (0..pool + n).flat_map(move |src| {
                let first = if src < pool { 0 } else { src - pool + 1 };
                (first..n).map(move |i| (s, src, i))
            })
        })
        .collect();
    let total = jobs.len() as u64;
    let done = std::sync::atomic::AtomicU64::new(0);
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
                learned(s, src - pool)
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
                done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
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

/// Execute one plan in the domain (see the module docs for the cost of each action), task by
/// task in the order of execution (a free-order plan's `order`, else the sequence's).
#[allow(clippy::too_many_arguments)]
fn execute_plan<'a, D: Domain>(
    domain: &D,
    seq: &'a Sequence<D>,
    s: usize,
    k: usize,
    p: &Plan,
    best_pre: &[Option<usize>],
    learned: &dyn Fn(usize) -> Option<&'a D::Skill>,
    measured: Option<&Rates>,
    costs: &Costs,
    seed: u64,
) -> Result<(Execution, ExecutionTrace)> {
    let index_of: HashMap<String, usize> = seq
        .tasks
        .iter()
        .enumerate()
        .map(|(i, t)| (position_id(i, &t.id), i))
        .collect();
    let order: Vec<usize> = match &p.order {
        Some(ids) => {
            let order: Vec<usize> = ids
                .iter()
                .map(|id| {
                    index_of
                        .get(id)
                        .copied()
                        .with_context(|| format!("plan orders unknown task {id}"))
                })
                .collect::<Result<_>>()?;
            let distinct: BTreeSet<usize> = order.iter().copied().collect();
            ensure!(
                order.len() == p.decisions.len() && distinct.len() == order.len(),
                "a free-order plan orders {} of its {} tasks",
                distinct.len(),
                p.decisions.len()
            );
            order
        }
        None => (0..p.decisions.len()).collect(),
    };
    let mut e = Execution {
        sequence: s,
        pretrained: k,
        policy: p.policy.clone(),
        expected_cost: p.expected_cost,
        realised_cost: 0.0,
        demos: 0,
        delegations: 0,
        attempts: 0,
        failures: 0,
    };
    let mut steps = Vec::with_capacity(order.len());
    for i in order {
        let d = &p.decisions[i];
        let mut step = TraceStep {
            index: i,
            action: d.action,
            skill: None,
            predicted: d.success,
            measured: None,
            success: None,
            cost: 0.0,
            total: 0.0,
        };
        match d.action {
            Action::Learn => {
                e.demos += 1;
                e.realised_cost += costs.demo;
                step.cost = costs.demo;
            }
            Action::Delegate => {
                e.delegations += 1;
                e.realised_cost += costs.hum;
                step.cost = costs.hum;
            }
            Action::Act => {
                e.attempts += 1;
                e.realised_cost += costs.rob;
                step.cost = costs.rob;
                let skill = match d.skill.as_deref() {
                    Some(PRETRAINED) => best_pre[i].map(|b| {
                        step.skill = Some(format!("{PRETRAINED}:{}", seq.pool[b].id));
                        step.measured = measured.and_then(|m| m.pool_rate(b, i));
                        &seq.pool_skills[b]
                    }),
                    Some(id) => {
                        let j = *index_of
                            .get(id)
                            .with_context(|| format!("plan names unknown skill {id}"))?;
                        step.skill = Some(id.to_string());
                        step.measured = measured.and_then(|m| m.learned_rate(j, i));
                        Some(
                            learned(j)
                                .with_context(|| format!("skill of task {id} was not learned"))?,
                        )
                    }
                    None => None,
                };
                // Acting with an empty library (no pretrained skill, nothing learned) fails.
                let success = skill.is_some_and(|skill| {
                    domain.execute(
                        skill,
                        &seq.tasks[i].task,
                        derive_seed(seed, &[stream::EXECUTE, s as u64, i as u64]),
                    )
                });
                if !success {
                    e.failures += 1;
                    e.realised_cost += costs.fail;
                    step.cost += costs.fail;
                }
                step.success = Some(success);
            }
        }
        step.total = e.realised_cost;
        steps.push(step);
    }
    let trace = ExecutionTrace {
        pretrained: k,
        policy: p.policy.clone(),
        steps,
    };
    Ok((e, trace))
}

/// The paper's name of a policy, for legends and tables: `ADL`, `AD`, `CBA (θ=0.2)`, `ALM`.
pub fn display_name(policy: &str) -> String {
    match policy {
        "adl" => "ADL".to_string(),
        "ad" => "AD".to_string(),
        "alm" => "ALM".to_string(),
        "delegate" => "always delegate".to_string(),
        ORACLE => "ADL (oracle)".to_string(),
        ORACLE_FULL => "ADL (oracle, unscreened)".to_string(),
        REPLAN => "ADL (replan)".to_string(),
        REPLAN_FREE_ORDER => "ADL (replan, free order)".to_string(),
        REPLAN_FIXED => "ADL (replan, fixed estimates)".to_string(),
        "exact" => "exact".to_string(),
        "greedy" => "greedy".to_string(),
        "lagrange" => "Lagrange".to_string(),
        "adl-free-order" => "ADL (free order)".to_string(),
        "greedy-free-order" => "greedy (free order)".to_string(),
        "lagrange-free-order" => "Lagrange (free order)".to_string(),
        "exact-free-order" => "exact (free order)".to_string(),
        other => match other.strip_prefix("cba:") {
            Some(theta) => format!("CBA (θ={theta})"),
            None => other.to_string(),
        },
    }
}

fn summarize(executions: &[Execution]) -> Vec<Point> {
    // ADL's realised cost per (level, sequence), the reference of the paired differences.
    let adl: HashMap<(usize, usize), f64> = executions
        .iter()
        .filter(|e| e.policy == "adl")
        .map(|e| ((e.pretrained, e.sequence), e.realised_cost))
        .collect();
    let mut groups: BTreeMap<(usize, usize), Vec<&Execution>> = BTreeMap::new();
    let mut policy_order: Vec<&str> = Vec::new();
    for e in executions {
        if !policy_order.contains(&e.policy.as_str()) {
            policy_order.push(&e.policy);
        }
        let p = policy_order
            .iter()
            .position(|q| *q == e.policy)
            .unwrap_or(0);
        groups.entry((e.pretrained, p)).or_default().push(e);
    }
    groups
        .into_iter()
        .map(|((pretrained, _), es)| {
            let n = es.len() as f64;
            let mean = |f: &dyn Fn(&Execution) -> f64| es.iter().map(|e| f(e)).sum::<f64>() / n;
            let costs: Vec<f64> = es.iter().map(|e| e.realised_cost).collect();
            let (mean_cost, sem_cost, ci95_low, ci95_high) = adl_stats::mean_ci95(&costs);
            let diffs: Option<Vec<f64>> = (es[0].policy != "adl")
                .then(|| {
                    es.iter()
                        .map(|e| {
                            adl.get(&(e.pretrained, e.sequence))
                                .map(|a| e.realised_cost - a)
                        })
                        .collect()
                })
                .flatten();
            let diff = diffs.as_deref().map(adl_stats::mean_ci95);
            Point {
                pretrained,
                policy: es[0].policy.clone(),
                sequences: es.len(),
                mean_cost,
                sem_cost,
                ci95_low,
                ci95_high,
                diff_vs_adl: diff.map(|d| d.0),
                diff_ci95_low: diff.map(|d| d.2),
                diff_ci95_high: diff.map(|d| d.3),
                mean_expected_cost: mean(&|e| e.expected_cost),
                mean_demos: mean(&|e| e.demos as f64),
                mean_delegations: mean(&|e| e.delegations as f64),
                mean_failures: mean(&|e| e.failures as f64),
            }
        })
        .collect()
}

/// Policy `a`'s realised cost minus policy `b`'s on the same sequences, per level: (level,
/// mean, 95 % interval low, high), for the levels where both ran on the same sequences.
pub fn paired(report: &EvaluationReport, a: &str, b: &str) -> Vec<(usize, f64, f64, f64)> {
    let cost = |policy: &str| -> BTreeMap<(usize, usize), f64> {
        report
            .executions
            .iter()
            .filter(|e| e.policy == policy)
            .map(|e| ((e.pretrained, e.sequence), e.realised_cost))
            .collect()
    };
    let (a, b) = (cost(a), cost(b));
    let mut by_level: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for (key, x) in &a {
        if let Some(y) = b.get(key) {
            by_level.entry(key.0).or_default().push(x - y);
        }
    }
    by_level
        .into_iter()
        .map(|(k, d)| {
            let (mean, _, lo, hi) = adl_stats::mean_ci95(&d);
            (k, mean, lo, hi)
        })
        .collect()
}

/// The CBA grid as CSV: one row per threshold, `theta`, then the mean cost at each level
/// (`cost_at_K` columns) and over all levels.
pub fn cba_grid_csv(grid: &CbaGrid) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["theta".to_string()];
    header.extend(grid.levels.iter().map(|l| format!("cost_at_{l}")));
    header.push("mean_over_levels".to_string());
    w.write_record(&header)?;
    for (theta, row) in grid.thetas.iter().zip(&grid.mean_cost) {
        let mut record = vec![theta.to_string()];
        record.extend(row.iter().map(|c| format!("{c:.3}")));
        record.push(format!(
            "{:.3}",
            row.iter().sum::<f64>() / row.len().max(1) as f64
        ));
        w.write_record(&record)?;
    }
    w.into_inner().context("cannot render CSV")
}

/// The figure's data as CSV with a header row.
pub fn points_csv(points: &[Point]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for p in points {
        w.serialize(p)?;
    }
    w.into_inner().context("cannot render CSV")
}

/// The cost settings of the paper's sensitivity study: `c_demo` in {100, 200, 400} and `c_hum`
/// in {50, 100, 200}, the other costs at the paper's values (rob 10, hum 100, fail 100,
/// demo 200); the paper's own setting once.
pub fn cost_sweep() -> Vec<Costs> {
    let paper = EvaluationConfig::default().costs;
    let mut out = vec![paper];
    for demo in [100.0, 400.0] {
        out.push(Costs { demo, ..paper });
    }
    for hum in [50.0, 200.0] {
        out.push(Costs { hum, ..paper });
    }
    out
}

/// A panel title for a cost setting: `rob 10, hum 100, fail 100, demo 200`.
pub fn costs_title(c: &Costs) -> String {
    format!(
        "rob {}, hum {}, fail {}, demo {}",
        c.rob, c.hum, c.fail, c.demo
    )
}

/// The points of the compared policies (the CBA grid's extra thresholds left out).
pub fn shown_points(r: &EvaluationReport) -> Vec<Point> {
    r.points
        .iter()
        .filter(|p| r.config.policies.contains(&p.policy))
        .cloned()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use adl_domain::toy::Toy;

    /// A model trained on the toy domain's own transfer data (features: grid coordinates).
    fn toy_model() -> Predictor {
        use adl_precond::{PrecondConfig, Sample, TrainingSet};
        let tasks: Vec<[u8; 2]> = (0..4).flat_map(|x| (0..4).map(move |y| [x, y])).collect();
        let mut samples = Vec::new();
        for (g, a) in tasks.iter().enumerate() {
            for b in &tasks {
                let hits = (0..20)
                    .filter(|&t| Toy::default().execute(a, b, derive_seed(3, &[g as u64, t])))
                    .count();
                samples.push(Sample {
                    a: Toy::default().features(a),
                    b: Toy::default().features(b),
                    target: hits as f64 / 20.0,
                    group: g,
                });
            }
        }
        let set = TrainingSet {
            domain: "toy".into(),
            dataset_hash: "test".into(),
            feature_names: Toy::default().feature_names(),
            feature_ranges: Toy::default().feature_ranges(),
            samples,
        };
        let config = PrecondConfig {
            max_epochs: 60,
            ..PrecondConfig::new(2)
        };
        adl_precond::train(&config, &set, &mut |_| {})
            .unwrap()
            .predictor
    }

    /// An edge value: a library larger than the sequence is no special case. The planner sees
    /// each task's best library skill only (`rho_pre`), and the plan names that skill.
    #[test]
    fn a_library_larger_than_the_sequence_gives_each_task_its_best_library_skill() {
        let model = toy_model();
        let toy = Toy::default();
        let library: Vec<[u8; 2]> = (0..4).flat_map(|x| (0..4).map(move |y| [x, y])).collect();
        let tasks = vec![[1u8, 2u8], [3u8, 0u8]];
        let costs = Costs::PAPER;
        let policies = Policy::all(tasks.len(), adl_planner::Order::Given);
        let plans = crate::plan::plan_tasks(
            &toy,
            &model,
            &tasks,
            &library,
            &costs,
            &policies,
            &SolverOptions::default(),
        )
        .unwrap();
        assert_eq!(plans.problem.n(), 2);
        assert_eq!(plans.library.len(), 16);
        let lib: Vec<Vec<f64>> = library.iter().map(|t| toy.features(t)).collect();
        let seq: Vec<Vec<f64>> = tasks.iter().map(|t| toy.features(t)).collect();
        let pre = model.transfer_matrix(&lib, &seq).unwrap();
        for (i, task) in plans.problem.tasks.iter().enumerate() {
            let best = (0..16).map(|l| pre[l][i]).fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(task.rho_pre, best, "task {i}");
        }
        // The first task can only act with the library: the plan names the best skill.
        let first = &plans.plans[0].decisions[0];
        if first.action == Action::Act {
            let skill = first.skill.as_deref().unwrap_or_default();
            assert!(skill.starts_with(PRETRAINED), "{skill}");
        }
    }

    #[test]
    fn evaluation_executes_plans_and_accounts_costs() {
        let model = toy_model();
        let config = EvaluationConfig {
            pretrained_levels: vec![0, 3],
            sequences: 3,
            n_tasks: 6,
            policies: ["adl", "ad", "delegate", "cba:0.5"]
                .map(String::from)
                .to_vec(),
            ..EvaluationConfig::default()
        };
        let report = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
        assert_eq!(report.executions.len(), 3 * 2 * 4);
        assert_eq!(report.points.len(), 2 * 4);
        let c = &config.costs;
        for e in &report.executions {
            assert_eq!(e.demos + e.delegations + e.attempts, 6);
            let cost = e.demos as f64 * c.demo
                + e.delegations as f64 * c.hum
                + e.attempts as f64 * c.rob
                + e.failures as f64 * c.fail;
            assert!((cost - e.realised_cost).abs() < 1e-9, "{e:?}");
            match e.policy.as_str() {
                "delegate" => assert_eq!(e.delegations, 6),
                "ad" => assert_eq!(e.demos, 0),
                _ => {}
            }
            if e.pretrained == 0 && e.policy == "ad" {
                // An empty library: acting costs rob + fail > hum, so AD delegates everything.
                assert_eq!(e.delegations, 6);
            }
        }
        // The trace: every execution task by task, its running cost ending at the realised
        // cost, one step per task, the model's tables beside it (no oracle ran: no measured).
        assert_eq!(report.trace.len(), 3);
        for (s, seq) in report.trace.iter().enumerate() {
            assert_eq!(seq.sequence, s);
            assert_eq!((seq.tasks.len(), seq.pool.len()), (6, 3));
            assert_eq!(seq.model_pool.len(), 3);
            assert!((0..6).all(|i| seq.model_transfer[i][i] == 0.0));
            assert_eq!(seq.measured_transfer, None);
            let mine: Vec<&Execution> = report
                .executions
                .iter()
                .filter(|e| e.sequence == s)
                .collect();
            assert_eq!(seq.executions.len(), mine.len());
            for (t, e) in seq.executions.iter().zip(mine) {
                assert_eq!((t.pretrained, &t.policy), (e.pretrained, &e.policy));
                let mut indexes: Vec<usize> = t.steps.iter().map(|x| x.index).collect();
                indexes.sort_unstable();
                assert_eq!(indexes, (0..6).collect::<Vec<_>>());
                assert_eq!(t.steps.last().unwrap().total, e.realised_cost);
                let failures = t.steps.iter().filter(|x| x.success == Some(false)).count();
                assert_eq!(failures, e.failures);
                for x in &t.steps {
                    assert_eq!(x.success.is_some(), x.action == Action::Act);
                    assert_eq!(x.measured, None);
                    if let Some(skill) = &x.skill {
                        let pool = skill.strip_prefix("pretrained:");
                        assert!(
                            pool.is_some_and(|id| seq.pool[..e.pretrained].iter().any(|p| p == id))
                                || seq
                                    .tasks
                                    .iter()
                                    .enumerate()
                                    .any(|(i, t)| *skill == position_id(i, t)),
                            "{skill}"
                        );
                    }
                }
            }
        }
        // Same seed, same report (thread count aside, everything is seeded).
        assert_eq!(
            report,
            evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap()
        );
        let csv = String::from_utf8(points_csv(&report.points).unwrap()).unwrap();
        assert!(csv.starts_with("pretrained,policy,sequences,mean_cost"));
        assert!(
            csv.lines()
                .next()
                .unwrap()
                .contains("diff_vs_adl,diff_ci95_low,diff_ci95_high")
        );
        // Paired differences: recomputed from the executions, ADL has none.
        for p in &report.points {
            assert!(p.ci95_low <= p.mean_cost && p.mean_cost <= p.ci95_high);
            if p.policy == "adl" {
                assert_eq!(p.diff_vs_adl, None);
                continue;
            }
            let diffs: Vec<f64> = (0..3)
                .map(|s| {
                    let cost = |policy: &str| {
                        report
                            .executions
                            .iter()
                            .find(|e| {
                                e.sequence == s
                                    && e.pretrained == p.pretrained
                                    && e.policy == policy
                            })
                            .unwrap()
                            .realised_cost
                    };
                    cost(&p.policy) - cost("adl")
                })
                .collect();
            let (mean, _, lo, hi) = adl_stats::mean_ci95(&diffs);
            assert_eq!(p.diff_vs_adl, Some(mean));
            assert_eq!((p.diff_ci95_low, p.diff_ci95_high), (Some(lo), Some(hi)));
        }
    }

    #[test]
    fn the_oracle_plans_on_measured_rates_and_adl_on_the_model() {
        let model = toy_model();
        let config = EvaluationConfig {
            pretrained_levels: vec![0, 2],
            sequences: 3,
            n_tasks: 6,
            policies: ["adl", ORACLE].map(String::from).to_vec(),
            oracle_rollouts: 4,
            ..EvaluationConfig::default()
        };
        let toy = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
        let universal =
            evaluate(&Toy::always_succeeding(), &model, &config, &|_, _, _| {}).unwrap();
        let expected = |r: &EvaluationReport, policy: &str| -> Vec<f64> {
            r.executions
                .iter()
                .filter(|e| e.policy == policy)
                .map(|e| e.expected_cost)
                .collect()
        };
        // Same features, same model: ADL plans the same whatever the true rates.
        assert_eq!(expected(&toy, "adl"), expected(&universal, "adl"));
        // The oracle sees that every skill works: after one demonstration (or with a pretrained
        // skill) every task costs rob.
        let c = &config.costs;
        for e in universal.executions.iter().filter(|e| e.policy == ORACLE) {
            let best = if e.pretrained == 0 {
                c.demo + 5.0 * c.rob
            } else {
                6.0 * c.rob
            };
            assert!((e.expected_cost - best).abs() < 1e-9, "{e:?}");
            assert_eq!(e.realised_cost, e.expected_cost);
        }
        assert_ne!(expected(&toy, ORACLE), expected(&universal, ORACLE));
        // The trace holds the measured tables, and each act its skill's measured rate on the
        // task (known for a pool skill and for a skill learned earlier in the sequence).
        for seq in &toy.trace {
            let pool = seq.measured_pool.as_ref().unwrap();
            let transfer = seq.measured_transfer.as_ref().unwrap();
            for t in seq.executions.iter() {
                for x in t.steps.iter().filter(|x| x.action == Action::Act) {
                    let Some(skill) = &x.skill else { continue };
                    let want = match skill.strip_prefix("pretrained:") {
                        Some(id) => pool[seq.pool.iter().position(|p| p == id).unwrap()][x.index],
                        None => {
                            let j = seq
                                .tasks
                                .iter()
                                .enumerate()
                                .position(|(j, t)| *skill == position_id(j, t))
                                .unwrap();
                            transfer[j][x.index]
                        }
                    };
                    assert_eq!(x.measured, Some(want), "{skill} on task {}", x.index);
                    if t.policy == ORACLE {
                        assert_eq!(
                            x.predicted,
                            Some(want),
                            "the oracle counts on what it measured"
                        );
                    }
                }
            }
        }
        let names: Vec<String> = universal
            .points
            .iter()
            .map(|p| display_name(&p.policy))
            .collect();
        assert!(names.contains(&"ADL (oracle)".to_string()));
    }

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

    #[test]
    fn the_screened_oracle_reads_a_prefix_of_the_unscreened_ones_rollouts() {
        let model = toy_model();
        let (n, levels, r) = (6usize, vec![0, 2], 6usize);
        let pairs_per_sequence = 2 * n + n * (n - 1) / 2;
        let config = |screen: usize, policies: &[&str]| EvaluationConfig {
            pretrained_levels: levels.clone(),
            sequences: 3,
            n_tasks: n,
            policies: policies.iter().map(|p| p.to_string()).collect(),
            oracle_rollouts: r,
            oracle_screen: screen,
            ..EvaluationConfig::default()
        };
        let costs = |rep: &EvaluationReport, policy: &str| -> Vec<(f64, f64)> {
            rep.executions
                .iter()
                .filter(|e| e.policy == policy)
                .map(|e| (e.expected_cost, e.realised_cost))
                .collect()
        };
        // A screen as long as the measurement is no screen: both oracles plan and fare alike.
        let both = evaluate(
            &Toy::default(),
            &model,
            &config(r, &[ORACLE, ORACLE_FULL]),
            &|_, _, _| {},
        )
        .unwrap();
        assert_eq!(costs(&both, ORACLE), costs(&both, ORACLE_FULL));
        assert!(
            paired(&both, ORACLE, ORACLE_FULL)
                .iter()
                .all(|&(_, d, _, _)| d == 0.0)
        );
        for w in &both.work {
            assert_eq!(w.oracle_pairs, pairs_per_sequence);
            assert_eq!(w.oracle_rollouts, pairs_per_sequence * r);
            assert_eq!(w.oracle_screened_rollouts, pairs_per_sequence * r);
        }
        // Where every skill works every pair agrees after the screen: 2 rollouts each, and
        // the same plans as measuring all 6.
        let screened = evaluate(
            &Toy::always_succeeding(),
            &model,
            &config(2, &[ORACLE]),
            &|_, _, _| {},
        )
        .unwrap();
        let full = evaluate(
            &Toy::always_succeeding(),
            &model,
            &config(0, &[ORACLE]),
            &|_, _, _| {},
        )
        .unwrap();
        assert_eq!(costs(&screened, ORACLE), costs(&full, ORACLE));
        let work = screened.total_work();
        assert_eq!(work.oracle_pairs, 3 * pairs_per_sequence);
        assert_eq!(work.oracle_rollouts, 3 * pairs_per_sequence * 2);
        assert_eq!(work.oracle_screened_rollouts, work.oracle_rollouts);
        assert_eq!(
            full.total_work().oracle_rollouts,
            3 * pairs_per_sequence * r
        );
        // Run beside the unscreened oracle, the screened one still reads 2 of each pair's 6.
        let beside = evaluate(
            &Toy::always_succeeding(),
            &model,
            &config(2, &[ORACLE, ORACLE_FULL]),
            &|_, _, _| {},
        )
        .unwrap()
        .total_work();
        assert_eq!(beside.oracle_rollouts, 3 * pairs_per_sequence * r);
        assert_eq!(beside.oracle_screened_rollouts, 3 * pairs_per_sequence * 2);
        // Each sequence learns its pool (2) and, for the oracle, every task (6).
        assert!(screened.work.iter().all(|w| w.learns == 2 + n));
    }

    #[test]
    fn the_cba_grid_reports_every_threshold_and_names_the_cheapest() {
        let model = toy_model();
        let config = EvaluationConfig {
            pretrained_levels: vec![2, 0],
            sequences: 2,
            n_tasks: 5,
            policies: ["adl", "cba:0.5"].map(String::from).to_vec(),
            cba_grid: vec![0.9, 0.2, 0.5],
            ..EvaluationConfig::default()
        };
        let r = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
        let grid = r.cba_grid.clone().unwrap();
        assert_eq!(grid.thetas, [0.2, 0.5, 0.9]);
        assert_eq!(grid.levels, [0, 2]);
        for (theta, row) in grid.thetas.iter().zip(&grid.mean_cost) {
            for (level, cost) in grid.levels.iter().zip(row) {
                let p = r
                    .points
                    .iter()
                    .find(|p| p.policy == cba_name(*theta) && p.pretrained == *level)
                    .unwrap();
                assert_eq!(p.mean_cost, *cost);
            }
        }
        let means: Vec<f64> = grid
            .mean_cost
            .iter()
            .map(|row| (row[0] + row[1]) / 2.0)
            .collect();
        let best = means.iter().cloned().fold(f64::INFINITY, f64::min);
        let k = grid
            .thetas
            .iter()
            .position(|t| *t == grid.best_theta)
            .unwrap();
        assert_eq!(means[k], best);
        // cba:0.5 is both compared and in the grid: run once.
        assert_eq!(r.points.iter().filter(|p| p.policy == "cba:0.5").count(), 2);
        let csv = String::from_utf8(cba_grid_csv(&grid).unwrap()).unwrap();
        assert!(
            csv.starts_with("theta,cost_at_0,cost_at_2,mean_over_levels\n0.2,"),
            "{csv}"
        );
        let mut bad = config.clone();
        bad.cba_grid = vec![1.5];
        assert!(evaluate(&Toy::default(), &model, &bad, &|_, _, _| {}).is_err());
    }

    #[test]
    fn cost_settings_share_the_sequences_and_change_the_plans() {
        let model = toy_model();
        let config = EvaluationConfig {
            pretrained_levels: vec![0],
            sequences: 2,
            n_tasks: 5,
            policies: ["adl", "delegate"].map(String::from).to_vec(),
            ..EvaluationConfig::default()
        };
        let settings = cost_sweep();
        assert_eq!(settings.len(), 5);
        assert_eq!(settings[0], config.costs);
        let reports =
            evaluate_costs(&Toy::default(), &model, &config, &settings, &|_, _, _| {}).unwrap();
        assert_eq!(reports.len(), 5);
        for (r, c) in reports.iter().zip(&settings) {
            assert_eq!(r.config.costs, *c);
            for e in r.executions.iter().filter(|e| e.policy == "delegate") {
                assert_eq!(e.realised_cost, 5.0 * c.hum);
            }
        }
        // The paper's setting alone gives the same report as in the sweep, but for the work:
        // the sweep's counts the skills every setting's plans learned (each once).
        let alone = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
        for (a, b) in alone.work.iter().zip(&reports[0].work) {
            assert!(a.learns <= b.learns, "{a:?} {b:?}");
        }
        let (learned_alone, learned_sweep) =
            (alone.total_work().learns, reports[0].total_work().learns);
        assert!(
            learned_alone < learned_sweep,
            "the other settings learn more"
        );
        assert!(reports.iter().all(|r| r.work == reports[0].work));
        assert_eq!(
            EvaluationReport {
                work: Vec::new(),
                ..alone
            },
            EvaluationReport {
                work: Vec::new(),
                ..reports[0].clone()
            }
        );
    }

    #[test]
    fn replanning_policies_run_beside_the_others_and_recover_from_a_world_where_nothing_fails() {
        let model = toy_model();
        let config = EvaluationConfig {
            pretrained_levels: vec![0, 2],
            sequences: 3,
            n_tasks: 6,
            policies: ["adl", REPLAN, REPLAN_FIXED, REPLAN_FREE_ORDER, ORACLE]
                .map(String::from)
                .to_vec(),
            oracle_rollouts: 4,
            ..EvaluationConfig::default()
        };
        let report = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
        assert_eq!(report.executions.len(), 3 * 2 * 5);
        let c = &config.costs;
        for e in &report.executions {
            assert_eq!(e.demos + e.delegations + e.attempts, 6, "{e:?}");
            let cost = e.demos as f64 * c.demo
                + e.delegations as f64 * c.hum
                + e.attempts as f64 * c.rob
                + e.failures as f64 * c.fail;
            assert!((cost - e.realised_cost).abs() < 1e-9, "{e:?}");
        }
        // Re-planning starts from ADL's plan: the same expected cost.
        let expected = |policy: &str| -> Vec<f64> {
            report
                .executions
                .iter()
                .filter(|e| e.policy == policy)
                .map(|e| e.expected_cost)
                .collect()
        };
        for (a, b) in expected("adl").iter().zip(expected(REPLAN)) {
            assert!((a - b).abs() < 1e-9);
        }
        assert_eq!(
            report.replan.len(),
            2 * 3,
            "three re-planning policies at two levels"
        );
        assert_eq!(
            report,
            evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap(),
            "deterministic"
        );
        // With fixed estimates the re-plan of the remaining tasks is the rest of ADL's plan
        // (the library grows as the plan said), whatever the outcomes: the same executions.
        for world in [Toy::default(), Toy::always_succeeding()] {
            let r = evaluate(&world, &model, &config, &|_, _, _| {}).unwrap();
            let run = |policy: &str| -> Vec<(f64, usize, usize)> {
                r.executions
                    .iter()
                    .filter(|e| e.policy == policy)
                    .map(|e| (e.realised_cost, e.demos, e.failures))
                    .collect()
            };
            assert_eq!(run(REPLAN_FIXED), run("adl"), "{world:?}");
        }
    }

    #[test]
    fn shards_of_an_evaluation_merge_into_the_whole_run() {
        let model = toy_model();
        let config = EvaluationConfig {
            pretrained_levels: vec![0, 2],
            sequences: 5,
            n_tasks: 5,
            policies: ["adl", "ad", REPLAN, ORACLE].map(String::from).to_vec(),
            oracle_rollouts: 3,
            ..EvaluationConfig::default()
        };
        let costs = cost_sweep();
        let whole =
            evaluate_costs(&Toy::default(), &model, &config, &costs[..2], &|_, _, _| {}).unwrap();
        let shard = |index: usize| {
            let c = EvaluationConfig {
                shard: Some(Shard { index, count: 2 }),
                ..config.clone()
            };
            evaluate_costs(&Toy::default(), &model, &c, &costs[..2], &|_, _, _| {}).unwrap()
        };
        let (a, b) = (shard(0), shard(1));
        assert!(a[0].executions.iter().all(|e| e.sequence % 2 == 0));
        assert_eq!(merge_shards(&[b.clone(), a.clone()]).unwrap(), whole);
        let e = merge_shards(std::slice::from_ref(&a))
            .unwrap_err()
            .to_string();
        assert!(e.contains("sequences [1, 3] of 5 are in no shard"), "{e}");
        let e = merge_shards(&[a.clone(), a.clone()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("sequence 0 is in two shards"), "{e}");
        let mut other = b.clone();
        other[0].config.seed = 9;
        assert!(
            merge_shards(&[a, other])
                .unwrap_err()
                .to_string()
                .contains("another evaluation")
        );
    }

    #[test]
    fn policy_names_are_the_papers() {
        assert_eq!(display_name("cba:0.2"), "CBA (θ=0.2)");
        assert_eq!(display_name("adl"), "ADL");
        assert_eq!(display_name(ORACLE), "ADL (oracle)");
    }
}

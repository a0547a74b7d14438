//! Evaluation: plans built from the precondition model, executed in the domain's simulator.
//!
//! This reproduces the paper's block-insertion experiment (total cost of 20 tasks against the
//! number of pre-trained skills). For each of `sequences` random task sequences and each
//! pretraining level k:
//!
//! 1. the robot's library holds the skills learned on the first k tasks of a pretraining pool
//!    sampled from D (levels are nested, so a higher level only adds skills);
//! 2. the precondition model fills the planning tables ([`crate::tables::Tables`]): the
//!    predicted success of each library skill on each task, and `T[j][i]`, the predicted
//!    success on task i of the skill a demonstration on task j would teach;
//! 3. every policy plans on those tables (the oracle on measured rates instead);
//! 4. each plan is executed in the simulator by one executor ([`execute`]): a learn runs the
//!    skill learner on the task (and costs `demo`), a delegate costs `hum`, an act runs the
//!    chosen skill once with fresh execution noise and costs `rob`, plus `fail` when it fails.
//!
//! Comparisons are paired: all policies and levels see the same sequences, a task learned by two
//! policies yields the same skill, and acting on task i of a sequence draws the same execution
//! noise whatever the policy, so differences between policies come from their decisions alone.
//! Generic over [`Domain`]: a second domain is evaluated by the same code.
//!
//! The stages, each in its file: draw the sequences ([`sequences`]), learn the pools' skills
//! and, at most once each, the sequence tasks' ([`skills`]), measure the oracle's rates
//! ([`oracle`]), plan ([`planning`]), execute ([`execute`]), summarise ([`report`], with the
//! trace of [`trace`]); shards of a run are joined by [`merge`].

mod config;
mod csv;
mod execute;
mod merge;
mod names;
mod oracle;
mod planning;
mod report;
mod sequences;
mod skills;
#[cfg(test)]
mod tests;
mod trace;

use adl_domain::{Domain, Progress};
use adl_planner::Costs;
use adl_precond::Predictor;
use anyhow::{Context, Result};

pub use config::{EvaluationConfig, ORACLE, ORACLE_FULL, REPLAN_FIXED, cba_name, cost_sweep};
pub use csv::{cba_grid_csv, points_csv};
pub use merge::merge_shards;
pub use names::{costs_title, display_name};
pub use report::{
    CbaGrid, EvaluationReport, Execution, Point, ReplanGain, SequenceWork, paired, realised_costs,
    shown_points,
};
pub use trace::{
    EvaluationTrace, ExecutionTrace, ExecutionTraceOf, NamedSequenceTrace, SequenceTrace,
    SequenceTraceOf, TraceStep, TraceStepOf,
};

use crate::tables::{self, Tables};
use config::Policies;
use oracle::{Measured, measure};
use planning::{level_tables, plan_runs};
use sequences::{Sequence, draw_sequences};
use skills::{TaskSkills, learn_pool};

/// Seed streams of the evaluation.
mod stream {
    pub const PRETRAIN_TASK: u64 = 10;
    pub const PRETRAIN_LEARN: u64 = 11;
    pub const SEQUENCE_TASK: u64 = 12;
    pub const SEQUENCE_LEARN: u64 = 13;
    pub const EXECUTE: u64 = 14;
    pub const ORACLE_MEASURE: u64 = 15;
}

/// Run the evaluation of `config` for `domain` with `model` filling the tables.
///
/// `on_progress(phase, done, total)` is called after each step of a phase (learning,
/// measuring, executing).
pub fn evaluate<D: Domain>(
    domain: &D,
    model: &Predictor,
    config: &EvaluationConfig,
    on_progress: &Progress<'_>,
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
    on_progress: &Progress<'_>,
) -> Result<Vec<EvaluationReport>> {
    config.check()?;
    let policies = Policies::of(config)?;
    let mut sequences = draw_sequences(domain, config);
    learn_pool(domain, &mut sequences, config, on_progress);
    let skills = TaskSkills::new(domain, &sequences, config);
    let measured = if policies.oracle() {
        skills.learn(
            every_task(config),
            "learn every task's skill (oracle)",
            on_progress,
        );
        measure(
            domain,
            &sequences,
            &skills,
            config,
            policies.full_oracle(),
            on_progress,
        )
    } else {
        Vec::new()
    };
    // The model's tables of each evaluated sequence with its whole pool, for the trace.
    let pool_tables: Vec<Option<Tables>> = sequences
        .iter()
        .enumerate()
        .map(|(s, seq)| {
            config
                .is_active(s)
                .then(|| level_tables(seq, config.max_level(), model, &config.costs))
                .transpose()
        })
        .collect::<Result<_>>()?;
    let mut reports = Vec::with_capacity(cost_settings.len());
    for costs in cost_settings {
        let runs = plan_runs(&sequences, model, config, &policies, &measured, costs)?;
        let demonstrated: Vec<(usize, usize)> = runs
            .iter()
            .flat_map(|r| r.learns.iter().map(|&i| (r.sequence, i)))
            .collect();
        skills.learn(demonstrated, "learn demonstrated skills", on_progress);
        let done = execute::execute_all(
            domain,
            model,
            &sequences,
            runs,
            &skills,
            &measured,
            config.seed,
            on_progress,
        )?;
        let (executions, traces): (Vec<Execution>, Vec<ExecutionTrace>) = done.into_iter().unzip();
        let known = known_transfer(domain, model, &sequences, &pool_tables, &skills)?;
        let trace = sequence_traces(
            &sequences,
            &pool_tables,
            &measured,
            &executions,
            traces,
            known,
        );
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
    let work = work(&sequences, config, &skills, &measured);
    for r in &mut reports {
        r.work = work.clone();
    }
    Ok(reports)
}

/// Every task of every evaluated sequence, `(sequence, task)`.
fn every_task(config: &EvaluationConfig) -> Vec<(usize, usize)> {
    (0..config.sequences)
        .filter(|&s| config.is_active(s))
        .flat_map(|s| (0..config.n_tasks).map(move |i| (s, i)))
        .collect()
}

/// The trace of every evaluated sequence: its tasks, the model's tables with the whole pool as
/// the library (`pool_tables`, `None` for a sequence this run does not evaluate), the oracle's
/// measured ones, and its executions in report order.
fn sequence_traces<D: Domain>(
    sequences: &[Sequence<D>],
    pool_tables: &[Option<Tables>],
    measured: &[Measured],
    executions: &[Execution],
    traces: Vec<ExecutionTrace>,
    mut known: Vec<Option<Known>>,
) -> Vec<SequenceTrace> {
    let mut traces = executions.iter().zip(traces).peekable();
    let mut out = Vec::new();
    for (s, (seq, tables)) in sequences.iter().zip(pool_tables).enumerate() {
        let Some(tables) = tables else { continue };
        let (model_transfer_known, model_transfer_known_sd) =
            match known.get_mut(s).and_then(Option::take) {
                Some((table, sd)) => (Some(table), sd),
                None => (None, None),
            };
        let mut mine = Vec::new();
        while let Some((_, t)) = traces.next_if(|(e, _)| e.sequence == s) {
            mine.push(t);
        }
        out.push(SequenceTrace {
            sequence: s,
            tasks: seq.tasks.iter().map(|t| t.id.clone()).collect(),
            pool: seq.pool.iter().map(|t| t.id.clone()).collect(),
            model_pool: tables.pre.clone(),
            model_transfer: tables.transfer.clone(),
            measured_pool: measured.get(s).map(|m| m.screened.pool.clone()),
            measured_transfer: measured
                .get(s)
                .map(|m| trace::measured_transfer(&m.screened.seq)),
            model_transfer_known,
            model_spread: tables.spread.clone(),
            model_transfer_known_sd,
            executions: mine,
        });
    }
    out
}

/// A transfer table with its unknown cells (`None`).
type KnownTable = Vec<Vec<Option<f64>>>;

/// A known transfer cell: the prediction and its spread (where the model has one).
type KnownCell = (f64, Option<f64>);

/// The known transfer table and its spreads (where the model has them).
type Known = (KnownTable, Option<KnownTable>);

/// For a skill-aware model, each evaluated sequence's transfer table as the model predicts it
/// once each learned skill is known (`None` where this run did not learn the skill, and on the
/// diagonal); `None` per sequence for a model of the tasks only, or one not evaluated here.
fn known_transfer<D: Domain>(
    domain: &D,
    model: &Predictor,
    sequences: &[Sequence<D>],
    pool_tables: &[Option<Tables>],
    skills: &TaskSkills<D>,
) -> Result<Vec<Option<Known>>> {
    let described = model.skill_features() > 0 && !domain.skill_feature_names().is_empty();
    sequences
        .iter()
        .zip(pool_tables)
        .enumerate()
        .map(|(s, (seq, tables))| {
            if !described || tables.is_none() {
                return Ok(None);
            }
            let tasks: Vec<Vec<f64>> = seq.tasks.iter().map(|t| t.features.clone()).collect();
            let rows = (0..tasks.len())
                .map(|j| match skills.learned_skill(s, j) {
                    None => Ok(vec![None; tasks.len()]),
                    Some(skill) => {
                        let (row, sd) =
                            tables::learned_row(model, &tasks, j, &domain.skill_features(skill))?;
                        Ok(row
                            .into_iter()
                            .enumerate()
                            .map(|(i, p)| (i != j).then(|| (p, sd.as_ref().map(|sd| sd[i]))))
                            .collect())
                    }
                })
                .collect::<Result<Vec<Vec<Option<KnownCell>>>>>()?;
            let table = |f: &dyn Fn(&KnownCell) -> Option<f64>| -> KnownTable {
                rows.iter()
                    .map(|row| row.iter().map(|c| c.as_ref().and_then(f)).collect())
                    .collect()
            };
            let sd = (model.info().spread.is_some()).then(|| table(&|c| c.1));
            Ok(Some((table(&|c| Some(c.0)), sd)))
        })
        .collect()
}

/// What the simulator did for each evaluated sequence, over every cost setting.
fn work<D: Domain>(
    sequences: &[Sequence<D>],
    config: &EvaluationConfig,
    skills: &TaskSkills<D>,
    measured: &[Measured],
) -> Vec<SequenceWork> {
    (0..sequences.len())
        .filter(|&s| config.is_active(s))
        .map(|s| {
            let m = measured.get(s);
            SequenceWork {
                sequence: s,
                learns: config.max_level() + skills.learned(s),
                oracle_pairs: m.map_or(0, |m| m.pairs),
                oracle_rollouts: m.map_or(0, |m| m.rollouts),
                oracle_screened_rollouts: m.map_or(0, |m| m.screened_rollouts),
            }
        })
        .collect()
}

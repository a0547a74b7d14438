//! The one executor: every run of an evaluation (a plan followed, the oracle's plan, a
//! re-planning session) is a [`crate::session::Session`] driven through its sequence in the
//! domain. A learn teaches the task's skill, an act runs the session's skill once with the
//! execution noise every policy draws on that task, a delegate does nothing in the simulator;
//! the session charges every decision ([`crate::session::Session::observe`]), so every policy
//! is costed by the same code.

use std::sync::atomic::{AtomicU64, Ordering};

use adl_domain::{Domain, derive_seed};
use adl_planner::{Action, SkillRef};
use adl_precond::Predictor;
use anyhow::Result;
use rayon::prelude::*;

use super::oracle::{Measured, Rates};
use super::planning::Run;
use super::report::Execution;
use super::sequences::Sequence;
use super::skills::TaskSkills;
use super::stream;
use super::trace::{ExecutionTrace, TraceStep};
use crate::tables::learned_row;
use adl_domain::Progress;

/// Execute every run, in parallel; the results in the order of `runs`. Progress counts the
/// re-planning runs (those that plan while they execute).
#[allow(clippy::too_many_arguments)]
pub(crate) fn execute_all<D: Domain>(
    domain: &D,
    model: &Predictor,
    sequences: &[Sequence<D>],
    runs: Vec<Run>,
    skills: &TaskSkills<D>,
    measured: &[Measured],
    seed: u64,
    on_progress: &Progress<'_>,
) -> Result<Vec<(Execution, ExecutionTrace)>> {
    let replanning = runs.iter().filter(|r| r.session.config.replan).count() as u64;
    let done = AtomicU64::new(0);
    runs.into_par_iter()
        .map(|run| {
            let replans = run.session.config.replan;
            let s = run.sequence;
            let out = execute(
                domain,
                model,
                &sequences[s],
                run,
                skills,
                measured.get(s).map(|m| &m.screened),
                seed,
            );
            if replans {
                on_progress(
                    "re-plan and execute",
                    done.fetch_add(1, Ordering::Relaxed) + 1,
                    replanning,
                );
            }
            out
        })
        .collect()
}

/// Drive `run`'s session through its sequence: a learn teaches the task's skill, an act runs
/// the skill the session chose once, with the execution noise every policy draws on that task
/// (an act without a skill fails), and its outcome goes back to the session before it decides
/// the next task. A re-planning session is told each skill it learns, when the model takes
/// the skill's description ([`crate::session::Session::skill_learned`]): it plans on from what the model
/// predicts of that skill. The trace records each task, with the oracle's measured rate of the
/// skill (`measured`) where it has one.
fn execute<D: Domain>(
    domain: &D,
    model: &Predictor,
    seq: &Sequence<D>,
    run: Run,
    skills: &TaskSkills<D>,
    measured: Option<&Rates>,
    seed: u64,
) -> Result<(Execution, ExecutionTrace)> {
    let Run {
        sequence: s,
        level: k,
        policy,
        mut session,
        ..
    } = run;
    let mut e = Execution {
        sequence: s,
        pretrained: k,
        policy: policy.clone(),
        expected_cost: 0.0,
        realised_cost: 0.0,
        demos: 0,
        delegations: 0,
        attempts: 0,
        failures: 0,
    };
    let mut steps = Vec::with_capacity(seq.tasks.len());
    let mut total = 0.0;
    while let Some(d) = session.next()? {
        let i = d.index;
        let outcome = match d.action {
            Action::Learn => {
                skills.get(s, i);
                e.demos += 1;
                None
            }
            Action::Delegate => {
                e.delegations += 1;
                None
            }
            Action::Act => {
                e.attempts += 1;
                let skill = match d.skill {
                    Some(SkillRef::Pretrained(Some(l))) => Some(&seq.pool_skills[l]),
                    Some(SkillRef::Learned(j)) => Some(skills.get(s, j)),
                    Some(SkillRef::Pretrained(None)) | None => None,
                };
                let success = skill.is_some_and(|skill| {
                    domain.execute(
                        skill,
                        &seq.tasks[i].task,
                        derive_seed(seed, &[stream::EXECUTE, s as u64, i as u64]),
                    )
                });
                if !success {
                    e.failures += 1;
                }
                Some(success)
            }
        };
        let step = session.observe(&d.task, outcome)?;
        if d.action == Action::Learn && session.config.replan && model.skill_features() > 0 {
            let description = domain.skill_features(skills.get(s, i));
            if !description.is_empty() {
                let tasks: Vec<Vec<f64>> = seq.tasks.iter().map(|t| t.features.clone()).collect();
                let (row, sd) = learned_row(model, &tasks, i, &description)?;
                session.skill_learned(i, row, sd)?;
            }
        }
        total += step.cost;
        let measured = d.skill.and_then(|skill| {
            let m = measured?;
            match skill {
                SkillRef::Pretrained(Some(l)) => m.pool_rate(l, i),
                SkillRef::Learned(j) => m.learned_rate(j, i),
                SkillRef::Pretrained(None) => None,
            }
        });
        steps.push(TraceStep {
            index: i,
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
    Ok((
        e,
        ExecutionTrace {
            pretrained: k,
            policy,
            steps,
        },
    ))
}

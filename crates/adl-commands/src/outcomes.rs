//! `outcomes`: the acts one policy of a figure executed (its `trace.json`), as a CSV of
//! outcomes in the format `train --base` patches a model with and `session --record` writes:
//! every act's skill (the task it was learned on), the task it ran on, and whether it
//! succeeded. A figure run in a world (`figure --shift ...`) is a stand-in for a robot's
//! sessions there: the same executor, the same plans.

use std::path::{Path, PathBuf};

use adl_data::fsutil;
use adl_data::own_data::{OutcomeRow, outcomes_csv};
use adl_domain::Domain;
use adl_eval::evaluation::EvaluationTrace;
use adl_planner::Action;
use anyhow::{Context, Result, bail, ensure};

use crate::domains::{self, Registered, WithDomain};
use crate::or_default;

/// `outcomes`' arguments.
#[derive(Clone, Debug)]
pub struct OutcomesRequest {
    /// The domain of the figure (default block insertion).
    pub domain: String,
    /// Its directory of files (default: the domain's).
    pub scenes: Option<PathBuf>,
    /// The figure's `trace.json`.
    pub trace: PathBuf,
    /// The policy whose acts are taken (`adl`, `adl-replan`, ...).
    pub policy: String,
    /// At most this many outcomes, the first in session order ([`session_order`]); `None`:
    /// all.
    pub limit: Option<usize>,
    /// The CSV to write (replaced).
    pub out: PathBuf,
}

/// What `outcomes` wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct OutcomesReport {
    /// Outcomes written.
    pub rows: usize,
    /// Of them, successes.
    pub successes: usize,
    /// Distinct skills.
    pub skills: usize,
    /// Sequences they came from.
    pub sequences: usize,
    /// Acts of the policy in the whole trace.
    pub available: usize,
}

/// Run `outcomes`.
pub fn outcomes(request: &OutcomesRequest) -> Result<OutcomesReport> {
    domains::with(&request.domain, Body(request))
}

struct Body<'a>(&'a OutcomesRequest);

impl WithDomain for Body<'_> {
    type Out = OutcomesReport;

    fn run<R: Registered>(self, entry: &R) -> Result<OutcomesReport> {
        let request = self.0;
        let dir = or_default(&request.scenes, entry.defaults().scenes);
        let (domain, _) = entry.load(&dir)?;
        let trace: EvaluationTrace = fsutil::read_json(&request.trace)
            .with_context(|| format!("{} is not a figure's trace.json", request.trace.display()))?;
        let rows = rows(&domain, entry, &trace, &request.policy, &request.trace)?;
        let available = rows.len();
        let taken: Vec<(usize, OutcomeRow)> = rows
            .into_iter()
            .take(request.limit.unwrap_or(usize::MAX))
            .collect();
        let mut skills: Vec<&str> = taken.iter().map(|(_, r)| r.train_task.as_str()).collect();
        skills.sort_unstable();
        skills.dedup();
        let mut sequences: Vec<usize> = taken.iter().map(|(s, _)| *s).collect();
        sequences.sort_unstable();
        sequences.dedup();
        let report = OutcomesReport {
            rows: taken.len(),
            successes: taken.iter().filter(|(_, r)| r.success).count(),
            skills: skills.len(),
            sequences: sequences.len(),
            available,
        };
        let rows: Vec<OutcomeRow> = taken.into_iter().map(|(_, r)| r).collect();
        let names = domain.feature_names();
        let csv = outcomes_csv(&names, &domain.skill_feature_names(), &rows, true)?;
        fsutil::write_atomic(&request.out, &csv)?;
        Ok(report)
    }
}

/// The order in which the (sequence, level) sessions of a trace are taken: in round `r`, each
/// sequence `s` in turn at the level `levels[(s + r) % L]`, so the first outcomes come from as
/// many sequences (task lists) as there are, at every level alike, as a lab's first sessions
/// would (rather than one sequence at every level first). Returns indices into `sessions`
/// (pairs of sequence index and level).
pub fn session_order(sessions: &[(usize, usize)]) -> Vec<usize> {
    let mut levels: Vec<usize> = sessions.iter().map(|&(_, l)| l).collect();
    levels.sort_unstable();
    levels.dedup();
    let rank = |l: usize| levels.binary_search(&l).unwrap_or(0);
    let n = levels.len().max(1);
    let mut order: Vec<usize> = (0..sessions.len()).collect();
    // Round of a session: how far its level is past the sequence's first level.
    order.sort_by_key(|&k| {
        let (s, l) = sessions[k];
        ((rank(l) + n - s % n) % n, s, k)
    });
    order
}

/// Every act of `policy` in the trace with an outcome, in [`session_order`], with its sequence.
fn rows<R: Registered>(
    domain: &R::D,
    entry: &R,
    trace: &EvaluationTrace,
    policy: &str,
    path: &Path,
) -> Result<Vec<(usize, OutcomeRow)>> {
    let policies: Vec<&str> = {
        let mut p: Vec<&str> = trace
            .sequences
            .iter()
            .flat_map(|s| s.executions.iter().map(|e| e.policy.as_str()))
            .collect();
        p.sort_unstable();
        p.dedup();
        p
    };
    ensure!(
        policies.contains(&policy),
        "{} has no executions of policy {policy:?} (it has {})",
        path.display(),
        policies.join(", ")
    );
    let features = |id: &str| -> Result<Vec<f64>> {
        let task = domain.task_from_id(id).with_context(|| {
            format!(
                "{}: {id:?} is not a task of the {} domain (expected {})",
                path.display(),
                R::DEFAULTS.name,
                entry.id_form(domain)
            )
        })?;
        Ok(domain.features(&task))
    };
    let mut sessions: Vec<(usize, usize)> = Vec::new();
    let mut rows: Vec<Vec<(usize, OutcomeRow)>> = Vec::new();
    for seq in &trace.sequences {
        for exec in seq.executions.iter().filter(|e| e.policy == policy) {
            let mut out = Vec::new();
            for step in &exec.steps {
                let (Action::Act, Some(skill), Some(success)) =
                    (step.action, &step.skill, step.success)
                else {
                    continue;
                };
                let train_task = skill_task(skill).with_context(|| {
                    format!(
                        "{}: sequence {}: skill {skill:?}",
                        path.display(),
                        seq.sequence
                    )
                })?;
                let Some(test_task) = seq.tasks.get(step.index) else {
                    bail!(
                        "{}: sequence {}: step of task {} of {}",
                        path.display(),
                        seq.sequence,
                        step.index,
                        seq.tasks.len()
                    );
                };
                out.push((
                    seq.sequence,
                    OutcomeRow {
                        train: features(train_task)?,
                        test: features(test_task)?,
                        skill: None,
                        success,
                        train_task: train_task.to_string(),
                        test_task: test_task.clone(),
                    },
                ));
            }
            sessions.push((seq.sequence, exec.pretrained));
            rows.push(out);
        }
    }
    let mut out = Vec::new();
    for k in session_order(&sessions) {
        out.append(&mut rows[k]);
    }
    Ok(out)
}

/// The id of the task a trace's skill name was learned on: `pretrained:<id>`, or the position
/// id `NN:<id>` of a sequence task.
fn skill_task(name: &str) -> Result<&str> {
    if let Some(id) = name.strip_prefix("pretrained:") {
        return Ok(id);
    }
    adl_eval::plan::task_of_position_id(name)
        .context("not a skill name (pretrained:<task id> or NN:<task id>)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sessions_rotate_levels_over_the_sequences() {
        // 3 sequences x levels 0, 2, 4 in trace order.
        let sessions: Vec<(usize, usize)> =
            (0..3).flat_map(|s| [0, 2, 4].map(|l| (s, l))).collect();
        let got: Vec<(usize, usize)> = session_order(&sessions)
            .into_iter()
            .map(|k| sessions[k])
            .collect();
        assert_eq!(
            got,
            [
                (0, 0),
                (1, 2),
                (2, 4),
                (0, 2),
                (1, 4),
                (2, 0),
                (0, 4),
                (1, 0),
                (2, 2),
            ]
        );
    }

    #[test]
    fn skill_names_give_their_tasks() {
        assert_eq!(
            skill_task("pretrained:env1@0.01,0.02").unwrap(),
            "env1@0.01,0.02"
        );
        assert_eq!(skill_task("03:env2@0.1,0.2").unwrap(), "env2@0.1,0.2");
        assert!(skill_task("pretrained").is_err());
        assert!(skill_task("x:y").is_err());
    }
}

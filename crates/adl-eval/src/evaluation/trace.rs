//! The trace of an evaluation: each sequence task by task, as `view figure` shows it and a
//! figure's `trace.json` holds it. In memory an act's skill is a [`SkillRef`] (level k's
//! library is the first k skills of the sequence's pretraining pool: [`SequenceTrace`]); in
//! `trace.json` it is text ([`NamedSequenceTrace`], [`SequenceTrace::named`]),
//! `pretrained:<pool task id>` or the position id (`NN:<task id>`) of the sequence task it was
//! learned on.

use adl_planner::{Action, SkillRef};
use serde::{Deserialize, Serialize};

use super::config::EvaluationConfig;
use crate::plan::position_id;

/// One task of an executed plan, as the viewer's timeline shows it.
pub type TraceStep = TraceStepOf<SkillRef>;

/// The tasks of one executed plan in the order they were done.
pub type ExecutionTrace = ExecutionTraceOf<SkillRef>;

/// One sequence of an evaluation task by task, its skills as [`SkillRef`]s.
pub type SequenceTrace = SequenceTraceOf<SkillRef>;

/// One sequence of an evaluation task by task, its skills by name (what `trace.json` holds).
pub type NamedSequenceTrace = SequenceTraceOf<String>;

/// One task of an executed plan with its skill as `S` (a [`SkillRef`] in memory, its name in
/// `trace.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceStepOf<S> {
    /// The task's position in its sequence (0-based).
    pub index: usize,
    /// What the policy chose.
    pub action: Action,
    /// For `act`: the skill acted with (a pool skill of the level's library, or the skill of
    /// the sequence task it was learned on); `None` when no library skill was predicted to
    /// succeed.
    pub skill: Option<S>,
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

/// The tasks of one executed plan in the order they were done, skills as `S`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecutionTraceOf<S> {
    /// Number of pre-trained skills.
    pub pretrained: usize,
    /// Policy name.
    pub policy: String,
    /// Every task, in the order of execution; the last step's `total` is the execution's
    /// realised cost.
    pub steps: Vec<TraceStepOf<S>>,
}

/// One sequence of an evaluation as the viewer shows it: its tasks, the model's and the
/// simulator's success tables, and every executed plan task by task, skills as `S`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceTraceOf<S> {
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
    /// The oracle's measured `model_transfer`: `Some(rate)` for j < i, the pairs it measured;
    /// `None` (`null` in `trace.json`) on the diagonal and for j > i, which it never measured, so
    /// a reader cannot take them for a measured 0.
    pub measured_transfer: Option<Vec<Vec<Option<f64>>>>,
    /// A skill-aware model's `model_transfer` once each skill is known:
    /// `model_transfer_known[j][i]` predicts the skill learned on task j, given its
    /// description, on task i (what a re-planning session plans on after learning it); `None`
    /// (`null`) on the diagonal and where this run never learned the skill. Absent for a model
    /// of the tasks only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_transfer_known: Option<Vec<Vec<Option<f64>>>>,
    /// The spreads of `model_pool` and `model_transfer` (`pre` and `transfer`), in logits,
    /// where the model has them ([`crate::tables::Spreads`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_spread: Option<crate::tables::Spreads>,
    /// The spreads of `model_transfer_known`, where the model has them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_transfer_known_sd: Option<Vec<Vec<Option<f64>>>>,
    /// Every plan executed on this sequence, by level then policy (the order of
    /// [`super::EvaluationReport::executions`]).
    pub executions: Vec<ExecutionTraceOf<S>>,
}

/// The oracle's measured transfer table as the trace holds it: the rate where j < i (the pairs
/// it measured), `None` on the diagonal and above it.
pub(super) fn measured_transfer(seq: &[Vec<f64>]) -> Vec<Vec<Option<f64>>> {
    seq.iter()
        .enumerate()
        .map(|(j, row)| {
            row.iter()
                .enumerate()
                .map(|(i, &rate)| (j < i).then_some(rate))
                .collect()
        })
        .collect()
}

impl SequenceTrace {
    /// The name of skill `s` in text: `pretrained:<pool task id>`, or the position id of the
    /// sequence task it was learned on.
    pub fn skill_name(&self, s: SkillRef) -> String {
        match s {
            SkillRef::Learned(j) => position_id(j, &self.tasks[j]),
            pretrained => pretrained.name(|l| self.pool.get(l).map(String::as_str), |_| ""),
        }
    }

    /// The trace with every skill by name ([`SequenceTrace::skill_name`]): what `trace.json`
    /// holds.
    pub fn named(&self) -> NamedSequenceTrace {
        let executions = self
            .executions
            .iter()
            .map(|e| ExecutionTraceOf {
                pretrained: e.pretrained,
                policy: e.policy.clone(),
                steps: e
                    .steps
                    .iter()
                    .map(|s| TraceStepOf {
                        skill: s.skill.map(|k| self.skill_name(k)),
                        index: s.index,
                        action: s.action,
                        predicted: s.predicted,
                        measured: s.measured,
                        success: s.success,
                        cost: s.cost,
                        total: s.total,
                    })
                    .collect(),
            })
            .collect();
        SequenceTraceOf {
            sequence: self.sequence,
            tasks: self.tasks.clone(),
            pool: self.pool.clone(),
            model_pool: self.model_pool.clone(),
            model_transfer: self.model_transfer.clone(),
            measured_pool: self.measured_pool.clone(),
            measured_transfer: self.measured_transfer.clone(),
            model_transfer_known: self.model_transfer_known.clone(),
            model_spread: self.model_spread.clone(),
            model_transfer_known_sd: self.model_transfer_known_sd.clone(),
            executions,
        }
    }
}

/// What a figure's `trace.json` holds: the evaluation's settings and each sequence task by
/// task, skills by name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationTrace {
    /// The settings (those of `report.json`).
    pub config: EvaluationConfig,
    /// The sequences, in order.
    pub sequences: Vec<NamedSequenceTrace>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trace_writes_skills_by_name() {
        let step = |skill| TraceStepOf {
            index: 2,
            action: Action::Act,
            skill,
            predicted: Some(0.5),
            measured: None,
            success: Some(true),
            cost: 10.0,
            total: 30.0,
        };
        let trace = SequenceTrace {
            sequence: 3,
            tasks: vec!["a".into(), "b".into(), "c".into()],
            pool: vec!["p0".into(), "p1".into()],
            model_pool: vec![vec![0.1; 3]; 2],
            model_transfer: vec![vec![0.2; 3]; 3],
            measured_pool: None,
            measured_transfer: None,
            model_transfer_known: None,
            model_spread: None,
            model_transfer_known_sd: None,
            executions: vec![ExecutionTraceOf {
                pretrained: 2,
                policy: "adl".into(),
                steps: vec![
                    step(Some(SkillRef::Pretrained(Some(1)))),
                    step(Some(SkillRef::Learned(1))),
                    step(None),
                ],
            }],
        };
        let named = trace.named();
        let skills: Vec<Option<&str>> = named.executions[0]
            .steps
            .iter()
            .map(|s| s.skill.as_deref())
            .collect();
        assert_eq!(skills, [Some("pretrained:p1"), Some("02:b"), None]);
        assert_eq!(
            (&named.tasks, &named.pool, named.sequence),
            (&trace.tasks, &trace.pool, 3)
        );
        // The typed form (a shard's file) reads back as it was.
        let back: SequenceTrace =
            serde_json::from_str(&serde_json::to_string(&trace).unwrap()).unwrap();
        assert_eq!(back, trace);
    }
}

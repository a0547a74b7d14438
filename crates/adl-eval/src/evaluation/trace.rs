//! The trace of an evaluation: each sequence task by task, as `view figure` shows it and a
//! figure's `trace.json` holds it. In memory an act's skill is a [`SkillRef`] (level k's
//! library is the first k skills of the sequence's pretraining pool); in `trace.json` it is
//! text, `pretrained:<pool task id>` or the position id (`NN:<task id>`) of the sequence task
//! it was learned on, made when the file is written and read back when it is read.

use adl_planner::{Action, SkillRef};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::config::EvaluationConfig;
use crate::plan::position_id;

/// One task of an executed plan, as the viewer's timeline shows it.
pub type TraceStep = TraceStepOf<SkillRef>;

/// The tasks of one executed plan in the order they were done.
pub type ExecutionTrace = ExecutionTraceOf<SkillRef>;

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

impl<S> ExecutionTraceOf<S> {
    /// The same trace with every skill `f(skill)`.
    fn map_skills<T, E>(self, f: impl Fn(S) -> Result<T, E>) -> Result<ExecutionTraceOf<T>, E> {
        let steps = self
            .steps
            .into_iter()
            .map(|s| {
                Ok(TraceStepOf {
                    skill: s.skill.map(&f).transpose()?,
                    index: s.index,
                    action: s.action,
                    predicted: s.predicted,
                    measured: s.measured,
                    success: s.success,
                    cost: s.cost,
                    total: s.total,
                })
            })
            .collect::<Result<_, E>>()?;
        Ok(ExecutionTraceOf {
            pretrained: self.pretrained,
            policy: self.policy,
            steps,
        })
    }
}

/// One sequence of an evaluation as the viewer shows it: its tasks, the model's and the
/// simulator's success tables, and every executed plan task by task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "text::Sequence", try_from = "text::Sequence")]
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
    /// [`super::EvaluationReport::executions`]).
    pub executions: Vec<ExecutionTrace>,
}

impl SequenceTrace {
    /// The name of skill `s` in text: `pretrained:<pool task id>`, or the position id of the
    /// sequence task it was learned on.
    pub fn skill_name(&self, s: SkillRef) -> String {
        let learned = |j: usize| position_id(j, &self.tasks[j]);
        match s {
            SkillRef::Learned(j) => learned(j),
            pretrained => pretrained.name(|l| self.pool.get(l).map(String::as_str), |_| ""),
        }
    }

    /// The skill a name of [`SequenceTrace::skill_name`] names.
    fn skill_of(&self, name: &str) -> Result<SkillRef> {
        if let Some(id) = name.strip_prefix("pretrained:") {
            let l = self
                .pool
                .iter()
                .position(|p| p == id)
                .with_context(|| format!("skill {name:?}: {id:?} is not a pool task"))?;
            return Ok(SkillRef::Pretrained(Some(l)));
        }
        if name == adl_planner::PRETRAINED {
            return Ok(SkillRef::Pretrained(None));
        }
        let j = name
            .split_once(':')
            .and_then(|(pos, _)| pos.parse::<usize>().ok())
            .filter(|&p| p >= 1 && p <= self.tasks.len())
            .map(|p| p - 1)
            .with_context(|| format!("skill {name:?} is not a pool skill or a sequence task"))?;
        anyhow::ensure!(
            name == position_id(j, &self.tasks[j]),
            "skill {name:?} is not the sequence's task {}",
            j + 1
        );
        Ok(SkillRef::Learned(j))
    }
}

/// What a figure's `trace.json` holds: the evaluation's settings and each sequence task by task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationTrace {
    /// The settings (those of `report.json`).
    pub config: EvaluationConfig,
    /// The sequences, in order.
    pub sequences: Vec<SequenceTrace>,
}

/// `trace.json`'s form of a sequence: skills by name.
mod text {
    use serde::{Deserialize, Serialize};

    use super::ExecutionTraceOf;

    #[derive(Serialize, Deserialize)]
    pub struct Sequence {
        pub sequence: usize,
        pub tasks: Vec<String>,
        pub pool: Vec<String>,
        pub model_pool: Vec<Vec<f64>>,
        pub model_transfer: Vec<Vec<f64>>,
        pub measured_pool: Option<Vec<Vec<f64>>>,
        pub measured_transfer: Option<Vec<Vec<f64>>>,
        pub executions: Vec<ExecutionTraceOf<String>>,
    }
}

impl From<SequenceTrace> for text::Sequence {
    fn from(t: SequenceTrace) -> text::Sequence {
        let named = |s: SkillRef| Ok::<String, std::convert::Infallible>(t.skill_name(s));
        let executions = t
            .executions
            .iter()
            .cloned()
            .map(|e| e.map_skills(named).unwrap_or_else(|never| match never {}))
            .collect();
        text::Sequence {
            sequence: t.sequence,
            tasks: t.tasks,
            pool: t.pool,
            model_pool: t.model_pool,
            model_transfer: t.model_transfer,
            measured_pool: t.measured_pool,
            measured_transfer: t.measured_transfer,
            executions,
        }
    }
}

impl TryFrom<text::Sequence> for SequenceTrace {
    type Error = String;

    fn try_from(t: text::Sequence) -> Result<SequenceTrace, String> {
        let mut trace = SequenceTrace {
            sequence: t.sequence,
            tasks: t.tasks,
            pool: t.pool,
            model_pool: t.model_pool,
            model_transfer: t.model_transfer,
            measured_pool: t.measured_pool,
            measured_transfer: t.measured_transfer,
            executions: Vec::new(),
        };
        let skill = |name: String| {
            trace
                .skill_of(&name)
                .map_err(|e| format!("sequence {}: {e:#}", trace.sequence))
        };
        let executions = t
            .executions
            .into_iter()
            .map(|e| e.map_skills(skill))
            .collect::<Result<_, String>>()?;
        trace.executions = executions;
        Ok(trace)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trace_writes_skills_by_name_and_reads_them_back() {
        let step = |skill| TraceStep {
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
            executions: vec![ExecutionTrace {
                pretrained: 2,
                policy: "adl".into(),
                steps: vec![
                    step(Some(SkillRef::Pretrained(Some(1)))),
                    step(Some(SkillRef::Learned(1))),
                    step(None),
                ],
            }],
        };
        let text = serde_json::to_value(&trace).unwrap();
        let skills: Vec<&serde_json::Value> = (0..3)
            .map(|k| &text["executions"][0]["steps"][k]["skill"])
            .collect();
        assert_eq!(
            skills,
            [
                &"pretrained:p1".into(),
                &"02:b".into(),
                &serde_json::Value::Null
            ]
        );
        let back: SequenceTrace = serde_json::from_value(text.clone()).unwrap();
        assert_eq!(back, trace);
        let mut bad = text;
        bad["executions"][0]["steps"][1]["skill"] = "02:c".into();
        let e = serde_json::from_value::<SequenceTrace>(bad)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sequence 3: skill \"02:c\" is not the sequence's task 2"),
            "{e}"
        );
    }
}

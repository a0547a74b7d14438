//! The one place where the expected cost of an action sequence is computed: every policy (MIP,
//! baselines, exact search) reports costs computed here.
//!
//! Cost of task i (all costs in the user's cost unit):
//! * learn: `c_demo(i)` (the demonstration completes the task, so no failure cost is charged,
//!   and the skill learned on i joins the library);
//! * delegate: `c_hum(i)`;
//! * act: `c_rob(i) + (1 - p_i) c_fail(i)` with
//!   `p_i = max(rho_pre(i), max over learned j < i of T[j][i])`; the robot uses the skill that
//!   attains `p_i` (the pretrained library on ties, then the earliest learned task).

use serde::{Deserialize, Serialize};

use crate::PlanError;
use crate::problem::{PRETRAINED, Problem};

/// What is done on one task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Action {
    /// The robot attempts the task with its best skill.
    Act,
    /// A human does the task.
    Delegate,
    /// A human demonstrates the task (completing it); its skill joins the library.
    Learn,
}

impl Action {
    /// `"act"`, `"delegate"` or `"learn"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Action::Act => "act",
            Action::Delegate => "delegate",
            Action::Learn => "learn",
        }
    }
}

/// The decision on one task and its expected cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// The task's id.
    pub task: String,
    /// The action taken.
    pub action: Action,
    /// For `act`: the skill used, `"pretrained"` or the id of the learned task; otherwise `None`.
    pub skill: Option<String>,
    /// For `act`: the success probability p_i of that skill, in [0, 1]; otherwise `None`.
    pub success: Option<f64>,
    /// Expected cost of this task, in the user's cost unit.
    pub expected_cost: f64,
}

/// An action sequence with its per-task decisions and total expected cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// One decision per task, in task order.
    pub decisions: Vec<Decision>,
    /// Sum of the decisions' expected costs, in the user's cost unit.
    pub expected_cost: f64,
}

/// Where the best skill for a task comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Source {
    /// The pretrained library.
    Pretrained,
    /// The skill learned on this (0-based) task.
    Learned(usize),
}

/// The skill library as seen by the tasks still to come: for every task, the best success
/// probability among the pretrained library and the tasks learned so far.
pub(crate) struct Library {
    best: Vec<(f64, Source)>,
}

impl Library {
    /// The pretrained library only.
    pub(crate) fn new(problem: &Problem) -> Library {
        let best = (0..problem.n())
            .map(|i| (problem.rho_pre(i), Source::Pretrained))
            .collect();
        Library { best }
    }

    /// Best success probability on task `i` and the skill attaining it.
    pub(crate) fn best(&self, i: usize) -> (f64, Source) {
        self.best[i]
    }

    /// Add the skill learned on task `j`; it can only help the tasks after j. A strictly higher
    /// probability is needed to replace the current best, so ties keep the earlier source.
    pub(crate) fn learn(&mut self, problem: &Problem, j: usize) {
        for i in j + 1..problem.n() {
            let t = problem.transfer(j, i);
            if t > self.best[i].0 {
                self.best[i] = (t, Source::Learned(j));
            }
        }
    }
}

/// Expected cost of every task and the total for the action sequence `actions` (one per task).
pub fn evaluate(problem: &Problem, actions: &[Action]) -> Result<Evaluation, PlanError> {
    if actions.len() != problem.n() {
        return Err(PlanError::invalid(
            "actions",
            format!("{} actions given for {} tasks", actions.len(), problem.n()),
        ));
    }
    let mut library = Library::new(problem);
    let mut decisions = Vec::with_capacity(actions.len());
    for (i, &action) in actions.iter().enumerate() {
        let c = problem.task_costs(i);
        let (skill, success, cost) = match action {
            Action::Learn => (None, None, c.demo),
            Action::Delegate => (None, None, c.hum),
            Action::Act => {
                let (p, source) = library.best(i);
                let name = match source {
                    Source::Pretrained => PRETRAINED.to_string(),
                    Source::Learned(j) => problem.tasks[j].id.clone(),
                };
                (Some(name), Some(p), c.act(p))
            }
        };
        if action == Action::Learn {
            library.learn(problem, i);
        }
        decisions.push(Decision {
            task: problem.tasks[i].id.clone(),
            action,
            skill,
            success,
            expected_cost: cost,
        });
    }
    let expected_cost = decisions.iter().map(|d| d.expected_cost).sum();
    Ok(Evaluation {
        decisions,
        expected_cost,
    })
}

/// For a fixed set of learned tasks, the best action on every other task: act when its expected
/// cost is strictly below delegating, else delegate. This is optimal for that learn set, since
/// acting and delegating do not change the library.
pub(crate) fn best_actions_for_learn_set(problem: &Problem, learned: &[bool]) -> Vec<Action> {
    let mut library = Library::new(problem);
    let mut actions = Vec::with_capacity(problem.n());
    for (i, &is_learned) in learned.iter().enumerate() {
        if is_learned {
            actions.push(Action::Learn);
            library.learn(problem, i);
        } else {
            let c = problem.task_costs(i);
            let (p, _) = library.best(i);
            actions.push(if c.act(p) < c.hum {
                Action::Act
            } else {
                Action::Delegate
            });
        }
    }
    actions
}

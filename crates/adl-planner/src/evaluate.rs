//! The one place where the expected cost of an action sequence is computed: every policy (MIP,
//! baselines, exact search) reports costs computed here.
//!
//! Cost of task i (all costs in the user's cost unit):
//! * learn: `c_demo(i)` (the demonstration completes the task, so no failure cost is charged,
//!   and the skill learned on i joins the library);
//! * delegate: `c_hum(i)`;
//! * act: `c_rob(i) + (1 - p_i) c_fail(i)` with
//!   `p_i = max(rho_pre(i), max over learned j < i of T[j][i])`; the robot uses the skill that
//!   attains `p_i` (the pretrained library on ties, then the earliest learned task), as a
//!   [`SkillRef`].
//!
//! With a free order ([`evaluate_in_order`]) the tasks run in a chosen order and "learned j < i"
//! reads "learned on a task executed before i": the skill learned on task j serves any task
//! executed after it, with success probability T\[j\]\[i\] whatever j's place in the list.

use serde::{Deserialize, Serialize};

use crate::PlanError;
use crate::problem::Problem;
use crate::skill::SkillRef;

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

/// The decision on one task and its expected cost (as text: [`crate::NamedPlan`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The task's id.
    pub task: String,
    /// The action taken.
    pub action: Action,
    /// For `act`: the skill used (the pretrained library's, or the one learned on an earlier
    /// task); otherwise `None`.
    pub skill: Option<SkillRef>,
    /// For `act`: the success probability p_i of that skill, in [0, 1]; otherwise `None`.
    pub success: Option<f64>,
    /// Expected cost of this task, in the user's cost unit.
    pub expected_cost: f64,
}

/// An action sequence with its per-task decisions and total expected cost.
#[derive(Debug, Clone, PartialEq)]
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
        for (i, t) in problem.transfer_row(j).filter(|&(i, _)| i > j) {
            if t > self.best[i].0 {
                self.best[i] = (t, Source::Learned(j));
            }
        }
    }

    /// Add the skill learned on task `j` for the tasks `i != j` with `later(i)` (free order:
    /// the tasks not yet executed), using `transfer[j][i]` whatever the order of i and j.
    pub(crate) fn learn_where(
        &mut self,
        problem: &Problem,
        j: usize,
        later: impl Fn(usize) -> bool,
    ) {
        for (i, t) in problem.transfer_row(j).filter(|&(i, _)| i != j && later(i)) {
            if t > self.best[i].0 {
                self.best[i] = (t, Source::Learned(j));
            }
        }
    }
}

/// Expected cost of every task and the total for the action sequence `actions` (one per task),
/// the tasks executed in the given order.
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
        decisions.push(decide(problem, &library, i, action));
        if action == Action::Learn {
            library.learn(problem, i);
        }
    }
    let expected_cost = total_cost(&decisions);
    Ok(Evaluation {
        decisions,
        expected_cost,
    })
}

/// Expected cost of `actions` (one per task, in task order) when the tasks are executed in
/// `order` (0-based task indices, a permutation): a skill learned on task j serves every task
/// executed after j, with success probability `transfer[j][i]`. The decisions are returned in
/// task order.
pub fn evaluate_in_order(
    problem: &Problem,
    order: &[usize],
    actions: &[Action],
) -> Result<Evaluation, PlanError> {
    let n = problem.n();
    if actions.len() != n {
        return Err(PlanError::invalid(
            "actions",
            format!("{} actions given for {n} tasks", actions.len()),
        ));
    }
    check_permutation(order, n)?;
    let mut done = vec![false; n];
    let mut library = Library::new(problem);
    let mut decisions: Vec<Option<Decision>> = vec![None; n];
    for &i in order {
        decisions[i] = Some(decide(problem, &library, i, actions[i]));
        done[i] = true;
        if actions[i] == Action::Learn {
            library.learn_where(problem, i, |k| !done[k]);
        }
    }
    let decisions: Vec<Decision> = decisions.into_iter().flatten().collect();
    let expected_cost = total_cost(&decisions);
    Ok(Evaluation {
        decisions,
        expected_cost,
    })
}

/// The sum of the decisions' expected costs: 0 (not -0, the empty sum of `f64`'s `Sum`) for no
/// decisions.
fn total_cost(decisions: &[Decision]) -> f64 {
    decisions
        .iter()
        .fold(0.0, |total, d| total + d.expected_cost)
}

/// Check that `order` lists every task index `0..n` exactly once.
pub(crate) fn check_permutation(order: &[usize], n: usize) -> Result<(), PlanError> {
    if order.len() != n {
        return Err(PlanError::invalid(
            "order",
            format!("lists {} tasks, expected {n}", order.len()),
        ));
    }
    let mut seen = vec![false; n];
    for (k, &i) in order.iter().enumerate() {
        if i >= n || std::mem::replace(&mut seen[i], true) {
            return Err(PlanError::invalid(
                format!("order[{k}]"),
                format!("task index {i} is out of range or repeated"),
            ));
        }
    }
    Ok(())
}

/// The decision on task `i` for `action`, acting with the best skill of `library`.
fn decide(problem: &Problem, library: &Library, i: usize, action: Action) -> Decision {
    {
        let c = problem.task_costs(i);
        let (skill, success, cost) = match action {
            Action::Learn => (None, None, c.demo),
            Action::Delegate => (None, None, c.hum),
            Action::Act => {
                let (p, source) = library.best(i);
                let skill = match source {
                    Source::Pretrained => SkillRef::Pretrained(problem.tasks[i].pre_skill),
                    Source::Learned(j) => SkillRef::Learned(j),
                };
                (Some(skill), Some(p), c.act(p))
            }
        };
        Decision {
            task: problem.tasks[i].id.clone(),
            action,
            skill,
            success,
            expected_cost: cost,
        }
    }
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

/// Free order: the learned tasks first, then every other task, each group in task order. Any
/// order that runs the learned tasks first gives every other task the whole learn set, so this
/// one is optimal for its learn set.
pub fn learned_first(learned: &[bool]) -> Vec<usize> {
    let n = learned.len();
    (0..n)
        .filter(|&i| learned[i])
        .chain((0..n).filter(|&i| !learned[i]))
        .collect()
}

/// Free order, for a fixed learn set: the best action on every other task (act when strictly
/// cheaper than delegating with the best skill of the whole learn set), and the order
/// [`learned_first`].
pub(crate) fn best_free_actions_for_learn_set(
    problem: &Problem,
    learned: &[bool],
) -> (Vec<Action>, Vec<usize>) {
    let n = problem.n();
    // Row by row (the table is stored by source task): every task's best probability.
    let mut p: Vec<f64> = (0..n).map(|i| problem.rho_pre(i)).collect();
    for j in (0..n).filter(|&j| learned[j]) {
        for (i, t) in problem.transfer_row(j) {
            if i != j && t > p[i] {
                p[i] = t;
            }
        }
    }
    let actions = (0..n)
        .map(|i| {
            let c = problem.task_costs(i);
            if learned[i] {
                Action::Learn
            } else if c.act(p[i]) < c.hum {
                Action::Act
            } else {
                Action::Delegate
            }
        })
        .collect();
    (actions, learned_first(learned))
}

/// For a fixed learn set and order kind: the best actions and their expected cost (executed in
/// the given order, or learned tasks first for a free order).
pub(crate) fn plan_for_learn_set(
    problem: &Problem,
    order: crate::Order,
    learned: &[bool],
) -> Result<(Vec<Action>, f64), PlanError> {
    match order {
        crate::Order::Given => {
            let actions = best_actions_for_learn_set(problem, learned);
            let cost = evaluate(problem, &actions)?.expected_cost;
            Ok((actions, cost))
        }
        crate::Order::Free => {
            let (actions, run) = best_free_actions_for_learn_set(problem, learned);
            let cost = evaluate_in_order(problem, &run, &actions)?.expected_cost;
            Ok((actions, cost))
        }
    }
}

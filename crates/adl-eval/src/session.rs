//! A planning session a robot drives: [`Session::next`] gives the next decision (which task,
//! act / delegate / learn, which skill, its estimated success), [`Session::observe`] takes what
//! happened, and with a re-planning policy the rest of the sequence is planned again, with the
//! library as it now is and the success estimates updated by every outcome
//! ([`crate::beliefs`]).
//!
//! Policies:
//! - `adl`, `adl-free-order`: the paper's ADL, planned once at the start and followed (open
//!   loop);
//! - `adl-replan`, `adl-replan-free-order`: receding-horizon ADL: before each task the tasks
//!   still to do are planned again with the MIP; only the first decision is taken.
//!
//! A session is plain data (serde): saved after every step, it resumes where it was.

use adl_planner::{
    Action, CostOverrides, Costs, Order, PRETRAINED, Plan, Policy, Problem, SolverOptions, plan,
};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::beliefs::{Beliefs, Outcome, UpdatePrior};

/// Policy name of receding-horizon ADL in the given order.
pub const REPLAN: &str = "adl-replan";
/// Policy name of receding-horizon ADL in a free order.
pub const REPLAN_FREE_ORDER: &str = "adl-replan-free-order";

/// One task of a session's tables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableTask {
    /// Unique id.
    pub id: String,
    /// Cost overrides of the task.
    #[serde(default, skip_serializing_if = "CostOverrides::is_empty")]
    pub costs: CostOverrides,
}

/// What a session plans from: the tasks and the model's predictions, skill by skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tables {
    /// Default costs.
    pub costs: Costs,
    /// The tasks, in the given order.
    pub tasks: Vec<TableTask>,
    /// Names of the robot's library skills (a problem file's library is one skill,
    /// `pretrained`).
    pub library: Vec<String>,
    /// `pre[l][i]`: predicted success of library skill l on task i.
    pub pre: Vec<Vec<f64>>,
    /// `transfer[j][i]`: predicted success on task i of the skill a demonstration on task j
    /// teaches (the diagonal unused).
    pub transfer: Vec<Vec<f64>>,
}

impl Tables {
    /// The tables of a problem: its library is one skill, `pretrained`, whose success on each
    /// task is the task's `rho_pre`.
    pub fn from_problem(problem: &Problem) -> Tables {
        Tables {
            costs: problem.costs,
            tasks: problem
                .tasks
                .iter()
                .map(|t| TableTask {
                    id: t.id.clone(),
                    costs: t.costs,
                })
                .collect(),
            library: vec![PRETRAINED.to_string()],
            pre: vec![problem.tasks.iter().map(|t| t.rho_pre).collect()],
            // Dense here whichever way the problem file held it (`transfer_sparse`).
            transfer: problem.dense_transfer(),
        }
    }

    /// Number of tasks.
    pub fn n(&self) -> usize {
        self.tasks.len()
    }

    /// The problem of `tasks` (indices, in this order) for a robot whose success estimate of
    /// skill s on task i is `estimate(s, i)`, where s < L is library skill s and L + j the skill
    /// of task j, and whose library holds the skills `library`: `rho_pre` the best of them,
    /// `T` from the skills of `tasks` themselves.
    fn problem(
        &self,
        tasks: &[usize],
        library: &[usize],
        estimate: &dyn Fn(usize, usize) -> f64,
    ) -> Result<Problem> {
        let l = self.library.len();
        let rho_pre = tasks
            .iter()
            .map(|&i| library.iter().map(|&s| estimate(s, i)).fold(0.0, f64::max))
            .collect();
        let transfer = tasks
            .iter()
            .map(|&j| {
                tasks
                    .iter()
                    .map(|&i| if i == j { 0.0 } else { estimate(l + j, i) })
                    .collect()
            })
            .collect();
        let ids = tasks.iter().map(|&i| self.tasks[i].id.clone()).collect();
        let overrides = tasks.iter().map(|&i| self.tasks[i].costs).collect();
        Ok(Problem::from_tables(
            self.costs,
            rho_pre,
            transfer,
            Some(ids),
            Some(overrides),
        )?)
    }

    /// The model's prediction for skill `s` (library skill s < L, else the skill of task
    /// s - L) on task `i`.
    fn predicted(&self, s: usize, i: usize) -> f64 {
        let l = self.library.len();
        if s < l {
            self.pre[s][i]
        } else {
            self.transfer[s - l][i]
        }
    }

    fn check(&self) -> Result<()> {
        let n = self.n();
        ensure!(
            self.pre.len() == self.library.len(),
            "pre: {} rows for {} library skills",
            self.pre.len(),
            self.library.len()
        );
        for (l, row) in self.pre.iter().enumerate() {
            ensure!(
                row.len() == n,
                "pre[{l}]: {} entries for {n} tasks",
                row.len()
            );
        }
        // The problem of every task with the whole library checks the rest (ids, costs, T).
        let all: Vec<usize> = (0..n).collect();
        let library: Vec<usize> = (0..self.library.len()).collect();
        for (l, row) in self.pre.iter().enumerate() {
            for (i, &p) in row.iter().enumerate() {
                ensure!(
                    (0.0..=1.0).contains(&p),
                    "pre[{l}][{i}]: {p} is outside [0, 1]"
                );
            }
        }
        ensure!(
            self.transfer.len() == n,
            "transfer: has {} rows, expected {n} (one per task)",
            self.transfer.len()
        );
        self.problem(&all, &library, &|s, i| self.predicted(s, i))?;
        Ok(())
    }
}

/// How a session plans.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionConfig {
    /// The task order.
    pub order: Order,
    /// Re-plan the remaining tasks before each one (else plan once and follow the plan).
    pub replan: bool,
    /// The update of the estimates from outcomes (`None`: the model's predictions throughout).
    pub update: Option<UpdatePrior>,
    /// The MIP's options.
    pub options: SolverOptions,
}

impl SessionConfig {
    /// The configuration of a policy: `adl`, `adl-free-order` (open loop), `adl-replan`,
    /// `adl-replan-free-order` (re-planning, estimates updated with `update`).
    pub fn of_policy(
        policy: &str,
        update: Option<UpdatePrior>,
        options: SolverOptions,
    ) -> Result<SessionConfig> {
        let (order, replan) = match policy {
            "adl" => (Order::Given, false),
            "adl-free-order" => (Order::Free, false),
            REPLAN => (Order::Given, true),
            REPLAN_FREE_ORDER => (Order::Free, true),
            other => bail!(
                "policy: a session runs adl, adl-free-order, {REPLAN} or {REPLAN_FREE_ORDER}, not {other:?}"
            ),
        };
        Ok(SessionConfig {
            order,
            replan,
            update: if replan { update } else { None },
            options,
        })
    }
}

/// The decision a session hands out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NextStep {
    /// The task's index in the tables.
    pub index: usize,
    /// The task's id.
    pub task: String,
    /// What to do.
    pub action: Action,
    /// For `act`: the skill (`pretrained:<library skill>`, `pretrained` for a problem file's
    /// library, or the id of the task it was learned on); `None` when the library is empty.
    pub skill: Option<String>,
    /// For `act`: the skill's estimated success.
    pub success: Option<f64>,
    /// Expected cost of this task.
    pub expected_cost: f64,
    /// Expected cost of the rest of the plan, this task included.
    pub plan_cost: f64,
    /// For `act`: the skill's index (library skill s, or L + the task it was learned on).
    pub skill_index: Option<usize>,
}

/// A task done.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// The decision.
    pub decision: NextStep,
    /// For `act`: whether it succeeded.
    pub success: Option<bool>,
    /// What it cost.
    pub cost: f64,
}

/// A session: the tables, how it plans, what it has done and learned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Session {
    /// The policy's name.
    pub policy: String,
    /// The tables.
    pub tables: Tables,
    /// How it plans.
    pub config: SessionConfig,
    /// The tasks done, in order.
    pub steps: Vec<Step>,
    /// The outcomes seen and the estimates they imply.
    pub beliefs: Beliefs,
    /// The decision handed out and not yet observed.
    pub pending: Option<NextStep>,
    /// Open loop: the plan made at the start, in execution order.
    plan: Option<Vec<NextStep>>,
    /// Expected cost of the first plan.
    pub initial_expected_cost: Option<f64>,
}

impl Session {
    /// A session of `policy` on `tables` (checked), the estimates updated with `update` when the
    /// policy re-plans.
    pub fn new(
        tables: Tables,
        policy: &str,
        update: Option<UpdatePrior>,
        options: SolverOptions,
    ) -> Result<Session> {
        tables.check()?;
        let config = SessionConfig::of_policy(policy, update, options)?;
        Ok(Session {
            policy: policy.to_string(),
            tables,
            beliefs: Beliefs::new(config.update),
            config,
            steps: Vec::new(),
            pending: None,
            plan: None,
            initial_expected_cost: None,
        })
    }

    /// Whether every task is done.
    pub fn is_done(&self) -> bool {
        self.steps.len() == self.tables.n()
    }

    /// What the tasks done so far cost.
    pub fn total_cost(&self) -> f64 {
        self.steps.iter().map(|s| s.cost).sum()
    }

    /// The tasks not done yet, in the given order.
    pub fn remaining(&self) -> Vec<usize> {
        let done: Vec<usize> = self.steps.iter().map(|s| s.decision.index).collect();
        (0..self.tables.n()).filter(|i| !done.contains(i)).collect()
    }

    /// The skills of the library now: the library's own and those demonstrated so far.
    fn library_now(&self) -> Vec<usize> {
        let l = self.tables.library.len();
        (0..l)
            .chain(
                self.steps
                    .iter()
                    .filter(|s| s.decision.action == Action::Learn)
                    .map(|s| l + s.decision.index),
            )
            .collect()
    }

    /// The estimated success of skill `s` on task `i`.
    pub fn estimate(&self, s: usize, i: usize) -> f64 {
        self.beliefs.estimate(s, self.tables.predicted(s, i))
    }

    /// The skill's name in decisions.
    fn skill_name(&self, s: usize) -> String {
        let l = self.tables.library.len();
        if s < l {
            let name = &self.tables.library[s];
            if name == PRETRAINED {
                name.clone()
            } else {
                format!("{PRETRAINED}:{name}")
            }
        } else {
            self.tables.tasks[s - l].id.clone()
        }
    }

    /// The decision for task `i` with `action`, acting (when it does) with skill `skill` or
    /// else the library's best; `plan_cost` the expected cost of the plan it belongs to.
    fn step(&self, i: usize, action: Action, skill: Option<usize>, plan_cost: f64) -> NextStep {
        let c = self.tables.tasks[i].costs.apply(&self.tables.costs);
        let skill = match action {
            Action::Act => skill.or_else(|| {
                // The library's best (the first attaining it), if any skill predicts success.
                let mut best: Option<(usize, f64)> = None;
                for s in self.library_now() {
                    let p = self.estimate(s, i);
                    if p > best.map_or(0.0, |b| b.1) {
                        best = Some((s, p));
                    }
                }
                best.map(|b| b.0)
            }),
            _ => None,
        };
        let success = (action == Action::Act).then(|| skill.map_or(0.0, |s| self.estimate(s, i)));
        NextStep {
            index: i,
            task: self.tables.tasks[i].id.clone(),
            action,
            skill: skill.map(|s| self.skill_name(s)),
            success,
            expected_cost: match action {
                Action::Act => c.act(success.unwrap_or(0.0)),
                Action::Learn => c.demo,
                Action::Delegate => c.hum,
            },
            plan_cost,
            skill_index: skill,
        }
    }

    /// Plan `tasks` with the library and estimates as they are now.
    fn plan_now(&self, tasks: &[usize]) -> Result<Plan> {
        let problem = self
            .tables
            .problem(tasks, &self.library_now(), &|s, i| self.estimate(s, i))?;
        let policy = match self.config.order {
            Order::Given => Policy::Adl,
            Order::Free => Policy::AdlFreeOrder,
        };
        Ok(plan(&problem, &policy, &self.config.options)?)
    }

    /// The decisions of `plan` over `tasks`, in execution order.
    fn decisions(&self, plan: &Plan, tasks: &[usize]) -> Vec<NextStep> {
        let l = self.tables.library.len();
        let index = |id: &str| plan.decisions.iter().position(|d| d.task == id);
        let order: Vec<usize> = match &plan.order {
            Some(ids) => ids.iter().filter_map(|id| index(id)).collect(),
            None => (0..plan.decisions.len()).collect(),
        };
        order
            .into_iter()
            .map(|k| {
                let d = &plan.decisions[k];
                // A skill named by a task of the plan is that task's; `pretrained` is the
                // library's best.
                let skill = d
                    .skill
                    .as_deref()
                    .and_then(|s| plan.decisions.iter().position(|e| e.task == s))
                    .map(|j| l + tasks[j]);
                self.step(tasks[k], d.action, skill, plan.expected_cost)
            })
            .collect()
    }

    /// The next decision: the same one until its outcome is observed; `None` when every task
    /// is done.
    #[allow(clippy::should_implement_trait)] // a session is no iterator: next() waits for observe()
    pub fn next(&mut self) -> Result<Option<NextStep>> {
        if let Some(p) = &self.pending {
            return Ok(Some(p.clone()));
        }
        let remaining = self.remaining();
        if remaining.is_empty() {
            return Ok(None);
        }
        let next = if self.config.replan {
            let plan = self.plan_now(&remaining)?;
            self.initial_expected_cost.get_or_insert(plan.expected_cost);
            self.decisions(&plan, &remaining)
                .into_iter()
                .next()
                .context("a plan of the remaining tasks has a first decision")?
        } else {
            if self.plan.is_none() {
                let plan = self.plan_now(&remaining)?;
                self.initial_expected_cost = Some(plan.expected_cost);
                self.plan = Some(self.decisions(&plan, &remaining));
            }
            let planned = self.plan.as_ref().context("the plan was just made")?;
            let mut next = planned[self.steps.len()].clone();
            // The plan's skill, with the estimate of now (the model's, in open loop).
            if let Some(s) = next.skill_index {
                next = self.step(next.index, next.action, Some(s), next.plan_cost);
            }
            next
        };
        self.pending = Some(next.clone());
        Ok(Some(next))
    }

    /// Record the outcome of the decision handed out by [`Session::next`] for task `task`:
    /// `success` for an act (required), nothing for a learn (the demonstration was given) or a
    /// delegate. An outcome for another task, or without a decision waiting, is an error and
    /// changes nothing.
    pub fn observe(&mut self, task: &str, success: Option<bool>) -> Result<Step> {
        let Some(pending) = &self.pending else {
            bail!("no decision is waiting for an outcome (ask for the next decision first)");
        };
        ensure!(
            pending.task == task,
            "the decision waiting is for task {:?}, not {task:?}",
            pending.task
        );
        let c = self.tables.tasks[pending.index]
            .costs
            .apply(&self.tables.costs);
        let (cost, success) = match pending.action {
            Action::Act => {
                let Some(ok) = success else {
                    bail!(
                        "task {task:?} was acted on: its outcome needs \"success\": true or false"
                    );
                };
                (c.rob + if ok { 0.0 } else { c.fail }, Some(ok))
            }
            Action::Learn => (c.demo, None),
            Action::Delegate => (c.hum, None),
        };
        let pending = self.pending.take().context("checked above")?;
        if let (Some(s), Some(ok)) = (pending.skill_index, success) {
            self.beliefs.observe(Outcome {
                skill: s,
                predicted: self.tables.predicted(s, pending.index),
                success: ok,
            });
        }
        let step = Step {
            decision: pending,
            success,
            cost,
        };
        self.steps.push(step.clone());
        Ok(step)
    }

    /// Check a session read back (from a state file): everything [`Session::next`] and
    /// [`Session::observe`] rely on, so that a file edited by hand or broken is refused with
    /// an error naming the field instead of failing later. The tables are checked as
    /// [`Session::new`] checks them; every decision must name a task of the tables by index and
    /// id, with a skill the library had at the time; no task may be done twice or be both done
    /// and pending; an open-loop plan must hold a decision for every task; the estimates must be
    /// those its outcomes give.
    pub fn check(&self) -> Result<()> {
        self.tables.check().context("tables")?;
        let n = self.tables.n();
        let l = self.tables.library.len();
        let decision = |d: &NextStep, at: &str| -> Result<()> {
            ensure!(
                d.index < n,
                "{at}.index: {} is not a task ({n} tasks)",
                d.index
            );
            ensure!(
                d.task == self.tables.tasks[d.index].id,
                "{at}.task: {:?} is not task {} ({:?})",
                d.task,
                d.index,
                self.tables.tasks[d.index].id
            );
            if let Some(s) = d.skill_index {
                ensure!(s < l + n, "{at}.skill_index: {s} is not a skill");
            }
            for (field, v) in [
                ("expected_cost", d.expected_cost),
                ("plan_cost", d.plan_cost),
            ] {
                ensure!(v.is_finite() && v >= 0.0, "{at}.{field}: {v} is not a cost");
            }
            if let Some(p) = d.success {
                ensure!(
                    (0.0..=1.0).contains(&p),
                    "{at}.success: {p} is outside [0, 1]"
                );
            }
            Ok(())
        };
        let mut done = vec![false; n];
        let mut learned = vec![false; n];
        for (k, step) in self.steps.iter().enumerate() {
            let at = format!("steps[{k}]");
            decision(&step.decision, &format!("{at}.decision"))?;
            let i = step.decision.index;
            ensure!(
                !done[i],
                "{at}: task {:?} is done twice",
                step.decision.task
            );
            done[i] = true;
            if let Some(s) = step.decision.skill_index {
                ensure!(
                    s < l || learned[s - l],
                    "{at}.decision.skill_index: {s} names a skill not learned before it"
                );
            }
            ensure!(
                step.cost.is_finite() && step.cost >= 0.0,
                "{at}.cost: {} is not a cost",
                step.cost
            );
            ensure!(
                step.success.is_some() == (step.decision.action == Action::Act),
                "{at}.success: an act has an outcome, nothing else has"
            );
            if step.decision.action == Action::Learn {
                learned[i] = true;
            }
        }
        if let Some(p) = &self.pending {
            decision(p, "pending")?;
            ensure!(!done[p.index], "pending: task {:?} is already done", p.task);
            if let Some(s) = p.skill_index {
                ensure!(
                    s < l || learned[s - l],
                    "pending.skill_index: {s} names a skill not learned yet"
                );
            }
        }
        if let Some(plan) = &self.plan {
            ensure!(
                !self.config.replan,
                "plan: a re-planning session keeps no plan"
            );
            ensure!(
                plan.len() == n,
                "plan: {} decisions for {n} tasks",
                plan.len()
            );
            let mut planned = vec![false; n];
            for (k, d) in plan.iter().enumerate() {
                decision(d, &format!("plan[{k}]"))?;
                ensure!(
                    !planned[d.index],
                    "plan[{k}]: task {:?} planned twice",
                    d.task
                );
                planned[d.index] = true;
            }
            for (k, step) in self.steps.iter().enumerate() {
                ensure!(
                    step.decision.index == plan[k].index,
                    "steps[{k}]: task {:?} is not the plan's {:?}",
                    step.decision.task,
                    plan[k].task
                );
            }
        } else {
            ensure!(
                self.config.replan || (self.steps.is_empty() && self.pending.is_none()),
                "plan: an open-loop session that has begun needs its plan"
            );
        }
        if let Some(c) = self.initial_expected_cost {
            ensure!(
                c.is_finite() && c >= 0.0,
                "initial_expected_cost: {c} is not a cost"
            );
        }
        ensure!(
            self.beliefs.prior == self.config.update,
            "beliefs.prior: not the configuration's update"
        );
        for (k, o) in self.beliefs.outcomes.iter().enumerate() {
            ensure!(
                o.skill < l + n,
                "beliefs.outcomes[{k}].skill: {} is not a skill",
                o.skill
            );
            ensure!(
                (0.0..=1.0).contains(&o.predicted),
                "beliefs.outcomes[{k}].predicted: {} is outside [0, 1]",
                o.predicted
            );
        }
        ensure!(
            self.beliefs.refit() == self.beliefs,
            "beliefs: the estimates are not those its outcomes give"
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options() -> SolverOptions {
        SolverOptions::default()
    }

    /// Run a session to the end, outcomes from `world(skill, task)`.
    fn run(session: &mut Session, world: &dyn Fn(usize, usize) -> bool) -> Vec<Step> {
        while let Some(d) = session.next().unwrap() {
            let ok = d.skill_index.map(|s| world(s, d.index));
            let outcome = if d.action == Action::Act {
                Some(ok.unwrap_or(false))
            } else {
                None
            };
            session.observe(&d.task, outcome).unwrap();
        }
        session.steps.clone()
    }

    #[test]
    fn replanning_without_updates_follows_the_open_loop_plan_when_outcomes_are_as_expected() {
        for seed in 0..30 {
            let problem = adl_planner::generate::random(9, seed, 4);
            let tables = Tables::from_problem(&problem);
            for (open, replan) in [("adl", REPLAN), ("adl-free-order", REPLAN_FREE_ORDER)] {
                let mut a = Session::new(tables.clone(), open, None, options()).unwrap();
                let mut b = Session::new(tables.clone(), replan, None, options()).unwrap();
                let expected = |_: usize, _: usize| true;
                let (sa, sb) = (run(&mut a, &expected), run(&mut b, &expected));
                let key = |s: &Step| {
                    (
                        s.decision.index,
                        s.decision.action,
                        s.decision.skill.clone(),
                    )
                };
                assert_eq!(
                    sa.iter().map(key).collect::<Vec<_>>(),
                    sb.iter().map(key).collect::<Vec<_>>(),
                    "seed {seed}, {replan}"
                );
                let planned = adl_planner::plan(
                    &problem,
                    &Policy::named(open, 9, Order::Given).unwrap()[0],
                    &options(),
                )
                .unwrap();
                assert!((a.initial_expected_cost.unwrap() - planned.expected_cost).abs() < 1e-9);
            }
        }
    }

    /// Six tasks alike; the library's one skill is predicted to work on all of them (0.9), a
    /// demonstration on any would teach a skill a little better on the later ones (0.95), and
    /// demonstrations are cheap (60): acting with the library is the cheapest plan (6 x 20 =
    /// 120 against 60 + 5 x 15 = 135 for learning first).
    fn alike() -> Tables {
        let n = 6;
        Tables {
            costs: Costs {
                demo: 60.0,
                ..Costs::PAPER
            },
            tasks: (0..n)
                .map(|i| TableTask {
                    id: format!("t{i}"),
                    costs: CostOverrides::default(),
                })
                .collect(),
            library: vec!["lib".into()],
            pre: vec![vec![0.9; n]],
            transfer: (0..n)
                .map(|j| (0..n).map(|i| if i > j { 0.95 } else { 0.0 }).collect())
                .collect(),
        }
    }

    #[test]
    fn after_a_skill_fails_the_replan_stops_relying_on_it_and_where_the_model_is_right_nothing_changes()
     {
        let prior = Some(UpdatePrior::from_skill_sd(1.0));
        // The model is wrong about the library skill: it always fails.
        let mut s = Session::new(alike(), REPLAN, prior, options()).unwrap();
        let steps = run(&mut s, &|skill, _| skill != 0);
        assert_eq!(
            steps[0].decision.action,
            Action::Act,
            "it trusts the model first"
        );
        assert_eq!(steps[0].decision.skill.as_deref(), Some("pretrained:lib"));
        assert_eq!(steps[0].success, Some(false));
        let after: Vec<&Step> = steps[1..].iter().collect();
        assert!(
            after
                .iter()
                .all(|st| st.decision.skill.as_deref() != Some("pretrained:lib")),
            "the failing skill is not used again: {:?}",
            after
                .iter()
                .map(|st| (st.decision.action, st.decision.skill.clone()))
                .collect::<Vec<_>>()
        );
        // Open loop keeps sending it.
        let mut open = Session::new(alike(), "adl", None, options()).unwrap();
        let open_steps = run(&mut open, &|skill, _| skill != 0);
        assert!(
            open_steps
                .iter()
                .all(|st| st.decision.skill.as_deref() == Some("pretrained:lib"))
        );
        assert!(s.total_cost() < open.total_cost());
        // Where the model is right, re-planning with updates does what the open-loop plan does.
        let mut right = Session::new(alike(), REPLAN, prior, options()).unwrap();
        let mut open = Session::new(alike(), "adl", None, options()).unwrap();
        let (a, b) = (run(&mut right, &|_, _| true), run(&mut open, &|_, _| true));
        let key = |s: &Step| {
            (
                s.decision.index,
                s.decision.action,
                s.decision.skill.clone(),
            )
        };
        assert_eq!(
            a.iter().map(key).collect::<Vec<_>>(),
            b.iter().map(key).collect::<Vec<_>>()
        );
    }

    #[test]
    fn outcomes_out_of_order_are_errors_that_change_nothing_and_a_session_round_trips() {
        let mut s = Session::new(alike(), REPLAN, Some(UpdatePrior::DEFAULT), options()).unwrap();
        let e = s.observe("t0", Some(true)).unwrap_err().to_string();
        assert!(e.contains("no decision is waiting"), "{e}");
        let d = s.next().unwrap().unwrap();
        assert_eq!(
            s.next().unwrap().unwrap(),
            d,
            "the same decision until observed"
        );
        let before = s.clone();
        let e = s.observe("t3", Some(true)).unwrap_err().to_string();
        assert!(e.contains("waiting is for task \"t0\""), "{e}");
        let e = s.observe("t0", None).unwrap_err().to_string();
        assert!(e.contains("needs \"success\""), "{e}");
        assert_eq!(s, before, "errors change nothing");
        s.observe("t0", Some(false)).unwrap();
        let text = serde_json::to_string(&s).unwrap();
        let back: Session = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        let bad = Session::new(
            Tables {
                pre: vec![vec![1.5; 6]],
                ..alike()
            },
            REPLAN,
            None,
            options(),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(bad, "pre[0][0]: 1.5 is outside [0, 1]");
        assert!(Session::new(alike(), "cba:0.5", None, options()).is_err());
    }
    #[test]
    fn a_session_read_back_is_checked_and_a_broken_one_names_its_field() {
        // Every state a session passes through, open loop and re-planning, passes the check.
        for policy in ["adl", REPLAN] {
            let mut s =
                Session::new(alike(), policy, Some(UpdatePrior::DEFAULT), options()).unwrap();
            s.check().unwrap();
            while let Some(d) = s.next().unwrap() {
                s.check().unwrap();
                let ok = (d.action == Action::Act).then_some(d.index % 2 == 0);
                s.observe(&d.task, ok).unwrap();
                let back: Session =
                    serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
                back.check().unwrap_or_else(|e| panic!("{policy}: {e:#}"));
            }
        }
        // Broken copies of a session that has begun: each refused, naming the field.
        let mut s = Session::new(alike(), REPLAN, Some(UpdatePrior::DEFAULT), options()).unwrap();
        for _ in 0..2 {
            let d = s.next().unwrap().unwrap();
            s.observe(&d.task, (d.action == Action::Act).then_some(false))
                .unwrap();
        }
        s.next().unwrap().unwrap();
        let broken: [(&str, fn(&mut Session)); 6] = [
            ("steps[1].decision.index", |s| {
                s.steps[1].decision.index = 99
            }),
            ("steps[1]: task", |s| s.steps[1] = s.steps[0].clone()),
            ("pending.task", |s| {
                s.pending.as_mut().unwrap().task = "elsewhere".into()
            }),
            ("steps[0].cost", |s| s.steps[0].cost = f64::NAN),
            ("plan: an open-loop session", |s| s.config.replan = false),
            ("beliefs", |s| {
                if let Some(o) = s.beliefs.outcomes.first_mut() {
                    o.success = !o.success;
                } else {
                    s.beliefs.outcomes.push(crate::beliefs::Outcome {
                        skill: 0,
                        predicted: 0.5,
                        success: true,
                    });
                }
            }),
        ];
        for (field, breaks) in broken {
            let mut b = s.clone();
            breaks(&mut b);
            let e = format!("{:#}", b.check().unwrap_err());
            assert!(e.starts_with(field), "{field}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }
}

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

use adl_planner::{Action, Order, Plan, Policy, SkillRef, SolverOptions, plan};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::beliefs::{Beliefs, Outcome, UpdatePrior};
use crate::tables::Tables;

/// Policy name of receding-horizon ADL in the given order.
pub const REPLAN: &str = "adl-replan";
/// Policy name of receding-horizon ADL in a free order.
pub const REPLAN_FREE_ORDER: &str = "adl-replan-free-order";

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
    /// For `act`: the skill (a library skill, or the one learned on an earlier task; as text,
    /// [`Tables::skill_name`]); `None` when no skill of the library is predicted to succeed.
    pub skill: Option<SkillRef>,
    /// For `act`: the skill's estimated success.
    pub success: Option<f64>,
    /// Expected cost of this task.
    pub expected_cost: f64,
    /// Expected cost of the rest of the plan, this task included.
    pub plan_cost: f64,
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
    /// Open loop: the plan made at the start (or given, [`Session::following`]), in execution
    /// order.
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

    /// A session that follows `plan` (any policy's, made for [`Tables::problem_of_all`] of
    /// `tables`) to the end without changing it: how an open-loop plan is executed. Its
    /// decisions are those of the plan, each act with the plan's skill and the tables'
    /// success; a plan of other tasks, or one acting with a skill not learned before, is an
    /// error.
    pub fn following(tables: Tables, plan: &Plan) -> Result<Session> {
        tables.check()?;
        let n = tables.n();
        ensure!(
            plan.decisions.len() == n,
            "plan {}: {} decisions for {n} tasks",
            plan.policy,
            plan.decisions.len()
        );
        for (i, d) in plan.decisions.iter().enumerate() {
            ensure!(
                d.task == tables.tasks[i].id,
                "plan {}: decision {i} is for task {:?}, not {:?}",
                plan.policy,
                d.task,
                tables.tasks[i].id
            );
        }
        let order = plan.execution_order();
        let mut seen = vec![false; n];
        for &i in &order {
            ensure!(
                i < n && !std::mem::replace(&mut seen[i], true),
                "plan {}: its order repeats or leaves out a task",
                plan.policy
            );
            if let Some(SkillRef::Learned(j)) = plan.decisions[i].skill {
                ensure!(
                    j < n && seen[j] && j != i && plan.decisions[j].action == Action::Learn,
                    "plan {}: task {:?} acts with the skill of task {j}, not learned before it",
                    plan.policy,
                    plan.decisions[i].task
                );
            }
        }
        ensure!(
            order.len() == n,
            "plan {}: its order lists {} of {n} tasks",
            plan.policy,
            order.len()
        );
        let config = SessionConfig {
            order: if plan.order.is_some() {
                Order::Free
            } else {
                Order::Given
            },
            replan: false,
            update: None,
            options: SolverOptions::default(),
        };
        let mut session = Session {
            policy: plan.policy.clone(),
            tables,
            beliefs: Beliefs::new(None),
            config,
            steps: Vec::new(),
            pending: None,
            plan: None,
            initial_expected_cost: Some(plan.expected_cost),
        };
        let all: Vec<usize> = (0..n).collect();
        let library: Vec<SkillRef> = session.tables.library_skills().collect();
        session.plan = Some(session.decisions(plan, &all, &library));
        Ok(session)
    }

    /// Whether every task is done.
    pub fn is_done(&self) -> bool {
        self.steps.len() == self.tables.n()
    }

    /// What the tasks done so far cost (0 before the first).
    pub fn total_cost(&self) -> f64 {
        self.steps.iter().fold(0.0, |total, s| total + s.cost)
    }

    /// The tasks not done yet, in the given order.
    pub fn remaining(&self) -> Vec<usize> {
        let done: Vec<usize> = self.steps.iter().map(|s| s.decision.index).collect();
        (0..self.tables.n()).filter(|i| !done.contains(i)).collect()
    }

    /// The skills of the library now: the library's own and those demonstrated so far.
    fn library_now(&self) -> Vec<SkillRef> {
        self.tables
            .library_skills()
            .chain(
                self.steps
                    .iter()
                    .filter(|s| s.decision.action == Action::Learn)
                    .map(|s| SkillRef::Learned(s.decision.index)),
            )
            .collect()
    }

    /// The estimated success of skill `s` on task `i`.
    pub fn estimate(&self, s: SkillRef, i: usize) -> f64 {
        self.beliefs
            .estimate(s, self.tables.predicted(s, i), self.tables.sd(s, i))
    }

    /// The decision for task `i` with `action`, acting (when it does) with skill `skill` or
    /// else the library's best; `plan_cost` the expected cost of the plan it belongs to.
    fn step(&self, i: usize, action: Action, skill: Option<SkillRef>, plan_cost: f64) -> NextStep {
        let c = self.tables.tasks[i].costs.apply(&self.tables.costs);
        let skill = match action {
            Action::Act => skill.or_else(|| {
                // The library's best (the first attaining it), if any skill predicts success.
                let mut best: Option<(SkillRef, f64)> = None;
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
            skill,
            success,
            expected_cost: match action {
                Action::Act => c.act(success.unwrap_or(0.0)),
                Action::Learn => c.demo,
                Action::Delegate => c.hum,
            },
            plan_cost,
        }
    }

    /// Plan `tasks` with the library and estimates as they are now; the problem's library is
    /// `library` ([`Session::library_now`]).
    fn plan_now(&self, tasks: &[usize], library: &[SkillRef]) -> Result<Plan> {
        let problem = self
            .tables
            .problem(tasks, library, &|s, i| self.estimate(s, i))?;
        let policy = match self.config.order {
            Order::Given => Policy::Adl,
            Order::Free => Policy::AdlFreeOrder,
        };
        Ok(plan(&problem, &policy, &self.config.options)?)
    }

    /// The decisions of `plan`, made for the problem of `tasks` with the library `library`
    /// ([`Tables::problem`]), in execution order: the plan's skills are the session's
    /// (`Learned(j)`: the skill of `tasks[j]`; `Pretrained(Some(x))`: `library[x]`); an act
    /// without a skill acts with the library's best.
    fn decisions(&self, plan: &Plan, tasks: &[usize], library: &[SkillRef]) -> Vec<NextStep> {
        plan.execution_order()
            .into_iter()
            .map(|k| {
                let d = &plan.decisions[k];
                let skill = match d.skill {
                    Some(SkillRef::Learned(j)) => Some(SkillRef::Learned(tasks[j])),
                    Some(SkillRef::Pretrained(Some(x))) => library.get(x).copied(),
                    Some(SkillRef::Pretrained(None)) | None => None,
                };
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
            let library = self.library_now();
            let plan = self.plan_now(&remaining, &library)?;
            self.initial_expected_cost.get_or_insert(plan.expected_cost);
            self.decisions(&plan, &remaining, &library)
                .into_iter()
                .next()
                .context("a plan of the remaining tasks has a first decision")?
        } else {
            if self.plan.is_none() {
                let library = self.library_now();
                let plan = self.plan_now(&remaining, &library)?;
                self.initial_expected_cost = Some(plan.expected_cost);
                self.plan = Some(self.decisions(&plan, &remaining, &library));
            }
            let planned = self.plan.as_ref().context("the plan was just made")?;
            let mut next = planned[self.steps.len()].clone();
            // The plan's skill, with the estimate of now (the model's, in open loop).
            if let Some(s) = next.skill {
                next = self.step(next.index, next.action, Some(s), next.plan_cost);
            }
            next
        };
        self.pending = Some(next.clone());
        Ok(Some(next))
    }

    /// The skill a demonstration on task `j` taught is now known, and with it its predicted
    /// success on every task (`row`: the tables' `transfer[j]` anew, from the model given the
    /// skill's description, [`crate::tables::learned_row`]; `sd`: their spreads, where the
    /// tables hold spreads); later plans and estimates use it. A row of the wrong length or
    /// outside [0, 1], or a spread that is not a standard deviation, is an error and changes
    /// nothing.
    pub fn skill_learned(&mut self, j: usize, row: Vec<f64>, sd: Option<Vec<f64>>) -> Result<()> {
        let n = self.tables.n();
        ensure!(j < n, "task {j} is not one of the session's {n} tasks");
        ensure!(
            row.len() == n,
            "the learned skill's row has {} entries for {n} tasks",
            row.len()
        );
        if let Some((i, p)) = row
            .iter()
            .enumerate()
            .find(|(_, p)| !(0.0..=1.0).contains(*p))
        {
            bail!("the learned skill's success on task {i} is {p}, outside [0, 1]");
        }
        if let Some(sd) = &sd {
            ensure!(
                sd.len() == n,
                "the learned skill's spreads have {} entries for {n} tasks",
                sd.len()
            );
            if let Some(v) = sd.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                bail!("the learned skill's spread {v} is not a standard deviation");
            }
        }
        // A skill's outcomes so far were observed on the predictions before its description
        // was known; they keep those (each outcome holds its prediction and spread).
        if let (Some(spread), Some(sd)) = (self.tables.spread.as_mut(), sd) {
            spread.transfer[j] = sd;
        }
        self.tables.transfer[j] = row;
        Ok(())
    }

    /// Record the outcome of the decision handed out by [`Session::next`] for task `task`:
    /// `success` for an act (required), nothing for a learn (the demonstration was given) or a
    /// delegate. An outcome for another task, or without a decision waiting, is an error and
    /// changes nothing. Every decision's cost is charged here, and only here.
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
        if let (Some(s), Some(ok)) = (pending.skill, success) {
            self.beliefs.observe(Outcome {
                skill: s,
                predicted: self.tables.predicted(s, pending.index),
                success: ok,
                sd: self.tables.sd(s, pending.index),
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

    /// Whether `s` is a skill of these tables: a library skill it holds, or a task's.
    fn is_skill(&self, s: SkillRef) -> bool {
        match s {
            SkillRef::Pretrained(Some(l)) => l < self.tables.library.len(),
            SkillRef::Pretrained(None) => false,
            SkillRef::Learned(j) => j < self.tables.n(),
        }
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
        let (done, learned) = self.check_steps()?;
        if let Some(p) = &self.pending {
            self.check_decision(p, "pending")?;
            ensure!(!done[p.index], "pending: task {:?} is already done", p.task);
            ensure!(
                learned_before(p.skill, &learned),
                "pending.skill: {:?} names a skill not learned yet",
                p.skill
            );
        }
        self.check_plan()?;
        if let Some(c) = self.initial_expected_cost {
            ensure!(
                c.is_finite() && c >= 0.0,
                "initial_expected_cost: {c} is not a cost"
            );
        }
        self.check_beliefs()
    }

    /// One decision (`at` names it in errors): a task of the tables by index and id, a skill of
    /// the tables, costs and a success probability that are ones.
    fn check_decision(&self, d: &NextStep, at: &str) -> Result<()> {
        let n = self.tables.n();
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
        if let Some(s) = d.skill {
            ensure!(self.is_skill(s), "{at}.skill: {s:?} is not a skill");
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
    }

    /// The steps done: each a decision, no task twice, acts with skills learned before them;
    /// returns which tasks are done and which were learned.
    fn check_steps(&self) -> Result<(Vec<bool>, Vec<bool>)> {
        let n = self.tables.n();
        let mut done = vec![false; n];
        let mut learned = vec![false; n];
        for (k, step) in self.steps.iter().enumerate() {
            let at = format!("steps[{k}]");
            self.check_decision(&step.decision, &format!("{at}.decision"))?;
            let i = step.decision.index;
            ensure!(
                !done[i],
                "{at}: task {:?} is done twice",
                step.decision.task
            );
            done[i] = true;
            ensure!(
                learned_before(step.decision.skill, &learned),
                "{at}.decision.skill: {:?} names a skill not learned before it",
                step.decision.skill
            );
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
        Ok((done, learned))
    }

    /// An open-loop plan: a decision for every task, once each, the steps done in its order; a
    /// re-planning session keeps none.
    fn check_plan(&self) -> Result<()> {
        let n = self.tables.n();
        let Some(plan) = &self.plan else {
            ensure!(
                self.config.replan || (self.steps.is_empty() && self.pending.is_none()),
                "plan: an open-loop session that has begun needs its plan"
            );
            return Ok(());
        };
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
            self.check_decision(d, &format!("plan[{k}]"))?;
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
        Ok(())
    }

    /// The beliefs: the configuration's prior, outcomes of skills of the tables, and the
    /// estimates those outcomes give.
    fn check_beliefs(&self) -> Result<()> {
        ensure!(
            self.beliefs.prior == self.config.update,
            "beliefs.prior: not the configuration's update"
        );
        for (k, o) in self.beliefs.outcomes.iter().enumerate() {
            ensure!(
                self.is_skill(o.skill),
                "beliefs.outcomes[{k}].skill: {:?} is not a skill",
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

/// Whether `skill` is one a session may act with given which tasks were `learned` so far (a
/// library skill always is; a task's once it was learned).
fn learned_before(skill: Option<SkillRef>, learned: &[bool]) -> bool {
    !matches!(skill, Some(SkillRef::Learned(j)) if !learned[j])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tables::TableTask;
    use adl_planner::{CostOverrides, Costs};

    /// The library's first skill.
    const LIB: SkillRef = SkillRef::Pretrained(Some(0));

    fn options() -> SolverOptions {
        SolverOptions::default()
    }

    /// Run a session to the end, outcomes from `world(skill, task)`.
    fn run(session: &mut Session, world: &dyn Fn(SkillRef, usize) -> bool) -> Vec<Step> {
        while let Some(d) = session.next().unwrap() {
            let ok = d.skill.map(|s| world(s, d.index));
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
                let expected = |_: SkillRef, _: usize| true;
                let (sa, sb) = (run(&mut a, &expected), run(&mut b, &expected));
                let key = |s: &Step| (s.decision.index, s.decision.action, s.decision.skill);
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
            library: vec![Some("lib".into())],
            pre: vec![vec![0.9; n]],
            transfer: (0..n)
                .map(|j| (0..n).map(|i| if i > j { 0.95 } else { 0.0 }).collect())
                .collect(),
            spread: None,
        }
    }

    #[test]
    fn after_a_skill_fails_the_replan_stops_relying_on_it_and_where_the_model_is_right_nothing_changes()
     {
        let prior = Some(UpdatePrior::from_skill_sd(1.0));
        // The model is wrong about the library skill: it always fails.
        let mut s = Session::new(alike(), REPLAN, prior, options()).unwrap();
        let steps = run(&mut s, &|skill, _| skill != LIB);
        assert_eq!(
            steps[0].decision.action,
            Action::Act,
            "it trusts the model first"
        );
        assert_eq!(steps[0].decision.skill, Some(LIB));
        assert_eq!(s.tables.skill_name(LIB), "pretrained:lib");
        assert_eq!(steps[0].success, Some(false));
        let after: Vec<&Step> = steps[1..].iter().collect();
        assert!(
            after.iter().all(|st| st.decision.skill != Some(LIB)),
            "the failing skill is not used again: {:?}",
            after
                .iter()
                .map(|st| (st.decision.action, st.decision.skill))
                .collect::<Vec<_>>()
        );
        // Open loop keeps sending it.
        let mut open = Session::new(alike(), "adl", None, options()).unwrap();
        let open_steps = run(&mut open, &|skill, _| skill != LIB);
        assert!(open_steps.iter().all(|st| st.decision.skill == Some(LIB)));
        assert!(s.total_cost() < open.total_cost());
        // Where the model is right, re-planning with updates does what the open-loop plan does.
        let mut right = Session::new(alike(), REPLAN, prior, options()).unwrap();
        let mut open = Session::new(alike(), "adl", None, options()).unwrap();
        let (a, b) = (run(&mut right, &|_, _| true), run(&mut open, &|_, _| true));
        let key = |s: &Step| (s.decision.index, s.decision.action, s.decision.skill);
        assert_eq!(
            a.iter().map(key).collect::<Vec<_>>(),
            b.iter().map(key).collect::<Vec<_>>()
        );
    }

    #[test]
    fn a_learned_skill_known_to_fail_elsewhere_is_not_relied_on_by_the_replan() {
        // No library; the skill learned on t0 is predicted to do every later task, so the
        // plan learns t0 and acts with its skill on the rest. Once learned, its description
        // says it works nowhere else: the re-plan stops acting with it.
        let n = 5;
        let mut t = alike();
        t.pre = vec![vec![0.0; n + 1]];
        let skill0 = SkillRef::Learned(0);
        let mut s = Session::new(t.clone(), REPLAN, Some(UpdatePrior::DEFAULT), options()).unwrap();
        let first = s.next().unwrap().unwrap();
        assert_eq!(first.action, Action::Learn);
        s.observe("t0", None).unwrap();
        let mut told = s.clone();
        assert!(
            s.estimate(skill0, 1) > 0.9,
            "the model's prediction before the skill is known"
        );
        told.skill_learned(0, vec![0.0; n + 1], None).unwrap();
        assert_eq!(told.estimate(skill0, 1), 0.0);
        let untold = run(&mut s, &|_, _| true);
        let after = run(&mut told, &|_, _| true);
        let acts_with = |steps: &[Step]| {
            steps
                .iter()
                .filter(|st| st.decision.skill == Some(skill0) && st.decision.action == Action::Act)
                .count()
        };
        assert!(acts_with(&untold) >= 3, "{untold:?}");
        assert_eq!(acts_with(&after), 0, "{after:?}");
        // A row of the wrong length, outside [0, 1], or for no task changes nothing.
        let mut u = Session::new(t, REPLAN, None, options()).unwrap();
        let before = u.clone();
        for (j, row, msg) in [
            (
                0,
                vec![0.5; 2],
                "the learned skill's row has 2 entries for 6 tasks",
            ),
            (
                0,
                vec![1.5; 6],
                "the learned skill's success on task 0 is 1.5, outside [0, 1]",
            ),
            (
                9,
                vec![0.5; 6],
                "task 9 is not one of the session's 6 tasks",
            ),
        ] {
            assert_eq!(u.skill_learned(j, row, None).unwrap_err().to_string(), msg);
        }
        for (sd, msg) in [
            (
                vec![0.5; 2],
                "the learned skill's spreads have 2 entries for 6 tasks",
            ),
            (
                vec![-1.0; 6],
                "the learned skill's spread -1 is not a standard deviation",
            ),
        ] {
            let err = u.skill_learned(0, vec![0.5; 6], Some(sd)).unwrap_err();
            assert_eq!(err.to_string(), msg);
        }
        assert_eq!(u, before);
    }

    #[test]
    fn a_session_following_a_plan_hands_out_its_decisions_in_its_order() {
        let t = alike();
        let problem = t.problem_of_all().unwrap();
        for policy in [
            Policy::ActDelegate,
            Policy::Alm,
            Policy::Cba { theta: 0.5 },
            Policy::Adl,
            Policy::AdlFreeOrder,
            Policy::Delegate,
        ] {
            let p = plan(&problem, &policy, &options()).unwrap();
            let mut s = Session::following(t.clone(), &p).unwrap();
            s.check().unwrap();
            assert_eq!(s.initial_expected_cost, Some(p.expected_cost));
            let steps = run(&mut s, &|_, _| true);
            let done: Vec<usize> = steps.iter().map(|st| st.decision.index).collect();
            assert_eq!(done, p.execution_order(), "{policy}");
            for st in &steps {
                let d = &p.decisions[st.decision.index];
                assert_eq!(
                    (st.decision.action, st.decision.skill, st.decision.success),
                    (
                        d.action,
                        d.skill.map(|_| st.decision.skill.unwrap()),
                        d.success
                    ),
                    "{policy}"
                );
                assert_eq!(st.decision.expected_cost, d.expected_cost, "{policy}");
                if let Some(SkillRef::Learned(j)) = d.skill {
                    assert_eq!(st.decision.skill, Some(SkillRef::Learned(j)));
                }
            }
            s.check().unwrap();
        }
        // A plan of other tasks is refused.
        let other = plan(
            &adl_planner::generate::random(6, 1, 3),
            &Policy::Adl,
            &options(),
        )
        .unwrap();
        let e = Session::following(t, &other).unwrap_err().to_string();
        assert!(e.contains("is for task"), "{e}");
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
        type Breaks = fn(&mut Session);
        let broken: [(&str, Breaks); 6] = [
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
                        skill: LIB,
                        predicted: 0.5,
                        success: true,
                        sd: None,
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

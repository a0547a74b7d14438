//! adl-planner: plans which tasks a robot should act on, delegate to a human, or learn from a
//! demonstration ("Act, Delegate or Learn"), from probability tables.
//!
//! * [`Problem`]: costs (user's cost unit), pretrained success probabilities rho_pre(i) and the
//!   transfer table T\[j\]\[i\] (probabilities in [0, 1]); serde, validated by
//!   [`Problem::validate`] with errors naming the field.
//! * [`plan_all`]: what the command line and the Python package plan: several policies
//!   ([`Policy::named`]), the heuristics' bounds tightened by the MIP's. A plan's acts name
//!   their skill as a [`SkillRef`]; [`Plan::named`] writes a plan as text.
//! * [`plan`]: runs a [`Policy`]: the ADL MIP (HiGHS, [`mip::solve_adl`]), the paper's baselines
//!   ([`baselines`]), always-delegate, the facility-location greedy ([`greedy::greedy`]), the
//!   Lagrangian bound with local search ([`lagrange::lagrange`]), or the exact reference search
//!   ([`exact::exact_search`]).
//! * [`certify()`]: the Lagrangian plan certified further: reduced-cost fixing at its
//!   multipliers ([`fixing`]) and HiGHS on what is left, with a node and a time limit.
//! * [`Order`]: the tasks run in the given order (the paper), or the planner also chooses the
//!   order (`*-free-order` policies: a learned skill serves every task executed after it).
//! * [`evaluate()`] / [`evaluate_in_order`]: the expected cost of any action sequence; every
//!   policy's cost is computed by them.
//!
//! The crate does no file IO; [`generate`] makes seeded random instances for tests and
//! benchmarks, and [`bench`] measures the planners on them.

use std::fmt;
use std::str::FromStr;
use std::time::Instant;

use serde::{Deserialize, Serialize};

pub mod baselines;
pub mod bench;
pub mod certify;
pub mod evaluate;
pub mod exact;
pub mod fixing;
pub mod generate;
pub mod greedy;
pub mod lagrange;
mod local_search;
pub mod mip;
mod network;
pub mod problem;
pub mod skill;

pub use certify::{Branching, CertifyOptions, CertifyResult, certify};
pub use evaluate::{Action, Decision, Evaluation, evaluate, evaluate_in_order, learned_first};
pub use exact::{EXACT_MAX_TASKS, ExactResult, exact_search, exact_search_free, exhaustive_search};
pub use fixing::FixingCounts;
pub use greedy::{GreedyResult, greedy};
pub use lagrange::{LagrangeResult, lagrange};
pub use mip::{MipResult, solve_adl, solve_adl_ordered};
pub use problem::{CostOverrides, Costs, Problem, SparseTransfer, Task};
pub use skill::{PRETRAINED, SkillRef};

/// Errors of the planner; every message is one line naming the offending field or step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A field of the problem (or of the planner's input) is invalid.
    #[error("{field}: {message}")]
    Invalid {
        /// The field, e.g. `tasks[3].rho_pre`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// The problem JSON could not be parsed.
    #[error("invalid problem JSON: {0}")]
    Parse(String),
    /// The exact search was asked for too many tasks.
    #[error("exact search supports at most {max} tasks, the problem has {n}")]
    TooLarge {
        /// Number of tasks in the problem.
        n: usize,
        /// The limit, [`EXACT_MAX_TASKS`].
        max: usize,
    },
    /// The MIP would exceed [`SolverOptions::max_assignments`].
    #[error(
        "the MIP would have {assignments} assignment variables, above the limit of {max} (about 4.4 KB each): plan with the greedy or raise --max-assignments"
    )]
    ModelTooLarge {
        /// Assignment variables after pruning.
        assignments: usize,
        /// The limit.
        max: usize,
    },
    /// HiGHS failed or reported something unexpected.
    #[error("solver: {0}")]
    Solver(String),
}

impl PlanError {
    pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> PlanError {
        // A field or message may quote the user's text (a task id, say): one line whatever it
        // holds.
        PlanError::Invalid {
            field: adl_text::escape_controls(&field.into()),
            message: adl_text::escape_controls(&message.into()),
        }
    }
}

/// The order in which the tasks are executed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// The tasks arrive in the problem's order; a skill learned on task j serves tasks i > j
    /// (the paper).
    Given,
    /// The planner also chooses the order; a skill learned on task j serves every task executed
    /// after j. The plan runs the learned tasks first, which is optimal for its learn set.
    Free,
}

impl FromStr for Order {
    type Err = PlanError;

    fn from_str(s: &str) -> Result<Order, PlanError> {
        match s {
            "given" => Ok(Order::Given),
            "free" => Ok(Order::Free),
            _ => Err(PlanError::invalid(
                "order",
                format!("unknown order `{s}` (expected given or free)"),
            )),
        }
    }
}

/// A planning policy; parsed from `adl`, `ad`, `cba:THETA`, `alm`, `delegate`, `greedy`,
/// `lagrange`, `exact`, and `adl-free-order`, `greedy-free-order`, `lagrange-free-order`,
/// `exact-free-order`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Policy {
    /// The ADL mixed-integer program, solved by HiGHS.
    Adl,
    /// Act-Delegate: never learn; act when `c_rob + (1 - rho_pre) c_fail <= c_hum`.
    ActDelegate,
    /// Confidence-Based Autonomy: act when the best success probability is `> theta`, else
    /// learn (`theta` in [0, 1]).
    Cba {
        /// The confidence threshold, a probability in [0, 1].
        theta: f64,
    },
    /// Act-Learn Myopic: act when `c_rob + (1 - p) c_fail <= c_demo`, else learn.
    Alm,
    /// Delegate every task.
    Delegate,
    /// The facility-location greedy ([`greedy::greedy`]), within `H_n` of the optimum.
    Greedy,
    /// The Lagrangian bound and local search on the learn set ([`lagrange::lagrange`]): never
    /// dearer than the greedy, with a certified bound.
    Lagrange,
    /// The exact reference search (n <= [`EXACT_MAX_TASKS`]).
    Exact,
    /// The ADL MIP with a free order ([`mip::solve_adl_ordered`]).
    AdlFreeOrder,
    /// The greedy with a free order.
    GreedyFreeOrder,
    /// The Lagrangian bound and local search with a free order.
    LagrangeFreeOrder,
    /// The exact search with a free order ([`exact::exact_search_free`]).
    ExactFreeOrder,
}

impl Policy {
    /// The policies compared by `all`: ADL, AD, CBA(0.5), CBA(0.2) (the paper's two
    /// thresholds), ALM, always-delegate, the greedy, the Lagrangian policy, and the exact
    /// search when `n <=` [`EXACT_MAX_TASKS`]. With [`Order::Free`], the free-order ADL, greedy,
    /// Lagrangian policy (and exact search) come first and the given-order list follows for
    /// comparison.
    pub fn all(n: usize, order: Order) -> Vec<Policy> {
        let mut all = Vec::new();
        if order == Order::Free {
            all.extend([
                Policy::AdlFreeOrder,
                Policy::GreedyFreeOrder,
                Policy::LagrangeFreeOrder,
            ]);
            if n <= EXACT_MAX_TASKS {
                all.push(Policy::ExactFreeOrder);
            }
        }
        all.extend([
            Policy::Adl,
            Policy::ActDelegate,
            Policy::Cba { theta: 0.5 },
            Policy::Cba { theta: 0.2 },
            Policy::Alm,
            Policy::Delegate,
            Policy::Greedy,
            Policy::Lagrange,
        ]);
        if n <= EXACT_MAX_TASKS {
            all.push(Policy::Exact);
        }
        all
    }

    /// The policies a name asks for: `all` (the list of [`Policy::all`] for `n` tasks), or one
    /// policy by name; either in `order` (see [`Policy::in_order`]).
    pub fn named(name: &str, n: usize, order: Order) -> Result<Vec<Policy>, PlanError> {
        if name == "all" {
            Ok(Policy::all(n, order))
        } else {
            Ok(vec![name.parse::<Policy>()?.in_order(order)?])
        }
    }

    /// The order this policy plans in.
    pub fn order(&self) -> Order {
        match self {
            Policy::AdlFreeOrder
            | Policy::GreedyFreeOrder
            | Policy::LagrangeFreeOrder
            | Policy::ExactFreeOrder => Order::Free,
            _ => Order::Given,
        }
    }

    /// This policy planning in `order`: `adl`, `greedy`, `lagrange` and `exact` have free-order
    /// versions;
    /// `ad` and `delegate` never learn, so their plans are the same in every order; CBA and ALM
    /// are rules over the given order and have none (an error names them).
    pub fn in_order(self, order: Order) -> Result<Policy, PlanError> {
        match (order, self) {
            (Order::Given, p) => Ok(p),
            (Order::Free, Policy::Adl | Policy::AdlFreeOrder) => Ok(Policy::AdlFreeOrder),
            (Order::Free, Policy::Greedy | Policy::GreedyFreeOrder) => Ok(Policy::GreedyFreeOrder),
            (Order::Free, Policy::Lagrange | Policy::LagrangeFreeOrder) => {
                Ok(Policy::LagrangeFreeOrder)
            }
            (Order::Free, Policy::Exact | Policy::ExactFreeOrder) => Ok(Policy::ExactFreeOrder),
            (Order::Free, p @ (Policy::ActDelegate | Policy::Delegate)) => Ok(p),
            (Order::Free, p) => Err(PlanError::invalid(
                "order",
                format!(
                    "policy {p} follows the given order; a free order applies to adl, greedy, lagrange and exact"
                ),
            )),
        }
    }
}

impl fmt::Display for Policy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Policy::Adl => write!(f, "adl"),
            Policy::ActDelegate => write!(f, "ad"),
            Policy::Cba { theta } => write!(f, "cba:{theta}"),
            Policy::Alm => write!(f, "alm"),
            Policy::Delegate => write!(f, "delegate"),
            Policy::Greedy => write!(f, "greedy"),
            Policy::Lagrange => write!(f, "lagrange"),
            Policy::Exact => write!(f, "exact"),
            Policy::AdlFreeOrder => write!(f, "adl-free-order"),
            Policy::GreedyFreeOrder => write!(f, "greedy-free-order"),
            Policy::LagrangeFreeOrder => write!(f, "lagrange-free-order"),
            Policy::ExactFreeOrder => write!(f, "exact-free-order"),
        }
    }
}

impl FromStr for Policy {
    type Err = PlanError;

    fn from_str(s: &str) -> Result<Policy, PlanError> {
        let bad = |message: String| PlanError::invalid("policy", message);
        match s {
            "adl" => Ok(Policy::Adl),
            "ad" => Ok(Policy::ActDelegate),
            "alm" => Ok(Policy::Alm),
            "delegate" => Ok(Policy::Delegate),
            "greedy" => Ok(Policy::Greedy),
            "lagrange" => Ok(Policy::Lagrange),
            "exact" => Ok(Policy::Exact),
            "adl-free-order" => Ok(Policy::AdlFreeOrder),
            "greedy-free-order" => Ok(Policy::GreedyFreeOrder),
            "lagrange-free-order" => Ok(Policy::LagrangeFreeOrder),
            "exact-free-order" => Ok(Policy::ExactFreeOrder),
            "cba" => Err(bad("cba needs a threshold, e.g. cba:0.2".into())),
            _ => match s.strip_prefix("cba:") {
                Some(t) => match t.parse::<f64>() {
                    Ok(theta) if (0.0..=1.0).contains(&theta) => Ok(Policy::Cba { theta }),
                    _ => Err(bad(format!(
                        "cba threshold `{t}` is not a probability in [0, 1]"
                    ))),
                },
                None => Err(bad(format!(
                    "unknown policy `{s}` (expected adl, ad, cba:THETA, alm, delegate, greedy, \
                     lagrange, exact, adl-free-order, greedy-free-order, lagrange-free-order or \
                     exact-free-order)"
                ))),
            },
        }
    }
}

/// Options of the MIP solve (ignored by the other policies).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolverOptions {
    /// Wall-clock limit for HiGHS, in seconds; `None` for no limit.
    pub time_limit_s: Option<f64>,
    /// Relative gap at which HiGHS may stop (`mip_rel_gap`); 0 (the default) asks for a proved
    /// optimum. A solve that stops at a positive gap is reported as `gap_limit`, not optimal.
    pub mip_rel_gap: f64,
    /// HiGHS threads (default 1, for determinism).
    pub threads: u32,
    /// HiGHS random seed (default 0).
    pub seed: i32,
    /// Refuse to build a MIP with more assignment variables than this (after pruning; `None`:
    /// no limit). Memory grows by about 4.4 KB per assignment variable (measured: 1.5 GB for
    /// 351,000 on a dense 1,000-task table), so the default of 4,000,000 keeps a solve under
    /// about 18 GB.
    #[serde(default = "default_max_assignments")]
    pub max_assignments: Option<usize>,
}

fn default_max_assignments() -> Option<usize> {
    Some(DEFAULT_MAX_ASSIGNMENTS)
}

/// The default of [`SolverOptions::max_assignments`].
pub const DEFAULT_MAX_ASSIGNMENTS: usize = 4_000_000;

impl Default for SolverOptions {
    fn default() -> SolverOptions {
        SolverOptions {
            time_limit_s: None,
            mip_rel_gap: 0.0,
            threads: 1,
            seed: 0,
            max_assignments: Some(DEFAULT_MAX_ASSIGNMENTS),
        }
    }
}

/// How a plan was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Proved optimal (by HiGHS within `mip_abs_gap = 1e-6`, or by the exact search).
    Optimal,
    /// HiGHS stopped at the requested relative gap; the plan may not be optimal.
    GapLimit,
    /// HiGHS hit the time limit; the plan is its best incumbent.
    TimeLimit,
    /// HiGHS stopped for another limit (iterations, solutions, interrupt, objective).
    Stopped,
    /// A fixed rule (baseline); no optimality claim.
    Rule,
    /// The greedy (within its proved factor `H_n` of the optimum) or the Lagrangian policy;
    /// `bound` is a certified lower bound on the optimum.
    Heuristic,
}

impl SolveStatus {
    /// `"optimal"`, `"gap_limit"`, `"time_limit"`, `"stopped"` or `"rule"`.
    pub fn as_str(self) -> &'static str {
        match self {
            SolveStatus::Optimal => "optimal",
            SolveStatus::GapLimit => "gap_limit",
            SolveStatus::TimeLimit => "time_limit",
            SolveStatus::Stopped => "stopped",
            SolveStatus::Rule => "rule",
            SolveStatus::Heuristic => "heuristic",
        }
    }
}

/// A plan: one decision per task, the total expected cost, and how it was obtained. As text
/// (JSON, tables) through [`Plan::named`].
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The policy's name (`adl`, `ad`, `cba:0.2`, `alm`, `delegate`, `greedy`, `exact`,
    /// `adl-free-order`, ...).
    pub policy: String,
    /// Total expected cost, in the user's cost unit, computed by [`evaluate()`].
    pub expected_cost: f64,
    /// How the plan was obtained.
    pub status: SolveStatus,
    /// Lower bound on the optimal expected cost, for the policy's order (HiGHS's dual bound;
    /// the cost itself for the exact search; the greedy's or the Lagrangian policy's certified
    /// bound; `None` for rules).
    pub bound: Option<f64>,
    /// Relative gap `(cost - bound) / max(1, cost)` (HiGHS's for the MIP, 0 for the exact
    /// search; `None` for rules).
    pub gap: Option<f64>,
    /// Wall-clock planning time, in milliseconds.
    pub solve_ms: f64,
    /// One decision per task, in task order (a free-order plan executes them in `order`).
    pub decisions: Vec<Decision>,
    /// Free-order plans only: the task indices (0-based) in the order of execution (learned
    /// tasks first).
    pub order: Option<Vec<usize>>,
}

impl Plan {
    /// The task indices in the order of execution: a free-order plan's `order`, else the
    /// given order.
    pub fn execution_order(&self) -> Vec<usize> {
        match &self.order {
            Some(order) => order.clone(),
            None => (0..self.decisions.len()).collect(),
        }
    }

    /// The name of the skill decision `d` of this plan acts with ([`SkillRef::name`]): a
    /// library skill by `library[l]` (the names of the library the problem's tables were made
    /// from; empty for a problem file), a learned skill by its task's id.
    pub fn skill_name(&self, d: &Decision, library: &[String]) -> Option<String> {
        d.skill.map(|s| {
            s.name(
                |l| library.get(l).map(String::as_str),
                |j| self.decisions[j].task.as_str(),
            )
        })
    }

    /// The plan as text shows it, its skills named with `library` ([`Plan::skill_name`]) and a
    /// free order by task ids: what `adl plan --json` prints and `adl.Plan.to_dict` returns.
    pub fn named<'a>(&'a self, library: &'a [String]) -> NamedPlan<'a> {
        NamedPlan {
            plan: self,
            library,
        }
    }
}

/// A [`Plan`] with its skills and order by name, for text ([`Plan::named`]); serializes as
/// `{"policy", "expected_cost", "status", "bound", "gap", "solve_ms", "decisions": [{"task",
/// "action", "skill", "success", "expected_cost"}], "order"?}`.
#[derive(Debug, Clone, Copy)]
pub struct NamedPlan<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// The names of the library's skills.
    pub library: &'a [String],
}

impl Serialize for NamedPlan<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Named<'a> {
            task: &'a str,
            action: Action,
            skill: Option<String>,
            success: Option<f64>,
            expected_cost: f64,
        }
        #[derive(Serialize)]
        struct Text<'a> {
            policy: &'a str,
            expected_cost: f64,
            status: SolveStatus,
            bound: Option<f64>,
            gap: Option<f64>,
            solve_ms: f64,
            decisions: Vec<Named<'a>>,
            #[serde(skip_serializing_if = "Option::is_none")]
            order: Option<Vec<&'a str>>,
        }
        let p = self.plan;
        Text {
            policy: &p.policy,
            expected_cost: p.expected_cost,
            status: p.status,
            bound: p.bound,
            gap: p.gap,
            solve_ms: p.solve_ms,
            decisions: p
                .decisions
                .iter()
                .map(|d| Named {
                    task: &d.task,
                    action: d.action,
                    skill: p.skill_name(d, self.library),
                    success: d.success,
                    expected_cost: d.expected_cost,
                })
                .collect(),
            order: p.order.as_ref().map(|order| {
                order
                    .iter()
                    .map(|&i| p.decisions[i].task.as_str())
                    .collect()
            }),
        }
        .serialize(serializer)
    }
}

/// Plan `problem` with each of `policies`, as the command line and the Python package do: a
/// heuristic plan's bound (greedy, lagrange) is its own certified one; the other plans of the
/// same order among `policies` bound the same optimum (the MIP's dual bound, the other
/// heuristic's certified bound, the exact search's cost), so each heuristic reports the largest
/// of them and the gap to it.
pub fn plan_all(
    problem: &Problem,
    policies: &[Policy],
    options: &SolverOptions,
) -> Result<Vec<Plan>, PlanError> {
    let mut plans = policies
        .iter()
        .map(|policy| plan(problem, policy, options))
        .collect::<Result<Vec<Plan>, PlanError>>()?;
    tighten_heuristic_bounds(&mut plans);
    Ok(plans)
}

/// See [`plan_all`]: each heuristic's bound raised to the largest bound of its order.
fn tighten_heuristic_bounds(plans: &mut [Plan]) {
    let groups = [
        [Policy::Adl, Policy::Exact, Policy::Greedy, Policy::Lagrange],
        [
            Policy::AdlFreeOrder,
            Policy::ExactFreeOrder,
            Policy::GreedyFreeOrder,
            Policy::LagrangeFreeOrder,
        ],
    ];
    for group in groups {
        let names: Vec<String> = group.iter().map(Policy::to_string).collect();
        let best = plans
            .iter()
            .filter(|p| names.contains(&p.policy))
            .filter_map(|p| p.bound)
            .fold(f64::NEG_INFINITY, f64::max);
        for plan in plans
            .iter_mut()
            .filter(|p| p.status == SolveStatus::Heuristic && names.contains(&p.policy))
        {
            if best > plan.bound.unwrap_or(f64::NEG_INFINITY) {
                plan.bound = Some(best);
                plan.gap = Some((plan.expected_cost - best).max(0.0) / plan.expected_cost.max(1.0));
            }
        }
    }
}

/// Validate `problem` and plan it with `policy` (in the policy's [`Order`]).
pub fn plan(
    problem: &Problem,
    policy: &Policy,
    options: &SolverOptions,
) -> Result<Plan, PlanError> {
    problem.validate()?;
    let start = Instant::now();
    let n = problem.n();
    let finite = |v: f64| Some(v).filter(|v| v.is_finite());
    let rule = |actions: Vec<Action>| (actions, SolveStatus::Rule, None, None);
    let (actions, status, bound, gap) = match *policy {
        Policy::Adl | Policy::AdlFreeOrder if n == 0 => {
            (Vec::new(), SolveStatus::Optimal, Some(0.0), Some(0.0))
        }
        Policy::Adl | Policy::AdlFreeOrder => {
            let r = solve_adl_ordered(problem, policy.order(), options)?;
            (r.actions, r.status, finite(r.bound), finite(r.gap))
        }
        Policy::Exact | Policy::ExactFreeOrder => {
            let r = match policy.order() {
                Order::Given => exact_search(problem)?,
                Order::Free => exact_search_free(problem)?,
            };
            (
                r.actions,
                SolveStatus::Optimal,
                Some(r.expected_cost),
                Some(0.0),
            )
        }
        Policy::Greedy | Policy::GreedyFreeOrder => {
            let r = greedy(problem, policy.order())?;
            let gap = (r.expected_cost - r.lower_bound).max(0.0) / r.expected_cost.max(1.0);
            (
                r.actions,
                SolveStatus::Heuristic,
                Some(r.lower_bound),
                Some(gap),
            )
        }
        Policy::Lagrange | Policy::LagrangeFreeOrder => {
            let r = lagrange(problem, policy.order())?;
            let gap = (r.expected_cost - r.lower_bound).max(0.0) / r.expected_cost.max(1.0);
            (
                r.actions,
                SolveStatus::Heuristic,
                Some(r.lower_bound),
                Some(gap),
            )
        }
        Policy::ActDelegate => rule(baselines::act_delegate(problem)),
        Policy::Cba { theta } => rule(baselines::confidence_based(problem, theta)),
        Policy::Alm => rule(baselines::act_learn_myopic(problem)),
        Policy::Delegate => rule(baselines::always_delegate(problem)),
    };
    let solve_ms = start.elapsed().as_secs_f64() * 1e3;
    let (evaluation, order) = match policy.order() {
        Order::Given => (evaluate(problem, &actions)?, None),
        Order::Free => {
            let learned: Vec<bool> = actions.iter().map(|&a| a == Action::Learn).collect();
            let run = learned_first(&learned);
            (evaluate_in_order(problem, &run, &actions)?, Some(run))
        }
    };
    Ok(Plan {
        policy: policy.to_string(),
        expected_cost: evaluation.expected_cost,
        status,
        bound,
        gap,
        solve_ms,
        decisions: evaluation.decisions,
        order,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_all_raises_the_greedys_bound_to_the_mips_and_names_pretrained_skills() {
        let problem = generate::random(12, 3, 4);
        let options = SolverOptions::default();
        let alone = plan_all(&problem, &[Policy::Greedy], &options).unwrap();
        let both = plan_all(&problem, &[Policy::Adl, Policy::Greedy], &options).unwrap();
        let (mip, greedy) = (&both[0], &both[1]);
        assert_eq!(mip.status, SolveStatus::Optimal);
        assert!(
            alone[0].bound.unwrap() < mip.bound.unwrap(),
            "a case that tightens"
        );
        assert_eq!(
            greedy.bound, mip.bound,
            "the MIP's proved optimum bounds the greedy"
        );
        assert_eq!(greedy.expected_cost, alone[0].expected_cost);
        let gap = (greedy.expected_cost - mip.bound.unwrap()) / greedy.expected_cost.max(1.0);
        assert_eq!(greedy.gap, Some(gap.max(0.0)));
        // Pretrained acts carry the library skill recorded for their task, and text names it.
        let library: Vec<String> = (0..12).map(|i| format!("lib{i}")).collect();
        let with_skills = problem
            .clone()
            .with_pre_skills((0..12).map(Some).collect())
            .unwrap();
        let named = plan_all(&with_skills, &[Policy::ActDelegate], &options).unwrap();
        let plain = plan_all(&problem, &[Policy::ActDelegate], &options).unwrap();
        let mut acts = 0;
        for (i, (d, e)) in named[0]
            .decisions
            .iter()
            .zip(&plain[0].decisions)
            .enumerate()
        {
            if d.action == Action::Act {
                acts += 1;
                assert_eq!(d.skill, Some(SkillRef::Pretrained(Some(i))));
                assert_eq!(
                    named[0].skill_name(d, &library).as_deref(),
                    Some(format!("pretrained:lib{i}").as_str())
                );
                assert_eq!(e.skill, Some(SkillRef::Pretrained(None)));
                assert_eq!(plain[0].skill_name(e, &[]).as_deref(), Some("pretrained"));
            }
        }
        assert!(acts > 0, "AD acts on some task");
    }

    #[test]
    fn a_named_plan_writes_skills_and_the_free_order_by_task_id() {
        let problem = Problem::from_tables(
            Costs::PAPER,
            vec![0.0, 0.0, 0.0],
            vec![
                vec![0.0, 0.0, 0.0],
                vec![0.0, 0.0, 0.0],
                vec![0.95, 0.95, 0.0],
            ],
            Some(vec!["a".into(), "b".into(), "c".into()]),
            None,
        )
        .unwrap();
        let p = plan(&problem, &Policy::AdlFreeOrder, &SolverOptions::default()).unwrap();
        assert_eq!(
            p.order,
            Some(vec![2, 0, 1]),
            "learn c, then act with its skill"
        );
        assert_eq!(p.decisions[0].skill, Some(SkillRef::Learned(2)));
        let v = serde_json::to_value(p.named(&[])).unwrap();
        assert_eq!(v["order"], serde_json::json!(["c", "a", "b"]));
        assert_eq!(v["decisions"][0]["skill"], "c");
        assert_eq!(v["decisions"][2]["skill"], serde_json::Value::Null);
        assert_eq!(v["decisions"][2]["action"], "learn");
        let given = plan(&problem, &Policy::Adl, &SolverOptions::default()).unwrap();
        let v = serde_json::to_value(given.named(&[])).unwrap();
        assert!(
            v.get("order").is_none(),
            "a given-order plan writes no order"
        );
    }

    #[test]
    fn named_policies_costs_and_tables_parse_with_one_line_errors() {
        assert_eq!(Policy::named("all", 30, Order::Given).unwrap().len(), 8);
        assert_eq!(Policy::named("all", 10, Order::Free).unwrap().len(), 13);
        assert_eq!(
            Policy::named("lagrange", 3, Order::Free).unwrap(),
            [Policy::LagrangeFreeOrder]
        );
        assert_eq!(
            Policy::named("adl", 3, Order::Free).unwrap(),
            [Policy::AdlFreeOrder]
        );
        assert!(Policy::named("alm", 3, Order::Free).is_err());
        assert_eq!("10,100,100,200".parse::<Costs>().unwrap(), Costs::PAPER);
        for (text, needle) in [
            ("1,2,3", "needs 4 values"),
            ("1,x,3,4", "\"x\" is not a number"),
            ("1,-2,3,4", "hum = -2"),
        ] {
            let e = text.parse::<Costs>().unwrap_err().to_string();
            assert!(e.contains(needle) && !e.contains('\n'), "{e}");
        }
        let p = Problem::from_tables(
            Costs::PAPER,
            vec![0.2, 0.0],
            vec![vec![0.0, 0.9], vec![0.0, 0.0]],
            None,
            None,
        )
        .unwrap();
        assert_eq!(p.tasks[1].id, "t2");
        let e = Problem::from_tables(Costs::PAPER, vec![0.0; 2], vec![vec![0.0, 0.0]], None, None)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "transfer: has 1 rows, expected 2 (one per task)");
        let e = Problem::from_tables(
            Costs::PAPER,
            vec![0.0; 3],
            vec![],
            Some(vec!["a".into()]),
            None,
        )
        .unwrap_err()
        .to_string();
        assert_eq!(e, "ids: 1 ids for 3 tasks");
    }

    /// Fuzzing found it (crates/adl-fuzz/regressions/problem-json/): serde's message quotes an
    /// unknown key as written, so a key holding a carriage return made a two-line error.
    #[test]
    fn a_key_or_id_with_a_control_character_is_quoted_escaped_on_one_line() {
        let text = r#"{"costs": {"\rob": 10, "hum": 100, "fail": 100, "demo": 200},
            "tasks": [{"id": "a", "rho_pre": 0.2}], "transfer": [[0.0]]}"#;
        let e = Problem::from_json_str(text).unwrap_err().to_string();
        assert!(!e.contains('\r') && !e.contains('\n'), "{e:?}");
        assert!(
            e.contains(r"unknown field `\rob`") && e.contains("line 1"),
            "{e}"
        );
        let text = r#"{"costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
            "tasks": [{"id": "a\nb", "rho_pre": 0.2}, {"id": "a\nb", "rho_pre": 0.2}],
            "transfer": [[0.0, 0.0], [0.0, 0.0]]}"#;
        let e = Problem::from_json_str(text).unwrap_err().to_string();
        assert_eq!(e, r#"tasks[1].id: duplicate id "a\nb" (also tasks[0].id)"#);
    }
}

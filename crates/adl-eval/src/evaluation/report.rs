//! What an evaluation reports: every executed plan ([`Execution`]), the mean figures of each
//! policy at each level with paired differences against ADL ([`Point`]), what the re-planning
//! policies recover ([`ReplanGain`]), the CBA grid ([`CbaGrid`]) and the simulator work
//! ([`SequenceWork`]), all summarised from the executions ([`EvaluationReport::summarised`]).

use std::collections::{BTreeMap, HashMap};

use serde::{Deserialize, Serialize};

use super::config::{EvaluationConfig, ORACLE, cba_name, replanning};
use super::trace::{EvaluationTrace, SequenceTrace};
use crate::beliefs::UpdatePrior;

/// The outcome of executing one plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Execution {
    /// Sequence index.
    pub sequence: usize,
    /// Number of pre-trained skills.
    pub pretrained: usize,
    /// Policy name.
    pub policy: String,
    /// The plan's expected cost under the model's tables.
    pub expected_cost: f64,
    /// The cost realised in the simulator.
    pub realised_cost: f64,
    /// Demonstrations asked for.
    pub demos: usize,
    /// Tasks delegated.
    pub delegations: usize,
    /// Tasks the robot attempted.
    pub attempts: usize,
    /// Attempts that failed (each cost a human fix).
    pub failures: usize,
}

/// Mean figures of one policy at one pretraining level, over the sequences.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Number of pre-trained skills.
    pub pretrained: usize,
    /// Policy name.
    pub policy: String,
    /// Number of sequences averaged.
    pub sequences: usize,
    /// Mean realised total cost.
    pub mean_cost: f64,
    /// Standard error of the mean realised cost.
    pub sem_cost: f64,
    /// 95 % confidence interval of the mean realised cost (Student's t), low end.
    pub ci95_low: f64,
    /// The high end.
    pub ci95_high: f64,
    /// Mean over sequences of this policy's realised cost minus ADL's on the same sequence
    /// (paired; empty for ADL itself or when ADL was not run).
    pub diff_vs_adl: Option<f64>,
    /// 95 % confidence interval of that paired difference, low end.
    pub diff_ci95_low: Option<f64>,
    /// The high end.
    pub diff_ci95_high: Option<f64>,
    /// Mean expected total cost (model tables).
    pub mean_expected_cost: f64,
    /// Mean demonstrations per sequence.
    pub mean_demos: f64,
    /// Mean delegations per sequence.
    pub mean_delegations: f64,
    /// Mean failed attempts per sequence.
    pub mean_failures: f64,
}

/// Everything the evaluation produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationReport {
    /// The settings.
    pub config: EvaluationConfig,
    /// Mean figures, by level then policy (the figure's data).
    pub points: Vec<Point>,
    /// Every executed plan.
    pub executions: Vec<Execution>,
    /// The CBA threshold grid search, when [`EvaluationConfig::cba_grid`] is not empty.
    pub cba_grid: Option<CbaGrid>,
    /// What each re-planning policy recovers at each level (when one ran beside ADL).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub replan: Vec<ReplanGain>,
    /// Each evaluated sequence task by task, in sequence order (what `view figure` shows; the
    /// figure writes it to `trace.json`, beside a `report.json` without it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trace: Vec<SequenceTrace>,
    /// The simulator work of each sequence: skills learned, oracle rollouts (shared by every
    /// cost setting of a cost study, so the same in each of its reports).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub work: Vec<SequenceWork>,
}

/// The simulator work one sequence of an evaluation took.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SequenceWork {
    /// Sequence index.
    pub sequence: usize,
    /// Skills learned (pretraining pool and sequence tasks; each at most once, whichever
    /// policies, levels and cost settings use it).
    pub learns: usize,
    /// (skill, task) pairs the oracle measured.
    pub oracle_pairs: usize,
    /// Rollouts the oracle ran on them (all `oracle_rollouts` per pair when the unscreened
    /// oracle ran too).
    pub oracle_rollouts: usize,
    /// Of those, the rollouts the screened oracle's rates read.
    pub oracle_screened_rollouts: usize,
}

impl EvaluationReport {
    /// The work summed over the sequences (`sequence`: how many).
    pub fn total_work(&self) -> SequenceWork {
        self.work.iter().fold(
            SequenceWork {
                sequence: self.work.len(),
                ..SequenceWork::default()
            },
            |t, w| SequenceWork {
                sequence: t.sequence,
                learns: t.learns + w.learns,
                oracle_pairs: t.oracle_pairs + w.oracle_pairs,
                oracle_rollouts: t.oracle_rollouts + w.oracle_rollouts,
                oracle_screened_rollouts: t.oracle_screened_rollouts + w.oracle_screened_rollouts,
            },
        )
    }
}

/// At one level: how far ADL's model is off, and how much of that a re-planning policy
/// recovers (paired differences over the same sequences).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplanGain {
    /// Number of pre-trained skills.
    pub pretrained: usize,
    /// The re-planning policy.
    pub policy: String,
    /// ADL's mean expected cost (on the model's tables).
    pub adl_expected: f64,
    /// ADL's mean realised cost.
    pub adl_realised: f64,
    /// The re-planning policy's realised cost minus ADL's: mean and 95 % interval.
    pub minus_adl: (f64, f64, f64),
    /// The oracle's realised cost minus ADL's, when the oracle ran.
    pub oracle_minus_adl: Option<(f64, f64, f64)>,
    /// The share of ADL's distance to the oracle the re-plan closes,
    /// `(ADL - replan) / (ADL - oracle)`, when the oracle is cheaper than ADL.
    pub closed: Option<f64>,
}

/// The [`ReplanGain`]s of a report's points.
fn replan_gains(points: &[Point]) -> Vec<ReplanGain> {
    let diff = |p: &Point| match (p.diff_vs_adl, p.diff_ci95_low, p.diff_ci95_high) {
        (Some(d), Some(lo), Some(hi)) => Some((d, lo, hi)),
        _ => None,
    };
    points
        .iter()
        .filter(|p| replanning(&p.policy, UpdatePrior::DEFAULT).is_some())
        .filter_map(|p| {
            let at = |name: &str| {
                points
                    .iter()
                    .find(|q| q.pretrained == p.pretrained && q.policy == name)
            };
            let adl = at("adl")?;
            let oracle = at(ORACLE).and_then(diff);
            let minus_adl = diff(p)?;
            Some(ReplanGain {
                pretrained: p.pretrained,
                policy: p.policy.clone(),
                adl_expected: adl.mean_expected_cost,
                adl_realised: adl.mean_cost,
                minus_adl,
                oracle_minus_adl: oracle,
                closed: oracle.filter(|o| o.0 < 0.0).map(|o| minus_adl.0 / o.0),
            })
        })
        .collect()
}

/// CBA(θ) over a grid of thresholds, as the paper's grid search (which found θ = 0.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CbaGrid {
    /// The thresholds, ascending.
    pub thetas: Vec<f64>,
    /// Mean realised cost of each threshold (rows) at each level (columns, as
    /// `EvaluationConfig::pretrained_levels` sorted ascending).
    pub mean_cost: Vec<Vec<f64>>,
    /// The pretraining levels of the columns.
    pub levels: Vec<usize>,
    /// The threshold with the lowest mean cost averaged over the levels.
    pub best_theta: f64,
    /// The best threshold at each level.
    pub best_theta_per_level: Vec<f64>,
}

/// The CBA grid of the report's points, when the settings ask for one.
fn cba_grid(config: &EvaluationConfig, points: &[Point]) -> Option<CbaGrid> {
    if config.cba_grid.is_empty() {
        return None;
    }
    let mut thetas = config.cba_grid.clone();
    thetas.sort_by(f64::total_cmp);
    thetas.dedup();
    let mut levels = config.pretrained_levels.clone();
    levels.sort_unstable();
    levels.dedup();
    let cost = |theta: f64, level: usize| {
        points
            .iter()
            .find(|p| p.pretrained == level && p.policy == cba_name(theta))
            .map_or(f64::NAN, |p| p.mean_cost)
    };
    let mean_cost: Vec<Vec<f64>> = thetas
        .iter()
        .map(|&th| levels.iter().map(|&l| cost(th, l)).collect())
        .collect();
    let argmin = |values: Vec<f64>| {
        (0..values.len())
            .min_by(|&a, &b| values[a].total_cmp(&values[b]))
            .map_or(f64::NAN, |i| thetas[i])
    };
    let best_theta = argmin(
        mean_cost
            .iter()
            .map(|row| row.iter().sum::<f64>() / row.len().max(1) as f64)
            .collect(),
    );
    let best_theta_per_level = (0..levels.len())
        .map(|c| argmin(mean_cost.iter().map(|row| row[c]).collect()))
        .collect();
    Some(CbaGrid {
        thetas,
        mean_cost,
        levels,
        best_theta,
        best_theta_per_level,
    })
}

impl EvaluationReport {
    /// The report of `executions` under `config`: the points, the CBA grid and what the
    /// re-planning policies recover, all summarised from the executions.
    pub(crate) fn summarised(
        config: EvaluationConfig,
        executions: Vec<Execution>,
        trace: Vec<SequenceTrace>,
        work: Vec<SequenceWork>,
    ) -> EvaluationReport {
        let points = summarize(&executions);
        EvaluationReport {
            cba_grid: cba_grid(&config, &points),
            replan: replan_gains(&points),
            config,
            points,
            executions,
            work,
            trace,
        }
    }

    /// The report's trace with its settings (what `trace.json` holds).
    pub fn trace_file(&self) -> EvaluationTrace {
        EvaluationTrace {
            config: self.config.clone(),
            sequences: self.trace.iter().map(SequenceTrace::named).collect(),
        }
    }

    /// The report without its trace (what `report.json` holds).
    pub fn without_trace(&self) -> EvaluationReport {
        EvaluationReport {
            trace: Vec::new(),
            ..self.clone()
        }
    }
}

/// The points of the executions, by level then policy (in the order the policies first appear).
fn summarize(executions: &[Execution]) -> Vec<Point> {
    // ADL's realised cost per (level, sequence), the reference of the paired differences.
    let adl: HashMap<(usize, usize), f64> = executions
        .iter()
        .filter(|e| e.policy == "adl")
        .map(|e| ((e.pretrained, e.sequence), e.realised_cost))
        .collect();
    let mut groups: BTreeMap<(usize, usize), Vec<&Execution>> = BTreeMap::new();
    let mut policy_order: Vec<&str> = Vec::new();
    for e in executions {
        if !policy_order.contains(&e.policy.as_str()) {
            policy_order.push(&e.policy);
        }
        let p = policy_order
            .iter()
            .position(|q| *q == e.policy)
            .unwrap_or(0);
        groups.entry((e.pretrained, p)).or_default().push(e);
    }
    groups
        .into_iter()
        .map(|((pretrained, _), es)| {
            let n = es.len() as f64;
            let mean = |f: &dyn Fn(&Execution) -> f64| es.iter().map(|e| f(e)).sum::<f64>() / n;
            let costs: Vec<f64> = es.iter().map(|e| e.realised_cost).collect();
            let (mean_cost, sem_cost, ci95_low, ci95_high) = adl_stats::mean_ci95(&costs);
            let diffs: Option<Vec<f64>> = (es[0].policy != "adl")
                .then(|| {
                    es.iter()
                        .map(|e| {
                            adl.get(&(e.pretrained, e.sequence))
                                .map(|a| e.realised_cost - a)
                        })
                        .collect()
                })
                .flatten();
            let diff = diffs.as_deref().map(adl_stats::mean_ci95);
            Point {
                pretrained,
                policy: es[0].policy.clone(),
                sequences: es.len(),
                mean_cost,
                sem_cost,
                ci95_low,
                ci95_high,
                diff_vs_adl: diff.map(|d| d.0),
                diff_ci95_low: diff.map(|d| d.2),
                diff_ci95_high: diff.map(|d| d.3),
                mean_expected_cost: mean(&|e| e.expected_cost),
                mean_demos: mean(&|e| e.demos as f64),
                mean_delegations: mean(&|e| e.delegations as f64),
                mean_failures: mean(&|e| e.failures as f64),
            }
        })
        .collect()
}

/// Realised costs of `policy` in `report`, by (level, sequence).
pub fn realised_costs(report: &EvaluationReport, policy: &str) -> BTreeMap<(usize, usize), f64> {
    report
        .executions
        .iter()
        .filter(|e| e.policy == policy)
        .map(|e| ((e.pretrained, e.sequence), e.realised_cost))
        .collect()
}

/// Policy `a`'s realised cost minus policy `b`'s on the same sequences, per level: (level,
/// mean, 95 % interval low, high), for the levels where both ran on the same sequences.
pub fn paired(report: &EvaluationReport, a: &str, b: &str) -> Vec<(usize, f64, f64, f64)> {
    let (a, b) = (realised_costs(report, a), realised_costs(report, b));
    let mut by_level: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for (key, x) in &a {
        if let Some(y) = b.get(key) {
            by_level.entry(key.0).or_default().push(x - y);
        }
    }
    by_level
        .into_iter()
        .map(|(k, d)| {
            let (mean, _, lo, hi) = adl_stats::mean_ci95(&d);
            (k, mean, lo, hi)
        })
        .collect()
}

/// The points of the compared policies (the CBA grid's extra thresholds left out).
pub fn shown_points(r: &EvaluationReport) -> Vec<Point> {
    r.points
        .iter()
        .filter(|p| r.config.policies.contains(&p.policy))
        .cloned()
        .collect()
}

//! The learning curve: how the model and ADL's figure cost change with the labelled rollouts
//! Algorithm 1 spends. Each budget is one gen-data run (n skills x m test tasks x trials),
//! its model, the model's metrics on a held-out data set (other skills, other test tasks) and a
//! figure run of ADL on fixed sequences; one oracle run on the same sequences is the yardstick.
//! Execution noise depends only on (sequence, task), so every budget's ADL pairs sequence by
//! sequence with the oracle and with the largest budget.
//!
//! A budget is uniform (Algorithm 1 as written: every pair, `trials` times) or active
//! (`gen-data --acquire`: at most so many of the n m trials executions, chosen by the model);
//! the two are separate curves on the same axes, both measured against the largest uniform
//! budget.
//!
//! This module turns those results into rows (one per budget and level), the CSV and the
//! chart; running the budgets is `adl_commands::learning_curve`.

use std::collections::BTreeMap;
use std::path::Path;

use adl_data::fsutil::{write_atomic, write_json};
use adl_figures::{Chart, ErrorPoint, LineChart, Panels, Series};
use adl_precond::metrics::Metrics;
use anyhow::{Context, Result, ensure};
use serde::{Deserialize, Serialize};

use crate::evaluation::{EvaluationReport, ORACLE, realised_costs};
use crate::figure::write_chart;

/// The policy whose cost the curve follows.
pub const POLICY: &str = "adl";

/// [`CurveRow::sampling`] of uniform Algorithm 1.
pub const UNIFORM: &str = "uniform";

/// [`CurveRow::sampling`] of active Algorithm 1.
pub const ACTIVE: &str = "active";

/// One budget of the curve: Algorithm 1's sizes and what came of them.
#[derive(Clone, Debug)]
pub struct Budget<'a> {
    /// Its name, `NxMxT` (uniform) or `NxMxT@R` (active).
    pub name: String,
    /// Labelled rollouts: n m trials for a uniform budget, at most R for an active one.
    pub rollouts: u64,
    /// Whether its labels were chosen by the model (`gen-data --acquire`).
    pub active: bool,
    /// Skills learned (training tasks n).
    pub n: usize,
    /// Test tasks m.
    pub m: usize,
    /// Executions per (skill, test task) pair (at most, for an active budget).
    pub trials: u32,
    /// The model's metrics on the held-out data set, skills described.
    pub described: &'a Metrics,
    /// The same with no skill described (as a plan predicts a skill not learned yet).
    pub undescribed: &'a Metrics,
    /// The figure run of ADL with this budget's model.
    pub figure: &'a EvaluationReport,
}

/// A mean over sequences and its 95 % interval (Student's t).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The mean.
    pub mean: f64,
    /// Low end of the 95 % interval.
    pub low: f64,
    /// High end.
    pub high: f64,
}

impl Interval {
    fn of(values: &[f64]) -> Interval {
        let (mean, _, low, high) = adl_stats::mean_ci95(values);
        Interval { mean, low, high }
    }

    fn contains(&self, x: f64) -> bool {
        self.low <= x && x <= self.high
    }
}

/// One row of the curve: a budget at one level of pre-trained skills.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurveRow {
    /// The budget's name, `NxMxT` or `NxMxT@R`.
    pub budget: String,
    /// [`UNIFORM`] or [`ACTIVE`].
    pub sampling: String,
    /// Skills learned.
    pub n: usize,
    /// Test tasks.
    pub m: usize,
    /// Trials per pair (at most, for an active budget).
    pub trials: u32,
    /// Labelled rollouts.
    pub rollouts: u64,
    /// Pre-trained skills of the figure's level.
    pub pretrained: usize,
    /// Sequences paired at this level.
    pub sequences: usize,
    /// ADL's mean realised cost.
    pub adl_cost: Interval,
    /// ADL's realised cost minus the oracle's, paired by sequence.
    pub adl_minus_oracle: Interval,
    /// ADL's realised cost minus that of the largest budget's ADL, paired by sequence.
    pub adl_minus_largest: Interval,
    /// Whether ADL's mean cost lies within the largest budget's 95 % interval at this level
    /// (the sequences' own spread: a loose test).
    pub within_largest_ci: bool,
    /// Whether the paired 95 % interval of ADL minus the largest budget's ADL holds 0 at this
    /// level (no difference beyond noise: the sharper test).
    pub within_largest_paired: bool,
    /// Held-out ROC AUC, skills described.
    pub auc: f64,
    /// Held-out Brier score against the pairs' success rates, skills described.
    pub brier_rate: f64,
    /// Held-out expected calibration error (10 bins), skills described.
    pub ece: f64,
    /// Held-out ROC AUC, no skill described.
    pub auc_undescribed: f64,
    /// Held-out Brier score on rates, no skill described.
    pub brier_rate_undescribed: f64,
    /// Held-out ECE, no skill described.
    pub ece_undescribed: f64,
    /// Held-out pairs.
    pub held_out_pairs: usize,
}

/// The rows of the curve, budgets in rollout order (active before uniform at equal rollouts,
/// other ties in the given order), one per budget and level; `oracle` is a figure run of the
/// oracle on the same sequences, and the largest uniform budget is the yardstick. The levels
/// are those where every budget's ADL and the oracle ran on the same sequences.
pub fn curve_rows(budgets: &[Budget<'_>], oracle: &EvaluationReport) -> Result<Vec<CurveRow>> {
    ensure!(
        !budgets.is_empty(),
        "a learning curve needs at least one budget"
    );
    let mut order: Vec<&Budget<'_>> = budgets.iter().collect();
    order.sort_by_key(|b| (b.rollouts, !b.active));
    ensure!(
        !order[order.len() - 1].active,
        "the largest budget of a learning curve must be uniform (it is the yardstick)"
    );
    let oracle_cost = realised_costs(oracle, ORACLE);
    ensure!(
        !oracle_cost.is_empty(),
        "the oracle's figure run has no {ORACLE} executions"
    );
    let largest = realised_costs(order[order.len() - 1].figure, POLICY);
    let mut rows = Vec::new();
    for b in &order {
        let adl = realised_costs(b.figure, POLICY);
        ensure!(
            !adl.is_empty(),
            "the figure run of budget {} has no {POLICY} executions",
            b.name
        );
        let mut levels: BTreeMap<usize, Vec<(f64, f64, f64)>> = BTreeMap::new();
        for (key, &x) in &adl {
            if let (Some(&o), Some(&l)) = (oracle_cost.get(key), largest.get(key)) {
                levels.entry(key.0).or_default().push((x, o, l));
            }
        }
        ensure!(
            !levels.is_empty(),
            "budget {}'s figure shares no (level, sequence) with the oracle's run",
            b.name
        );
        for (pretrained, v) in levels {
            let adl_cost = Interval::of(&v.iter().map(|t| t.0).collect::<Vec<_>>());
            let largest_cost = Interval::of(&v.iter().map(|t| t.2).collect::<Vec<_>>());
            let adl_minus_largest = Interval::of(&v.iter().map(|t| t.0 - t.2).collect::<Vec<_>>());
            rows.push(CurveRow {
                budget: b.name.clone(),
                sampling: if b.active { ACTIVE } else { UNIFORM }.to_string(),
                n: b.n,
                m: b.m,
                trials: b.trials,
                rollouts: b.rollouts,
                pretrained,
                sequences: v.len(),
                adl_cost,
                adl_minus_oracle: Interval::of(&v.iter().map(|t| t.0 - t.1).collect::<Vec<_>>()),
                adl_minus_largest,
                within_largest_ci: largest_cost.contains(adl_cost.mean),
                within_largest_paired: adl_minus_largest.contains(0.0),
                auc: b.described.roc_auc,
                brier_rate: b.described.brier_rate,
                ece: b.described.ece,
                auc_undescribed: b.undescribed.roc_auc,
                brier_rate_undescribed: b.undescribed.brier_rate,
                ece_undescribed: b.undescribed.ece,
                held_out_pairs: b.described.pairs,
            });
        }
    }
    Ok(rows)
}

/// The smallest budget of one `sampling` ([`UNIFORM`] or [`ACTIVE`]) from which on every
/// budget of that sampling passes `within` (for example [`CurveRow::within_largest_ci`] or
/// [`CurveRow::within_largest_paired`]) at every level (the largest uniform does, trivially;
/// `None` for no rows).
pub fn smallest_within(
    rows: &[CurveRow],
    sampling: &str,
    within: impl Fn(&CurveRow) -> bool,
) -> Option<u64> {
    let mut by_budget: Vec<(u64, bool)> = Vec::new();
    for r in rows.iter().filter(|r| r.sampling == sampling) {
        match by_budget.last_mut() {
            Some((rollouts, ok)) if *rollouts == r.rollouts => *ok &= within(r),
            _ => by_budget.push((r.rollouts, within(r))),
        }
    }
    let mut answer = None;
    for &(rollouts, ok) in by_budget.iter().rev() {
        if !ok {
            break;
        }
        answer = Some(rollouts);
    }
    answer
}

/// The rows as CSV: one line per budget and level, intervals as `_mean`, `_low`, `_high`
/// columns.
pub fn curve_csv(rows: &[CurveRow]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "budget",
        "sampling",
        "n",
        "m",
        "trials",
        "rollouts",
        "pretrained",
        "sequences",
        "adl_cost_mean",
        "adl_cost_low",
        "adl_cost_high",
        "adl_minus_oracle_mean",
        "adl_minus_oracle_low",
        "adl_minus_oracle_high",
        "adl_minus_largest_mean",
        "adl_minus_largest_low",
        "adl_minus_largest_high",
        "within_largest_ci",
        "within_largest_paired",
        "auc",
        "brier_rate",
        "ece",
        "auc_undescribed",
        "brier_rate_undescribed",
        "ece_undescribed",
        "held_out_pairs",
    ])?;
    for r in rows {
        let mut record = vec![
            r.budget.clone(),
            r.sampling.clone(),
            r.n.to_string(),
            r.m.to_string(),
            r.trials.to_string(),
            r.rollouts.to_string(),
            r.pretrained.to_string(),
            r.sequences.to_string(),
        ];
        for i in [r.adl_cost, r.adl_minus_oracle, r.adl_minus_largest] {
            record.extend([i.mean, i.low, i.high].map(|v| v.to_string()));
        }
        record.push(r.within_largest_ci.to_string());
        record.push(r.within_largest_paired.to_string());
        record.extend(
            [
                r.auc,
                r.brier_rate,
                r.ece,
                r.auc_undescribed,
                r.brier_rate_undescribed,
                r.ece_undescribed,
            ]
            .map(|v| v.to_string()),
        );
        record.push(r.held_out_pairs.to_string());
        w.write_record(&record)?;
    }
    w.into_inner().context("cannot render CSV")
}

/// The chart against the labelled rollouts (log axis): ADL's cost minus the oracle's per level
/// (paired 95 % intervals), a panel per sampling present (uniform, then active), the held-out
/// Brier score on rates and the held-out calibration error (skills described, and not; per
/// sampling when both are present).
pub fn curve_chart(rows: &[CurveRow]) -> Chart {
    let mut levels: Vec<usize> = rows.iter().map(|r| r.pretrained).collect();
    levels.sort_unstable();
    levels.dedup();
    let samplings: Vec<&str> = [UNIFORM, ACTIVE]
        .into_iter()
        .filter(|s| rows.iter().any(|r| r.sampling == *s))
        .collect();
    let both = samplings.len() > 1;
    // The first row of each budget of a sampling.
    let budgets = |sampling: &str| -> Vec<&CurveRow> {
        let mut v: Vec<&CurveRow> = Vec::new();
        for r in rows.iter().filter(|r| r.sampling == sampling) {
            if v.last().is_none_or(|b| b.budget != r.budget) {
                v.push(r);
            }
        }
        v
    };
    let panel = |title: String, y_label: &str, series: Vec<Series>| LineChart {
        width: 640,
        height: 420,
        title: Some(title),
        x_label: "labelled rollouts (log scale)".into(),
        y_label: y_label.to_string(),
        series,
        log_x: true,
    };
    let exact = |x: f64, y: f64| ErrorPoint {
        x,
        y,
        low: y,
        high: y,
    };
    let named = |sampling: &str, name: &str| {
        if both {
            format!("{sampling}, {name}")
        } else {
            name.to_string()
        }
    };
    let metric = |f: fn(&CurveRow) -> f64, g: fn(&CurveRow) -> f64| -> Vec<Series> {
        samplings
            .iter()
            .flat_map(|&sampling| {
                [("skill described", f), ("not described", g)].map(|(name, h)| Series {
                    name: named(sampling, name),
                    points: budgets(sampling)
                        .iter()
                        .map(|r| exact(r.rollouts as f64, h(r)))
                        .collect(),
                })
            })
            .collect()
    };
    let mut panels: Vec<LineChart> = samplings
        .iter()
        .map(|&sampling| {
            let distance = levels
                .iter()
                .map(|&level| Series {
                    name: format!("{level} pre-trained"),
                    points: rows
                        .iter()
                        .filter(|r| r.pretrained == level && r.sampling == sampling)
                        .map(|r| ErrorPoint {
                            x: r.rollouts as f64,
                            y: r.adl_minus_oracle.mean,
                            low: r.adl_minus_oracle.low,
                            high: r.adl_minus_oracle.high,
                        })
                        .collect(),
                })
                .collect();
            panel(
                if both {
                    format!("ADL minus the oracle, {sampling}")
                } else {
                    "ADL minus the oracle".to_string()
                },
                "realised cost difference (paired mean, 95 % CI)",
                distance,
            )
        })
        .collect();
    panels.push(panel(
        "held-out Brier score on rates".into(),
        "Brier score",
        metric(|r| r.brier_rate, |r| r.brier_rate_undescribed),
    ));
    panels.push(panel(
        "held-out calibration error".into(),
        "ECE (10 bins)",
        metric(|r| r.ece, |r| r.ece_undescribed),
    ));
    Chart::Panels(Panels {
        columns: if both { 2 } else { 3 },
        panels,
    })
}

/// Write `learning-curve.csv`, `learning-curve.json` (the rows) and `learning-curve.svg` /
/// `.png` into `out`, each atomically.
pub fn write_learning_curve(out: &Path, rows: &[CurveRow]) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_chart(&out.join("learning-curve"), &curve_chart(rows))?;
    write_atomic(&out.join("learning-curve.csv"), &curve_csv(rows)?)?;
    write_json(&out.join("learning-curve.json"), &rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(rollouts: u64, pretrained: usize, within: bool) -> CurveRow {
        let zero = Interval {
            mean: 0.0,
            low: 0.0,
            high: 0.0,
        };
        CurveRow {
            budget: format!("{rollouts}x1x1"),
            sampling: UNIFORM.to_string(),
            n: rollouts as usize,
            m: 1,
            trials: 1,
            rollouts,
            pretrained,
            sequences: 2,
            adl_cost: zero,
            adl_minus_oracle: zero,
            adl_minus_largest: zero,
            within_largest_ci: within,
            within_largest_paired: !within,
            auc: 0.9,
            brier_rate: 0.03,
            ece: 0.02,
            auc_undescribed: 0.9,
            brier_rate_undescribed: 0.03,
            ece_undescribed: 0.02,
            held_out_pairs: 10,
        }
    }

    #[test]
    fn the_smallest_budget_within_is_the_first_from_which_every_larger_one_is_within() {
        let rows = |flags: &[[bool; 2]]| -> Vec<CurveRow> {
            flags
                .iter()
                .enumerate()
                .flat_map(|(k, f)| [row(k as u64 + 1, 0, f[0]), row(k as u64 + 1, 2, f[1])])
                .collect()
        };
        let (t, f) = (true, false);
        let ci = |r: &CurveRow| r.within_largest_ci;
        assert_eq!(
            smallest_within(&rows(&[[t, f], [t, t], [t, t]]), UNIFORM, ci),
            Some(2)
        );
        // A budget out at one level breaks the run of the larger ones.
        assert_eq!(
            smallest_within(&rows(&[[t, t], [f, t], [t, t]]), UNIFORM, ci),
            Some(3)
        );
        assert_eq!(
            smallest_within(&rows(&[[t, t], [t, t], [t, t]]), UNIFORM, ci),
            Some(1)
        );
        assert_eq!(smallest_within(&[], UNIFORM, ci), None);
        // The criterion is the caller's: here the paired one, set opposite to the other.
        let paired = |r: &CurveRow| r.within_largest_paired;
        assert_eq!(
            smallest_within(&rows(&[[f, f], [t, f], [f, f]]), UNIFORM, paired),
            Some(3)
        );
        assert_eq!(
            smallest_within(&rows(&[[f, f], [f, f], [f, f]]), UNIFORM, paired),
            Some(1)
        );
        // One CSV line per row, every interval's three columns.
        let text = String::from_utf8(curve_csv(&rows(&[[t, f]])).unwrap()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0].split(',').count(), lines[1].split(',').count());
        assert!(lines[1].starts_with("1x1x1,uniform,1,1,1,1,0,2,0,0,0,"));
        // The chart: one distance series per level, two per metric panel.
        let Chart::Panels(p) = curve_chart(&rows(&[[t, f], [t, t]])) else {
            panic!("panels expected")
        };
        assert_eq!(p.panels.len(), 3);
        assert_eq!(p.panels[0].series.len(), 2);
        assert!(p.panels.iter().all(|c| c.log_x));
        // Active budgets: a curve of their own beside the uniform one, judged on their own.
        let mut mixed = rows(&[[t, t], [t, t]]);
        for r in rows(&[[f, t], [t, t]]) {
            mixed.push(CurveRow {
                budget: format!("{}@1", r.budget),
                sampling: ACTIVE.to_string(),
                ..r
            });
        }
        assert_eq!(smallest_within(&mixed, UNIFORM, ci), Some(1));
        assert_eq!(smallest_within(&mixed, ACTIVE, ci), Some(2));
        let Chart::Panels(p) = curve_chart(&mixed) else {
            panic!("panels expected")
        };
        assert_eq!(p.panels.len(), 4);
        assert_eq!(p.panels[1].series.len(), 2);
        assert_eq!(p.panels[1].series[0].points.len(), 2);
        assert_eq!(p.panels[2].series.len(), 4);
    }
}

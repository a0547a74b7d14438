//! Evaluation metrics of probabilistic predictions against observed success rates.
//!
//! The data labels each pair with a success rate r in [0, 1] (successes / trials). Metrics use:
//! - the **binary label** y = (r >= 0.5) for ROC AUC, accuracy at 0.5 and `brier`;
//! - the **success rate** r itself for `brier_rate`, `log_loss` and `ece` (r is the observed
//!   frequency of success, which is what a calibrated probability should match).

use serde::{Deserialize, Deserializer, Serialize};

/// Threshold on the success rate that defines the positive class.
pub const POSITIVE_THRESHOLD: f64 = 0.5;

/// Reads an `f64` that may be NaN: JSON has no NaN, so serde_json writes one as `null` (the
/// mean of an empty bin, a metric of no pairs), and `null` reads back as NaN.
pub fn nan_if_null<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(deserializer)?.unwrap_or(f64::NAN))
}

/// Number of equal-width probability bins of [`ece`] and [`calibration_bins`].
pub const CALIBRATION_BINS: usize = 10;

/// Binary labels y = (rate >= 0.5).
pub fn binary_labels(rates: &[f64]) -> Vec<bool> {
    rates.iter().map(|&r| r >= POSITIVE_THRESHOLD).collect()
}

/// Area under the ROC curve (probability that a random positive scores above a random negative,
/// ties counting one half), via the Mann-Whitney U statistic with average ranks. `NaN` when
/// either class is empty.
pub fn roc_auc(scores: &[f64], labels: &[bool]) -> f64 {
    assert_eq!(
        scores.len(),
        labels.len(),
        "scores and labels differ in length"
    );
    let n_pos = labels.iter().filter(|&&l| l).count();
    let n_neg = labels.len() - n_pos;
    if n_pos == 0 || n_neg == 0 {
        return f64::NAN;
    }
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&i, &j| scores[i].total_cmp(&scores[j]));
    let mut rank_sum_pos = 0.0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && scores[order[j + 1]] == scores[order[i]] {
            j += 1;
        }
        // Ranks i+1 ..= j+1 share their average.
        let avg_rank = (i + j) as f64 / 2.0 + 1.0;
        rank_sum_pos += avg_rank * order[i..=j].iter().filter(|&&k| labels[k]).count() as f64;
        i = j + 1;
    }
    let u = rank_sum_pos - (n_pos * (n_pos + 1)) as f64 / 2.0;
    u / (n_pos as f64 * n_neg as f64)
}

/// Fraction of pairs where (p >= 0.5) equals the binary label.
pub fn accuracy(probs: &[f64], labels: &[bool]) -> f64 {
    assert_eq!(
        probs.len(),
        labels.len(),
        "probabilities and labels differ in length"
    );
    if probs.is_empty() {
        return f64::NAN;
    }
    probs
        .iter()
        .zip(labels)
        .filter(|&(&p, &l)| (p >= 0.5) == l)
        .count() as f64
        / probs.len() as f64
}

/// Mean squared error between probabilities and targets (binary labels as 0/1, or rates).
pub fn brier(probs: &[f64], targets: &[f64]) -> f64 {
    assert_eq!(
        probs.len(),
        targets.len(),
        "probabilities and targets differ in length"
    );
    if probs.is_empty() {
        return f64::NAN;
    }
    probs
        .iter()
        .zip(targets)
        .map(|(p, t)| (p - t) * (p - t))
        .sum::<f64>()
        / probs.len() as f64
}

/// Mean binary cross-entropy of probabilities against soft targets in [0, 1] (probabilities
/// clipped to [1e-7, 1 - 1e-7]).
pub fn log_loss(probs: &[f64], targets: &[f64]) -> f64 {
    assert_eq!(
        probs.len(),
        targets.len(),
        "probabilities and targets differ in length"
    );
    if probs.is_empty() {
        return f64::NAN;
    }
    let eps = 1e-7;
    probs
        .iter()
        .zip(targets)
        .map(|(&p, &t)| {
            let p = p.clamp(eps, 1.0 - eps);
            -(t * p.ln() + (1.0 - t) * (1.0 - p).ln())
        })
        .sum::<f64>()
        / probs.len() as f64
}

/// One bin of a reliability diagram.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationBin {
    /// Lower edge of the bin (inclusive).
    pub lo: f64,
    /// Upper edge of the bin (exclusive, except 1.0 for the last bin).
    pub hi: f64,
    /// Number of pairs whose prediction falls in the bin.
    pub count: usize,
    /// Mean prediction in the bin (`NaN` when empty).
    #[serde(deserialize_with = "nan_if_null")]
    pub mean_predicted: f64,
    /// Mean observed success rate in the bin (`NaN` when empty).
    #[serde(deserialize_with = "nan_if_null")]
    pub mean_observed: f64,
}

/// Equal-width reliability bins of predictions against observed success rates.
pub fn calibration_bins(probs: &[f64], rates: &[f64], bins: usize) -> Vec<CalibrationBin> {
    assert_eq!(
        probs.len(),
        rates.len(),
        "probabilities and rates differ in length"
    );
    let mut sum_p = vec![0.0; bins];
    let mut sum_r = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    for (&p, &r) in probs.iter().zip(rates) {
        let b = ((p.clamp(0.0, 1.0) * bins as f64) as usize).min(bins - 1);
        sum_p[b] += p;
        sum_r[b] += r;
        count[b] += 1;
    }
    (0..bins)
        .map(|b| {
            let n = count[b] as f64;
            CalibrationBin {
                lo: b as f64 / bins as f64,
                hi: (b + 1) as f64 / bins as f64,
                count: count[b],
                mean_predicted: if count[b] > 0 { sum_p[b] / n } else { f64::NAN },
                mean_observed: if count[b] > 0 { sum_r[b] / n } else { f64::NAN },
            }
        })
        .collect()
}

/// Expected calibration error with [`CALIBRATION_BINS`] equal-width bins: the count-weighted mean
/// of |mean prediction - mean observed success rate| over the bins.
pub fn ece(probs: &[f64], rates: &[f64]) -> f64 {
    if probs.is_empty() {
        return f64::NAN;
    }
    let n = probs.len() as f64;
    calibration_bins(probs, rates, CALIBRATION_BINS)
        .iter()
        .filter(|b| b.count > 0)
        .map(|b| b.count as f64 / n * (b.mean_predicted - b.mean_observed).abs())
        .sum()
}

/// The metrics of one predictor on one split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Number of pairs.
    pub pairs: usize,
    /// Fraction of pairs with success rate >= 0.5.
    #[serde(deserialize_with = "nan_if_null")]
    pub positive_fraction: f64,
    /// ROC AUC against the binary labels.
    #[serde(deserialize_with = "nan_if_null")]
    pub roc_auc: f64,
    /// Accuracy of (p >= 0.5) against the binary labels.
    #[serde(deserialize_with = "nan_if_null")]
    pub accuracy: f64,
    /// Brier score against the binary labels.
    #[serde(deserialize_with = "nan_if_null")]
    pub brier: f64,
    /// Brier score against the success rates.
    #[serde(deserialize_with = "nan_if_null")]
    pub brier_rate: f64,
    /// Binary cross-entropy against the success rates.
    #[serde(deserialize_with = "nan_if_null")]
    pub log_loss: f64,
    /// Expected calibration error (10 bins) against the success rates.
    #[serde(deserialize_with = "nan_if_null")]
    pub ece: f64,
}

impl Metrics {
    /// All metrics of predictions `probs` for pairs with observed success rates `rates`.
    pub fn compute(probs: &[f64], rates: &[f64]) -> Self {
        let labels = binary_labels(rates);
        let label_values: Vec<f64> = labels.iter().map(|&l| if l { 1.0 } else { 0.0 }).collect();
        Self {
            pairs: probs.len(),
            positive_fraction: if rates.is_empty() {
                f64::NAN
            } else {
                labels.iter().filter(|&&l| l).count() as f64 / rates.len() as f64
            },
            roc_auc: roc_auc(probs, &labels),
            accuracy: accuracy(probs, &labels),
            brier: brier(probs, &label_values),
            brier_rate: brier(probs, rates),
            log_loss: log_loss(probs, rates),
            ece: ece(probs, rates),
        }
    }
}

/// Largest logit offset a skill's fit may take (a factor of about 55 on the odds); a skill whose
/// pairs all succeed (or all fail) would otherwise fit an infinite one.
pub const MAX_SKILL_OFFSET: f64 = 4.0;

/// How far the model's predictions are off from one unseen skill to the next, in logits.
///
/// For each skill (group) of `groups`, the offset `d` that makes `sigmoid(logit(p) + d)` fit
/// the skill's observed rates best (the quasi-likelihood of the rates; Newton's method, `d`
/// clamped to `±MAX_SKILL_OFFSET`), then a robust standard deviation of those offsets over the
/// skills: 1.4826 times their median absolute deviation from 0 (the model is unbiased on
/// average when the offsets centre on 0, and a few skills whose pairs all succeed do not blow
/// it up). Each offset's own estimation error is included, which is small with tens of pairs a
/// skill. `None` with fewer than two skills. The prior of the per-skill offset with which
/// `adl-eval` updates the model from what the robot sees.
pub fn skill_offset_sd(predicted: &[f64], rates: &[f64], groups: &[usize]) -> Option<f64> {
    let mut offsets: Vec<f64> = skill_offsets(predicted, rates, groups)
        .into_iter()
        .map(|(_, d)| d.abs())
        .collect();
    if offsets.len() < 2 {
        return None;
    }
    offsets.sort_by(f64::total_cmp);
    let n = offsets.len();
    let mad = if n % 2 == 1 {
        offsets[n / 2]
    } else {
        (offsets[n / 2 - 1] + offsets[n / 2]) / 2.0
    };
    Some(1.4826 * mad)
}

/// Each skill's maximum-likelihood logit offset: the `d` with which `sigmoid(logit(p) + d)`
/// best fits the rates of that skill's pairs (Newton's method, within
/// +-`MAX_SKILL_OFFSET`), by group in increasing order.
pub fn skill_offsets(predicted: &[f64], rates: &[f64], groups: &[usize]) -> Vec<(usize, f64)> {
    let mut by_skill: std::collections::BTreeMap<usize, Vec<(f64, f64)>> = Default::default();
    for ((&p, &r), &g) in predicted.iter().zip(rates).zip(groups) {
        by_skill.entry(g).or_default().push((logit(p), r));
    }
    by_skill
        .into_iter()
        .map(|(g, pairs)| {
            let mut d = 0.0f64;
            for _ in 0..50 {
                let (mut grad, mut curv) = (0.0, 0.0);
                for &(z, r) in &pairs {
                    let q = sigmoid(z + d);
                    grad += r - q;
                    curv += q * (1.0 - q);
                }
                let step = grad / curv.max(1e-12);
                d = (d + step).clamp(-MAX_SKILL_OFFSET, MAX_SKILL_OFFSET);
                if step.abs() < 1e-9 || d.abs() == MAX_SKILL_OFFSET {
                    break;
                }
            }
            (g, d)
        })
        .collect()
}

/// `ln(p / (1 - p))` with `p` kept within `[1e-4, 1 - 1e-4]`.
pub fn logit(p: f64) -> f64 {
    let p = p.clamp(1e-4, 1.0 - 1e-4);
    (p / (1.0 - p)).ln()
}

/// `1 / (1 + e^-z)`.
pub fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skill_offsets_recover_a_known_spread() {
        // 40 skills, each off by a known logit offset (1.0 in absolute value, either sign):
        // their rates are sigmoid(logit(p) + d); the robust spread is about 1.4826.
        let (mut p, mut r, mut g) = (Vec::new(), Vec::new(), Vec::new());
        for skill in 0..40 {
            let d = if skill % 2 == 0 { 1.0 } else { -1.0 };
            for k in 0..30 {
                let q = 0.05 + 0.9 * k as f64 / 29.0;
                p.push(q);
                r.push(sigmoid(logit(q) + d));
                g.push(skill);
            }
        }
        let sd = skill_offset_sd(&p, &r, &g).unwrap();
        assert!((sd - 1.4826).abs() < 1e-3, "{sd}");
        // A model that is right about every skill: no spread.
        assert!(skill_offset_sd(&p, &p, &g).unwrap() < 1e-6);
        assert_eq!(
            skill_offset_sd(&p[..30], &r[..30], &g[..30]),
            None,
            "one skill"
        );
        assert!((logit(sigmoid(0.7)) - 0.7).abs() < 1e-12);
    }

    #[test]
    fn auc_of_perfect_reversed_and_tied_scores() {
        let labels = [false, false, true, true];
        assert_eq!(roc_auc(&[0.1, 0.2, 0.8, 0.9], &labels), 1.0);
        assert_eq!(roc_auc(&[0.9, 0.8, 0.2, 0.1], &labels), 0.0);
        assert_eq!(roc_auc(&[0.5; 4], &labels), 0.5);
        // One positive tied with one negative: 3 of 4 pairs ordered, 1 tie -> 3.5 / 4.
        assert_eq!(roc_auc(&[0.1, 0.5, 0.5, 0.9], &labels), 0.875);
        assert!(roc_auc(&[0.1, 0.2], &[true, true]).is_nan());
    }

    #[test]
    fn brier_accuracy_and_ece_on_known_values() {
        let probs = [0.0, 1.0, 0.75, 0.25];
        let rates = [0.0, 1.0, 1.0, 0.0];
        let m = Metrics::compute(&probs, &rates);
        assert_eq!(m.accuracy, 1.0);
        assert!((m.brier - 0.03125).abs() < 1e-12);
        assert!((m.ece - 0.125).abs() < 1e-12);
        // A constant prediction equal to the mean rate is perfectly calibrated.
        let rates = [0.2, 0.4, 0.6];
        assert!(ece(&[0.4; 3], &rates) < 1e-12);
    }
}

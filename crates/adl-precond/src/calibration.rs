//! [`Isotonic`]: a monotone map from the network's probability to a calibrated one, fitted
//! after training on the validation split (held-out skills) by pool-adjacent-violators.

use serde::{Deserialize, Serialize};

/// A non-decreasing piecewise-linear map through `(x[i], y[i])` (x strictly increasing), flat
/// beyond its ends; `y` in [0, 1].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Isotonic {
    /// Knots: the mean prediction of each pooled block, increasing.
    pub x: Vec<f64>,
    /// The mean observed rate of each block, non-decreasing.
    pub y: Vec<f64>,
}

impl Isotonic {
    /// Fit to `(predicted, observed)` pairs by pool-adjacent-violators (equal weights), each
    /// block's knot at its mean prediction. `None` without pairs.
    pub fn fit(pairs: &[(f64, f64)]) -> Option<Isotonic> {
        let mut sorted: Vec<(f64, f64)> = pairs
            .iter()
            .copied()
            .filter(|(p, r)| p.is_finite() && r.is_finite())
            .collect();
        if sorted.is_empty() {
            return None;
        }
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Blocks: (sum of predictions, sum of rates, count).
        let mut blocks: Vec<(f64, f64, f64)> = Vec::new();
        for (p, r) in sorted {
            blocks.push((p, r, 1.0));
            while blocks.len() > 1 {
                let (b, a) = (blocks[blocks.len() - 1], blocks[blocks.len() - 2]);
                if a.1 / a.2 < b.1 / b.2 {
                    break;
                }
                blocks.pop();
                let last = blocks.len() - 1;
                blocks[last] = (a.0 + b.0, a.1 + b.1, a.2 + b.2);
            }
        }
        let (mut x, mut y): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
        for (sp, sr, n) in blocks {
            let (px, py) = (sp / n, (sr / n).clamp(0.0, 1.0));
            // Knots with equal means (ties of predictions) keep the last, the larger rate.
            if x.last().is_some_and(|&l| px <= l) {
                *y.last_mut().expect("a knot") = py;
            } else {
                x.push(px);
                y.push(py);
            }
        }
        Some(Isotonic { x, y })
    }

    /// Check the invariants (after reading a file).
    pub fn is_valid(&self) -> bool {
        !self.x.is_empty()
            && self.x.len() == self.y.len()
            && self.x.iter().chain(&self.y).all(|v| v.is_finite())
            && self.x.windows(2).all(|w| w[0] < w[1])
            && self.y.windows(2).all(|w| w[0] <= w[1])
            && self.y.iter().all(|v| (0.0..=1.0).contains(v))
    }

    /// The calibrated probability of `p`.
    pub fn apply(&self, p: f64) -> f64 {
        let (x, y) = (&self.x, &self.y);
        let k = x.partition_point(|&v| v <= p);
        if k == 0 {
            return y[0];
        }
        if k == x.len() {
            return y[x.len() - 1];
        }
        let t = (p - x[k - 1]) / (x[k] - x[k - 1]);
        y[k - 1] + t * (y[k] - y[k - 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_is_monotone_pools_violators_and_interpolates() {
        let f = Isotonic::fit(&[(0.1, 0.3), (0.2, 0.1), (0.5, 0.5), (0.9, 1.0)]).unwrap();
        // (0.1, 0.3) and (0.2, 0.1) violate: pooled at 0.15 -> 0.2.
        assert_eq!(f.x.len(), 3);
        assert!((f.x[0] - 0.15).abs() < 1e-12 && (f.y[0] - 0.2).abs() < 1e-12);
        assert!(f.is_valid());
        assert_eq!(f.apply(0.0), 0.2);
        assert_eq!(f.apply(1.0), 1.0);
        assert!((f.apply(0.7) - 0.75).abs() < 1e-12);
        assert!(Isotonic::fit(&[]).is_none());
        let broken = Isotonic {
            x: vec![0.5, 0.4],
            y: vec![0.1, 0.2],
        };
        assert!(!broken.is_valid());
    }
}

//! Baselines the MLP is compared with on the same validation split.
//!
//! - [`LogisticRegression`]: a linear model with a sigmoid on the same encoded inputs as the MLP
//!   (`[a, b, |a - b|]`, normalised), fitted to the success rates by Newton's method (IRLS) on
//!   the binary cross-entropy with a tiny ridge penalty, i.e. to the optimum, not to an early
//!   stop.
//! - [`KNearestNeighbours`]: k-nearest neighbours in the joint (training task, test task)
//!   feature space. For a query (a, b) it takes the `k` training pairs (a', b') nearest in the
//!   Euclidean distance between the concatenations `[a, b]` and `[a', b']` of the normalised
//!   features (ties by training order) and predicts their mean success rate. `k` is chosen on
//!   the training split alone, by grouped cross-validation (folds never separate a training
//!   task's pairs) on the Brier score, among [`KNN_CANDIDATES`].

use crate::metrics::sigmoid;

/// Ridge penalty of the logistic regression (on the weights, not the intercept).
const RIDGE: f64 = 1e-4;

/// Logistic regression `p = sigmoid(w . x + c)`.
#[derive(Clone, Debug, PartialEq)]
pub struct LogisticRegression {
    /// Weights, one per input column.
    pub weights: Vec<f64>,
    /// Intercept.
    pub intercept: f64,
}

impl LogisticRegression {
    /// Fit to rows `x` (all of the same width) and soft targets in [0, 1].
    #[allow(clippy::needless_range_loop)] // dense matrix code reads best with indices
    pub fn fit(x: &[Vec<f64>], targets: &[f64]) -> Self {
        assert_eq!(x.len(), targets.len(), "rows and targets differ in length");
        let d = x.first().map_or(0, Vec::len);
        let dim = d + 1; // last coordinate: intercept
        let mut theta = vec![0.0; dim];
        let n = x.len().max(1) as f64;
        for _ in 0..100 {
            let mut grad = vec![0.0; dim];
            let mut hess = vec![vec![0.0; dim]; dim];
            for (row, &t) in x.iter().zip(targets) {
                let z = row.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>() + theta[d];
                let p = sigmoid(z);
                let w = (p * (1.0 - p)).max(1e-12);
                for i in 0..dim {
                    let xi = if i < d { row[i] } else { 1.0 };
                    grad[i] += (p - t) * xi / n;
                    for j in 0..=i {
                        let xj = if j < d { row[j] } else { 1.0 };
                        hess[i][j] += w * xi * xj / n;
                    }
                }
            }
            for i in 0..dim {
                for j in 0..i {
                    hess[j][i] = hess[i][j];
                }
            }
            for i in 0..d {
                grad[i] += RIDGE * theta[i];
                hess[i][i] += RIDGE;
            }
            hess[d][d] += 1e-9;
            let Some(step) = solve(hess, grad) else { break };
            let mut max_step: f64 = 0.0;
            for (t, s) in theta.iter_mut().zip(&step) {
                *t -= s;
                max_step = max_step.max(s.abs());
            }
            if max_step < 1e-10 {
                break;
            }
        }
        let intercept = theta.pop().unwrap_or(0.0);
        Self {
            weights: theta,
            intercept,
        }
    }

    /// Predicted probability for one row.
    pub fn predict_row(&self, row: &[f64]) -> f64 {
        sigmoid(
            row.iter()
                .zip(&self.weights)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                + self.intercept,
        )
    }

    /// Predicted probabilities for many rows.
    pub fn predict(&self, rows: &[Vec<f64>]) -> Vec<f64> {
        rows.iter().map(|r| self.predict_row(r)).collect()
    }
}

/// Solve `a x = b` by Gaussian elimination with partial pivoting; `None` if singular.
#[allow(clippy::needless_range_loop)] // dense matrix code reads best with indices
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            if f != 0.0 {
                for k in col..n {
                    a[row][k] -= f * a[col][k];
                }
                b[row] -= f * b[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The values of `k` that [`KNearestNeighbours::fit`] chooses among.
pub const KNN_CANDIDATES: [usize; 9] = [1, 2, 4, 8, 16, 32, 64, 128, 256];

/// Folds of the grouped cross-validation that chooses `k`.
const KNN_FOLDS: usize = 5;

/// k-nearest neighbours in the joint (training task, test task) feature space.
#[derive(Clone, Debug, PartialEq)]
pub struct KNearestNeighbours {
    points: Vec<Vec<f64>>,
    targets: Vec<f64>,
    /// The number of neighbours averaged, chosen on the training data.
    pub k: usize,
}

fn sq_dist(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum()
}

/// Mean target of the `k` points nearest to `q` for each `k` of `ks` (ascending), one pass.
fn knn_means(points: &[&[f64]], targets: &[f64], q: &[f64], ks: &[usize]) -> Vec<f64> {
    let mut d: Vec<(f64, usize)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| (sq_dist(p, q), i))
        .collect();
    let kmax = ks.last().copied().unwrap_or(1).min(d.len()).max(1);
    if kmax < d.len() {
        d.select_nth_unstable_by(kmax - 1, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        d.truncate(kmax);
    }
    d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut out = Vec::with_capacity(ks.len());
    let (mut sum, mut taken) = (0.0, 0usize);
    for &k in ks {
        while taken < k.min(d.len()) {
            sum += targets[d[taken].1];
            taken += 1;
        }
        out.push(if taken == 0 {
            f64::NAN
        } else {
            sum / taken as f64
        });
    }
    out
}

impl KNearestNeighbours {
    /// Remember the training pairs as points `[a', b']` (normalised features) with their success
    /// rates and choose `k` by grouped cross-validation: pairs of one `group` (training task)
    /// are never split across folds; the `k` of [`KNN_CANDIDATES`] with the lowest mean squared
    /// error over the held-out folds wins (the smaller on ties).
    pub fn fit(
        train_a: &[Vec<f64>],
        train_b: &[Vec<f64>],
        targets: Vec<f64>,
        groups: &[usize],
    ) -> Self {
        assert!(
            train_a.len() == targets.len()
                && train_b.len() == targets.len()
                && groups.len() == targets.len(),
            "inputs differ in length"
        );
        let points: Vec<Vec<f64>> = train_a
            .iter()
            .zip(train_b)
            .map(|(a, b)| a.iter().chain(b).copied().collect())
            .collect();
        let mut distinct: Vec<usize> = groups.to_vec();
        distinct.sort_unstable();
        distinct.dedup();
        let fold_of = |g: usize| distinct.binary_search(&g).unwrap_or(0) % KNN_FOLDS;
        let mut sq_err = vec![0.0; KNN_CANDIDATES.len()];
        let mut n = 0usize;
        for fold in 0..KNN_FOLDS.min(distinct.len()) {
            let (mut fit_pts, mut fit_t) = (Vec::new(), Vec::new());
            let mut held = Vec::new();
            for (i, p) in points.iter().enumerate() {
                if fold_of(groups[i]) == fold {
                    held.push(i);
                } else {
                    fit_pts.push(p.as_slice());
                    fit_t.push(targets[i]);
                }
            }
            if fit_pts.is_empty() {
                continue;
            }
            for &i in &held {
                let means = knn_means(&fit_pts, &fit_t, &points[i], &KNN_CANDIDATES);
                for (e, m) in sq_err.iter_mut().zip(means) {
                    *e += (m - targets[i]).powi(2);
                }
                n += 1;
            }
        }
        let k = if n == 0 {
            1
        } else {
            let best = (0..KNN_CANDIDATES.len())
                .min_by(|&a, &b| sq_err[a].total_cmp(&sq_err[b]).then(a.cmp(&b)))
                .unwrap_or(0);
            KNN_CANDIDATES[best]
        };
        Self { points, targets, k }
    }

    /// Mean success rate of the `k` training pairs nearest to (a, b); `NaN` without training
    /// pairs.
    pub fn predict_one(&self, a: &[f64], b: &[f64]) -> f64 {
        let q: Vec<f64> = a.iter().chain(b).copied().collect();
        let pts: Vec<&[f64]> = self.points.iter().map(Vec::as_slice).collect();
        knn_means(&pts, &self.targets, &q, &[self.k])[0]
    }

    /// Predictions for many queries (normalised features).
    pub fn predict(&self, queries: &[(Vec<f64>, Vec<f64>)]) -> Vec<f64> {
        queries
            .iter()
            .map(|(a, b)| self.predict_one(a, b))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logistic_regression_recovers_a_linear_rule() {
        // p = sigmoid(2 x - 1), targets are the exact probabilities.
        let xs: Vec<Vec<f64>> = (0..50).map(|i| vec![i as f64 / 25.0 - 1.0]).collect();
        let ts: Vec<f64> = xs.iter().map(|x| sigmoid(2.0 * x[0] - 1.0)).collect();
        let lr = LogisticRegression::fit(&xs, &ts);
        assert!((lr.weights[0] - 2.0).abs() < 1e-2, "{lr:?}");
        assert!((lr.intercept + 1.0).abs() < 1e-2, "{lr:?}");
    }

    #[test]
    fn knn_averages_the_k_nearest_pairs() {
        let nn = KNearestNeighbours {
            points: vec![vec![0.0, 0.0], vec![0.0, 0.1], vec![1.0, 1.0]],
            targets: vec![0.2, 0.4, 1.0],
            k: 2,
        };
        assert!((nn.predict_one(&[0.0], &[0.05]) - 0.3).abs() < 1e-12);
        assert!((nn.predict_one(&[0.9], &[0.9]) - 0.7).abs() < 1e-12);
    }

    #[test]
    fn knn_chooses_a_large_k_for_noise_and_a_small_k_for_a_sharp_rule() {
        // Sharp rule: success iff b > a, exact targets; neighbours far away only blur it.
        let mut s = 7u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut a, mut b, mut sharp, mut noisy, mut groups) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for g in 0..40 {
            let x = r();
            for _ in 0..20 {
                let y = r();
                a.push(vec![x]);
                b.push(vec![y]);
                sharp.push(f64::from(u8::from(y > x)));
                // Pure noise around a constant 0.5: more neighbours always help.
                noisy.push(f64::from(u8::from(r() < 0.5)));
                groups.push(g);
            }
        }
        let k_sharp = KNearestNeighbours::fit(&a, &b, sharp, &groups).k;
        let k_noisy = KNearestNeighbours::fit(&a, &b, noisy, &groups).k;
        assert!(k_sharp <= 16, "{k_sharp}");
        assert_eq!(k_noisy, 256);
    }
}

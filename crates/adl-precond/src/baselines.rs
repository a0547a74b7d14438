//! Baselines the MLP is compared with on the same validation split.
//!
//! - [`LogisticRegression`]: a linear model with a sigmoid on the same encoded inputs as the MLP
//!   (`[a, b, |a - b|]`, normalised), fitted to the success rates by Newton's method (IRLS) on
//!   the binary cross-entropy with a tiny ridge penalty, i.e. to the optimum, not to an early
//!   stop.
//! - [`NearestNeighbour`]: "same feature vector" nearest neighbour. For a query (a, b) it finds
//!   the training pairs (a', b') minimising `||a - a'|| + ||b - b'||` (Euclidean, on normalised
//!   features) and predicts the mean success rate of all pairs at that minimal distance (ties
//!   within 1e-9). When the training data holds pairs with exactly the query's feature vectors
//!   it therefore predicts their mean observed success.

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

fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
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

/// Nearest neighbour in (training task, test task) feature space.
#[derive(Clone, Debug, PartialEq)]
pub struct NearestNeighbour {
    train_a: Vec<Vec<f64>>,
    train_b: Vec<Vec<f64>>,
    targets: Vec<f64>,
}

fn dist(x: &[f64], y: &[f64]) -> f64 {
    x.iter()
        .zip(y)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

impl NearestNeighbour {
    /// Remember the training pairs `(a', b')` (normalised features) and their success rates.
    pub fn fit(train_a: Vec<Vec<f64>>, train_b: Vec<Vec<f64>>, targets: Vec<f64>) -> Self {
        assert!(
            train_a.len() == targets.len() && train_b.len() == targets.len(),
            "inputs differ in length"
        );
        Self {
            train_a,
            train_b,
            targets,
        }
    }

    /// Mean success rate of the training pairs nearest to (a, b); `NaN` without training pairs.
    pub fn predict_one(&self, a: &[f64], b: &[f64]) -> f64 {
        let mut best = f64::INFINITY;
        let (mut sum, mut count) = (0.0, 0usize);
        for ((ta, tb), &t) in self.train_a.iter().zip(&self.train_b).zip(&self.targets) {
            let d = dist(a, ta) + dist(b, tb);
            if d < best - 1e-9 {
                best = d;
                sum = t;
                count = 1;
            } else if d <= best + 1e-9 {
                sum += t;
                count += 1;
            }
        }
        if count == 0 {
            f64::NAN
        } else {
            sum / count as f64
        }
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
    fn nearest_neighbour_averages_exact_matches() {
        let nn = NearestNeighbour::fit(
            vec![vec![0.0], vec![0.0], vec![1.0]],
            vec![vec![0.0], vec![0.0], vec![1.0]],
            vec![0.2, 0.4, 1.0],
        );
        assert!((nn.predict_one(&[0.0], &[0.1]) - 0.3).abs() < 1e-12);
        assert_eq!(nn.predict_one(&[0.9], &[0.9]), 1.0);
    }
}

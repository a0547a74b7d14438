//! Success estimates that learn from outcomes: the model's prediction is the prior, and every
//! act the robot makes (skill s on task i: a success or a failure) moves the estimates of the
//! tasks still to come.
//!
//! # The update
//! A skill's true success on a task is taken to be `sigmoid(logit(p) + g + e_s)`, where `p` is
//! the model's prediction, `e_s` an offset of that skill (the model's error about it) and `g`
//! an offset shared by every skill (the world as a whole differing from the simulator that
//! trained the model: other slot noise, other friction). A priori `e_s ~ N(0, skill_sd^2)`,
//! independently per skill, and `g ~ N(0, world_sd^2)`. Given the outcomes seen so far, the
//! offsets are set to their posterior mode (Newton's method on the log posterior, which is
//! concave; its Hessian gives the Laplace approximation's standard deviations, reported by
//! [`Beliefs::world_offset`]), and every estimate is `sigmoid(logit(p) + g + e_s)` at that mode.
//! A failure of one skill lowers that skill's estimates most, and everyone's a little through
//! `g`; a skill never seen acting keeps `e_s = 0`.
//!
//! # The parameters
//! `skill_sd` is measured on training data: the spread of the model's per-skill offsets over
//! the skills of its validation split (`adl_precond::metrics::skill_offset_sd`, recorded in a
//! model's `metrics.json`; 0.35 for the committed block-insertion model, 0.89 for Lego).
//! `world_sd` cannot be: the training data come from one world, the simulator, so nothing in
//! them measures how far another world may be. It is set by the usual argument for a weakly
//! informative prior on a logistic model's intercept: one logit ([`WORLD_SD`]), every skill's
//! odds off by a factor of e at one standard deviation, a shift that a handful of outcomes can
//! confirm or undo. Neither is ever set on evaluation sequences.
//!
//! With no outcome seen, every estimate is the model's prediction, bit for bit.

use serde::{Deserialize, Serialize};

use adl_planner::SkillRef;
use adl_precond::metrics::{logit, sigmoid};

/// The prior of the update: standard deviations of the logit offsets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UpdatePrior {
    /// Of one skill's offset (the model's error about one unseen skill).
    pub skill_sd: f64,
    /// Of the offset shared by every skill (the world's difference from the simulator).
    pub world_sd: f64,
}

/// The prior standard deviation of the offset shared by every skill, in logits (see the
/// module documentation).
pub const WORLD_SD: f64 = 1.0;

impl UpdatePrior {
    /// The prior of a model whose per-skill spread is `skill_sd`, with [`WORLD_SD`].
    pub fn from_skill_sd(skill_sd: f64) -> UpdatePrior {
        UpdatePrior {
            skill_sd,
            world_sd: WORLD_SD,
        }
    }

    /// The prior when a model records no spread (a problem file, or a model with fewer than
    /// two validation skills): one logit for a skill too, by the same argument as [`WORLD_SD`].
    pub const DEFAULT: UpdatePrior = UpdatePrior {
        skill_sd: 1.0,
        world_sd: WORLD_SD,
    };
}

/// One outcome: skill `skill` acted where the model predicted success `predicted`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The skill.
    pub skill: SkillRef,
    /// The model's prediction for it on the task it acted on.
    pub predicted: f64,
    /// Whether it succeeded.
    pub success: bool,
}

/// The outcomes seen so far and the offsets they imply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Beliefs {
    /// The prior; `None`: the estimates never move (the model's predictions throughout).
    pub prior: Option<UpdatePrior>,
    /// Every outcome, in order.
    pub outcomes: Vec<Outcome>,
    /// The shared offset at the posterior mode.
    world: f64,
    /// Its Laplace standard deviation.
    world_sd: f64,
    /// The skills' offsets at the mode, by skill (only skills seen acting).
    skills: Vec<(SkillRef, f64)>,
}

impl Beliefs {
    /// No outcome yet.
    pub fn new(prior: Option<UpdatePrior>) -> Beliefs {
        Beliefs {
            prior,
            outcomes: Vec::new(),
            world: 0.0,
            world_sd: prior.map_or(0.0, |p| p.world_sd),
            skills: Vec::new(),
        }
    }

    /// The same outcomes with the estimates fitted anew (what a saved session's beliefs must
    /// equal).
    pub fn refit(&self) -> Beliefs {
        let mut b = Beliefs::new(self.prior);
        b.outcomes = self.outcomes.clone();
        if !b.outcomes.is_empty() {
            b.fit();
        }
        b
    }

    /// Record an outcome and move the estimates.
    pub fn observe(&mut self, outcome: Outcome) {
        self.outcomes.push(outcome);
        self.fit();
    }

    /// The estimated success of `skill` where the model predicts `predicted`.
    pub fn estimate(&self, skill: SkillRef, predicted: f64) -> f64 {
        let offset = self.world + self.skill_offset(skill);
        if offset == 0.0 {
            return predicted;
        }
        sigmoid(logit(predicted) + offset)
    }

    /// The shared offset at the posterior mode and its Laplace standard deviation.
    pub fn world_offset(&self) -> (f64, f64) {
        (self.world, self.world_sd)
    }

    /// The offset of `skill` at the posterior mode (0 for a skill never seen acting).
    pub fn skill_offset(&self, skill: SkillRef) -> f64 {
        self.skills
            .iter()
            .find(|(s, _)| *s == skill)
            .map_or(0.0, |(_, e)| *e)
    }

    /// The posterior mode of (g, e_s for each skill seen), by Newton's method.
    fn fit(&mut self) {
        let Some(prior) = self.prior else {
            return;
        };
        let mut skills: Vec<SkillRef> = self.outcomes.iter().map(|o| o.skill).collect();
        skills.sort_unstable();
        skills.dedup();
        // Parameters: [g, e_0, e_1, ...]; a zero prior deviation pins its parameter at 0.
        let k = skills.len() + 1;
        let variance: Vec<f64> = std::iter::once(prior.world_sd)
            .chain(std::iter::repeat_n(prior.skill_sd, skills.len()))
            .map(|sd| sd * sd)
            .collect();
        let data: Vec<(usize, f64, f64)> = self
            .outcomes
            .iter()
            .map(|o| {
                let j = 1 + skills.binary_search(&o.skill).unwrap_or(0);
                (j, logit(o.predicted), f64::from(u8::from(o.success)))
            })
            .collect();
        let free = |i: usize| variance[i] > 0.0;
        let objective = |theta: &[f64]| -> f64 {
            let mut f = 0.0;
            for &(j, z, y) in &data {
                let q = sigmoid(z + theta[0] + theta[j]).clamp(1e-300, 1.0 - 1e-16);
                f += y * q.ln() + (1.0 - y) * (1.0 - q).ln();
            }
            f - (0..k)
                .filter(|&i| free(i))
                .map(|i| theta[i] * theta[i] / (2.0 * variance[i]))
                .sum::<f64>()
        };
        let mut theta = vec![0.0; k];
        let mut hessian = vec![vec![0.0; k]; k];
        for _ in 0..100 {
            let mut grad = vec![0.0; k];
            for row in hessian.iter_mut() {
                row.fill(0.0);
            }
            for &(j, z, y) in &data {
                let q = sigmoid(z + theta[0] + theta[j]);
                let (r, w) = (y - q, q * (1.0 - q));
                for (a, b) in [(0, 0), (0, j), (j, 0), (j, j)] {
                    hessian[a][b] -= w;
                }
                grad[0] += r;
                grad[j] += r;
            }
            for i in 0..k {
                if free(i) {
                    grad[i] -= theta[i] / variance[i];
                    hessian[i][i] -= 1.0 / variance[i];
                } else {
                    // A pinned parameter: no step along it.
                    grad[i] = 0.0;
                    for row in hessian.iter_mut() {
                        row[i] = 0.0;
                    }
                    hessian[i].fill(0.0);
                    hessian[i][i] = -1.0;
                }
            }
            let step = solve(&hessian, &grad);
            // Newton's step on a concave function, halved until the objective does not fall.
            let before = objective(&theta);
            let mut t = 1.0;
            let mut next: Vec<f64> = theta.iter().zip(&step).map(|(a, s)| a - s).collect();
            while objective(&next) < before - 1e-12 && t > 1e-6 {
                t /= 2.0;
                next = theta.iter().zip(&step).map(|(a, s)| a - t * s).collect();
            }
            let moved = theta
                .iter()
                .zip(&next)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            theta = next;
            if moved < 1e-10 {
                break;
            }
        }
        // The Laplace approximation: the covariance is the inverse of the negative Hessian.
        let mut unit = vec![0.0; k];
        unit[0] = 1.0;
        let column = solve(&hessian, &unit);
        self.world_sd = if free(0) {
            (-column[0]).max(0.0).sqrt()
        } else {
            0.0
        };
        self.world = theta[0];
        self.skills = skills
            .iter()
            .enumerate()
            .map(|(i, &s)| (s, theta[i + 1]))
            .collect();
    }
}

/// Solve `a x = b` for a small dense symmetric system (Gaussian elimination with partial
/// pivoting).
fn solve(a: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut m: Vec<Vec<f64>> = a
        .iter()
        .zip(b)
        .map(|(row, &v)| {
            let mut r = row.clone();
            r.push(v);
            r
        })
        .collect();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&x, &y| m[x][col].abs().total_cmp(&m[y][col].abs()))
            .unwrap_or(col);
        m.swap(col, pivot);
        let p = m[col][col];
        if p.abs() < 1e-300 {
            continue;
        }
        let pivot_row = m[col].clone();
        for (r, row) in m.iter_mut().enumerate() {
            if r != col {
                let f = row[col] / p;
                if f != 0.0 {
                    for (x, &y) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                        *x -= f * y;
                    }
                }
            }
        }
    }
    (0..n)
        .map(|i| {
            if m[i][i].abs() < 1e-300 {
                0.0
            } else {
                m[i][n] / m[i][i]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const fn skill(j: usize) -> SkillRef {
        SkillRef::Learned(j)
    }

    #[test]
    fn without_outcomes_or_without_a_prior_the_estimates_are_the_models() {
        let b = Beliefs::new(Some(UpdatePrior::DEFAULT));
        assert_eq!(b.estimate(skill(3), 0.8137), 0.8137);
        let mut off = Beliefs::new(None);
        off.observe(Outcome {
            skill: skill(3),
            predicted: 0.9,
            success: false,
        });
        assert_eq!(off.estimate(skill(3), 0.9), 0.9);
    }

    #[test]
    fn a_failing_skill_falls_most_and_the_others_a_little() {
        let mut b = Beliefs::new(Some(UpdatePrior::from_skill_sd(1.0)));
        for _ in 0..3 {
            b.observe(Outcome {
                skill: skill(0),
                predicted: 0.9,
                success: false,
            });
        }
        let (failing, other) = (b.estimate(skill(0), 0.9), b.estimate(skill(1), 0.9));
        assert!(failing < 0.5, "three failures at 0.9: {failing}");
        assert!(other < 0.9 && other > failing, "{other}");
        // The mode balances the likelihood against the prior: the gradient is zero there.
        let (g, _) = b.world_offset();
        let e = b.skill_offset(skill(0));
        let q = sigmoid(logit(0.9) + g + e);
        assert!((3.0 * (0.0 - q) - g).abs() < 1e-8, "dg");
        assert!((3.0 * (0.0 - q) - e).abs() < 1e-8, "de");
    }

    #[test]
    fn successes_where_success_was_expected_barely_move_the_estimates() {
        let mut b = Beliefs::new(Some(UpdatePrior::from_skill_sd(1.0)));
        for _ in 0..5 {
            b.observe(Outcome {
                skill: skill(2),
                predicted: 0.97,
                success: true,
            });
        }
        let e = b.estimate(skill(2), 0.97);
        assert!(e > 0.97 && e < 0.99, "{e}");
        // With the world's offset pinned, only the skill moves.
        let mut pinned = Beliefs::new(Some(UpdatePrior {
            skill_sd: 1.0,
            world_sd: 0.0,
        }));
        pinned.observe(Outcome {
            skill: skill(2),
            predicted: 0.5,
            success: false,
        });
        assert_eq!(pinned.world_offset(), (0.0, 0.0));
        assert_eq!(pinned.estimate(skill(7), 0.5), 0.5);
        assert!(pinned.estimate(skill(2), 0.5) < 0.5);
    }
}

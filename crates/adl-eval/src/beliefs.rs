//! Success estimates that learn from outcomes: the model's prediction is the prior, and every
//! act the robot makes (skill s on task i: a success or a failure) moves the estimates of the
//! tasks still to come.
//!
//! # The update
//! A skill's true success on a task is taken to be `sigmoid(logit(p) + g + sd u_s)`, where `p`
//! is the model's prediction, `sd` that prediction's spread (`adl_precond::Prediction::sd`,
//! [`crate::tables::Tables::sd`]; `skill_sd` where the tables hold none), `u_s` a standardised
//! offset of that skill (the model's error about it, larger where the model is less sure) and
//! `g` an offset shared by every skill (the world as a whole differing from the simulator that
//! trained the model: other slot noise, other friction). A priori `u_s` is a standard normal,
//! or a Student t with `dof` degrees of freedom where the model's spread says its errors are
//! heavy-tailed, independently per skill, and `g ~ N(0, world_sd^2)`. An outcome of a skill
//! moves its estimates on every task, each by that task's spread. Given the outcomes seen so far, the
//! offsets are set to their posterior mode (Newton's method on the log posterior, which is
//! concave for the normal; for the t, the step's curvature is the t's scale-mixture weight and
//! a halving line search keeps every step uphill; its Hessian gives the Laplace approximation's standard deviations, reported by
//! [`Beliefs::world_offset`]), and every estimate is `sigmoid(logit(p) + g + e_s)` at that mode.
//! A failure of one skill lowers that skill's estimates most, and everyone's a little through
//! `g`; a skill never seen acting keeps `e_s = 0`.
//!
//! # The parameters
//! The spreads and the shape are measured on training data: the model's `Spread`, fitted on the
//! skills of its validation split on test tasks held out of training ([`UpdatePrior::of_model`]).
//! A model without one falls back on `skill_sd`, the spread of its per-skill offsets over the
//! validation skills (`adl_precond::metrics::skill_offset_sd`, in its `metrics.json`).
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
    /// Of one skill's offset (the model's error about one unseen skill) where an outcome's
    /// prediction carries no spread of its own ([`Outcome::sd`]).
    pub skill_sd: f64,
    /// Of the offset shared by every skill (the world's difference from the simulator).
    pub world_sd: f64,
    /// The shape of a skill's standardised offset: a Student t with these degrees of freedom
    /// (heavy tails: a few skills far off), a normal when `None`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dof: Option<f64>,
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
            dof: None,
        }
    }

    /// The prior of a model with a fitted spread ([`adl_precond::Spread`]): each prediction's
    /// own spread scales its skill's standardised offset, of the spread's shape; a prediction
    /// without one uses the spread's floor (at least 0.05 logits).
    pub fn from_spread(spread: &adl_precond::Spread) -> UpdatePrior {
        UpdatePrior {
            skill_sd: spread.floor.max(0.05),
            world_sd: WORLD_SD,
            dof: spread.dof,
        }
    }

    /// The prior of a model: of its fitted spread where it has one ([`UpdatePrior::from_spread`]),
    /// else of its recorded per-skill spread ([`UpdatePrior::from_skill_sd`]), else
    /// [`UpdatePrior::DEFAULT`].
    pub fn of_model(spread: Option<&adl_precond::Spread>, skill_sd: Option<f64>) -> UpdatePrior {
        match (spread, skill_sd) {
            (Some(s), _) => UpdatePrior::from_spread(s),
            (None, Some(sd)) => UpdatePrior::from_skill_sd(sd),
            (None, None) => UpdatePrior::DEFAULT,
        }
    }

    /// The prior when a model records no spread (a problem file, or a model with fewer than
    /// two validation skills): one logit for a skill too, by the same argument as [`WORLD_SD`].
    pub const DEFAULT: UpdatePrior = UpdatePrior {
        skill_sd: 1.0,
        world_sd: WORLD_SD,
        dof: None,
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
    /// The spread of that prediction, in logits ([`crate::tables::Tables::sd`]); `None`: the
    /// prior's `skill_sd`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sd: Option<f64>,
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

    /// The estimated success of `skill` where the model predicts `predicted` with spread
    /// `sd` (`None`: the prior's `skill_sd`).
    pub fn estimate(&self, skill: SkillRef, predicted: f64, sd: Option<f64>) -> f64 {
        let offset = self.world + self.scale(sd) * self.standardised_offset(skill);
        if offset == 0.0 {
            return predicted;
        }
        sigmoid(logit(predicted) + offset)
    }

    /// The scale of a skill's standardised offset on a prediction with spread `sd`.
    fn scale(&self, sd: Option<f64>) -> f64 {
        sd.unwrap_or_else(|| self.prior.map_or(0.0, |p| p.skill_sd))
    }

    /// The shared offset at the posterior mode and its Laplace standard deviation.
    pub fn world_offset(&self) -> (f64, f64) {
        (self.world, self.world_sd)
    }

    /// The offset of `skill` at the posterior mode on a prediction without a spread of its
    /// own (0 for a skill never seen acting).
    pub fn skill_offset(&self, skill: SkillRef) -> f64 {
        self.scale(None) * self.standardised_offset(skill)
    }

    /// The standardised offset of `skill` at the posterior mode (0 for a skill never seen
    /// acting): its logit offset on a prediction is this times the prediction's spread.
    pub fn standardised_offset(&self, skill: SkillRef) -> f64 {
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
        // Parameters: [g, u_0, u_1, ...], the shared offset and each skill's standardised
        // offset (its logit offset on a prediction is u times the prediction's spread); a zero
        // prior deviation pins its parameter at 0.
        let k = skills.len() + 1;
        let world_var = prior.world_sd * prior.world_sd;
        let data: Vec<(usize, f64, f64, f64)> = self
            .outcomes
            .iter()
            .map(|o| {
                let j = 1 + skills.binary_search(&o.skill).unwrap_or(0);
                let scale = o.sd.unwrap_or(prior.skill_sd);
                (j, logit(o.predicted), f64::from(u8::from(o.success)), scale)
            })
            .collect();
        // A skill whose every outcome has spread 0 has nothing to move: pinned.
        let free = |i: usize| {
            if i == 0 {
                world_var > 0.0
            } else {
                data.iter().any(|&(j, _, _, a)| j == i && a > 0.0)
            }
        };
        let free: Vec<bool> = (0..k).map(free).collect();
        // The standardised offset's log prior, its slope and a curvature bound (the normal's
        // own; for the t, its scale-mixture weight, which keeps the step an ascent).
        let dof = prior.dof;
        let log_prior = |u: f64| match dof {
            None => -0.5 * u * u,
            Some(v) => -(v + 1.0) / 2.0 * (u * u / v).ln_1p(),
        };
        let slope_curv = |u: f64| match dof {
            None => (-u, -1.0),
            Some(v) => {
                let w = (v + 1.0) / (v + u * u);
                (-w * u, -w)
            }
        };
        let objective = |theta: &[f64]| -> f64 {
            let mut f = 0.0;
            for &(j, z, y, a) in &data {
                let q = sigmoid(z + theta[0] + a * theta[j]).clamp(1e-300, 1.0 - 1e-16);
                f += y * q.ln() + (1.0 - y) * (1.0 - q).ln();
            }
            if free[0] {
                f -= theta[0] * theta[0] / (2.0 * world_var);
            }
            f + (1..k)
                .filter(|&i| free[i])
                .map(|i| log_prior(theta[i]))
                .sum::<f64>()
        };
        let mut theta = vec![0.0; k];
        let mut hessian = vec![vec![0.0; k]; k];
        for _ in 0..100 {
            let mut grad = vec![0.0; k];
            for row in hessian.iter_mut() {
                row.fill(0.0);
            }
            for &(j, z, y, a) in &data {
                let q = sigmoid(z + theta[0] + a * theta[j]);
                let (r, w) = (y - q, q * (1.0 - q));
                hessian[0][0] -= w;
                hessian[0][j] -= w * a;
                hessian[j][0] -= w * a;
                hessian[j][j] -= w * a * a;
                grad[0] += r;
                grad[j] += r * a;
            }
            for i in 0..k {
                if !free[i] {
                    // A pinned parameter: no step along it.
                    grad[i] = 0.0;
                    for row in hessian.iter_mut() {
                        row[i] = 0.0;
                    }
                    hessian[i].fill(0.0);
                    hessian[i][i] = -1.0;
                } else if i == 0 {
                    grad[0] -= theta[0] / world_var;
                    hessian[0][0] -= 1.0 / world_var;
                } else {
                    let (g, c) = slope_curv(theta[i]);
                    grad[i] += g;
                    hessian[i][i] += c;
                }
            }
            let step = solve(&hessian, &grad);
            // The step on the log posterior (concave for the normal), halved until the
            // objective does not fall.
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
        self.world_sd = if free[0] {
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
        assert_eq!(b.estimate(skill(3), 0.8137, None), 0.8137);
        let mut off = Beliefs::new(None);
        off.observe(Outcome {
            skill: skill(3),
            predicted: 0.9,
            success: false,
            sd: None,
        });
        assert_eq!(off.estimate(skill(3), 0.9, None), 0.9);
    }

    #[test]
    fn a_failing_skill_falls_most_and_the_others_a_little() {
        let mut b = Beliefs::new(Some(UpdatePrior::from_skill_sd(1.0)));
        for _ in 0..3 {
            b.observe(Outcome {
                skill: skill(0),
                predicted: 0.9,
                success: false,
                sd: None,
            });
        }
        let (failing, other) = (
            b.estimate(skill(0), 0.9, None),
            b.estimate(skill(1), 0.9, None),
        );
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
                sd: None,
            });
        }
        let e = b.estimate(skill(2), 0.97, None);
        assert!(e > 0.97 && e < 0.99, "{e}");
        // With the world's offset pinned, only the skill moves.
        let mut pinned = Beliefs::new(Some(UpdatePrior {
            skill_sd: 1.0,
            world_sd: 0.0,
            dof: None,
        }));
        pinned.observe(Outcome {
            skill: skill(2),
            predicted: 0.5,
            success: false,
            sd: None,
        });
        assert_eq!(pinned.world_offset(), (0.0, 0.0));
        assert_eq!(pinned.estimate(skill(7), 0.5, None), 0.5);
        assert!(pinned.estimate(skill(2), 0.5, None) < 0.5);
    }

    #[test]
    fn an_outcome_moves_a_skill_by_its_predictions_spreads() {
        // The same failure seen on a prediction of spread 0.5 or 2: the standardised offset
        // is the same posterior either way, so the surer pair moves the skill less.
        let prior = UpdatePrior {
            skill_sd: 1.0,
            world_sd: 0.0,
            dof: None,
        };
        let after = |sd: f64| {
            let mut b = Beliefs::new(Some(prior));
            b.observe(Outcome {
                skill: skill(0),
                predicted: 0.8,
                success: false,
                sd: Some(sd),
            });
            b
        };
        let (sure, unsure) = (after(0.5), after(2.0));
        assert!(
            sure.estimate(skill(0), 0.8, Some(0.5)) > unsure.estimate(skill(0), 0.8, Some(2.0))
        );
        // On another task the same skill moves by that task's spread: not at all at spread 0.
        assert_eq!(unsure.estimate(skill(0), 0.6, Some(0.0)), 0.6);
        let u = unsure.standardised_offset(skill(0));
        let moved = unsure.estimate(skill(0), 0.6, Some(0.3));
        assert!((moved - sigmoid(logit(0.6) + 0.3 * u)).abs() < 1e-15);
        // A spread equal to the prior's skill_sd is the old update, to rounding.
        let mut old = Beliefs::new(Some(prior));
        let mut new = Beliefs::new(Some(prior));
        for (p, ok) in [(0.8, false), (0.7, true), (0.9, false)] {
            let o = Outcome {
                skill: skill(1),
                predicted: p,
                success: ok,
                sd: None,
            };
            old.observe(o);
            new.observe(Outcome { sd: Some(1.0), ..o });
        }
        let (a, b) = (
            old.estimate(skill(1), 0.5, None),
            new.estimate(skill(1), 0.5, Some(1.0)),
        );
        assert!((a - b).abs() < 1e-12, "{a} {b}");
    }

    #[test]
    fn a_heavy_tailed_prior_lets_a_skill_far_off_go_further() {
        // Ten failures where 0.95 was predicted: under a t prior with 2 dof the skill's
        // offset goes further than under the normal of the same scale (the data outweigh a
        // prior that allows skills far off), and the fit stays at the mode (zero slope).
        let fit = |dof: Option<f64>| {
            let mut b = Beliefs::new(Some(UpdatePrior {
                skill_sd: 0.5,
                world_sd: 0.0,
                dof,
            }));
            for _ in 0..10 {
                b.observe(Outcome {
                    skill: skill(0),
                    predicted: 0.95,
                    success: false,
                    sd: None,
                });
            }
            b
        };
        let (normal, t) = (fit(None), fit(Some(2.0)));
        let (un, ut) = (
            normal.standardised_offset(skill(0)),
            t.standardised_offset(skill(0)),
        );
        assert!(ut < un && un < 0.0, "normal {un}, t {ut}");
        let q = sigmoid(logit(0.95) + 0.5 * ut);
        let slope = 10.0 * (0.0 - q) * 0.5 - 3.0 * ut / (2.0 + ut * ut);
        assert!(slope.abs() < 1e-6, "{slope}");
    }
}

//! [`Patch`]: a model trained in simulation, adapted to a lab's own outcomes after training.
//!
//! # The correction
//! `logit p' = shift + slope * logit p`, applied to every prediction after the ensemble's mean
//! (and the calibration map, if any); a prediction's spread (in logits) is multiplied by
//! `slope`. Two numbers, so a few hundred outcomes pin them down: a world that differs from the
//! simulation's the same way on every pair (more friction, more noise, another gripper) shows as
//! a shift, one where the model's confidence is off as a slope.
//!
//! [`PatchForm::Shift`] (the default) fits the shift alone, the slope held at 1;
//! [`PatchForm::Affine`] fits both. A robot's outcomes come from its acts, which a plan chooses
//! where the model is confident, so they cover a narrow band of predictions: there the slope and
//! the shift can hardly be told apart, and a slope fitted on them moves the predictions far
//! outside the band (where the planner decides between acting and delegating) with nothing to
//! support it. Measured on the block-insertion figure in a world of three times the friction
//! (crates/adl-data's README), a fitted slope (0.5 to 0.6) halved the log loss of the acts but
//! made the calibration on every other pair worse than no patch; the shift improved both.
//!
//! # The fit
//! Maximum a posteriori on the outcomes (`successes` of `trials` per pair, at the base model's
//! predictions), with a normal prior on each number: `shift ~ N(0, 1)`, `slope ~ N(1, 0.5^2)`
//! (so with few outcomes, or outcomes all at one end of the scale, the patch stays near the
//! identity). Newton's method on the two numbers: the log posterior is concave, so it converges
//! from the identity in a few steps. The fit is a pure function of its input.

use serde::{Deserialize, Serialize};

use crate::metrics::{logit, sigmoid};

/// Prior standard deviation of [`Patch::shift`], logits.
pub const SHIFT_PRIOR_SD: f64 = 1.0;
/// Prior standard deviation of [`Patch::slope`] around 1.
pub const SLOPE_PRIOR_SD: f64 = 0.5;

/// Which numbers of a [`Patch`] a fit adapts (module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PatchForm {
    /// The shift alone; the slope stays 1.
    #[default]
    Shift,
    /// The shift and the slope.
    Affine,
}

impl PatchForm {
    /// The form's name (`shift`, `affine`).
    pub fn name(self) -> &'static str {
        match self {
            PatchForm::Shift => "shift",
            PatchForm::Affine => "affine",
        }
    }

    /// The form of a name (`shift`, `affine`).
    pub fn parse(name: &str) -> Option<PatchForm> {
        match name {
            "shift" => Some(PatchForm::Shift),
            "affine" => Some(PatchForm::Affine),
            _ => None,
        }
    }
}

/// The correction a lab's outcomes make to a model's predictions (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    /// Added to the prediction's logit (after the slope).
    pub shift: f64,
    /// Multiplies the prediction's logit (and its spread).
    pub slope: f64,
    /// Executions (trials) the patch was fitted on.
    pub outcomes: f64,
}

/// One observed pair: the base model's predicted probability, successes and trials.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observed {
    /// The base model's prediction (probability).
    pub p: f64,
    /// Successes observed.
    pub successes: f64,
    /// Executions.
    pub trials: f64,
}

impl Patch {
    /// The identity (no change).
    pub const IDENTITY: Patch = Patch {
        shift: 0.0,
        slope: 1.0,
        outcomes: 0.0,
    };

    /// Whether the numbers are usable: finite, slope > 0, outcomes >= 0.
    pub fn is_valid(&self) -> bool {
        self.shift.is_finite()
            && self.slope.is_finite()
            && self.slope > 0.0
            && self.outcomes.is_finite()
            && self.outcomes >= 0.0
    }

    /// The patched probability of a prediction `p`.
    pub fn apply(&self, p: f64) -> f64 {
        sigmoid(self.shift + self.slope * logit(p))
    }

    /// The patched spread (logits) of a prediction's spread `sd`.
    pub fn apply_sd(&self, sd: f64) -> f64 {
        self.slope * sd
    }

    /// This patch applied after `first`: `self(first(p))` as one patch.
    pub fn after(&self, first: &Patch) -> Patch {
        Patch {
            shift: self.shift + self.slope * first.shift,
            slope: self.slope * first.slope,
            outcomes: self.outcomes + first.outcomes,
        }
    }

    /// The maximum a posteriori patch of `observed` of the given form (module documentation).
    /// Pairs with no trials add nothing; no pairs give the identity.
    pub fn fit(observed: &[Observed], form: PatchForm) -> Patch {
        let xs: Vec<(f64, f64, f64)> = observed
            .iter()
            .filter(|o| o.trials > 0.0)
            .map(|o| (logit(o.p), o.successes, o.trials))
            .collect();
        let outcomes: f64 = xs.iter().map(|x| x.2).sum();
        let (vs, vb) = (SHIFT_PRIOR_SD.powi(2), SLOPE_PRIOR_SD.powi(2));
        let objective = |s: f64, b: f64| -> f64 {
            let mut f = -0.5 * s * s / vs - 0.5 * (b - 1.0).powi(2) / vb;
            for &(z, k, n) in &xs {
                let eta = s + b * z;
                // k log sigmoid(eta) + (n - k) log sigmoid(-eta), stably.
                f += k * log_sigmoid(eta) + (n - k) * log_sigmoid(-eta);
            }
            f
        };
        let (mut s, mut b) = (0.0_f64, 1.0_f64);
        let mut f = objective(s, b);
        for _ in 0..100 {
            // Gradient and (negative) Hessian of the log posterior.
            let (mut gs, mut gb) = (-s / vs, -(b - 1.0) / vb);
            let (mut hss, mut hsb, mut hbb) = (1.0 / vs, 0.0, 1.0 / vb);
            for &(z, k, n) in &xs {
                let q = sigmoid(s + b * z);
                let r = k - n * q;
                gs += r;
                gb += r * z;
                let w = n * q * (1.0 - q);
                hss += w;
                hsb += w * z;
                hbb += w * z * z;
            }
            let (ds, db) = match form {
                PatchForm::Shift => (gs / hss, 0.0),
                PatchForm::Affine => {
                    let det = hss * hbb - hsb * hsb;
                    if det.is_nan() || det <= 0.0 {
                        break;
                    }
                    ((hbb * gs - hsb * gb) / det, (hss * gb - hsb * gs) / det)
                }
            };
            // Halve the step until the posterior does not fall (it is concave, so a full
            // Newton step rarely needs it) and the slope stays positive.
            let mut t = 1.0;
            let mut moved = false;
            for _ in 0..40 {
                let (s1, b1) = (s + t * ds, b + t * db);
                if b1 > 0.0 {
                    let f1 = objective(s1, b1);
                    if f1 >= f {
                        (s, b, f) = (s1, b1, f1);
                        moved = true;
                        break;
                    }
                }
                t *= 0.5;
            }
            if !moved || (t * ds).abs().max((t * db).abs()) < 1e-10 {
                break;
            }
        }
        Patch {
            shift: s,
            slope: b,
            outcomes,
        }
    }
}

/// `ln sigmoid(x)`, without overflow.
fn log_sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        -(-x).exp().ln_1p()
    } else {
        x - x.exp().ln_1p()
    }
}

/// Mean log loss (nats per execution) of predictions `p` on `observed`'s outcomes, the
/// predictions kept within `[1e-4, 1 - 1e-4]` as [`logit`] keeps them.
pub fn log_loss(observed: &[Observed], p: impl Fn(&Observed) -> f64) -> f64 {
    let (mut loss, mut n) = (0.0, 0.0);
    for o in observed {
        let q = p(o).clamp(1e-4, 1.0 - 1e-4);
        loss -= o.successes * q.ln() + (o.trials - o.successes) * (1.0 - q).ln();
        n += o.trials;
    }
    loss / n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Outcomes drawn deterministically (a fixed low-discrepancy sequence) from a world whose
    /// true logit is `shift + slope * logit(p)`.
    fn world(shift: f64, slope: f64, pairs: usize) -> Vec<Observed> {
        (0..pairs)
            .map(|i| {
                let p = 0.05 + 0.9 * ((i as f64 * 0.618_033_988_7) % 1.0);
                let q = sigmoid(shift + slope * logit(p));
                let u = (i as f64 * 0.754_877_666_2 + 0.1) % 1.0;
                Observed {
                    p,
                    successes: f64::from(u < q),
                    trials: 1.0,
                }
            })
            .collect()
    }

    #[test]
    fn no_outcomes_give_the_identity() {
        assert_eq!(Patch::fit(&[], PatchForm::Shift), Patch::IDENTITY);
        assert_eq!(Patch::fit(&[], PatchForm::Affine), Patch::IDENTITY);
        let p = Patch::IDENTITY;
        for q in [0.01, 0.3, 0.5, 0.9] {
            assert!((p.apply(q) - q).abs() < 1e-12);
        }
    }

    #[test]
    fn a_shifted_world_is_recovered_and_lowers_the_log_loss() {
        let obs = world(-1.2, 1.0, 4000);
        let patch = Patch::fit(&obs, PatchForm::Affine);
        assert!((patch.shift + 1.2).abs() < 0.15, "{patch:?}");
        assert!((patch.slope - 1.0).abs() < 0.15, "{patch:?}");
        assert_eq!(patch.outcomes, 4000.0);
        let before = log_loss(&obs, |o| o.p);
        let after = log_loss(&obs, |o| patch.apply(o.p));
        assert!(after < before - 0.02, "{before} -> {after}");
    }

    #[test]
    fn an_overconfident_model_gets_a_slope_below_one() {
        let patch = Patch::fit(&world(0.0, 0.5, 4000), PatchForm::Affine);
        assert!((patch.slope - 0.5).abs() < 0.12, "{patch:?}");
        assert!(patch.shift.abs() < 0.15, "{patch:?}");
    }

    #[test]
    fn few_outcomes_stay_near_the_identity_and_the_fit_is_at_the_posterior_mode() {
        // Ten outcomes, all failures at high predictions: the prior holds the patch back.
        let obs: Vec<Observed> = (0..10)
            .map(|_| Observed {
                p: 0.9,
                successes: 0.0,
                trials: 1.0,
            })
            .collect();
        let patch = Patch::fit(&obs, PatchForm::Affine);
        assert!(patch.shift < 0.0 && patch.shift > -3.0, "{patch:?}");
        assert!(patch.slope > 0.0 && patch.slope < 1.0, "{patch:?}");
        // Zero gradient at the fit.
        let grad = |s: f64, b: f64| {
            let z = logit(0.9);
            let q = sigmoid(s + b * z);
            let r = -10.0 * q;
            (
                r - s / SHIFT_PRIOR_SD.powi(2),
                r * z - (b - 1.0) / SLOPE_PRIOR_SD.powi(2),
            )
        };
        let (gs, gb) = grad(patch.shift, patch.slope);
        assert!(gs.abs() < 1e-6 && gb.abs() < 1e-6, "{gs} {gb}");
    }

    #[test]
    fn the_shift_form_keeps_the_slope_and_recovers_the_shift() {
        let obs = world(-1.2, 1.0, 4000);
        let patch = Patch::fit(&obs, PatchForm::Shift);
        assert_eq!(patch.slope, 1.0);
        assert!((patch.shift + 1.2).abs() < 0.15, "{patch:?}");
        // At the mode the shift's gradient is zero.
        let g: f64 = obs
            .iter()
            .map(|o| o.successes - o.trials * sigmoid(patch.shift + logit(o.p)))
            .sum::<f64>()
            - patch.shift / SHIFT_PRIOR_SD.powi(2);
        assert!(g.abs() < 1e-6, "{g}");
        // Outcomes in a narrow band of predictions (as a plan's acts are): the shift is still
        // found, and moves every prediction alike, inside the band and outside it.
        let band: Vec<Observed> = world(-1.0, 1.0, 4000)
            .into_iter()
            .filter(|o| o.p > 0.8)
            .collect();
        let s = Patch::fit(&band, PatchForm::Shift);
        assert!((s.shift + 1.0).abs() < 0.25, "{s:?}");
        let at = |q: f64| logit(s.apply(q)) - logit(q);
        assert!((at(0.1) - at(0.9)).abs() < 1e-9);
        assert_eq!(PatchForm::parse("affine"), Some(PatchForm::Affine));
        assert_eq!(
            PatchForm::parse(PatchForm::Shift.name()),
            Some(PatchForm::Shift)
        );
        assert_eq!(PatchForm::parse("slope"), None);
    }

    #[test]
    fn patches_compose_and_scale_the_spread() {
        let a = Patch {
            shift: -0.5,
            slope: 1.2,
            outcomes: 10.0,
        };
        let b = Patch {
            shift: 0.3,
            slope: 0.8,
            outcomes: 5.0,
        };
        let ab = b.after(&a);
        for p in [0.05, 0.4, 0.7, 0.95] {
            assert!((ab.apply(p) - b.apply(a.apply(p))).abs() < 1e-9);
        }
        assert_eq!(ab.outcomes, 15.0);
        assert!((ab.apply_sd(0.5) - 0.5 * 1.2 * 0.8).abs() < 1e-12);
        assert!(!Patch { slope: 0.0, ..a }.is_valid());
        assert!(
            !Patch {
                shift: f64::NAN,
                ..a
            }
            .is_valid()
        );
        assert!(a.is_valid());
    }
}

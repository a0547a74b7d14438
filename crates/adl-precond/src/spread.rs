//! [`Spread`]: how sure the model is of one prediction, as the standard deviation of its error
//! in logits, fitted after training on the skills of the validation split.
//!
//! # The error model
//! A skill's true success on a task is taken to be `sigmoid(logit(p) + e)`, where `p` is the
//! prediction and `e` the model's error about that skill there. The error is mostly the skill's
//! (the same skill better or worse than predicted on every task), so it is written
//! `e = sd * u`: `u` one standardised offset per skill, `sd` the pair's spread,
//! `sqrt((scale * m)^2 + floor^2)`, where `m` is the standard deviation of the ensemble
//! members' logits on the pair (0 for a model of one member). `u` follows a Student t with
//! `dof` degrees of freedom (heavy tails: a few skills far off), a normal when `dof` is `None`.
//!
//! # The fit
//! On the validation skills (never trained on), each skill's offset `e_s` is its maximum
//! likelihood logit offset (`crate::metrics::skill_offsets`) and `m_s` the root mean square of
//! its pairs' member spreads. `(scale, floor, dof)` maximise the likelihood of the `e_s`
//! under `e_s = sd_s u_s` on a grid (scale from 0 to 8 by 0.1, floor from 0 to 3 by 0.02, dof
//! in 1, 2, 3, 4, 6, 10, 30, normal). With few skills the grid's dof is a rough guide; the
//! closing check is the standardised offsets `e_s / sd_s` on skills the fit never saw (the
//! figure's oracle tables), whose spread should be about 1.

use serde::{Deserialize, Serialize};

/// The prediction error's spread model (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    /// Multiplies the ensemble members' logit standard deviation.
    pub scale: f64,
    /// The part of the error the ensemble does not see, in logits.
    pub floor: f64,
    /// Degrees of freedom of the standardised offset's Student t; `None`: a normal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dof: Option<f64>,
    /// Validation skills the fit used.
    pub skills: usize,
}

/// The degrees of freedom the fit tries (`None`: the normal).
const DOFS: [Option<f64>; 8] = [
    Some(1.0),
    Some(2.0),
    Some(3.0),
    Some(4.0),
    Some(6.0),
    Some(10.0),
    Some(30.0),
    None,
];

/// Log density of the standardised offset `u` (the constants kept, so different dof
/// compare).
fn log_density(u: f64, dof: Option<f64>) -> f64 {
    log_normaliser(dof) + log_kernel(u, dof)
}

/// The constant part of [`log_density`].
fn log_normaliser(dof: Option<f64>) -> f64 {
    match dof {
        None => -0.5 * (2.0 * std::f64::consts::PI).ln(),
        Some(v) => {
            ln_gamma((v + 1.0) / 2.0) - ln_gamma(v / 2.0) - 0.5 * (v * std::f64::consts::PI).ln()
        }
    }
}

/// The part of [`log_density`] that depends on `u`.
fn log_kernel(u: f64, dof: Option<f64>) -> f64 {
    match dof {
        None => -0.5 * u * u,
        Some(v) => -(v + 1.0) / 2.0 * (u * u / v).ln_1p(),
    }
}

/// `ln Gamma(x)` for x > 0 (Lanczos, g = 7, 9 terms; about 15 digits).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, &g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

impl Spread {
    /// The spread of a pair whose ensemble members' logits have standard deviation
    /// `member_sd`, in logits.
    pub fn sd(&self, member_sd: f64) -> f64 {
        (self.scale * self.scale * member_sd * member_sd + self.floor * self.floor).sqrt()
    }

    /// Log density of a standardised offset `u` under this spread's shape.
    pub fn log_density(&self, u: f64) -> f64 {
        log_density(u, self.dof)
    }

    /// Whether the numbers are usable: finite, scale and floor >= 0 (not both 0), dof > 0.
    pub fn is_valid(&self) -> bool {
        self.scale.is_finite()
            && self.floor.is_finite()
            && self.scale >= 0.0
            && self.floor >= 0.0
            && (self.scale > 0.0 || self.floor > 0.0)
            && self.dof.is_none_or(|v| v.is_finite() && v > 0.0)
    }

    /// Fit to the validation skills' `(offset e_s, member spread m_s)` by maximum likelihood
    /// on the grid of the module documentation. `None` with fewer than two skills.
    pub fn fit(skills: &[(f64, f64)]) -> Option<Spread> {
        let skills: Vec<(f64, f64)> = skills
            .iter()
            .copied()
            .filter(|(e, m)| e.is_finite() && m.is_finite())
            .collect();
        if skills.len() < 2 {
            return None;
        }
        let any_spread = skills.iter().any(|&(_, m)| m > 0.0);
        let scales: Vec<f64> = if any_spread {
            (0..=80).map(|i| i as f64 * 0.1).collect()
        } else {
            vec![0.0]
        };
        let floors: Vec<f64> = (0..=150).map(|i| i as f64 * 0.02).collect();
        let mut best: Option<(f64, Spread)> = None;
        for &dof in &DOFS {
            let constant = skills.len() as f64 * log_normaliser(dof);
            for &scale in &scales {
                for &floor in &floors {
                    let candidate = Spread {
                        scale,
                        floor,
                        dof,
                        skills: skills.len(),
                    };
                    if !candidate.is_valid() {
                        continue;
                    }
                    let ll: f64 = constant
                        + skills
                            .iter()
                            .map(|&(e, m)| {
                                let sd = candidate.sd(m);
                                log_kernel(e / sd, dof) - sd.ln()
                            })
                            .sum::<f64>();
                    if ll.is_finite() && best.as_ref().is_none_or(|(b, _)| ll > *b + 1e-12) {
                        best = Some((ll, candidate));
                    }
                }
            }
        }
        best.map(|(_, s)| s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_known_values() {
        for (x, want) in [
            (1.0, 0.0),
            (2.0, 0.0),
            (0.5, 0.5 * std::f64::consts::PI.ln()),
            (5.0, 24f64.ln()),
            (10.5, 13.940_625_219_403_763),
        ] {
            assert!((ln_gamma(x) - want).abs() < 1e-10, "{x}: {}", ln_gamma(x));
        }
    }

    #[test]
    fn the_t_density_integrates_to_one_and_tends_to_the_normal() {
        for dof in DOFS {
            let integral: f64 = (-400_000..=400_000)
                .map(|i| log_density(i as f64 * 1e-3, dof).exp() * 1e-3)
                .sum();
            // dof 1 (Cauchy) loses 2/(pi 400) of its mass beyond +-400.
            let tail = if dof == Some(1.0) { 0.0016 } else { 1e-4 };
            assert!((integral - 1.0).abs() < tail, "{dof:?}: {integral}");
        }
        let gap = (log_density(1.3, Some(1e6)) - log_density(1.3, None)).abs();
        assert!(gap < 1e-5, "{gap}");
    }

    /// Offsets drawn as `sd(m) * u`, u normal (by inverse-CDF-free Box-Muller on a fixed
    /// lattice of uniforms).
    fn draws(scale: f64, floor: f64, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let u1 = (i as f64 + 0.5) / n as f64;
                let u2 = ((i * 7919) % n) as f64 / n as f64;
                let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                let m = 0.1 + 0.9 * (((i * 104_729) % n) as f64 / n as f64);
                let sd = (scale * scale * m * m + floor * floor).sqrt();
                (sd * z, m)
            })
            .collect()
    }

    #[test]
    fn the_fit_recovers_a_known_spread() {
        let fit = Spread::fit(&draws(1.5, 0.2, 600)).unwrap();
        assert!((fit.scale - 1.5).abs() < 0.15, "{fit:?}");
        assert!(fit.floor < 0.35, "{fit:?}");
        assert!(fit.dof.is_none_or(|v| v >= 10.0), "normal draws: {fit:?}");
        // Without member spreads (one member) only the floor is fitted: about the offsets' sd.
        let flat: Vec<(f64, f64)> = draws(0.0, 0.7, 600)
            .into_iter()
            .map(|(e, _)| (e, 0.0))
            .collect();
        let fit = Spread::fit(&flat).unwrap();
        assert_eq!(fit.scale, 0.0);
        assert!((fit.floor - 0.7).abs() < 0.05, "{fit:?}");
        assert!(Spread::fit(&flat[..1]).is_none());
    }

    #[test]
    fn heavy_tailed_offsets_get_few_degrees_of_freedom() {
        // A standard normal with a tenth of the skills ten times as far off.
        let offsets: Vec<(f64, f64)> = draws(0.0, 0.5, 600)
            .into_iter()
            .enumerate()
            .map(|(i, (e, _))| (if i % 10 == 0 { 10.0 * e } else { e }, 0.0))
            .collect();
        let fit = Spread::fit(&offsets).unwrap();
        assert!(fit.dof.is_some_and(|v| v <= 4.0), "{fit:?}");
    }

    #[test]
    fn invalid_spreads_are_told() {
        let ok = Spread {
            scale: 1.0,
            floor: 0.1,
            dof: Some(3.0),
            skills: 5,
        };
        assert!(ok.is_valid());
        for bad in [
            Spread { scale: -1.0, ..ok },
            Spread {
                floor: f64::NAN,
                ..ok
            },
            Spread {
                scale: 0.0,
                floor: 0.0,
                ..ok
            },
            Spread {
                dof: Some(0.0),
                ..ok
            },
        ] {
            assert!(!bad.is_valid(), "{bad:?}");
        }
    }
}

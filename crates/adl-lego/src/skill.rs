//! The robust-tapping skill: learned in the coverage simulation, executed with tap noise.
//!
//! Pick-up and place-and-wiggle are fixed and common to all parts; what is learned is the list of
//! taps that presses the placed part onto the base plate. A tap is stored in the grasp frame
//! *normalised by the part's size* (`u = x / width`, `v = y / height`, both in `[-0.5, 0.5]`),
//! so the same list scales to parts of the same shape and another size.
//!
//! **Learning** (the paper's coverage simulation) from a task's image: the part component's
//! pixels are mapped into the grasp frame through the image's pose (the user-given bounding box
//! and grasp location); then taps are placed until discs of radius `effect_radius_m - learn_margin_m` [3 cm - 5 mm] around
//! the taps cover every pixel; finally the set is reduced: in the order sampled, a tap is dropped
//! when the others still cover every pixel (the result is irreducible: no tap can go).
//!
//! **Execution** on a target part: each normalised tap is mapped by the target's size into its
//! grasp frame, Gaussian noise of `tap_noise_m` [2 mm] per axis is added, and a tap acts only if
//! its pad touches the part (its centre within `pad_radius_m` [4 mm] of a stud cell; a tap
//! beside the part presses nothing). The execution succeeds when
//! every stud of the part lies within `effect_radius_m` [3 cm] of an acting tap (every stud is
//! pressed home). The paper's real-robot rule fails a stack when two or more corners are not
//! locked; a stud farther than 3 cm from every tap is not locked, and we ask for all studs, so our
//! rule is the stricter one (it implies that every corner is locked).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::image::{Image, Pose, RenderConfig, pixel_to_grasp};
use crate::part::Part;

/// Settings of the coverage simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TapConfig {
    /// Distance from a tap within which a stud is pressed home, metres (default 0.03: the
    /// paper's "a single tapping action has an effect up to about 3 cm").
    pub effect_radius_m: f64,
    /// Safety margin of learning, metres: learning covers the image with discs of radius
    /// `effect_radius_m - learn_margin_m` so that the skill tolerates tap noise (default 0.005).
    pub learn_margin_m: f64,
    /// Standard deviation of the tap position noise along each axis, metres (default 0.002).
    pub tap_noise_m: f64,
    /// Radius of the tapping pad, metres: a tap acts when its centre lands within this distance
    /// of the part (the pad touches it) (default 0.004; at most one stud pitch, 8 mm).
    pub pad_radius_m: f64,
    /// Candidate tap points sampled on the image in learning (default 200).
    pub candidates: usize,
    /// Candidates lie at least this far inside the part's outline in the image, metres, so
    /// that tap noise rarely pushes a tap off the part (default 0.004: half a stud; parts too
    /// thin for it take candidates anywhere on them).
    pub tap_inset_m: f64,
}

impl Default for TapConfig {
    fn default() -> Self {
        Self {
            effect_radius_m: 0.03,
            learn_margin_m: 0.005,
            tap_noise_m: 0.002,
            pad_radius_m: 0.004,
            candidates: 200,
            tap_inset_m: 0.004,
        }
    }
}

/// A learned robust-tapping skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Skill {
    /// Tap locations in the grasp frame normalised by the part's size, `[u, v]` with
    /// `u = x / width` and `v = y / height`, in the order they are tapped.
    pub taps: Vec<[f64; 2]>,
}

fn covers(a: [f64; 2], b: [f64; 2], r2: f64) -> bool {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy <= r2
}

/// Learn a skill for `part` seen in `image` (taken in `pose`), deterministically from `seed`
/// (see the module docs).
pub fn learn(
    part: &Part,
    image: &Image,
    pose: &Pose,
    render: &RenderConfig,
    config: &TapConfig,
    seed: u64,
) -> Skill {
    let points: Vec<[f64; 2]> = image
        .part_pixels()
        .map(|(c, r)| pixel_to_grasp(render, pose, c, r))
        .collect();
    let r = (config.effect_radius_m - config.learn_margin_m).max(0.0);
    let r2 = r * r;
    // Candidate taps: points sampled uniformly (with replacement) among the part's pixels at
    // least `tap_inset_m` inside its outline (all its pixels when none is).
    let inset_px = (config.tap_inset_m * render.px_per_m * pose.scale).round() as i64;
    let side = image.side as i64;
    let on_part = |c: i64, r: i64| {
        (0..side).contains(&c) && (0..side).contains(&r) && image.part[(r * side + c) as usize]
    };
    let interior: Vec<[f64; 2]> = image
        .part_pixels()
        .filter(|&(c, r)| {
            let (c, r) = (c as i64, r as i64);
            [(inset_px, 0), (-inset_px, 0), (0, inset_px), (0, -inset_px)]
                .iter()
                .all(|(dc, dr)| on_part(c + dc, r + dr))
        })
        .map(|(c, r)| pixel_to_grasp(render, pose, c, r))
        .collect();
    let pool = if interior.is_empty() {
        &points
    } else {
        &interior
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let candidates: Vec<[f64; 2]> = if pool.is_empty() {
        Vec::new()
    } else {
        (0..config.candidates)
            .map(|_| pool[rng.random_range(0..pool.len())])
            .collect()
    };
    // The pixels each candidate covers.
    let reach: Vec<Vec<usize>> = candidates
        .iter()
        .map(|c| {
            (0..points.len())
                .filter(|&k| covers(*c, points[k], r2))
                .collect()
        })
        .collect();
    // Greedy cover: take the candidate covering the most uncovered pixels (the first on ties)
    // until every pixel is covered or no candidate adds any.
    let mut covered = vec![false; points.len()];
    let mut n_uncovered = points.len();
    let mut chosen: Vec<usize> = Vec::new();
    while n_uncovered > 0 {
        let (best, gain) = reach
            .iter()
            .enumerate()
            .map(|(c, ks)| (c, ks.iter().filter(|&&k| !covered[k]).count()))
            .fold((0, 0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if gain == 0 {
            break;
        }
        for &k in &reach[best] {
            if !covered[k] {
                covered[k] = true;
                n_uncovered -= 1;
            }
        }
        chosen.push(best);
    }
    // Reduce: latest first, drop a tap whenever the others still cover every covered pixel.
    let mut count = vec![0u32; points.len()];
    for &c in &chosen {
        for &k in &reach[c] {
            count[k] += 1;
        }
    }
    let mut keep = vec![true; chosen.len()];
    for t in (0..chosen.len()).rev() {
        if reach[chosen[t]].iter().all(|&k| count[k] >= 2) {
            keep[t] = false;
            for &k in &reach[chosen[t]] {
                count[k] -= 1;
            }
        }
    }
    let taps: Vec<[f64; 2]> = chosen.iter().map(|&c| candidates[c]).collect();
    let [w, h] = part.size_m();
    Skill {
        taps: taps
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(t, _)| [t[0] / w, t[1] / h])
            .collect(),
    }
}

/// Execute `skill` once on `part` with tap noise drawn from `seed`; `true` when every stud is
/// pressed home (see the module docs).
pub fn execute(skill: &Skill, part: &Part, config: &TapConfig, seed: u64) -> bool {
    execute_detailed(skill, part, config, seed).success
}

/// One execution of a skill on a part, in full ([`execute_detailed`]); grasp frame of the
/// target part, metres.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Execution {
    /// Where each tap landed: the normalised tap scaled to the part's size plus the noise.
    pub taps_m: Vec<[f64; 2]>,
    /// Whether each tap's pad touched the part (only those press studs).
    pub acting: Vec<bool>,
    /// The part's stud centres.
    pub studs_m: Vec<[f64; 2]>,
    /// Whether each stud lies within `effect_radius_m` of an acting tap (pressed home).
    pub pressed: Vec<bool>,
    /// Every stud pressed: the stack holds.
    pub success: bool,
}

/// [`execute`] with everything it computed: the same noise, the same outcome.
pub fn execute_detailed(skill: &Skill, part: &Part, config: &TapConfig, seed: u64) -> Execution {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, config.tap_noise_m.max(0.0)).ok();
    let [w, h] = part.size_m();
    let taps_m: Vec<[f64; 2]> = skill
        .taps
        .iter()
        .map(|t| {
            let mut n = || noise.map_or(0.0, |d| d.sample(&mut rng));
            [t[0] * w + n(), t[1] * h + n()]
        })
        .collect();
    let acting: Vec<bool> = taps_m
        .iter()
        .map(|p| {
            part.distance_within_pitch_m(*p)
                .is_some_and(|d| d <= config.pad_radius_m)
        })
        .collect();
    let r2 = config.effect_radius_m * config.effect_radius_m;
    let studs_m = part.stud_centres_m();
    let pressed: Vec<bool> = studs_m
        .iter()
        .map(|s| {
            taps_m
                .iter()
                .zip(&acting)
                .any(|(t, a)| *a && covers(*t, *s, r2))
        })
        .collect();
    Execution {
        success: pressed.iter().all(|p| *p),
        taps_m,
        acting,
        studs_m,
        pressed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::render;

    fn part(text: &str) -> Part {
        Part::from_toml_str("p", text).unwrap()
    }

    fn learned(p: &Part, seed: u64) -> Skill {
        let render_config = RenderConfig::default();
        let pose = Pose::sample(&render_config, seed);
        let image = render(p, &pose, &render_config);
        learn(
            p,
            &image,
            &pose,
            &render_config,
            &TapConfig::default(),
            seed,
        )
    }

    fn rate(skill: &Skill, p: &Part) -> f64 {
        (0..200)
            .filter(|&s| execute(skill, p, &TapConfig::default(), s))
            .count() as f64
            / 200.0
    }

    #[test]
    fn a_learned_skill_works_on_its_part_and_scales_to_a_larger_copy_only_with_enough_taps() {
        let small = part("[[bricks]]\nx = 0\ny = 0\nw = 4\nh = 4\n");
        let big = part("[[bricks]]\nx = 0\ny = 0\nw = 16\nh = 16\n");
        let s = learned(&small, 1);
        assert_eq!(s.taps.len(), 1, "{s:?}");
        assert!(rate(&s, &small) > 0.95);
        // One tap cannot press a 12.8 cm plate home.
        assert_eq!(rate(&s, &big), 0.0);
        let b = learned(&big, 2);
        assert!(b.taps.len() >= 4, "{b:?}");
        assert!(rate(&b, &big) > 0.8, "{}", rate(&b, &big));
        // The big plate's taps, scaled down, still press the small one (some land on it).
        assert!(rate(&b, &small) > 0.8);
    }

    #[test]
    fn taps_off_the_part_do_nothing() {
        let ring = part(
            "[[bricks]]\nx = 0\ny = 0\nw = 12\nh = 2\n[[bricks]]\nx = 0\ny = 10\nw = 12\nh = 2\n[[bricks]]\nx = 0\ny = 2\nw = 2\nh = 8\n[[bricks]]\nx = 10\ny = 2\nw = 2\nh = 8\n",
        );
        let centre = Skill {
            taps: vec![[0.0, 0.0]],
        };
        assert_eq!(rate(&centre, &ring), 0.0);
        assert!(!execute(
            &Skill { taps: vec![] },
            &ring,
            &TapConfig::default(),
            1
        ));
        let s = learned(&ring, 3);
        assert!(rate(&s, &ring) > 0.8);
    }

    #[test]
    fn a_detailed_execution_has_the_outcome_and_noise_of_a_plain_one() {
        // A small plate's one tap presses it home, never the large plate.
        let p = part("[[bricks]]\nx = 0\ny = 0\nw = 16\nh = 16\n");
        let small = part("[[bricks]]\nx = 0\ny = 0\nw = 4\nh = 4\n");
        let s = learned(&small, 1);
        let config = TapConfig::default();
        let mut outcomes = [0, 0];
        for seed in 0..100 {
            for target in [&p, &small] {
                let e = execute_detailed(&s, target, &config, seed);
                assert_eq!(e.success, execute(&s, target, &config, seed));
                assert_eq!(e.taps_m.len(), s.taps.len());
                assert_eq!(e.acting.len(), s.taps.len());
                assert_eq!(e.studs_m, target.stud_centres_m());
                assert_eq!(e.success, e.pressed.iter().all(|p| *p));
                outcomes[usize::from(e.success)] += 1;
            }
        }
        assert!(outcomes[0] > 0 && outcomes[1] > 0, "{outcomes:?}");
    }

    #[test]
    fn learning_is_deterministic_and_irreducible() {
        let p = part("[[bricks]]\nx = 0\ny = 0\nw = 2\nh = 20\n");
        assert_eq!(learned(&p, 5), learned(&p, 5));
        let s = learned(&p, 5);
        assert!(s.taps.len() >= 2 && s.taps.len() <= 4, "{s:?}");
        assert!(s.taps.iter().flatten().all(|v| v.abs() <= 0.75));
    }
}

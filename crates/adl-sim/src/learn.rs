//! Learning a skill for a task: a scripted demonstrator that knows the task's true geometry
//! proposes a contact strategy, and the cross-entropy method (CEM) refines it under slot noise.
//!
//! Demonstrator strategies (wall faces within `reach` of the slot centre, per axis):
//! * **corner** (walls along one x and one z direction): push diagonally into the corner with low
//!   stiffness (overshooting by `overshoot`), move back stiffly by the known wall-to-slot offset,
//!   descend compliantly and press;
//! * **wall + slide** (a wall along one axis only): push into the wall while stepping 1 cm to one
//!   side along the other axis, move back by the known offset and put the block down on the board,
//!   then slide 2 cm across the slot with downward pressure (it drops in when it passes over the
//!   hole), and press;
//! * **slide** (no wall within reach): the same slide without the localising push.
//!
//! CEM: a Gaussian over the 24 parameters (per waypoint: translation and log-stiffness), mean
//! initialised at the demonstration. Each iteration samples `population` candidates (candidate 0
//! is the current mean), evaluates every candidate on the same `eval_seeds` noise draws (common
//! random numbers), keeps the `elites` best (ties broken by index) and refits. Candidates are
//! evaluated in parallel with rayon and collected in index order, so the result does not depend
//! on the thread count. Finally the refined skill and the demonstration are compared on
//! `final_seeds` fresh noise draws and the better one (demonstration on ties) is returned.

use adl_domain::derive_seed;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::rollout::{Rollout, SimConfig, rollout};
use crate::scene::{BLOCK_HALF, Scene};
use crate::skill::{SOFT, STIFF, Skill, Waypoint};

/// Settings of skill learning. Defaults in parentheses.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LearnConfig {
    /// Walls whose face is within this distance of the slot centre are used by the
    /// demonstrator, metres (default 0.03).
    pub reach: f64,
    /// How far past the expected wall contact a push aims, metres (default 0.012 = 4 sigma).
    pub overshoot: f64,
    /// CEM iterations (default 3); 0 returns the demonstration.
    pub iterations: usize,
    /// Candidates per iteration (default 12).
    pub population: usize,
    /// Elites kept per iteration (default 4).
    pub elites: usize,
    /// Noise draws per candidate evaluation (default 6).
    pub eval_seeds: usize,
    /// Noise draws for the final comparison with the demonstration (default 16).
    pub final_seeds: usize,
    /// Initial CEM standard deviation of translations, metres (default 0.0015).
    pub sigma_translation: f64,
    /// Initial CEM standard deviation of log-stiffness (default 0.25).
    pub sigma_log_stiffness: f64,
}

impl Default for LearnConfig {
    fn default() -> Self {
        LearnConfig {
            reach: 0.03,
            overshoot: 0.012,
            iterations: 3,
            population: 12,
            elites: 4,
            eval_seeds: 6,
            final_seeds: 16,
            sigma_translation: 0.0015,
            sigma_log_stiffness: 0.25,
        }
    }
}

/// The demonstrator's strategy for a task.
pub fn demonstration(scene: &Scene, cell: (u32, u32), cfg: &LearnConfig, id: &str) -> Skill {
    let (x, z) = scene.cell_center(cell.0, cell.1);
    let d = scene.wall_distances(x, z, 1.0);
    // Nearest wall per axis within reach: (sign, distance of the block centre at contact).
    let pick = |p: f64, m: f64| -> Option<(f64, f64)> {
        let (s, dist) = if p <= m { (1.0, p) } else { (-1.0, m) };
        (dist <= cfg.reach).then_some((s, dist - BLOCK_HALF))
    };
    let wx = pick(d[0], d[1]);
    let wz = pick(d[2], d[3]);
    let o = cfg.overshoot;
    let push = 40.0;
    let wps = match (wx, wz) {
        (Some((sx, ax)), Some((sz, az))) => vec![
            Waypoint::new([sx * (ax + o), 0.0, sz * (az + o)], [push, STIFF, push]),
            Waypoint::new([-sx * ax, 0.0, -sz * az], [STIFF, STIFF, STIFF]),
            Waypoint::new([0.0, -0.035, 0.0], [STIFF, SOFT, STIFF]),
            Waypoint::new([0.0, -0.01, 0.0], [STIFF, SOFT, STIFF]),
        ],
        (wx, wz) => {
            // Localise along the wall axis (if any), slide along the other one.
            let (wall, slide_axis) = match (wx, wz) {
                (Some(w), None) => (Some((0usize, w)), 2usize),
                (None, Some(w)) => (Some((2usize, w)), 0usize),
                _ => (None, 2usize),
            };
            let mut w1 = [0.0; 3];
            let mut k1 = [STIFF; 3];
            let mut w2 = [0.0, -0.012, 0.0];
            if let Some((axis, (s, a))) = wall {
                w1[axis] = s * (a + o);
                k1[axis] = push;
                w2[axis] = -s * a;
            }
            w1[slide_axis] = -0.01;
            let mut w3 = [0.0, -0.02, 0.0];
            w3[slide_axis] = 0.022;
            let mut k2 = [STIFF, SOFT, STIFF];
            k2[slide_axis] = STIFF;
            let mut k3 = [STIFF, SOFT, STIFF];
            k3[slide_axis] = 150.0;
            let mut slide = Waypoint::new(w3, k3);
            slide.duration = 0.6;
            vec![
                Waypoint::new(w1, k1),
                Waypoint::new(w2, k2),
                slide,
                Waypoint::new([0.0, -0.01, 0.0], [STIFF, SOFT, STIFF]),
            ]
        }
    };
    Skill {
        id: id.to_string(),
        waypoints: wps,
    }
}

/// Noise `(x, z)` of the slot estimate for one execution, metres: `N(0, sigma^2)` per axis.
pub fn execution_noise(seed: u64, sigma: f64) -> [f64; 2] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, sigma.max(0.0)).expect("valid sigma");
    [n.sample(&mut rng), n.sample(&mut rng)]
}

/// The CEM objective of one rollout: 1 for success, otherwise a small shaping term in
/// `[-0.1, 0.3]` rewarding depth and penalising the final horizontal offset.
pub fn score(r: &Rollout, sim: &SimConfig) -> f64 {
    if r.success {
        1.0
    } else {
        0.3 * (r.depth / sim.success_depth).clamp(0.0, 1.0) - 2.0 * r.final_offset.min(0.05)
    }
}

fn to_params(s: &Skill) -> Vec<f64> {
    s.waypoints
        .iter()
        .flat_map(|w| {
            w.translation
                .into_iter()
                .chain(w.stiffness.iter().map(|k| k.max(1.0).ln()))
        })
        .collect()
}

fn from_params(template: &Skill, p: &[f64]) -> Skill {
    let mut s = template.clone();
    for (i, w) in s.waypoints.iter_mut().enumerate() {
        let b = &p[i * 6..i * 6 + 6];
        w.translation = [b[0], b[1], b[2]];
        w.stiffness = [
            b[3].exp().clamp(5.0, 3000.0),
            b[4].exp().clamp(5.0, 3000.0),
            b[5].exp().clamp(5.0, 3000.0),
        ];
    }
    s
}

fn mean_score(
    scene: &Scene,
    cell: (u32, u32),
    skill: &Skill,
    seeds: &[u64],
    sigma: f64,
    sim: &SimConfig,
) -> (f64, f64) {
    let mut total = 0.0;
    let mut succ = 0.0;
    for &s in seeds {
        let r = rollout(scene, cell, skill, execution_noise(s, sigma), sim, false);
        total += score(&r, sim);
        succ += f64::from(u8::from(r.success));
    }
    let n = seeds.len().max(1) as f64;
    (total / n, succ / n)
}

/// Learn a skill for the slot of `cell` in `scene`: demonstration + CEM, deterministic from
/// `seed` whatever the rayon thread count. `sigma` is the slot-estimate noise (m per axis).
pub fn learn(
    scene: &Scene,
    cell: (u32, u32),
    id: &str,
    seed: u64,
    sigma: f64,
    sim: &SimConfig,
    cfg: &LearnConfig,
) -> Skill {
    let demo = demonstration(scene, cell, cfg, id);
    if cfg.iterations == 0 {
        return demo;
    }
    let mut mean = to_params(&demo);
    let mut std: Vec<f64> = (0..mean.len())
        .map(|i| {
            if i % 6 < 3 {
                cfg.sigma_translation
            } else {
                cfg.sigma_log_stiffness
            }
        })
        .collect();
    let pop = cfg.population.max(2);
    let elites = cfg.elites.clamp(1, pop);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for it in 0..cfg.iterations {
        let seeds: Vec<u64> = (0..cfg.eval_seeds.max(1))
            .map(|k| derive_seed(seed, &[1, it as u64, k as u64]))
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[2, it as u64]));
        let cands: Vec<Vec<f64>> = (0..pop)
            .map(|c| {
                if c == 0 {
                    mean.clone()
                } else {
                    mean.iter()
                        .zip(&std)
                        .map(|(m, s)| m + s * rng.sample::<f64, _>(StandardNormal))
                        .collect()
                }
            })
            .collect();
        let scores: Vec<f64> = cands
            .par_iter()
            .map(|p| mean_score(scene, cell, &from_params(&demo, p), &seeds, sigma, sim).0)
            .collect();
        let mut order: Vec<usize> = (0..pop).collect();
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
        if best.as_ref().is_none_or(|(s, _)| scores[order[0]] > *s) {
            best = Some((scores[order[0]], cands[order[0]].clone()));
        }
        let el: Vec<&Vec<f64>> = order[..elites].iter().map(|&i| &cands[i]).collect();
        for d in 0..mean.len() {
            let m = el.iter().map(|p| p[d]).sum::<f64>() / elites as f64;
            let v = el.iter().map(|p| (p[d] - m).powi(2)).sum::<f64>() / elites as f64;
            let floor = if d % 6 < 3 { 0.2e-3 } else { 0.05 };
            mean[d] = m;
            std[d] = v.sqrt().max(floor);
        }
    }
    let refined = from_params(&demo, &best.map(|b| b.1).unwrap_or(mean));
    let seeds: Vec<u64> = (0..cfg.final_seeds.max(1))
        .map(|k| derive_seed(seed, &[3, k as u64]))
        .collect();
    let pair = [&demo, &refined];
    let res: Vec<(f64, f64)> = pair
        .par_iter()
        .map(|s| mean_score(scene, cell, s, &seeds, sigma, sim))
        .collect();
    if res[1].0 > res[0].0 { refined } else { demo }
}

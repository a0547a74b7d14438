//! Learning a skill for a task: a scripted demonstrator that knows the task's true geometry
//! proposes a contact strategy, and the cross-entropy method (CEM) refines it under slot noise.
//!
//! The demonstrator ([`demonstration`]) uses the tilted, corner-first insertion of peg-in-hole
//! practice, a 6-D strategy: it tilts the block by [`TILT`] about a horizontal axis so that the
//! corner leading along a diagonal is lowest, puts it down beside the slot, slides it along
//! the diagonal with downward pressure until the corner drops into the opening and seats in its
//! far corner (the opening's two walls funnel it there), rights the block about that corner with
//! compliant translation and presses it in with a compliant wrist ([`WRIST_SOFT`]). Where a wall
//! face lies within `reach` of the slot along an axis, it first pushes into the nearest such wall
//! with low stiffness (overshooting by `overshoot`) and backs off by the known wall-to-slot
//! offset while putting the block down, which removes the estimate error along that axis: the
//! skill then carries that offset, so it works on tasks whose wall is at a similar distance and
//! fails as the distance differs more than the search can absorb.
//!
//! CEM: a Gaussian over the 36 parameters (per waypoint: translation, rotation vector and
//! log-stiffness), mean initialised at the demonstration. Each iteration samples `population`
//! candidates (candidate 0 is the current mean), evaluates every candidate on the same
//! `eval_seeds` noise draws (common random numbers), keeps the `elites` best (ties broken by
//! index) and refits. Candidates are
//! evaluated in parallel with rayon and collected in index order, so the result does not depend
//! on the thread count. Finally the refined skill and the demonstration are compared on
//! `final_seeds` fresh noise draws and the better one (demonstration on ties) is returned.
//!
//! The demonstration is run on the final draws first: if it succeeds on every one, no refined
//! skill can score higher there, so [`learn`] returns it without running CEM, the same skill
//! CEM would have ended with, at `final_seeds` rollouts instead of all of CEM's (with the
//! defaults 16 instead of 248; most demonstrations, counts in the adl-sim README).
//! [`learn_traced`] always runs CEM, to show it.

use adl_domain::derive_seed;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::control::{conj, from_rotvec, rotate};
use crate::rollout::{Rollout, SimConfig, rollout};
use crate::scene::{BLOCK_HALF, BLOCK_LENGTH, Scene};
use crate::skill::{SOFT, STIFF, Skill, WRIST_SOFT, Waypoint};

/// Settings of skill learning. Defaults in parentheses.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LearnConfig {
    /// Walls whose face is within this distance of the slot centre are used by the
    /// demonstrator, metres (default 0.05).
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
    /// Initial CEM standard deviation of each rotation-vector component, radians (default 0.02).
    pub sigma_rotation: f64,
}

impl Default for LearnConfig {
    fn default() -> Self {
        LearnConfig {
            reach: 0.05,
            overshoot: 0.012,
            iterations: 3,
            population: 12,
            elites: 4,
            eval_seeds: 6,
            final_seeds: 16,
            sigma_translation: 0.0015,
            sigma_log_stiffness: 0.25,
            sigma_rotation: 0.02,
        }
    }
}

/// The demonstrator's strategy for the slot centred at `slot` (metres, `(x, z)`): where a wall
/// face lies within `reach` along an axis, first push into the nearest such wall (compliantly,
/// overshooting by `overshoot`) to remove the estimate error along that axis, then insert with
/// the tilted, corner-first strategy (module docs), starting from the slot position implied by
/// the known wall-to-slot offsets.
pub fn demonstration(scene: &Scene, slot: [f64; 2], cfg: &LearnConfig, id: &str) -> Skill {
    let [x, z] = slot;
    let d = scene.wall_distances(x, z, 1.0);
    // Nearest wall per axis within reach: (sign, distance of the block centre at contact).
    let pick = |p: f64, m: f64| -> Option<(f64, f64)> {
        let (s, dist) = if p <= m { (1.0, p) } else { (-1.0, m) };
        (dist <= cfg.reach).then_some((s, dist - BLOCK_HALF))
    };
    let walls = [(0usize, pick(d[0], d[1])), (2usize, pick(d[2], d[3]))];
    let tilt = tilt_demonstration(&d, id);
    if walls.iter().all(|(_, w)| w.is_none()) {
        return tilt;
    }
    let mut push = [0.0; 3];
    let mut push_k = [STIFF; 3];
    let mut back = [0.0; 3];
    for (axis, w) in walls {
        if let Some((s, a)) = w {
            push[axis] = s * (a + cfg.overshoot);
            push_k[axis] = PUSH;
            back[axis] = -s * a;
        }
    }
    // Four waypoints: the push, then the tilt strategy with the back-off folded into putting the
    // block down and the final press folded into righting it.
    let [put_down, slide, right, press] = <[Waypoint; 4]>::try_from(tilt.waypoints)
        .unwrap_or_else(|_| unreachable!("the tilt strategy has four waypoints"));
    let mut put_down = put_down;
    put_down.translation[0] += back[0];
    put_down.translation[2] += back[2];
    let mut right = right;
    right.translation[1] += press.translation[1];
    Skill {
        id: id.to_string(),
        waypoints: vec![Waypoint::new(push, push_k), put_down, slide, right],
    }
}

/// Stiffness of a localising push into a wall, N/m.
const PUSH: f64 = 40.0;

/// Tilt of the block in the tilted-insertion strategy, radians (about 11 degrees).
pub const TILT: f64 = 0.2;

/// The tilted, corner-first insertion from above the (estimated) slot (`d`: wall distances
/// `+x, -x, +z, -z`), four waypoints: tilt the block so that its corner leading along a diagonal `u`
/// is lowest (which swings the block bottom back along `-u`) and put it down, slide it along
/// `u` pressing down until the corner drops into the opening and the push seats it in the
/// opening's far corner, right the block about that corner, press it in. The diagonal is the
/// one with the most room behind the slot.
fn tilt_demonstration(d: &[f64], id: &str) -> Skill {
    let diagonals = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];
    // Room behind the slot along -u: the wall distance on the -x side (index 1) for u_x > 0, ...
    let room = |(sx, sz): (f64, f64)| {
        let bx = if sx > 0.0 { d[1] } else { d[0] };
        let bz = if sz > 0.0 { d[3] } else { d[2] };
        bx.min(bz)
    };
    let (sx, sz) = diagonals
        .into_iter()
        .fold(None, |best: Option<(f64, f64)>, u| match best {
            Some(b) if room(b) >= room(u) => Some(b),
            _ => Some(u),
        })
        .unwrap_or((1.0, 1.0));
    let u = [sx / 2f64.sqrt(), sz / 2f64.sqrt()];
    let tilt = [TILT * u[1], 0.0, -TILT * u[0]];
    let q_tilt = from_rotvec(tilt);
    // World-frame translations expressed in the tilted end-effector frame.
    let in_tilted = |w: [f64; 3]| rotate(conj(q_tilt), w);
    let swing = BLOCK_LENGTH * TILT.sin();
    let slide = 0.02;
    let mut put_down = Waypoint::new([0.0, -0.012, 0.0], [STIFF, SOFT, STIFF]);
    put_down.rotation = tilt;
    let mut push = Waypoint::new(
        in_tilted([slide * u[0], -0.006, slide * u[1]]),
        [150.0, SOFT, 150.0],
    );
    push.duration = 0.6;
    let mut right = Waypoint::new(
        in_tilted([-swing * u[0], -0.004, -swing * u[1]]),
        [150.0, SOFT, 150.0],
    );
    right.rotation = tilt.map(|c| -c);
    let press = Waypoint::new([0.0, -0.015, 0.0], [SOFT, SOFT, SOFT]).wrist(WRIST_SOFT);
    Skill {
        id: id.to_string(),
        waypoints: vec![put_down, push, right, press],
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

/// CEM parameters per waypoint: translation (3), rotation vector (3), log-stiffness (3).
const PARAMS_PER_WAYPOINT: usize = 9;

/// The kind of CEM parameter `d` (translation, rotation or log-stiffness).
#[derive(Clone, Copy, PartialEq)]
enum Param {
    Translation,
    Rotation,
    LogStiffness,
}

fn param_kind(d: usize) -> Param {
    match d % PARAMS_PER_WAYPOINT {
        0..3 => Param::Translation,
        3..6 => Param::Rotation,
        _ => Param::LogStiffness,
    }
}

fn to_params(s: &Skill) -> Vec<f64> {
    s.waypoints
        .iter()
        .flat_map(|w| {
            w.translation
                .into_iter()
                .chain(w.rotation)
                .chain(w.stiffness.iter().map(|k| k.max(1.0).ln()))
        })
        .collect()
}

fn from_params(template: &Skill, p: &[f64]) -> Skill {
    let mut s = template.clone();
    for (i, w) in s.waypoints.iter_mut().enumerate() {
        let b = &p[i * PARAMS_PER_WAYPOINT..(i + 1) * PARAMS_PER_WAYPOINT];
        w.translation = [b[0], b[1], b[2]];
        w.rotation = [b[3], b[4], b[5]];
        w.stiffness = [
            b[6].exp().clamp(5.0, 3000.0),
            b[7].exp().clamp(5.0, 3000.0),
            b[8].exp().clamp(5.0, 3000.0),
        ];
    }
    s
}

fn mean_score(
    scene: &Scene,
    slot: [f64; 2],
    skill: &Skill,
    seeds: &[u64],
    sigma: f64,
    sim: &SimConfig,
) -> (f64, f64) {
    // The rollouts in parallel, summed in draw order: the same sums whatever the thread count.
    let runs: Vec<(f64, bool)> = seeds
        .par_iter()
        .map(|&s| {
            let r = rollout(scene, slot, skill, execution_noise(s, sigma), sim, false);
            (score(&r, sim), r.success)
        })
        .collect();
    let mut total = 0.0;
    let mut succ = 0.0;
    for (score, success) in runs {
        total += score;
        succ += f64::from(u8::from(success));
    }
    let n = seeds.len().max(1) as f64;
    (total / n, succ / n)
}

/// Learn a skill for the slot centred at `slot` in `scene`: demonstration + CEM, deterministic
/// from `seed` whatever the rayon thread count. `sigma` is the slot-estimate noise (m per axis).
pub fn learn(
    scene: &Scene,
    slot: [f64; 2],
    id: &str,
    seed: u64,
    sigma: f64,
    sim: &SimConfig,
    cfg: &LearnConfig,
) -> Skill {
    learn_inner(scene, slot, id, seed, sigma, sim, cfg, None)
}

/// One CEM iteration as [`learn_traced`] saw it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CemIteration {
    /// The distribution's mean the candidates were sampled around (candidate 0), as a skill.
    pub mean: Skill,
    /// The mean score of every candidate on the iteration's noise draws, by candidate index
    /// ([`score`]: 1 = success; failures in `[-0.1, 0.3]`).
    pub scores: Vec<f64>,
    /// The elites' scores, best first.
    pub elite_scores: Vec<f64>,
}

/// What [`learn`] did: the demonstration, each CEM iteration, the final comparison.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LearnTrace {
    /// The scripted demonstration CEM starts from.
    pub demonstration: Skill,
    /// The iterations, in order.
    pub iterations: Vec<CemIteration>,
    /// The best candidate found, refined (equal to the demonstration without iterations).
    pub refined: Skill,
    /// Mean score and success rate of the demonstration and of the refined skill on the final
    /// comparison's fresh noise draws (`None` without iterations).
    pub final_comparison: Option<[(f64, f64); 2]>,
    /// The skill `learn` returns: the refined one if it scored higher, else the demonstration.
    pub skill: Skill,
}

/// [`learn`], and what it did on the way; the skill is the one `learn` returns for the same
/// arguments.
pub fn learn_traced(
    scene: &Scene,
    slot: [f64; 2],
    id: &str,
    seed: u64,
    sigma: f64,
    sim: &SimConfig,
    cfg: &LearnConfig,
) -> LearnTrace {
    let mut trace = LearnTrace {
        demonstration: demonstration(scene, slot, cfg, id),
        iterations: Vec::new(),
        refined: Skill {
            id: id.to_string(),
            waypoints: Vec::new(),
        },
        final_comparison: None,
        skill: Skill {
            id: id.to_string(),
            waypoints: Vec::new(),
        },
    };
    trace.skill = learn_inner(scene, slot, id, seed, sigma, sim, cfg, Some(&mut trace));
    if trace.iterations.is_empty() {
        trace.refined = trace.demonstration.clone();
    }
    trace
}

#[allow(clippy::too_many_arguments)]
fn learn_inner(
    scene: &Scene,
    slot: [f64; 2],
    id: &str,
    seed: u64,
    sigma: f64,
    sim: &SimConfig,
    cfg: &LearnConfig,
    mut trace: Option<&mut LearnTrace>,
) -> Skill {
    let demo = demonstration(scene, slot, cfg, id);
    if cfg.iterations == 0 {
        return demo;
    }
    let final_seeds: Vec<u64> = (0..cfg.final_seeds.max(1))
        .map(|k| derive_seed(seed, &[3, k as u64]))
        .collect();
    let demo_final = mean_score(scene, slot, &demo, &final_seeds, sigma, sim);
    // The refined skill replaces the demonstration only if it scores strictly higher on these
    // draws. A demonstration that succeeds on all of them has the highest mean score there is
    // (1), so CEM cannot change the result and `learn` skips it; tracing runs it, to show it.
    if demo_final.1 == 1.0 && trace.is_none() {
        return demo;
    }
    let mut mean = to_params(&demo);
    let mut std: Vec<f64> = (0..mean.len())
        .map(|d| match param_kind(d) {
            Param::Translation => cfg.sigma_translation,
            Param::Rotation => cfg.sigma_rotation,
            Param::LogStiffness => cfg.sigma_log_stiffness,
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
            .map(|p| mean_score(scene, slot, &from_params(&demo, p), &seeds, sigma, sim).0)
            .collect();
        let mut order: Vec<usize> = (0..pop).collect();
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
        if best.as_ref().is_none_or(|(s, _)| scores[order[0]] > *s) {
            best = Some((scores[order[0]], cands[order[0]].clone()));
        }
        if let Some(t) = trace.as_deref_mut() {
            t.iterations.push(CemIteration {
                mean: from_params(&demo, &mean),
                scores: scores.clone(),
                elite_scores: order[..elites].iter().map(|&i| scores[i]).collect(),
            });
        }
        let el: Vec<&Vec<f64>> = order[..elites].iter().map(|&i| &cands[i]).collect();
        for d in 0..mean.len() {
            let m = el.iter().map(|p| p[d]).sum::<f64>() / elites as f64;
            let v = el.iter().map(|p| (p[d] - m).powi(2)).sum::<f64>() / elites as f64;
            let floor = match param_kind(d) {
                Param::Translation => 0.2e-3,
                Param::Rotation => 0.002,
                Param::LogStiffness => 0.05,
            };
            mean[d] = m;
            std[d] = v.sqrt().max(floor);
        }
    }
    let refined = from_params(&demo, &best.map(|b| b.1).unwrap_or(mean));
    let refined_final = mean_score(scene, slot, &refined, &final_seeds, sigma, sim);
    if let Some(t) = trace {
        t.refined = refined.clone();
        t.final_comparison = Some([demo_final, refined_final]);
    }
    if refined_final.0 > demo_final.0 {
        refined
    } else {
        demo
    }
}

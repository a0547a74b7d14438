//! The simulator report (`sim-report`): sample tasks from D, learn a skill for each, run every
//! skill on every task and summarise the transfer structure; and the rollout benchmark
//! (`bench-sim`). No file IO: the command writes the report and draws its pictures.
//!
//! Seeds (all from the base seed via [`adl_domain::derive_seed`]): task `k` is
//! `sample_task(derive_seed(seed, [0, k]))`; its skill is learned with `derive_seed(seed, [1, k])`;
//! trial `t` of skill `i` on task `j` uses `derive_seed(seed, [2, i, j, t])`; the naive skill's
//! trial `t` on task `j` uses `derive_seed(seed, [3, j, t])`. Results do not depend on the thread
//! count; only the timings do.

use std::time::Instant;

use adl_domain::{Domain, Progress, derive_seed};
use adl_stats::median;
use rayon::prelude::*;
use serde::Serialize;

use crate::scene::{BLOCK_HALF, BLOCK_LENGTH, SLOT_HALF};
use crate::{BlockInsertion, Rollout, Skill, Task, naive_skill};

/// One task of the report.
#[derive(Clone, Debug, Serialize)]
pub struct TaskRow {
    /// Task id, e.g. `env2@0.0734,-0.0412`.
    pub id: String,
    /// Family (local wall geometry).
    pub family: String,
    /// Feature vector (wall distances, m).
    pub features: Vec<f64>,
    /// A wall within the demonstrator's reach.
    pub wall_within_reach: bool,
    /// Success of the task's own learned skill.
    pub own_success: f64,
    /// Success of the naive skill.
    pub naive_success: f64,
    /// Wall time of the learn call, ms.
    pub learn_ms: f64,
}

/// The simulator settings a report was made with (the rest are in [`adl_sim::SimConfig`]).
#[derive(Clone, Debug, Serialize)]
pub struct SimSettings {
    /// Whether the end-effector's rotations were locked (3-D skills) or free (6-D).
    pub lock_rotations: bool,
    /// Stiff translational stiffness of the demonstrations, N/m.
    pub stiffness_stiff: f64,
    /// Compliant translational stiffness of the demonstrations, N/m.
    pub stiffness_soft: f64,
    /// Rotational stiffness of a stiff wrist (localising, moving), N m/rad.
    pub rot_stiffness_stiff: f64,
    /// Rotational stiffness of a compliant wrist (inserting), N m/rad.
    pub rot_stiffness_soft: f64,
    /// Hand inertia added to the block's, kg m^2.
    pub hand_inertia: f64,
    /// Control and physics step, s.
    pub dt: f64,
    /// Slot-estimate noise per horizontal axis, m.
    pub noise_sigma: f64,
}

impl SimSettings {
    /// The settings of a domain.
    pub fn of(domain: &BlockInsertion) -> SimSettings {
        SimSettings {
            lock_rotations: domain.sim.lock_rotations,
            stiffness_stiff: crate::skill::STIFF,
            stiffness_soft: crate::skill::SOFT,
            rot_stiffness_stiff: crate::skill::WRIST_STIFF,
            rot_stiffness_soft: crate::skill::WRIST_SOFT,
            hand_inertia: domain.sim.hand_inertia,
            dt: domain.sim.dt,
            noise_sigma: domain.task.noise_sigma,
        }
    }
}

/// Mean cross-task success in one bin of the L-infinity distance between the feature vectors of
/// the skill's training task and the test task.
#[derive(Clone, Debug, Serialize)]
pub struct DistanceBin {
    /// Lower edge of the bin, m (inclusive).
    pub from_m: f64,
    /// Upper edge of the bin, m (exclusive); `None` for the last, open-ended bin.
    pub to_m: Option<f64>,
    /// Cross-task (skill, task) pairs in the bin.
    pub pairs: usize,
    /// Their mean success rate.
    pub mean_success: f64,
}

/// Upper edges of the L-infinity distance bins, m (the last bin is `[0.064, inf)`).
pub const DISTANCE_BIN_EDGES: [f64; 6] = [0.002, 0.004, 0.008, 0.016, 0.032, 0.064];

/// Mean success of cross-task pairs binned by the L-infinity distance of their feature vectors,
/// over the skills whose training task passes `skill_filter`.
pub fn success_by_distance(
    rows: &[TaskRow],
    success: &[Vec<f64>],
    skill_filter: impl Fn(&TaskRow) -> bool,
) -> Vec<DistanceBin> {
    let mut sums = vec![(0usize, 0.0); DISTANCE_BIN_EDGES.len() + 1];
    for (i, a) in rows.iter().enumerate() {
        if !skill_filter(a) {
            continue;
        }
        for (j, b) in rows.iter().enumerate() {
            if a.id == b.id {
                continue;
            }
            let d = a
                .features
                .iter()
                .zip(&b.features)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let k = DISTANCE_BIN_EDGES.partition_point(|e| *e <= d);
            sums[k].0 += 1;
            sums[k].1 += success[i][j];
        }
    }
    sums.iter()
        .enumerate()
        .map(|(k, &(n, s))| DistanceBin {
            from_m: if k == 0 {
                0.0
            } else {
                DISTANCE_BIN_EDGES[k - 1]
            },
            to_m: DISTANCE_BIN_EDGES.get(k).copied(),
            pairs: n,
            mean_success: if n == 0 { 0.0 } else { s / n as f64 },
        })
        .collect()
}

/// The summary printed by `adl sim-report --json` (the matrix goes to `report.json` only).
#[derive(Clone, Debug, Serialize)]
pub struct SimSummary {
    /// The simulator settings used.
    pub settings: SimSettings,
    /// Tasks sampled.
    pub tasks: usize,
    /// Distinct task ids among them.
    pub distinct_tasks: usize,
    /// Trials per (skill, task) pair.
    pub trials: usize,
    /// Base seed.
    pub seed: u64,
    /// Straight-down insertion at the estimate: mean success over tasks.
    pub naive_success: f64,
    /// Mean success of each learned skill on its own task.
    pub own_task_success: f64,
    /// The same, over tasks with a wall within reach.
    pub own_task_success_wall: f64,
    /// The same, over tasks without a wall within reach.
    pub own_task_success_open: f64,
    /// Number of sampled tasks with a wall within reach.
    pub wall_tasks: usize,
    /// Number of sampled tasks without.
    pub open_tasks: usize,
    /// Fraction of ordered pairs of tasks with distinct ids whose success is >= 0.8.
    pub transfer_high_fraction: f64,
    /// Fraction of those pairs whose success is <= 0.1.
    pub transfer_zero_fraction: f64,
    /// Fraction of those pairs whose success lies strictly between 0.2 and 0.8.
    pub transfer_graded_fraction: f64,
    /// Mean success of those pairs by L-infinity feature distance.
    pub success_by_distance: Vec<DistanceBin>,
    /// The same over the skills that localise against a wall (training task with a wall within
    /// reach).
    pub success_by_distance_localising: Vec<DistanceBin>,
    /// Median wall time of one rollout during cross-evaluation, ms.
    pub rollout_ms_median: f64,
    /// Physics steps per second of rollout time (per core).
    pub steps_per_second: f64,
    /// Median wall time of one learn call, ms.
    pub learn_ms_median: f64,
    /// Total wall time of the report, s.
    pub wall_seconds: f64,
}

/// The full report (`report.json`).
#[derive(Clone, Debug, Serialize)]
pub struct SimReport {
    /// The summary.
    pub summary: SimSummary,
    /// Tasks in sample order.
    pub tasks: Vec<TaskRow>,
    /// `success[i][j]`: success rate of the skill learned on task `i` executed on task `j`.
    pub success: Vec<Vec<f64>>,
    /// The learned skills, in task order.
    pub skills: Vec<Skill>,
    /// Which rollout `rollout.png` shows: `(skill index, task index, trial)`.
    pub shown_rollout: (usize, usize, usize),
}

fn timed_rollout(
    domain: &BlockInsertion,
    skill: &Skill,
    task: &Task,
    seed: u64,
) -> (bool, f64, u32) {
    let t = Instant::now();
    let r = domain.rollout(skill, task, seed, false);
    (r.success, t.elapsed().as_secs_f64() * 1000.0, r.steps)
}

/// Compute the report of `n_tasks` sampled tasks with `trials` rollouts per (skill, task)
/// pair; `on_progress` hears of each learned skill (phase `learn skills`) and each evaluated
/// pair (`cross-evaluate`).
pub fn compute(
    domain: &BlockInsertion,
    n_tasks: usize,
    trials: usize,
    seed: u64,
    on_progress: &Progress,
) -> SimReport {
    let start = Instant::now();
    let tasks: Vec<Task> = (0..n_tasks)
        .map(|k| domain.sample_task(derive_seed(seed, &[0, k as u64])))
        .collect();
    let done = std::sync::atomic::AtomicU64::new(0);
    let tick = |phase: &str, total: usize| {
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        on_progress(phase, d, total as u64);
    };
    let learned: Vec<(Skill, f64)> = tasks
        .par_iter()
        .enumerate()
        .map(|(k, t)| {
            let t0 = Instant::now();
            let s = domain.learn_skill(t, derive_seed(seed, &[1, k as u64]));
            let ms = t0.elapsed().as_secs_f64() * 1000.0;
            tick("learn skills", n_tasks);
            (s, ms)
        })
        .collect();
    done.store(0, std::sync::atomic::Ordering::Relaxed);
    let naive = naive_skill();
    let naive_rates: Vec<f64> = tasks
        .par_iter()
        .enumerate()
        .map(|(j, t)| {
            let ok = (0..trials)
                .filter(|&k| domain.execute(&naive, t, derive_seed(seed, &[3, j as u64, k as u64])))
                .count();
            ok as f64 / trials.max(1) as f64
        })
        .collect();
    let pairs: Vec<(usize, usize)> = (0..n_tasks)
        .flat_map(|i| (0..n_tasks).map(move |j| (i, j)))
        .collect();
    let results: Vec<(f64, Vec<f64>, u64)> = pairs
        .par_iter()
        .map(|&(i, j)| {
            let mut ok = 0;
            let mut ms = Vec::with_capacity(trials);
            let mut steps = 0u64;
            for k in 0..trials {
                let (s, t, n) = timed_rollout(
                    domain,
                    &learned[i].0,
                    &tasks[j],
                    derive_seed(seed, &[2, i as u64, j as u64, k as u64]),
                );
                ok += usize::from(s);
                ms.push(t);
                steps += u64::from(n);
            }
            tick("cross-evaluate", pairs.len());
            (ok as f64 / trials.max(1) as f64, ms, steps)
        })
        .collect();
    let mut success = vec![vec![0.0; n_tasks]; n_tasks];
    let mut all_ms = Vec::new();
    let mut total_steps = 0u64;
    for (&(i, j), (s, ms, steps)) in pairs.iter().zip(&results) {
        success[i][j] = *s;
        all_ms.extend_from_slice(ms);
        total_steps += steps;
    }
    let rows: Vec<TaskRow> = tasks
        .iter()
        .enumerate()
        .map(|(k, t)| TaskRow {
            id: t.id.clone(),
            family: domain.task_family(t),
            features: domain.features(t),
            wall_within_reach: domain.has_wall_within_reach(t),
            own_success: success[k][k],
            naive_success: naive_rates[k],
            learn_ms: learned[k].1,
        })
        .collect();
    let mean = |v: &[f64]| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let own: Vec<f64> = rows.iter().map(|r| r.own_success).collect();
    let own_wall: Vec<f64> = rows
        .iter()
        .filter(|r| r.wall_within_reach)
        .map(|r| r.own_success)
        .collect();
    let own_open: Vec<f64> = rows
        .iter()
        .filter(|r| !r.wall_within_reach)
        .map(|r| r.own_success)
        .collect();
    let (mut high, mut zero, mut graded, mut n) = (0usize, 0usize, 0usize, 0usize);
    for i in 0..n_tasks {
        for j in 0..n_tasks {
            if tasks[i].id != tasks[j].id {
                let s = success[i][j];
                n += 1;
                high += usize::from(s >= 0.8);
                zero += usize::from(s <= 0.1);
                graded += usize::from(s > 0.2 && s < 0.8);
            }
        }
    }
    let fraction = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
    let mut ids: Vec<&str> = tasks.iter().map(|t| t.id.as_str()).collect();
    ids.sort_unstable();
    ids.dedup();
    let total_ms: f64 = all_ms.iter().sum();
    let shown = (0..n_tasks)
        .find(|&k| rows[k].wall_within_reach)
        .unwrap_or(0);
    let summary = SimSummary {
        settings: SimSettings::of(domain),
        tasks: n_tasks,
        distinct_tasks: ids.len(),
        trials,
        seed,
        naive_success: mean(&naive_rates),
        own_task_success: mean(&own),
        own_task_success_wall: mean(&own_wall),
        own_task_success_open: mean(&own_open),
        wall_tasks: own_wall.len(),
        open_tasks: own_open.len(),
        transfer_high_fraction: fraction(high),
        transfer_zero_fraction: fraction(zero),
        transfer_graded_fraction: fraction(graded),
        success_by_distance: success_by_distance(&rows, &success, |_| true),
        success_by_distance_localising: success_by_distance(&rows, &success, |r| {
            r.wall_within_reach
        }),
        rollout_ms_median: median(&all_ms),
        steps_per_second: if total_ms > 0.0 {
            total_steps as f64 / (total_ms / 1000.0)
        } else {
            0.0
        },
        learn_ms_median: median(&learned.iter().map(|l| l.1).collect::<Vec<_>>()),
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    SimReport {
        summary,
        tasks: rows,
        success,
        skills: learned.into_iter().map(|l| l.0).collect(),
        shown_rollout: (shown, shown, 0),
    }
}

/// The success matrix with rows (skills) and columns (tasks) both ordered by task family, then
/// by feature vector, so that families show as blocks and similar tasks sit side by side in the
/// heatmap. `report.json` keeps sampling order.
pub fn success_by_family(report: &SimReport) -> Vec<Vec<f64>> {
    let order = family_order(report);
    order
        .iter()
        .map(|&r| order.iter().map(|&c| report.success[r][c]).collect())
        .collect()
}

/// The report's task indices ordered by family, then by feature vector (the order of
/// [`success_by_family`]).
pub fn family_order(report: &SimReport) -> Vec<usize> {
    let mut order: Vec<usize> = (0..report.tasks.len()).collect();
    order.sort_by(|&a, &b| {
        let (ta, tb) = (&report.tasks[a], &report.tasks[b]);
        ta.family
            .cmp(&tb.family)
            .then_with(|| {
                ta.features
                    .iter()
                    .zip(&tb.features)
                    .map(|(x, y)| x.total_cmp(y))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .then(a.cmp(&b))
    });
    order
}

/// The rollout the report shows ([`SimReport::shown_rollout`]), recorded (with its trajectory):
/// the task and the rollout; `None` when the report holds no such skill or task, or when a
/// task id of the report is not one of `domain`'s.
pub fn shown_rollout(domain: &BlockInsertion, report: &SimReport) -> Option<(Task, Rollout)> {
    let (i, j, k) = report.shown_rollout;
    let skill = report.skills.get(i)?;
    let task = domain.task_from_id(&report.tasks.get(j)?.id)?;
    let r = domain.rollout(
        skill,
        &task,
        derive_seed(report.summary.seed, &[2, i as u64, j as u64, k as u64]),
        true,
    );
    Some((task, r))
}

/// Timings of `adl bench-sim`.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Rollouts timed.
    pub rollouts: usize,
    /// Successful rollouts among them (the same for the same seed on every machine: a check
    /// that a speed change left the physics alone).
    pub successes: usize,
    /// Physics steps run by the timed rollouts (deterministic like `successes`).
    pub steps: u64,
    /// Median wall time of one rollout, ms.
    pub rollout_ms_median: f64,
    /// Physics steps per second over all timed rollouts.
    pub steps_per_second: f64,
    /// Learn calls timed.
    pub learn_calls: usize,
    /// Median wall time of one learn call, ms.
    pub learn_ms_median: f64,
    /// Rayon threads used (always 1).
    pub threads: usize,
    /// What the timed rollouts ran, for a peer simulator (not part of the JSON summary).
    #[serde(skip)]
    pub workload: BenchWorkload,
}

/// The rollouts `bench` timed, described so that another simulator can run the same ones
/// (`xtask/peer/mujoco_peer.py`): the settings, the block, each task's static boxes, the skills
/// and, per rollout, which skill on which task with which slot-estimate error, and how it
/// ended here. SI units, world frame `y` up, board top at `y = 0`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct BenchWorkload {
    /// Always `adl-bench-sim-workload/1`.
    pub format: String,
    /// Simulator and controller settings of the rollouts.
    pub sim: crate::SimConfig,
    /// Half extents of the end-effector + block body, metres (`x, y, z`; long along `y`).
    pub block_half: [f64; 3],
    /// Principal rotational inertia of that body about its centre, kg m^2 (`x, y, z`).
    pub block_inertia: [f64; 3],
    /// Half size of the square slot opening, metres.
    pub slot_half: f64,
    /// The tasks.
    pub tasks: Vec<WorkloadTask>,
    /// The skills (learned ones, then the naive skill).
    pub skills: Vec<Skill>,
    /// The timed rollouts, in order.
    pub rollouts: Vec<WorkloadRollout>,
}

/// One task of a [`BenchWorkload`].
#[derive(Clone, Debug, Serialize)]
pub struct WorkloadTask {
    /// Task id.
    pub id: String,
    /// True slot centre `(x, z)`, metres.
    pub slot: [f64; 2],
    /// Half the board's side, metres (a block centre beyond it has left the board).
    pub board_half: f64,
    /// The static cuboids of the world ([`crate::static_boxes`]).
    pub boxes: Vec<crate::StaticBox>,
}

/// One timed rollout of a [`BenchWorkload`].
#[derive(Clone, Debug, Serialize)]
pub struct WorkloadRollout {
    /// Index into `tasks`.
    pub task: usize,
    /// Index into `skills`.
    pub skill: usize,
    /// Slot-estimate error `(x, z)`, metres: the block starts above `slot + estimate_error`.
    pub estimate_error: [f64; 2],
    /// Physics steps it ran here.
    pub steps: u32,
    /// How it ended here.
    pub outcome: crate::Outcome,
}

/// Time `learns` learn calls on sampled tasks and `rollouts` rollouts (the learned skills on their
/// tasks and the naive skill, alternately) on a one-thread rayon pool.
pub fn bench(
    domain: &BlockInsertion,
    rollouts: usize,
    learns: usize,
    seed: u64,
) -> Result<BenchResult, rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    Ok(pool.install(|| {
        let tasks: Vec<Task> = (0..learns.max(1))
            .map(|k| domain.sample_task(derive_seed(seed, &[0, k as u64])))
            .collect();
        let mut learn_ms = Vec::new();
        let mut skills = Vec::new();
        for (k, t) in tasks.iter().enumerate() {
            let t0 = Instant::now();
            skills.push(domain.learn_skill(t, derive_seed(seed, &[1, k as u64])));
            learn_ms.push(t0.elapsed().as_secs_f64() * 1000.0);
        }
        let naive = naive_skill();
        let (mut ms, mut steps, mut total, mut successes) = (Vec::new(), 0u64, 0.0, 0);
        let mut runs = Vec::with_capacity(rollouts);
        for r in 0..rollouts {
            let k = r % tasks.len();
            let skill = if r % 2 == 0 { &skills[k] } else { &naive };
            let noise_seed = derive_seed(seed, &[4, r as u64]);
            let t0 = Instant::now();
            let out = domain.rollout(skill, &tasks[k], noise_seed, false);
            let e = t0.elapsed().as_secs_f64();
            ms.push(e * 1000.0);
            total += e;
            steps += u64::from(out.steps);
            successes += usize::from(out.success);
            runs.push(WorkloadRollout {
                task: k,
                skill: if r % 2 == 0 { k } else { skills.len() },
                estimate_error: domain.noise(noise_seed),
                steps: out.steps,
                outcome: out.outcome,
            });
        }
        let workload = BenchWorkload {
            format: "adl-bench-sim-workload/1".to_string(),
            sim: domain.sim.clone(),
            block_half: [BLOCK_HALF, BLOCK_LENGTH / 2.0, BLOCK_HALF],
            block_inertia: crate::block_inertia(&domain.sim),
            slot_half: SLOT_HALF,
            tasks: tasks
                .iter()
                .map(|t| {
                    let scene = domain.scene_of(t);
                    WorkloadTask {
                        id: t.id.clone(),
                        slot: t.slot,
                        board_half: scene.spec.board_size / 2.0,
                        boxes: crate::static_boxes(scene, t.slot),
                    }
                })
                .collect(),
            skills: skills.iter().cloned().chain([naive.clone()]).collect(),
            rollouts: runs,
        };
        BenchResult {
            rollouts,
            successes,
            steps,
            rollout_ms_median: median(&ms),
            steps_per_second: if total > 0.0 {
                steps as f64 / total
            } else {
                0.0
            },
            learn_calls: learn_ms.len(),
            learn_ms_median: median(&learn_ms),
            threads: 1,
            workload,
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_report_is_deterministic_and_shows_a_recorded_rollout() {
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/env2.toml"),
        )
        .unwrap();
        let scenes = vec![crate::Scene::from_toml_str("env2", &text).unwrap()];
        let learn = crate::LearnConfig {
            iterations: 1,
            population: 4,
            elites: 2,
            eval_seeds: 2,
            final_seeds: 4,
            ..Default::default()
        };
        let d = BlockInsertion::with_config(scenes, Default::default(), Default::default(), learn)
            .unwrap();
        let heard = std::sync::Mutex::new(Vec::new());
        let a = compute(&d, 3, 2, 11, &|phase, done, total| {
            heard.lock().unwrap().push((phase.to_string(), done, total))
        });
        let b = compute(&d, 3, 2, 11, &adl_domain::no_progress);
        assert_eq!(a.success, b.success);
        assert_eq!(a.skills, b.skills);
        assert_eq!(a.summary.naive_success, b.summary.naive_success);
        let heard = heard.into_inner().unwrap();
        assert_eq!(heard.len(), 3 + 9, "one report per skill and per pair");
        assert!(heard.contains(&("cross-evaluate".to_string(), 9, 9)));
        let (task, rollout) = shown_rollout(&d, &a).unwrap();
        assert_eq!(task.id, a.tasks[a.shown_rollout.1].id);
        assert!(rollout.trajectory.is_some_and(|t| !t.is_empty()));
    }

    #[test]
    fn bench_workload_describes_the_timed_rollouts() {
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/env1.toml"),
        )
        .unwrap();
        let scenes = vec![crate::Scene::from_toml_str("env1", &text).unwrap()];
        let learn = crate::LearnConfig {
            iterations: 1,
            population: 4,
            elites: 2,
            eval_seeds: 2,
            final_seeds: 2,
            ..Default::default()
        };
        let d = BlockInsertion::with_config(scenes, Default::default(), Default::default(), learn)
            .unwrap();
        let b = bench(&d, 6, 2, 5).unwrap();
        let w = &b.workload;
        assert_eq!(w.rollouts.len(), 6);
        assert_eq!(
            (w.tasks.len(), w.skills.len()),
            (2, 3),
            "two learned skills and naive"
        );
        assert_eq!(w.skills[2], naive_skill());
        // The same rollouts, replayed from the workload alone, end the same way.
        let mut steps = 0u64;
        for r in &w.rollouts {
            let t = &w.tasks[r.task];
            let task = d.task_from_id(&t.id).unwrap();
            assert_eq!(t.boxes, crate::static_boxes(d.scene_of(&task), t.slot));
            let again = crate::rollout(
                d.scene_of(&task),
                t.slot,
                &w.skills[r.skill],
                r.estimate_error,
                &w.sim,
                false,
            );
            assert_eq!((again.steps, again.outcome), (r.steps, r.outcome));
            steps += u64::from(r.steps);
        }
        assert_eq!(steps, b.steps);
        let inserted = w
            .rollouts
            .iter()
            .filter(|r| r.outcome == crate::Outcome::Inserted);
        assert_eq!(inserted.count(), b.successes);
    }
}

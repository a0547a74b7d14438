//! Integration tests of the simulator: determinism, learning beats the naive skill, transfer
//! follows the wall geometry and falls with the feature distance, the committed scenes parse,
//! task ids and serde round trips.

use adl_domain::{Domain, derive_seed};
use adl_sim::*;

/// Two walls: one with its +x face... layout: wall A spans x in [-0.052, -0.048], z in
/// [-0.1, -0.05]; wall B spans x in [-0.05, 0], z in [-0.052, -0.048]. The slot at
/// (-0.025, -0.075) has a -x/+z corner (both faces 23 mm away), the slot at (-0.075, -0.075) a
/// +x wall only (23 mm), the slot at (0.025, 0.025) is open.
const SCENE: &str = "
[[walls]]
center = [-0.05, -0.075]
size = [0.004, 0.05]
[[walls]]
center = [-0.025, -0.05]
size = [0.05, 0.004]
";

fn domain() -> BlockInsertion {
    let scene = Scene::from_toml_str("t", SCENE).unwrap();
    let learn = LearnConfig {
        iterations: 1,
        population: 6,
        elites: 2,
        eval_seeds: 4,
        final_seeds: 8,
        ..LearnConfig::default()
    };
    BlockInsertion::with_config(
        vec![scene],
        SimConfig::default(),
        TaskConfig::default(),
        learn,
    )
    .unwrap()
}

/// Slot positions of the scene above, metres.
const CORNER: [f64; 2] = [-0.025, -0.075];
const WALL: [f64; 2] = [-0.075, -0.075];
const OPEN: [f64; 2] = [0.025, 0.025];

fn at(d: &BlockInsertion, p: [f64; 2]) -> Task {
    d.task_at(&d.scenes()[0], p[0], p[1]).expect("slot fits")
}

fn rate(d: &BlockInsertion, skill: &Skill, task: &Task, n: u64) -> f64 {
    (0..n)
        .filter(|&k| d.execute(skill, task, derive_seed(99, &[k])))
        .count() as f64
        / n as f64
}

#[test]
fn rollout_is_bit_identical_for_the_same_seed() {
    let d = domain();
    let task = at(&d, CORNER);
    let skill = demonstration(&d.scenes()[0], CORNER, &d.learn, "demo");
    let a = d.rollout(&skill, &task, 42, true);
    let b = d.rollout(&skill, &task, 42, true);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    let bits = |r: &Rollout| {
        r.trajectory
            .as_ref()
            .unwrap()
            .iter()
            .flat_map(|p| p.map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.depth.to_bits(), b.depth.to_bits());
    let c = d.rollout(&skill, &task, 43, true);
    assert_ne!(a.estimate, c.estimate);
}

#[test]
fn learned_skill_beats_the_naive_one_and_is_thread_count_independent() {
    let d = domain();
    let task = at(&d, [-0.0312, -0.0647]);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let learned = one.install(|| d.learn_skill(&task, 5));
    assert_eq!(learned, two.install(|| d.learn_skill(&task, 5)));
    assert_eq!(learned.id, "skill-t@-0.0312,-0.0647");
    let own = rate(&d, &learned, &task, 20);
    let naive = rate(&d, &naive_skill(), &task, 20);
    assert!(
        own >= 0.8 && naive <= 0.3 && own > naive,
        "learned {own}, naive {naive}"
    );
}

#[test]
fn transfer_follows_the_wall_geometry() {
    let d = domain();
    let s = &d.scenes()[0];
    let corner = demonstration(s, CORNER, &d.learn, "corner");
    let wall = demonstration(s, WALL, &d.learn, "wall");
    let (t_corner, t_wall, t_open) = (at(&d, CORNER), at(&d, WALL), at(&d, OPEN));
    assert_eq!(d.task_family(&t_corner), "mx-pz");
    assert_eq!(d.task_family(&t_wall), "px");
    assert_eq!(d.task_family(&t_open), "open");
    assert!(rate(&d, &wall, &t_wall, 10) >= 0.9);
    // The corner skill needs both walls: the push overshoots where they are missing.
    assert!(rate(&d, &corner, &t_wall, 10) <= 0.1);
    assert!(rate(&d, &corner, &t_open, 10) <= 0.1);
}

#[test]
fn transfer_falls_with_the_difference_in_wall_distance() {
    let d = domain();
    let s = &d.scenes()[0];
    // Localises against the +x wall 23 mm away; tasks further left see that wall further away.
    let wall = demonstration(s, WALL, &d.learn, "wall");
    let shifted = |dx: f64| at(&d, [WALL[0] + dx, WALL[1]]);
    assert!((d.features(&shifted(-0.002))[0] - 0.025).abs() < 1e-6);
    assert!(rate(&d, &wall, &shifted(-0.002), 20) >= 0.8);
    assert!(rate(&d, &wall, &shifted(0.002), 20) >= 0.8);
    // The back-off then lands 12 mm short of the slot, beyond what the tilted search absorbs.
    assert!(rate(&d, &wall, &shifted(0.012), 20) <= 0.2);
    // The tilted corner-first insertion needs no wall.
    let open = demonstration(s, OPEN, &d.learn, "open");
    assert!(rate(&d, &open, &at(&d, OPEN), 20) >= 0.9);
    assert!(rate(&d, &naive_skill(), &at(&d, OPEN), 20) <= 0.3);
}

#[test]
fn domain_tasks_features_and_serde() {
    let d = domain();
    let t = d.sample_task(7);
    assert_eq!(t, d.sample_task(7));
    assert!(t.id.starts_with("t@"), "{}", t.id);
    let f = d.features(&t);
    assert_eq!(f.len(), d.feature_names().len());
    for (v, (lo, hi)) in f.iter().zip(d.feature_ranges()) {
        assert!(*v >= lo && *v <= hi);
    }
    let json = serde_json::to_string(&t).unwrap();
    assert_eq!(serde_json::from_str::<Task>(&json).unwrap(), t);
    let s = naive_skill();
    assert_eq!(
        serde_json::from_str::<Skill>(&serde_json::to_string(&s).unwrap()).unwrap(),
        s
    );
    let tasks: Vec<Task> = (0..200).map(|k| d.sample_task(k)).collect();
    let distinct: std::collections::BTreeSet<&str> = tasks.iter().map(|t| t.id.as_str()).collect();
    assert_eq!(distinct.len(), 200, "a continuous D repeats no task");
    let s = &d.scenes()[0];
    for t in &tasks {
        assert!(s.slot_fits(t.slot[0], t.slot[1], 0.002, 0.02), "{}", t.id);
        assert_eq!(d.task_from_id(&t.id).as_ref(), Some(t));
    }
    // Features take many values: no lattice of 3 values per direction any more.
    let nearest: std::collections::BTreeSet<u64> = tasks
        .iter()
        .map(|t| d.features(t).into_iter().fold(1.0, f64::min))
        .filter(|v| *v < 0.1)
        .map(f64::to_bits)
        .collect();
    assert!(nearest.len() > 50, "{}", nearest.len());
}

#[test]
fn task_ids_encode_the_slot_and_round_trip() {
    let t = Task::new("env2", 0.07341, -0.04119);
    assert_eq!(t.id, "env2@0.0734,-0.0412");
    assert_eq!(t.slot, [0.0734, -0.0412]);
    assert_eq!(Task::from_id("env2@0.0734,-0.0412"), Some(t.clone()));
    assert_eq!(Task::new("e", -0.00001, 0.0).id, "e@0.0000,0.0000");
    assert_eq!(
        Task::from_id("env2@0.07341,-0.0412"),
        None,
        "not a canonical id"
    );
    assert_eq!(Task::from_id("env2-c3-1"), None);
    let json = serde_json::to_string(&t).unwrap();
    assert_eq!(serde_json::from_str::<Task>(&json).unwrap(), t);
    let bad = json.replace("[0.0734,", "[0.0735,");
    assert_ne!(bad, json);
    let e = serde_json::from_str::<Task>(&bad).unwrap_err().to_string();
    assert!(e.contains("does not match"), "{e}");
    let d = domain();
    assert_eq!(
        d.task_from_id("t@-0.0490,-0.0750"),
        None,
        "inside wall A's margin"
    );
    assert_eq!(d.task_from_id("other@0.0250,0.0250"), None, "unknown scene");
    assert!(d.task_at(&d.scenes()[0], WALL[0], WALL[1]).is_some());
}

#[test]
fn committed_scenes_parse() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let name = p.file_stem().unwrap().to_str().unwrap().to_string();
            Scene::from_toml_str(&name, &std::fs::read_to_string(&p).unwrap()).unwrap();
            n += 1;
        }
    }
    assert_eq!(n, 4);
}

#[test]
fn a_recorder_sees_every_step_and_changes_nothing() {
    let d = domain();
    let s = &d.scenes()[0];
    let task = at(&d, CORNER);
    let skill = demonstration(s, CORNER, &d.learn, "demo");
    let noise = d.noise(42);
    for record in [false, true] {
        let plain = rollout(s, task.slot, &skill, noise, &d.sim, record);
        let mut frames: Vec<Frame> = Vec::new();
        let recorded = rollout_recorded(s, task.slot, &skill, noise, &d.sim, record, &mut frames);
        assert_eq!(
            serde_json::to_string(&plain).unwrap(),
            serde_json::to_string(&recorded).unwrap(),
            "recording changed the rollout"
        );
        assert_eq!(plain.depth.to_bits(), recorded.depth.to_bits());
        assert_eq!(
            frames.len() as u32,
            plain.steps,
            "one frame per physics step"
        );
        assert!(
            frames
                .iter()
                .enumerate()
                .all(|(k, f)| f.step == k as u32 + 1)
        );
        let last = frames.last().unwrap();
        // The final frame is the final state: its block bottom gives the rollout's depth.
        let bottom = last.centre[1] - adl_sim::scene::BLOCK_LENGTH / 2.0;
        assert_eq!((-bottom).to_bits(), plain.depth.to_bits());
        if let Some(t) = &plain.trajectory {
            assert_eq!(*t.last().unwrap(), last.ee);
        }
        // Waypoints run in order, each with its own stiffness; the block touches the board.
        assert!(frames.windows(2).all(|w| w[0].waypoint <= w[1].waypoint));
        assert_eq!(frames[0].stiffness, skill.waypoints[0].stiffness);
        let pushing: Vec<&Contact> = frames
            .iter()
            .flat_map(|f| &f.contacts)
            .filter(|c| c.force.iter().any(|v| *v != 0.0))
            .collect();
        assert!(!pushing.is_empty(), "no contact force in the whole rollout");
        // Board, floor and walls push the block up or sideways, never down into the board.
        assert!(
            pushing.iter().all(|c| c.force[1] >= -1e-6),
            "{:?}",
            pushing[0]
        );
        assert!(pushing.iter().any(|c| c.force[1] > 0.0));
    }
}

#[test]
fn the_learner_trace_is_what_learn_did() {
    let d = domain();
    let s = &d.scenes()[0];
    let task = at(&d, WALL);
    let trace = learn_traced(s, task.slot, "x", 5, d.task.noise_sigma, &d.sim, &d.learn);
    let skill = learn(s, task.slot, "x", 5, d.task.noise_sigma, &d.sim, &d.learn);
    assert_eq!(trace.skill, skill);
    assert_eq!(trace.iterations.len(), d.learn.iterations);
    // The first mean is the demonstration (its stiffness through exp(ln k), so to rounding).
    let first = &trace.iterations[0].mean;
    assert_eq!(first.waypoints.len(), trace.demonstration.waypoints.len());
    for (a, b) in first.waypoints.iter().zip(&trace.demonstration.waypoints) {
        assert_eq!((a.translation, a.rotation), (b.translation, b.rotation));
        for (ka, kb) in a.stiffness.iter().zip(&b.stiffness) {
            assert!((ka - kb).abs() <= 1e-9 * kb, "{ka} vs {kb}");
        }
    }
    for it in &trace.iterations {
        assert_eq!(it.scores.len(), d.learn.population);
        assert_eq!(it.elite_scores.len(), d.learn.elites);
        assert!(it.elite_scores.windows(2).all(|w| w[0] >= w[1]));
        let best = it.scores.iter().copied().fold(f64::MIN, f64::max);
        assert_eq!(it.elite_scores[0], best);
    }
    let [(demo, _), (refined, _)] = trace.final_comparison.unwrap();
    assert_eq!(
        trace.skill,
        if refined > demo {
            trace.refined.clone()
        } else {
            trace.demonstration.clone()
        }
    );
    let none = LearnConfig {
        iterations: 0,
        ..d.learn.clone()
    };
    let plain = learn_traced(s, task.slot, "x", 5, d.task.noise_sigma, &d.sim, &none);
    assert!(plain.iterations.is_empty() && plain.final_comparison.is_none());
    assert_eq!(plain.skill, plain.demonstration);
}

/// `learn` returns a demonstration that succeeds on every final draw without running CEM;
/// `learn_traced` always runs it. Both must give the same skill, on tasks of both kinds (at the
/// domain's slot noise every demonstration here is perfect; at three times it, some are not).
#[test]
fn skipping_cem_after_a_perfect_demonstration_changes_no_skill() {
    let d = domain();
    let s = &d.scenes()[0];
    let (mut perfect, mut refined_runs, mut refined_won) = (0, 0, 0);
    for sigma in [d.task.noise_sigma, 3.0 * d.task.noise_sigma] {
        for k in 0..8u64 {
            let task = d.sample_task(derive_seed(3, &[k]));
            let trace = learn_traced(s, task.slot, "x", k, sigma, &d.sim, &d.learn);
            let skill = learn(s, task.slot, "x", k, sigma, &d.sim, &d.learn);
            assert_eq!(trace.skill, skill, "task {} sigma {sigma}", task.id);
            let [(_, demo_rate), _] = trace.final_comparison.unwrap();
            if demo_rate == 1.0 {
                perfect += 1;
                assert_eq!(skill, trace.demonstration);
            } else {
                refined_runs += 1;
                refined_won += usize::from(skill == trace.refined);
            }
        }
    }
    // Both paths taken, and at least once CEM's skill is the one returned.
    assert!(
        perfect > 0 && refined_runs > 0 && refined_won > 0,
        "{perfect} perfect, {refined_runs} not, CEM's skill returned {refined_won} times"
    );
}

#[test]
fn a_skills_description_names_its_strategy_push_and_tilt() {
    let d = domain();
    let s = &d.scenes()[0];
    let names = d.skill_feature_names();
    assert_eq!(names.len(), d.skill_feature_ranges().len());
    // The corner: a push into the -x wall (a push along -x) and the +z wall (along +z).
    let corner = d.skill_features(&demonstration(s, CORNER, &d.learn, "corner"));
    assert_eq!(corner.len(), names.len());
    assert_eq!(corner[0], 1.0, "{corner:?}");
    assert!(corner[1] < 0.0 && corner[2] > 0.0, "{corner:?}");
    // The +x wall: a push along +x only.
    let wall = d.skill_features(&demonstration(s, WALL, &d.learn, "wall"));
    assert_eq!(wall[0], 1.0, "{wall:?}");
    assert!(wall[1] > 0.0 && wall[2] == 0.0, "{wall:?}");
    // The open board: no push; the tilt along a diagonal, as the demonstration makes it.
    let open = d.skill_features(&demonstration(s, OPEN, &d.learn, "open"));
    assert_eq!(&open[..3], [0.0, 0.0, 0.0], "{open:?}");
    let tilt = (open[3].powi(2) + open[4].powi(2)).sqrt();
    assert!((tilt - adl_sim::learn::TILT).abs() < 1e-9, "{open:?}");
    for (v, (lo, hi)) in open
        .iter()
        .chain(&corner)
        .zip(d.skill_feature_ranges().iter().cycle())
    {
        assert!((*lo..=*hi).contains(v), "{v} outside [{lo}, {hi}]");
    }
    // A skill not made by the learner is described without a panic.
    assert_eq!(d.skill_features(&naive_skill()).len(), names.len());
}

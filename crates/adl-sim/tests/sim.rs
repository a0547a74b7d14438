//! Integration tests of the simulator: determinism, learning beats the naive skill, transfer
//! follows the wall geometry, the committed scenes parse, serde round trips.

use adl_domain::{Domain, derive_seed};
use adl_sim::*;

/// One cell (1, 0) with walls on its -x... layout: a wall on the x-edge between cells (0,0) and
/// (1,0) and on the z-edge between cells (1,0) and (1,1): cell (1,0) has a -x/+z corner, cell
/// (0,0) has a +x wall only, cell (2,2) is open.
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

fn rate(d: &BlockInsertion, skill: &Skill, task: &Task, n: u64) -> f64 {
    (0..n)
        .filter(|&k| d.execute(skill, task, derive_seed(99, &[k])))
        .count() as f64
        / n as f64
}

#[test]
fn rollout_is_bit_identical_for_the_same_seed() {
    let d = domain();
    let task = BlockInsertion::task(&d.scenes()[0], 1, 0);
    let skill = demonstration(&d.scenes()[0], (1, 0), &d.learn, "demo");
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
    let task = BlockInsertion::task(&d.scenes()[0], 1, 0);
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
    assert_eq!(learned.id, "skill-t-c1-0");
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
    let corner = demonstration(s, (1, 0), &d.learn, "corner");
    let wall = demonstration(s, (0, 0), &d.learn, "wall");
    let (t_corner, t_wall, t_open) = (
        BlockInsertion::task(s, 1, 0),
        BlockInsertion::task(s, 0, 0),
        BlockInsertion::task(s, 2, 2),
    );
    assert_eq!(d.task_family(&t_corner), "mx23-pz23");
    assert_eq!(d.task_family(&t_wall), "px23");
    assert_eq!(d.task_family(&t_open), "open");
    assert!(rate(&d, &wall, &t_wall, 10) >= 0.9);
    // The corner skill needs both walls: the push overshoots where they are missing.
    assert!(rate(&d, &corner, &t_wall, 10) <= 0.1);
    assert!(rate(&d, &corner, &t_open, 10) <= 0.1);
}

#[test]
fn domain_tasks_features_and_serde() {
    let d = domain();
    let t = d.sample_task(7);
    assert_eq!(t, d.sample_task(7));
    assert!(t.id.starts_with("t-c"), "{}", t.id);
    let f = d.features(&d.all_tasks()[4]);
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
    let distinct: std::collections::BTreeSet<String> =
        (0..200).map(|k| d.sample_task(k).id).collect();
    assert_eq!(distinct.len(), 16);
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

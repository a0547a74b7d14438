//! Probe: timing and behaviour of single rollouts.
use adl_domain::{Domain, derive_seed};
use adl_sim::*;
fn main() {
    // walls: vertical at x=0 spanning z in [-0.1,-0.05] (cell row 0) ; horizontal at z=-0.05 spanning x in [0,0.05]
    let scene = Scene::from_toml_str("t", "[[walls]]\ncenter = [0.0, -0.075]\nsize = [0.004, 0.05]\n[[walls]]\ncenter = [0.025, -0.05]\nsize = [0.05, 0.004]\n").unwrap();
    let d = BlockInsertion::new(vec![scene.clone()]).unwrap();
    let args: Vec<String> = std::env::args().collect();
    let learn = args.get(1).is_some_and(|a| a == "learn");
    for (i, j) in [(1, 0), (2, 0), (2, 1), (0, 3), (1, 1)] {
        let t = BlockInsertion::task(&scene, i, j);
        let t0 = std::time::Instant::now();
        let sk = if learn { d.learn_skill(&t, 7) } else { demonstration(&scene, (i, j), &d.learn, "x") };
        let lt = t0.elapsed();
        let t0 = std::time::Instant::now();
        let rs: Vec<Rollout> = (0..40).map(|k| d.rollout(&sk, &t, derive_seed(1, &[k]), false)).collect();
        let ok = rs.iter().filter(|r| r.success).count();
        let steps: u32 = rs.iter().map(|r| r.steps).sum();
        let naive = (0..40).filter(|&k| d.execute(&naive_skill(), &t, derive_seed(1, &[k]))).count();
        println!("{} fam {} own {}/40 naive {}/40 ms/rollout {:.2} steps/rollout {} learn {:?}", t.id, d.task_family(&t), ok, naive,
            t0.elapsed().as_secs_f64() * 1000.0 / 40.0, steps / 40, lt);
        let mut outs = std::collections::BTreeMap::new();
        for r in &rs { *outs.entry(format!("{:?}", r.outcome)).or_insert(0) += 1; }
        println!("   {outs:?}");
        if !rs[0].success || !rs[1].success {
            let r = d.rollout(&sk, &t, derive_seed(1, &[if rs[0].success {1} else {0}]), true);
            println!("   fail: est {:?} slot {:?} ends {:?} depth {:.4} off {:.4}", r.estimate, r.slot, r.waypoint_ends, r.depth, r.final_offset);
        }
    }
}

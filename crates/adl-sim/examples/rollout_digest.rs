//! A digest of many rollouts, to check that a speed change left the physics alone:
//! `cargo run -p adl-sim --example rollout_digest [hash|time] [REPS] [SKILLS]` from the
//! workspace root.
//!
//! 24 tasks sampled from the scenes in `scenes/`, the naive skill and the scripted
//! demonstrations of the first 8 tasks, every skill on every task with 3 noise draws (648
//! rollouts). `hash` (the default) hashes every field of every rollout (recorded trajectories
//! included; floats printed exactly by serde_json) and prints successes, steps and the FNV-1a
//! hash: equal lines before and after a change mean bit-identical rollouts. `time` runs the
//! rollouts unrecorded `REPS` times (default 1), with the first `SKILLS` skills only if given,
//! and prints steps per second (wall time).

use adl_domain::{Domain, derive_seed};
use adl_sim::{BlockInsertion, demonstration, naive_skill};

mod common;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let hash = match args.get(1).map(String::as_str) {
        None | Some("hash") => true,
        Some("time") => false,
        Some(other) => return Err(format!("unknown mode {other} (hash or time)")),
    };
    let number = |k: usize, default: usize| -> Result<usize, String> {
        args.get(k).map_or(Ok(default), |s| {
            s.parse().map_err(|_| format!("not a count: {s}"))
        })
    };
    let scenes = common::workspace_scenes()?;
    let d = BlockInsertion::new(scenes).map_err(|e| e.to_string())?;
    let tasks: Vec<_> = (0..24)
        .map(|k| d.sample_task(derive_seed(5, &[k])))
        .collect();
    let mut skills = vec![naive_skill()];
    for t in &tasks[..8] {
        let id = format!("demo-{}", t.id);
        skills.push(demonstration(d.scene_of(t), t.slot, &d.learn, &id));
    }
    let reps = number(2, 1)?;
    skills.truncate(number(3, skills.len())?);
    let t0 = std::time::Instant::now();
    let (mut successes, mut steps, mut h) = (0u64, 0u64, 0xcbf2_9ce4_8422_2325_u64);
    for _ in 0..reps {
        for (i, s) in skills.iter().enumerate() {
            for (j, t) in tasks.iter().enumerate() {
                for k in 0..3u64 {
                    let seed = derive_seed(9, &[i as u64, j as u64, k]);
                    let r = d.rollout(s, t, seed, hash);
                    successes += u64::from(r.success);
                    steps += u64::from(r.steps);
                    if hash {
                        let text = serde_json::to_string(&r).map_err(|e| e.to_string())?;
                        for b in text.bytes() {
                            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
                        }
                    }
                }
            }
        }
    }
    let seconds = t0.elapsed().as_secs_f64();
    let rollouts = reps * skills.len() * tasks.len() * 3;
    if hash {
        println!("rollouts {rollouts} successes {successes} steps {steps} hash {h:016x}");
    } else {
        println!(
            "rollouts {rollouts} successes {successes} steps {steps} time {seconds:.3} s, {:.0} steps/s",
            steps as f64 / seconds
        );
    }
    Ok(())
}

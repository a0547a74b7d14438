//! Is a change of rapier's solver settings within the noise of the simulator's statistics?
//! `cargo run -p adl-sim --example solver_check [REFS] [IT,STAB,DT ...]` from the workspace root.
//!
//! Every run uses `sim-report`'s 40 tasks (seed 1) and 20 trials per (skill, task) pair and
//! prints `sim-report`'s statistics: learned skills on their own task, the cross-task fractions
//! (success >= 0.8, <= 0.1, strictly between 0.2 and 0.8) and the mean success of all pairs.
//!
//! - **Noise reference:** rapier's own settings (4 solver iterations, 1 stabilization iteration,
//!   2 ms step) with `REFS` (default 5) learn-and-trial seeds, 1 to `REFS`; seed 1 is
//!   `sim-report --seed 1` itself. Their spread is what the statistics vary by when only the
//!   learning and the noise draws change.
//! - **Variants:** each `IT,STAB,DT` (for example `2,0,0.002`) with seed 1, the same skills'
//!   seeds and noise draws as the reference's first run; its `z` column is the distance from the
//!   reference mean in reference standard deviations.

use adl_domain::{Domain, derive_seed};
use adl_sim::{BlockInsertion, SimConfig};
use rayon::prelude::*;

mod common;

const TASKS: usize = 40;
const TRIALS: usize = 20;

/// own, >= 0.8, <= 0.1, graded, mean: percent.
fn statistics(d: &BlockInsertion, seed: u64) -> [f64; 5] {
    let tasks: Vec<_> = (0..TASKS)
        .map(|k| d.sample_task(derive_seed(1, &[0, k as u64])))
        .collect();
    let skills: Vec<_> = tasks
        .par_iter()
        .enumerate()
        .map(|(k, t)| d.learn_skill(t, derive_seed(seed, &[1, k as u64])))
        .collect();
    let pairs: Vec<(usize, usize)> = (0..TASKS)
        .flat_map(|i| (0..TASKS).map(move |j| (i, j)))
        .collect();
    let rates: Vec<f64> = pairs
        .par_iter()
        .map(|&(i, j)| {
            let ok = (0..TRIALS)
                .filter(|&k| {
                    let s = derive_seed(seed, &[2, i as u64, j as u64, k as u64]);
                    d.execute(&skills[i], &tasks[j], s)
                })
                .count();
            ok as f64 / TRIALS as f64
        })
        .collect();
    let (mut own, mut high, mut zero, mut graded, mut cross) = (0.0, 0, 0, 0, 0);
    for (&(i, j), &r) in pairs.iter().zip(&rates) {
        if i == j {
            own += r;
        } else {
            cross += 1;
            high += usize::from(r >= 0.8);
            zero += usize::from(r <= 0.1);
            graded += usize::from(r > 0.2 && r < 0.8);
        }
    }
    let pct = |k: usize| 100.0 * k as f64 / cross as f64;
    let mean = 100.0 * rates.iter().sum::<f64>() / rates.len() as f64;
    [
        100.0 * own / TASKS as f64,
        pct(high),
        pct(zero),
        pct(graded),
        mean,
    ]
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (refs, variants) = match args.first().and_then(|a| a.parse::<u64>().ok()) {
        Some(r) => (r.max(2), &args[1..]),
        None => (5, &args[..]),
    };
    let scenes = common::workspace_scenes()?;
    let base = BlockInsertion::with_config(
        scenes.clone(),
        SimConfig {
            solver_iterations: 4,
            stabilization_iterations: 1,
            dt: 0.002,
            ..SimConfig::default()
        },
        Default::default(),
        Default::default(),
    )
    .map_err(|e| e.to_string())?;
    let names = ["own", ">=0.8", "<=0.1", "graded", "mean"];
    println!(
        "{:<28} {:>7} {:>7} {:>7} {:>7} {:>7} {:>8}",
        "run (percent)", names[0], names[1], names[2], names[3], names[4], "seconds"
    );
    let mut reference = Vec::new();
    for seed in 1..=refs {
        let t0 = std::time::Instant::now();
        let s = statistics(&base, seed);
        let label = format!("reference 4,1,0.002 seed {seed}");
        println!(
            "{label:<28} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>8.1}",
            s[0],
            s[1],
            s[2],
            s[3],
            s[4],
            t0.elapsed().as_secs_f64()
        );
        reference.push(s);
    }
    let n = reference.len() as f64;
    let mean: Vec<f64> = (0..5)
        .map(|c| reference.iter().map(|s| s[c]).sum::<f64>() / n)
        .collect();
    let sd: Vec<f64> = (0..5)
        .map(|c| {
            let v = reference
                .iter()
                .map(|s| (s[c] - mean[c]).powi(2))
                .sum::<f64>()
                / (n - 1.0);
            v.sqrt()
        })
        .collect();
    println!(
        "{:<28} {}",
        "reference mean +- sd",
        (0..5)
            .map(|c| format!("{:>5.2}+-{:<4.2}", mean[c], sd[c]))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for v in variants {
        let parts: Vec<&str> = v.split(',').collect();
        let bad = || format!("not IT,STAB,DT: {v}");
        if parts.len() != 3 {
            return Err(bad());
        }
        let sim = SimConfig {
            solver_iterations: parts[0].parse().map_err(|_| bad())?,
            stabilization_iterations: parts[1].parse().map_err(|_| bad())?,
            dt: parts[2].parse().map_err(|_| bad())?,
            ..SimConfig::default()
        };
        let d = BlockInsertion::with_config(
            scenes.clone(),
            sim,
            Default::default(),
            Default::default(),
        )
        .map_err(|e| e.to_string())?;
        let t0 = std::time::Instant::now();
        let s = statistics(&d, 1);
        let secs = t0.elapsed().as_secs_f64();
        let cells: Vec<String> = (0..5)
            .map(|c| format!("{:>6.2} ({:+.1})", s[c], (s[c] - mean[c]) / sd[c].max(1e-9)))
            .collect();
        println!(
            "{:<28} {} {secs:>8.1}",
            format!("variant {v}"),
            cells.join(" ")
        );
    }
    Ok(())
}

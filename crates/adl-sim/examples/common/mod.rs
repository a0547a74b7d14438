//! What the adl-sim examples share: the committed block-insertion scenes, read from `scenes/`.
//! (The commands load scenes with `adl_commands::scenes::load_scenes`; adl-sim itself does no
//! file IO and may not depend on adl-commands, so the examples keep this small reader), and
//! `sim-report`'s statistics with a noise reference, for the examples that check a change of the
//! simulator or the learner against it.

// Each example uses part of this module.
#![allow(dead_code)]

use adl_domain::{Domain, derive_seed};
use adl_sim::{BlockInsertion, Scene, Task};
use rayon::prelude::*;

/// Every `scenes/*.toml` of the working directory (the workspace root), sorted by file name,
/// each named after its file stem.
pub fn workspace_scenes() -> Result<Vec<Scene>, String> {
    let mut paths: Vec<_> = std::fs::read_dir("scenes")
        .map_err(|e| format!("cannot read scenes/ (run from the workspace root): {e}"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let name = p.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            Scene::from_toml_str(name, &text).map_err(|e| e.to_string())
        })
        .collect()
}

/// `sim-report`'s tasks (always sampled with seed 1).
pub const TASKS: usize = 40;
/// `sim-report`'s trials per (skill, task) pair.
pub const TRIALS: usize = 20;

/// `sim-report`'s [`TASKS`] tasks.
pub fn report_tasks(d: &BlockInsertion) -> Vec<Task> {
    (0..TASKS)
        .map(|k| d.sample_task(derive_seed(1, &[0, k as u64])))
        .collect()
}

/// The learn seed of task `k` under learn-and-trial seed `seed`.
pub fn learn_seed(seed: u64, k: usize) -> u64 {
    derive_seed(seed, &[1, k as u64])
}

/// own, >= 0.8, <= 0.1, graded, mean: percent; and the wall time of the 40 learns, seconds.
pub fn statistics(d: &BlockInsertion, seed: u64) -> ([f64; 5], f64) {
    let tasks = report_tasks(d);
    let t0 = std::time::Instant::now();
    let skills: Vec<_> = tasks
        .par_iter()
        .enumerate()
        .map(|(k, t)| d.learn_skill(t, learn_seed(seed, k)))
        .collect();
    let learn_secs = t0.elapsed().as_secs_f64();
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
    (
        [
            100.0 * own / TASKS as f64,
            pct(high),
            pct(zero),
            pct(graded),
            mean,
        ],
        learn_secs,
    )
}

/// The statistics' names, in [`statistics`]'s order.
pub const NAMES: [&str; 5] = ["own", ">=0.8", "<=0.1", "graded", "mean"];

/// The command line `[REFS] [VARIANT ...]`: the number of reference seeds (default 5, at
/// least 2) and the variants.
pub fn reference_args() -> (u64, Vec<String>) {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().and_then(|a| a.parse::<u64>().ok()) {
        Some(r) => (r.max(2), args[1..].to_vec()),
        None => (5, args),
    }
}

/// Print the table's header.
pub fn print_header() {
    println!(
        "{:<32} {:>7} {:>7} {:>7} {:>7} {:>7} {:>8} {:>8}",
        "run (percent)", NAMES[0], NAMES[1], NAMES[2], NAMES[3], NAMES[4], "seconds", "learns"
    );
}

/// The noise reference: [`statistics`] of `d` under learn-and-trial seeds `1..=refs` (seed 1 is
/// `sim-report --seed 1` itself), one row each, then their mean and sample standard deviation.
pub fn reference(d: &BlockInsertion, label: &str, refs: u64) -> ([f64; 5], [f64; 5]) {
    let mut rows = Vec::new();
    for seed in 1..=refs {
        let t0 = std::time::Instant::now();
        let (s, learn_secs) = statistics(d, seed);
        let cells: Vec<String> = s.iter().map(|v| format!("{v:>7.2}")).collect();
        println!(
            "{:<32} {} {:>8.1} {learn_secs:>8.1}",
            format!("reference {label} seed {seed}"),
            cells.join(" "),
            t0.elapsed().as_secs_f64()
        );
        rows.push(s);
    }
    let n = rows.len() as f64;
    let mut mean = [0.0; 5];
    let mut sd = [0.0; 5];
    for c in 0..5 {
        mean[c] = adl_stats::mean(&rows.iter().map(|s| s[c]).collect::<Vec<_>>());
        let v = rows.iter().map(|s| (s[c] - mean[c]).powi(2)).sum::<f64>() / (n - 1.0);
        sd[c] = v.sqrt();
    }
    println!(
        "{:<32} {}",
        "reference mean +- sd",
        (0..5)
            .map(|c| format!("{:>5.2}+-{:<4.2}", mean[c], sd[c]))
            .collect::<Vec<_>>()
            .join(" ")
    );
    (mean, sd)
}

/// [`statistics`] of a variant `d` with seed 1, printed with each statistic's distance from the
/// reference mean in reference standard deviations.
pub fn variant(d: &BlockInsertion, label: &str, (mean, sd): &([f64; 5], [f64; 5])) {
    let t0 = std::time::Instant::now();
    let (s, learn_secs) = statistics(d, 1);
    let secs = t0.elapsed().as_secs_f64();
    let cells: Vec<String> = (0..5)
        .map(|c| format!("{:>6.2} ({:+.1})", s[c], (s[c] - mean[c]) / sd[c].max(1e-9)))
        .collect();
    println!(
        "{:<32} {} {secs:>8.1} {learn_secs:>8.1}",
        format!("variant {label}"),
        cells.join(" ")
    );
}

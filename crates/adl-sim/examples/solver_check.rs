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

use adl_sim::{BlockInsertion, SimConfig};

mod common;

fn main() -> Result<(), String> {
    let (refs, variants) = common::reference_args();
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
    // Parse every variant before the long reference runs.
    let sims: Vec<SimConfig> = variants
        .iter()
        .map(|v| {
            let bad = || format!("not IT,STAB,DT: {v}");
            let parts: Vec<&str> = v.split(',').collect();
            if parts.len() != 3 {
                return Err(bad());
            }
            Ok(SimConfig {
                solver_iterations: parts[0].parse().map_err(|_| bad())?,
                stabilization_iterations: parts[1].parse().map_err(|_| bad())?,
                dt: parts[2].parse().map_err(|_| bad())?,
                ..SimConfig::default()
            })
        })
        .collect::<Result<_, String>>()?;
    common::print_header();
    let reference = common::reference(&base, "4,1,0.002", refs);
    for (v, sim) in variants.iter().zip(sims) {
        let d = BlockInsertion::with_config(
            scenes.clone(),
            sim,
            Default::default(),
            Default::default(),
        )
        .map_err(|e| e.to_string())?;
        common::variant(&d, v, &reference);
    }
    Ok(())
}

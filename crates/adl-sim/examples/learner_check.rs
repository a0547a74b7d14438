//! Is a change of the learner's settings within the noise of the simulator's statistics?
//! `cargo run -p adl-sim --example learner_check [REFS] [KEY=VALUE,... ...]` from the workspace
//! root.
//!
//! The statistics and the runs are `solver_check`'s (`sim-report`'s 40 tasks, seed 1, 20 trials
//! per pair; `examples/common`), with the simulator's own settings throughout:
//!
//! - **Noise reference:** the learner's defaults ([`LearnConfig::default`]) with `REFS`
//!   (default 5) learn-and-trial seeds, 1 to `REFS`.
//! - **Variants:** each comma-separated list of `LearnConfig` fields (for example
//!   `eval_seeds=4,final_seeds=8`; the others keep their defaults) with seed 1. Its `z` column
//!   is the distance from the reference mean in reference standard deviations; the `learns`
//!   column is the wall time of its 40 learns.

use adl_sim::{BlockInsertion, LearnConfig};

mod common;

fn main() -> Result<(), String> {
    let (refs, variants) = common::reference_args();
    let scenes = common::workspace_scenes()?;
    let domain = |learn: LearnConfig| {
        BlockInsertion::with_config(
            scenes.clone(),
            Default::default(),
            Default::default(),
            learn,
        )
        .map_err(|e| e.to_string())
    };
    // Parse every variant before the long reference runs.
    let learns: Vec<LearnConfig> = variants
        .iter()
        .map(|v| {
            toml::from_str(&v.replace(',', "\n"))
                .map_err(|e| format!("not KEY=VALUE,... of LearnConfig fields: {v}: {e}"))
        })
        .collect::<Result<_, _>>()?;
    common::print_header();
    let reference = common::reference(&domain(LearnConfig::default())?, "defaults", refs);
    for (v, learn) in variants.iter().zip(learns) {
        common::variant(&domain(learn)?, v, &reference);
    }
    Ok(())
}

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
//!
//! First it counts, for the defaults and seed 1, how many of the 40 demonstrations succeed on
//! every final draw (`learn` then skips CEM) and how often CEM's skill is the one returned
//! (`learn_traced`, which always runs CEM).

use adl_sim::{BlockInsertion, LearnConfig, learn_traced};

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
    let defaults = domain(LearnConfig::default())?;
    let (mut perfect, mut refined) = (0, 0);
    for (k, t) in common::report_tasks(&defaults).iter().enumerate() {
        let trace = learn_traced(
            defaults.scene_of(t),
            t.slot,
            "x",
            common::learn_seed(1, k),
            defaults.task.noise_sigma,
            &defaults.sim,
            &defaults.learn,
        );
        let [(_, demo_rate), _] = trace.final_comparison.unwrap_or_default();
        perfect += usize::from(demo_rate == 1.0);
        refined += usize::from(trace.skill != trace.demonstration);
    }
    println!(
        "defaults, seed 1: {perfect} of {} demonstrations succeed on every final draw (CEM \
         skipped); CEM's skill returned for {refined}",
        common::TASKS
    );
    common::print_header();
    let reference = common::reference(&defaults, "defaults", refs);
    for (v, learn) in variants.iter().zip(learns) {
        common::variant(&domain(learn)?, v, &reference);
    }
    Ok(())
}

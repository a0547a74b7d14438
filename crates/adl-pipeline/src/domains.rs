//! The concrete domains the command line can run, built from files: block insertion from a
//! directory of scene files. A second domain adds a function here; Algorithm 1, the model and
//! the planner do not change.

use std::path::Path;

use adl_sim::BlockInsertion;
use anyhow::{Context, Result};
use serde_json::{Value, json};

use crate::gen_data::{self, GenDataOptions, GenDataOutcome};
use crate::scenes::load_scenes;

/// The block-insertion domain over the scenes in `scenes_dir`, with default simulator, task and
/// learner settings, and its configuration as recorded in manifests (scenes included, so a data
/// set says exactly which environments produced it).
pub fn block_insertion(scenes_dir: &Path) -> Result<(BlockInsertion, Value)> {
    let scenes = load_scenes(scenes_dir)?;
    let domain = BlockInsertion::new(scenes).context("cannot build the block-insertion domain")?;
    let config = json!({
        "scenes": domain.scenes(),
        "sim": domain.sim,
        "task": domain.task,
        "learn": domain.learn,
    });
    Ok((domain, config))
}

/// Run gen-data on the block-insertion domain with the scenes in `scenes_dir`.
pub fn block_insertion_gen_data(
    scenes_dir: &Path,
    options: &GenDataOptions,
) -> Result<GenDataOutcome> {
    let (domain, config) = block_insertion(scenes_dir)?;
    gen_data::gen_data(&domain, config, options)
}

//! The concrete domains the command line can run, built from files: block insertion from a
//! directory of scene files. A second domain adds a function here; nothing else changes.

use std::path::Path;

use anyhow::Result;

use crate::gen_data::{GenDataOptions, GenDataOutcome};

/// Run gen-data on the block-insertion domain with the scenes in `scenes_dir`.
pub fn block_insertion_gen_data(scenes_dir: &Path, options: &GenDataOptions) -> Result<GenDataOutcome> {
    let _ = (scenes_dir, options);
    anyhow::bail!("the block-insertion domain is not wired in yet")
}

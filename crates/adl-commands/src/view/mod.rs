//! `view rollout|learn|lego|figure`: what a skill did, or what a figure's policies did, as one
//! JSON recording that `cargo xtask view` turns into a rerun `.rrd` file
//! (`xtask/view/log_rerun.py`). One file per recording:
//!
//! - [`rollout`](view_rollout): a block-insertion task's world as boxes, the skill and, per
//!   trial, the slot estimate, the nominal waypoint poses from it, and the simulator's own
//!   [`adl_sim::Rollout`] and every physics step's [`adl_sim::Frame`];
//! - [`learn`](view_learn): the simulator's own [`adl_sim::LearnTrace`] (the demonstration,
//!   each CEM iteration's mean skill with its candidates' and elites' scores, the refined skill)
//!   with each skill's nominal path, and which one `learn` keeps;
//! - [`lego`](view_lego): a Lego task's camera image and, per trial, the domain's own
//!   [`adl_lego::skill::Execution`] (where the taps landed, which touched the part, which studs
//!   they pressed) with its points in image pixels;
//! - [`figure`](view_figure): a figure directory's `trace.json` (each sequence task by task: the
//!   action each policy chose, the outcome, the running cost; the model's and the simulator's
//!   success tables), checked against its `report.json`.
//!
//! The recordings hold the simulators' values; where a recording's JSON interleaves them with
//! what the view derives (nominal poses, pixels), its `Serialize` implementation writes the
//! fields in the recording's order, so the layout `log_rerun.py` reads is defined in one place
//! per recording. Same request, same JSON bytes. This file holds what the recordings share: the
//! skill's source and the block-insertion world.

mod figure;
mod learn;
mod lego;
mod rollout;

use std::path::PathBuf;

use adl_domain::Domain;
use adl_sim::{BlockInsertion, Pose, Skill, StaticBox, Task, nominal_poses, static_boxes};
use anyhow::{Context, Result};
use serde::Serialize;

use crate::domains::{BlockInsertionEntry, Registered};
use crate::or_default;

pub use figure::{FigureRecording, ViewFigureRequest, view_figure};
pub use learn::{LearnRecording, ViewLearnRequest, view_learn};
pub use lego::{LegoRecording, LegoTrial, ViewLegoRequest, view_lego};
pub use rollout::{RolloutRecording, Trial, ViewRolloutRequest, view_rollout};

/// Where the skill of a rollout or Lego recording comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum SkillSource {
    /// Learned on the recorded task with the request's seed (what `gen-data` would learn).
    Learn,
    /// A skill file: one skill as JSON, or (block insertion) a library file
    /// (`plan --save-library`) of one skill.
    File(PathBuf),
    /// Learned on another task (its id) with the request's seed: a pretrained skill transferred.
    Pretrained(String),
}

impl SkillSource {
    /// `learn`, `pretrained:<task id>` or a file path.
    pub fn parse(text: &str) -> SkillSource {
        if text == "learn" {
            SkillSource::Learn
        } else if let Some(id) = text.strip_prefix("pretrained:") {
            SkillSource::Pretrained(id.to_string())
        } else {
            SkillSource::File(PathBuf::from(text))
        }
    }
}

/// The world of a block-insertion task, the same in the rollout and the learn recording.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct World {
    /// The task id.
    pub task: String,
    /// Its family (`open`, `px-mz`, ...).
    pub family: String,
    /// Its scene's name.
    pub scene: String,
    /// The true slot centre `(x, z)`, metres.
    pub slot: [f64; 2],
    /// Half the slot's opening and its depth, metres (`[half_x, depth, half_z]`).
    pub slot_half: [f64; 3],
    /// Half extents of the block, metres.
    pub block_half: [f64; 3],
    /// The static boxes (board pieces, floor, walls).
    pub boxes: Vec<StaticBox>,
    /// Physics step, seconds.
    pub dt: f64,
    /// Depth of the block bottom below the board top that counts as inserted, metres.
    pub success_depth: f64,
}

/// The block-insertion domain of the scene directory `scenes` (default: the registry's).
fn load(scenes: &Option<PathBuf>) -> Result<BlockInsertion> {
    let entry = BlockInsertionEntry;
    let dir = or_default(scenes, entry.defaults().scenes);
    Ok(entry.load(&dir)?.0)
}

/// The block-insertion task of `id`, or an error naming the id form.
fn task(domain: &BlockInsertion, id: &str) -> Result<Task> {
    domain.task_from_id(id.trim()).with_context(|| {
        format!(
            "{id:?} is not a block-insertion task: expected {}",
            BlockInsertionEntry.id_form(domain)
        )
    })
}

fn world(domain: &BlockInsertion, task: &Task) -> World {
    use adl_sim::scene::{BLOCK_HALF, BLOCK_LENGTH, SLOT_DEPTH, SLOT_HALF};
    World {
        task: task.id.clone(),
        family: domain.task_family(task),
        scene: task.scene.clone(),
        slot: task.slot,
        slot_half: [SLOT_HALF, SLOT_DEPTH, SLOT_HALF],
        block_half: [BLOCK_HALF, BLOCK_LENGTH / 2.0, BLOCK_HALF],
        boxes: static_boxes(domain.scene_of(task), task.slot),
        dt: domain.sim.dt,
        success_depth: domain.sim.success_depth,
    }
}

/// The end-effector's start above `(x, z)`, metres: the block's bottom `start_height` above the
/// board.
fn start(domain: &BlockInsertion, xz: [f64; 2]) -> [f64; 3] {
    [
        xz[0],
        domain.sim.start_height + adl_sim::scene::BLOCK_LENGTH,
        xz[1],
    ]
}

/// The skill's nominal poses from the start above `(x, z)` ([`nominal_poses`]).
fn path(domain: &BlockInsertion, skill: &Skill, xz: [f64; 2]) -> Vec<Pose> {
    nominal_poses(skill, start(domain, xz))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skill_sources_parse() {
        assert_eq!(SkillSource::parse("learn"), SkillSource::Learn);
        assert_eq!(
            SkillSource::parse("pretrained:env1@0.0100,0.0200"),
            SkillSource::Pretrained("env1@0.0100,0.0200".into())
        );
        assert_eq!(
            SkillSource::parse("skill.json"),
            SkillSource::File("skill.json".into())
        );
    }
}

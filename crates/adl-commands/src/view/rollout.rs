//! `view rollout`: rollouts of a block-insertion skill on a task, every physics step recorded.
//!
//! The recording holds the task's world as boxes (board pieces, floor, walls; the slot is the
//! hole they leave), the skill (its waypoints and their stiffness) and, per trial, the
//! simulator's own [`Rollout`] (the slot estimate against the truth, the targets and waypoint
//! ends the controller actually reached, success, outcome and the final insertion depth) with
//! the nominal waypoint poses from the estimate and every physics step's [`Frame`] (block pose,
//! impedance target, stiffness, commanded wrench, contacts).

use std::path::{Path, PathBuf};

use adl_data::fsutil::{read_to_string, write_json};
use adl_domain::{Domain, derive_seed};
use adl_sim::{Frame, Pose, Rollout, Skill, rollout_recorded};
use anyhow::{Context, Result, bail, ensure};
use serde::ser::{Serialize, SerializeStruct, Serializer};

use super::{SkillSource, World, load, path, task, world};

/// `view rollout`'s arguments.
#[derive(Clone, Debug)]
pub struct ViewRolloutRequest {
    /// The scene directory (default: block insertion's).
    pub scenes: Option<PathBuf>,
    /// The task id, `<scene>@<x>,<z>`.
    pub task: String,
    /// The skill.
    pub skill: SkillSource,
    /// Seed of learning (when the skill is learned) and of the trials' noise.
    pub seed: u64,
    /// Trials (slot-estimate noise draws), each its own rollout.
    pub trials: usize,
    /// The JSON recording to write.
    pub out: PathBuf,
}

/// One trial of a rollout recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// Trial index.
    pub index: usize,
    /// The execution seed (its slot-estimate noise).
    pub execution_seed: u64,
    /// The skill's poses if every waypoint were reached exactly, from the start above the
    /// estimate (`waypoints + 1` poses, the start first).
    pub nominal: Vec<Pose>,
    /// The rollout as the simulator returned it (its `slot` is the world's; no trajectory:
    /// `frames` has every step).
    pub rollout: Rollout,
    /// Every physics step, in order (`rollout.steps` of them).
    pub frames: Vec<Frame>,
}

/// The trial's JSON: `index`, `execution_seed`, then the rollout's `estimate`, the `nominal`
/// poses from it, the rollout's `targets`, `waypoint_ends`, `success`, `outcome`, `depth`,
/// `final_offset` and `steps`, then the `frames`.
impl Serialize for Trial {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let r = &self.rollout;
        let mut s = serializer.serialize_struct("Trial", 12)?;
        s.serialize_field("index", &self.index)?;
        s.serialize_field("execution_seed", &self.execution_seed)?;
        s.serialize_field("estimate", &r.estimate)?;
        s.serialize_field("nominal", &self.nominal)?;
        s.serialize_field("targets", &r.targets)?;
        s.serialize_field("waypoint_ends", &r.waypoint_ends)?;
        s.serialize_field("success", &r.success)?;
        s.serialize_field("outcome", &r.outcome)?;
        s.serialize_field("depth", &r.depth)?;
        s.serialize_field("final_offset", &r.final_offset)?;
        s.serialize_field("steps", &r.steps)?;
        s.serialize_field("frames", &self.frames)?;
        s.end()
    }
}

/// A rollout recording (`view rollout`).
#[derive(Clone, Debug, serde::Serialize, PartialEq)]
pub struct RolloutRecording {
    /// `"rollout"`.
    pub kind: &'static str,
    /// The task's world.
    pub world: World,
    /// Where the skill came from (`learn`, `pretrained:<id>` or the file).
    pub skill_source: String,
    /// The skill.
    pub skill: Skill,
    /// The request's seed.
    pub seed: u64,
    /// The trials.
    pub trials: Vec<Trial>,
}

/// A skill file: one skill, or a library file of exactly one skill.
fn read_skill(path: &Path) -> Result<Skill> {
    let text = read_to_string(path)?;
    if let Ok(skill) = serde_json::from_str::<Skill>(&text) {
        return Ok(skill);
    }
    let library: Vec<adl_eval::plan::LibraryEntry<Skill>> = serde_json::from_str(&text)
        .with_context(|| {
            format!(
                "{} is neither a block-insertion skill nor a library file",
                path.display()
            )
        })
        .map_err(adl_data::fsutil::one_line_error)?;
    let n = library.len();
    match <[_; 1]>::try_from(library) {
        Ok([entry]) => Ok(entry.skill),
        Err(_) => bail!(
            "{} is a library of {n} skills; a rollout recording needs one (write it on its own)",
            path.display()
        ),
    }
}

/// Record `request.trials` rollouts of the skill on the task (trial `k` with the noise of
/// execution seed `derive_seed(seed, [7, k])`) and write the JSON recording to `request.out`.
pub fn view_rollout(request: &ViewRolloutRequest) -> Result<RolloutRecording> {
    ensure!(request.trials >= 1, "--trials must be at least 1");
    let domain = load(&request.scenes)?;
    let task = task(&domain, &request.task)?;
    let (skill, source) = match &request.skill {
        SkillSource::Learn => (domain.learn_skill(&task, request.seed), "learn".to_string()),
        SkillSource::Pretrained(id) => {
            let train = super::task(&domain, id)?;
            (
                domain.learn_skill(&train, request.seed),
                format!("pretrained:{}", train.id),
            )
        }
        SkillSource::File(path) => (read_skill(path)?, path.display().to_string()),
    };
    ensure!(
        !skill.waypoints.is_empty(),
        "the skill {:?} has no waypoints",
        skill.id
    );
    let scene = domain.scene_of(&task);
    let trials = (0..request.trials)
        .map(|k| {
            let execution_seed = derive_seed(request.seed, &[7, k as u64]);
            let error = domain.noise(execution_seed);
            let mut frames: Vec<Frame> = Vec::new();
            let rollout = rollout_recorded(
                scene,
                task.slot,
                &skill,
                error,
                &domain.sim,
                false,
                &mut frames,
            );
            Trial {
                index: k,
                execution_seed,
                nominal: path(&domain, &skill, rollout.estimate),
                rollout,
                frames,
            }
        })
        .collect();
    let recording = RolloutRecording {
        kind: "rollout",
        world: world(&domain, &task),
        skill_source: source,
        skill,
        seed: request.seed,
        trials,
    };
    write_json(&request.out, &recording)?;
    Ok(recording)
}

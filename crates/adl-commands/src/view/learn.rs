//! `view learn`: a block-insertion skill's learning, as the simulator traced it.
//!
//! The recording holds the task's world and the simulator's own [`LearnTrace`]: the scripted
//! demonstration, each CEM iteration's mean skill with its candidates' and elites' scores, the
//! refined skill and the final comparison; every skill with its nominal poses from the start
//! above the true slot, and which skill `learn` keeps.

use std::path::PathBuf;

use adl_data::fsutil::write_json;
use adl_sim::{CemIteration, LearnTrace, Pose, Skill, learn_traced, nominal_poses};
use anyhow::Result;
use serde::ser::{Serialize, SerializeStruct, Serializer};

use super::{World, load, start, task, world};

/// `view learn`'s arguments.
#[derive(Clone, Debug)]
pub struct ViewLearnRequest {
    /// The scene directory (default: block insertion's).
    pub scenes: Option<PathBuf>,
    /// The task id the skill is learned on.
    pub task: String,
    /// The learning seed.
    pub seed: u64,
    /// The JSON recording to write.
    pub out: PathBuf,
}

/// A learn recording (`view learn`).
#[derive(Clone, Debug, PartialEq)]
pub struct LearnRecording {
    /// The task's world.
    pub world: World,
    /// The learning seed.
    pub seed: u64,
    /// The end-effector's start above the true slot, metres: where every skill's nominal path
    /// begins.
    pub start: [f64; 3],
    /// What learning did, as [`learn_traced`] returned it.
    pub trace: LearnTrace,
}

impl LearnRecording {
    /// `refined` or `demonstration`: the skill `learn` returns.
    pub fn kept(&self) -> &'static str {
        let trace = &self.trace;
        if trace.skill == trace.refined && !trace.iterations.is_empty() {
            "refined"
        } else {
            "demonstration"
        }
    }
}

/// A skill with its nominal poses from a start (`{ "skill", "nominal" }`).
#[derive(serde::Serialize)]
struct SkillPath<'a> {
    skill: &'a Skill,
    nominal: Vec<Pose>,
}

fn skill_path(skill: &Skill, start: [f64; 3]) -> SkillPath<'_> {
    SkillPath {
        skill,
        nominal: nominal_poses(skill, start),
    }
}

/// A CEM iteration with its mean skill as a path from `start`.
struct IterationPath<'a>(&'a CemIteration, [f64; 3]);

/// The iteration's JSON: its `mean` as a skill path, `scores`, `elite_scores`.
impl Serialize for IterationPath<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let IterationPath(it, start) = self;
        let mut s = serializer.serialize_struct("CemIteration", 3)?;
        s.serialize_field("mean", &skill_path(&it.mean, *start))?;
        s.serialize_field("scores", &it.scores)?;
        s.serialize_field("elite_scores", &it.elite_scores)?;
        s.end()
    }
}

/// The recording's JSON: `kind` (`"learn"`), `world`, `seed`, then the trace's `demonstration`,
/// `iterations` and `refined`, each skill as a path from `start`, its `final_comparison`, and
/// [`LearnRecording::kept`].
impl Serialize for LearnRecording {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let (trace, start) = (&self.trace, self.start);
        let iterations: Vec<IterationPath> = trace
            .iterations
            .iter()
            .map(|it| IterationPath(it, start))
            .collect();
        let mut s = serializer.serialize_struct("LearnRecording", 8)?;
        s.serialize_field("kind", "learn")?;
        s.serialize_field("world", &self.world)?;
        s.serialize_field("seed", &self.seed)?;
        s.serialize_field("demonstration", &skill_path(&trace.demonstration, start))?;
        s.serialize_field("iterations", &iterations)?;
        s.serialize_field("refined", &skill_path(&trace.refined, start))?;
        s.serialize_field("final_comparison", &trace.final_comparison)?;
        s.serialize_field("kept", self.kept())?;
        s.end()
    }
}

/// Learn a skill on the task with [`learn_traced`] (the arguments `gen-data` learns with) and
/// write the JSON recording to `request.out`.
pub fn view_learn(request: &ViewLearnRequest) -> Result<LearnRecording> {
    let domain = load(&request.scenes)?;
    let task = task(&domain, &request.task)?;
    let trace = learn_traced(
        domain.scene_of(&task),
        task.slot,
        &format!("skill-{}", task.id),
        request.seed,
        domain.task.noise_sigma,
        &domain.sim,
        &domain.learn,
    );
    let recording = LearnRecording {
        world: world(&domain, &task),
        seed: request.seed,
        start: start(&domain, task.slot),
        trace,
    };
    write_json(&request.out, &recording)?;
    Ok(recording)
}

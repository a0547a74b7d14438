//! `view lego`: a Lego tapping skill executed on a task's image.
//!
//! The recording holds the task's camera image as the domain rendered it (binarised, and the
//! part's component) and, per trial, the domain's own [`Execution`]: where the skill's taps
//! landed, which touched the part, the part's studs and which of them were pressed home; its
//! points also in image pixels.

use std::path::PathBuf;

use adl_data::fsutil::{read_to_string, write_json};
use adl_domain::{Domain, derive_seed};
use adl_lego::image::Image;
use adl_lego::skill::Execution;
use anyhow::{Context, Result, ensure};
use serde::ser::{Serialize, SerializeStruct, Serializer};

use super::SkillSource;
use crate::domains::{LegoEntry, Registered};
use crate::or_default;

/// `view lego`'s arguments.
#[derive(Clone, Debug)]
pub struct ViewLegoRequest {
    /// The part directory (default: Lego's).
    pub parts: Option<PathBuf>,
    /// The task id, `<part>#<image>`.
    pub task: String,
    /// The skill: learned on the task, on another task, or a skill file.
    pub skill: SkillSource,
    /// Seed of learning and of the trials' tap noise.
    pub seed: u64,
    /// Trials (tap-noise draws).
    pub trials: usize,
    /// The JSON recording to write.
    pub out: PathBuf,
}

/// One trial of a Lego recording: the execution in grasp-frame metres, and its points in image
/// pixels (`(column, row)`, the image's pose applied).
#[derive(Clone, Debug, PartialEq)]
pub struct LegoTrial {
    /// Trial index.
    pub index: usize,
    /// The execution seed (its tap noise).
    pub execution_seed: u64,
    /// The execution as the domain ran it.
    pub execution: Execution,
    /// `execution.taps_m` in pixels.
    pub taps_px: Vec<[f64; 2]>,
    /// `execution.studs_m` in pixels.
    pub studs_px: Vec<[f64; 2]>,
}

/// The trial's JSON: `index`, `execution_seed`, then the execution's `taps_m` with `taps_px`,
/// `acting`, `studs_m` with `studs_px`, `pressed` and `success`.
impl Serialize for LegoTrial {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let e = &self.execution;
        let mut s = serializer.serialize_struct("LegoTrial", 9)?;
        s.serialize_field("index", &self.index)?;
        s.serialize_field("execution_seed", &self.execution_seed)?;
        s.serialize_field("taps_m", &e.taps_m)?;
        s.serialize_field("taps_px", &self.taps_px)?;
        s.serialize_field("acting", &e.acting)?;
        s.serialize_field("studs_m", &e.studs_m)?;
        s.serialize_field("studs_px", &self.studs_px)?;
        s.serialize_field("pressed", &e.pressed)?;
        s.serialize_field("success", &e.success)?;
        s.end()
    }
}

/// A Lego recording (`view lego`).
#[derive(Clone, Debug, PartialEq)]
pub struct LegoRecording {
    /// The task id.
    pub task: String,
    /// Its part.
    pub part: String,
    /// The image's pose.
    pub pose: adl_lego::Pose,
    /// The task's image as the domain rendered it.
    pub image: Image,
    /// Pixels per metre in this image (the nominal resolution times the pose's scale).
    pub px_per_m: f64,
    /// The radius within which a tap presses studs, metres.
    pub effect_radius_m: f64,
    /// Where the skill came from.
    pub skill_source: String,
    /// The skill.
    pub skill: adl_lego::Skill,
    /// The request's seed.
    pub seed: u64,
    /// The trials.
    pub trials: Vec<LegoTrial>,
}

/// The recording's JSON: `kind` (`"lego"`), `task`, `part`, `pose`, the image's `side`
/// (pixels), its pixels as `image` and its part's component as `component` (row-major, 0 or
/// 1), `px_per_m`, `effect_radius_m`, `skill_source`, `skill`, `seed`, `trials`.
impl Serialize for LegoRecording {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let bits = |pixels: &[bool]| -> Vec<u8> { pixels.iter().map(|&b| u8::from(b)).collect() };
        let mut s = serializer.serialize_struct("LegoRecording", 13)?;
        s.serialize_field("kind", "lego")?;
        s.serialize_field("task", &self.task)?;
        s.serialize_field("part", &self.part)?;
        s.serialize_field("pose", &self.pose)?;
        s.serialize_field("side", &self.image.side)?;
        s.serialize_field("image", &bits(&self.image.binary))?;
        s.serialize_field("component", &bits(&self.image.part))?;
        s.serialize_field("px_per_m", &self.px_per_m)?;
        s.serialize_field("effect_radius_m", &self.effect_radius_m)?;
        s.serialize_field("skill_source", &self.skill_source)?;
        s.serialize_field("skill", &self.skill)?;
        s.serialize_field("seed", &self.seed)?;
        s.serialize_field("trials", &self.trials)?;
        s.end()
    }
}

/// Execute a tapping skill `request.trials` times on a Lego task (trial `k` with the tap noise
/// of execution seed `derive_seed(seed, [7, k])`) and write the JSON recording.
pub fn view_lego(request: &ViewLegoRequest) -> Result<LegoRecording> {
    ensure!(request.trials >= 1, "--trials must be at least 1");
    let entry = LegoEntry;
    let dir = or_default(&request.parts, entry.defaults().scenes);
    let domain = entry.load(&dir)?.0;
    let task_of = |id: &str| {
        domain.task_from_id(id.trim()).with_context(|| {
            format!(
                "{id:?} is not a lego task: expected {}",
                entry.id_form(&domain)
            )
        })
    };
    let task = task_of(&request.task)?;
    let (skill, source) = match &request.skill {
        SkillSource::Learn => (domain.learn_skill(&task, request.seed), "learn".to_string()),
        SkillSource::Pretrained(id) => {
            let train = task_of(id)?;
            (
                domain.learn_skill(&train, request.seed),
                format!("pretrained:{}", domain.task_id(&train)),
            )
        }
        SkillSource::File(path) => {
            let skill: adl_lego::Skill = serde_json::from_str(&read_to_string(path)?)
                .with_context(|| format!("{} is not a Lego skill", path.display()))
                .map_err(adl_data::fsutil::one_line_error)?;
            (skill, path.display().to_string())
        }
    };
    let (part, pose, image) = domain
        .image(&task)
        .with_context(|| format!("no image for {}", request.task))?;
    let render = &domain.config.render;
    let px = |points: &[[f64; 2]]| -> Vec<[f64; 2]> {
        points
            .iter()
            .map(|p| adl_lego::image::grasp_to_pixel(render, &pose, *p))
            .collect()
    };
    let trials = (0..request.trials)
        .map(|k| {
            let execution_seed = derive_seed(request.seed, &[7, k as u64]);
            let execution =
                adl_lego::skill::execute_detailed(&skill, part, &domain.config.tap, execution_seed);
            LegoTrial {
                index: k,
                execution_seed,
                taps_px: px(&execution.taps_m),
                studs_px: px(&execution.studs_m),
                execution,
            }
        })
        .collect();
    let recording = LegoRecording {
        task: domain.task_id(&task),
        part: part.name.clone(),
        pose,
        image,
        px_per_m: render.px_per_m * pose.scale,
        effect_radius_m: domain.config.tap.effect_radius_m,
        skill_source: source,
        skill,
        seed: request.seed,
        trials,
    };
    write_json(&request.out, &recording)?;
    Ok(recording)
}

//! `view rollout` and `view learn`: what a block-insertion skill did, as one JSON recording that
//! `cargo xtask view` turns into a rerun `.rrd` file (`xtask/view/log_rerun.py`).
//!
//! A rollout recording holds the task's world as boxes (board pieces, floor, walls; the slot is
//! the hole they leave), the skill (its waypoints and their stiffness) and, per trial, the slot
//! estimate against the truth, the nominal waypoint poses from the estimate, the targets and
//! waypoint ends the controller actually reached, and every physics step's [`Frame`] (block
//! pose, impedance target, stiffness, commanded wrench, contacts); then success, outcome and the
//! final insertion depth. A learn recording holds the demonstration, each CEM iteration's mean
//! skill with its candidates' and elites' scores, the refined skill and which one `learn` keeps.
//! A Lego recording holds a task's camera image and, per trial, where a tapping skill's taps
//! landed, which touched the part, the discs they press and which studs they pressed home.
//! A figure recording is a figure directory's `trace.json` (each sequence task by task: the
//! action each policy chose, the outcome, the running cost; the model's and the simulator's
//! success tables), checked against its `report.json`.
//! Same request, same JSON bytes.

use std::path::PathBuf;

use adl_data::fsutil::{read_json, read_to_string, write_json};
use adl_domain::{Domain, derive_seed};
use adl_eval::evaluation::{
    EvaluationConfig, EvaluationReport, EvaluationTrace, NamedSequenceTrace, display_name,
};
use adl_sim::{
    BlockInsertion, CemIteration, Frame, Outcome, Skill, StaticBox, Task, learn_traced,
    nominal_poses, rollout_recorded, static_boxes,
};
use anyhow::{Context, Result, bail, ensure};
use serde::Serialize;

use crate::domains::{BlockInsertionEntry, LegoEntry, Registered};
use crate::or_default;

/// Where the skill of a rollout recording comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum SkillSource {
    /// Learned on the recorded task with the request's seed (what `gen-data` would learn).
    Learn,
    /// A skill file: one skill as JSON, or a library file (`plan --save-library`) of one skill.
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

/// A pose: position (metres) and orientation (unit quaternion `[x, y, z, w]`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Pose {
    /// Position, metres.
    pub position: [f64; 3],
    /// Orientation, `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

/// The world of a task, the same in every recording kind.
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

/// One trial of a rollout recording.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Trial {
    /// Trial index.
    pub index: usize,
    /// The execution seed (its slot-estimate noise).
    pub execution_seed: u64,
    /// Estimated slot centre `(x, z)`, where the skill starts, metres.
    pub estimate: [f64; 2],
    /// The skill's poses if every waypoint were reached exactly, from the start above the
    /// estimate (`waypoints + 1` poses, the start first).
    pub nominal: Vec<Pose>,
    /// Final target of each executed waypoint (composed onto the pose actually reached).
    pub targets: Vec<[f64; 3]>,
    /// End-effector position at the end of each executed waypoint.
    pub waypoint_ends: Vec<[f64; 3]>,
    /// Whether the block was inserted.
    pub success: bool,
    /// How the rollout ended.
    pub outcome: Outcome,
    /// Block-bottom depth below the board top at the end, metres.
    pub depth: f64,
    /// Horizontal offset of the block from the slot centre at the end, metres.
    pub final_offset: f64,
    /// Physics steps run (= `frames.len()`).
    pub steps: u32,
    /// Every physics step, in order.
    pub frames: Vec<Frame>,
}

/// A rollout recording (`view rollout`).
#[derive(Clone, Debug, Serialize, PartialEq)]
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

/// A skill as a waypoint path.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SkillPath {
    /// The skill.
    pub skill: Skill,
    /// Its nominal poses from the start above the true slot.
    pub nominal: Vec<Pose>,
}

/// One CEM iteration of a learn recording.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Iteration {
    /// The mean skill the candidates were drawn around, as a path.
    pub mean: SkillPath,
    /// Every candidate's mean score.
    pub scores: Vec<f64>,
    /// The elites' scores, best first.
    pub elite_scores: Vec<f64>,
}

/// A learn recording (`view learn`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LearnRecording {
    /// `"learn"`.
    pub kind: &'static str,
    /// The task's world.
    pub world: World,
    /// The learning seed.
    pub seed: u64,
    /// The scripted demonstration.
    pub demonstration: SkillPath,
    /// The CEM iterations.
    pub iterations: Vec<Iteration>,
    /// The best candidate, refined.
    pub refined: SkillPath,
    /// Mean score and success rate of the demonstration and of the refined skill on the final
    /// comparison's noise draws.
    pub final_comparison: Option<[(f64, f64); 2]>,
    /// `refined` or `demonstration`: the skill `learn` returns.
    pub kept: &'static str,
}

fn load(scenes: &Option<PathBuf>) -> Result<BlockInsertion> {
    let entry = BlockInsertionEntry;
    let dir = or_default(scenes, entry.defaults().scenes);
    Ok(entry.load(&dir)?.0)
}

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

/// The end-effector's start above `(x, z)`: the block's bottom `start_height` above the board.
fn start(domain: &BlockInsertion, xz: [f64; 2]) -> [f64; 3] {
    [
        xz[0],
        domain.sim.start_height + adl_sim::scene::BLOCK_LENGTH,
        xz[1],
    ]
}

fn path(domain: &BlockInsertion, skill: &Skill, xz: [f64; 2]) -> Vec<Pose> {
    nominal_poses(skill, start(domain, xz))
        .into_iter()
        .map(|(position, rotation)| Pose { position, rotation })
        .collect()
}

/// A skill file: one skill, or a library file of exactly one skill.
fn read_skill(path: &std::path::Path) -> Result<Skill> {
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
            let train = self::task(&domain, id)?;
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
            let r = rollout_recorded(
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
                estimate: r.estimate,
                nominal: path(&domain, &skill, r.estimate),
                targets: r.targets,
                waypoint_ends: r.waypoint_ends,
                success: r.success,
                outcome: r.outcome,
                depth: r.depth,
                final_offset: r.final_offset,
                steps: r.steps,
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
    let as_path = |skill: &Skill| SkillPath {
        skill: skill.clone(),
        nominal: path(&domain, skill, task.slot),
    };
    let iteration = |it: &CemIteration| Iteration {
        mean: as_path(&it.mean),
        scores: it.scores.clone(),
        elite_scores: it.elite_scores.clone(),
    };
    let kept = if trace.skill == trace.refined && !trace.iterations.is_empty() {
        "refined"
    } else {
        "demonstration"
    };
    let recording = LearnRecording {
        kind: "learn",
        world: world(&domain, &task),
        seed: request.seed,
        demonstration: as_path(&trace.demonstration),
        iterations: trace.iterations.iter().map(iteration).collect(),
        refined: as_path(&trace.refined),
        final_comparison: trace.final_comparison,
        kept,
    };
    write_json(&request.out, &recording)?;
    Ok(recording)
}

/// `view figure`'s arguments.
#[derive(Clone, Debug)]
pub struct ViewFigureRequest {
    /// A directory written by `figure` (or `merge-figure`): its `trace.json` and `report.json`.
    pub dir: PathBuf,
    /// The JSON recording to write.
    pub out: PathBuf,
}

/// A figure recording (`view figure`): the figure's trace, checked against its report, with the
/// policies' display names.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FigureRecording {
    /// `"figure"`.
    pub kind: &'static str,
    /// The figure directory read.
    pub dir: String,
    /// The evaluation's settings.
    pub config: EvaluationConfig,
    /// Each policy of the trace with the name legends use (`adl` -> `ADL`), in the report's
    /// order.
    pub policies: Vec<(String, String)>,
    /// Each sequence task by task, with the model's and the measured success tables.
    pub sequences: Vec<NamedSequenceTrace>,
}

/// Read the trace of the figure in `request.dir`, check it against the figure's `report.json`
/// (the same settings; one trace per execution, each with a step per task, ending at the
/// execution's realised cost) and write the JSON recording to `request.out`.
pub fn view_figure(request: &ViewFigureRequest) -> Result<FigureRecording> {
    let dir = &request.dir;
    let trace_path = dir.join("trace.json");
    let report_path = dir.join("report.json");
    ensure!(
        report_path.is_file(),
        "{} holds no report.json: is it a finished `figure` directory?",
        dir.display()
    );
    ensure!(
        trace_path.is_file(),
        "{} holds no trace.json: run `figure` again (figures written before trace.json existed have none; a cost study has none)",
        dir.display()
    );
    let trace: EvaluationTrace = read_json(&trace_path)?;
    let report: EvaluationReport = read_json(&report_path)?;
    let mismatch = |what: String| {
        anyhow::anyhow!(
            "{} and {} are not of the same run: {what}",
            trace_path.display(),
            report_path.display()
        )
    };
    if trace.config != report.config {
        return Err(mismatch("their settings differ".into()));
    }
    let mut traced = 0;
    for seq in &trace.sequences {
        for t in &seq.executions {
            traced += 1;
            let e = report
                .executions
                .iter()
                .find(|e| {
                    e.sequence == seq.sequence
                        && e.pretrained == t.pretrained
                        && e.policy == t.policy
                })
                .ok_or_else(|| {
                    mismatch(format!(
                        "sequence {} at {} pre-trained with {} is not in the report",
                        seq.sequence, t.pretrained, t.policy
                    ))
                })?;
            let last = t.steps.last().map_or(0.0, |s| s.total);
            if t.steps.len() != trace.config.n_tasks || last != e.realised_cost {
                return Err(mismatch(format!(
                    "sequence {} at {} pre-trained with {}: {} steps ending at cost {last}, the report's realised cost is {}",
                    seq.sequence,
                    t.pretrained,
                    t.policy,
                    t.steps.len(),
                    e.realised_cost
                )));
            }
        }
    }
    if traced != report.executions.len() {
        return Err(mismatch(format!(
            "{traced} executions traced, {} reported",
            report.executions.len()
        )));
    }
    let mut policies: Vec<(String, String)> = Vec::new();
    for e in &report.executions {
        if !policies.iter().any(|(p, _)| *p == e.policy) {
            policies.push((e.policy.clone(), display_name(&e.policy)));
        }
    }
    let recording = FigureRecording {
        kind: "figure",
        dir: dir.display().to_string(),
        config: trace.config,
        policies,
        sequences: trace.sequences,
    };
    write_json(&request.out, &recording)?;
    Ok(recording)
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

/// One trial of a Lego recording: grasp-frame metres and the same points in image pixels
/// (`(column, row)`, the image's pose applied).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LegoTrial {
    /// Trial index.
    pub index: usize,
    /// The execution seed (its tap noise).
    pub execution_seed: u64,
    /// Where each tap landed, metres.
    pub taps_m: Vec<[f64; 2]>,
    /// The same, pixels.
    pub taps_px: Vec<[f64; 2]>,
    /// Whether each tap's pad touched the part.
    pub acting: Vec<bool>,
    /// The part's stud centres, metres.
    pub studs_m: Vec<[f64; 2]>,
    /// The same, pixels.
    pub studs_px: Vec<[f64; 2]>,
    /// Whether each stud was pressed home.
    pub pressed: Vec<bool>,
    /// Every stud pressed.
    pub success: bool,
}

/// A Lego recording (`view lego`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LegoRecording {
    /// `"lego"`.
    pub kind: &'static str,
    /// The task id.
    pub task: String,
    /// Its part.
    pub part: String,
    /// The image's pose.
    pub pose: adl_lego::Pose,
    /// Side of the square image, pixels.
    pub side: usize,
    /// The binarised image, row-major, 0 or 1.
    pub image: Vec<u8>,
    /// The part's component, row-major, 0 or 1.
    pub component: Vec<u8>,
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
            let e =
                adl_lego::skill::execute_detailed(&skill, part, &domain.config.tap, execution_seed);
            LegoTrial {
                index: k,
                execution_seed,
                taps_px: px(&e.taps_m),
                taps_m: e.taps_m,
                acting: e.acting,
                studs_px: px(&e.studs_m),
                studs_m: e.studs_m,
                pressed: e.pressed,
                success: e.success,
            }
        })
        .collect();
    let recording = LegoRecording {
        kind: "lego",
        task: domain.task_id(&task),
        part: part.name.clone(),
        pose,
        side: image.side,
        image: image.binary.iter().map(|&b| u8::from(b)).collect(),
        component: image.part.iter().map(|&b| u8::from(b)).collect(),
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

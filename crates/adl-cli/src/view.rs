//! `adl view rollout|learn|lego|figure`: flags in, `adl_commands::view` called (it writes the
//! JSON recording), a one-line summary per trial or iteration printed. `cargo xtask view` runs
//! these, then turns the JSON into a rerun `.rrd` file.

use std::path::PathBuf;

use adl_commands::view::{
    SkillSource, ViewFigureRequest, ViewLearnRequest, ViewLegoRequest, ViewRolloutRequest,
};
use anyhow::Result;

/// `adl view <what>`.
#[derive(clap::Subcommand)]
pub enum ViewCommand {
    /// Record rollouts of a skill on a block-insertion task (every physics step) as JSON.
    Rollout(RolloutArgs),
    /// Record a skill's learning (demonstration, each CEM iteration's mean, scores) as JSON.
    Learn(LearnArgs),
    /// Record a Lego tapping skill on a task's image (taps, the discs they press, studs) as JSON.
    Lego(LegoArgs),
    /// Record a figure's sequences (each policy's actions, outcomes, running cost; predicted
    /// and measured success tables) from its directory's trace.json as JSON.
    Figure(FigureArgs),
}

/// Arguments of `adl view figure`.
#[derive(clap::Args)]
pub struct FigureArgs {
    /// A directory written by `figure` or `merge-figure` (its trace.json and report.json);
    /// `figure`'s default output directory unless given.
    #[arg(long, default_value = "out/figure")]
    dir: PathBuf,
    /// The JSON recording to write.
    #[arg(long)]
    out: PathBuf,
}

/// Arguments of `adl view lego`.
#[derive(clap::Args)]
pub struct LegoArgs {
    /// Task id, `<part>#<image>`, e.g. l-6x6#3.
    #[arg(long)]
    task: String,
    /// The skill: `learn` (learned on the task), `pretrained:<task id>` (learned on another
    /// task), or a JSON file of one Lego skill.
    #[arg(long, default_value = "learn")]
    skill: String,
    /// Seed of learning and of the trials' tap noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Trials (tap-noise draws).
    #[arg(long, default_value_t = 1)]
    trials: usize,
    /// Directory of the part files (*.toml).
    #[arg(long, default_value = "scenes/lego")]
    parts: PathBuf,
    /// The JSON recording to write.
    #[arg(long)]
    out: PathBuf,
}

/// Arguments of `adl view rollout`.
#[derive(clap::Args)]
pub struct RolloutArgs {
    /// Task id, `<scene>@<x>,<z>` (metres), e.g. env2@0.0734,-0.0412.
    #[arg(long)]
    task: String,
    /// The skill: `learn` (learned on the task), `pretrained:<task id>` (learned on another
    /// task), or a JSON file of one skill (or a library file of one skill).
    #[arg(long, default_value = "learn")]
    skill: String,
    /// Seed of learning and of the trials' slot-estimate noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Trials (noise draws), each a rollout of its own.
    #[arg(long, default_value_t = 1)]
    trials: usize,
    /// Directory of the scene files (*.toml).
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// The JSON recording to write.
    #[arg(long)]
    out: PathBuf,
}

/// Arguments of `adl view learn`.
#[derive(clap::Args)]
pub struct LearnArgs {
    /// Task id, `<scene>@<x>,<z>` (metres).
    #[arg(long)]
    task: String,
    /// Learning seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Directory of the scene files (*.toml).
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// The JSON recording to write.
    #[arg(long)]
    out: PathBuf,
}

/// Run `adl view <what>`.
pub fn run(command: ViewCommand) -> Result<()> {
    match command {
        ViewCommand::Rollout(a) => {
            let r = adl_commands::view::view_rollout(&ViewRolloutRequest {
                scenes: Some(a.scenes),
                task: a.task,
                skill: SkillSource::parse(&a.skill),
                seed: a.seed,
                trials: a.trials,
                out: a.out.clone(),
            })?;
            println!(
                "{} ({}), skill {} ({}): {} trial(s) in {}",
                r.world.task,
                r.world.family,
                r.skill.id,
                r.skill_source,
                r.trials.len(),
                a.out.display()
            );
            for t in &r.trials {
                println!(
                    "  trial {}: {:?}, depth {:.1} mm, offset {:.1} mm, {} steps",
                    t.index,
                    t.rollout.outcome,
                    t.rollout.depth * 1e3,
                    t.rollout.final_offset * 1e3,
                    t.rollout.steps
                );
            }
        }
        ViewCommand::Learn(a) => {
            let r = adl_commands::view::view_learn(&ViewLearnRequest {
                scenes: Some(a.scenes),
                task: a.task,
                seed: a.seed,
                out: a.out.clone(),
            })?;
            println!(
                "{} ({}): {} CEM iteration(s), kept the {} skill, in {}",
                r.world.task,
                r.world.family,
                r.trace.iterations.len(),
                r.kept(),
                a.out.display()
            );
            for (k, it) in r.trace.iterations.iter().enumerate() {
                let best = it.elite_scores.first().copied().unwrap_or(f64::NAN);
                println!("  iteration {k}: best score {best:.3}");
            }
        }
        ViewCommand::Lego(a) => {
            let r = adl_commands::view::view_lego(&ViewLegoRequest {
                parts: Some(a.parts),
                task: a.task,
                skill: SkillSource::parse(&a.skill),
                seed: a.seed,
                trials: a.trials,
                out: a.out.clone(),
            })?;
            println!(
                "{} ({} taps, {}): {} trial(s) in {}",
                r.task,
                r.skill.taps.len(),
                r.skill_source,
                r.trials.len(),
                a.out.display()
            );
            for t in &r.trials {
                let e = &t.execution;
                let pressed = e.pressed.iter().filter(|&&p| p).count();
                let acting = e.acting.iter().filter(|&&p| p).count();
                println!(
                    "  trial {}: {}, {pressed} of {} studs pressed, {acting} of {} taps acting",
                    t.index,
                    if e.success { "success" } else { "failure" },
                    e.pressed.len(),
                    e.acting.len()
                );
            }
        }
        ViewCommand::Figure(a) => {
            let r = adl_commands::view::view_figure(&ViewFigureRequest {
                dir: a.dir,
                out: a.out.clone(),
            })?;
            let executions: usize = r.sequences.iter().map(|s| s.executions.len()).sum();
            println!(
                "{} sequence(s) of {} tasks, {} pre-trained level(s), {} policies: {executions} executions in {}",
                r.sequences.len(),
                r.config.n_tasks,
                r.config.pretrained_levels.len(),
                r.policies.len(),
                a.out.display()
            );
        }
    }
    Ok(())
}

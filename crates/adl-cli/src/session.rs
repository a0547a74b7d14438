//! `adl session`: a planning session a robot controller drives over JSON lines on stdin and
//! stdout (the protocol is in `adl_commands::session`): flags in, the session opened (or
//! resumed from `--state`), each line answered by `adl_commands::session::answer`.

use std::io::{BufRead, Write};
use std::path::PathBuf;

use adl_commands::session::{SessionRequest, SessionSource};
use adl_planner::Costs;
use anyhow::{Context, Result};

use crate::flags::{DomainArg, per_domain};

/// Flags of `adl session`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["problem", "tasks_file"])))]
pub struct Args {
    /// Problem file (JSON) to plan
    #[arg(long)]
    problem: Option<PathBuf>,
    /// Tasks given by feature vectors (the task-list format of `plan --tasks-file`)
    #[arg(long)]
    tasks_file: Option<PathBuf>,
    /// With --tasks-file: the feature vectors of the tasks the library's skills were learned on
    #[arg(long, requires = "tasks_file")]
    library: Option<PathBuf>,
    /// With --tasks-file: the precondition model directory
    #[arg(long, requires = "tasks_file", help = format!("With --tasks-file: the precondition model directory {}", per_domain(|d| d.model.into())))]
    model: Option<PathBuf>,
    /// The domain whose default model --tasks-file uses
    #[command(flatten)]
    domain: DomainArg,
    /// Costs rob,hum,fail,demo of every task [default: the file's own, else the paper's
    /// 10,100,100,200]
    #[arg(long)]
    costs: Option<Costs>,
    /// adl or adl-free-order (planned once, then followed), adl-replan or
    /// adl-replan-free-order (the remaining tasks planned again after every outcome)
    #[arg(long, default_value = "adl-replan")]
    policy: String,
    /// Keep the model's predictions: outcomes do not update the success estimates
    #[arg(long)]
    no_update: bool,
    /// HiGHS time limit per plan, seconds
    #[arg(long)]
    time_limit: Option<f64>,
    /// HiGHS relative MIP gap at which to stop (0 = prove optimality)
    #[arg(long, default_value_t = 0.0)]
    gap: f64,
    /// Keep the session in this file, written after every line that changes it; an existing
    /// file is resumed
    #[arg(long)]
    state: Option<PathBuf>,
    /// With --tasks-file: append every act's outcome to this CSV (the skill's and the task's
    /// features, the outcome; created when missing), the file `train --base MODEL --pairs`
    /// patches a model with
    #[arg(long)]
    record: Option<PathBuf>,
}

/// Run `adl session`: answer every line of stdin until it ends.
pub fn run(args: Args) -> Result<()> {
    let source = match (args.problem, args.tasks_file) {
        (Some(p), _) => SessionSource::Problem(p),
        (None, Some(tasks)) => SessionSource::Features {
            tasks,
            library: args.library,
        },
        (None, None) => unreachable!("clap requires a source"),
    };
    let request = SessionRequest {
        source,
        model: args.model,
        domain: args.domain.name,
        costs: args.costs,
        policy: args.policy,
        update: !args.no_update,
        time_limit: args.time_limit,
        gap: args.gap,
        state: args.state,
        record: args.record,
    };
    let _lock = adl_commands::session::lock_state(&request)?;
    let mut session = adl_commands::session::open(&request)?;
    let recorder = adl_commands::session::recorder(&request)?;
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for (k, line) in stdin.lock().lines().enumerate() {
        let line = line.context("cannot read stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let (answer, changed) =
            adl_commands::session::answer(&mut session, &line, k + 1, recorder.as_ref());
        if changed && let Some(path) = &request.state {
            adl_commands::session::save(&session, path)?;
        }
        writeln!(out, "{answer}").context("cannot write stdout")?;
        out.flush().context("cannot write stdout")?;
    }
    Ok(())
}

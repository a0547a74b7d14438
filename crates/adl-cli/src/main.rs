//! The `adl` command line: each command parses its flags into a request of `adl-commands`,
//! calls its one function and prints the report (tables or `--json`). Run it through
//! `cargo xtask <command>`, which checks build prerequisites first and always runs optimised
//! code.
//!
//! Errors are printed on one line to stderr (`error: ...`) with a non-zero exit code.
//!
//! One file per command (or family of commands); what several share is in `flags` (`--domain`,
//! help texts showing a default defined in `adl-commands`), `slurm` (the Slurm flags,
//! `--shard`) and `progress` (the bars). No two files import each other: only this root names
//! the commands' files.

use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::{Parser, Subcommand};

mod figure;
mod flags;
mod gen_data;
mod learning_curve;
mod outcomes;
mod plan;
mod progress;
mod session;
mod sim_report;
mod slurm;
mod train;
mod view;

/// Act, Delegate or Learn: plan which tasks a robot should act on, delegate to a human, or learn
/// from a demonstration.
#[derive(Parser)]
#[command(name = "adl", version, about, long_about = None, arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a task sequence from a problem file (costs, success probabilities, transfer table).
    Plan(plan::Args),
    /// Benchmark the planner: ADL MIP and exact search solve times on random instances.
    BenchPlan(plan::BenchArgs),
    /// Learn skills for sampled block-insertion tasks, run every skill on every task, report.
    SimReport(sim_report::Args),
    /// Benchmark simulator rollouts (milliseconds per rollout, steps per second).
    BenchSim(sim_report::BenchArgs),
    /// Algorithm 1: write labelled (train task, test task) pairs for the precondition model.
    GenData(gen_data::Args),
    /// Join the shards of a sharded `gen-data` run into one data set.
    Merge(gen_data::MergeArgs),
    /// Join the shards of a sharded `figure` run and draw the figure.
    MergeFigure(figure::MergeArgs),
    /// Scripts for a Slurm cluster (`slurm gen-data`, `slurm figure`: the command as a job array
    /// plus a merge job).
    #[command(subcommand)]
    Slurm(SlurmCommand),
    /// Train the precondition model on a gen-data output directory.
    Train(train::Args),
    /// Benchmark precondition model training time and inference throughput.
    BenchTrain(train::BenchArgs),
    /// Reproduce the paper's figure: total cost against pre-trained skills, plans executed in
    /// the simulator.
    Figure(figure::Args),
    /// Algorithm 1 at growing budgets of labelled rollouts: a model trained on each, measured
    /// on a held-out data set, and ADL's figure cost against the oracle (CSV and chart).
    LearningCurve(learning_curve::Args),
    /// A figure's executed acts (its trace.json) as a CSV of outcomes, the file
    /// `train --base MODEL --pairs` patches a model with.
    Outcomes(outcomes::Args),
    /// A planning session a robot drives over JSON lines (stdin, stdout): the next decision,
    /// its outcome, re-planned after every outcome.
    Session(session::Args),
    /// Recordings for the rerun viewer, as JSON (`cargo xtask view` writes the `.rrd`).
    #[command(subcommand)]
    View(view::ViewCommand),
}

/// `adl slurm <job>`: scripts for a Slurm cluster.
#[derive(Subcommand)]
enum SlurmCommand {
    /// Write (and with --submit, submit) the sbatch scripts of a sharded gen-data run: an array
    /// of K shard jobs and a merge job that runs once all of them succeeded
    GenData(gen_data::SlurmArgs),
    /// Write (and with --submit, submit) the sbatch scripts of a sharded figure run: an array
    /// of K jobs, each evaluating every K-th sequence, and a merge job that draws the figure
    /// (the same files, byte for byte, as one machine's `figure`)
    Figure(figure::SlurmFigureArgs),
}

/// Output cut short by a reader that went away (`adl plan --json | head`): stop quietly with
/// the status a Unix tool killed by SIGPIPE has (141), as `cat` or `grep` would, instead of
/// the panic `println!` raises when stdout is a closed pipe. Every other panic is reported as
/// before.
fn stop_quietly_on_a_closed_pipe() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        report(info);
    }));
}

fn main() -> ExitCode {
    stop_quietly_on_a_closed_pipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help, --version, and the help shown when no command is given
        Err(err)
            if !err.use_stderr()
                || err.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand =>
        {
            err.exit()
        }
        Err(err) => {
            // clap's usage errors span several lines; keep the project's one-line errors.
            let text = err.render().to_string();
            eprintln!("{}", text.lines().next().unwrap_or("error: bad arguments"));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Plan(args) => plan::run(args),
        Command::BenchPlan(args) => plan::bench(args),
        Command::SimReport(args) => sim_report::run(args),
        Command::BenchSim(args) => sim_report::bench(args),
        Command::GenData(args) => gen_data::run(args),
        Command::Merge(args) => gen_data::merge(args),
        Command::MergeFigure(args) => figure::merge(args),
        Command::Slurm(SlurmCommand::GenData(args)) => gen_data::slurm(args),
        Command::Slurm(SlurmCommand::Figure(args)) => figure::slurm(args),
        Command::Train(args) => train::run(args),
        Command::BenchTrain(args) => train::bench(args),
        Command::Figure(args) => figure::run(args),
        Command::LearningCurve(args) => learning_curve::run(args),
        Command::Outcomes(args) => outcomes::run(args),
        Command::Session(args) => session::run(args),
        Command::View(command) => view::run(command),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

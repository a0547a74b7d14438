//! `adl learning-curve`: flags in, `adl_commands::learning_curve` called, the curve printed.

use std::path::PathBuf;

use adl_commands::learning_curve::{
    BudgetSpec, DEFAULT_BUDGETS, DEFAULT_HELD_OUT, DEFAULT_HELD_OUT_SEED, DEFAULT_OUT,
    DEFAULT_SEQUENCES, LearningCurveRequest, parse_budgets,
};
use anyhow::Result;

use crate::flags::DomainArg;
use crate::progress::Phases;

/// Flags of `adl learning-curve`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    domain: DomainArg,
    /// Budgets of labelled rollouts, comma-separated, each NxMxT: gen-data with n = N skills,
    /// m = M test tasks and T trials per pair (N M T rollouts); or NxMxT@R: active gen-data
    /// on that grid (--acquire R: R rollouts, chosen by the model); the largest is uniform
    #[arg(long, default_value = DEFAULT_BUDGETS, value_parser = parse_budgets)]
    budgets: std::vec::Vec<BudgetSpec>,
    /// Batches of each active budget (gen-data's --batches)
    #[arg(long, default_value_t = adl_data::acquire::DEFAULT_BATCHES)]
    batches: usize,
    /// gen-data's seed of every budget (a budget's skills are then the first N of the largest
    /// budget's, its test tasks the first M, its trials the first T)
    #[arg(long, default_value_t = adl_commands::gen_data::SEED)]
    seed: u64,
    /// Size NxMxT of the held-out data set the models are measured on (gen-data with its own
    /// seed: skills and test tasks no budget has)
    #[arg(long, default_value = DEFAULT_HELD_OUT)]
    held_out: BudgetSpec,
    /// gen-data's seed of the held-out data set (must differ from --seed)
    #[arg(long, default_value_t = DEFAULT_HELD_OUT_SEED)]
    held_out_seed: u64,
    /// Task sequences of each budget's figure run (the same sequences for every budget)
    #[arg(long, default_value_t = DEFAULT_SEQUENCES)]
    sequences: usize,
    /// Numbers of pre-trained skills of the figure runs, comma-separated [default: the
    /// figure's]
    #[arg(long, value_delimiter = ',')]
    pretrained: Option<Vec<usize>>,
    /// Base seed of the figure runs [default: the figure's]
    #[arg(long)]
    figure_seed: Option<u64>,
    /// Small smoke figure runs (the figure's --quick), for tests
    #[arg(long)]
    quick: bool,
    /// Training seed [default: train's]
    #[arg(long)]
    train_seed: Option<u64>,
    /// Training's maximum epochs [default: train's]
    #[arg(long)]
    epochs: Option<usize>,
    /// Ensemble members of each model [default: train's]
    #[arg(long)]
    ensemble: Option<usize>,
    /// Directory of the domain's files (*.toml) [default: the domain's]
    #[arg(long)]
    scenes: Option<PathBuf>,
    /// Output directory (rerunning the same command into it resumes: finished data, models
    /// and figures are kept)
    #[arg(long, default_value = DEFAULT_OUT)]
    out: PathBuf,
    /// Worker threads (default: one per core); results do not depend on it
    #[arg(long)]
    threads: Option<usize>,
    /// Print the rows as JSON instead of a table
    #[arg(long)]
    json: bool,
}

/// Run `adl learning-curve`.
pub fn run(args: Args) -> Result<()> {
    let request = LearningCurveRequest {
        domain: args.domain.name,
        budgets: args.budgets,
        batches: args.batches,
        seed: Some(args.seed),
        held_out: args.held_out,
        held_out_seed: args.held_out_seed,
        sequences: args.sequences,
        pretrained: args.pretrained,
        figure_seed: args.figure_seed,
        quick: args.quick,
        train_seed: args.train_seed,
        epochs: args.epochs,
        ensemble: args.ensemble,
        scenes: args.scenes,
        out: Some(args.out),
        threads: args.threads,
    };
    let bars = Phases::new("learning-curve: ");
    let report = adl_commands::learning_curve::learning_curve(&request, &|phase, done, total| {
        bars.report(phase, done, total)
    });
    bars.finish();
    let report = report?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report.rows)?);
        return Ok(());
    }
    println!(
        "{:>14} {:>9} {:>10}  {:>8} {:>7} {:>6}  {:>24} {:>24}",
        "budget", "rollouts", "pretrained", "AUC", "Brier", "ECE", "ADL - oracle", "ADL - largest"
    );
    let interval = |i: &adl_eval::learning_curve::Interval| {
        format!("{:+7.1} [{:+7.1}, {:+7.1}]", i.mean, i.low, i.high)
    };
    for r in &report.rows {
        println!(
            "{:>14} {:>9} {:>10}  {:>8.3} {:>7.4} {:>6.3}  {:>24} {:>24}",
            r.budget,
            r.rollouts,
            r.pretrained,
            r.auc,
            r.brier_rate,
            r.ece,
            interval(&r.adl_minus_oracle),
            interval(&r.adl_minus_largest)
        );
    }
    println!(
        "AUC, Brier (on rates) and ECE on the held-out data set, skills described; costs paired by sequence ({} stages run, {} kept from an earlier run)",
        report.ran, report.kept
    );
    match (report.smallest_within_paired, report.smallest_within) {
        (Some(paired), Some(loose)) => {
            println!(
                "uniform: from {paired} rollouts on, ADL's paired difference to the largest budget holds 0 at every level (no difference beyond noise)"
            );
            println!(
                "uniform: from {loose} rollouts on, ADL's mean cost is within the largest budget's 95 % interval at every level (the sequences' spread: looser)"
            );
        }
        _ => println!("no budget's curve"),
    }
    if report
        .rows
        .iter()
        .any(|r| r.sampling == adl_eval::learning_curve::ACTIVE)
    {
        let from = |r: Option<u64>| {
            r.map_or("no active budget".to_string(), |r| {
                format!("from {r} rollouts on")
            })
        };
        println!(
            "active: {}, the paired difference to the largest budget holds 0 at every level; {}, within its 95 % interval",
            from(report.active_smallest_within_paired),
            from(report.active_smallest_within)
        );
    }
    println!(
        "wrote {}/learning-curve.csv, .json, .svg, .png",
        report.out.display()
    );
    Ok(())
}

//! `adl figure`: reproduce the paper's block-insertion figure (total cost of a task sequence
//! against the number of pre-trained skills) with plans executed in the simulator.

use std::path::PathBuf;

use adl_pipeline::evaluation::EvaluationConfig;
use adl_planner::Costs;
use anyhow::{Context, Result, ensure};

/// Flags of `adl figure`.
#[derive(clap::Args)]
pub struct Args {
    /// Numbers of pre-trained skills to compare, comma-separated
    #[arg(long, default_value = "0,2,4,6,8,10", value_delimiter = ',')]
    pretrained: Vec<usize>,
    /// Random task sequences averaged per point (30: the paired 95 % intervals are about half
    /// as wide as with 10, and the whole command stays within 10 minutes on 2 cores)
    #[arg(long, default_value_t = 30)]
    sequences: usize,
    /// Tasks per sequence
    #[arg(long, default_value_t = 20)]
    tasks: usize,
    /// Costs rob,hum,fail,demo (the paper's figure uses 10,100,100,200)
    #[arg(long, default_value = "10,100,100,200")]
    costs: String,
    /// Policies to compare, comma-separated (adl, ad, cba:THETA, alm, delegate, exact, and
    /// adl-oracle: ADL planned on success rates measured in the simulator)
    #[arg(
        long,
        default_value = "adl,ad,cba:0.5,cba:0.2,alm,adl-oracle",
        value_delimiter = ','
    )]
    policies: Vec<String>,
    /// Rollouts per (skill, task) pair that measure adl-oracle's success probabilities
    #[arg(long, default_value_t = 20)]
    oracle_rollouts: usize,
    /// Base seed
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Precondition model directory
    #[arg(long, default_value = "models/precond")]
    model: PathBuf,
    /// Directory of scene files (`*.toml`)
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// Output directory (figure.svg, figure.png, figure.csv, report.json)
    #[arg(long, default_value = "out/figure")]
    out: PathBuf,
    /// Print the figure's data as JSON instead of a table
    #[arg(long)]
    json: bool,
}

pub(crate) fn parse_costs(text: &str) -> Result<Costs> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .with_context(|| format!("--costs: {v:?} is not a number"))
        })
        .collect::<Result<_>>()?;
    ensure!(
        values.len() == 4,
        "--costs needs 4 values rob,hum,fail,demo, got {}",
        values.len()
    );
    for (name, v) in ["rob", "hum", "fail", "demo"].iter().zip(&values) {
        ensure!(
            v.is_finite() && *v >= 0.0,
            "--costs: {name} = {v} must be a finite non-negative number"
        );
    }
    Ok(Costs {
        rob: values[0],
        hum: values[1],
        fail: values[2],
        demo: values[3],
    })
}

/// Run `adl figure`.
pub fn run(args: Args) -> Result<()> {
    let config = EvaluationConfig {
        pretrained_levels: args.pretrained,
        sequences: args.sequences,
        n_tasks: args.tasks,
        costs: parse_costs(&args.costs)?,
        policies: args.policies,
        oracle_rollouts: args.oracle_rollouts,
        seed: args.seed,
    };
    let report = adl_pipeline::domains::block_insertion_figure(
        &args.scenes,
        &args.model,
        &config,
        &args.out,
    )?;
    if args.json {
        println!("{}", serde_json::to_string(&report.points)?);
        return Ok(());
    }
    println!(
        "mean realised cost of {} tasks over {} sequences [95 % CI]; paired difference to ADL on the same sequences [95 % CI]; demos / delegations / failures per sequence",
        config.n_tasks, config.sequences
    );
    println!(
        "{:>10}  {:<13} {:>22} {:>24} {:>9} {:>6} {:>6} {:>6}",
        "pretrained",
        "policy",
        "cost [95% CI]",
        "minus ADL [95% CI]",
        "expected",
        "demos",
        "deleg.",
        "fails"
    );
    for p in &report.points {
        let diff = match (p.diff_vs_adl, p.diff_ci95_low, p.diff_ci95_high) {
            (Some(d), Some(lo), Some(hi)) => format!("{d:+7.1} [{lo:+7.1}, {hi:+7.1}]"),
            _ => "-".to_string(),
        };
        println!(
            "{:>10}  {:<13} {:>7.1} [{:>6.1}, {:>6.1}] {:>24} {:>9.1} {:>6.1} {:>6.1} {:>6.1}",
            p.pretrained,
            adl_pipeline::evaluation::display_name(&p.policy),
            p.mean_cost,
            p.ci95_low,
            p.ci95_high,
            diff,
            p.mean_expected_cost,
            p.mean_demos,
            p.mean_delegations,
            p.mean_failures
        );
    }
    println!(
        "wrote {}/figure.svg, figure.png, figure.csv, report.json",
        args.out.display()
    );
    Ok(())
}

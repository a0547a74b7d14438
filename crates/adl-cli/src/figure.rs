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
    /// Random task sequences averaged per point
    #[arg(long, default_value_t = 10)]
    sequences: usize,
    /// Tasks per sequence
    #[arg(long, default_value_t = 20)]
    tasks: usize,
    /// Costs rob,hum,fail,demo (the paper's figure uses 10,100,100,200)
    #[arg(long, default_value = "10,100,100,200")]
    costs: String,
    /// Policies to compare, comma-separated (adl, ad, cba:THETA, alm, delegate, exact)
    #[arg(
        long,
        default_value = "adl,ad,cba:0.5,cba:0.2,alm",
        value_delimiter = ','
    )]
    policies: Vec<String>,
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
        "mean realised cost of {} tasks over {} sequences (± standard error); demos / delegations / failures per sequence",
        config.n_tasks, config.sequences
    );
    println!(
        "{:>10}  {:<9} {:>16} {:>10} {:>7} {:>7} {:>7}",
        "pretrained", "policy", "cost", "expected", "demos", "deleg.", "fails"
    );
    for p in &report.points {
        println!(
            "{:>10}  {:<9} {:>9.1} ± {:<5.1} {:>9.1} {:>7.1} {:>7.1} {:>7.1}",
            p.pretrained,
            p.policy,
            p.mean_cost,
            p.sem_cost,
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

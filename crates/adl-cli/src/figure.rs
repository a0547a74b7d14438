//! `adl figure`: reproduce the paper's block-insertion figure (total cost of a task sequence
//! against the number of pre-trained skills) with plans executed in the simulator, or with
//! `--domain lego` its Lego bar plot (plans executed in the coverage simulation).

use std::path::PathBuf;

use adl_pipeline::evaluation::EvaluationConfig;
use adl_planner::Costs;
use anyhow::{Context, Result, bail, ensure};

use crate::DomainArg;

/// Flags of `adl figure`.
#[derive(clap::Args)]
pub struct Args {
    /// Task domain: block-insertion (the line plot against pre-trained skills) or lego (the
    /// paper's bar plot: 10 sets of 10 tasks from the ground set, an empty library)
    #[arg(long, value_enum, default_value_t = DomainArg::BlockInsertion)]
    domain: DomainArg,
    /// Numbers of pre-trained skills to compare, comma-separated [default: 0,2,4,6,8,10; lego:
    /// 0]
    #[arg(long, value_delimiter = ',')]
    pretrained: Option<Vec<usize>>,
    /// Random task sequences averaged per point (14 keeps the whole command, the oracle's
    /// measurements included, within 10 minutes on 2 cores; without adl-oracle in --policies,
    /// 30 sequences take about 5 minutes) [default: 14; lego: 10]
    #[arg(long)]
    sequences: Option<usize>,
    /// Tasks per sequence [default: 20; lego: 10]
    #[arg(long)]
    tasks: Option<usize>,
    /// Costs rob,hum,fail,demo (the paper's figure uses 10,100,100,200)
    #[arg(long, default_value = "10,100,100,200")]
    costs: String,
    /// Policies to compare, comma-separated (adl, ad, cba:THETA, alm, delegate, exact, and
    /// adl-oracle: ADL planned on success rates measured in the simulator; adl-free-order: ADL
    /// choosing the order of the tasks too; greedy and greedy-free-order: the facility-location
    /// greedy)
    #[arg(
        long,
        default_value = "adl,ad,cba:0.5,cba:0.2,alm,adl-oracle",
        value_delimiter = ','
    )]
    policies: Vec<String>,
    /// Rollouts per (skill, task) pair that measure adl-oracle's success probabilities
    #[arg(long, default_value_t = 20)]
    oracle_rollouts: usize,
    /// A small smoke run for tests: 2 sequences of 6 tasks, levels 0 and 3, 4 oracle rollouts
    /// (lego: 2 sequences of 5 tasks, level 0) (overrides --sequences, --tasks, --pretrained and --oracle-rollouts)
    #[arg(long)]
    quick: bool,
    /// The paper's cost study instead of the figure: the same evaluation under c_demo in
    /// {100, 200, 400} and c_hum in {50, 100, 200} (others at the paper's values), sequences
    /// and skills shared, drawn as small multiples (costs.svg, costs.png, costs.csv and
    /// costs.json in --out); --costs is ignored
    #[arg(long)]
    cost_sweep: bool,
    /// CBA thresholds to grid-search, comma-separated (e.g. 0.1,0.2,...,0.9): CBA is run with
    /// each on the same sequences, and the table names the best (written to cba-grid.csv)
    #[arg(long, value_delimiter = ',')]
    cba_grid: Vec<f64>,
    /// Base seed
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Precondition model directory [default: models/precond; lego: models/precond-lego]
    #[arg(long)]
    model: Option<PathBuf>,
    /// Directory of scene files (`*.toml`) [default: scenes; lego: scenes/lego, part files]
    #[arg(long)]
    scenes: Option<PathBuf>,
    /// Output directory (figure.svg, figure.png, figure.csv, report.json) [default:
    /// out/figure; lego: out/figure-lego]
    #[arg(long)]
    out: Option<PathBuf>,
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
    use adl_pipeline::domains as d;
    let lego = args.domain == DomainArg::Lego;
    let (levels, n_seq, n_tasks, model, scenes, out) = if lego {
        let c = d::lego_figure_config();
        (
            c.pretrained_levels,
            c.sequences,
            c.n_tasks,
            d::DEFAULT_LEGO_MODEL_DIR,
            d::DEFAULT_LEGO_PARTS_DIR,
            d::DEFAULT_LEGO_FIGURE_DIR,
        )
    } else {
        (
            vec![0, 2, 4, 6, 8, 10],
            14,
            20,
            "models/precond",
            "scenes",
            "out/figure",
        )
    };
    let model = args.model.clone().unwrap_or_else(|| PathBuf::from(model));
    let scenes = args.scenes.clone().unwrap_or_else(|| PathBuf::from(scenes));
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(out));
    let (pretrained, sequences, tasks, oracle_rollouts) = if args.quick {
        if lego {
            (vec![0], 2, 5, 4)
        } else {
            (vec![0, 3], 2, 6, 4)
        }
    } else {
        (
            args.pretrained.clone().unwrap_or(levels),
            args.sequences.unwrap_or(n_seq),
            args.tasks.unwrap_or(n_tasks),
            args.oracle_rollouts,
        )
    };
    let config = EvaluationConfig {
        pretrained_levels: pretrained,
        sequences,
        n_tasks: tasks,
        costs: parse_costs(&args.costs)?,
        policies: args.policies,
        oracle_rollouts,
        cba_grid: args.cba_grid,
        seed: args.seed,
    };
    if lego {
        if args.cost_sweep {
            bail!("--cost-sweep is for block insertion only");
        }
        let report = d::lego_figure(&scenes, &model, &config, &out)?;
        return print_report(&report, &out, args.json);
    }
    if args.cost_sweep {
        let reports =
            adl_pipeline::domains::block_insertion_cost_sweep(&scenes, &model, &config, &out)?;
        if args.json {
            println!("{}", serde_json::to_string(&reports)?);
            return Ok(());
        }
        for r in &reports {
            println!(
                "costs: {}",
                adl_pipeline::evaluation::costs_title(&r.config.costs)
            );
            print_table(r);
            println!();
        }
        println!(
            "wrote {}/costs.svg, costs.png, costs.csv, costs.json",
            out.display()
        );
        return Ok(());
    }
    let report = adl_pipeline::domains::block_insertion_figure(&scenes, &model, &config, &out)?;
    print_report(&report, &out, args.json)
}

/// Print a figure's report: its points as JSON, or the table, the CBA grid and what was written.
fn print_report(
    report: &adl_pipeline::evaluation::EvaluationReport,
    out: &std::path::Path,
    json: bool,
) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string(&report.points)?);
        return Ok(());
    }
    print_table(report);
    print_cba_grid(report);
    println!(
        "wrote {}/figure.svg, figure.png, figure.csv, report.json{}",
        out.display(),
        if report.cba_grid.is_some() {
            ", cba-grid.csv"
        } else {
            ""
        }
    );
    Ok(())
}

/// The figure's table: each policy's mean cost with its 95 % interval, its paired difference to
/// ADL, the expected cost and the action counts, level by level.
fn print_table(report: &adl_pipeline::evaluation::EvaluationReport) {
    println!(
        "mean realised cost of {} tasks over {} sequences [95 % CI]; paired difference to ADL on the same sequences [95 % CI]; demos / delegations / failures per sequence",
        report.config.n_tasks, report.config.sequences
    );
    println!(
        "{:>10}  {:<19} {:>22} {:>24} {:>9} {:>6} {:>6} {:>6}",
        "pretrained",
        "policy",
        "cost [95% CI]",
        "minus ADL [95% CI]",
        "expected",
        "demos",
        "deleg.",
        "fails"
    );
    for p in report
        .points
        .iter()
        .filter(|p| report.config.policies.contains(&p.policy))
    {
        let diff = match (p.diff_vs_adl, p.diff_ci95_low, p.diff_ci95_high) {
            (Some(d), Some(lo), Some(hi)) => format!("{d:+7.1} [{lo:+7.1}, {hi:+7.1}]"),
            _ => "-".to_string(),
        };
        println!(
            "{:>10}  {:<19} {:>7.1} [{:>6.1}, {:>6.1}] {:>24} {:>9.1} {:>6.1} {:>6.1} {:>6.1}",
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
}

/// The CBA threshold grid's table, when the evaluation ran one.
fn print_cba_grid(report: &adl_pipeline::evaluation::EvaluationReport) {
    if let Some(grid) = &report.cba_grid {
        println!();
        println!("CBA threshold grid: mean realised cost by number of pre-trained skills");
        let mut head = format!("{:>6}", "theta");
        for l in &grid.levels {
            head.push_str(&format!(" {l:>8}"));
        }
        println!("{head} {:>9}", "mean");
        for (theta, row) in grid.thetas.iter().zip(&grid.mean_cost) {
            let mut line = format!("{theta:>6}");
            for c in row {
                line.push_str(&format!(" {c:>8.1}"));
            }
            println!(
                "{line} {:>9.1}",
                row.iter().sum::<f64>() / row.len().max(1) as f64
            );
        }
        let per_level: Vec<String> = grid
            .levels
            .iter()
            .zip(&grid.best_theta_per_level)
            .map(|(l, t)| format!("{l}: {t}"))
            .collect();
        println!(
            "best threshold over all levels: {} (per level: {})",
            grid.best_theta,
            per_level.join(", ")
        );
    }
}

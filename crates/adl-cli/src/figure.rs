//! `adl figure`: flags in, `adl_commands::figure` called (plans from the model executed in the
//! domain's simulator), the table printed.

use std::path::PathBuf;

use adl_commands::figure::{FigureReport, FigureRequest, SlurmFigureRequest};
use adl_commands::gen_data::ShardSpec;
use adl_eval::evaluation::{
    EvaluationReport, ORACLE, ORACLE_FULL, costs_title, display_name, paired,
};
use adl_planner::Costs;
use anyhow::Result;

use crate::gen_data::{SlurmFlags, parse_shard, print_slurm};
use crate::progress::Phases;
use crate::{DomainArg, per_domain};

/// The flags that define a figure run (shared by `figure` and `slurm figure`).
#[derive(clap::Args)]
pub struct FigureFlags {
    /// Task domain (block-insertion: the line plot against pre-trained skills; lego: the
    /// paper's bar plot of 10 sets of 10 tasks from the ground set with an empty library)
    #[command(flatten)]
    domain: DomainArg,
    /// Numbers of pre-trained skills to compare, comma-separated
    #[arg(long, value_delimiter = ',', help = format!("Numbers of pre-trained skills to compare, comma-separated {}", per_domain(|d| d.figure.levels.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(","))))]
    pretrained: Option<Vec<usize>>,
    /// Random task sequences averaged per point
    #[arg(long, help = format!("Random task sequences averaged per point (block insertion's 60 keep the whole command, the oracle included, within 10 minutes on 2 cores) {}", per_domain(|d| d.figure.sequences.to_string())))]
    sequences: Option<usize>,
    /// Tasks per sequence
    #[arg(long, help = format!("Tasks per sequence {}", per_domain(|d| d.figure.tasks.to_string())))]
    tasks: Option<usize>,
    /// Costs rob,hum,fail,demo (the paper's figure uses 10,100,100,200)
    #[arg(long, default_value = "10,100,100,200")]
    costs: Costs,
    /// Policies to compare, comma-separated (adl, ad, cba:THETA, alm, delegate, exact, and
    /// adl-oracle: ADL planned on success rates measured in the simulator; adl-free-order: ADL
    /// choosing the order of the tasks too; greedy and greedy-free-order: the facility-location
    /// greedy; lagrange and lagrange-free-order: local search with a Lagrangian bound)
    #[arg(long, value_delimiter = ',', default_values_t = FigureRequest::default().policies)]
    policies: Vec<String>,
    /// Rollouts per (skill, task) pair that measure adl-oracle's success probabilities
    #[arg(long, default_value_t = FigureRequest::default().oracle_rollouts)]
    oracle_rollouts: usize,
    /// Screening rollouts per pair for adl-oracle: a pair whose first N outcomes agree (all
    /// failures or all successes) keeps that rate, the others get all --oracle-rollouts; 0 turns
    /// the screen off (adl-oracle-full is the unscreened oracle, for checking the screen)
    #[arg(long, default_value_t = FigureRequest::default().oracle_screen)]
    oracle_screen: usize,
    /// A small smoke run for tests; overrides --sequences, --tasks, --pretrained and
    /// --oracle-rollouts
    #[arg(long, help = format!("A small smoke run for tests; overrides --sequences, --tasks, --pretrained and --oracle-rollouts {}", per_domain(|d| {
        let (levels, sequences, tasks, rollouts) = d.figure.quick;
        format!("{sequences} sequences of {tasks} tasks, levels {levels:?}, {rollouts} oracle rollouts")
    })))]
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
    /// Precondition model directory
    #[arg(long, help = format!("Precondition model directory {}", per_domain(|d| d.model.into())))]
    model: Option<PathBuf>,
    /// Directory of the domain's files (`*.toml`)
    #[arg(long, help = format!("Directory of the domain's files (*.toml) {}", per_domain(|d| format!("{}, {}", d.scenes, d.scene_files))))]
    scenes: Option<PathBuf>,
    /// Output directory (figure.svg, figure.png, figure.csv, report.json, trace.json)
    #[arg(long, help = format!("Output directory (figure.svg, figure.png, figure.csv, report.json, trace.json) {}", per_domain(|d| d.figure_out.into())))]
    out: Option<PathBuf>,
    /// Execute the plans in a world other than the one that trained the model, `key=value`
    /// (several comma-separated): block-insertion `noise` (the slot-estimate noise per axis,
    /// m; trained at 0.003) and `friction` (of every contact; trained at 0.3); lego `noise` (the
    /// tap noise per axis, m; trained at 0.002)
    #[arg(long)]
    shift: Option<String>,
}

impl FigureFlags {
    fn request(self, threads: Option<usize>, shard: ShardSpec) -> FigureRequest {
        FigureRequest {
            domain: self.domain.name,
            pretrained: self.pretrained,
            sequences: self.sequences,
            tasks: self.tasks,
            costs: self.costs,
            policies: self.policies,
            oracle_rollouts: self.oracle_rollouts,
            oracle_screen: self.oracle_screen,
            quick: self.quick,
            cost_sweep: self.cost_sweep,
            cba_grid: self.cba_grid,
            seed: self.seed,
            model: self.model,
            scenes: self.scenes,
            out: self.out,
            shift: self.shift,
            threads,
            shard,
        }
    }
}

/// Flags of `adl figure`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    figure: FigureFlags,
    /// Worker threads (default: one per core); results do not depend on it
    #[arg(long)]
    threads: Option<usize>,
    /// Evaluate only part I/K of the sequences (those s with s % K = I) and write
    /// figure-shard.json into --out; join the parts with `merge-figure`. `auto`: I and K from
    /// the Slurm job array (`SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`)
    #[arg(long, value_parser = parse_shard)]
    shard: Option<ShardSpec>,
    /// Print the figure's data as JSON instead of a table
    #[arg(long)]
    json: bool,
}

/// Flags of `adl merge-figure`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Output directory of the merged figure (figure.svg, figure.png, figure.csv, report.json, trace.json)
    #[arg(long)]
    out: PathBuf,
    /// The shard directories written by `figure --shard I/K`
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Print the figure's data as JSON instead of a table
    #[arg(long)]
    json: bool,
}

/// Flags of `adl slurm figure`.
#[derive(clap::Args)]
pub struct SlurmFigureArgs {
    #[command(flatten)]
    slurm: SlurmFlags,
    #[command(flatten)]
    figure: FigureFlags,
}

/// Run `adl figure`.
pub fn run(args: Args) -> Result<()> {
    let request = args
        .figure
        .request(args.threads, args.shard.unwrap_or(ShardSpec::Whole));
    let bars = Phases::new("figure: ");
    let report = adl_commands::figure::figure(&request, &|phase, done, total| {
        bars.report(phase, done, total)
    });
    bars.finish();
    let report = report?;
    if let Some(shard) = report.shard {
        println!(
            "shard {}/{} finished: {} of {} sequences evaluated, wrote {}/{}; join all shards with `cargo xtask merge-figure --out DIR SHARD_DIRS...`",
            shard.index,
            shard.count,
            report.reports[0]
                .executions
                .iter()
                .map(|e| e.sequence)
                .collect::<std::collections::BTreeSet<_>>()
                .len(),
            report.reports[0].config.sequences,
            report.out.display(),
            report.files.join(", ")
        );
        return Ok(());
    }
    print_report(&report, args.json)
}

/// Run `adl merge-figure`.
pub fn merge(args: MergeArgs) -> Result<()> {
    let report = adl_commands::figure::merge_figure(&args.out, &args.shards)?;
    print_report(&report, args.json)
}

/// Run `adl slurm figure`.
pub fn slurm(args: SlurmFigureArgs) -> Result<()> {
    let request = SlurmFigureRequest {
        figure: args.figure.request(None, ShardSpec::Whole),
        slurm: args.slurm.options()?,
    };
    print_slurm(&adl_commands::figure::slurm_figure(&request)?);
    Ok(())
}

/// The figure's (or the cost study's) tables, or its data as JSON.
fn print_report(report: &FigureReport, json: bool) -> Result<()> {
    if report.cost_sweep {
        if json {
            println!("{}", serde_json::to_string(&report.reports)?);
            return Ok(());
        }
        for r in &report.reports {
            println!("costs: {}", costs_title(&r.config.costs));
            print_table(r);
            println!();
        }
    } else {
        let r = &report.reports[0];
        if json {
            println!("{}", serde_json::to_string(&r.points)?);
            return Ok(());
        }
        print_table(r);
        print_replan(r);
        print_cba_grid(r);
        print_oracle_check(r);
    }
    print_work(&report.reports[0]);
    println!("wrote {}/{}", report.out.display(), report.files.join(", "));
    Ok(())
}

/// The figure's table: each policy's mean cost with its 95 % interval, its paired difference to
/// ADL, the expected cost and the action counts, level by level.
fn print_table(report: &EvaluationReport) {
    println!(
        "mean realised cost of {} tasks over {} sequences [95 % CI]; paired difference to ADL on the same sequences [95 % CI]; demos / delegations / failures per sequence",
        report.config.n_tasks, report.config.sequences
    );
    // The policy column is as wide as the longest name shown.
    let w = report
        .points
        .iter()
        .filter(|p| report.config.policies.contains(&p.policy))
        .map(|p| display_name(&p.policy).chars().count())
        .max()
        .unwrap_or(6)
        .max(6);
    println!(
        "{:>10}  {:<w$} {:>22} {:>24} {:>9} {:>6} {:>6} {:>6}",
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
            "{:>10}  {:<w$} {:>7.1} [{:>6.1}, {:>6.1}] {:>24} {:>9.1} {:>6.1} {:>6.1} {:>6.1}",
            p.pretrained,
            display_name(&p.policy),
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

/// The screened oracle against the unscreened one, when both ran.
fn print_oracle_check(report: &EvaluationReport) {
    let check = paired(report, ORACLE, ORACLE_FULL);
    if check.is_empty() {
        return;
    }
    println!();
    println!(
        "screened oracle (first {} rollouts per pair, all {} when they disagree) minus the unscreened one, same sequences [95 % CI]",
        report.config.oracle_screen, report.config.oracle_rollouts
    );
    for (k, d, lo, hi) in check {
        println!("{k:>10}  {d:+7.1} [{lo:+7.1}, {hi:+7.1}]");
    }
}

/// How much the simulator did: skills learned and the oracle's rollouts.
fn print_work(report: &EvaluationReport) {
    if report.work.is_empty() {
        return;
    }
    let w = report.total_work();
    print!(
        "simulator work: {} skills learned over {} sequences (each at most once)",
        w.learns, w.sequence
    );
    if w.oracle_pairs > 0 {
        let unscreened = w.oracle_pairs * report.config.oracle_rollouts;
        print!(
            "; the oracle ran {} rollouts on {} pairs, its rates read {} ({:.1} % of measuring every pair {} times)",
            w.oracle_rollouts,
            w.oracle_pairs,
            w.oracle_screened_rollouts,
            100.0 * w.oracle_screened_rollouts as f64 / unscreened.max(1) as f64,
            report.config.oracle_rollouts
        );
    }
    println!();
}

/// What the re-planning policies recover, level by level, when one ran.
fn print_replan(report: &EvaluationReport) {
    if report.replan.is_empty() {
        return;
    }
    println!();
    println!(
        "re-planning: ADL's expected and realised cost, the re-plan's and the oracle's paired difference to ADL [95 % CI], the share of ADL's distance to the oracle the re-plan closes"
    );
    println!(
        "{:>10}  {:<26} {:>9} {:>9} {:>26} {:>26} {:>7}",
        "pretrained",
        "policy",
        "expected",
        "realised",
        "re-plan minus ADL",
        "oracle minus ADL",
        "closed"
    );
    let interval = |d: (f64, f64, f64)| format!("{:+7.1} [{:+7.1}, {:+7.1}]", d.0, d.1, d.2);
    for g in &report.replan {
        println!(
            "{:>10}  {:<26} {:>9.1} {:>9.1} {:>26} {:>26} {:>7}",
            g.pretrained,
            display_name(&g.policy),
            g.adl_expected,
            g.adl_realised,
            interval(g.minus_adl),
            g.oracle_minus_adl.map_or("-".to_string(), interval),
            g.closed
                .map_or("-".to_string(), |c| format!("{:.0} %", 100.0 * c + 0.0))
        );
    }
}

/// The CBA threshold grid's table, when the evaluation ran one.
fn print_cba_grid(report: &EvaluationReport) {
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

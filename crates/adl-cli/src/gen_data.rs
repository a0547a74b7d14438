//! `adl gen-data`, `adl merge` and `adl slurm gen-data`: flags in, `adl_commands::gen_data`
//! called, the data set's summary printed.

use std::path::PathBuf;

use adl_commands::gen_data::{GenDataRequest, RunSpec, SlurmRequest};
use adl_commands::slurm::ShardSpec;
use adl_data::acquire::Acquire;
use anyhow::Result;

use crate::flags::{DomainArg, default_help, default_long_help, per_domain};
use crate::progress::Phases;
use crate::slurm::{SlurmFlags, parse_shard, print_slurm};

/// `--seed`'s help (its default is gen-data's, `adl_commands::gen_data::SEED`).
const SEED_HELP: &str = "Base seed: the same seed gives the same data set, byte for byte";

/// `--batches`' help (its default is `adl_data::acquire::DEFAULT_BATCHES`).
const BATCHES_HELP: &str = "With --acquire: the batches the labels are spent in (the first spread evenly over the skills, each later one chosen by a model trained on the labels before it)";

/// The flags that define a gen-data run's data (shared by `gen-data` and `slurm gen-data`).
#[derive(clap::Args)]
pub struct DataArgs {
    #[command(flatten)]
    domain: DomainArg,
    /// Number of test tasks m sampled from D (the set S of Algorithm 1)
    #[arg(long, help = format!("Number of test tasks m sampled from D (the set S of Algorithm 1) {}", per_domain(|d| d.m.map_or("the whole ground set".into(), |m| m.to_string()))))]
    m: Option<usize>,
    /// Number of training tasks n: one skill is learned for each
    #[arg(long, help = format!("Number of training tasks n: one skill is learned for each {}", per_domain(|d| d.n.map_or("the whole ground set".into(), |n| n.to_string()))))]
    n: Option<usize>,
    /// Executions of each skill on each test task, each with fresh execution noise
    #[arg(long, help = format!("Executions of each skill on each test task, each with fresh execution noise {}", per_domain(|d| d.trials.to_string())))]
    trials: Option<u32>,
    /// Base seed: the same seed gives the same data set, byte for byte
    #[arg(
        long,
        help = default_help(SEED_HELP, adl_commands::gen_data::SEED),
        long_help = default_long_help(SEED_HELP, adl_commands::gen_data::SEED)
    )]
    seed: Option<u64>,
    /// Output directory (rerunning the same command into it resumes an interrupted run)
    #[arg(long, help = format!("Output directory (rerunning the same command into it resumes an interrupted run) {}", per_domain(|d| d.data.into())))]
    out: Option<PathBuf>,
    /// Directory of the domain's files (`*.toml`)
    #[arg(long, help = format!("Directory of the domain's files (*.toml) {}", per_domain(|d| format!("{}, {}", d.scenes, d.scene_files))))]
    scenes: Option<PathBuf>,
}

impl DataArgs {
    fn request(
        &self,
        threads: Option<usize>,
        shard: ShardSpec,
        acquire: Option<Acquire>,
    ) -> GenDataRequest {
        GenDataRequest {
            domain: self.domain.name.clone(),
            spec: RunSpec {
                m: self.m,
                n: self.n,
                trials: self.trials,
                seed: self.seed,
            },
            out: self.out.clone(),
            scenes: self.scenes.clone(),
            threads,
            shard,
            acquire,
        }
    }
}

/// Flags of `adl gen-data`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    data: DataArgs,
    /// Worker threads (default: one per core); results do not depend on it
    #[arg(long)]
    threads: Option<usize>,
    /// Run only part I/K of the outer loop (iterations i with i mod K = I; 0-based I); join the
    /// parts with `merge`. `auto`: I and K from the Slurm job array (`SLURM_ARRAY_TASK_ID`,
    /// `SLURM_ARRAY_TASK_COUNT` or `_MIN`/`_MAX`)
    #[arg(long, value_parser = parse_shard)]
    shard: Option<ShardSpec>,
    /// Active Algorithm 1: label at most this many executions (fewer than n m trials), chosen
    /// in batches where the precondition model's ensemble is least sure; each pair still at
    /// most --trials times, with the uniform run's own execution noise
    #[arg(long, value_name = "ROLLOUTS")]
    acquire: Option<u64>,
    /// With --acquire: the batches the labels are spent in (the first spread evenly over the
    /// skills, each later one chosen by a model trained on the labels before it)
    #[arg(
        long,
        help = default_help(BATCHES_HELP, adl_data::acquire::DEFAULT_BATCHES),
        long_help = default_long_help(BATCHES_HELP, adl_data::acquire::DEFAULT_BATCHES)
    )]
    batches: Option<usize>,
}

/// Flags of `adl merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Output directory of the merged data set (may be one of the shard directories)
    #[arg(long)]
    out: PathBuf,
    /// The shard directories written by `gen-data --shard I/K`
    #[arg(required = true)]
    shards: Vec<PathBuf>,
}

/// Run `adl gen-data`.
pub fn run(args: Args) -> Result<()> {
    anyhow::ensure!(
        args.batches.is_none() || args.acquire.is_some(),
        "--batches is a setting of --acquire, which is not given"
    );
    let batches = args.batches.unwrap_or(adl_data::acquire::DEFAULT_BATCHES);
    let request = args.data.request(
        args.threads,
        args.shard.unwrap_or(ShardSpec::Whole),
        args.acquire.map(|r| Acquire::new(r, batches)),
    );
    let bars = Phases::new("");
    let report = adl_commands::gen_data::gen_data(&request, &|phase, done, total| {
        bars.report(phase, done, total)
    });
    bars.finish();
    let report = report?;
    eprintln!(
        "gen-data: {} skills computed, {} resumed{}",
        report.outcome.computed,
        report.outcome.resumed,
        if request.acquire.is_some() {
            format!("; {} batches of labels computed", report.outcome.batches)
        } else {
            String::new()
        }
    );
    match &report.outcome.manifest {
        Some(manifest) => {
            print_summary(manifest);
            println!("wrote {}", report.out.display());
        }
        None => println!(
            "shard {}/{} finished in {}; join all shards with `cargo xtask merge --out DIR SHARD_DIRS...`",
            report.shard.index,
            report.shard.count,
            report.out.display()
        ),
    }
    Ok(())
}

/// Flags of `adl slurm gen-data`.
#[derive(clap::Args)]
pub struct SlurmArgs {
    #[command(flatten)]
    slurm: SlurmFlags,
    #[command(flatten)]
    data: DataArgs,
}

/// Run `adl slurm gen-data`.
pub fn slurm(args: SlurmArgs) -> Result<()> {
    let request = SlurmRequest {
        data: args.data.request(None, ShardSpec::Whole, None),
        slurm: args.slurm.options()?,
    };
    print_slurm(&adl_commands::gen_data::slurm_gen_data(&request)?);
    Ok(())
}

/// Run `adl merge`.
pub fn merge(args: MergeArgs) -> Result<()> {
    let manifest = adl_commands::gen_data::merge(&args.out, &args.shards)?;
    print_summary(&manifest);
    println!("wrote {}", args.out.display());
    Ok(())
}

fn print_summary(m: &adl_data::dataset::Manifest) {
    let s = &m.summary;
    let r = &m.run;
    match &m.acquire {
        None => println!(
            "data set: m = {} test tasks, n = {} skills, {} trials per pair, seed {}",
            m.m, m.n, m.trials, m.seed
        ),
        Some(a) => println!(
            "data set: m = {} test tasks, n = {} skills, seed {}; active: {} labelled executions in {} batches, at most {} per pair",
            m.m, m.n, m.seed, a.rollouts, a.batches, m.trials
        ),
    }
    println!("  pairs                      {}", s.n_pairs);
    println!(
        "  label balance (rate >= .5) {:.3} positive",
        s.positive_fraction
    );
    println!("  mean success, all pairs    {:.3}", s.mean_success);
    println!("  mean success, own task     {:.3}", s.own_task_success);
    println!("  mean success, same family  {:.3}", s.same_family_success);
    println!("  mean success, other family {:.3}", s.other_family_success);
    println!("  task families seen         {}", s.n_families);
    let cpu = r.learn_s + r.evaluate_s;
    println!(
        "  wall clock {:.1} s, {} rollouts ({:.0}/s), CPU time {:.0}% learning, {:.0}% evaluation",
        r.wall_clock_s,
        r.n_rollouts,
        r.rollouts_per_s,
        100.0 * r.learn_s / cpu.max(1e-9),
        100.0 * r.evaluate_s / cpu.max(1e-9)
    );
    if let Some(t) = r.acquire_train_s {
        println!("  choosing the batches (training) {t:.1} s of the wall clock");
    }
}

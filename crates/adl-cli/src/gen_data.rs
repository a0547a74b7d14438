//! `adl gen-data` and `adl merge`: Algorithm 1 on the block-insertion simulator.

use std::path::PathBuf;

use adl_pipeline::algorithm1::Params;
use adl_pipeline::gen_data::{
    self, DEFAULT_M, DEFAULT_N, DEFAULT_SEED, DEFAULT_TRIALS, GenDataOptions, Shard,
};
use anyhow::Result;

/// Flags of `adl gen-data`.
#[derive(clap::Args)]
pub struct Args {
    /// Number of test tasks m sampled from D (the set S of Algorithm 1)
    #[arg(long, default_value_t = DEFAULT_M)]
    m: usize,
    /// Number of training tasks n: one skill is learned for each
    #[arg(long, default_value_t = DEFAULT_N)]
    n: usize,
    /// Executions of each skill on each test task, each with fresh slot-position noise
    #[arg(long, default_value_t = DEFAULT_TRIALS)]
    trials: u32,
    /// Base seed: the same seed gives the same data set, byte for byte
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Output directory (rerunning the same command into it resumes an interrupted run)
    #[arg(long, default_value = "out/gen-data")]
    out: PathBuf,
    /// Worker threads (default: one per core); results do not depend on it
    #[arg(long)]
    threads: Option<usize>,
    /// Run only part I/K of the outer loop (iterations i with i mod K = I); join with `merge`
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// Directory of scene files (`*.toml`)
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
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
    let params = Params {
        m: args.m,
        n: args.n,
        trials: args.trials,
        seed: args.seed,
    };
    gen_data::validate_params(&params)?;
    let options = GenDataOptions {
        params,
        out: args.out.clone(),
        shard: args.shard.unwrap_or(Shard::WHOLE),
        threads: args.threads,
    };
    let outcome = adl_pipeline::domains::block_insertion_gen_data(&args.scenes, &options)?;
    eprintln!(
        "gen-data: {} skills computed, {} resumed",
        outcome.computed, outcome.resumed
    );
    match outcome.manifest {
        Some(manifest) => {
            print_summary(&manifest);
            println!("wrote {}", args.out.display());
        }
        None => println!(
            "shard {}/{} finished in {}; join all shards with `cargo xtask merge --out DIR SHARD_DIRS...`",
            options.shard.index,
            options.shard.count,
            args.out.display()
        ),
    }
    Ok(())
}

/// Run `adl merge`.
pub fn merge(args: MergeArgs) -> Result<()> {
    let manifest = gen_data::merge(&args.out, &args.shards)?;
    print_summary(&manifest);
    println!("wrote {}", args.out.display());
    Ok(())
}

fn print_summary(m: &adl_pipeline::dataset::Manifest) {
    let s = &m.summary;
    let r = &m.run;
    println!(
        "data set: m = {} test tasks, n = {} skills, {} trials per pair, seed {}",
        m.m, m.n, m.trials, m.seed
    );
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
}

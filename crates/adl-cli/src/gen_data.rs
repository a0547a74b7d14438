//! `adl gen-data` and `adl merge`: Algorithm 1 on the block-insertion simulator or (with
//! `--domain lego`) the Lego coverage simulation; `adl slurm gen-data`: block insertion as a
//! Slurm job array.

use std::path::{Path, PathBuf};

use adl_pipeline::algorithm1::Params;
use adl_pipeline::gen_data::{
    self, DEFAULT_M, DEFAULT_N, DEFAULT_SEED, DEFAULT_TRIALS, GenDataOptions, Shard,
};
use adl_pipeline::{fsutil, slurm};
use anyhow::{Context, Result, bail};

use crate::DomainArg;

/// The flags that define a gen-data run's data (shared by `gen-data` and `slurm gen-data`).
#[derive(clap::Args)]
pub struct DataArgs {
    /// Number of test tasks m sampled from D (the set S of Algorithm 1) [default: 64; lego:
    /// 150, the whole ground set]
    #[arg(long)]
    m: Option<usize>,
    /// Number of training tasks n: one skill is learned for each [default: 96; lego: 150, the
    /// whole ground set]
    #[arg(long)]
    n: Option<usize>,
    /// Executions of each skill on each test task, each with fresh slot-position noise
    #[arg(long, default_value_t = DEFAULT_TRIALS)]
    trials: u32,
    /// Base seed: the same seed gives the same data set, byte for byte
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Output directory (rerunning the same command into it resumes an interrupted run)
    /// [default: out/gen-data; lego: out/gen-data-lego]
    #[arg(long)]
    out: Option<PathBuf>,
    /// Directory of scene files (`*.toml`) [default: scenes; lego: scenes/lego, part files]
    #[arg(long)]
    scenes: Option<PathBuf>,
}

/// The Lego ground set's size with the committed parts (15 parts x 10 images).
const LEGO_GROUND_SET: usize = 150;

impl DataArgs {
    fn out(&self, domain: DomainArg) -> PathBuf {
        self.out.clone().unwrap_or_else(|| match domain {
            DomainArg::BlockInsertion => PathBuf::from("out/gen-data"),
            DomainArg::Lego => PathBuf::from(adl_pipeline::domains::DEFAULT_LEGO_DATA_DIR),
        })
    }

    fn scenes(&self, domain: DomainArg) -> PathBuf {
        self.scenes.clone().unwrap_or_else(|| match domain {
            DomainArg::BlockInsertion => PathBuf::from("scenes"),
            DomainArg::Lego => PathBuf::from(adl_pipeline::domains::DEFAULT_LEGO_PARTS_DIR),
        })
    }

    fn params(&self, domain: DomainArg) -> Result<Params> {
        let (m, n) = match domain {
            DomainArg::BlockInsertion => (DEFAULT_M, DEFAULT_N),
            DomainArg::Lego => (LEGO_GROUND_SET, LEGO_GROUND_SET),
        };
        let params = Params {
            m: self.m.unwrap_or(m),
            n: self.n.unwrap_or(n),
            trials: self.trials,
            seed: self.seed,
        };
        gen_data::validate_params(&params)?;
        Ok(params)
    }
}

/// `--shard`: a fixed part `I/K`, or `auto` (from the Slurm job array's environment).
#[derive(Clone, Debug)]
enum ShardArg {
    Fixed(Shard),
    Auto,
}

fn parse_shard(text: &str) -> Result<ShardArg> {
    if text.trim() == "auto" {
        Ok(ShardArg::Auto)
    } else {
        Shard::parse(text).map(ShardArg::Fixed)
    }
}

/// Flags of `adl gen-data`.
#[derive(clap::Args)]
pub struct Args {
    /// Task domain: block-insertion (the rapier simulator) or lego (the coverage simulation;
    /// --scenes is then a directory of part files)
    #[arg(long, value_enum, default_value_t = DomainArg::BlockInsertion)]
    domain: DomainArg,
    #[command(flatten)]
    data: DataArgs,
    /// Worker threads (default: one per core); results do not depend on it
    #[arg(long)]
    threads: Option<usize>,
    /// Run only part I/K of the outer loop (iterations i with i mod K = I; 0-based I); join the
    /// parts with `merge`. `auto`: I and K from the Slurm job array (`SLURM_ARRAY_TASK_ID`,
    /// `SLURM_ARRAY_TASK_COUNT` or `_MIN`/`_MAX`)
    #[arg(long, value_parser = parse_shard)]
    shard: Option<ShardArg>,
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
    let shard = match args.shard {
        None => Shard::WHOLE,
        Some(ShardArg::Fixed(s)) => s,
        Some(ShardArg::Auto) => slurm::shard_from_env(|k| std::env::var(k).ok())?,
    };
    let out = args.data.out(args.domain);
    let scenes = args.data.scenes(args.domain);
    let options = GenDataOptions {
        params: args.data.params(args.domain)?,
        out: out.clone(),
        shard,
        threads: args.threads,
    };
    let outcome = match args.domain {
        DomainArg::BlockInsertion => {
            adl_pipeline::domains::block_insertion_gen_data(&scenes, &options)?
        }
        DomainArg::Lego => adl_pipeline::domains::lego_gen_data(&scenes, &options)?,
    };
    eprintln!(
        "gen-data: {} skills computed, {} resumed",
        outcome.computed, outcome.resumed
    );
    match outcome.manifest {
        Some(manifest) => {
            print_summary(&manifest);
            println!("wrote {}", out.display());
        }
        None => println!(
            "shard {}/{} finished in {}; join all shards with `cargo xtask merge --out DIR SHARD_DIRS...`",
            options.shard.index,
            options.shard.count,
            out.display()
        ),
    }
    Ok(())
}

/// `adl slurm <job>`: scripts for a Slurm cluster.
#[derive(clap::Subcommand)]
pub enum SlurmCommand {
    /// Write (and with --submit, submit) the sbatch scripts of a sharded gen-data run: an array
    /// of K shard jobs and a merge job that runs once all of them succeeded
    GenData(SlurmArgs),
}

/// Flags of `adl slurm gen-data`.
#[derive(clap::Args)]
pub struct SlurmArgs {
    /// Number of shards K (array tasks)
    #[arg(long)]
    shards: usize,
    #[command(flatten)]
    data: DataArgs,
    /// CPUs per shard job (`#SBATCH --cpus-per-task`; each shard runs that many threads)
    #[arg(long, default_value_t = 1)]
    cpus: usize,
    /// Wall-time limit of each job, in Slurm's format (e.g. 02:00:00) [default: the partition's]
    #[arg(long)]
    time: Option<String>,
    /// Partition to run in [default: the cluster's default partition]
    #[arg(long)]
    partition: Option<String>,
    /// Directory for the scripts, the job logs (`logs/`) and the shards (`shards/`)
    #[arg(long, default_value = "out/slurm")]
    script_dir: PathBuf,
    /// Submit the scripts with `sbatch` and print the job ids
    #[arg(long)]
    submit: bool,
}

/// Run `adl slurm ...`.
pub fn slurm(command: SlurmCommand) -> Result<()> {
    let SlurmCommand::GenData(args) = command;
    let domain = DomainArg::BlockInsertion;
    let params = args.data.params(domain)?;
    let abs = |p: &Path| {
        std::path::absolute(p).with_context(|| format!("cannot resolve {}", p.display()))
    };
    adl_pipeline::scenes::load_scenes(&args.data.scenes(domain))?;
    let scenes = abs(&args.data.scenes(domain))?;
    let job = slurm::SlurmGenData {
        shards: args.shards,
        cpus: args.cpus,
        time: args.time,
        partition: args.partition,
        adl: std::env::current_exe().context("cannot locate the adl executable")?,
        workdir: std::env::current_dir().context("cannot read the working directory")?,
        script_dir: abs(&args.script_dir)?,
        out: abs(&args.data.out(domain))?,
        gen_data_flags: [
            ("--m", params.m.to_string()),
            ("--n", params.n.to_string()),
            ("--trials", params.trials.to_string()),
            ("--seed", params.seed.to_string()),
            ("--scenes", scenes.display().to_string()),
        ]
        .into_iter()
        .flat_map(|(k, v)| [k.to_string(), v])
        .collect(),
    };
    let scripts = slurm::scripts(&job)?;
    std::fs::create_dir_all(job.script_dir.join("logs"))
        .with_context(|| format!("cannot create {}", job.script_dir.display()))?;
    for (name, text) in [
        (slurm::ARRAY_SCRIPT, &scripts.array),
        (slurm::MERGE_SCRIPT, &scripts.merge),
        (slurm::SUBMIT_SCRIPT, &scripts.submit),
    ] {
        fsutil::write_atomic(&job.script_dir.join(name), text.as_bytes())?;
    }
    println!(
        "wrote {} ({}, {}, {}): {} shards into {}, merged into {}",
        job.script_dir.display(),
        slurm::ARRAY_SCRIPT,
        slurm::MERGE_SCRIPT,
        slurm::SUBMIT_SCRIPT,
        job.shards,
        job.script_dir.join("shards").display(),
        job.out.display()
    );
    if args.submit {
        let array = sbatch(&job.script_dir, &[slurm::ARRAY_SCRIPT])?;
        let merge = sbatch(
            &job.script_dir,
            &[
                &format!("--dependency=afterok:{array}"),
                slurm::MERGE_SCRIPT,
            ],
        )?;
        println!("submitted: array job {array}, merge job {merge}");
    }
    Ok(())
}

/// `sbatch --parsable ARGS` in `dir`; the job id it prints.
fn sbatch(dir: &Path, args: &[&str]) -> Result<String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .current_dir(dir)
        .output()
        .context("cannot run sbatch (is Slurm installed and on PATH?)")?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        bail!(
            "sbatch {} failed: {}",
            args.join(" "),
            stderr.lines().next().unwrap_or("no message")
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        bail!("sbatch printed no job id: {:?}", text.trim());
    }
    Ok(id)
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

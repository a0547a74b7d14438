//! The flags every `adl slurm <job>` takes ([`SlurmFlags`]), `--shard` ([`parse_shard`]) and
//! what a Slurm command prints ([`print_slurm`]), shared by `gen-data` and `figure`.

use std::path::PathBuf;

use adl_commands::slurm::{ShardSpec, SlurmOptions, SlurmReport};
use adl_data::gen_data::Shard;
use adl_data::slurm;
use anyhow::{Context, Result};

/// The flags every `adl slurm <job>` takes.
#[derive(clap::Args)]
pub struct SlurmFlags {
    /// Number of shards K (array tasks)
    #[arg(long)]
    pub shards: usize,
    /// CPUs per shard job (`#SBATCH --cpus-per-task`; each shard runs that many threads)
    #[arg(long, default_value_t = 1)]
    pub cpus: usize,
    /// Wall-time limit of each job, in Slurm's format (e.g. 02:00:00) [default: the partition's]
    #[arg(long)]
    pub time: Option<String>,
    /// Partition to run in [default: the cluster's default partition]
    #[arg(long)]
    pub partition: Option<String>,
    /// Directory for the scripts, the job logs (`logs/`) and the shards (`shards/`)
    #[arg(long, default_value = "out/slurm")]
    pub script_dir: PathBuf,
    /// Submit the scripts with `sbatch` and print the job ids
    #[arg(long)]
    pub submit: bool,
}

impl SlurmFlags {
    /// The options of the library's Slurm requests; the jobs run this executable.
    pub(crate) fn options(self) -> Result<SlurmOptions> {
        Ok(SlurmOptions {
            shards: self.shards,
            cpus: self.cpus,
            time: self.time,
            partition: self.partition,
            script_dir: self.script_dir,
            adl: std::env::current_exe().context("cannot locate the adl executable")?,
            submit: self.submit,
        })
    }
}

/// `--shard`: a fixed part `I/K`, or `auto` (from the Slurm job array's environment).
pub(crate) fn parse_shard(text: &str) -> Result<ShardSpec> {
    if text.trim() == "auto" {
        Ok(ShardSpec::FromSlurm)
    } else {
        Shard::parse(text).map(ShardSpec::Fixed)
    }
}

/// What `adl slurm <job>` wrote and submitted.
pub(crate) fn print_slurm(report: &SlurmReport) {
    let job = &report.job;
    println!(
        "wrote {} ({}, {}, {}): {} shards into {}, merged into {}",
        job.script_dir.display(),
        job.job.array_script(),
        job.job.merge_script(),
        slurm::SUBMIT_SCRIPT,
        job.shards,
        job.script_dir.join("shards").display(),
        job.out.display()
    );
    if let Some((array, merge)) = &report.submitted {
        println!("submitted: array job {array}, merge job {merge}");
    }
}

//! Shards and Slurm, shared by `gen-data` and `figure`: which part of a run this process does
//! ([`ShardSpec`], resolved once into an `adl_data::gen_data::Shard`), how a sharded run goes
//! onto a cluster ([`SlurmOptions`]), and writing (and submitting) its sbatch scripts
//! ([`sbatch_scripts`]). The scripts' text is `adl_data::slurm`'s; this module adds the files and
//! the `sbatch` calls.

use std::path::{Path, PathBuf};

use adl_data::gen_data::Shard;
use adl_data::{fsutil, slurm};
use anyhow::{Context, Result, bail};

/// Which part of a run this process does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardSpec {
    /// All of it.
    Whole,
    /// Part I of K.
    Fixed(Shard),
    /// The part of this Slurm job-array task (from its environment).
    FromSlurm,
}

impl ShardSpec {
    /// The shard this process runs (`None`: the whole run); `FromSlurm` reads the job array's
    /// environment (`SLURM_ARRAY_TASK_ID`, ...), an error when it is not set.
    pub fn resolve(self) -> Result<Option<Shard>> {
        Ok(match self {
            ShardSpec::Whole => None,
            ShardSpec::Fixed(s) => Some(s),
            ShardSpec::FromSlurm => Some(slurm::shard_from_env(|k| std::env::var(k).ok())?),
        })
    }
}

/// How a sharded run goes onto Slurm (shared by `slurm gen-data` and `slurm figure`).
#[derive(Clone, Debug)]
pub struct SlurmOptions {
    /// Number of shards K.
    pub shards: usize,
    /// CPUs per shard job.
    pub cpus: usize,
    /// Wall-time limit of each job (Slurm's format), if any.
    pub time: Option<String>,
    /// Partition, if any.
    pub partition: Option<String>,
    /// Where the scripts, logs and shards go.
    pub script_dir: PathBuf,
    /// The `adl` executable the jobs run.
    pub adl: PathBuf,
    /// Submit the scripts with `sbatch`.
    pub submit: bool,
}

impl SlurmOptions {
    /// The run to script: `job` with `flags` on every shard, merged into `out` (paths made
    /// absolute: the jobs run on other machines that share the file system).
    pub fn job(
        &self,
        job: slurm::Job,
        out: &Path,
        flags: Vec<String>,
    ) -> Result<slurm::SlurmGenData> {
        Ok(slurm::SlurmGenData {
            job,
            shards: self.shards,
            cpus: self.cpus,
            time: self.time.clone(),
            partition: self.partition.clone(),
            adl: self.adl.clone(),
            workdir: std::env::current_dir().context("cannot read the working directory")?,
            script_dir: absolute(&self.script_dir)?,
            out: absolute(out)?,
            gen_data_flags: flags,
        })
    }
}

/// What `slurm gen-data` or `slurm figure` did.
#[derive(Clone, Debug)]
pub struct SlurmReport {
    /// The run the scripts describe (absolute paths).
    pub job: slurm::SlurmGenData,
    /// With `submit`: the array's and the merge job's ids.
    pub submitted: Option<(String, String)>,
}

/// `p` as an absolute path.
pub fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("cannot resolve {}", p.display()))
}

/// Write the scripts of `job` into its script directory and, with `submit`, submit the array
/// and then the merge job that waits for it.
pub fn sbatch_scripts(job: slurm::SlurmGenData, submit: bool) -> Result<SlurmReport> {
    let scripts = slurm::scripts(&job)?;
    std::fs::create_dir_all(job.script_dir.join("logs"))
        .with_context(|| format!("cannot create {}", job.script_dir.display()))?;
    let (array_script, merge_script) = (job.job.array_script(), job.job.merge_script());
    for (name, text) in [
        (array_script.as_str(), &scripts.array),
        (merge_script.as_str(), &scripts.merge),
        (slurm::SUBMIT_SCRIPT, &scripts.submit),
    ] {
        fsutil::write_atomic(&job.script_dir.join(name), text.as_bytes())?;
    }
    let submitted = if submit {
        let array = sbatch(&job.script_dir, &[&array_script])?;
        let merge = sbatch(
            &job.script_dir,
            &[&format!("--dependency=afterok:{array}"), &merge_script],
        )?;
        Some((array, merge))
    } else {
        None
    };
    Ok(SlurmReport { job, submitted })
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

//! `gen-data` (Algorithm 1 on a domain, resumable and shardable), `merge` (joining the shards)
//! and `slurm gen-data` (the shards as a Slurm job array plus a merge job).

use std::path::{Path, PathBuf};

use adl_data::algorithm1::Params;
use adl_data::dataset::Manifest;
use adl_data::gen_data::{GenDataOutcome, Shard};
use adl_data::{fsutil, slurm};
use adl_domain::Progress;
use anyhow::{Context, Result, bail};

use crate::domains::{self, RunPlace, RunSpec};
use crate::or_default;

/// Which part of the outer loop a run does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardSpec {
    /// All of it.
    Whole,
    /// Part I of K.
    Fixed(Shard),
    /// The part of this Slurm job-array task (from its environment).
    FromSlurm,
}

/// `gen-data`'s arguments.
#[derive(Clone, Debug)]
pub struct GenDataRequest {
    /// The domain's name.
    pub domain: String,
    /// m, n, trials, seed.
    pub spec: RunSpec,
    /// Output directory (default: the domain's).
    pub out: Option<PathBuf>,
    /// Directory of the domain's files (default: the domain's).
    pub scenes: Option<PathBuf>,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// The part of the loop to run.
    pub shard: ShardSpec,
}

/// What `gen-data` did.
#[derive(Clone, Debug)]
pub struct GenDataReport {
    /// The output directory.
    pub out: PathBuf,
    /// Algorithm 1's parameters.
    pub params: Params,
    /// The part of the loop run.
    pub shard: Shard,
    /// Skills computed and resumed; the manifest once the data set is whole.
    pub outcome: GenDataOutcome,
}

/// Run `gen-data`; `on_progress` hears of every finished skill. The output directory is
/// locked while it runs ([`adl_data::lock::DirLock`]): a second run into it is refused.
pub fn gen_data(request: &GenDataRequest, on_progress: &Progress) -> Result<GenDataReport> {
    let entry = domains::get(&request.domain)?;
    let d = entry.defaults();
    let shard = match request.shard {
        ShardSpec::Whole => Shard::WHOLE,
        ShardSpec::Fixed(s) => s,
        ShardSpec::FromSlurm => slurm::shard_from_env(|k| std::env::var(k).ok())?,
    };
    let out = or_default(&request.out, d.data);
    let scenes = or_default(&request.scenes, d.scenes);
    // One writer per data set directory (a second run is refused, naming the first).
    let _lock = adl_data::lock::DirLock::acquire(&out)?;
    let run = RunPlace {
        out: &out,
        shard,
        threads: request.threads,
    };
    let (params, outcome) = entry.gen_data(&scenes, &request.spec, run, on_progress)?;
    Ok(GenDataReport {
        out,
        params,
        shard,
        outcome,
    })
}

/// Run `merge`: join the shard directories into the data set `out` (locked while it writes).
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<Manifest> {
    let _lock = adl_data::lock::DirLock::acquire(out)?;
    adl_data::gen_data::merge(out, shards)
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
    pub(crate) fn job(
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

/// `p` as an absolute path.
pub(crate) fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("cannot resolve {}", p.display()))
}

/// `slurm gen-data`'s arguments.
#[derive(Clone, Debug)]
pub struct SlurmRequest {
    /// The data the shards make (their `out` is the merged data set).
    pub data: GenDataRequest,
    /// How the shards go onto Slurm.
    pub slurm: SlurmOptions,
}

/// What `slurm gen-data` did.
#[derive(Clone, Debug)]
pub struct SlurmReport {
    /// The run the scripts describe (absolute paths).
    pub job: slurm::SlurmGenData,
    /// With `submit`: the array's and the merge job's ids.
    pub submitted: Option<(String, String)>,
}

/// Run `slurm gen-data`: write the scripts into `script_dir` and, with `submit`, submit them.
pub fn slurm_gen_data(request: &SlurmRequest) -> Result<SlurmReport> {
    let entry = domains::get(&request.data.domain)?;
    let d = entry.defaults();
    let scenes = or_default(&request.data.scenes, d.scenes);
    // Checks the files and resolves m and n, so every shard runs the same parameters.
    let params = entry.params(&scenes, &request.data.spec)?;
    let flags = [
        ("--domain", d.name.to_string()),
        ("--m", params.m.to_string()),
        ("--n", params.n.to_string()),
        ("--trials", params.trials.to_string()),
        ("--seed", params.seed.to_string()),
        ("--scenes", absolute(&scenes)?.display().to_string()),
    ]
    .into_iter()
    .flat_map(|(k, v)| [k.to_string(), v])
    .collect();
    let out = or_default(&request.data.out, d.data);
    let job = request.slurm.job(slurm::Job::GenData, &out, flags)?;
    let submitted = sbatch_scripts(&job, request.slurm.submit)?;
    Ok(SlurmReport { job, submitted })
}

/// Write the scripts of a sharded Slurm run into its script directory and, with `submit`,
/// submit the array and then the merge job that waits for it; their ids.
pub(crate) fn sbatch_scripts(
    job: &slurm::SlurmGenData,
    submit: bool,
) -> Result<Option<(String, String)>> {
    let scripts = slurm::scripts(job)?;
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
    Ok(if submit {
        let array = sbatch(&job.script_dir, &[&array_script])?;
        let merge = sbatch(
            &job.script_dir,
            &[&format!("--dependency=afterok:{array}"), &merge_script],
        )?;
        Some((array, merge))
    } else {
        None
    })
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

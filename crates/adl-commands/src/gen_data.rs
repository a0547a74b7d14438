//! `gen-data` (Algorithm 1 on a domain, resumable and shardable), `merge` (joining the shards)
//! and `slurm gen-data` (the shards as a Slurm job array plus a merge job).

use std::path::{Path, PathBuf};

use adl_data::acquire::Acquire;
use adl_data::algorithm1::Params;
use adl_data::dataset::Manifest;
use adl_data::gen_data::{self, GenDataOptions, GenDataOutcome, Shard};
use adl_data::slurm::Job;
use adl_domain::{Domain, Progress};
use anyhow::Result;

use crate::domains::{self, Defaults, Registered, WithDomain};
use crate::or_default;
use crate::slurm::{ShardSpec, SlurmOptions, SlurmReport, absolute, sbatch_scripts};

/// gen-data's base seed when none is given.
pub const SEED: u64 = 1;

/// Algorithm 1's parameters as the user gives them: `None` takes the default (m and n the
/// domain's, the whole ground set when its defaults say so; trials the domain's; seed
/// [`SEED`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunSpec {
    /// Test tasks m.
    pub m: Option<usize>,
    /// Training tasks n.
    pub n: Option<usize>,
    /// Executions per pair.
    pub trials: Option<u32>,
    /// Base seed.
    pub seed: Option<u64>,
}

impl RunSpec {
    /// The parameters for `domain`, whose defaults are `d` (checked).
    fn params<D: Domain>(&self, domain: &D, d: &Defaults) -> Result<Params> {
        let ground = domain.ground_set().map(|g| g.len());
        let default = |v: Option<usize>| v.or(ground).unwrap_or(1);
        let params = Params {
            m: self.m.unwrap_or_else(|| default(d.m)),
            n: self.n.unwrap_or_else(|| default(d.n)),
            trials: self.trials.unwrap_or(d.trials),
            seed: self.seed.unwrap_or(SEED),
        };
        gen_data::validate_params(&params)?;
        Ok(params)
    }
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
    /// Active Algorithm 1 (`--acquire R --batches B`): at most R labelled executions, chosen
    /// in batches by the model ([`adl_data::acquire`]); `None`: uniform Algorithm 1.
    pub acquire: Option<Acquire>,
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
    let d = domains::get(&request.domain)?;
    let shard = request.shard.resolve()?.unwrap_or(Shard::WHOLE);
    let out = or_default(&request.out, d.data);
    let scenes = or_default(&request.scenes, d.scenes);
    // One writer per data set directory (a second run is refused, naming the first).
    let _lock = adl_data::lock::DirLock::acquire(&out)?;
    let (params, outcome) = domains::with(
        &request.domain,
        Run {
            scenes: &scenes,
            spec: &request.spec,
            out: &out,
            shard,
            threads: request.threads,
            acquire: request.acquire,
            on_progress,
        },
    )?;
    Ok(GenDataReport {
        out,
        params,
        shard,
        outcome,
    })
}

/// gen-data's body: build the domain, resolve the parameters, run (or resume) Algorithm 1.
struct Run<'a> {
    scenes: &'a Path,
    spec: &'a RunSpec,
    out: &'a Path,
    shard: Shard,
    threads: Option<usize>,
    acquire: Option<Acquire>,
    on_progress: &'a Progress<'a>,
}

impl WithDomain for Run<'_> {
    type Out = (Params, GenDataOutcome);

    fn run<R: Registered>(self, entry: &R) -> Result<Self::Out> {
        let (domain, config) = entry.load(self.scenes)?;
        let options = GenDataOptions {
            params: self.spec.params(&domain, entry.defaults())?,
            out: self.out.to_path_buf(),
            shard: self.shard,
            threads: self.threads,
            acquire: self.acquire,
        };
        let outcome = gen_data::gen_data(&domain, config, &options, self.on_progress)?;
        Ok((options.params, outcome))
    }
}

/// Algorithm 1's parameters of `spec` for the domain built from `scenes` (checked).
struct ResolveParams<'a> {
    scenes: &'a Path,
    spec: &'a RunSpec,
}

impl WithDomain for ResolveParams<'_> {
    type Out = Params;

    fn run<R: Registered>(self, entry: &R) -> Result<Params> {
        self.spec
            .params(&entry.load(self.scenes)?.0, entry.defaults())
    }
}

/// Run `merge`: join the shard directories into the data set `out` (locked while it writes).
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<Manifest> {
    let _lock = adl_data::lock::DirLock::acquire(out)?;
    adl_data::gen_data::merge(out, shards)
}

/// `slurm gen-data`'s arguments.
#[derive(Clone, Debug)]
pub struct SlurmRequest {
    /// The data the shards make (their `out` is the merged data set).
    pub data: GenDataRequest,
    /// How the shards go onto Slurm.
    pub slurm: SlurmOptions,
}

/// Run `slurm gen-data`: write the scripts into `script_dir` and, with `submit`, submit them.
pub fn slurm_gen_data(request: &SlurmRequest) -> Result<SlurmReport> {
    anyhow::ensure!(
        request.data.acquire.is_none(),
        "gen-data --acquire runs on one machine (each batch is chosen by a model of the batches before it), not as a Slurm array"
    );
    let d = domains::get(&request.data.domain)?;
    let scenes = or_default(&request.data.scenes, d.scenes);
    // Checks the files and resolves m and n, so every shard runs the same parameters.
    let params = domains::with(
        d.name,
        ResolveParams {
            scenes: &scenes,
            spec: &request.data.spec,
        },
    )?;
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
    let job = request.slurm.job(Job::GenData, &out, flags)?;
    sbatch_scripts(job, request.slurm.submit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parameters_default_to_the_domains_and_the_whole_ground_set() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let spec = RunSpec {
            m: None,
            n: Some(7),
            trials: Some(3),
            seed: None,
        };
        let params = |domain: &str, scenes: &str| {
            domains::with(
                domain,
                ResolveParams {
                    scenes: &root.join(scenes),
                    spec: &spec,
                },
            )
            .unwrap()
        };
        let lego = params("lego", "scenes/lego");
        assert_eq!(
            (lego.m, lego.n, lego.trials, lego.seed),
            (150, 7, 3, SEED),
            "m: the whole ground set"
        );
        let bi = params("block-insertion", "scenes");
        assert_eq!((bi.m, bi.n, bi.trials), (64, 7, 3));
        let zero = RunSpec {
            m: Some(0),
            ..RunSpec::default()
        };
        let e = domains::with(
            "block-insertion",
            ResolveParams {
                scenes: &root.join("scenes"),
                spec: &zero,
            },
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "--m must be at least 1 (the number of test tasks)"
        );
    }
}

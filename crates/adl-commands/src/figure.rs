//! `figure`: the paper's figure of a domain (plans from the model executed in the domain's
//! simulator; lines against the number of pre-trained skills, or bars at one level), or with
//! `cost_sweep` the paper's cost study as small multiples; `merge-figure` (a sharded run's
//! parts joined) and `slurm figure` (the shards as a Slurm job array plus a merge job).
//!
//! The request is resolved once into a [`FigureConfig`] ([`config`]); the evaluation's body,
//! generic over the domain, is [`Evaluate`] here.

use std::path::{Path, PathBuf};

use adl_data::fsutil;
use adl_data::gen_data::Shard;
use adl_data::slurm::Job;
use adl_domain::{Domain, Progress};
use adl_eval::evaluation::{self, EvaluationReport, merge_shards};
use adl_eval::figure::{write_cost_sweep, write_figure};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::domains::{self, Registered, WithDomain};
use crate::slurm::{SlurmOptions, SlurmReport, absolute, sbatch_scripts};

pub mod config;

pub use config::{FigureConfig, FigureRequest};

/// The file a shard of a figure run writes into its directory (`merge-figure` reads it).
pub const SHARD_FILE: &str = "figure-shard.json";

/// What a shard of a figure run writes: its reports and what the merge needs to draw them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FigureShard {
    /// The domain's name.
    pub domain: String,
    /// Whether this is the cost study.
    pub cost_sweep: bool,
    /// The shard evaluated.
    pub shard: Shard,
    /// One report (the figure) or one per cost setting (the cost study), of this shard's
    /// sequences.
    pub reports: Vec<EvaluationReport>,
}

/// What `figure` did.
#[derive(Clone, Debug)]
pub struct FigureReport {
    /// The output directory.
    pub out: PathBuf,
    /// One report (the figure), or one per cost setting (the cost study).
    pub reports: Vec<EvaluationReport>,
    /// Whether this was the cost study.
    pub cost_sweep: bool,
    /// The files written, by name.
    pub files: Vec<String>,
    /// The shard evaluated, when this run was one.
    pub shard: Option<Shard>,
}

/// Run `figure`: evaluate, then write the figure's (or the cost study's) files into the output
/// directory; `on_progress` hears of every learned skill, measured pair and executed plan.
pub fn figure(request: &FigureRequest, on_progress: &Progress) -> Result<FigureReport> {
    let config = request.resolve()?;
    // One writer per output directory (a second figure into it is refused, naming the first),
    // held until the files are written.
    let _lock = adl_data::lock::DirLock::acquire(&config.out)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads.unwrap_or(0))
        .build()
        .context("cannot start the worker threads")?;
    let reports = pool.install(|| {
        domains::with(
            config.domain.name,
            Evaluate {
                config: &config,
                on_progress,
            },
        )
    })?;
    let out = config.out;
    if let Some(shard) = config.evaluation.shard {
        let part = FigureShard {
            domain: config.domain.name.to_string(),
            cost_sweep: config.cost_sweep,
            shard,
            reports,
        };
        std::fs::create_dir_all(&out)
            .with_context(|| format!("cannot create {}", out.display()))?;
        fsutil::write_json(&out.join(SHARD_FILE), &part)?;
        return Ok(FigureReport {
            out,
            reports: part.reports,
            cost_sweep: config.cost_sweep,
            files: vec![SHARD_FILE.to_string()],
            shard: Some(shard),
        });
    }
    let files = write_outputs(config.domain.name, &out, &reports, config.cost_sweep)?;
    Ok(FigureReport {
        out,
        reports,
        cost_sweep: config.cost_sweep,
        files,
        shard: None,
    })
}

/// The figure's evaluation: build the domain (shifted, when the config says so), load the
/// model, evaluate under each cost setting ([`evaluation::evaluate_costs`]: sequences and
/// skills shared).
pub struct Evaluate<'a> {
    /// The run.
    pub config: &'a FigureConfig,
    /// Hears of every learned skill, measured pair and executed plan.
    pub on_progress: &'a Progress<'a>,
}

impl WithDomain for Evaluate<'_> {
    type Out = Vec<EvaluationReport>;

    fn run<R: Registered>(self, entry: &R) -> Result<Vec<EvaluationReport>> {
        let c = self.config;
        let (mut domain, _) = entry.load(&c.scenes)?;
        if let Some(shift) = &c.evaluation.shift {
            entry
                .shift(&mut domain, shift.pairs())
                .with_context(|| format!("--shift {shift}"))?;
        }
        let model = adl_data::model::load_model(&c.model, &domain.feature_names())?;
        evaluation::evaluate_costs(
            &domain,
            &model,
            &c.evaluation,
            &c.cost_settings,
            self.on_progress,
        )
    }
}

/// Write a whole run's files (the figure, or the cost study) into `out`; the names written.
fn write_outputs(
    domain: &str,
    out: &Path,
    reports: &[EvaluationReport],
    cost_sweep: bool,
) -> Result<Vec<String>> {
    let d = domains::get(domain)?;
    let files: Vec<&str> = if cost_sweep {
        write_cost_sweep(out, reports)?;
        vec!["costs.svg", "costs.png", "costs.csv", "costs.json"]
    } else {
        let report = reports.first().context("one cost setting, one report")?;
        write_figure(out, report, d.figure.chart, d.title)?;
        let mut files = vec![
            "figure.svg",
            "figure.png",
            "figure.csv",
            "report.json",
            "trace.json",
        ];
        if report.cba_grid.is_some() {
            files.push("cba-grid.csv");
        }
        files
    };
    Ok(files.into_iter().map(String::from).collect())
}

/// Run `merge-figure`: join the shard directories of a sharded figure run (each holding
/// [`SHARD_FILE`]) and write the figure's files into `out`, the same bytes as one machine's run
/// (`out` locked while it writes, as `figure` locks it).
pub fn merge_figure(out: &Path, shard_dirs: &[PathBuf]) -> Result<FigureReport> {
    ensure!(
        !shard_dirs.is_empty(),
        "merge-figure needs at least one shard directory"
    );
    let _lock = adl_data::lock::DirLock::acquire(out)?;
    let parts: Vec<FigureShard> = shard_dirs
        .iter()
        .map(|dir| {
            let path = dir.join(SHARD_FILE);
            if !path.is_file() {
                bail!(
                    "{} holds no {SHARD_FILE}: is it a finished `figure --shard` directory?",
                    dir.display()
                );
            }
            fsutil::read_json(&path)
        })
        .collect::<Result<_>>()?;
    let first = &parts[0];
    for (dir, part) in shard_dirs.iter().zip(&parts) {
        ensure!(
            part.domain == first.domain && part.cost_sweep == first.cost_sweep,
            "{} is a shard of another run ({} {}, not {} {})",
            dir.display(),
            part.domain,
            if part.cost_sweep {
                "cost study"
            } else {
                "figure"
            },
            first.domain,
            if first.cost_sweep {
                "cost study"
            } else {
                "figure"
            },
        );
    }
    let reports = merge_shards(&parts.iter().map(|p| p.reports.clone()).collect::<Vec<_>>())?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let files = write_outputs(&first.domain, out, &reports, first.cost_sweep)?;
    Ok(FigureReport {
        out: out.to_path_buf(),
        reports,
        cost_sweep: first.cost_sweep,
        files,
        shard: None,
    })
}

/// `slurm figure`'s arguments.
#[derive(Clone, Debug)]
pub struct SlurmFigureRequest {
    /// The figure the shards make together (its `out` is the merged figure's directory).
    pub figure: FigureRequest,
    /// How the shards go onto Slurm (each evaluates the sequences s with s % K = its index).
    pub slurm: SlurmOptions,
}

/// Run `slurm figure`: write the scripts of a sharded figure run into `script_dir` (every
/// setting resolved here, so each shard runs the same evaluation) and, with `submit`, submit
/// them.
pub fn slurm_figure(request: &SlurmFigureRequest) -> Result<SlurmReport> {
    let r = request.figure.resolve()?;
    let c = &r.evaluation;
    ensure!(
        request.slurm.shards >= 1 && request.slurm.shards <= c.sequences,
        "--shards {} must be between 1 and the figure's {} sequences",
        request.slurm.shards,
        c.sequences
    );
    let join = |v: Vec<String>| v.join(",");
    let mut flags: Vec<(&str, String)> = vec![
        ("--domain", r.domain.name.to_string()),
        (
            "--pretrained",
            join(c.pretrained_levels.iter().map(|l| l.to_string()).collect()),
        ),
        ("--sequences", c.sequences.to_string()),
        ("--tasks", c.n_tasks.to_string()),
        ("--costs", config::costs_flag(&c.costs)),
        ("--policies", join(c.policies.clone())),
        ("--oracle-rollouts", c.oracle_rollouts.to_string()),
        ("--oracle-screen", c.oracle_screen.to_string()),
        ("--seed", c.seed.to_string()),
        ("--model", absolute(&r.model)?.display().to_string()),
        ("--scenes", absolute(&r.scenes)?.display().to_string()),
    ];
    if !c.cba_grid.is_empty() {
        flags.push((
            "--cba-grid",
            join(c.cba_grid.iter().map(|t| t.to_string()).collect()),
        ));
    }
    if let Some(shift) = &c.shift {
        flags.push(("--shift", shift.to_string()));
    }
    let mut words: Vec<String> = flags
        .into_iter()
        .flat_map(|(k, v)| [k.to_string(), v])
        .collect();
    if r.cost_sweep {
        words.push("--cost-sweep".into());
    }
    let job = request.slurm.job(Job::Figure, &r.out, words)?;
    sbatch_scripts(job, request.slurm.submit)
}

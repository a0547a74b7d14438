//! `figure`: the paper's figure of a domain (plans from the model executed in the domain's
//! simulator; lines against the number of pre-trained skills, or bars at one level), or with
//! `cost_sweep` the paper's cost study as small multiples.

use std::path::{Path, PathBuf};

use adl_data::gen_data::Shard;
use adl_data::{fsutil, slurm};
use adl_domain::Progress;
use adl_eval::beliefs::UpdatePrior;
use adl_eval::evaluation::{EvaluationConfig, EvaluationReport, cost_sweep, merge_shards};
use adl_eval::figure::{ChartKind, write_cost_sweep, write_figure};
use adl_planner::Costs;
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::domains;
use crate::gen_data::{ShardSpec, SlurmOptions, SlurmReport, absolute, sbatch_scripts};
use crate::or_default;

/// The file a shard of a figure run writes into its directory (`merge-figure` reads it).
pub const SHARD_FILE: &str = "figure-shard.json";

/// `figure`'s arguments; `None` takes the domain's default.
#[derive(Clone, Debug)]
pub struct FigureRequest {
    /// The domain's name.
    pub domain: String,
    /// Numbers of pre-trained skills.
    pub pretrained: Option<Vec<usize>>,
    /// Task sequences averaged per point.
    pub sequences: Option<usize>,
    /// Tasks per sequence.
    pub tasks: Option<usize>,
    /// Costs (ignored by the cost study, which sets its own).
    pub costs: Costs,
    /// Policies to compare.
    pub policies: Vec<String>,
    /// Rollouts per (skill, task) pair measuring the oracle's rates (at most, when screened).
    pub oracle_rollouts: usize,
    /// The oracle's screening rollouts per pair (0: no screen).
    pub oracle_screen: usize,
    /// A small smoke run: the domain's quick levels, sequences, tasks and oracle rollouts.
    pub quick: bool,
    /// The cost study instead of the figure.
    pub cost_sweep: bool,
    /// CBA thresholds to grid-search.
    pub cba_grid: Vec<f64>,
    /// Base seed.
    pub seed: u64,
    /// The model directory.
    pub model: Option<PathBuf>,
    /// The domain's files.
    pub scenes: Option<PathBuf>,
    /// The output directory.
    pub out: Option<PathBuf>,
    /// The world differing from the one that trained the model (`key=value,...`: block
    /// insertion `noise` in m, `friction`; Lego `noise` in m).
    pub shift: Option<String>,
    /// Worker threads (`None`: one per core); the results do not depend on it.
    pub threads: Option<usize>,
    /// The part of the sequences to evaluate: a shard writes [`SHARD_FILE`] for
    /// [`merge_figure`] instead of the figure's files.
    pub shard: ShardSpec,
}

impl Default for FigureRequest {
    fn default() -> Self {
        FigureRequest {
            domain: domains::default_name().to_string(),
            pretrained: None,
            sequences: None,
            tasks: None,
            costs: Costs::PAPER,
            policies: [
                "adl",
                "ad",
                "cba:0.5",
                "cba:0.2",
                "alm",
                "adl-replan",
                "adl-oracle",
            ]
            .map(String::from)
            .to_vec(),
            oracle_rollouts: 20,
            oracle_screen: 5,
            quick: false,
            cost_sweep: false,
            cba_grid: Vec::new(),
            seed: 1,
            model: None,
            scenes: None,
            out: None,
            shift: None,
            threads: None,
            shard: ShardSpec::Whole,
        }
    }
}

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
    let resolved = resolve(request)?;
    // One writer per output directory (a second figure into it is refused, naming the first),
    // held until the files are written.
    let _lock = adl_data::lock::DirLock::acquire(&resolved.out)?;
    let entry = domains::get(&request.domain)?;
    let shard = match request.shard {
        ShardSpec::Whole => None,
        ShardSpec::Fixed(s) => Some(s),
        ShardSpec::FromSlurm => Some(slurm::shard_from_env(|k| std::env::var(k).ok())?),
    };
    let config = EvaluationConfig {
        shard,
        ..resolved.config.clone()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(request.threads.unwrap_or(0))
        .build()
        .context("cannot start the worker threads")?;
    let reports = pool.install(|| {
        entry.evaluate(
            &resolved.scenes,
            &resolved.model,
            &config,
            &resolved.settings,
            on_progress,
        )
    })?;
    let out = resolved.out;
    if let Some(shard) = shard {
        let part = FigureShard {
            domain: entry.defaults().name.to_string(),
            cost_sweep: request.cost_sweep,
            shard,
            reports,
        };
        std::fs::create_dir_all(&out)
            .with_context(|| format!("cannot create {}", out.display()))?;
        fsutil::write_json(&out.join(SHARD_FILE), &part)?;
        return Ok(FigureReport {
            out,
            reports: part.reports,
            cost_sweep: request.cost_sweep,
            files: vec![SHARD_FILE.to_string()],
            shard: Some(shard),
        });
    }
    let files = write_outputs(&request.domain, &out, &reports, request.cost_sweep)?;
    Ok(FigureReport {
        out,
        reports,
        cost_sweep: request.cost_sweep,
        files,
        shard: None,
    })
}

/// A request with the domain's defaults filled in.
struct Resolved {
    config: EvaluationConfig,
    settings: Vec<Costs>,
    model: PathBuf,
    scenes: PathBuf,
    out: PathBuf,
}

fn resolve(request: &FigureRequest) -> Result<Resolved> {
    let entry = domains::get(&request.domain)?;
    let d = entry.defaults();
    let f = &d.figure;
    let (levels, sequences, tasks, oracle_rollouts) = if request.quick {
        let (levels, sequences, tasks, rollouts) = f.quick;
        (levels.to_vec(), sequences, tasks, rollouts)
    } else {
        (
            request
                .pretrained
                .clone()
                .unwrap_or_else(|| f.levels.to_vec()),
            request.sequences.unwrap_or(f.sequences),
            request.tasks.unwrap_or(f.tasks),
            request.oracle_rollouts,
        )
    };
    let model = or_default(&request.model, d.model);
    let update = match adl_data::model::skill_offset_sd(&model)? {
        Some(sd) => UpdatePrior::from_skill_sd(sd),
        None => UpdatePrior::DEFAULT,
    };
    let config = EvaluationConfig {
        pretrained_levels: levels,
        sequences,
        n_tasks: tasks,
        costs: request.costs,
        policies: request.policies.clone(),
        oracle_rollouts,
        oracle_screen: request.oracle_screen,
        cba_grid: request.cba_grid.clone(),
        seed: request.seed,
        update,
        shift: request.shift.clone(),
        shard: None,
    };
    if let Some(shift) = &request.shift {
        domains::parse_shift(shift)?;
    }
    if request.cost_sweep && f.chart != ChartKind::Lines {
        bail!(
            "--cost-sweep draws lines against the number of pre-trained skills; the {} figure is a bar plot at one level",
            d.name
        );
    }
    let scenes = or_default(&request.scenes, d.scenes);
    let out = or_default(&request.out, d.figure_out);
    let settings = if request.cost_sweep {
        cost_sweep()
    } else {
        vec![config.costs]
    };
    Ok(Resolved {
        config,
        settings,
        model,
        scenes,
        out,
    })
}

/// Write a whole run's files (the figure, or the cost study) into `out`; the names written.
fn write_outputs(
    domain: &str,
    out: &Path,
    reports: &[EvaluationReport],
    cost_sweep: bool,
) -> Result<Vec<String>> {
    let d = domains::get(domain)?.defaults();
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
    let r = resolve(&request.figure)?;
    let c = &r.config;
    ensure!(
        request.slurm.shards >= 1 && request.slurm.shards <= c.sequences,
        "--shards {} must be between 1 and the figure's {} sequences",
        request.slurm.shards,
        c.sequences
    );
    let join = |v: Vec<String>| v.join(",");
    let k = &c.costs;
    let mut flags: Vec<(&str, String)> = vec![
        ("--domain", request.figure.domain.clone()),
        (
            "--pretrained",
            join(c.pretrained_levels.iter().map(|l| l.to_string()).collect()),
        ),
        ("--sequences", c.sequences.to_string()),
        ("--tasks", c.n_tasks.to_string()),
        (
            "--costs",
            format!("{},{},{},{}", k.rob, k.hum, k.fail, k.demo),
        ),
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
        flags.push(("--shift", shift.clone()));
    }
    let mut words: Vec<String> = flags
        .into_iter()
        .flat_map(|(k, v)| [k.to_string(), v])
        .collect();
    if request.figure.cost_sweep {
        words.push("--cost-sweep".into());
    }
    let job = request.slurm.job(slurm::Job::Figure, &r.out, words)?;
    let submitted = sbatch_scripts(&job, request.slurm.submit)?;
    Ok(SlurmReport { job, submitted })
}

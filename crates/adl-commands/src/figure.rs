//! `figure`: the paper's figure of a domain (plans from the model executed in the domain's
//! simulator; lines against the number of pre-trained skills, or bars at one level), or with
//! `cost_sweep` the paper's cost study as small multiples.

use std::path::PathBuf;

use adl_domain::Progress;
use adl_eval::beliefs::UpdatePrior;
use adl_eval::evaluation::{EvaluationConfig, EvaluationReport, cost_sweep};
use adl_eval::figure::{ChartKind, write_cost_sweep, write_figure};
use adl_planner::Costs;
use anyhow::{Context, Result, bail};

use crate::domains;
use crate::or_default;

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
    /// Rollouts per (skill, task) pair measuring the oracle's rates.
    pub oracle_rollouts: usize,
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
}

impl Default for FigureRequest {
    fn default() -> Self {
        let e = EvaluationConfig::default();
        FigureRequest {
            domain: domains::default_name().to_string(),
            pretrained: None,
            sequences: None,
            tasks: None,
            costs: e.costs,
            policies: e.policies,
            oracle_rollouts: e.oracle_rollouts,
            quick: false,
            cost_sweep: false,
            cba_grid: Vec::new(),
            seed: e.seed,
            model: None,
            scenes: None,
            out: None,
            shift: None,
        }
    }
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
}

/// Run `figure`: evaluate, then write the figure's (or the cost study's) files into the output
/// directory; `on_progress` hears of every learned skill, measured pair and executed plan.
pub fn figure(request: &FigureRequest, on_progress: &Progress) -> Result<FigureReport> {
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
    let reports = entry.evaluate(&scenes, &model, &config, &settings, on_progress)?;
    let files: Vec<&str> = if request.cost_sweep {
        write_cost_sweep(&out, &reports)?;
        vec!["costs.svg", "costs.png", "costs.csv", "costs.json"]
    } else {
        let report = reports.first().context("one cost setting, one report")?;
        write_figure(&out, report, f.chart, d.title)?;
        let mut files = vec!["figure.svg", "figure.png", "figure.csv", "report.json"];
        if report.cba_grid.is_some() {
            files.push("cba-grid.csv");
        }
        files
    };
    Ok(FigureReport {
        out,
        reports,
        cost_sweep: request.cost_sweep,
        files: files.into_iter().map(String::from).collect(),
    })
}

//! The concrete domains the command line can run, built from files: block insertion from a
//! directory of scene files, Lego stacking from a directory of part files. A domain adds
//! functions here; Algorithm 1, the model and the planner do not change.

use std::path::Path;

use adl_lego::Lego;
use adl_sim::BlockInsertion;
use anyhow::{Context, Result};
use serde_json::{Value, json};

use crate::gen_data::{self, GenDataOptions, GenDataOutcome};
use crate::scenes::{load_parts, load_scenes};

/// Default directory of the Lego part files.
pub const DEFAULT_LEGO_PARTS_DIR: &str = "scenes/lego";
/// Default gen-data output directory of the Lego domain.
pub const DEFAULT_LEGO_DATA_DIR: &str = "out/gen-data-lego";
/// Default (committed) model directory of the Lego domain.
pub const DEFAULT_LEGO_MODEL_DIR: &str = "models/precond-lego";
/// Default output directory of the Lego figure.
pub const DEFAULT_LEGO_FIGURE_DIR: &str = "out/figure-lego";

/// The Lego domain over the parts in `parts_dir`, with default rendering and tapping settings,
/// and its configuration as recorded in manifests (parts included).
pub fn lego(parts_dir: &Path) -> Result<(Lego, Value)> {
    let parts = load_parts(parts_dir)?;
    let domain = Lego::new(parts)
        .with_context(|| format!("cannot build the Lego domain from {}", parts_dir.display()))?;
    let config = json!({
        "parts": domain.parts(),
        "lego": domain.config,
    });
    Ok((domain, config))
}

/// Run gen-data on the Lego domain with the parts in `parts_dir`.
pub fn lego_gen_data(parts_dir: &Path, options: &GenDataOptions) -> Result<GenDataOutcome> {
    let (domain, config) = lego(parts_dir)?;
    gen_data::gen_data(&domain, config, options)
}

/// The paper's Lego evaluation settings: 10 sets of 10 tasks drawn from the ground set, an empty
/// library (0 pre-trained skills), the paper's costs, the compared policies and the oracle.
pub fn lego_figure_config() -> crate::evaluation::EvaluationConfig {
    crate::evaluation::EvaluationConfig {
        pretrained_levels: vec![0],
        sequences: 10,
        n_tasks: 10,
        ..crate::evaluation::EvaluationConfig::default()
    }
}

/// The paper's Lego bar plot: evaluate the policies of `config` on the parts in `parts_dir`
/// with the model in `model_dir` (plans executed in the coverage simulation), and write
/// `figure.svg`, `figure.png` (bars at the first pretraining level of `config`), `figure.csv`,
/// `report.json` and, with a CBA grid, `cba-grid.csv` into `out` (atomically).
pub fn lego_figure(
    parts_dir: &Path,
    model_dir: &Path,
    config: &crate::evaluation::EvaluationConfig,
    out: &Path,
) -> Result<crate::evaluation::EvaluationReport> {
    use crate::evaluation;
    let (domain, _) = lego(parts_dir)?;
    let report = reports(&domain, model_dir, config, &[config.costs])?
        .pop()
        .context("one cost setting, one report")?;
    let shown = evaluation::shown_points(&report);
    let level = config.pretrained_levels.first().copied().unwrap_or(0);
    let bars: Vec<evaluation::Point> = shown
        .iter()
        .filter(|p| p.pretrained == level)
        .cloned()
        .collect();
    let c = &config.costs;
    let title = format!(
        "Lego: {} sets of {} tasks, {level} pre-trained, rob/hum/fail/demo {}/{}/{}/{}",
        config.sequences, config.n_tasks, c.rob, c.hum, c.fail, c.demo
    );
    let svg = crate::bars::bar_svg(&bars, config.n_tasks, &title);
    let png = crate::bars::bar_png(&bars, config.n_tasks, &title).to_png();
    write_figure_files(out, &svg, &png, &shown, report)
}

/// The block-insertion domain over the scenes in `scenes_dir`, with default simulator, task and
/// learner settings, and its configuration as recorded in manifests (scenes included, so a data
/// set says exactly which environments produced it).
pub fn block_insertion(scenes_dir: &Path) -> Result<(BlockInsertion, Value)> {
    let scenes = load_scenes(scenes_dir)?;
    let domain = BlockInsertion::new(scenes).context("cannot build the block-insertion domain")?;
    let config = json!({
        "scenes": domain.scenes(),
        "sim": domain.sim,
        "task": domain.task,
        "learn": domain.learn,
    });
    Ok((domain, config))
}

/// Run gen-data on the block-insertion domain with the scenes in `scenes_dir`.
pub fn block_insertion_gen_data(
    scenes_dir: &Path,
    options: &GenDataOptions,
) -> Result<GenDataOutcome> {
    let (domain, config) = block_insertion(scenes_dir)?;
    gen_data::gen_data(&domain, config, options)
}

/// Evaluate on block insertion under each of `cost_settings` (see
/// [`crate::evaluation::evaluate_costs`]), with progress bars on stderr.
fn block_insertion_reports(
    scenes_dir: &Path,
    model_dir: &Path,
    config: &crate::evaluation::EvaluationConfig,
    cost_settings: &[adl_planner::Costs],
) -> Result<Vec<crate::evaluation::EvaluationReport>> {
    let (domain, _) = block_insertion(scenes_dir)?;
    reports(&domain, model_dir, config, cost_settings)
}

/// Evaluate `domain` with the model in `model_dir` under each of `cost_settings` (see
/// [`crate::evaluation::evaluate_costs`]), with progress bars on stderr.
fn reports<D: adl_domain::Domain>(
    domain: &D,
    model_dir: &Path,
    config: &crate::evaluation::EvaluationConfig,
    cost_settings: &[adl_planner::Costs],
) -> Result<Vec<crate::evaluation::EvaluationReport>> {
    let model = crate::train::load_model(model_dir, &domain.feature_names())?;
    let bars: std::sync::Mutex<Vec<(String, crate::progress::Progress)>> =
        std::sync::Mutex::new(Vec::new());
    let on_progress = |phase: &str, done: u64, total: u64| {
        let mut bars = bars.lock().unwrap_or_else(|p| p.into_inner());
        if bars.last().is_none_or(|(p, _)| p != phase) {
            bars.push((
                phase.to_string(),
                crate::progress::Progress::new(&format!("figure: {phase}"), total),
            ));
        }
        if let Some((_, bar)) = bars.last() {
            bar.set_position(done, "");
        }
    };
    let reports =
        crate::evaluation::evaluate_costs(domain, &model, config, cost_settings, &on_progress)?;
    for (_, bar) in bars.into_inner().unwrap_or_else(|p| p.into_inner()) {
        bar.finish();
    }
    Ok(reports)
}

/// Reproduce the paper's block-insertion figure: evaluate the policies of `config` on the
/// scenes in `scenes_dir` with the model in `model_dir`, and write `figure.svg`, `figure.png`,
/// `figure.csv`, `report.json` and, with a CBA grid, `cba-grid.csv` into `out` (atomically).
/// Progress goes to stderr.
pub fn block_insertion_figure(
    scenes_dir: &Path,
    model_dir: &Path,
    config: &crate::evaluation::EvaluationConfig,
    out: &Path,
) -> Result<crate::evaluation::EvaluationReport> {
    use crate::evaluation;
    let report = block_insertion_reports(scenes_dir, model_dir, config, &[config.costs])?
        .pop()
        .context("one cost setting, one report")?;
    // The figure shows the compared policies; the CBA grid has a table of its own.
    let shown = evaluation::shown_points(&report);
    let svg = evaluation::figure_svg(&shown, config.n_tasks);
    let png = evaluation::figure_png(&shown, config.n_tasks).to_png();
    write_figure_files(out, &svg, &png, &shown, report)
}

/// Write a figure's files into `out` (atomically): `figure.svg`, `figure.png`, `figure.csv` of
/// the `shown` points, `cba-grid.csv` when the report has a CBA grid, and `report.json`.
fn write_figure_files(
    out: &Path,
    svg: &str,
    png: &[u8],
    shown: &[crate::evaluation::Point],
    report: crate::evaluation::EvaluationReport,
) -> Result<crate::evaluation::EvaluationReport> {
    use crate::evaluation;
    crate::fsutil::write_atomic(&out.join("figure.svg"), svg.as_bytes())?;
    crate::fsutil::write_atomic(&out.join("figure.png"), png)?;
    crate::fsutil::write_atomic(&out.join("figure.csv"), &evaluation::points_csv(shown)?)?;
    if let Some(grid) = &report.cba_grid {
        crate::fsutil::write_atomic(&out.join("cba-grid.csv"), &evaluation::cba_grid_csv(grid)?)?;
    }
    crate::fsutil::write_json(&out.join("report.json"), &report)?;
    Ok(report)
}

/// The paper's cost sensitivity study on block insertion: the figure under each setting of
/// [`crate::evaluation::cost_sweep`] (sequences and skills shared), written as small multiples
/// `costs.svg` and `costs.png`, the points of every setting in `costs.csv` (a `costs` column
/// first) and the reports in `costs.json`, into `out` (atomically).
pub fn block_insertion_cost_sweep(
    scenes_dir: &Path,
    model_dir: &Path,
    config: &crate::evaluation::EvaluationConfig,
    out: &Path,
) -> Result<Vec<crate::evaluation::EvaluationReport>> {
    use crate::evaluation;
    let settings = evaluation::cost_sweep();
    let reports = block_insertion_reports(scenes_dir, model_dir, config, &settings)?;
    crate::fsutil::write_atomic(
        &out.join("costs.svg"),
        evaluation::small_multiples_svg(&reports).as_bytes(),
    )?;
    crate::fsutil::write_atomic(
        &out.join("costs.png"),
        &evaluation::small_multiples_png(&reports).to_png(),
    )?;
    let mut csv = Vec::new();
    for (k, r) in reports.iter().enumerate() {
        let block = String::from_utf8(evaluation::points_csv(&evaluation::shown_points(r))?)
            .context("CSV is UTF-8")?;
        let title = evaluation::costs_title(&r.config.costs);
        for (line_no, line) in block.lines().enumerate() {
            if line_no == 0 {
                if k == 0 {
                    csv.push(format!("costs,{line}"));
                }
            } else {
                csv.push(format!("\"{title}\",{line}"));
            }
        }
    }
    let mut text = csv.join("\n");
    text.push('\n');
    crate::fsutil::write_atomic(&out.join("costs.csv"), text.as_bytes())?;
    crate::fsutil::write_json(&out.join("costs.json"), &reports)?;
    Ok(reports)
}

/// The block-insertion tasks named by `ids` (`<scene>@<x>,<z>`, metres), in order; an id that is
/// not a task of the domain is a one-line error naming it.
pub fn block_insertion_tasks(
    domain: &BlockInsertion,
    ids: &[String],
) -> Result<Vec<adl_sim::Task>> {
    ids.iter()
        .map(|id| {
            let id = id.trim();
            domain.task_from_id(id).with_context(|| {
                let scenes: Vec<&str> = domain.scenes().iter().map(|s| s.name.as_str()).collect();
                format!(
                    "{id:?} is not a block-insertion task: expected <scene>@<x>,<z> (metres, 4 decimals) with a scene of {} and a slot that fits on its board",
                    scenes.join(", ")
                )
            })
        })
        .collect()
}

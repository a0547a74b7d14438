//! Training the precondition model from a data set directory, writing and loading model
//! directories (the calibration plot drawn by `adl-figures`), and the training benchmark.
//!
//! A model directory (default `models/precond/`) is self-describing:
//! - `config.json`: [`ModelInfo`]: the [`PrecondConfig`] (model shape and training settings),
//!   domain name, feature names and ranges, and the hash of the data set it was trained on;
//! - `weights.bpk`: the network's parameters (burn record, burnpack format, f32);
//! - `metrics.json`: [`MetricsFile`]: validation metrics of the MLP and both baselines, the
//!   split, the best epoch and the loss history;
//! - `calibration.csv` and `calibration.png`: the reliability diagram on the validation split
//!   (predicted vs observed success; MLP blue, logistic regression orange, k-nearest neighbours
//!   green, the diagonal grey; bars along the bottom are the MLP's bin counts).
//!
//! The directory is replaced as a whole: files are written into a temporary sibling directory
//! that is renamed into place.

use std::path::{Path, PathBuf};
use std::time::Instant;

use adl_precond::metrics::CalibrationBin;
use adl_precond::{
    Comparison, EpochReport, PrecondConfig, Predictor, Sample, Trained, TrainingSet,
    compare_on_validation,
};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::fsutil;

/// Default data set directory (`cargo xtask gen-data` output).
pub const DEFAULT_DATA_DIR: &str = "out/gen-data";
/// Default model directory, committed to the repository.
pub const DEFAULT_MODEL_DIR: &str = "models/precond";
/// Model description inside a model directory.
pub const CONFIG_FILE: &str = "config.json";
/// Weights inside a model directory.
pub const WEIGHTS_FILE: &str = "weights.bpk";
/// Validation metrics inside a model directory.
pub const METRICS_FILE: &str = "metrics.json";
/// Reliability table inside a model directory.
pub const CALIBRATION_CSV: &str = "calibration.csv";
/// Reliability diagram inside a model directory.
pub const CALIBRATION_PNG: &str = "calibration.png";

/// Command-line overrides of the default [`PrecondConfig`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrainOverrides {
    /// Seed of initialisation, split and batch order.
    pub seed: Option<u64>,
    /// Hidden layer width.
    pub hidden: Option<usize>,
    /// Maximum number of epochs.
    pub epochs: Option<usize>,
    /// Adam learning rate.
    pub lr: Option<f64>,
    /// How validation pairs are held out (default: by skill).
    pub split: SplitBy,
}

/// How the validation split groups pairs: every pair of a group is on the same side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SplitBy {
    /// By skill (`train_idx`): validation pairs come from skills the model has never seen.
    #[default]
    Skill,
    /// By the training task's feature vector: validation skills were learned on task geometry
    /// that no training skill was learned on (a stricter test of generalisation; with a
    /// discrete task distribution many skills share a feature vector, and the by-skill split
    /// lets a lookup of an identical twin do well).
    Geometry,
    /// By the training task's family (`Domain::task_family`; Lego: the part): validation
    /// skills were learned on families no training skill was learned on.
    Family,
}

impl TrainOverrides {
    /// The default config for `features` features per task with these overrides applied.
    pub fn config(&self, features: usize) -> PrecondConfig {
        let mut c = PrecondConfig::new(features);
        if let Some(v) = self.seed {
            c.seed = v;
        }
        if let Some(v) = self.hidden {
            c.hidden = v;
        }
        if let Some(v) = self.epochs {
            c.max_epochs = v;
        }
        if let Some(v) = self.lr {
            c.learning_rate = v;
        }
        c
    }
}

impl std::str::FromStr for SplitBy {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "skill" => Ok(SplitBy::Skill),
            "geometry" => Ok(SplitBy::Geometry),
            "family" => Ok(SplitBy::Family),
            other => Err(format!(
                "unknown split {other:?} (expected skill, geometry or family)"
            )),
        }
    }
}

/// The training set of a data set: one sample per pair, grouped as `split` says, target =
/// success rate.
pub fn training_set(ds: &Dataset, split: SplitBy) -> TrainingSet {
    // Geometry groups: index of the training feature vector in order of first appearance.
    let mut classes: Vec<&[f64]> = Vec::new();
    let mut families: Vec<&str> = Vec::new();
    let mut groups = Vec::with_capacity(ds.pairs.len());
    for p in &ds.pairs {
        groups.push(match split {
            SplitBy::Skill => p.train_idx,
            SplitBy::Family => {
                let family = ds
                    .train_families
                    .get(p.train_idx)
                    .map_or("", String::as_str);
                match families.iter().position(|f| *f == family) {
                    Some(k) => k,
                    None => {
                        families.push(family);
                        families.len() - 1
                    }
                }
            }
            SplitBy::Geometry => match classes
                .iter()
                .position(|c| *c == p.train_features.as_slice())
            {
                Some(k) => k,
                None => {
                    classes.push(&p.train_features);
                    classes.len() - 1
                }
            },
        });
    }
    TrainingSet {
        domain: ds.manifest.domain.clone(),
        dataset_hash: ds.hash.clone(),
        feature_names: ds.manifest.feature_names.clone(),
        feature_ranges: ds.manifest.feature_ranges.clone(),
        samples: ds
            .pairs
            .iter()
            .zip(groups)
            .map(|(p, group)| Sample {
                a: p.train_features.clone(),
                b: p.test_features.clone(),
                target: p.success_rate(),
                group,
            })
            .collect(),
    }
}

/// `metrics.json`'s note on the labels the metrics use.
pub const LABEL_NOTE: &str = "roc_auc, accuracy (threshold 0.5) and brier use binary labels y = success_rate >= 0.5; \
                              brier_rate, log_loss and ece (10 equal-width bins) use the success rates";

/// Content of `metrics.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricsFile {
    /// Domain name.
    pub domain: String,
    /// Hash of the data set.
    pub dataset_hash: String,
    /// Data set directory the model was trained from (as given).
    pub dataset_dir: String,
    /// Which labels the metrics use.
    pub label_note: String,
    /// How the validation split held pairs out.
    #[serde(default)]
    pub split_by: SplitBy,
    /// Epoch whose weights were kept.
    pub best_epoch: usize,
    /// Epochs run.
    pub epochs_run: usize,
    /// Whether early stopping ended training.
    pub stopped_early: bool,
    /// Training wall time in seconds.
    pub train_seconds: f64,
    /// With the split by family: the families (Lego: parts) held out for validation; for a
    /// model trained on own data (`own_data`): the values of the group column held out.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub validation_families: Vec<String>,
    /// Metrics of the MLP and baselines on the validation split.
    pub validation: Comparison,
    /// Training and validation loss of every epoch.
    pub history: Vec<EpochReport>,
}

impl MetricsFile {
    /// The metrics of a training run: `trained` on `set` (read from `dataset_dir`, as the user
    /// named it), evaluated against the baselines (`validation`), its pairs held out by `split`;
    /// `validation_families` names the held-out families or groups (empty when the split does
    /// not name them).
    pub fn new(
        trained: &Trained,
        validation: Comparison,
        set: &TrainingSet,
        dataset_dir: &str,
        split: SplitBy,
        validation_families: Vec<String>,
    ) -> MetricsFile {
        MetricsFile {
            domain: set.domain.clone(),
            dataset_hash: set.dataset_hash.clone(),
            dataset_dir: dataset_dir.to_string(),
            label_note: LABEL_NOTE.into(),
            split_by: split,
            best_epoch: trained.best_epoch,
            epochs_run: trained.history.len(),
            stopped_early: trained.stopped_early,
            train_seconds: trained.seconds,
            validation_families,
            validation,
            history: trained.history.clone(),
        }
    }
}

/// The names of `groups` (group index -> name) held out for validation, sorted.
pub fn held_out(trained: &Trained, groups: &[String]) -> Vec<String> {
    let mut v: Vec<String> = trained
        .split
        .validation_groups
        .iter()
        .filter_map(|&g| groups.get(g).cloned())
        .collect();
    v.sort();
    v
}

/// What a training run reports as it goes.
#[derive(Clone, Copy, Debug)]
pub enum TrainEvent<'a> {
    /// Before training: what it trains on.
    Start {
        /// Pairs in the training set.
        pairs: usize,
        /// Skills (groups of the split) they come from.
        skills: usize,
        /// The feature names.
        features: &'a [String],
        /// The hash of the data.
        data_hash: &'a str,
        /// At most this many epochs.
        max_epochs: usize,
    },
    /// After each epoch.
    Epoch(&'a EpochReport),
    /// Training ended (the baselines are evaluated next).
    Done(&'a Trained),
}

impl TrainEvent<'_> {
    /// The event as a line for a log (nothing for an epoch, which a progress bar shows).
    pub fn describe(&self) -> Option<String> {
        match self {
            TrainEvent::Start {
                pairs,
                skills,
                features,
                data_hash,
                ..
            } => Some(format!(
                "train: {pairs} pairs from {skills} skills, {} features ({}), data {}",
                features.len(),
                features.join(", "),
                &data_hash[..data_hash.len().min(12)]
            )),
            TrainEvent::Epoch(_) => None,
            TrainEvent::Done(t) => Some(format!(
                "train: {} epochs in {:.1} s, kept epoch {}{}",
                t.history.len(),
                t.seconds,
                t.best_epoch,
                if t.stopped_early { " (early stop)" } else { "" }
            )),
        }
    }
}

/// What [`train_model`] did.
#[derive(Debug)]
pub struct TrainOutcome {
    /// The trained model and its history.
    pub trained: Trained,
    /// Content of `metrics.json`.
    pub metrics: MetricsFile,
}

/// Train on `set` with `config` and evaluate against the baselines, reporting to `on_event`.
/// Nothing is written. `skills` is the number of groups the pairs come from.
pub fn train_set(
    config: &PrecondConfig,
    set: &TrainingSet,
    skills: usize,
    on_event: &mut dyn FnMut(TrainEvent),
) -> Result<(Trained, Comparison)> {
    on_event(TrainEvent::Start {
        pairs: set.samples.len(),
        skills,
        features: &set.feature_names,
        data_hash: &set.dataset_hash,
        max_epochs: config.max_epochs,
    });
    let trained = adl_precond::train(config, set, &mut |r| on_event(TrainEvent::Epoch(r)))
        .context("training failed")?;
    on_event(TrainEvent::Done(&trained));
    let comparison = compare_on_validation(&trained, set).context("evaluation failed")?;
    Ok((trained, comparison))
}

/// Load the data set in `data_dir`, train (default config with `overrides`), evaluate, and
/// write the model directory `out_dir` (replacing it), reporting to `on_event`.
pub fn train_model(
    data_dir: &Path,
    out_dir: &Path,
    overrides: &TrainOverrides,
    on_event: &mut dyn FnMut(TrainEvent),
) -> Result<TrainOutcome> {
    let ds = Dataset::load(data_dir)?;
    if overrides.split == SplitBy::Family {
        ensure!(
            ds.pairs
                .iter()
                .all(|p| p.train_idx < ds.train_families.len()),
            "{}: the split by family needs the training tasks' families, which {} does not list",
            data_dir.display(),
            crate::dataset::TASKS_FILE
        );
    }
    let set = training_set(&ds, overrides.split);
    let config = overrides.config(set.feature_names.len());
    let (trained, comparison) = train_set(&config, &set, ds.manifest.n, on_event)?;
    // Family groups are numbered in order of first appearance among the pairs.
    let mut families: Vec<String> = Vec::new();
    for p in &ds.pairs {
        let f = ds
            .train_families
            .get(p.train_idx)
            .map_or("", String::as_str);
        if !families.iter().any(|g| g == f) {
            families.push(f.to_string());
        }
    }
    let validation_families = if overrides.split == SplitBy::Family {
        held_out(&trained, &families)
    } else {
        Vec::new()
    };
    let metrics = MetricsFile::new(
        &trained,
        comparison,
        &set,
        &data_dir.display().to_string(),
        overrides.split,
        validation_families,
    );
    write_model_dir(out_dir, &trained.predictor, &metrics)?;
    Ok(TrainOutcome { trained, metrics })
}

/// Write a model directory: config, weights, metrics, calibration table and plot, replacing any
/// existing directory at `out_dir` only once all files are written.
pub fn write_model_dir(out_dir: &Path, predictor: &Predictor, metrics: &MetricsFile) -> Result<()> {
    write_model_dir_with(out_dir, predictor, metrics, &[])
}

/// [`write_model_dir`] with `extra` files (name, content) beside the usual ones (e.g. the
/// schema of a model trained on own data).
pub fn write_model_dir_with(
    out_dir: &Path,
    predictor: &Predictor,
    metrics: &MetricsFile,
    extra: &[(&str, Vec<u8>)],
) -> Result<()> {
    let (config_json, weights) = predictor.to_bytes().context("cannot serialize the model")?;
    let mut metrics_json =
        serde_json::to_string_pretty(metrics).context("cannot serialize metrics")?;
    metrics_json.push('\n');
    let curves = &metrics.validation.calibration;
    let series = [
        ("mlp", &curves.mlp),
        ("logistic", &curves.logistic),
        ("knn", &curves.knn),
    ];
    let mut files: Vec<(&str, Vec<u8>)> = vec![
        (CONFIG_FILE, config_json.into_bytes()),
        (WEIGHTS_FILE, weights),
        (METRICS_FILE, metrics_json.into_bytes()),
        (CALIBRATION_CSV, calibration_csv(&series).into_bytes()),
        (
            CALIBRATION_PNG,
            adl_figures::png(&calibration_chart(&series)).context("cannot draw calibration.png")?,
        ),
    ];
    files.extend(extra.iter().cloned());
    replace_dir(out_dir, &files)
}

/// Write `files` into a fresh temporary sibling of `out_dir`, then swap it into place.
fn replace_dir(out_dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<()> {
    let parent = out_dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent)
        .with_context(|| format!("cannot create directory {}", parent.display()))?;
    let name = out_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".into());
    let tmp = fsutil::ordinary_builder(true)
        .prefix(&format!(".{name}.new-"))
        .tempdir_in(parent)
        .with_context(|| format!("cannot write in directory {}", parent.display()))?;
    for (file, bytes) in files {
        fsutil::write_atomic(&tmp.path().join(file), bytes)?;
    }
    let old: Option<PathBuf> = if out_dir.exists() {
        if !out_dir.is_dir() {
            bail!("{} exists and is not a directory", out_dir.display());
        }
        let old = tempfile::Builder::new()
            .prefix(&format!(".{name}.old-"))
            .tempdir_in(parent)
            .with_context(|| format!("cannot write in directory {}", parent.display()))?
            .keep();
        let target = old.join(&name);
        std::fs::rename(out_dir, &target)
            .with_context(|| format!("cannot move away old {}", out_dir.display()))?;
        Some(old)
    } else {
        None
    };
    let tmp_path = tmp.keep();
    std::fs::rename(&tmp_path, out_dir)
        .with_context(|| format!("cannot move new model into {}", out_dir.display()))?;
    if let Some(old) = old {
        std::fs::remove_dir_all(&old)
            .with_context(|| format!("cannot remove {}", old.display()))?;
    }
    Ok(())
}

/// Load a model directory without checking its features against a domain.
pub fn load_model_unchecked(dir: &Path) -> Result<Predictor> {
    let config_path = dir.join(CONFIG_FILE);
    let weights_path = dir.join(WEIGHTS_FILE);
    if !config_path.is_file() {
        bail!(
            "{} is not a model directory (no {CONFIG_FILE}; run `cargo xtask train` first)",
            dir.display()
        );
    }
    let config = fsutil::read_to_string(&config_path)?;
    let weights = std::fs::read(&weights_path)
        .with_context(|| format!("cannot read {}", weights_path.display()))?;
    Predictor::from_bytes(&config, &weights)
        .with_context(|| format!("cannot load the model in {}", dir.display()))
}

/// How far the model in `dir` is off from one unseen skill to the next, in logits, as its
/// `metrics.json` records it (`validation.skill_offset_sd`; `None` for a model trained before
/// it was recorded, or with fewer than two validation skills).
pub fn skill_offset_sd(dir: &Path) -> Result<Option<f64>> {
    let path = dir.join(METRICS_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let metrics: serde_json::Value = fsutil::read_json(&path)?;
    Ok(metrics["validation"]["skill_offset_sd"].as_f64())
}

/// Load a model directory for a domain with these feature names: the model's feature names and
/// input width must match.
pub fn load_model(dir: &Path, feature_names: &[String]) -> Result<Predictor> {
    let predictor = load_model_unchecked(dir)?;
    predictor
        .check_features(feature_names)
        .with_context(|| format!("the model in {} does not fit this domain", dir.display()))?;
    Ok(predictor)
}

fn fmt_opt(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// The reliability table as CSV: `model,bin,lo,hi,count,mean_predicted,mean_observed` (empty
/// means for empty bins).
pub fn calibration_csv(series: &[(&str, &Vec<CalibrationBin>)]) -> String {
    let mut out = String::from("model,bin,lo,hi,count,mean_predicted,mean_observed\n");
    for (name, bins) in series {
        for (i, b) in bins.iter().enumerate() {
            out.push_str(&format!(
                "{name},{i},{},{},{},{},{}\n",
                b.lo,
                b.hi,
                b.count,
                fmt_opt(b.mean_predicted),
                fmt_opt(b.mean_observed)
            ));
        }
    }
    out
}

/// The reliability diagram of the validation split: observed success rate against the mean
/// predicted success, bin by bin, one series per model, the first series' bin counts as bars.
pub fn calibration_chart(series: &[(&str, &Vec<CalibrationBin>)]) -> adl_figures::Chart {
    let finite = |v: f64| v.is_finite().then_some(v);
    adl_figures::Chart::Calibration(adl_figures::CalibrationChart {
        size: 480,
        title: "calibration on the validation split".into(),
        x_label: "predicted success probability".into(),
        y_label: "observed success rate".into(),
        series: series
            .iter()
            .map(|(name, bins)| adl_figures::CalibrationSeries {
                name: name.to_string(),
                bins: bins
                    .iter()
                    .map(|b| adl_figures::CalibrationBin {
                        lo: b.lo,
                        hi: b.hi,
                        count: b.count,
                        mean_predicted: finite(b.mean_predicted),
                        mean_observed: finite(b.mean_observed),
                    })
                    .collect(),
            })
            .collect(),
    })
}

/// The validation metrics as an aligned text table (MLP vs baselines).
pub fn metrics_table(cmp: &Comparison) -> String {
    let mut out = format!(
        "validation split: {} pairs from {} unseen skills (training: {} pairs, {} skills), positives {:.1} %\n",
        cmp.validation_pairs,
        cmp.validation_skills,
        cmp.train_pairs,
        cmp.train_skills,
        100.0 * cmp.mlp.positive_fraction
    );
    out.push_str(&format!(
        "{:<18} {:>8} {:>9} {:>8} {:>11} {:>8} {:>8}\n",
        "model", "ROC AUC", "acc@0.5", "Brier", "Brier(rate)", "ECE", "logloss"
    ));
    let knn_name = format!("k-NN (k = {})", cmp.knn_k);
    for (name, m) in [
        ("MLP", &cmp.mlp),
        ("logistic", &cmp.logistic),
        (knn_name.as_str(), &cmp.knn),
    ] {
        out.push_str(&format!(
            "{:<18} {:>8.4} {:>9.4} {:>8.4} {:>11.4} {:>8.4} {:>8.4}\n",
            name, m.roc_auc, m.accuracy, m.brier, m.brier_rate, m.ece, m.log_loss
        ));
    }
    out
}

/// Result of [`bench`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// Pairs in the data set.
    pub pairs: usize,
    /// Wall time of each training run, seconds.
    pub train_seconds: Vec<f64>,
    /// Median of `train_seconds`.
    pub median_train_seconds: f64,
    /// Epochs of each run.
    pub epochs: Vec<usize>,
    /// Pairs per inference batch.
    pub batch_pairs: usize,
    /// Median batched inference throughput, pairs per second.
    pub pairs_per_second: f64,
    /// Median throughput of one-pair `predict_one` calls, pairs per second.
    pub single_pairs_per_second: f64,
}

/// Train `runs` times on the data set in `data_dir` (default config with `overrides`, nothing
/// written; `on_run(run, epochs, seconds)` after each) and measure inference throughput over
/// `batches` batches of `batch_pairs` pairs.
pub fn bench(
    data_dir: &Path,
    overrides: &TrainOverrides,
    runs: usize,
    batch_pairs: usize,
    batches: usize,
    on_run: &mut dyn FnMut(usize, usize, f64),
) -> Result<BenchReport> {
    let ds = Dataset::load(data_dir)?;
    let set = training_set(&ds, overrides.split);
    let config = overrides.config(set.feature_names.len());
    let mut train_seconds = Vec::new();
    let mut epochs = Vec::new();
    let mut last = None;
    for run in 0..runs.max(1) {
        let start = Instant::now();
        let trained = adl_precond::train(&config, &set, &mut |_| {}).context("training failed")?;
        let secs = start.elapsed().as_secs_f64();
        on_run(run + 1, trained.history.len(), secs);
        train_seconds.push(secs);
        epochs.push(trained.history.len());
        last = Some(trained);
    }
    let predictor = last.expect("at least one run").predictor;
    let pairs: Vec<(&[f64], &[f64])> = (0..batch_pairs.max(1))
        .map(|i| {
            let s = &set.samples[i % set.samples.len()];
            (s.a.as_slice(), s.b.as_slice())
        })
        .collect();
    let mut rates = Vec::new();
    for _ in 0..batches.max(1) {
        let start = Instant::now();
        let p = predictor.predict(&pairs)?;
        std::hint::black_box(p);
        rates.push(pairs.len() as f64 / start.elapsed().as_secs_f64());
    }
    let mut single = Vec::new();
    for _ in 0..batches.max(1) {
        let n = 200.min(pairs.len());
        let start = Instant::now();
        for &(a, b) in &pairs[..n] {
            std::hint::black_box(predictor.predict_one(a, b)?);
        }
        single.push(n as f64 / start.elapsed().as_secs_f64());
    }
    Ok(BenchReport {
        pairs: set.samples.len(),
        median_train_seconds: adl_stats::median(&train_seconds),
        train_seconds,
        epochs,
        batch_pairs: pairs.len(),
        pairs_per_second: adl_stats::median(&rates),
        single_pairs_per_second: adl_stats::median(&single),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{
        FORMAT_VERSION, MANIFEST_FILE, Manifest, PAIRS_FILE, PairRecord, RunInfo, SKILLS_FILE,
        Summary, TASKS_FILE, pairs_to_csv,
    };

    fn names() -> Vec<String> {
        ["wall_px_m", "wall_nx_m", "wall_pz_m", "wall_nz_m"]
            .map(String::from)
            .to_vec()
    }

    /// A data set of 12 skills x 10 test tasks in 3 families: a skill succeeds on tasks of its
    /// own family (8/10 trials) and fails elsewhere (1/10).
    fn write_dataset(dir: &Path) {
        let family = |f: usize, j: usize| -> Vec<f64> {
            (0..4)
                .map(|d| ((f * 3 + d) % 5) as f64 * 0.02 + j as f64 * 0.001)
                .collect()
        };
        let mut pairs = Vec::new();
        for i in 0..12 {
            for t in 0..10 {
                let (fa, fb) = (i % 3, t % 3);
                pairs.push(PairRecord {
                    train_idx: i,
                    train_task: format!("train{i}"),
                    test_task: format!("test{t}"),
                    train_features: family(fa, i % 4),
                    test_features: family(fb, t % 4),
                    trials: 10,
                    successes: if fa == fb { 8 } else { 1 },
                });
            }
        }
        let manifest = Manifest {
            format_version: FORMAT_VERSION,
            domain: "test-domain".into(),
            feature_names: names(),
            feature_ranges: vec![(0.0, 0.1); 4],
            m: 10,
            n: 12,
            trials: 10,
            seed: 1,
            adl_version: "test".into(),
            domain_config: serde_json::json!({}),
            summary: Summary {
                n_pairs: pairs.len(),
                positive_fraction: 0.33,
                mean_success: 0.3,
                own_task_success: 0.8,
                other_family_success: 0.1,
                same_family_success: 0.8,
                n_families: 3,
            },
            run: RunInfo {
                wall_clock_s: 0.0,
                learn_s: 0.0,
                evaluate_s: 0.0,
                n_rollouts: 0,
                rollouts_per_s: 0.0,
            },
        };
        fsutil::write_atomic(
            &dir.join(PAIRS_FILE),
            &pairs_to_csv(&names(), &pairs).unwrap(),
        )
        .unwrap();
        fsutil::write_atomic(&dir.join(TASKS_FILE), b"[]\n").unwrap();
        fsutil::write_atomic(&dir.join(SKILLS_FILE), b"[]\n").unwrap();
        fsutil::write_json(&dir.join(MANIFEST_FILE), &manifest).unwrap();
    }

    #[test]
    fn geometry_split_groups_skills_that_share_a_training_feature_vector() {
        let tmp = tempfile::tempdir().unwrap();
        write_dataset(tmp.path());
        let mut ds = Dataset::load(tmp.path()).unwrap();
        for p in ds
            .pairs
            .iter_mut()
            .filter(|p| p.train_idx == 0 || p.train_idx == 5)
        {
            p.train_features = vec![0.0; 4];
        }
        let by_skill = training_set(&ds, SplitBy::Skill);
        let by_geometry = training_set(&ds, SplitBy::Geometry);
        for ((p, s), g) in ds
            .pairs
            .iter()
            .zip(&by_skill.samples)
            .zip(&by_geometry.samples)
        {
            assert_eq!(s.group, p.train_idx);
            for (q, h) in ds.pairs.iter().zip(&by_geometry.samples) {
                assert_eq!(g.group == h.group, p.train_features == q.train_features);
            }
        }
        let distinct = |set: &TrainingSet| {
            set.samples
                .iter()
                .map(|s| s.group)
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        };
        assert_eq!((distinct(&by_skill), distinct(&by_geometry)), (12, 11));
        assert_eq!("geometry".parse::<SplitBy>(), Ok(SplitBy::Geometry));
        assert!("other".parse::<SplitBy>().is_err());
    }

    #[test]
    fn train_writes_a_model_directory_that_loads_with_identical_predictions() {
        let tmp = tempfile::tempdir().unwrap();
        let data = tmp.path().join("data");
        let out = tmp.path().join("models/precond");
        write_dataset(&data);
        let overrides = TrainOverrides {
            epochs: Some(60),
            ..Default::default()
        };
        // Twice: the second run replaces the first directory.
        train_model(&data, &out, &overrides, &mut |_| {}).unwrap();
        let outcome = train_model(&data, &out, &overrides, &mut |_| {}).unwrap();
        for f in [
            CONFIG_FILE,
            WEIGHTS_FILE,
            METRICS_FILE,
            CALIBRATION_CSV,
            CALIBRATION_PNG,
        ] {
            assert!(out.join(f).is_file(), "{f} missing");
        }
        let leftovers: Vec<_> = std::fs::read_dir(out.parent().unwrap())
            .unwrap()
            .flatten()
            .collect();
        assert_eq!(leftovers.len(), 1, "temporary directories left behind");
        let metrics: serde_json::Value = fsutil::read_json(&out.join(METRICS_FILE)).unwrap();
        assert_eq!(metrics["validation"]["validation_skills"], 2);
        assert!(
            outcome.metrics.validation.mlp.roc_auc > 0.9,
            "{}",
            metrics_table(&outcome.metrics.validation)
        );
        let csv = std::fs::read_to_string(out.join(CALIBRATION_CSV)).unwrap();
        assert_eq!(csv.lines().count(), 1 + 3 * 10);
        assert!(
            std::fs::read(out.join(CALIBRATION_PNG))
                .unwrap()
                .starts_with(b"\x89PNG")
        );

        let loaded = load_model(&out, &names()).unwrap();
        assert_eq!(
            loaded.info().dataset_hash,
            Dataset::load(&data).unwrap().hash
        );
        let ds = Dataset::load(&data).unwrap();
        let q: Vec<(&[f64], &[f64])> = ds
            .pairs
            .iter()
            .map(|p| (p.train_features.as_slice(), p.test_features.as_slice()))
            .collect();
        assert_eq!(
            loaded.predict(&q).unwrap(),
            outcome.trained.predictor.predict(&q).unwrap()
        );
    }

    #[test]
    fn loading_a_mismatched_or_corrupt_model_is_a_one_line_error() {
        let tmp = tempfile::tempdir().unwrap();
        let data = tmp.path().join("data");
        let out = tmp.path().join("model");
        write_dataset(&data);
        train_model(
            &data,
            &out,
            &TrainOverrides {
                epochs: Some(2),
                ..Default::default()
            },
            &mut |_| {},
        )
        .unwrap();

        let mut other = names();
        other[0] = "something_else".into();
        let err = format!("{:#}", load_model(&out, &other).unwrap_err());
        assert!(
            err.contains("does not fit") && err.contains("something_else"),
            "{err}"
        );
        let err = format!("{:#}", load_model(&out, &names()[..3]).unwrap_err());
        assert!(err.contains("4 features"), "{err}");

        let weights = std::fs::read(out.join(WEIGHTS_FILE)).unwrap();
        std::fs::write(out.join(WEIGHTS_FILE), &weights[..weights.len() / 3]).unwrap();
        let err = format!("{:#}", load_model(&out, &names()).unwrap_err());
        assert!(
            err.contains("corrupt model weights") && !err.contains('\n'),
            "{err}"
        );

        std::fs::write(out.join(CONFIG_FILE), "{ not json").unwrap();
        let err = format!("{:#}", load_model(&out, &names()).unwrap_err());
        assert!(
            err.contains("corrupt model config") && !err.contains('\n'),
            "{err}"
        );

        let err = format!(
            "{:#}",
            load_model(&tmp.path().join("nowhere"), &names()).unwrap_err()
        );
        assert!(err.contains("cargo xtask train"), "{err}");
    }
}

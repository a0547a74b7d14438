//! The metrics file, `metrics.json` of a model directory: [`MetricsFile`], built once from a
//! training run, and what the planner reads back from it ([`skill_offset_sd`]).

use std::path::Path;

use adl_precond::{Comparison, EpochReport, Trained, TrainingSet};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::{METRICS_FILE, SplitBy};
use crate::fsutil;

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
    /// Epoch whose weights were kept (of the ensemble's first member).
    pub best_epoch: usize,
    /// Each ensemble member's kept epoch (absent for a model of one member).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub member_epochs: Vec<usize>,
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
            member_epochs: if trained.member_epochs.len() > 1 {
                trained.member_epochs.clone()
            } else {
                Vec::new()
            },
            epochs_run: trained.history.len(),
            stopped_early: trained.stopped_early,
            train_seconds: trained.seconds,
            validation_families,
            validation,
            history: trained.history.clone(),
        }
    }
}

/// How far the model in `dir` is off from one unseen skill to the next, in logits, as its
/// `metrics.json` records it (`validation.skill_offset_sd` of its [`MetricsFile`]; `None` for a
/// model directory without the file or a model trained before it was recorded, or with fewer
/// than two validation skills). A file that is not a [`MetricsFile`] is an error naming the file
/// (and the line); a value outside `0..=`[`MAX_SKILL_OFFSET_SD`] an error naming the file and
/// the field.
pub fn skill_offset_sd(dir: &Path) -> Result<Option<f64>> {
    let path = dir.join(METRICS_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let metrics: MetricsFile = fsutil::read_json(&path)?;
    match metrics.validation.skill_offset_sd {
        None => Ok(None),
        Some(sd) if (0.0..=MAX_SKILL_OFFSET_SD).contains(&sd) => Ok(Some(sd)),
        Some(sd) => bail!(
            "{}: validation.skill_offset_sd: {sd} is not a spread in logits (a number from 0 to {MAX_SKILL_OFFSET_SD})",
            path.display()
        ),
    }
}

/// How sure the model in `dir` is of its predictions ([`adl_precond::Spread`]), as its
/// `config.json` records it (`None` for a model trained before spreads were fitted). A file
/// that is not a model's config, or a spread that is not one, is an error naming the file.
pub fn spread(dir: &Path) -> Result<Option<adl_precond::Spread>> {
    let path = dir.join(super::CONFIG_FILE);
    let text = fsutil::read_to_string(&path)?;
    let info =
        adl_precond::ModelInfo::from_json(&text).with_context(|| path.display().to_string())?;
    Ok(info.spread)
}

/// The largest per-skill spread a `metrics.json` may record, logits (an offset of 100 logits
/// is certainty either way; training never records more than about 1.5 times its offset cap).
pub const MAX_SKILL_OFFSET_SD: f64 = 100.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::fixture::write_dataset;
    use crate::model::{TrainOverrides, train_model};

    #[test]
    fn the_metrics_file_reads_back_as_written_nan_metrics_and_empty_bins_included() {
        let tmp = tempfile::tempdir().unwrap();
        let (data, out) = (tmp.path().join("data"), tmp.path().join("model"));
        write_dataset(&data);
        let overrides = TrainOverrides {
            epochs: Some(5),
            ..Default::default()
        };
        let mut metrics = train_model(&data, &out, &overrides, None, &mut |_| {})
            .unwrap()
            .metrics;
        // A metric of no pairs and an empty bin are NaN, which JSON writes as null.
        metrics.validation.knn.roc_auc = f64::NAN;
        metrics.validation.calibration.mlp[0].mean_predicted = f64::NAN;
        metrics.validation.skill_offset_sd = Some(0.25);
        fsutil::write_json(&out.join(METRICS_FILE), &metrics).unwrap();
        let text = fsutil::read_to_string(&out.join(METRICS_FILE)).unwrap();
        assert!(text.contains("\"roc_auc\": null"), "{text}");
        let read: MetricsFile = fsutil::read_json(&out.join(METRICS_FILE)).unwrap();
        assert!(read.validation.knn.roc_auc.is_nan());
        assert!(read.validation.calibration.mlp[0].mean_predicted.is_nan());
        // Written again, it is the same file.
        let mut again = serde_json::to_string_pretty(&read).unwrap();
        again.push('\n');
        assert_eq!(again, text);
        assert_eq!(skill_offset_sd(&out).unwrap(), Some(0.25));

        metrics.validation.skill_offset_sd = Some(-1.0);
        fsutil::write_json(&out.join(METRICS_FILE), &metrics).unwrap();
        let err = format!("{:#}", skill_offset_sd(&out).unwrap_err());
        assert!(
            err.contains(METRICS_FILE) && err.contains("validation.skill_offset_sd: -1 is not"),
            "{err}"
        );
        metrics.validation.skill_offset_sd = None;
        fsutil::write_json(&out.join(METRICS_FILE), &metrics).unwrap();
        assert_eq!(skill_offset_sd(&out).unwrap(), None);

        // A file that is not a metrics file names the file and the line.
        std::fs::write(out.join(METRICS_FILE), "{\n  \"validation\": {}\n}\n").unwrap();
        let err = format!("{:#}", skill_offset_sd(&out).unwrap_err());
        assert!(
            err.contains(METRICS_FILE) && err.contains("line 2") && !err.contains('\n'),
            "{err}"
        );
        std::fs::remove_file(out.join(METRICS_FILE)).unwrap();
        assert_eq!(skill_offset_sd(&out).unwrap(), None);
    }
}

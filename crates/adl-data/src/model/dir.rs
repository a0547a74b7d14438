//! The model directory: its files (config, weights, metrics, calibration table and plot, and
//! any extra ones) written into a temporary sibling and swapped into place as a whole
//! ([`fsutil::replace_dir`]).

use std::path::Path;

use adl_precond::Predictor;
use anyhow::{Context, Result};

use super::{
    CALIBRATION_CSV, CALIBRATION_PNG, CONFIG_FILE, METRICS_FILE, MetricsFile, WEIGHTS_FILE,
    calibration_chart, calibration_csv,
};
use crate::fsutil;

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
    fsutil::replace_dir(out_dir, &files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::Dataset;
    use crate::model::fixture::{names, write_dataset};
    use crate::model::{TrainOverrides, load_model, metrics_table, train_model};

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
        train_model(&data, &out, &overrides, None, &mut |_| {}).unwrap();
        let outcome = train_model(&data, &out, &overrides, None, &mut |_| {}).unwrap();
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
}

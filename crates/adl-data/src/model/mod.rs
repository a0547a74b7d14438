//! Model directories: training the precondition model from a data set directory, the
//! directory it writes, loading it back, and the training benchmark; one file per job.
//!
//! A model directory (default `models/precond/`) is self-describing:
//! - `config.json`: [`adl_precond::ModelInfo`]: the [`adl_precond::PrecondConfig`] (model
//!   shape and training settings), domain name, feature names and ranges, and the hash of the
//!   data set it was trained on;
//! - `weights.bpk`: the network's parameters (burn record, burnpack format, f32);
//! - `metrics.json`: [`MetricsFile`]: validation metrics of the MLP and both baselines, the
//!   split, the best epoch and the loss history;
//! - `calibration.csv` and `calibration.png`: the reliability diagram on the validation split
//!   (predicted vs observed success; MLP blue, logistic regression orange, k-nearest neighbours
//!   green, the diagonal grey; bars along the bottom are the MLP's bin counts).
//!
//! The jobs:
//! - `train`: the training set of a data set, training with events ([`TrainEvent`]),
//!   [`train_model`] (data set in, model directory out);
//! - `metrics`: the content of `metrics.json` ([`MetricsFile`]) and what is read back from it
//!   ([`skill_offset_sd`]);
//! - `dir`: writing a model directory ([`write_model_dir`]), replaced as a whole: files are
//!   written into a temporary sibling directory that is renamed into place
//!   ([`crate::fsutil::replace_dir`]);
//! - `load`: loading one, with the feature check ([`load_model`]);
//! - `held_out`: a model measured on a data set it never saw ([`held_out_metrics`]);
//! - `calibration`: the reliability table and chart;
//! - `table`: the validation metrics as a text table;
//! - `bench`: the training benchmark.

mod bench;
mod calibration;
mod dir;
#[cfg(test)]
pub(crate) mod fixture;
mod held_out;
mod load;
mod metrics;
mod table;
mod train;

pub use bench::{BenchReport, bench};
pub use calibration::{calibration_chart, calibration_csv};
pub use dir::{write_model_dir, write_model_dir_with};
pub use held_out::{HeldOutMetrics, held_out_metrics};
pub use load::{load_model, load_model_unchecked};
pub use metrics::{LABEL_NOTE, MAX_SKILL_OFFSET_SD, MetricsFile, skill_offset_sd, spread};
pub use table::metrics_table;
pub use train::{
    DEFAULT_ENSEMBLE, DEFAULT_HELD_OUT_TEST_TASKS, Inputs, SplitBy, TrainEvent, TrainOutcome,
    TrainOverrides, held_out, train_model, train_set, training_set,
};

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

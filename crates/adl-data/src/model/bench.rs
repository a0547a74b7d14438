//! The training benchmark (`adl bench-train`): training runs timed, batched and one-pair
//! inference throughput measured; nothing written.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::{TrainOverrides, training_set};
use crate::dataset::Dataset;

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
    let set = training_set(&ds, overrides.split, None)?;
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

//! `adl train` and `adl bench-train`: train the precondition model on a gen-data output and
//! benchmark training and inference.

use std::path::PathBuf;

use adl_pipeline::train::{self, DEFAULT_DATA_DIR, DEFAULT_MODEL_DIR, SplitBy, TrainOverrides};
use anyhow::Result;

/// Flags of `adl train`.
#[derive(clap::Args)]
pub struct Args {
    /// Data set directory written by `gen-data`
    #[arg(long, default_value = DEFAULT_DATA_DIR)]
    data: PathBuf,
    /// Model directory to write (replaced as a whole)
    #[arg(long, default_value = DEFAULT_MODEL_DIR)]
    out: PathBuf,
    /// Seed of weight initialisation, validation split and batch order [default: 0]
    #[arg(long)]
    seed: Option<u64>,
    /// Hidden layer width [default: 64]
    #[arg(long)]
    hidden: Option<usize>,
    /// Maximum number of epochs (early stopping may end sooner) [default: 300]
    #[arg(long)]
    epochs: Option<usize>,
    /// Adam learning rate [default: 0.003]
    #[arg(long)]
    lr: Option<f64>,
    /// Hold validation pairs out by `skill` (unseen skills) or by `geometry` (skills learned on
    /// a training-task feature vector no training skill was learned on)
    #[arg(long, default_value = "skill")]
    split_by: SplitBy,
}

/// Flags of `adl bench-train`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Data set directory written by `gen-data`
    #[arg(long, default_value = DEFAULT_DATA_DIR)]
    data: PathBuf,
    /// Number of training runs (the median wall time is reported)
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Pairs per inference batch
    #[arg(long, default_value_t = 10_000)]
    batch: usize,
    /// Number of inference batches (the median throughput is reported)
    #[arg(long, default_value_t = 7)]
    batches: usize,
}

/// Run `adl train`.
pub fn run(args: Args) -> Result<()> {
    let overrides = TrainOverrides {
        seed: args.seed,
        hidden: args.hidden,
        epochs: args.epochs,
        lr: args.lr,
        split: args.split_by,
    };
    let outcome = train::train_model(&args.data, &args.out, &overrides, true)?;
    let m = &outcome.metrics;
    print!("{}", train::metrics_table(&m.validation));
    println!(
        "kept epoch {} of {}{}, training took {:.1} s",
        m.best_epoch,
        m.epochs_run,
        if m.stopped_early { " (early stop)" } else { "" },
        m.train_seconds
    );
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Run `adl bench-train`.
pub fn bench(args: BenchArgs) -> Result<()> {
    let r = train::bench(
        &args.data,
        &TrainOverrides::default(),
        args.runs,
        args.batch,
        args.batches,
    )?;
    let runs: Vec<String> = r
        .train_seconds
        .iter()
        .zip(&r.epochs)
        .map(|(s, e)| format!("{s:.2} s ({e} epochs)"))
        .collect();
    println!("data set: {} pairs ({})", r.pairs, args.data.display());
    println!(
        "training wall time: median {:.2} s over {} runs [{}]",
        r.median_train_seconds,
        runs.len(),
        runs.join(", ")
    );
    println!(
        "inference: {:.0} pairs/s (median over {} batches of {} pairs)",
        r.pairs_per_second, args.batches, r.batch_pairs
    );
    println!(
        "inference, one pair per call: {:.0} pairs/s",
        r.single_pairs_per_second
    );
    Ok(())
}

//! `adl train` and `adl bench-train`: train the precondition model on a gen-data output (or on
//! a lab's own CSV of pairs, `--pairs`) and benchmark training and inference.

use std::path::PathBuf;

use adl_pipeline::domains::{DEFAULT_LEGO_DATA_DIR, DEFAULT_LEGO_MODEL_DIR};
use adl_pipeline::train::{self, DEFAULT_DATA_DIR, DEFAULT_MODEL_DIR, SplitBy, TrainOverrides};
use anyhow::{Result, bail};

use crate::DomainArg;

/// Flags of `adl train`.
#[derive(clap::Args)]
pub struct Args {
    /// Task domain of the data set: block-insertion or lego (sets the defaults of --data, --out
    /// and --split-by; the data set's manifest must name the same domain)
    #[arg(long, value_enum, default_value_t = DomainArg::BlockInsertion)]
    domain: DomainArg,
    /// Data set directory written by `gen-data` [default: out/gen-data; lego:
    /// out/gen-data-lego]
    #[arg(long)]
    data: Option<PathBuf>,
    /// Model directory to write (replaced as a whole) [default: models/precond; lego:
    /// models/precond-lego]
    #[arg(long)]
    out: Option<PathBuf>,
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
    /// Hold validation pairs out by `skill` (unseen skills), by `geometry` (skills learned on
    /// a training-task feature vector no training skill was learned on) or by `family` (skills
    /// learned on task families, Lego parts, that no training skill was learned on) [default:
    /// skill; lego: family]
    #[arg(long, conflicts_with = "pairs")]
    split_by: Option<SplitBy>,
    /// Own data: a CSV of (train task, test task, outcome) pairs (format in README, "Labs with
    /// their own robot"); needs --features, --schema or a schema file beside the CSV
    /// (`<stem>.schema.toml|json` or `schema.toml|json`); --out defaults to out/own-model
    #[arg(long, conflicts_with_all = ["data", "domain"])]
    pairs: Option<PathBuf>,
    /// With --pairs: the feature names, comma-separated (columns train_<f> and test_<f>,
    /// ranges from the data, outcome successes + trials or success, group train_task)
    #[arg(
        long,
        requires = "pairs",
        conflicts_with = "schema",
        value_delimiter = ','
    )]
    features: Option<Vec<String>>,
    /// With --pairs: a schema file (TOML or JSON) naming the feature columns, their ranges,
    /// the outcome and the group column [default: the schema file beside the CSV]
    #[arg(long, requires = "pairs")]
    schema: Option<PathBuf>,
}

/// Default model directory of `train --pairs`.
pub const DEFAULT_OWN_MODEL_DIR: &str = "out/own-model";

/// `adl train --pairs`: train on a lab's own CSV.
fn run_own(args: &Args, pairs: &std::path::Path) -> Result<()> {
    use adl_pipeline::own_data::{Schema, schema_beside, train_own};
    let (schema, beside) = match (&args.features, &args.schema) {
        (Some(names), _) => (Schema::from_feature_names(names), None),
        (None, Some(path)) => (Schema::load(path)?, None),
        (None, None) => match schema_beside(pairs) {
            Some(path) => (Schema::load(&path)?, Some(path)),
            None => bail!(
                "{}: no schema (pass --features a,b,c or --schema FILE, or put schema.toml beside the CSV)",
                pairs.display()
            ),
        },
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OWN_MODEL_DIR));
    let overrides = TrainOverrides {
        seed: args.seed,
        hidden: args.hidden,
        epochs: args.epochs,
        lr: args.lr,
        split: SplitBy::Skill,
    };
    let (m, data) = train_own(pairs, &schema, &out, &overrides, true)?;
    if let Some(path) = beside {
        println!("schema: {} (beside the CSV)", path.display());
    }
    println!(
        "split by {}: validation skills {}",
        data.schema
            .group
            .as_deref()
            .map_or("training-task features".to_string(), |g| format!(
                "column {g}"
            )),
        m.validation_families.join(", ")
    );
    print_metrics(&m, &out);
    Ok(())
}

/// The validation table, the kept epoch and where the model went.
fn print_metrics(m: &train::MetricsFile, out: &std::path::Path) {
    print!("{}", train::metrics_table(&m.validation));
    println!(
        "kept epoch {} of {}{}, training took {:.1} s",
        m.best_epoch,
        m.epochs_run,
        if m.stopped_early { " (early stop)" } else { "" },
        m.train_seconds
    );
    println!("wrote {}", out.display());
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
    if let Some(pairs) = &args.pairs {
        return run_own(&args, pairs);
    }
    let (data_dir, out_dir, split, name) = match args.domain {
        DomainArg::BlockInsertion => (
            DEFAULT_DATA_DIR,
            DEFAULT_MODEL_DIR,
            SplitBy::Skill,
            "block-insertion",
        ),
        DomainArg::Lego => (
            DEFAULT_LEGO_DATA_DIR,
            DEFAULT_LEGO_MODEL_DIR,
            SplitBy::Family,
            "lego",
        ),
    };
    let data = args.data.unwrap_or_else(|| PathBuf::from(data_dir));
    let out = args.out.unwrap_or_else(|| PathBuf::from(out_dir));
    let manifest = data.join(adl_pipeline::dataset::MANIFEST_FILE);
    if let Ok(m) = adl_pipeline::fsutil::read_json::<serde_json::Value>(&manifest)
        && let Some(domain) = m["domain"].as_str()
        && domain != name
    {
        bail!(
            "{} holds a {domain} data set, not {name} (pass --domain {domain})",
            data.display()
        );
    }
    let overrides = TrainOverrides {
        seed: args.seed,
        hidden: args.hidden,
        epochs: args.epochs,
        lr: args.lr,
        split: args.split_by.unwrap_or(split),
    };
    let outcome = train::train_model(&data, &out, &overrides, true)?;
    let m = &outcome.metrics;
    if m.split_by == SplitBy::Family {
        println!(
            "split by family: the validation skills were learned on {} (families the model never saw)",
            m.validation_families.join(", ")
        );
    }
    print_metrics(m, &out);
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

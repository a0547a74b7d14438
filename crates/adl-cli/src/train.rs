//! `adl train` and `adl bench-train`: flags in, `adl_commands::train` (or the training
//! benchmark) called, the validation table printed.

use std::path::PathBuf;

use adl_commands::train::{OwnData, PatchRequest, TrainRequest};
use adl_data::model::{self, Inputs, SplitBy, TrainEvent, TrainOverrides};
use anyhow::Result;

use crate::flags::{DomainArg, per_domain};
use crate::progress::Progress;

/// Flags of `adl train`.
#[derive(clap::Args)]
pub struct Args {
    /// The data set's domain (sets the defaults of --data, --out and --split-by; the data set's
    /// manifest must name the same domain)
    #[command(flatten)]
    domain: DomainArg,
    /// Data set directory written by `gen-data`
    #[arg(long, help = format!("Data set directory written by `gen-data` {}", per_domain(|d| d.data.into())))]
    data: Option<PathBuf>,
    /// Model directory to write (replaced as a whole)
    #[arg(long, help = format!("Model directory to write (replaced as a whole) {}; with --pairs: {}", per_domain(|d| d.model.into()), adl_commands::train::DEFAULT_OWN_MODEL_DIR))]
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
    /// learned on task families, Lego parts, that no training skill was learned on)
    #[arg(long, conflicts_with = "pairs", help = format!("Hold validation pairs out by `skill` (unseen skills), by `geometry` (skills learned on a training-task feature vector no training skill was learned on) or by `family` (skills learned on task families, Lego parts, that no training skill was learned on) {}", per_domain(|d| format!("{:?}", d.split).to_lowercase())))]
    split_by: Option<SplitBy>,
    /// What the model sees: `skill`, the two tasks and the skill's description where the
    /// domain gives one (block insertion: its strategy, push and tilt), or `tasks`, the two
    /// tasks only (the paper's model)
    #[arg(long, default_value = "skill")]
    inputs: Inputs,
    /// After training, fit an isotonic map from the network's probability to the validation
    /// skills' success rates and predict through it (its validation metrics are then in-sample)
    #[arg(long)]
    calibrate: bool,
    /// Members of the deep ensemble: networks trained alike from different seeds, whose mean
    /// is the prediction and whose disagreement its spread (1: one network, as in the paper)
    #[arg(long, default_value_t = adl_data::model::DEFAULT_ENSEMBLE)]
    ensemble: usize,
    /// Fraction of the distinct test tasks held out of training, so the validation skills are
    /// also measured on tasks never trained on (as a plan's are) and the spread fitted there
    /// (0: none held out, as in the paper) [default: 0.2; Lego, whose test tasks are all its
    /// part images: 0]
    #[arg(long)]
    held_out_test_tasks: Option<f64>,
    /// Own data: a CSV of (train task, test task, outcome) pairs (format in crates/adl-data's
    /// README, "Own data"); needs --features, --schema or a schema file beside the CSV
    /// (`<stem>.schema.toml|json` or `schema.toml|json`)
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
    /// With --pairs: do not train a model, patch this trained one with the outcomes of the
    /// CSV (a logit shift fitted on them, see --patch-form; columns train_<f>, test_<f> of its
    /// features, and skill_<name> of its skill features where known, as `session --record`
    /// writes them) into --out [default: out/patched-model; it may be the base itself]
    #[arg(
        long,
        requires = "pairs",
        conflicts_with_all = ["seed", "hidden", "epochs", "lr", "calibrate", "held_out_test_tasks"]
    )]
    base: Option<PathBuf>,
    /// With --base: what the fit adapts, `shift` (the logit shift alone) or `affine` (shift
    /// and slope; outcomes of a plan's acts cover too narrow a band of predictions to tell
    /// the slope from the shift, so `shift` is the default)
    #[arg(long, requires = "base", default_value = "shift", value_parser = ["shift", "affine"])]
    patch_form: String,
}

/// Run `adl train`.
pub fn run(args: Args) -> Result<()> {
    if let (Some(base), Some(pairs)) = (&args.base, &args.pairs) {
        let (out, report) = adl_commands::train::patch(&PatchRequest {
            base: base.clone(),
            own: OwnData {
                pairs: pairs.clone(),
                features: args.features,
                schema: args.schema,
            },
            out: args.out,
            form: adl_commands::train::PatchForm::parse(&args.patch_form)
                .expect("clap allows only the forms' names"),
        })?;
        println!("{}", report.describe());
        println!("wrote {}", out.display());
        return Ok(());
    }
    let request = TrainRequest {
        domain: args.domain.name,
        data: args.data,
        out: args.out,
        overrides: TrainOverrides {
            seed: args.seed,
            hidden: args.hidden,
            epochs: args.epochs,
            lr: args.lr,
            inputs: args.inputs,
            calibrate: args.calibrate,
            ensemble: Some(args.ensemble),
            held_out_test_tasks: args.held_out_test_tasks,
            ..TrainOverrides::default()
        },
        split: args.split_by,
        own: args.pairs.map(|pairs| OwnData {
            pairs,
            features: args.features,
            schema: args.schema,
        }),
    };
    let own = request.own.is_some();
    let mut bar: Option<Progress> = None;
    let report = adl_commands::train::train(&request, &mut |event| {
        if let Some(line) = event.describe() {
            match &bar {
                Some(b) => b.println(&line),
                None => eprintln!("{line}"),
            }
        }
        match event {
            TrainEvent::Start { max_epochs, .. } => {
                bar = Some(Progress::new("train: epoch", max_epochs as u64));
            }
            TrainEvent::Epoch(r) => {
                if let Some(b) = &bar {
                    b.set_position(
                        r.epoch as u64,
                        &format!(
                            "train loss {:.4}, val loss {:.4} (best {:.4} at epoch {})",
                            r.train_loss, r.val_loss, r.best_val_loss, r.best_epoch
                        ),
                    );
                }
            }
            TrainEvent::Done(_) => {
                if let Some(b) = bar.take() {
                    b.finish();
                }
            }
        }
    })?;
    let m = &report.metrics;
    if own {
        if let Some(path) = &report.schema_beside {
            println!("schema: {} (beside the CSV)", path.display());
        }
        println!(
            "split by {}: validation skills {}",
            report
                .group
                .as_deref()
                .map_or("training-task features".to_string(), |g| format!(
                    "column {g}"
                )),
            m.validation_families.join(", ")
        );
    } else if m.split_by == SplitBy::Family {
        println!(
            "split by family: the validation skills were learned on {} (families the model never saw)",
            m.validation_families.join(", ")
        );
    }
    print!("{}", model::metrics_table(&m.validation));
    println!(
        "kept epoch {} of {}{}, training took {:.1} s",
        m.best_epoch,
        m.epochs_run,
        if m.stopped_early { " (early stop)" } else { "" },
        m.train_seconds
    );
    println!("wrote {}", report.out.display());
    Ok(())
}

/// Flags of `adl bench-train`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Data set directory written by `gen-data`
    #[arg(long, default_value = adl_commands::domains::BLOCK_INSERTION.data)]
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

/// Run `adl bench-train`.
pub fn bench(args: BenchArgs) -> Result<()> {
    let r = model::bench(
        &args.data,
        &TrainOverrides::default(),
        args.runs,
        args.batch,
        args.batches,
        &mut |run, epochs, secs| {
            eprintln!("bench-train: run {run}: {epochs} epochs in {secs:.2} s")
        },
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

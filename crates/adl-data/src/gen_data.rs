//! `gen-data`: run Algorithm 1 into a data set directory, resumably and shardably.
//!
//! Layout of an output directory while a run is under way:
//! - `progress/header.json`: the run's parameters, domain configuration and the test tasks S.
//!   A rerun with other parameters into the same directory is refused.
//! - `progress/iter-NNNNN.json`: one file per finished outer iteration (training task, skill,
//!   outcomes), written atomically the moment it finishes. Killing the job loses at most the
//!   iterations that were running; rerunning the same command skips the finished ones.
//! - `progress/shard-I-of-K.json`: written when shard I of K has finished (wall time of it).
//! - with `--acquire` ([`crate::acquire`]): `progress/batch-BB.json`, one file per finished
//!   batch of labels (the pairs chosen, their outcomes, the time spent choosing them); the
//!   iteration files then hold each skill and its own-task check only. A batch is the unit of
//!   resumption: killing the job loses at most the batch under way.
//!
//! When every iteration is present (a one-machine run, or [`merge`] over the shards' directories),
//! the data set files of [`crate::dataset`] are assembled from the progress files alone; they
//! depend only on the parameters, never on thread count, sharding or interruptions.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use adl_domain::{Domain, Progress};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::acquire::{self, Acquire, Belief, Counts, Label};
use crate::algorithm1::{self, Iteration, Params, TaskEntry};
use crate::dataset::{self, FORMAT_VERSION, Manifest, PairRecord, RunInfo, Summary};
use crate::fsutil;

/// Default number of test tasks m: 64 slot positions per skill trace each skill's transfer basin
/// (README, "Data generation").
pub const DEFAULT_M: usize = 64;
/// Default number of training tasks n (learned skills): the block-insertion distribution is
/// continuous, so every skill is new; 96 skills cover the environments' wall geometries at many
/// distances and leave 19 unseen skills for a validation split by skill.
pub const DEFAULT_N: usize = 96;
/// Default executions per pair.
pub const DEFAULT_TRIALS: u32 = 10;
/// Default base seed.
pub const DEFAULT_SEED: u64 = 1;

/// Which part of the outer loop this machine runs: iterations `i` with `i % count == index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based shard index.
    pub index: usize,
    /// Number of shards k.
    pub count: usize,
}

impl Shard {
    /// The whole loop on one machine.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parse `I/K` (0-based I, 0 <= I < K).
    pub fn parse(text: &str) -> Result<Self> {
        let (i, k) = text
            .split_once('/')
            .with_context(|| format!("shard {text:?} is not of the form I/K (e.g. 0/4)"))?;
        let index: usize = i
            .trim()
            .parse()
            .with_context(|| format!("shard index {i:?} is not a number"))?;
        let count: usize = k
            .trim()
            .parse()
            .with_context(|| format!("shard count {k:?} is not a number"))?;
        ensure!(count >= 1, "shard count must be at least 1");
        ensure!(
            index < count,
            "shard index {index} is out of range for {count} shards (0..={})",
            count - 1
        );
        Ok(Self { index, count })
    }

    /// Whether outer iteration `i` belongs to this shard.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// Options of a gen-data run.
#[derive(Clone, Debug)]
pub struct GenDataOptions {
    /// Algorithm 1 parameters.
    pub params: Params,
    /// Output directory.
    pub out: PathBuf,
    /// The part of the outer loop to run.
    pub shard: Shard,
    /// Worker threads (`None`: one per core). Results do not depend on it.
    pub threads: Option<usize>,
    /// Active Algorithm 1: label at most this budget, chosen in batches by the model
    /// ([`crate::acquire`]); `None`: every pair, `trials` times (the paper's).
    pub acquire: Option<Acquire>,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct GenDataOutcome {
    /// Iterations computed by this invocation.
    pub computed: usize,
    /// Iterations found finished from an earlier invocation.
    pub resumed: usize,
    /// With `--acquire`: batches of labels computed by this invocation.
    pub batches: usize,
    /// The manifest, when the data set was assembled (one shard, or the last missing piece).
    pub manifest: Option<Manifest>,
}

/// `progress/header.json`: everything that identifies a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Header {
    format_version: u32,
    domain: String,
    domain_config: Value,
    feature_names: Vec<String>,
    feature_ranges: Vec<(f64, f64)>,
    params: Params,
    adl_version: String,
    test_tasks: Vec<TaskEntry<Value>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    acquire: Option<Acquire>,
}

/// `progress/batch-BB.json`: one batch of active Algorithm 1.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct BatchDone {
    batch: usize,
    labels: Vec<Label>,
    /// Seconds training the model that chose the batch (0 for the first).
    train_s: f64,
    /// Seconds executing it.
    evaluate_s: f64,
}

/// `progress/shard-I-of-K.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ShardDone {
    shard: Shard,
    wall_clock_s: f64,
}

fn progress_dir(out: &Path) -> PathBuf {
    out.join("progress")
}

fn iteration_path(out: &Path, i: usize) -> PathBuf {
    progress_dir(out).join(format!("iter-{i:05}.json"))
}

fn batch_path(out: &Path, b: usize) -> PathBuf {
    progress_dir(out).join(format!("batch-{b:02}.json"))
}

fn shard_path(out: &Path, shard: Shard) -> PathBuf {
    progress_dir(out).join(format!("shard-{}-of-{}.json", shard.index, shard.count))
}

/// Check Algorithm 1's parameters.
pub fn validate_params(params: &Params) -> Result<()> {
    ensure!(
        params.m > 0,
        "--m must be at least 1 (the number of test tasks)"
    );
    ensure!(
        params.n > 0,
        "--n must be at least 1 (the number of training tasks)"
    );
    ensure!(params.trials > 0, "--trials must be at least 1");
    Ok(())
}

/// The phase [`gen_data`] reports its progress under: one unit per skill of the shard, the
/// ones finished by an earlier run counted at once.
pub const PHASE: &str = "gen-data: skills";

/// The phase of active Algorithm 1's batches: one unit per batch.
pub const BATCH_PHASE: &str = "gen-data: batches";

/// The phase of training the model that chooses a batch: one unit per epoch.
pub const CHOOSE_PHASE: &str = "gen-data: choosing (epochs)";

/// Run (or resume) Algorithm 1 for `domain` into `options.out`; `on_progress` hears of every
/// finished skill (phase [`PHASE`]).
pub fn gen_data<D: Domain>(
    domain: &D,
    domain_config: Value,
    options: &GenDataOptions,
    on_progress: &Progress,
) -> Result<GenDataOutcome> {
    let started = Instant::now();
    let params = options.params;
    validate_params(&params)?;
    ensure!(
        options.shard.count <= params.n,
        "{} shards for n = {} training tasks would leave shards empty",
        options.shard.count,
        params.n
    );
    if let Some(t) = options.threads {
        ensure!(t >= 1, "--threads must be at least 1");
    }
    if let Some(a) = &options.acquire {
        a.validate(&params)?;
        ensure!(
            options.shard == Shard::WHOLE,
            "--acquire runs on one machine: each batch is chosen by a model of the batches before it (leave --shard out)"
        );
    }
    if let Some(ground) = domain.ground_set() {
        for (flag, count) in [("--m", params.m), ("--n", params.n)] {
            ensure!(
                count <= ground.len(),
                "{flag} {count} exceeds the {} tasks of the {} domain's ground set (tasks are drawn without replacement)",
                ground.len(),
                domain.name()
            );
        }
    }
    let out = &options.out;
    std::fs::create_dir_all(progress_dir(out))
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    // Fail early (before hours of work) if the directory is not writable.
    fsutil::write_atomic(&progress_dir(out).join(".writable"), b"")
        .with_context(|| format!("output directory {} is not writable", out.display()))?;

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;

    pool.install(|| {
        let test_tasks = algorithm1::sample_test_tasks(domain, &params);
        let header = Header {
            format_version: FORMAT_VERSION,
            domain: domain.name().to_string(),
            domain_config,
            feature_names: domain.feature_names(),
            feature_ranges: domain.feature_ranges(),
            params,
            adl_version: env!("CARGO_PKG_VERSION").to_string(),
            test_tasks: test_tasks
                .iter()
                .map(to_value_entry)
                .collect::<Result<_>>()?,
            acquire: options.acquire,
        };
        check_or_write_header(out, &header)?;
        // With --acquire, the skills are learned and checked on their own task first, and
        // labelled afterwards, batch by batch.
        let evaluated: &[TaskEntry<D::Task>] = if options.acquire.is_some() {
            &[]
        } else {
            &test_tasks
        };

        let mine: Vec<usize> = (0..params.n)
            .filter(|&i| options.shard.contains(i))
            .collect();
        let finished = finished_iterations(out, params.n)?;
        let todo: Vec<usize> = mine
            .iter()
            .copied()
            .filter(|i| !finished.contains(i))
            .collect();
        let resumed = mine.len() - todo.len();

        let total = mine.len() as u64;
        let done = std::sync::atomic::AtomicU64::new(resumed as u64);
        on_progress(PHASE, resumed as u64, total);
        let write_error = std::sync::Mutex::new(None);
        let on_done = |it: &Iteration<D::Task, D::Skill>| {
            let result = to_value_iteration(it)
                .and_then(|record| fsutil::write_json(&iteration_path(out, it.train_idx), &record));
            if let Err(e) = result {
                write_error
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(e);
            }
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            on_progress(PHASE, d, total);
        };
        algorithm1::get_training_data(domain, &params, evaluated, &todo, &on_done);
        if let Some(e) = write_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(e);
        }
        let batches = match &options.acquire {
            Some(a) => label_batches(domain, &header, a, &test_tasks, out, on_progress)?,
            None => 0,
        };
        let previous = std::fs::read(shard_path(out, options.shard))
            .ok()
            .and_then(|b| serde_json::from_slice::<ShardDone>(&b).ok())
            .map_or(0.0, |d| d.wall_clock_s);
        let wall = if todo.is_empty() && batches == 0 {
            previous
        } else {
            previous + started.elapsed().as_secs_f64()
        };
        fsutil::write_json(
            &shard_path(out, options.shard),
            &ShardDone {
                shard: options.shard,
                wall_clock_s: wall,
            },
        )?;

        let manifest = if finished_iterations(out, params.n)?.len() == params.n {
            Some(assemble(out, std::slice::from_ref(out))?)
        } else {
            None
        };
        Ok(GenDataOutcome {
            computed: todo.len(),
            batches,
            resumed,
            manifest,
        })
    })
}

/// Active Algorithm 1's batches ([`crate::acquire`]) after every skill is learned: each batch
/// not on disk yet is chosen (the first spread evenly, the others by a model trained on the
/// labels before them), executed and written. Returns the number of batches computed.
fn label_batches<D: Domain>(
    domain: &D,
    header: &Header,
    a: &Acquire,
    test_tasks: &[TaskEntry<D::Task>],
    out: &Path,
    on_progress: &Progress,
) -> Result<usize> {
    let params = header.params;
    let iterations = read_iterations(std::slice::from_ref(&out.to_path_buf()), params.n)?;
    let skills: Vec<D::Skill> = iterations
        .iter()
        .map(|it| {
            serde_json::from_value(it.skill.clone()).with_context(|| {
                format!(
                    "{}: the skill is not one of the {} domain's",
                    iteration_path(out, it.train_idx).display(),
                    domain.name()
                )
            })
        })
        .collect::<Result<_>>()?;
    let tasks: Vec<D::Task> = test_tasks.iter().map(|e| e.task.clone()).collect();
    let describes = !domain.skill_feature_names().is_empty();
    let described: Vec<Option<Vec<f64>>> = skills
        .iter()
        .map(|s| describes.then(|| domain.skill_features(s)))
        .collect();
    let mut counts = Counts::new(params.n, params.m);
    let mut computed = 0;
    for b in 0..a.batches {
        on_progress(BATCH_PHASE, b as u64, a.batches as u64);
        let path = batch_path(out, b);
        if path.is_file() {
            read_batch(out, b, &mut counts)?;
            continue;
        }
        let budget = a.batch_rollouts(b);
        let started = Instant::now();
        let requests = if b == 0 {
            acquire::spread_evenly(&counts, params.trials, budget, params.seed)
        } else {
            let beliefs = beliefs(
                domain,
                header,
                a,
                b,
                &iterations,
                &described,
                &counts,
                on_progress,
            )
            .with_context(|| format!("batch {b}: the model that chooses it"))?;
            acquire::choose(&counts, &beliefs, params.trials, budget, params.seed)
        };
        let train_s = if b == 0 {
            0.0
        } else {
            started.elapsed().as_secs_f64()
        };
        let started = Instant::now();
        let labels = acquire::execute(domain, &params, &skills, &tasks, &requests);
        let done = BatchDone {
            batch: b,
            labels,
            train_s,
            evaluate_s: started.elapsed().as_secs_f64(),
        };
        counts.add(&done.labels)?;
        fsutil::write_json(&path, &done)?;
        computed += 1;
    }
    on_progress(BATCH_PHASE, a.batches as u64, a.batches as u64);
    Ok(computed)
}

/// Batch `b` of the run in `out`, its labels added to `counts`.
fn read_batch(out: &Path, b: usize, counts: &mut Counts) -> Result<BatchDone> {
    let path = batch_path(out, b);
    let done: BatchDone = fsutil::read_json(&path)?;
    ensure!(
        done.batch == b,
        "{} records batch {} (expected {b})",
        path.display(),
        done.batch
    );
    counts
        .add(&done.labels)
        .with_context(|| format!("{}", path.display()))?;
    Ok(done)
}

/// The beliefs of the model that chooses batch `b` about every pair (entry `i * m + j`):
/// the default precondition model with `a`'s ensemble, trained on `counts` (each pair's
/// success rate, grouped by skill); `described[i]`: skill i's description, where the domain
/// describes its skills.
#[allow(clippy::too_many_arguments)]
fn beliefs<D: Domain>(
    domain: &D,
    header: &Header,
    a: &Acquire,
    b: usize,
    iterations: &[Iteration<Value, Value>],
    described: &[Option<Vec<f64>>],
    counts: &Counts,
    on_progress: &Progress,
) -> Result<Vec<Belief>> {
    let params = header.params;
    let skill_names = domain.skill_feature_names();
    let m = params.m;
    let mut samples = Vec::new();
    for (k, (&t, &s)) in counts.trials.iter().zip(&counts.successes).enumerate() {
        if t > 0 {
            let (i, j) = (k / m, k % m);
            samples.push(adl_precond::Sample {
                a: iterations[i].train.features.clone(),
                b: header.test_tasks[j].features.clone(),
                skill: described[i].clone().unwrap_or_default(),
                target: f64::from(s) / f64::from(t),
                group: i,
            });
        }
    }
    let set = adl_precond::TrainingSet {
        domain: header.domain.clone(),
        dataset_hash: format!("gen-data --acquire, batch {b}"),
        feature_names: header.feature_names.clone(),
        feature_ranges: header.feature_ranges.clone(),
        skill_feature_names: skill_names.clone(),
        skill_feature_ranges: domain.skill_feature_ranges(),
        samples,
    };
    let overrides = crate::model::TrainOverrides {
        seed: Some(Acquire::train_seed(&params, b)),
        epochs: a.max_epochs,
        ensemble: Some(a.ensemble),
        ..Default::default()
    };
    let mut config = overrides.config(set.feature_names.len());
    config.skill_features = skill_names.len();
    let trained = adl_precond::train(&config, &set, &mut |r| {
        on_progress(CHOOSE_PHASE, r.epoch as u64, r.max_epochs as u64)
    })?;
    let pairs: Vec<adl_precond::Described<'_>> = (0..params.n * m)
        .map(|k| {
            let (i, j) = (k / m, k % m);
            (
                iterations[i].train.features.as_slice(),
                header.test_tasks[j].features.as_slice(),
                described[i].as_deref(),
            )
        })
        .collect();
    Ok(trained
        .predictor
        .predict_spread(&pairs)?
        .into_iter()
        .map(|p| Belief {
            p: p.p,
            member_sd: p.member_sd,
        })
        .collect())
}

/// Join the progress of shard directories into a complete data set in `out` (which may be one of
/// them). The result is identical to a one-machine run with the same parameters.
pub fn merge(out: &Path, shard_dirs: &[PathBuf]) -> Result<Manifest> {
    ensure!(
        !shard_dirs.is_empty(),
        "merge needs at least one shard directory"
    );
    let header = read_header(&shard_dirs[0])?;
    for dir in &shard_dirs[1..] {
        let other = read_header(dir)?;
        ensure!(
            other == header,
            "{} and {} are shards of different runs (parameters or domain differ)",
            shard_dirs[0].display(),
            dir.display()
        );
    }
    std::fs::create_dir_all(progress_dir(out))
        .with_context(|| format!("cannot create {}", out.display()))?;
    if !shard_dirs.iter().any(|d| same_dir(d, out)) {
        check_or_write_header(out, &header)?;
    }
    assemble(out, shard_dirs)
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

fn to_value_entry<T: Serialize>(e: &TaskEntry<T>) -> Result<TaskEntry<Value>> {
    Ok(TaskEntry {
        id: e.id.clone(),
        family: e.family.clone(),
        features: e.features.clone(),
        task: serde_json::to_value(&e.task)?,
    })
}

fn to_value_iteration<T: Serialize, S: Serialize>(
    it: &Iteration<T, S>,
) -> Result<Iteration<Value, Value>> {
    Ok(Iteration {
        train_idx: it.train_idx,
        train: to_value_entry(&it.train)?,
        skill: serde_json::to_value(&it.skill)?,
        successes: it.successes.clone(),
        own_successes: it.own_successes,
        learn_s: it.learn_s,
        evaluate_s: it.evaluate_s,
        rollouts: it.rollouts,
    })
}

fn read_header(dir: &Path) -> Result<Header> {
    let path = progress_dir(dir).join("header.json");
    ensure!(
        path.is_file(),
        "{} holds no gen-data run (no progress/header.json)",
        dir.display()
    );
    fsutil::read_json(&path)
}

fn check_or_write_header(out: &Path, header: &Header) -> Result<()> {
    let path = progress_dir(out).join("header.json");
    if path.is_file() {
        let existing = read_header(out)?;
        if &existing != header {
            bail!(
                "{} holds a run with other parameters or another domain configuration; use another --out or delete it",
                out.display()
            );
        }
        Ok(())
    } else {
        fsutil::write_json(&path, header)
    }
}

/// Indices of iterations whose progress file exists and parses.
fn finished_iterations(out: &Path, n: usize) -> Result<BTreeSet<usize>> {
    let mut done = BTreeSet::new();
    for i in 0..n {
        let path = iteration_path(out, i);
        if path.is_file() {
            let it: Iteration<Value, Value> = fsutil::read_json(&path)?;
            ensure!(
                it.train_idx == i,
                "{} records iteration {} (expected {i})",
                path.display(),
                it.train_idx
            );
            done.insert(i);
        }
    }
    Ok(done)
}

/// Every iteration `0..n` from the progress of `dirs` (the first holding it), in order; an
/// error naming the missing ones.
fn read_iterations(dirs: &[PathBuf], n: usize) -> Result<Vec<Iteration<Value, Value>>> {
    let mut iterations: BTreeMap<usize, Iteration<Value, Value>> = BTreeMap::new();
    for dir in dirs {
        for i in 0..n {
            let path = iteration_path(dir, i);
            if path.is_file() && !iterations.contains_key(&i) {
                iterations.insert(i, fsutil::read_json(&path)?);
            }
        }
    }
    let missing: Vec<usize> = (0..n).filter(|i| !iterations.contains_key(i)).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
        bail!(
            "{} of {} skills are missing (iterations {}{}); run the missing shards first",
            missing.len(),
            n,
            shown.join(", "),
            if missing.len() > 10 { ", ..." } else { "" }
        );
    }
    Ok(iterations.into_values().collect())
}

/// A pair record of skill `it` on test task `tau_prime`.
fn pair(
    it: &Iteration<Value, Value>,
    tau_prime: &TaskEntry<Value>,
    trials: u32,
    successes: u32,
) -> PairRecord {
    PairRecord {
        train_idx: it.train_idx,
        train_task: it.train.id.clone(),
        test_task: tau_prime.id.clone(),
        train_features: it.train.features.clone(),
        test_features: tau_prime.features.clone(),
        trials,
        successes,
    }
}

/// Assemble the data set files in `out` from the progress of `dirs`.
fn assemble(out: &Path, dirs: &[PathBuf]) -> Result<Manifest> {
    let header = read_header(&dirs[0])?;
    let params = header.params;
    let mut wall_clock_s = 0.0;
    for dir in dirs {
        if let Ok(entries) = std::fs::read_dir(progress_dir(dir)) {
            for entry in entries.flatten() {
                if entry.file_name().to_string_lossy().starts_with("shard-") {
                    let done: ShardDone = fsutil::read_json(&entry.path())?;
                    wall_clock_s += done.wall_clock_s;
                }
            }
        }
    }
    let iterations = read_iterations(dirs, params.n)?;

    // (pair, whether the skill's task and the test task are of one family)
    let mut pairs = Vec::with_capacity(params.n * params.m);
    let mut same_family = Vec::with_capacity(params.n * params.m);
    let (mut evaluate_s, mut n_rollouts) = (0.0, 0);
    let mut train_s = None;
    match &header.acquire {
        None => {
            for it in &iterations {
                ensure!(
                    it.successes.len() == params.m,
                    "iteration {} has {} outcomes for m = {}",
                    it.train_idx,
                    it.successes.len(),
                    params.m
                );
                for (tau_prime, &successes) in header.test_tasks.iter().zip(&it.successes) {
                    pairs.push(pair(it, tau_prime, params.trials, successes));
                    same_family.push(tau_prime.family == it.train.family);
                }
            }
        }
        Some(a) => {
            let mut counts = Counts::new(params.n, params.m);
            let mut spent = 0.0;
            for b in 0..a.batches {
                let path = batch_path(&dirs[0], b);
                ensure!(
                    path.is_file(),
                    "batch {b} of {} is missing ({}); run gen-data again to finish it",
                    a.batches,
                    path.display()
                );
                let done = read_batch(&dirs[0], b, &mut counts)?;
                evaluate_s += done.evaluate_s;
                spent += done.train_s;
            }
            train_s = Some(spent);
            n_rollouts += counts.total();
            for (k, (&t, &s)) in counts.trials.iter().zip(&counts.successes).enumerate() {
                if t > 0 {
                    let (it, tau_prime) =
                        (&iterations[k / params.m], &header.test_tasks[k % params.m]);
                    pairs.push(pair(it, tau_prime, t, s));
                    same_family.push(tau_prime.family == it.train.family);
                }
            }
        }
    }
    let summary = summarize(&header, &iterations, &pairs, &same_family);
    evaluate_s += iterations.iter().map(|it| it.evaluate_s).sum::<f64>();
    n_rollouts += iterations.iter().map(|it| it.rollouts).sum::<u64>();
    let run = RunInfo {
        wall_clock_s,
        learn_s: iterations.iter().map(|it| it.learn_s).sum(),
        evaluate_s,
        n_rollouts,
        rollouts_per_s: if wall_clock_s > 0.0 {
            n_rollouts as f64 / wall_clock_s
        } else {
            0.0
        },
        acquire_train_s: train_s,
    };
    let manifest = Manifest {
        format_version: FORMAT_VERSION,
        domain: header.domain.clone(),
        feature_names: header.feature_names.clone(),
        feature_ranges: header.feature_ranges.clone(),
        m: params.m,
        n: params.n,
        trials: params.trials,
        seed: params.seed,
        adl_version: header.adl_version.clone(),
        domain_config: header.domain_config.clone(),
        acquire: header.acquire,
        summary,
        run,
    };

    #[derive(Serialize)]
    struct Tasks<'a> {
        test: &'a [TaskEntry<Value>],
        train: Vec<&'a TaskEntry<Value>>,
    }
    #[derive(Serialize)]
    struct SkillEntry<'a> {
        train_idx: usize,
        train_task: &'a str,
        skill: &'a Value,
    }
    let tasks = Tasks {
        test: &header.test_tasks,
        train: iterations.iter().map(|it| &it.train).collect(),
    };
    let skills: Vec<SkillEntry> = iterations
        .iter()
        .map(|it| SkillEntry {
            train_idx: it.train_idx,
            train_task: &it.train.id,
            skill: &it.skill,
        })
        .collect();
    fsutil::write_atomic(
        &out.join(dataset::PAIRS_FILE),
        &dataset::pairs_to_csv(&header.feature_names, &pairs)?,
    )?;
    fsutil::write_json(&out.join(dataset::TASKS_FILE), &tasks)?;
    fsutil::write_json(&out.join(dataset::SKILLS_FILE), &skills)?;
    // Last: a directory with a manifest is a complete data set.
    fsutil::write_json(&out.join(dataset::MANIFEST_FILE), &manifest)?;
    Ok(manifest)
}

fn summarize(
    header: &Header,
    iterations: &[Iteration<Value, Value>],
    pairs: &[PairRecord],
    same_family: &[bool],
) -> Summary {
    let trials = header.params.trials as f64;
    let mean = |xs: &[f64]| {
        if xs.is_empty() {
            f64::NAN
        } else {
            xs.iter().sum::<f64>() / xs.len() as f64
        }
    };
    let rates: Vec<f64> = pairs.iter().map(PairRecord::success_rate).collect();
    let (mut same, mut other) = (Vec::new(), Vec::new());
    for (&rate, &same_family) in rates.iter().zip(same_family) {
        if same_family {
            same.push(rate)
        } else {
            other.push(rate)
        }
    }
    let families: BTreeSet<&str> = header
        .test_tasks
        .iter()
        .map(|t| t.family.as_str())
        .chain(iterations.iter().map(|it| it.train.family.as_str()))
        .collect();
    Summary {
        n_pairs: pairs.len(),
        positive_fraction: mean(
            &rates
                .iter()
                .map(|&r| f64::from(u8::from(r >= 0.5)))
                .collect::<Vec<_>>(),
        ),
        mean_success: mean(&rates),
        own_task_success: mean(
            &iterations
                .iter()
                .map(|it| it.own_successes as f64 / trials)
                .collect::<Vec<_>>(),
        ),
        same_family_success: mean(&same),
        other_family_success: mean(&other),
        n_families: families.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use adl_domain::no_progress;
    use adl_domain::toy::Toy;

    fn gen_data(domain: &Toy, config: Value, options: &GenDataOptions) -> Result<GenDataOutcome> {
        super::gen_data(domain, config, options, &no_progress)
    }

    fn options(out: &Path, shard: Shard, threads: usize) -> GenDataOptions {
        GenDataOptions {
            params: Params {
                m: 6,
                n: 8,
                trials: 4,
                seed: 9,
            },
            out: out.to_path_buf(),
            shard,
            threads: Some(threads),
            acquire: None,
        }
    }

    fn identity(dir: &Path) -> Vec<Vec<u8>> {
        crate::dataset::identity(dir).unwrap()
    }

    #[test]
    fn identical_data_sets_for_any_thread_count_and_sharding() {
        let tmp = tempfile::tempdir().unwrap();
        let one = tmp.path().join("one");
        let outcome = gen_data(
            &Toy::default(),
            Value::Null,
            &options(&one, Shard::WHOLE, 1),
        )
        .unwrap();
        assert_eq!(outcome.computed, 8);
        assert_eq!(outcome.manifest.unwrap().summary.n_pairs, 48);

        let two = tmp.path().join("two");
        gen_data(
            &Toy::default(),
            Value::Null,
            &options(&two, Shard::WHOLE, 2),
        )
        .unwrap();
        assert_eq!(identity(&one), identity(&two));

        let shards: Vec<PathBuf> = (0..3)
            .map(|i| tmp.path().join(format!("shard{i}")))
            .collect();
        for (i, dir) in shards.iter().enumerate() {
            let o = gen_data(
                &Toy::default(),
                Value::Null,
                &options(dir, Shard { index: i, count: 3 }, 2),
            )
            .unwrap();
            assert!(
                o.manifest.is_none(),
                "a single shard must not assemble a data set"
            );
        }
        let merged = tmp.path().join("merged");
        merge(&merged, &shards).unwrap();
        assert_eq!(identity(&one), identity(&merged));

        let loaded = dataset::Dataset::load(&merged).unwrap();
        assert_eq!(loaded.pairs.len(), 48);
        assert_eq!(loaded.hash, dataset::Dataset::load(&one).unwrap().hash);
    }

    #[test]
    fn resume_after_interruption_gives_the_same_files() {
        let tmp = tempfile::tempdir().unwrap();
        let full = tmp.path().join("full");
        gen_data(
            &Toy::default(),
            Value::Null,
            &options(&full, Shard::WHOLE, 2),
        )
        .unwrap();

        // Interrupted run: only some iterations finished, one progress file was half-written
        // by a crash (a temporary file, never renamed into place).
        let part = tmp.path().join("part");
        gen_data(
            &Toy::default(),
            Value::Null,
            &options(&part, Shard { index: 1, count: 2 }, 2),
        )
        .unwrap();
        std::fs::write(progress_dir(&part).join(".tmpXYZ"), b"{\"train_idx\": ").unwrap();
        assert!(!part.join("manifest.json").exists());
        let resumed = gen_data(
            &Toy::default(),
            Value::Null,
            &options(&part, Shard::WHOLE, 1),
        )
        .unwrap();
        assert_eq!((resumed.resumed, resumed.computed), (4, 4));
        assert_eq!(identity(&full), identity(&part));
        // Running again finds everything done.
        let again = gen_data(
            &Toy::default(),
            Value::Null,
            &options(&part, Shard::WHOLE, 1),
        )
        .unwrap();
        assert_eq!((again.resumed, again.computed), (8, 0));
    }

    #[test]
    fn other_parameters_in_the_same_directory_are_refused() {
        let tmp = tempfile::tempdir().unwrap();
        gen_data(
            &Toy::default(),
            Value::Null,
            &options(tmp.path(), Shard::WHOLE, 1),
        )
        .unwrap();
        let mut other = options(tmp.path(), Shard::WHOLE, 1);
        other.params.trials = 5;
        let err = gen_data(&Toy::default(), Value::Null, &other)
            .unwrap_err()
            .to_string();
        assert!(err.contains("other parameters"), "{err}");
    }

    #[test]
    fn merge_reports_missing_shards() {
        let tmp = tempfile::tempdir().unwrap();
        let a = tmp.path().join("a");
        gen_data(
            &Toy::default(),
            Value::Null,
            &options(&a, Shard { index: 0, count: 2 }, 1),
        )
        .unwrap();
        let err = merge(&tmp.path().join("m"), &[a]).unwrap_err().to_string();
        assert!(err.contains("4 of 8 skills are missing"), "{err}");
    }

    #[test]
    fn bad_parameters_are_errors() {
        let tmp = tempfile::tempdir().unwrap();
        for (m, n, trials, needle) in [(0, 1, 1, "--m"), (1, 0, 1, "--n"), (1, 1, 0, "--trials")] {
            let mut o = options(tmp.path(), Shard::WHOLE, 1);
            o.params = Params {
                m,
                n,
                trials,
                seed: 1,
            };
            let err = gen_data(&Toy::default(), Value::Null, &o)
                .unwrap_err()
                .to_string();
            assert!(err.contains(needle), "{err}");
        }
        assert!(
            Shard::parse("2/2")
                .unwrap_err()
                .to_string()
                .contains("out of range")
        );
        assert!(Shard::parse("x").is_err());
        assert_eq!(Shard::parse("1/3").unwrap(), Shard { index: 1, count: 3 });
        let mut o = options(tmp.path(), Shard { index: 0, count: 9 }, 1);
        o.out = tmp.path().join("s");
        assert!(
            gen_data(&Toy::default(), Value::Null, &o)
                .unwrap_err()
                .to_string()
                .contains("shards")
        );
    }

    fn acquiring(out: &Path, threads: usize) -> GenDataOptions {
        GenDataOptions {
            acquire: Some(Acquire {
                rollouts: 60,
                batches: 3,
                ensemble: 2,
                max_epochs: Some(15),
            }),
            ..options(out, Shard::WHOLE, threads)
        }
    }

    #[test]
    fn active_algorithm_1_spends_its_budget_in_batches_deterministically_and_resumes() {
        let tmp = tempfile::tempdir().unwrap();
        let one = tmp.path().join("one");
        let o = gen_data(&Toy::default(), Value::Null, &acquiring(&one, 1)).unwrap();
        assert_eq!((o.computed, o.batches), (8, 3));
        let manifest = o.manifest.unwrap();
        assert_eq!(manifest.acquire.unwrap().rollouts, 60);
        assert!(manifest.run.acquire_train_s.is_some());
        // Own-task checks (8 skills x 4 trials) and the 60 labels.
        assert_eq!(manifest.run.n_rollouts, 8 * 4 + 60);
        let ds = dataset::Dataset::load(&one).unwrap();
        assert_eq!(
            ds.pairs.iter().map(|p| u64::from(p.trials)).sum::<u64>(),
            60
        );
        assert!(ds.pairs.iter().all(|p| (1..=4).contains(&p.trials)));
        assert_eq!(manifest.summary.n_pairs, ds.pairs.len());
        // Batch 0 gave every skill its turn; the later ones went where the model chose.
        let skills: BTreeSet<usize> = ds.pairs.iter().map(|p| p.train_idx).collect();
        assert_eq!(skills.len(), 8);

        // The skills are uniform Algorithm 1's, and so is a pair labelled as often.
        let uniform = tmp.path().join("uniform");
        gen_data(
            &Toy::default(),
            Value::Null,
            &options(&uniform, Shard::WHOLE, 2),
        )
        .unwrap();
        let full = dataset::Dataset::load(&uniform).unwrap();
        assert_eq!(
            std::fs::read(one.join(dataset::SKILLS_FILE)).unwrap(),
            std::fs::read(uniform.join(dataset::SKILLS_FILE)).unwrap()
        );
        for p in ds.pairs.iter().filter(|p| p.trials == 4) {
            let q = full
                .pairs
                .iter()
                .find(|q| q.train_idx == p.train_idx && q.test_task == p.test_task)
                .unwrap();
            assert_eq!(p.successes, q.successes);
        }

        // Two threads, the same files; killed after a batch, resumed to the same files.
        let two = tmp.path().join("two");
        gen_data(&Toy::default(), Value::Null, &acquiring(&two, 2)).unwrap();
        assert_eq!(identity(&one), identity(&two));
        std::fs::remove_file(batch_path(&two, 2)).unwrap();
        std::fs::remove_file(batch_path(&two, 1)).unwrap();
        std::fs::remove_file(two.join(dataset::MANIFEST_FILE)).unwrap();
        let again = gen_data(&Toy::default(), Value::Null, &acquiring(&two, 1)).unwrap();
        assert_eq!((again.computed, again.resumed, again.batches), (0, 8, 2));
        assert_eq!(identity(&one), identity(&two));

        // Another budget into the same directory is refused, and so is a shard.
        let mut other = acquiring(&one, 1);
        other.acquire.as_mut().unwrap().rollouts = 61;
        let err = gen_data(&Toy::default(), Value::Null, &other)
            .unwrap_err()
            .to_string();
        assert!(err.contains("other parameters"), "{err}");
        let sharded = GenDataOptions {
            shard: Shard { index: 0, count: 2 },
            ..acquiring(&tmp.path().join("s"), 1)
        };
        let err = gen_data(&Toy::default(), Value::Null, &sharded)
            .unwrap_err()
            .to_string();
        assert!(err.contains("one machine"), "{err}");
        // A budget of the whole grid is uniform gen-data.
        let mut whole = acquiring(&tmp.path().join("w"), 1);
        whole.acquire.as_mut().unwrap().rollouts = 8 * 6 * 4;
        let err = gen_data(&Toy::default(), Value::Null, &whole)
            .unwrap_err()
            .to_string();
        assert!(err.contains("uniform gen-data"), "{err}");
    }

    #[test]
    fn unwritable_output_directory_is_an_error() {
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("a-file");
        std::fs::write(&file, b"x").unwrap();
        let err = gen_data(
            &Toy::default(),
            Value::Null,
            &options(&file.join("sub"), Shard::WHOLE, 1),
        )
        .unwrap_err();
        assert!(
            format!("{err:#}").contains("cannot create output directory"),
            "{err:#}"
        );
    }
}

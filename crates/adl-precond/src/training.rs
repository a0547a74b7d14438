//! Training: the [`TrainingSet`], the validation [`Split`] by training task, seeded Adam
//! training with early stopping ([`train`]) and the comparison with the baselines
//! ([`compare_on_validation`]).

use std::collections::BTreeSet;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::log_sigmoid;
use burn::tensor::{Tensor, TensorData};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::baselines::{KNearestNeighbours, LogisticRegression};
use crate::metrics::{CALIBRATION_BINS, CalibrationBin, Metrics, calibration_bins};
use crate::predictor::cpu_device;
use crate::{
    InputEncoder, MODEL_FORMAT_VERSION, ModelInfo, PrecondConfig, PrecondError, PrecondMlp,
    Predictor,
};

/// One labelled pair: a skill learned on a task with features `a`, run on a task with features
/// `b`, succeeded with rate `target`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Features of the training task (the skill's task).
    pub a: Vec<f64>,
    /// Features of the test task.
    pub b: Vec<f64>,
    /// The skill's description (`Domain::skill_features`); empty when the set has no skill
    /// features.
    pub skill: Vec<f64>,
    /// Observed success rate in [0, 1].
    pub target: f64,
    /// Group id: the training task (skill) index. The validation split never separates a group.
    pub group: usize,
}

/// Everything [`train`] needs, as plain vectors (no dependency on the data set format).
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingSet {
    /// Domain name, recorded in the model.
    pub domain: String,
    /// Hash of the data set, recorded in the model.
    pub dataset_hash: String,
    /// Feature names (k), in vector order.
    pub feature_names: Vec<String>,
    /// `(min, max)` of each feature, used for input normalisation.
    pub feature_ranges: Vec<(f64, f64)>,
    /// Skill feature names (s, possibly none), in description order.
    pub skill_feature_names: Vec<String>,
    /// `(min, max)` of each skill feature.
    pub skill_feature_ranges: Vec<(f64, f64)>,
    /// The pairs.
    pub samples: Vec<Sample>,
}

impl TrainingSet {
    fn validate(&self, config: &PrecondConfig) -> Result<(), PrecondError> {
        let bad = |m: String| Err(PrecondError::InvalidTrainingSet(m));
        let k = self.feature_names.len();
        if self.feature_ranges.len() != k {
            return bad(format!(
                "{k} feature names but {} ranges",
                self.feature_ranges.len()
            ));
        }
        if config.features != k {
            return bad(format!(
                "config expects {} features, the set has {k}",
                config.features
            ));
        }
        let sk = self.skill_feature_names.len();
        if self.skill_feature_ranges.len() != sk {
            return bad(format!(
                "{sk} skill feature names but {} ranges",
                self.skill_feature_ranges.len()
            ));
        }
        if config.skill_features != 0 && config.skill_features != sk {
            return bad(format!(
                "config expects {} skill features, the set has {sk}",
                config.skill_features
            ));
        }
        if self.samples.is_empty() {
            return bad("no samples".into());
        }
        for (i, s) in self.samples.iter().enumerate() {
            if s.a.len() != k || s.b.len() != k {
                return bad(format!(
                    "sample {i} has {} and {} features, expected {k}",
                    s.a.len(),
                    s.b.len()
                ));
            }
            if !(0.0..=1.0).contains(&s.target) {
                return bad(format!("sample {i} has target {} outside [0, 1]", s.target));
            }
            if s.skill.len() != sk {
                return bad(format!(
                    "sample {i} has {} skill features, expected {sk}",
                    s.skill.len()
                ));
            }
            if s.a
                .iter()
                .chain(&s.b)
                .chain(&s.skill)
                .any(|v| !v.is_finite())
            {
                return bad(format!("sample {i} has a non-finite feature"));
            }
        }
        Ok(())
    }
}

/// A split of the samples by group (training task).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Split {
    /// Indices of the training samples.
    pub train: Vec<usize>,
    /// Indices of the validation samples.
    pub validation: Vec<usize>,
    /// Groups (skills) whose samples are in the validation split, sorted.
    pub validation_groups: Vec<usize>,
    /// Number of groups in the training split.
    pub train_groups: usize,
    /// The validation samples whose test task is held out of training too
    /// (`PrecondConfig::held_out_test_tasks`), a subset of `validation`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unseen_tasks: Vec<usize>,
}

/// Hold out `round(fraction * groups)` groups (at least one, and at least one left for
/// training), chosen by a seeded shuffle: validation pairs come from skills never trained on.
pub fn split_by_group(groups: &[usize], fraction: f64, seed: u64) -> Result<Split, PrecondError> {
    let mut unique: Vec<usize> = groups
        .iter()
        .copied()
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    if unique.len() < 2 {
        return Err(PrecondError::InvalidTrainingSet(format!(
            "a validation split by training task needs at least 2 training tasks, found {}",
            unique.len()
        )));
    }
    let n_val = ((fraction * unique.len() as f64).round() as usize).clamp(1, unique.len() - 1);
    unique.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x5b11_7000));
    let val: BTreeSet<usize> = unique[..n_val].iter().copied().collect();
    let (validation, train): (Vec<usize>, Vec<usize>) =
        (0..groups.len()).partition(|&i| val.contains(&groups[i]));
    Ok(Split {
        train,
        validation,
        validation_groups: val.into_iter().collect(),
        train_groups: unique.len() - n_val,
        unseen_tasks: Vec::new(),
    })
}

/// Progress of one epoch, reported to the callback of [`train`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// Epoch number, from 1.
    pub epoch: usize,
    /// Configured maximum number of epochs.
    pub max_epochs: usize,
    /// Mean binary cross-entropy over the epoch's training batches.
    #[serde(deserialize_with = "crate::metrics::nan_if_null")]
    pub train_loss: f64,
    /// Binary cross-entropy on the validation split after the epoch.
    #[serde(deserialize_with = "crate::metrics::nan_if_null")]
    pub val_loss: f64,
    /// Epoch with the lowest validation loss so far.
    pub best_epoch: usize,
    /// The lowest validation loss so far.
    #[serde(deserialize_with = "crate::metrics::nan_if_null")]
    pub best_val_loss: f64,
}

/// The result of [`train`].
#[derive(Debug)]
pub struct Trained {
    /// The model with the weights of the best epoch.
    pub predictor: Predictor,
    /// The split that was used.
    pub split: Split,
    /// One report per epoch run (of member 0; the others train alike).
    pub history: Vec<EpochReport>,
    /// Epoch whose weights were kept (lowest validation loss), of member 0.
    pub best_epoch: usize,
    /// Each ensemble member's kept epoch.
    pub member_epochs: Vec<usize>,
    /// Whether training stopped before `max_epochs` because of the patience.
    pub stopped_early: bool,
    /// Wall-clock seconds of the training loop.
    pub seconds: f64,
}

/// Binary cross-entropy of logits against soft targets, as f64: softplus(z) - t z.
fn bce_from_logit(z: f64, t: f64) -> f64 {
    z.max(0.0) + (-z.abs()).exp().ln_1p() - t * z
}

/// Train the MLP on `set` with `config`: inputs encoded by [`InputEncoder`], binary
/// cross-entropy against the success rates, Adam, mini-batches in a seeded order, a validation
/// split by training task ([`split_by_group`]) and early stopping on the validation loss (the
/// best epoch's weights are returned). Runs on burn's NdArray CPU backend with autodiff.
/// `progress` is called after every epoch. The same config and set give the same weights.
pub fn train(
    config: &PrecondConfig,
    set: &TrainingSet,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<Trained, PrecondError> {
    config.validate()?;
    set.validate(config)?;
    let start = Instant::now();
    let described = config.skill_features > 0;
    // A model of the tasks only records (and encodes) no skill features.
    let (skill_names, skill_ranges) = if described {
        (
            set.skill_feature_names.clone(),
            set.skill_feature_ranges.clone(),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    let encoder = InputEncoder::with_skill(
        set.feature_ranges.clone(),
        skill_ranges.clone(),
        config.input_layout,
    );
    let width = encoder.width();
    // With skill features every sample is two rows: described, then with the skill unknown
    // (the prediction before a demonstration teaches it); both rows of a sample are on the
    // same side of the split.
    let copies = if described { 2 } else { 1 };
    let mut rows = Vec::with_capacity(set.samples.len() * copies * width);
    for s in &set.samples {
        if described {
            rows.extend(
                encoder
                    .encode_described(&s.a, &s.b, Some(&s.skill))?
                    .into_iter()
                    .map(|v| v as f32),
            );
        }
        rows.extend(encoder.encode(&s.a, &s.b)?.into_iter().map(|v| v as f32));
    }
    let targets: Vec<f32> = set
        .samples
        .iter()
        .flat_map(|s| std::iter::repeat_n(s.target as f32, copies))
        .collect();
    let groups: Vec<usize> = set.samples.iter().map(|s| s.group).collect();
    let mut split = split_by_group(&groups, config.validation_fraction, config.seed)?;
    hold_out_test_tasks(&mut split, set, config.held_out_test_tasks, config.seed)?;
    let rows_of = |idx: &[usize]| -> Vec<usize> {
        idx.iter()
            .flat_map(|&i| (0..copies).map(move |c| i * copies + c))
            .collect()
    };
    let val_rows = rows_of(&split.validation);

    let (val_x, val_y) = gather(&rows, &targets, width, &val_rows);
    let data = MemberData {
        rows: &rows,
        targets: &targets,
        width,
        copies,
        train: &split.train,
        val_x: &val_x,
        val_y: &val_y,
    };
    // Member 0 reports its epochs on this thread; the others train beside it, each on its own
    // thread (every member is a pure function of its seed, so threads change nothing).
    let results: Vec<Result<Member, PrecondError>> = std::thread::scope(|scope| {
        let others: Vec<_> = (1..config.ensemble)
            .map(|m| {
                let data = &data;
                scope.spawn(move || {
                    train_member(config, member_seed(config.seed, m), data, &mut |_| {})
                })
            })
            .collect();
        let first = train_member(config, config.seed, &data, progress);
        std::iter::once(first)
            .chain(others.into_iter().map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(PrecondError::InvalidConfig(
                        "an ensemble member's training panicked".into(),
                    ))
                })
            }))
            .collect()
    });
    let members = results.into_iter().collect::<Result<Vec<Member>, _>>()?;
    let (history, best_epoch, stopped_early) = (
        members[0].history.clone(),
        members[0].best_epoch,
        members[0].stopped_early,
    );
    let member_epochs: Vec<usize> = members.iter().map(|m| m.best_epoch).collect();
    let best_models: Vec<PrecondMlp> = members.into_iter().map(|m| m.model).collect();
    let info = ModelInfo {
        format_version: MODEL_FORMAT_VERSION,
        config: config.clone(),
        domain: set.domain.clone(),
        feature_names: set.feature_names.clone(),
        feature_ranges: set.feature_ranges.clone(),
        dataset_hash: set.dataset_hash.clone(),
        skill_feature_names: skill_names,
        skill_feature_ranges: skill_ranges,
        calibration: None,
        spread: None,
        spread_unknown: None,
        patch: None,
    };
    let mut predictor = Predictor::new(info.clone(), best_models)?;
    if config.calibrate {
        // The validation pairs as the model predicts them, described and (with skill features)
        // not: one map for both.
        let val: Vec<&Sample> = split.validation.iter().map(|&i| &set.samples[i]).collect();
        let described: Vec<crate::Described<'_>> = val
            .iter()
            .map(|s| (s.a.as_slice(), s.b.as_slice(), Some(s.skill.as_slice())))
            .collect();
        let mut pairs: Vec<(f64, f64)> = predictor
            .predict_described(&described)?
            .into_iter()
            .zip(val.iter().map(|s| s.target))
            .collect();
        if config.skill_features > 0 {
            let plain: Vec<(&[f64], &[f64])> = described.iter().map(|&(a, b, _)| (a, b)).collect();
            pairs.extend(
                predictor
                    .predict(&plain)?
                    .into_iter()
                    .zip(val.iter().map(|s| s.target)),
            );
        }
        let calibration = crate::Isotonic::fit(&pairs);
        predictor = predictor.with_info(ModelInfo {
            calibration,
            ..info
        })?;
    }
    // How sure the model is: fitted on the validation skills as the model now predicts them.
    let mut info = predictor.info().clone();
    let spread_pairs = if split.unseen_tasks.is_empty() {
        &split.validation
    } else {
        &split.unseen_tasks
    };
    info.spread = fit_spread(&predictor, set, spread_pairs, true)?;
    if config.skill_features > 0 {
        info.spread_unknown = fit_spread(&predictor, set, spread_pairs, false)?;
    }
    let predictor = predictor.with_info(info)?;
    Ok(Trained {
        predictor,
        split,
        history,
        best_epoch,
        member_epochs,
        stopped_early,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Hold `fraction` of the distinct test tasks (by feature vector, chosen by a seeded shuffle)
/// out of training: their pairs leave `split.train`, and the validation pairs on them are
/// `split.unseen_tasks`. Nothing with fraction 0.
fn hold_out_test_tasks(
    split: &mut Split,
    set: &TrainingSet,
    fraction: f64,
    seed: u64,
) -> Result<(), PrecondError> {
    if fraction == 0.0 {
        return Ok(());
    }
    let key = |s: &Sample| -> Vec<u64> { s.b.iter().map(|v| v.to_bits()).collect() };
    let mut tasks: Vec<Vec<u64>> = set
        .samples
        .iter()
        .map(key)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    if tasks.len() < 2 {
        return Ok(());
    }
    let n_held = ((fraction * tasks.len() as f64).round() as usize).clamp(1, tasks.len() - 1);
    tasks.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x7e57_7a5c));
    let held: BTreeSet<Vec<u64>> = tasks.into_iter().take(n_held).collect();
    split
        .train
        .retain(|&i| !held.contains(&key(&set.samples[i])));
    split.unseen_tasks = split
        .validation
        .iter()
        .copied()
        .filter(|&i| held.contains(&key(&set.samples[i])))
        .collect();
    if split.train.is_empty() {
        return Err(PrecondError::InvalidTrainingSet(
            "holding test tasks out left no training pair (lower held_out_test_tasks)".into(),
        ));
    }
    Ok(())
}

/// The rows `idx` of row-major `rows` (each `width` wide) and their targets.
fn gather(rows: &[f32], targets: &[f32], width: usize, idx: &[usize]) -> (Vec<f32>, Vec<f32>) {
    let mut x = Vec::with_capacity(idx.len() * width);
    let mut y = Vec::with_capacity(idx.len());
    for &i in idx {
        x.extend_from_slice(&rows[i * width..(i + 1) * width]);
        y.push(targets[i]);
    }
    (x, y)
}

/// The seed of ensemble member `m` (member 0: the config's own seed).
fn member_seed(seed: u64, m: usize) -> u64 {
    if m == 0 {
        seed
    } else {
        seed ^ (m as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
    }
}

/// The encoded data every member trains on.
struct MemberData<'a> {
    /// Row-major encoded rows, `copies` per sample.
    rows: &'a [f32],
    /// One target per row.
    targets: &'a [f32],
    width: usize,
    copies: usize,
    /// The training split's sample indices.
    train: &'a [usize],
    /// The validation rows and their targets.
    val_x: &'a [f32],
    val_y: &'a [f32],
}

/// One trained member.
struct Member {
    model: PrecondMlp,
    history: Vec<EpochReport>,
    best_epoch: usize,
    stopped_early: bool,
}

/// Train one member from `seed` (its initial weights and batch order; the split is shared).
fn train_member(
    config: &PrecondConfig,
    seed: u64,
    data: &MemberData<'_>,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<Member, PrecondError> {
    let plain = cpu_device();
    let device = plain.clone().autodiff();
    let (width, copies) = (data.width, data.copies);
    let gather = |idx: &[usize]| gather(data.rows, data.targets, width, idx);
    let val_n = data.val_y.len();
    let val_input =
        Tensor::<2>::from_data(TensorData::new(data.val_x.to_vec(), [val_n, width]), &plain);
    let val_y = data.val_y;
    let mut model = PrecondMlp::new(width, config.hidden, seed, &device);
    let mut optim = AdamConfig::new().init();
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(0xba7c_0000));
    // Each epoch sees every training sample once: with skill features, as one of its two rows
    // at random (skill dropout with rate 1/2), so an epoch costs what it costs without them.
    let mut order = data.train.to_vec();
    let mut epoch_rows = Vec::with_capacity(order.len());
    let mut history = Vec::new();
    let (mut best_epoch, mut best_val, mut best_model) = (0, f64::INFINITY, model.valid());
    let mut stopped_early = false;
    for epoch in 1..=config.max_epochs {
        order.shuffle(&mut rng);
        epoch_rows.clear();
        for &i in &order {
            let copy = if copies > 1 {
                rng.random_range(0..copies)
            } else {
                0
            };
            epoch_rows.push(i * copies + copy);
        }
        let mut loss_sum = 0.0;
        for batch in epoch_rows.chunks(config.batch_size) {
            let (x, y) = gather(batch);
            let n = batch.len();
            let x = Tensor::<2>::from_data(TensorData::new(x, [n, width]), &device);
            let y = Tensor::<2>::from_data(TensorData::new(y, [n, 1]), &device);
            let z = model.forward_logits(x);
            let one_minus_y = y.clone().neg().add_scalar(1.0);
            let loss = (y * log_sigmoid(z.clone()) + one_minus_y * log_sigmoid(z.neg()))
                .neg()
                .mean();
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            loss_sum += loss.into_scalar::<f32>() as f64 * n as f64;
            model = optim.step(config.learning_rate, model, grads);
        }
        let train_loss = loss_sum / epoch_rows.len() as f64;
        let snapshot = model.valid();
        let logits = snapshot.forward_logits(val_input.clone()).into_data();
        let val_loss = logits
            .iter::<f32>()
            .zip(val_y)
            .map(|(z, &t)| bce_from_logit(z as f64, t as f64))
            .sum::<f64>()
            / val_n as f64;
        if !val_loss.is_finite() || !train_loss.is_finite() {
            return Err(PrecondError::InvalidConfig(format!(
                "training diverged at epoch {epoch} (loss {train_loss}, validation loss {val_loss}); lower the learning rate"
            )));
        }
        if val_loss < best_val - 1e-7 {
            (best_epoch, best_val, best_model) = (epoch, val_loss, snapshot);
        }
        let report = EpochReport {
            epoch,
            max_epochs: config.max_epochs,
            train_loss,
            val_loss,
            best_epoch,
            best_val_loss: best_val,
        };
        progress(&report);
        history.push(report);
        if epoch - best_epoch >= config.patience && epoch < config.max_epochs {
            stopped_early = true;
            break;
        }
    }
    Ok(Member {
        model: best_model,
        history,
        best_epoch,
        stopped_early,
    })
}

/// The [`crate::Spread`] of `predictor` on the validation samples: each skill's offset with
/// its members' spread, the skills described (`described`, where the model takes
/// descriptions) or not.
fn fit_spread(
    predictor: &Predictor,
    set: &TrainingSet,
    validation: &[usize],
    described: bool,
) -> Result<Option<crate::Spread>, PrecondError> {
    let val: Vec<&Sample> = validation.iter().map(|&i| &set.samples[i]).collect();
    let pairs: Vec<crate::Described<'_>> = val
        .iter()
        .map(|s| {
            let skill = described.then_some(s.skill.as_slice());
            (s.a.as_slice(), s.b.as_slice(), skill)
        })
        .collect();
    let predicted = predictor.predict_spread(&pairs)?;
    let probs: Vec<f64> = predicted.iter().map(|p| p.p).collect();
    let rates: Vec<f64> = val.iter().map(|s| s.target).collect();
    let groups: Vec<usize> = val.iter().map(|s| s.group).collect();
    let mut spread_of: std::collections::BTreeMap<usize, (f64, usize)> = Default::default();
    for (p, &g) in predicted.iter().zip(&groups) {
        let e = spread_of.entry(g).or_default();
        e.0 += p.member_sd * p.member_sd;
        e.1 += 1;
    }
    let skills: Vec<(f64, f64)> = crate::metrics::skill_offsets(&probs, &rates, &groups)
        .into_iter()
        .map(|(g, e)| {
            let (sum, n) = spread_of[&g];
            (e, (sum / n as f64).sqrt())
        })
        .collect();
    Ok(crate::Spread::fit(&skills))
}

/// Reliability bins of the three predictors on the validation split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationCurves {
    /// The MLP.
    pub mlp: Vec<CalibrationBin>,
    /// Logistic regression.
    pub logistic: Vec<CalibrationBin>,
    /// k-nearest neighbours.
    pub knn: Vec<CalibrationBin>,
}

/// Validation metrics of the MLP and the two baselines, fitted on the same training split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Training pairs.
    pub train_pairs: usize,
    /// Validation pairs.
    pub validation_pairs: usize,
    /// Training tasks (skills) in the training split.
    pub train_skills: usize,
    /// Training tasks (skills) in the validation split.
    pub validation_skills: usize,
    /// The MLP (given each validation skill's description, when it takes one).
    pub mlp: Metrics,
    /// The same MLP with the skills not described (what it predicts before a demonstration
    /// teaches a skill); only for a model with skill features.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mlp_undescribed: Option<Metrics>,
    /// The MLP on the validation pairs whose test task no training pair ran on either (the
    /// situation of every plan's tasks), skills described; only when test tasks were held out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mlp_unseen_tasks: Option<Metrics>,
    /// The spread of the MLP's per-skill offsets on those pairs, in logits (as
    /// `skill_offset_sd`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unseen_tasks_skill_offset_sd: Option<f64>,
    /// Logistic regression on the same inputs ([`LogisticRegression`]).
    pub logistic: Metrics,
    /// k-nearest neighbours ([`KNearestNeighbours`]).
    pub knn: Metrics,
    /// The `k` chosen on the training split.
    pub knn_k: usize,
    /// Reliability bins (10, equal width) of each predictor.
    pub calibration: CalibrationCurves,
    /// How far the MLP is off from one validation skill to the next, in logits
    /// ([`crate::metrics::skill_offset_sd`]); `None` with fewer than two validation skills.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skill_offset_sd: Option<f64>,
}

/// Evaluate the trained MLP and fit and evaluate the baselines on the same split of `set`.
pub fn compare_on_validation(
    trained: &Trained,
    set: &TrainingSet,
) -> Result<Comparison, PrecondError> {
    let split = &trained.split;
    let encoder = trained.predictor.encoder();
    let pick = |idx: &[usize]| -> Vec<&Sample> { idx.iter().map(|&i| &set.samples[i]).collect() };
    let (train, val) = (pick(&split.train), pick(&split.validation));
    let rates: Vec<f64> = val.iter().map(|s| s.target).collect();

    let described = trained.predictor.skill_features() > 0;
    let pairs: Vec<crate::Described<'_>> = val
        .iter()
        .map(|s| (s.a.as_slice(), s.b.as_slice(), Some(s.skill.as_slice())))
        .collect();
    let mlp = trained.predictor.predict_described(&pairs)?;
    let mlp_undescribed = if described {
        let plain: Vec<(&[f64], &[f64])> = pairs.iter().map(|&(a, b, _)| (a, b)).collect();
        Some(Metrics::compute(
            &trained.predictor.predict(&plain)?,
            &rates,
        ))
    } else {
        None
    };

    let encode = |ss: &[&Sample]| -> Result<Vec<Vec<f64>>, PrecondError> {
        ss.iter()
            .map(|s| encoder.encode_described(&s.a, &s.b, Some(&s.skill)))
            .collect()
    };
    let logistic_model = LogisticRegression::fit(
        &encode(&train)?,
        &train.iter().map(|s| s.target).collect::<Vec<_>>(),
    );
    let logistic = logistic_model.predict(&encode(&val)?);

    let nn = KNearestNeighbours::fit(
        &train
            .iter()
            .map(|s| encoder.normalise(&s.a))
            .collect::<Vec<_>>(),
        &train
            .iter()
            .map(|s| encoder.normalise(&s.b))
            .collect::<Vec<_>>(),
        train.iter().map(|s| s.target).collect(),
        &train.iter().map(|s| s.group).collect::<Vec<_>>(),
    );
    let queries: Vec<(Vec<f64>, Vec<f64>)> = val
        .iter()
        .map(|s| (encoder.normalise(&s.a), encoder.normalise(&s.b)))
        .collect();
    let nearest = nn.predict(&queries);

    let (mlp_unseen_tasks, unseen_tasks_skill_offset_sd) = if split.unseen_tasks.is_empty() {
        (None, None)
    } else {
        let unseen = pick(&split.unseen_tasks);
        let pairs: Vec<crate::Described<'_>> = unseen
            .iter()
            .map(|s| (s.a.as_slice(), s.b.as_slice(), Some(s.skill.as_slice())))
            .collect();
        let p = trained.predictor.predict_described(&pairs)?;
        let r: Vec<f64> = unseen.iter().map(|s| s.target).collect();
        let g: Vec<usize> = unseen.iter().map(|s| s.group).collect();
        (
            Some(Metrics::compute(&p, &r)),
            crate::metrics::skill_offset_sd(&p, &r, &g),
        )
    };
    Ok(Comparison {
        train_pairs: train.len(),
        validation_pairs: val.len(),
        train_skills: split.train_groups,
        validation_skills: split.validation_groups.len(),
        mlp: Metrics::compute(&mlp, &rates),
        mlp_undescribed,
        mlp_unseen_tasks,
        unseen_tasks_skill_offset_sd,
        logistic: Metrics::compute(&logistic, &rates),
        knn: Metrics::compute(&nearest, &rates),
        knn_k: nn.k,
        skill_offset_sd: crate::metrics::skill_offset_sd(
            &mlp,
            &rates,
            &val.iter().map(|s| s.group).collect::<Vec<_>>(),
        ),
        calibration: CalibrationCurves {
            mlp: calibration_bins(&mlp, &rates, CALIBRATION_BINS),
            logistic: calibration_bins(&logistic, &rates, CALIBRATION_BINS),
            knn: calibration_bins(&nearest, &rates, CALIBRATION_BINS),
        },
    })
}

//! [`Predictor`]: a trained model on the NdArray (CPU) backend, with batched inference and
//! (de)serialization to bytes.

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::model::PrecondEnsemble;
use crate::{InputEncoder, PrecondConfig, PrecondError, PrecondMlp, Spread};

/// Version of the model directory layout (`config.json` + weights); bumped on incompatible
/// changes.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// Rows per forward pass in [`Predictor::predict`]; bounds memory for very large batches.
const CHUNK_ROWS: usize = 16_384;

/// One pair to predict: the features of the skill's training task, those of the test task,
/// and the skill's description where it is known.
pub type Described<'a> = (&'a [f64], &'a [f64], Option<&'a [f64]>);

/// Everything needed to rebuild and interpret a model besides its weights: the content of
/// `config.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelInfo {
    /// Layout version ([`MODEL_FORMAT_VERSION`]).
    pub format_version: u32,
    /// Model shape and training settings.
    pub config: PrecondConfig,
    /// Domain the model was trained for (`Domain::name`).
    pub domain: String,
    /// Feature names, in input order (k of them).
    pub feature_names: Vec<String>,
    /// `(min, max)` range of each feature, used to normalise inputs.
    pub feature_ranges: Vec<(f64, f64)>,
    /// Hash of the data set the model was trained on (`Dataset::hash` in adl-data).
    pub dataset_hash: String,
    /// Names of the skill features (`config.skill_features` of them; none for a model of the
    /// tasks only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub skill_feature_names: Vec<String>,
    /// `(min, max)` range of each skill feature, used to normalise them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub skill_feature_ranges: Vec<(f64, f64)>,
    /// The map every prediction goes through (`config.calibrate`), fitted on the validation
    /// split after training.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<crate::Isotonic>,
    /// How sure a prediction is ([`Spread`]): fitted on the validation skills after training;
    /// `None` in a model file from before spreads were fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread: Option<Spread>,
    /// For a model with skill features, the spread of a prediction whose skill is not known
    /// yet (fitted the same way on the same pairs, undescribed); `None`: `spread` for every
    /// prediction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread_unknown: Option<Spread>,
    /// The correction fitted on a lab's own outcomes after training ([`crate::Patch`]),
    /// applied to every prediction last; `None`: the model as trained.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patch: Option<crate::Patch>,
}

/// One prediction with how sure it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// The predicted success probability (the members' mean, through the calibration map).
    pub p: f64,
    /// Standard deviation of the ensemble members' logits (0 for a model of one member).
    pub member_sd: f64,
    /// The spread of the prediction's error, in logits ([`Spread::sd`] of `member_sd`);
    /// `None` for a model without a fitted spread.
    pub sd: Option<f64>,
}

impl ModelInfo {
    /// Parse and check `config.json` text: a malformed or inconsistent config is an error
    /// whose message is one line (a control character quoted from the config is escaped).
    pub fn from_json(config_json: &str) -> Result<Self, PrecondError> {
        let info: ModelInfo = serde_json::from_str(config_json)
            .map_err(|e| PrecondError::CorruptConfig(adl_text::escape_controls(&e.to_string())))?;
        info.validate().map_err(|e| match e {
            PrecondError::InvalidConfig(m) => {
                PrecondError::InvalidConfig(adl_text::escape_controls(&m))
            }
            PrecondError::CorruptConfig(m) => {
                PrecondError::CorruptConfig(adl_text::escape_controls(&m))
            }
            PrecondError::FeatureMismatch(m) => {
                PrecondError::FeatureMismatch(adl_text::escape_controls(&m))
            }
            other => other,
        })?;
        Ok(info)
    }

    fn validate(&self) -> Result<(), PrecondError> {
        if self.format_version != MODEL_FORMAT_VERSION {
            return Err(PrecondError::CorruptConfig(format!(
                "model format {} is not supported (expected {MODEL_FORMAT_VERSION})",
                self.format_version
            )));
        }
        self.config
            .validate()
            .map_err(|e| PrecondError::CorruptConfig(e.to_string()))?;
        let k = self.config.features;
        if self.feature_names.len() != k || self.feature_ranges.len() != k {
            return Err(PrecondError::CorruptConfig(format!(
                "config has {k} features but {} feature names and {} ranges",
                self.feature_names.len(),
                self.feature_ranges.len()
            )));
        }
        if self
            .spread
            .iter()
            .chain(&self.spread_unknown)
            .any(|c| !c.is_valid())
        {
            return Err(PrecondError::CorruptConfig(
                "spread: scale and floor must be finite and >= 0, not both 0, dof > 0".into(),
            ));
        }
        if self.patch.as_ref().is_some_and(|p| !p.is_valid()) {
            return Err(PrecondError::CorruptConfig(
                "patch: shift and slope must be finite, slope > 0, outcomes >= 0".into(),
            ));
        }
        if self.calibration.as_ref().is_some_and(|c| !c.is_valid()) {
            return Err(PrecondError::CorruptConfig(
                "calibration: knots must increase, rates be non-decreasing in [0, 1]".into(),
            ));
        }
        let s = self.config.skill_features;
        if self.skill_feature_names.len() != s || self.skill_feature_ranges.len() != s {
            return Err(PrecondError::CorruptConfig(format!(
                "config has {s} skill features but {} skill feature names and {} ranges",
                self.skill_feature_names.len(),
                self.skill_feature_ranges.len()
            )));
        }
        if self
            .feature_ranges
            .iter()
            .chain(&self.skill_feature_ranges)
            .any(|(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo <= hi))
        {
            return Err(PrecondError::CorruptConfig(
                "feature ranges must be finite with min <= max".into(),
            ));
        }
        Ok(())
    }
}

/// A trained precondition model ready for inference (CPU, NdArray backend).
#[derive(Debug)]
pub struct Predictor {
    info: ModelInfo,
    encoder: InputEncoder,
    members: Vec<PrecondMlp>,
    device: Device,
}

/// The plain (no autodiff) CPU device the predictor runs on.
#[allow(deprecated)] // burn 0.22 deprecates NdArray in favour of Flex; NdArray is the enabled CPU backend
pub(crate) fn cpu_device() -> Device {
    Device::ndarray()
}

impl Predictor {
    /// Build a predictor from its description and a network (moved to the CPU device).
    pub(crate) fn new(info: ModelInfo, members: Vec<PrecondMlp>) -> Result<Self, PrecondError> {
        info.validate()?;
        if members.len() != info.config.ensemble {
            return Err(PrecondError::WeightsDoNotFit(format!(
                "{} networks for an ensemble of {}",
                members.len(),
                info.config.ensemble
            )));
        }
        let device = cpu_device();
        let members = members
            .into_iter()
            .map(|model| {
                let record = model.into_record();
                PrecondMlp::new(info.config.input_width(), info.config.hidden, 0, &device)
                    .try_load_record(record)
                    .map_err(|e| PrecondError::CorruptWeights(e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let members = PrecondEnsemble::of(members).into_members();
        if !members.iter().all(PrecondMlp::all_finite) {
            return Err(PrecondError::CorruptWeights(
                "a weight is NaN or infinite".to_string(),
            ));
        }
        let encoder = InputEncoder::of(&info);
        Ok(Self {
            info,
            encoder,
            members,
            device,
        })
    }

    /// The same networks with another description (checked), whose shape and feature
    /// ranges are this one's: what training does when it fits a calibration or a spread.
    pub(crate) fn with_info(self, info: ModelInfo) -> Result<Self, PrecondError> {
        info.validate()?;
        debug_assert_eq!(info.config.input_width(), self.info.config.input_width());
        debug_assert_eq!(InputEncoder::of(&info), self.encoder);
        Ok(Self { info, ..self })
    }

    /// The same networks with `patch` as their last step ([`crate::Patch`]): it replaces any
    /// patch the model had (compose them with [`crate::Patch::after`] to keep both).
    pub fn with_patch(self, patch: Option<crate::Patch>) -> Result<Self, PrecondError> {
        let info = ModelInfo {
            patch,
            ..self.info.clone()
        };
        self.with_info(info)
    }

    /// The model's description (`config.json`).
    pub fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// The first network of the ensemble (the only one of a model of one member).
    pub fn model(&self) -> &PrecondMlp {
        &self.members[0]
    }

    /// The ensemble's networks (one for a model of one member).
    pub fn members(&self) -> &[PrecondMlp] {
        &self.members
    }

    /// The input encoder (normalisation and layout).
    pub fn encoder(&self) -> &InputEncoder {
        &self.encoder
    }

    /// Number of features per task the model expects.
    pub fn features(&self) -> usize {
        self.info.config.features
    }

    /// Check that the model was trained on exactly these features (names and order), e.g. the
    /// ones of the domain it is about to be used for.
    pub fn check_features(&self, feature_names: &[String]) -> Result<(), PrecondError> {
        if feature_names.len() != self.features() {
            return Err(PrecondError::FeatureMismatch(format!(
                "the model takes {} features per task {:?}, the domain has {} {:?}",
                self.features(),
                self.info.feature_names,
                feature_names.len(),
                feature_names
            )));
        }
        if feature_names != self.info.feature_names.as_slice() {
            return Err(PrecondError::FeatureMismatch(format!(
                "the model was trained on {:?}, the domain has {:?}",
                self.info.feature_names, feature_names
            )));
        }
        Ok(())
    }

    /// Number of skill features the model takes (0: it sees only the tasks).
    pub fn skill_features(&self) -> usize {
        self.info.config.skill_features
    }

    /// Predicted success probability of a skill learned on task `a` when run on task `b`, for
    /// many pairs `(features of a, features of b)` at once (batched forward passes), the skill
    /// not known beyond its task (a skill a demonstration would teach; for a model of the tasks
    /// only, every skill). A NaN or infinite feature is an error naming the pair, the feature
    /// and the task ([`PrecondError::NotFinite`]).
    pub fn predict(&self, pairs: &[(&[f64], &[f64])]) -> Result<Vec<f64>, PrecondError> {
        let described: Vec<Described<'_>> = pairs.iter().map(|&(a, b)| (a, b, None)).collect();
        self.predict_described(&described)
    }

    /// [`Predictor::predict`] for pairs whose skill may be known: `(a, b, Some(description))`
    /// for a skill with this description (`Domain::skill_features`), `None` for one not known
    /// yet. A description is ignored by a model of the tasks only; one of the wrong length,
    /// or with a NaN or infinite entry, is an error naming the pair.
    pub fn predict_described(&self, pairs: &[Described<'_>]) -> Result<Vec<f64>, PrecondError> {
        Ok(self
            .predict_spread(pairs)?
            .into_iter()
            .map(|p| p.p)
            .collect())
    }

    /// [`Predictor::predict_described`] with how sure each prediction is ([`Prediction`]).
    pub fn predict_spread(&self, pairs: &[Described<'_>]) -> Result<Vec<Prediction>, PrecondError> {
        for (i, (a, b, skill)) in pairs.iter().enumerate() {
            for (task, values) in [("training", a), ("test", b)] {
                if let Some(j) = values.iter().position(|v| !v.is_finite()) {
                    let name = self.info.feature_names.get(j).map_or("?", String::as_str);
                    return Err(PrecondError::NotFinite(format!(
                        "pair {i}: feature {j} ({name}) of the {task} task is {}",
                        values[j]
                    )));
                }
            }
            if let Some(d) = skill
                && let Some(j) = d.iter().position(|v| !v.is_finite())
            {
                let name = self
                    .info
                    .skill_feature_names
                    .get(j)
                    .map_or("?", String::as_str);
                return Err(PrecondError::NotFinite(format!(
                    "pair {i}: skill feature {j} ({name}) is {}",
                    d[j]
                )));
            }
        }
        let width = self.encoder.width();
        let mut out = Vec::with_capacity(pairs.len());
        for chunk in pairs.chunks(CHUNK_ROWS) {
            let rows = self.encoder.encode_batch(chunk)?;
            let known: Vec<bool> = chunk.iter().map(|(_, _, d)| d.is_some()).collect();
            out.extend(self.forward_rows(rows, &known, width));
        }
        // Finite weights and inputs can still overflow f32 (weights of 1e38, say) and sum
        // infinities of both signs to NaN: such weights are corrupt, never a probability.
        if let Some(i) = out
            .iter()
            .position(|p| p.p.is_nan() || p.member_sd.is_nan())
        {
            return Err(PrecondError::CorruptWeights(format!(
                "the weights predict NaN for pair {i}"
            )));
        }
        Ok(out)
    }

    /// The predicted success on each of `test_tasks` of one skill learned on a task with
    /// features `train`, with the description `skill` where it is known.
    pub fn transfer_row(
        &self,
        train: &[f64],
        skill: Option<&[f64]>,
        test_tasks: &[Vec<f64>],
    ) -> Result<Vec<f64>, PrecondError> {
        let pairs: Vec<Described<'_>> = test_tasks
            .iter()
            .map(|b| (train, b.as_slice(), skill))
            .collect();
        self.predict_described(&pairs)
    }

    /// The transfer table: entry `[i][j]` is the predicted success of a skill learned on
    /// `train_tasks[i]` when run on `test_tasks[j]` (one batched call for all pairs).
    pub fn transfer_matrix(
        &self,
        train_tasks: &[Vec<f64>],
        test_tasks: &[Vec<f64>],
    ) -> Result<Vec<Vec<f64>>, PrecondError> {
        let pairs: Vec<(&[f64], &[f64])> = train_tasks
            .iter()
            .flat_map(|a| test_tasks.iter().map(move |b| (a.as_slice(), b.as_slice())))
            .collect();
        let flat = self.predict(&pairs)?;
        Ok(if test_tasks.is_empty() {
            vec![Vec::new(); train_tasks.len()]
        } else {
            flat.chunks(test_tasks.len()).map(<[f64]>::to_vec).collect()
        })
    }

    /// Predicted success probability for one pair.
    pub fn predict_one(&self, a: &[f64], b: &[f64]) -> Result<f64, PrecondError> {
        Ok(self.predict(&[(a, b)])?[0])
    }

    /// Forward already-encoded rows (row-major `[n, width]`) through every member: the mean
    /// of their probabilities (through the calibration map) and the spread of their logits.
    /// `known[i]`: whether row i's skill is described (which spread applies).
    pub(crate) fn forward_rows(
        &self,
        rows: Vec<f32>,
        known: &[bool],
        width: usize,
    ) -> Vec<Prediction> {
        let n = known.len();
        if n == 0 {
            return Vec::new();
        }
        let input = Tensor::<2>::from_data(TensorData::new(rows, [n, width]), &self.device);
        let to_vec =
            |t: Tensor<2>| -> Vec<f64> { t.into_data().iter::<f32>().map(|z| z as f64).collect() };
        let (mut logits, mut probs) = (Vec::new(), Vec::new());
        for m in &self.members {
            let z = m.forward_logits(input.clone());
            // The probability as the network's own output computes it (burn's sigmoid, in
            // f32), so a model of one member predicts exactly what it did before ensembles.
            probs.push(to_vec(burn::tensor::activation::sigmoid(z.clone())));
            logits.push(to_vec(z));
        }
        let k = logits.len() as f64;
        (0..n)
            .map(|i| {
                let p = probs.iter().map(|q| q[i]).sum::<f64>() / k;
                let member_sd = if logits.len() < 2 {
                    0.0
                } else {
                    let mean = logits.iter().map(|z| z[i]).sum::<f64>() / k;
                    (logits.iter().map(|z| (z[i] - mean).powi(2)).sum::<f64>() / (k - 1.0)).sqrt()
                };
                let p = match &self.info.calibration {
                    Some(c) if !p.is_nan() => c.apply(p),
                    _ => p,
                };
                let sd = self.spread_of(known[i]).map(|s| s.sd(member_sd));
                match &self.info.patch {
                    Some(patch) if !p.is_nan() => Prediction {
                        p: patch.apply(p),
                        member_sd,
                        sd: sd.map(|s| patch.apply_sd(s)),
                    },
                    _ => Prediction { p, member_sd, sd },
                }
            })
            .collect()
    }

    /// The spread of a prediction whose skill is described (`known`) or not.
    fn spread_of(&self, known: bool) -> Option<Spread> {
        if known || self.info.config.skill_features == 0 {
            self.info.spread
        } else {
            self.info.spread_unknown.or(self.info.spread)
        }
    }

    /// Serialize: `config.json` text (pretty JSON, trailing newline) and the weights (a burn
    /// burnpack record, f32).
    pub fn to_bytes(&self) -> Result<(String, Vec<u8>), PrecondError> {
        let mut json = serde_json::to_string_pretty(&self.info)
            .map_err(|e| PrecondError::CorruptConfig(format!("cannot serialize: {e}")))?;
        json.push('\n');
        let record = if self.members.len() == 1 {
            self.members[0].clone().into_record()
        } else {
            PrecondEnsemble::of(self.members.clone()).into_record()
        };
        let weights = record
            .into_bytes()
            .map_err(|e| PrecondError::CorruptWeights(format!("cannot serialize: {e}")))?;
        Ok((json, weights.to_vec()))
    }

    /// Rebuild a predictor from [`to_bytes`](Self::to_bytes) output. A malformed config
    /// ([`PrecondError::CorruptConfig`]), weights that cannot be decoded
    /// ([`PrecondError::CorruptWeights`]) or whose shapes do not fit the config, e.g. another
    /// input width ([`PrecondError::WeightsDoNotFit`]), are errors, as are weights that are NaN
    /// or infinite ([`PrecondError::CorruptWeights`]). Every message is one line (a control
    /// character quoted from the config, in a field name say, is escaped).
    pub fn from_bytes(config_json: &str, weights: &[u8]) -> Result<Self, PrecondError> {
        let info = ModelInfo::from_json(config_json)?;
        check_weight_dtypes(weights)?;
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(weights.to_vec()))
            .map_err(|e| PrecondError::CorruptWeights(adl_text::collapse(&e.to_string())))?;
        let device = cpu_device();
        let (width, hidden) = (info.config.input_width(), info.config.hidden);
        let misfit = |e: burn::store::RecordError| {
            PrecondError::WeightsDoNotFit(format!(
                "weights do not fit input width {width}, hidden width {hidden} and {} member(s): {}",
                info.config.ensemble,
                adl_text::collapse(&e.to_string())
            ))
        };
        let members = if info.config.ensemble == 1 {
            vec![
                PrecondMlp::new(width, hidden, 0, &device)
                    .try_load_record(record)
                    .map_err(misfit)?,
            ]
        } else {
            PrecondEnsemble::new(info.config.ensemble, width, hidden, &device)
                .try_load_record(record)
                .map_err(misfit)?
                .into_members()
        };
        // Shapes are validated by the record, but check explicitly: a wrong width must never load.
        for model in &members {
            if model.input_width() != width || model.hidden_width() != hidden {
                return Err(PrecondError::WeightsDoNotFit(format!(
                    "weights have input width {} and hidden width {}, config says {width} and {hidden}",
                    model.input_width(),
                    model.hidden_width(),
                )));
            }
        }
        if !members.iter().all(PrecondMlp::all_finite) {
            return Err(PrecondError::CorruptWeights(
                "a weight is NaN or infinite".to_string(),
            ));
        }
        let encoder = InputEncoder::of(&info);
        Ok(Self {
            info,
            encoder,
            members: PrecondEnsemble::of(members).into_members(),
            device,
        })
    }
}

/// Every tensor of burnpack `weights` must be `f32`, as [`Predictor::to_bytes`] writes them:
/// burn loads a record's tensor in the record's dtype and panics on an integer or boolean one
/// in a float parameter (fuzzing found it: crates/adl-fuzz/regressions/model-weights/).
fn check_weight_dtypes(weights: &[u8]) -> Result<(), PrecondError> {
    let corrupt =
        |e: burn_pack::Error| PrecondError::CorruptWeights(adl_text::collapse(&e.to_string()));
    let tensors = burn_pack::Reader::from_bytes(Bytes::from_bytes_vec(weights.to_vec()))
        .map_err(corrupt)?
        .into_tensors()
        .map_err(corrupt)?;
    match tensors.iter().find(|t| t.dtype != burn::tensor::DType::F32) {
        Some(t) => Err(PrecondError::CorruptWeights(format!(
            "tensor {}: {:?} values, expected f32",
            adl_text::escape_controls(&t.name),
            t.dtype
        ))),
        None => Ok(()),
    }
}

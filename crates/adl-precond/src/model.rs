//! The burn module [`PrecondMlp`] and the input encoding [`InputEncoder`].

use burn::module::{Module, Param, ParamId};
use burn::nn::Linear;
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{InputLayout, PrecondError};

/// The precondition prediction network: two fully connected layers with a ReLU between them and
/// a sigmoid on the single output.
///
/// # Shapes
///
/// - input: `[batch, input_width]` (`3k` for [`InputLayout::ConcatAbsDiff`], see [`InputEncoder`])
/// - hidden: `[batch, hidden]`
/// - output: `[batch, 1]`, the predicted success probability (the logit from
///   [`forward_logits`](Self::forward_logits))
#[derive(Module, Debug)]
pub struct PrecondMlp {
    hidden: Linear,
    output: Linear,
}

fn uniform_linear(d_in: usize, d_out: usize, rng: &mut ChaCha8Rng, device: &Device) -> Linear {
    // PyTorch's default: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weights and biases.
    let bound = 1.0 / (d_in as f32).sqrt();
    let weight: Vec<f32> = (0..d_in * d_out)
        .map(|_| rng.random_range(-bound..bound))
        .collect();
    let bias: Vec<f32> = (0..d_out)
        .map(|_| rng.random_range(-bound..bound))
        .collect();
    Linear {
        weight: Param::from_tensor(Tensor::from_data(
            TensorData::new(weight, [d_in, d_out]),
            device,
        )),
        bias: Some(Param::from_tensor(Tensor::from_data(
            TensorData::new(bias, [d_out]),
            device,
        ))),
    }
}

impl PrecondMlp {
    /// A freshly initialised network. The weights depend only on `seed` (drawn with ChaCha8, not
    /// with the backend's global generator), so the same seed gives the same network.
    pub fn new(input_width: usize, hidden: usize, seed: u64, device: &Device) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_0f1a_7e00_0001);
        let hidden_layer = uniform_linear(input_width, hidden, &mut rng, device);
        let output = uniform_linear(hidden, 1, &mut rng, device);
        Self {
            hidden: hidden_layer,
            output,
        }
    }

    /// The same network with fixed parameter ids (1 to 4), so that the serialized weights depend
    /// only on the weight values (burn records store each parameter's id).
    pub fn with_fixed_ids(self) -> Self {
        self.with_fixed_ids_from(1)
    }

    /// The same network with fixed parameter ids `first` to `first + 3`.
    pub(crate) fn with_fixed_ids_from(mut self, first: u64) -> Self {
        let mut next = first;
        for layer in [&mut self.hidden, &mut self.output] {
            layer.weight.id = ParamId::from(next);
            if let Some(bias) = layer.bias.as_mut() {
                bias.id = ParamId::from(next + 1);
            }
            next += 2;
        }
        self
    }

    /// Whether every weight and bias is a finite number.
    pub fn all_finite(&self) -> bool {
        let finite = |t: Tensor<2>| t.into_data().iter::<f32>().all(f32::is_finite);
        let bias_finite = |b: &Option<burn::module::Param<Tensor<1>>>| {
            b.as_ref()
                .is_none_or(|b| b.val().into_data().iter::<f32>().all(f32::is_finite))
        };
        finite(self.hidden.weight.val())
            && finite(self.output.weight.val())
            && bias_finite(&self.hidden.bias)
            && bias_finite(&self.output.bias)
    }

    /// Input width the network expects.
    pub fn input_width(&self) -> usize {
        self.hidden.weight.val().dims()[0]
    }

    /// Hidden layer width.
    pub fn hidden_width(&self) -> usize {
        self.hidden.weight.val().dims()[1]
    }

    /// Logits, `[batch, input_width] -> [batch, 1]`.
    pub fn forward_logits(&self, input: Tensor<2>) -> Tensor<2> {
        self.output.forward(relu(self.hidden.forward(input)))
    }

    /// Success probabilities, `[batch, input_width] -> [batch, 1]`.
    pub fn forward(&self, input: Tensor<2>) -> Tensor<2> {
        sigmoid(self.forward_logits(input))
    }
}

/// A deep ensemble: networks of one shape trained from different seeds (their weights one burn
/// record, `members.0.hidden.weight`, ...). A model of one member is saved as that member's
/// record alone, as before ensembles existed.
#[derive(Module, Debug)]
pub struct PrecondEnsemble {
    members: Vec<PrecondMlp>,
}

impl PrecondEnsemble {
    /// `n` freshly initialised members of one shape (their weights are replaced on loading).
    pub fn new(n: usize, input_width: usize, hidden: usize, device: &Device) -> Self {
        Self {
            members: (0..n as u64)
                .map(|m| PrecondMlp::new(input_width, hidden, m, device))
                .collect(),
        }
    }

    /// The ensemble of these members.
    pub fn of(members: Vec<PrecondMlp>) -> Self {
        Self { members }
    }

    /// The members, with fixed parameter ids (member m: ids 4m + 1 to 4m + 4).
    pub fn into_members(self) -> Vec<PrecondMlp> {
        self.members
            .into_iter()
            .enumerate()
            .map(|(m, member)| member.with_fixed_ids_from(4 * m as u64 + 1))
            .collect()
    }
}

/// The largest magnitude of a normalised feature (half a million ranges beyond the training
/// data).
/// A finite feature far out, such as `f64::MAX`, would otherwise normalise to an infinity (in
/// `f64`, or in the `f32` the network computes in) and the network's sums of infinities of
/// both signs to NaN; clamped, every finite input predicts a probability.
pub const MAX_NORMALISED: f64 = 1e6;

/// Builds the MLP input from two feature vectors: each feature x with documented range
/// [lo, hi] is normalised to `2 (x - lo) / (hi - lo) - 1` (so the range maps to [-1, 1]; values
/// outside are not clamped, up to [`MAX_NORMALISED`] either way; a degenerate range gives
/// `x - lo`), then the layout is applied: `[a, b]` or `[a, b, |a - b|]`. A model with skill
/// features appends the skill's description normalised the same way and a 1, or zeros and a 0
/// for a skill not known yet.
#[derive(Clone, Debug, PartialEq)]
pub struct InputEncoder {
    ranges: Vec<(f64, f64)>,
    skill_ranges: Vec<(f64, f64)>,
    layout: InputLayout,
}

/// `x` normalised by `ranges` (see [`InputEncoder`]).
fn normalise_by(x: &[f64], ranges: &[(f64, f64)]) -> Vec<f64> {
    x.iter()
        .zip(ranges)
        .map(|(&v, &(lo, hi))| {
            // In halves, which is exact and cannot overflow for finite values: the
            // quotient is that of the whole differences, or an infinity (clamped below)
            // instead of a NaN when both differences overflow.
            let z = if hi > lo {
                2.0 * ((0.5 * v - 0.5 * lo) / (0.5 * hi - 0.5 * lo)) - 1.0
            } else {
                v - lo
            };
            z.clamp(-MAX_NORMALISED, MAX_NORMALISED)
        })
        .collect()
}

impl InputEncoder {
    /// An encoder for task features with these ranges (no skill features).
    pub fn new(ranges: Vec<(f64, f64)>, layout: InputLayout) -> Self {
        Self {
            ranges,
            skill_ranges: Vec::new(),
            layout,
        }
    }

    /// The encoder of a model: its task and skill feature ranges and its layout.
    pub fn of(info: &crate::ModelInfo) -> Self {
        Self::with_skill(
            info.feature_ranges.clone(),
            info.skill_feature_ranges.clone(),
            info.config.input_layout,
        )
    }

    /// An encoder for task features and skill features with these ranges.
    pub fn with_skill(
        ranges: Vec<(f64, f64)>,
        skill_ranges: Vec<(f64, f64)>,
        layout: InputLayout,
    ) -> Self {
        Self {
            ranges,
            skill_ranges,
            layout,
        }
    }

    /// Number of features per task.
    pub fn features(&self) -> usize {
        self.ranges.len()
    }

    /// Width of one encoded row.
    pub fn width(&self) -> usize {
        self.layout.width(self.ranges.len()) + crate::config::skill_width(self.skill_ranges.len())
    }

    /// Normalise one feature vector.
    pub fn normalise(&self, x: &[f64]) -> Vec<f64> {
        normalise_by(x, &self.ranges)
    }

    /// Encode one pair as a row of `f64` (used by the baselines), the skill not known.
    pub fn encode(&self, a: &[f64], b: &[f64]) -> Result<Vec<f64>, PrecondError> {
        self.encode_described(a, b, None)
    }

    /// Encode one pair with the skill's description where it is known (ignored without skill
    /// features).
    pub fn encode_described(
        &self,
        a: &[f64],
        b: &[f64],
        skill: Option<&[f64]>,
    ) -> Result<Vec<f64>, PrecondError> {
        let k = self.features();
        if a.len() != k || b.len() != k {
            return Err(PrecondError::InputWidth(format!(
                "pair has {} and {} features, the model expects {k} per task",
                a.len(),
                b.len()
            )));
        }
        let (na, nb) = (self.normalise(a), self.normalise(b));
        let mut row = Vec::with_capacity(self.width());
        row.extend_from_slice(&na);
        row.extend_from_slice(&nb);
        if self.layout == InputLayout::ConcatAbsDiff {
            row.extend(na.iter().zip(&nb).map(|(x, y)| (x - y).abs()));
        }
        let s = self.skill_ranges.len();
        if s > 0 {
            match skill {
                Some(d) if d.len() != s => {
                    return Err(PrecondError::InputWidth(format!(
                        "skill has {} features, the model expects {s}",
                        d.len()
                    )));
                }
                Some(d) => {
                    row.extend(normalise_by(d, &self.skill_ranges));
                    row.push(1.0);
                }
                None => row.extend(std::iter::repeat_n(0.0, s + 1)),
            }
        }
        Ok(row)
    }

    /// Encode many pairs as one row-major `f32` matrix `[pairs.len(), width]`.
    pub fn encode_batch(
        &self,
        pairs: &[crate::predictor::Described<'_>],
    ) -> Result<Vec<f32>, PrecondError> {
        let mut out = Vec::with_capacity(pairs.len() * self.width());
        for (a, b, skill) in pairs {
            out.extend(
                self.encode_described(a, b, *skill)?
                    .into_iter()
                    .map(|v| v as f32),
            );
        }
        Ok(out)
    }
}

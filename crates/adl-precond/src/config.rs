//! [`PrecondConfig`]: model shape and training settings, saved in `config.json` beside the weights.

use serde::{Deserialize, Serialize};

use crate::PrecondError;

/// How the two tasks' feature vectors a (training task) and b (test task), each of length k and
/// normalised to [-1, 1] by the feature ranges, are turned into the MLP input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputLayout {
    /// `[a, b]`, width 2k.
    Concat,
    /// `[a, b, |a - b|]`, width 3k: the element-wise absolute difference makes "how similar are
    /// the tasks" directly available to the first layer. The default.
    ConcatAbsDiff,
}

impl InputLayout {
    /// Input width of the MLP for k features per task.
    pub fn width(self, k: usize) -> usize {
        match self {
            InputLayout::Concat => 2 * k,
            InputLayout::ConcatAbsDiff => 3 * k,
        }
    }
}

/// Width of the input's skill part for `s` skill features: the description and its flag.
pub(crate) fn skill_width(s: usize) -> usize {
    if s == 0 { 0 } else { s + 1 }
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

fn one() -> usize {
    1
}

fn is_one(v: &usize) -> bool {
    *v == 1
}

/// The most members an ensemble may have.
pub const MAX_ENSEMBLE: usize = 64;

/// Model shape and training settings. Serialized as part of a model's `config.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrecondConfig {
    /// Number of features k per task (the domain's feature vector length).
    pub features: usize,
    /// Number of skill features s (the domain's description of a learned skill); 0, the
    /// paper's model, for one that sees only the two tasks. With s > 0 the input ends with the
    /// normalised description and a 1, or with s zeros and a 0 where the skill is not known
    /// yet (a skill a demonstration would teach): one network predicts both.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub skill_features: usize,
    /// How the input is built from the two feature vectors.
    pub input_layout: InputLayout,
    /// Width of the hidden layer (activation: ReLU).
    pub hidden: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Mini-batch size.
    pub batch_size: usize,
    /// Maximum number of epochs.
    pub max_epochs: usize,
    /// Early stopping: stop after this many epochs without a lower validation loss; the weights
    /// of the best epoch are kept.
    pub patience: usize,
    /// Fraction of the training tasks (skills) whose pairs form the validation split.
    pub validation_fraction: f64,
    /// Seed of weight initialisation, the split and the batch order.
    pub seed: u64,
    /// After training, fit a monotone (isotonic) map from the network's probability to the
    /// validation split's success rates, and predict through it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub calibrate: bool,
    /// Members of the deep ensemble: networks trained alike from different seeds (member 0
    /// from `seed`, as a model of one member), on the same split. Their mean probability is
    /// the prediction, the spread of their logits its uncertainty (see `Predictor::spread`).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub ensemble: usize,
    /// Fraction of the distinct test tasks (by feature vector) held out of training, so that
    /// the validation skills are also tested on tasks no training pair ran on, as every plan's
    /// tasks are; the spread is fitted on those pairs. 0: none held out (as before spreads).
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub held_out_test_tasks: f64,
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

impl PrecondConfig {
    /// Defaults for k features per task: hidden 64, lr 3e-3, batch 128, up to 300 epochs,
    /// patience 25, 20 % of the skills held out, seed 0.
    pub fn new(features: usize) -> Self {
        Self {
            features,
            skill_features: 0,
            input_layout: InputLayout::ConcatAbsDiff,
            hidden: 64,
            learning_rate: 3e-3,
            batch_size: 128,
            max_epochs: 300,
            patience: 25,
            validation_fraction: 0.2,
            seed: 0,
            calibrate: false,
            ensemble: 1,
            held_out_test_tasks: 0.0,
        }
    }

    /// Input width of the MLP.
    pub fn input_width(&self) -> usize {
        self.input_layout.width(self.features) + skill_width(self.skill_features)
    }

    /// Check that the settings are usable.
    pub fn validate(&self) -> Result<(), PrecondError> {
        let bad = |m: String| Err(PrecondError::InvalidConfig(m));
        if self.features == 0 {
            return bad("features must be at least 1".into());
        }
        if self.hidden == 0 {
            return bad("hidden must be at least 1".into());
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(format!(
                "learning_rate {} must be positive",
                self.learning_rate
            ));
        }
        if self.batch_size == 0 {
            return bad("batch_size must be at least 1".into());
        }
        if !(0.0..1.0).contains(&self.held_out_test_tasks) {
            return bad(format!(
                "held_out_test_tasks {} must be in [0, 1)",
                self.held_out_test_tasks
            ));
        }
        if !(1..=MAX_ENSEMBLE).contains(&self.ensemble) {
            return bad(format!(
                "ensemble {} must be from 1 to {MAX_ENSEMBLE} members",
                self.ensemble
            ));
        }
        if self.max_epochs == 0 {
            return bad("max_epochs must be at least 1".into());
        }
        if !(self.validation_fraction > 0.0 && self.validation_fraction < 1.0) {
            return bad(format!(
                "validation_fraction {} must be in (0, 1)",
                self.validation_fraction
            ));
        }
        Ok(())
    }
}

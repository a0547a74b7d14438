//! adl-precond: the precondition prediction model of "Act, Delegate or Learn".
//!
//! Given a training task tau and a test task tau' (each described by a feature vector of length
//! k), the model predicts the probability that a skill learned on tau succeeds on tau'.
//!
//! - [`PrecondConfig`]: model shape and training settings, saved beside the weights.
//! - [`PrecondMlp`]: the burn module, a 2-layer MLP (one hidden ReLU layer, sigmoid output);
//!   [`PrecondEnsemble`], several of them trained from different seeds (a deep ensemble).
//!   Its input is built by [`InputEncoder`]: the two feature vectors normalised by the feature
//!   ranges to [-1, 1], concatenated with their absolute difference (`[a, b, |a - b|]`, width 3k).
//! - [`train`]: seeded Adam training on CPU (burn's NdArray backend) against the pairs' success
//!   rates with binary cross-entropy, a validation split by training task and early stopping.
//! - [`Predictor`]: a trained model on the NdArray backend with a batched inference API, and its
//!   (de)serialization to bytes ([`Predictor::to_bytes`], [`Predictor::from_bytes`]); with
//!   [`Predictor::predict_spread`], how sure each prediction is ([`Prediction`], [`Spread`]:
//!   the spread of its error in logits, from the members' disagreement, fitted on held-out
//!   skills).
//! - [`Patch`]: a trained model adapted to a lab's own outcomes, a logit shift and slope fitted
//!   on them after training and applied to every prediction last.
//! - [`metrics`] (ROC AUC, accuracy, Brier, ECE, calibration bins) and [`baselines`] (logistic
//!   regression and k-nearest neighbours on the same split).
//!
//! The crate is pure: it does no file IO. `adl-data` reads data sets and writes model
//! directories.

pub mod baselines;
mod calibration;
mod config;
mod error;
pub mod metrics;
mod model;
pub mod patch;
mod predictor;
mod spread;
mod training;

pub use calibration::Isotonic;
pub use config::{InputLayout, MAX_ENSEMBLE, PrecondConfig};
pub use error::PrecondError;
pub use model::{InputEncoder, MAX_NORMALISED, PrecondEnsemble, PrecondMlp};
pub use patch::{Patch, PatchForm};
pub use predictor::{Described, MODEL_FORMAT_VERSION, ModelInfo, Prediction, Predictor};
pub use spread::Spread;
pub use training::{
    CalibrationCurves, Comparison, EpochReport, Sample, Split, Trained, TrainingSet,
    compare_on_validation, split_by_group, train,
};

#[cfg(test)]
mod tests;

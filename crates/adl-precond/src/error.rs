//! The crate's error type: one-line messages, no trailing period.

/// Errors of training, loading and inference.
#[derive(Debug, thiserror::Error)]
pub enum PrecondError {
    /// The training set or configuration cannot be used.
    #[error("invalid training set: {0}")]
    InvalidTrainingSet(String),
    /// The configuration is inconsistent.
    #[error("invalid model config: {0}")]
    InvalidConfig(String),
    /// `config.json` of a model is not valid.
    #[error("corrupt model config: {0}")]
    CorruptConfig(String),
    /// The weights of a model cannot be decoded.
    #[error("corrupt model weights: {0}")]
    CorruptWeights(String),
    /// The weights decode but have other shapes than the config asks for.
    #[error("model weights do not fit the config: {0}")]
    WeightsDoNotFit(String),
    /// The model was trained on other features than the ones it is asked about.
    #[error("model features do not match: {0}")]
    FeatureMismatch(String),
    /// A query's feature is NaN or infinite.
    #[error("features must be finite numbers: {0}")]
    NotFinite(String),
    /// A query's feature vector has the wrong length.
    #[error("input width mismatch: {0}")]
    InputWidth(String),
}

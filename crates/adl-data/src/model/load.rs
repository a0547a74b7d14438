//! Loading a model directory: config and weights into a [`Predictor`], each error naming the
//! file at fault, and the check of its features against a domain's ([`load_model`]).

use std::path::Path;

use adl_precond::{PrecondError, Predictor};
use anyhow::{Context, Result, bail};

use super::{CONFIG_FILE, WEIGHTS_FILE};
use crate::fsutil;

/// Load a model directory without checking its features against a domain.
pub fn load_model_unchecked(dir: &Path) -> Result<Predictor> {
    let config_path = dir.join(CONFIG_FILE);
    let weights_path = dir.join(WEIGHTS_FILE);
    if !config_path.is_file() {
        bail!(
            "{} is not a model directory (no {CONFIG_FILE}; run `cargo xtask train` first)",
            dir.display()
        );
    }
    let config = fsutil::read_to_string(&config_path)?;
    let weights = std::fs::read(&weights_path)
        .with_context(|| format!("cannot read {}", weights_path.display()))?;
    // The error names the file at fault: the config, the weights, or both when the weights do
    // not fit the config's shapes.
    Predictor::from_bytes(&config, &weights)
        .map_err(|e| {
            let files = match e {
                PrecondError::CorruptWeights(_) => weights_path.display().to_string(),
                PrecondError::WeightsDoNotFit(_) => {
                    format!("{} and {}", weights_path.display(), config_path.display())
                }
                _ => config_path.display().to_string(),
            };
            anyhow::Error::new(e).context(files)
        })
        .with_context(|| format!("cannot load the model in {}", dir.display()))
}

/// Load a model directory for a domain with these feature names: the model's feature names and
/// input width must match.
pub fn load_model(dir: &Path, feature_names: &[String]) -> Result<Predictor> {
    let predictor = load_model_unchecked(dir)?;
    predictor
        .check_features(feature_names)
        .with_context(|| format!("the model in {} does not fit this domain", dir.display()))?;
    Ok(predictor)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::fixture::{names, write_dataset};
    use crate::model::{TrainOverrides, train_model};

    #[test]
    fn loading_a_mismatched_or_corrupt_model_is_a_one_line_error() {
        let tmp = tempfile::tempdir().unwrap();
        let data = tmp.path().join("data");
        let out = tmp.path().join("model");
        write_dataset(&data);
        train_model(
            &data,
            &out,
            &TrainOverrides {
                epochs: Some(2),
                ..Default::default()
            },
            None,
            &mut |_| {},
        )
        .unwrap();

        let mut other = names();
        other[0] = "something_else".into();
        let err = format!("{:#}", load_model(&out, &other).unwrap_err());
        assert!(
            err.contains("does not fit") && err.contains("something_else"),
            "{err}"
        );
        let err = format!("{:#}", load_model(&out, &names()[..3]).unwrap_err());
        assert!(err.contains("4 features"), "{err}");

        // Each error names the file at fault (fuzzing found weights that did not fit the
        // config refused without naming either: crates/adl-fuzz/regressions/model-config/).
        let config = std::fs::read_to_string(out.join(CONFIG_FILE)).unwrap();
        let mut wider: serde_json::Value = serde_json::from_str(&config).unwrap();
        wider["config"]["hidden"] = serde_json::Value::from(3);
        std::fs::write(out.join(CONFIG_FILE), wider.to_string()).unwrap();
        let err = format!("{:#}", load_model_unchecked(&out).unwrap_err());
        let both = format!(
            "{} and {}",
            out.join(WEIGHTS_FILE).display(),
            out.join(CONFIG_FILE).display()
        );
        assert!(
            err.contains("do not fit the config") && err.contains(&both) && !err.contains('\n'),
            "{err}"
        );
        std::fs::write(out.join(CONFIG_FILE), &config).unwrap();

        let weights = std::fs::read(out.join(WEIGHTS_FILE)).unwrap();
        std::fs::write(out.join(WEIGHTS_FILE), &weights[..weights.len() / 3]).unwrap();
        let err = format!("{:#}", load_model(&out, &names()).unwrap_err());
        assert!(
            err.contains("corrupt model weights")
                && err.contains(WEIGHTS_FILE)
                && !err.contains('\n'),
            "{err}"
        );

        std::fs::write(out.join(CONFIG_FILE), "{ not json").unwrap();
        let err = format!("{:#}", load_model(&out, &names()).unwrap_err());
        assert!(
            err.contains("corrupt model config")
                && err.contains(CONFIG_FILE)
                && !err.contains('\n'),
            "{err}"
        );

        let err = format!(
            "{:#}",
            load_model(&tmp.path().join("nowhere"), &names()).unwrap_err()
        );
        assert!(err.contains("cargo xtask train"), "{err}");
    }
}

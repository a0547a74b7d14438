//! `train`: the precondition model trained on a gen-data data set of a domain, or on a lab's
//! own CSV of outcomes (`--pairs`), into a model directory.

use std::path::{Path, PathBuf};

use adl_data::dataset::{SkillDescriptions, skill_descriptions};
use adl_data::model::{self, Inputs, MetricsFile, SplitBy, TrainEvent, TrainOverrides};
use adl_data::own_data::{resolve_schema, train_own};
use adl_data::patch::{PatchReport, patch_model};
use anyhow::{Context, Result, bail};

use crate::domains::{self, Registered, WithDomain};
use crate::or_default;

/// Default model directory of a model trained on own data.
pub const DEFAULT_OWN_MODEL_DIR: &str = "out/own-model";

/// A lab's own data: the CSV and how to read it.
#[derive(Clone, Debug, Default)]
pub struct OwnData {
    /// The CSV of (train task, test task, outcome) pairs.
    pub pairs: PathBuf,
    /// The feature names (default columns), instead of a schema file.
    pub features: Option<Vec<String>>,
    /// A schema file (TOML or JSON) [default: the one beside the CSV].
    pub schema: Option<PathBuf>,
}

/// `train`'s arguments.
#[derive(Clone, Debug, Default)]
pub struct TrainRequest {
    /// The domain of the data set (sets the defaults of `data`, `out` and `split`).
    pub domain: String,
    /// The data set directory (default: the domain's).
    pub data: Option<PathBuf>,
    /// The model directory to write (default: the domain's, or [`DEFAULT_OWN_MODEL_DIR`]).
    pub out: Option<PathBuf>,
    /// Seed, hidden width, epochs, learning rate (the split is `split`).
    pub overrides: TrainOverrides,
    /// How validation pairs are held out (default: the domain's; own data: by skill).
    pub split: Option<SplitBy>,
    /// Train on a lab's own CSV instead of a data set.
    pub own: Option<OwnData>,
}

/// What `train` did.
#[derive(Clone, Debug)]
pub struct TrainReport {
    /// The model directory written.
    pub out: PathBuf,
    /// Its `metrics.json`.
    pub metrics: MetricsFile,
    /// Own data: the schema file found beside the CSV, when that is where the schema came from.
    pub schema_beside: Option<PathBuf>,
    /// Own data: the column the split grouped pairs by (`None`: the training task's features).
    pub group: Option<String>,
}

/// `train --base`'s arguments: a trained model patched with a lab's own outcomes.
#[derive(Clone, Debug, Default)]
pub struct PatchRequest {
    /// The model directory to patch.
    pub base: PathBuf,
    /// The outcomes: the CSV, and its feature names or schema (default: the base's).
    pub own: OwnData,
    /// The model directory to write (default: [`DEFAULT_PATCHED_MODEL_DIR`]; it may be `base`).
    pub out: Option<PathBuf>,
    /// What the fit adapts (default: the shift alone).
    pub form: PatchForm,
}

pub use adl_precond::PatchForm;

/// Default model directory of a patched model.
pub const DEFAULT_PATCHED_MODEL_DIR: &str = "out/patched-model";

/// Run `train --base`: the base model patched with the outcomes
/// ([`adl_data::patch::patch_model`]), written to its directory (locked while it runs).
pub fn patch(request: &PatchRequest) -> Result<(PathBuf, PatchReport)> {
    let own = &request.own;
    let schema = match (&own.features, &own.schema) {
        (None, None) => None,
        _ => Some(resolve_schema(&own.pairs, own.features.as_deref(), own.schema.as_deref())?.0),
    };
    let out = or_default(&request.out, DEFAULT_PATCHED_MODEL_DIR);
    let _lock = adl_data::lock::DirLock::acquire(&out)?;
    let report = patch_model(
        &request.base,
        &own.pairs,
        schema.as_ref(),
        request.form,
        &out,
    )?;
    Ok((out, report))
}

/// Run `train`; `on_event` hears of the start, every epoch and the end of training. The model
/// directory is locked while it runs ([`adl_data::lock::DirLock`]): a second run into it is
/// refused.
pub fn train(request: &TrainRequest, on_event: &mut dyn FnMut(TrainEvent)) -> Result<TrainReport> {
    if let Some(own) = &request.own {
        if request.data.is_some() || request.split.is_some() {
            bail!("own data (--pairs) comes with its own split and no data set directory");
        }
        let (schema, beside) =
            resolve_schema(&own.pairs, own.features.as_deref(), own.schema.as_deref())?;
        let out = or_default(&request.out, DEFAULT_OWN_MODEL_DIR);
        let _lock = adl_data::lock::DirLock::acquire(&out)?;
        let overrides = TrainOverrides {
            split: SplitBy::Skill,
            ..request.overrides.clone()
        };
        let (metrics, data) = train_own(&own.pairs, &schema, &out, &overrides, on_event)?;
        return Ok(TrainReport {
            out,
            metrics,
            schema_beside: beside,
            group: data.schema.group,
        });
    }
    let d = domains::get(&request.domain)?;
    let data = or_default(&request.data, d.data);
    let out = or_default(&request.out, d.model);
    let _lock = adl_data::lock::DirLock::acquire(&out)?;
    let manifest = data.join(adl_data::dataset::MANIFEST_FILE);
    if let Ok(m) = adl_data::fsutil::read_json::<serde_json::Value>(&manifest)
        && let Some(domain) = m["domain"].as_str()
        && domain != d.name
    {
        bail!(
            "{} holds a {domain} data set, not {} (pass --domain {domain})",
            data.display(),
            d.name
        );
    }
    let overrides = TrainOverrides {
        split: request.split.unwrap_or(d.split),
        held_out_test_tasks: Some(
            request
                .overrides
                .held_out_test_tasks
                .unwrap_or(d.held_out_test_tasks),
        ),
        ..request.overrides.clone()
    };
    let skills = if overrides.inputs == Inputs::Skill {
        domains::with(
            d.name,
            Describe {
                scenes: Path::new(d.scenes),
                data: &data,
            },
        )?
    } else {
        None
    };
    let outcome = model::train_model(&data, &out, &overrides, skills.as_ref(), on_event)?;
    Ok(TrainReport {
        out,
        metrics: outcome.metrics,
        schema_beside: None,
        group: None,
    })
}

/// The descriptions of a data set's skills by its domain (built from the domain's default
/// directory of files): what a skill-aware model is trained on.
struct Describe<'a> {
    scenes: &'a Path,
    data: &'a Path,
}

impl WithDomain for Describe<'_> {
    type Out = Option<SkillDescriptions>;

    fn run<R: Registered>(self, entry: &R) -> Result<Option<SkillDescriptions>> {
        let (domain, _) = entry.load(self.scenes).with_context(|| {
            format!(
                "the skills' descriptions need the {} domain's files in {} (run from the repository root, or train on the tasks only with --inputs tasks)",
                entry.defaults().name,
                self.scenes.display()
            )
        })?;
        skill_descriptions(&domain, self.data)
    }
}

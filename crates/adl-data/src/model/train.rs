//! Training with events: the training set of a data set (pairs grouped as the split says),
//! training on it against the baselines ([`train_set`], reporting [`TrainEvent`]s), and
//! [`train_model`]: a data set directory in, a model directory out.

use std::path::Path;

use adl_precond::{
    Comparison, EpochReport, PrecondConfig, Sample, Trained, TrainingSet, compare_on_validation,
};
use anyhow::{Context, Result, ensure};
use serde::{Deserialize, Serialize};

use super::{MetricsFile, write_model_dir};
use crate::dataset::{Dataset, SkillDescriptions};

/// Command-line overrides of the default [`PrecondConfig`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrainOverrides {
    /// Seed of initialisation, split and batch order.
    pub seed: Option<u64>,
    /// Hidden layer width.
    pub hidden: Option<usize>,
    /// Maximum number of epochs.
    pub epochs: Option<usize>,
    /// Adam learning rate.
    pub lr: Option<f64>,
    /// How validation pairs are held out (default: by skill).
    pub split: SplitBy,
    /// What the model sees (default: the tasks and, where the domain describes its skills,
    /// the skill).
    pub inputs: Inputs,
    /// Fit an isotonic calibration on the validation split after training.
    pub calibrate: bool,
    /// Members of the deep ensemble (default [`DEFAULT_ENSEMBLE`]).
    pub ensemble: Option<usize>,
    /// Fraction of the test tasks held out of training (default
    /// [`DEFAULT_HELD_OUT_TEST_TASKS`]).
    pub held_out_test_tasks: Option<f64>,
}

/// Fraction of the test tasks `train` holds out unless told otherwise: as many as skills
/// (0.2), so the spread is fitted where skills and test tasks are both new, as in every plan.
pub const DEFAULT_HELD_OUT_TEST_TASKS: f64 = 0.2;

/// Members of the deep ensemble `train` fits unless told otherwise: five, the usual choice
/// (Lakshminarayanan et al. 2017), enough for a spread and a mean steadier than one network's.
pub const DEFAULT_ENSEMBLE: usize = 5;

/// What the precondition model is given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Inputs {
    /// The two tasks' features only: the paper's model.
    Tasks,
    /// The tasks' features and the skill's description (`Domain::skill_features`), where the
    /// domain gives one (otherwise the tasks only).
    #[default]
    Skill,
}

impl std::str::FromStr for Inputs {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "tasks" => Ok(Inputs::Tasks),
            "skill" => Ok(Inputs::Skill),
            other => Err(format!(
                "unknown inputs {other:?} (expected tasks or skill)"
            )),
        }
    }
}

/// How the validation split groups pairs: every pair of a group is on the same side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SplitBy {
    /// By skill (`train_idx`): validation pairs come from skills the model has never seen.
    #[default]
    Skill,
    /// By the training task's feature vector: validation skills were learned on task geometry
    /// that no training skill was learned on (a stricter test of generalisation; with a
    /// discrete task distribution many skills share a feature vector, and the by-skill split
    /// lets a lookup of an identical twin do well).
    Geometry,
    /// By the training task's family (`Domain::task_family`; Lego: the part): validation
    /// skills were learned on families no training skill was learned on.
    Family,
}

impl TrainOverrides {
    /// The default config for `features` features per task with these overrides applied.
    pub fn config(&self, features: usize) -> PrecondConfig {
        let mut c = PrecondConfig::new(features);
        if let Some(v) = self.seed {
            c.seed = v;
        }
        if let Some(v) = self.hidden {
            c.hidden = v;
        }
        if let Some(v) = self.epochs {
            c.max_epochs = v;
        }
        if let Some(v) = self.lr {
            c.learning_rate = v;
        }
        c.calibrate = self.calibrate;
        c.ensemble = self.ensemble.unwrap_or(DEFAULT_ENSEMBLE);
        c.held_out_test_tasks = self
            .held_out_test_tasks
            .unwrap_or(DEFAULT_HELD_OUT_TEST_TASKS);
        c
    }
}

impl std::str::FromStr for SplitBy {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "skill" => Ok(SplitBy::Skill),
            "geometry" => Ok(SplitBy::Geometry),
            "family" => Ok(SplitBy::Family),
            other => Err(format!(
                "unknown split {other:?} (expected skill, geometry or family)"
            )),
        }
    }
}

/// The training set of a data set: one sample per pair, grouped as `split` says, target =
/// success rate.
///
/// With `skills`, each sample carries its skill's description; a pair whose skill has none is
/// an error.
pub fn training_set(
    ds: &Dataset,
    split: SplitBy,
    skills: Option<&SkillDescriptions>,
) -> Result<TrainingSet> {
    // Geometry groups: index of the training feature vector in order of first appearance.
    let mut classes: Vec<&[f64]> = Vec::new();
    let mut families: Vec<&str> = Vec::new();
    let mut groups = Vec::with_capacity(ds.pairs.len());
    for p in &ds.pairs {
        groups.push(match split {
            SplitBy::Skill => p.train_idx,
            SplitBy::Family => {
                let family = ds
                    .train_families
                    .get(p.train_idx)
                    .map_or("", String::as_str);
                match families.iter().position(|f| *f == family) {
                    Some(k) => k,
                    None => {
                        families.push(family);
                        families.len() - 1
                    }
                }
            }
            SplitBy::Geometry => match classes
                .iter()
                .position(|c| *c == p.train_features.as_slice())
            {
                Some(k) => k,
                None => {
                    classes.push(&p.train_features);
                    classes.len() - 1
                }
            },
        });
    }
    let mut samples = Vec::with_capacity(ds.pairs.len());
    for (p, group) in ds.pairs.iter().zip(groups) {
        let skill = match skills {
            None => Vec::new(),
            Some(d) => d
                .by_skill
                .get(p.train_idx)
                .cloned()
                .flatten()
                .with_context(|| {
                    format!(
                        "skill {} of the pairs is not in {}",
                        p.train_idx,
                        crate::dataset::SKILLS_FILE
                    )
                })?,
        };
        samples.push(Sample {
            a: p.train_features.clone(),
            b: p.test_features.clone(),
            skill,
            target: p.success_rate(),
            group,
        });
    }
    Ok(TrainingSet {
        domain: ds.manifest.domain.clone(),
        dataset_hash: ds.hash.clone(),
        feature_names: ds.manifest.feature_names.clone(),
        feature_ranges: ds.manifest.feature_ranges.clone(),
        skill_feature_names: skills.map(|d| d.names.clone()).unwrap_or_default(),
        skill_feature_ranges: skills.map(|d| d.ranges.clone()).unwrap_or_default(),
        samples,
    })
}

/// The names of `groups` (group index -> name) held out for validation, sorted.
pub fn held_out(trained: &Trained, groups: &[String]) -> Vec<String> {
    let mut v: Vec<String> = trained
        .split
        .validation_groups
        .iter()
        .filter_map(|&g| groups.get(g).cloned())
        .collect();
    v.sort();
    v
}

/// What a training run reports as it goes.
#[derive(Clone, Copy, Debug)]
pub enum TrainEvent<'a> {
    /// Before training: what it trains on.
    Start {
        /// Pairs in the training set.
        pairs: usize,
        /// Skills (groups of the split) they come from.
        skills: usize,
        /// The feature names.
        features: &'a [String],
        /// The hash of the data.
        data_hash: &'a str,
        /// At most this many epochs.
        max_epochs: usize,
    },
    /// After each epoch.
    Epoch(&'a EpochReport),
    /// Training ended (the baselines are evaluated next).
    Done(&'a Trained),
}

impl TrainEvent<'_> {
    /// The event as a line for a log (nothing for an epoch, which a progress bar shows).
    pub fn describe(&self) -> Option<String> {
        match self {
            TrainEvent::Start {
                pairs,
                skills,
                features,
                data_hash,
                ..
            } => Some(format!(
                "train: {pairs} pairs from {skills} skills, {} features ({}), data {}",
                features.len(),
                features.join(", "),
                &data_hash[..data_hash.len().min(12)]
            )),
            TrainEvent::Epoch(_) => None,
            TrainEvent::Done(t) => Some(format!(
                "train: {} epochs in {:.1} s, kept epoch {}{}{}",
                t.history.len(),
                t.seconds,
                t.best_epoch,
                if t.stopped_early { " (early stop)" } else { "" },
                if t.member_epochs.len() > 1 {
                    format!(
                        "; {} members, kept epochs {:?}",
                        t.member_epochs.len(),
                        t.member_epochs
                    )
                } else {
                    String::new()
                }
            )),
        }
    }
}

/// What [`train_model`] did.
#[derive(Debug)]
pub struct TrainOutcome {
    /// The trained model and its history.
    pub trained: Trained,
    /// Content of `metrics.json`.
    pub metrics: MetricsFile,
}

/// Train on `set` with `config` and evaluate against the baselines, reporting to `on_event`.
/// Nothing is written. `skills` is the number of groups the pairs come from.
pub fn train_set(
    config: &PrecondConfig,
    set: &TrainingSet,
    skills: usize,
    on_event: &mut dyn FnMut(TrainEvent),
) -> Result<(Trained, Comparison)> {
    on_event(TrainEvent::Start {
        pairs: set.samples.len(),
        skills,
        features: &set.feature_names,
        data_hash: &set.dataset_hash,
        max_epochs: config.max_epochs,
    });
    let trained = adl_precond::train(config, set, &mut |r| on_event(TrainEvent::Epoch(r)))
        .context("training failed")?;
    on_event(TrainEvent::Done(&trained));
    let comparison = compare_on_validation(&trained, set).context("evaluation failed")?;
    Ok((trained, comparison))
}

/// Load the data set in `data_dir`, train (default config with `overrides`), evaluate, and
/// write the model directory `out_dir` (replacing it), reporting to `on_event`. `skills` are
/// the descriptions of the data set's skills ([`crate::dataset::skill_descriptions`]); the
/// model takes them when `overrides.inputs` says so.
pub fn train_model(
    data_dir: &Path,
    out_dir: &Path,
    overrides: &TrainOverrides,
    skills: Option<&SkillDescriptions>,
    on_event: &mut dyn FnMut(TrainEvent),
) -> Result<TrainOutcome> {
    let ds = Dataset::load(data_dir)?;
    if overrides.split == SplitBy::Family {
        ensure!(
            ds.pairs
                .iter()
                .all(|p| p.train_idx < ds.train_families.len()),
            "{}: the split by family needs the training tasks' families, which {} does not list",
            data_dir.display(),
            crate::dataset::TASKS_FILE
        );
    }
    let skills = skills.filter(|_| overrides.inputs == Inputs::Skill);
    let set = training_set(&ds, overrides.split, skills)
        .with_context(|| format!("{}", data_dir.display()))?;
    let mut config = overrides.config(set.feature_names.len());
    config.skill_features = set.skill_feature_names.len();
    let (trained, comparison) = train_set(&config, &set, ds.manifest.n, on_event)?;
    // Family groups are numbered in order of first appearance among the pairs.
    let mut families: Vec<String> = Vec::new();
    for p in &ds.pairs {
        let f = ds
            .train_families
            .get(p.train_idx)
            .map_or("", String::as_str);
        if !families.iter().any(|g| g == f) {
            families.push(f.to_string());
        }
    }
    let validation_families = if overrides.split == SplitBy::Family {
        held_out(&trained, &families)
    } else {
        Vec::new()
    };
    let metrics = MetricsFile::new(
        &trained,
        comparison,
        &set,
        &data_dir.display().to_string(),
        overrides.split,
        validation_families,
    );
    write_model_dir(out_dir, &trained.predictor, &metrics)?;
    Ok(TrainOutcome { trained, metrics })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::fixture::write_dataset;

    #[test]
    fn geometry_split_groups_skills_that_share_a_training_feature_vector() {
        let tmp = tempfile::tempdir().unwrap();
        write_dataset(tmp.path());
        let mut ds = Dataset::load(tmp.path()).unwrap();
        for p in ds
            .pairs
            .iter_mut()
            .filter(|p| p.train_idx == 0 || p.train_idx == 5)
        {
            p.train_features = vec![0.0; 4];
        }
        let by_skill = training_set(&ds, SplitBy::Skill, None).unwrap();
        let by_geometry = training_set(&ds, SplitBy::Geometry, None).unwrap();
        for ((p, s), g) in ds
            .pairs
            .iter()
            .zip(&by_skill.samples)
            .zip(&by_geometry.samples)
        {
            assert_eq!(s.group, p.train_idx);
            for (q, h) in ds.pairs.iter().zip(&by_geometry.samples) {
                assert_eq!(g.group == h.group, p.train_features == q.train_features);
            }
        }
        let distinct = |set: &TrainingSet| {
            set.samples
                .iter()
                .map(|s| s.group)
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        };
        assert_eq!((distinct(&by_skill), distinct(&by_geometry)), (12, 11));
        assert_eq!("geometry".parse::<SplitBy>(), Ok(SplitBy::Geometry));
        assert!("other".parse::<SplitBy>().is_err());
    }
}

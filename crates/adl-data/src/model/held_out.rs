//! A trained model measured on a data set it never saw (another gen-data run: other skills,
//! other test tasks), with the skills described and not: the learning curve's yardstick.

use adl_precond::Predictor;
use adl_precond::metrics::Metrics;
use anyhow::{Context, Result, ensure};
use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, SkillDescriptions};
use crate::model::{SplitBy, training_set};

/// The metrics of a model on a held-out data set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeldOutMetrics {
    /// Skills (training tasks) of the data set.
    pub skills: usize,
    /// Its (skill, test task) pairs.
    pub pairs: usize,
    /// The model's predictions with each skill described (as after the skill is learned);
    /// the same as `undescribed` for a model of the tasks only.
    pub described: Metrics,
    /// With no skill described (as a plan predicts a skill it has not learned yet).
    pub undescribed: Metrics,
}

/// Measure `predictor` on every pair of `ds`, whose skills `skills` describes (`None`: a model
/// of the tasks only, or a domain without descriptions). The data set's feature names must be
/// the model's.
pub fn held_out_metrics(
    predictor: &Predictor,
    ds: &Dataset,
    skills: Option<&SkillDescriptions>,
) -> Result<HeldOutMetrics> {
    predictor.check_features(&ds.manifest.feature_names)?;
    let skills = skills.filter(|_| predictor.skill_features() > 0);
    let set = training_set(ds, SplitBy::Skill, skills)?;
    ensure!(
        !set.samples.is_empty(),
        "the held-out data set has no pairs"
    );
    let rates: Vec<f64> = set.samples.iter().map(|s| s.target).collect();
    let predict = |described: bool| -> Result<Vec<f64>> {
        let pairs: Vec<_> = set
            .samples
            .iter()
            .map(|s| {
                let d = (described && !s.skill.is_empty()).then_some(s.skill.as_slice());
                (s.a.as_slice(), s.b.as_slice(), d)
            })
            .collect();
        predictor
            .predict_described(&pairs)
            .context("cannot predict the held-out pairs")
    };
    Ok(HeldOutMetrics {
        skills: ds.manifest.n,
        pairs: set.samples.len(),
        described: Metrics::compute(&predict(true)?, &rates),
        undescribed: Metrics::compute(&predict(false)?, &rates),
    })
}

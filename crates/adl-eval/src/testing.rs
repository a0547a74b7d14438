//! Test helpers shared by the crate's unit tests.

use adl_domain::toy::Toy;
use adl_domain::{Domain, derive_seed};
use adl_planner::Costs;
use adl_precond::Predictor;

use crate::beliefs::UpdatePrior;
use crate::evaluation::{EvaluationConfig, ORACLE};
use crate::session::REPLAN;

/// A model trained on the toy domain's own transfer data (features: grid coordinates).
pub(crate) fn toy_model() -> Predictor {
    toy_model_of(&Toy::default())
}

/// The same for `toy`: with `Toy::described()`, a skill-aware model (each skill described by
/// its grid point).
pub(crate) fn toy_model_of(toy: &Toy) -> Predictor {
    use adl_precond::{PrecondConfig, Sample, TrainingSet};
    let tasks: Vec<[u8; 2]> = (0..4).flat_map(|x| (0..4).map(move |y| [x, y])).collect();
    let mut samples = Vec::new();
    for (g, a) in tasks.iter().enumerate() {
        for b in &tasks {
            let hits = (0..20)
                .filter(|&t| toy.execute(a, b, derive_seed(3, &[g as u64, t])))
                .count();
            samples.push(Sample {
                a: toy.features(a),
                b: toy.features(b),
                skill: toy.skill_features(&toy.learn_skill(a, 0)),
                target: hits as f64 / 20.0,
                group: g,
            });
        }
    }
    let set = TrainingSet {
        domain: "toy".into(),
        dataset_hash: "test".into(),
        feature_names: toy.feature_names(),
        feature_ranges: toy.feature_ranges(),
        skill_feature_names: toy.skill_feature_names(),
        skill_feature_ranges: toy.skill_feature_ranges(),
        samples,
    };
    let config = PrecondConfig {
        max_epochs: 60,
        skill_features: toy.skill_feature_names().len(),
        ..PrecondConfig::new(2)
    };
    adl_precond::train(&config, &set, &mut |_| {})
        .unwrap()
        .predictor
}

/// The settings of the figure's defaults (levels 0..10, paper costs, the compared policies,
/// the screened oracle), for the tests to override.
pub(crate) fn config() -> EvaluationConfig {
    EvaluationConfig {
        pretrained_levels: vec![0, 2, 4, 6, 8, 10],
        sequences: 60,
        n_tasks: 20,
        costs: Costs::PAPER,
        policies: ["adl", "ad", "cba:0.5", "cba:0.2", "alm", REPLAN, ORACLE]
            .map(String::from)
            .to_vec(),
        oracle_rollouts: 20,
        oracle_screen: 5,
        cba_grid: Vec::new(),
        seed: 1,
        update: UpdatePrior::DEFAULT,
        shift: None,
        shard: None,
    }
}

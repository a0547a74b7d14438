//! A small data set for the model's tests: 12 skills x 10 test tasks in 3 families.

use std::path::Path;

use crate::dataset::{
    FORMAT_VERSION, MANIFEST_FILE, Manifest, PAIRS_FILE, PairRecord, RunInfo, SKILLS_FILE, Summary,
    TASKS_FILE, pairs_to_csv,
};
use crate::fsutil;

pub(crate) fn names() -> Vec<String> {
    ["wall_px_m", "wall_nx_m", "wall_pz_m", "wall_nz_m"]
        .map(String::from)
        .to_vec()
}

/// A data set of 12 skills x 10 test tasks in 3 families: a skill succeeds on tasks of its
/// own family (8/10 trials) and fails elsewhere (1/10).
pub(crate) fn write_dataset(dir: &Path) {
    let family = |f: usize, j: usize| -> Vec<f64> {
        (0..4)
            .map(|d| ((f * 3 + d) % 5) as f64 * 0.02 + j as f64 * 0.001)
            .collect()
    };
    let mut pairs = Vec::new();
    for i in 0..12 {
        for t in 0..10 {
            let (fa, fb) = (i % 3, t % 3);
            pairs.push(PairRecord {
                train_idx: i,
                train_task: format!("train{i}"),
                test_task: format!("test{t}"),
                train_features: family(fa, i % 4),
                test_features: family(fb, t % 4),
                trials: 10,
                successes: if fa == fb { 8 } else { 1 },
            });
        }
    }
    let manifest = Manifest {
        format_version: FORMAT_VERSION,
        domain: "test-domain".into(),
        feature_names: names(),
        feature_ranges: vec![(0.0, 0.1); 4],
        m: 10,
        n: 12,
        trials: 10,
        seed: 1,
        adl_version: "test".into(),
        domain_config: serde_json::json!({}),
        acquire: None,
        summary: Summary {
            n_pairs: pairs.len(),
            positive_fraction: 0.33,
            mean_success: 0.3,
            own_task_success: 0.8,
            other_family_success: 0.1,
            same_family_success: 0.8,
            n_families: 3,
        },
        run: RunInfo {
            wall_clock_s: 0.0,
            learn_s: 0.0,
            evaluate_s: 0.0,
            n_rollouts: 0,
            rollouts_per_s: 0.0,
            acquire_train_s: None,
        },
    };
    fsutil::write_atomic(
        &dir.join(PAIRS_FILE),
        &pairs_to_csv(&names(), &pairs).unwrap(),
    )
    .unwrap();
    fsutil::write_atomic(&dir.join(TASKS_FILE), b"[]\n").unwrap();
    fsutil::write_atomic(&dir.join(SKILLS_FILE), b"[]\n").unwrap();
    fsutil::write_json(&dir.join(MANIFEST_FILE), &manifest).unwrap();
}

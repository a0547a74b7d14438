//! The committed default model (`models/precond/`) is usable as the commands will use it: it
//! loads against the block-insertion domain's features and has learned the transfer structure
//! of the simulator (same-family pairs predicted far above other-family pairs).

use adl_domain::Domain;
use adl_e2e::workspace;

#[test]
fn committed_model_loads_for_the_block_insertion_features_and_separates_families() {
    let root = workspace();
    let (domain, _) = adl_pipeline::domains::block_insertion(&root.join("scenes")).unwrap();
    let model =
        adl_pipeline::train::load_model(&root.join("models/precond"), &domain.feature_names())
            .unwrap();

    let tasks = domain.all_tasks();
    let features: Vec<Vec<f64>> = tasks.iter().map(|t| domain.features(t)).collect();
    let matrix = model.transfer_matrix(&features, &features).unwrap();
    let (mut same, mut other) = (Vec::new(), Vec::new());
    for (a, row) in tasks.iter().zip(&matrix) {
        for (b, &p) in tasks.iter().zip(row) {
            assert!((0.0..=1.0).contains(&p), "prediction {p} outside [0, 1]");
            let family = domain.task_family(a);
            if family == "open" || a.id == b.id {
                continue; // open slots have no wall geometry to share
            }
            if family == domain.task_family(b) {
                same.push(p)
            } else {
                other.push(p)
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(!same.is_empty() && !other.is_empty());
    let (same, other) = (mean(&same), mean(&other));
    eprintln!("mean predicted success: same family {same:.3}, other family {other:.3}");
    assert!(
        same > 0.5 && other < 0.25 && same > other + 0.4,
        "same-family {same:.3}, other-family {other:.3}"
    );
}

#[test]
fn committed_model_refuses_other_features() {
    let dir = workspace().join("models/precond");
    let wrong = vec!["a".to_string(), "b".to_string()];
    let err = adl_pipeline::train::load_model(&dir, &wrong).unwrap_err();
    let text = format!("{err:#}");
    assert!(text.contains("feature"), "{text}");
    assert_eq!(text.lines().count(), 1, "{text}");
}

//! Property tests of the committed models' predictions (proptest, a fixed seed; `PROPTEST_CASES`
//! sets how many cases): any finite feature vectors give probabilities in [0, 1], NaN or
//! infinite features are refused with a one-line error naming the pair and the feature, a
//! batch predicts what its pairs predict one by one, and transfer tables have the shape of
//! their task lists (empty ones included).

use adl_precond::{PrecondError, Predictor};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn config(cases: u32) -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    Config {
        cases,
        rng_seed: RngSeed::Fixed(20_260_419),
        failure_persistence: None,
        ..Config::default()
    }
}

/// The committed models: block insertion (4 features) and Lego (66).
fn models() -> &'static [Predictor; 2] {
    static MODELS: std::sync::OnceLock<[Predictor; 2]> = std::sync::OnceLock::new();
    MODELS.get_or_init(|| {
        let load = |dir: &str| {
            let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
            let config = std::fs::read_to_string(root.join(dir).join("config.json")).unwrap();
            let weights = std::fs::read(root.join(dir).join("weights.bpk")).unwrap();
            Predictor::from_bytes(&config, &weights).unwrap()
        };
        [load("precond"), load("precond-lego")]
    })
}

/// Any finite number, the extremes often: 0, the largest and smallest normal magnitudes,
/// subnormals, values of the features' own scale.
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(-5e-324),
        3 => -1.0..1.0f64,
        3 => prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
    ]
}

fn not_finite() -> impl Strategy<Value = f64> {
    prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
}

/// Pairs of feature vectors of width `k`.
fn pairs(k: usize, max: usize) -> impl Strategy<Value = Vec<(Vec<f64>, Vec<f64>)>> {
    prop::collection::vec(
        (
            prop::collection::vec(finite(), k),
            prop::collection::vec(finite(), k),
        ),
        0..max,
    )
}

fn predict(model: &Predictor, pairs: &[(Vec<f64>, Vec<f64>)]) -> Result<Vec<f64>, PrecondError> {
    let refs: Vec<(&[f64], &[f64])> = pairs
        .iter()
        .map(|(a, b)| (a.as_slice(), b.as_slice()))
        .collect();
    model.predict(&refs)
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn any_finite_features_predict_probabilities(
        which in 0..2usize,
        seed_pairs in pairs(66, 12),
    ) {
        let model = &models()[which];
        let k = model.features();
        let pairs: Vec<(Vec<f64>, Vec<f64>)> = seed_pairs
            .into_iter()
            .map(|(a, b)| (a[..k].to_vec(), b[..k].to_vec()))
            .collect();
        let p = predict(model, &pairs).unwrap();
        prop_assert_eq!(p.len(), pairs.len());
        for (v, pair) in p.iter().zip(&pairs) {
            prop_assert!((0.0..=1.0).contains(v), "{v} for {pair:?}");
        }
        // A batch predicts what its pairs predict one by one.
        for (v, (a, b)) in p.iter().zip(&pairs) {
            prop_assert_eq!(*v, model.predict_one(a, b).unwrap());
        }
    }

    #[test]
    fn nan_or_infinite_features_are_a_one_line_error_naming_the_pair_and_feature(
        which in 0..2usize,
        seed_pairs in pairs(66, 6),
        bad in not_finite(),
        at in any::<prop::sample::Index>(),
        in_test_task in any::<bool>(),
    ) {
        let model = &models()[which];
        let k = model.features();
        let mut pairs: Vec<(Vec<f64>, Vec<f64>)> = seed_pairs
            .into_iter()
            .map(|(a, b)| (a[..k].to_vec(), b[..k].to_vec()))
            .collect();
        pairs.push((vec![0.0; k], vec![0.0; k]));
        let i = at.index(pairs.len());
        let j = at.index(k);
        let vector = if in_test_task { &mut pairs[i].1 } else { &mut pairs[i].0 };
        vector[j] = bad;
        let e = predict(model, &pairs).unwrap_err();
        prop_assert!(matches!(e, PrecondError::NotFinite(_)), "{e}");
        let message = e.to_string();
        prop_assert!(!message.contains('\n'), "{message}");
        // The first bad value is named: this one, unless an earlier pair had one (none has).
        let task = if in_test_task { "test" } else { "training" };
        let expected = format!("pair {i}: feature {j} ({}) of the {task} task is {bad}", model.info().feature_names[j]);
        prop_assert!(message.contains(&expected), "{message} lacks {expected}");
    }

    #[test]
    fn transfer_tables_have_the_shape_of_their_task_lists(
        train in prop::collection::vec(prop::collection::vec(-1.0..1.0f64, 4), 0..5),
        test in prop::collection::vec(prop::collection::vec(-1.0..1.0f64, 4), 0..5),
    ) {
        let t = models()[0].transfer_matrix(&train, &test).unwrap();
        prop_assert_eq!(t.len(), train.len());
        for row in &t {
            prop_assert_eq!(row.len(), test.len());
            prop_assert!(row.iter().all(|p| (0.0..=1.0).contains(p)));
        }
    }
}

/// The counterexample proptest found: a feature of `f64::MAX` normalised to an infinity, and
/// the network's sum of infinities of both signs predicted NaN. Normalised features are now
/// clamped to `adl_precond::MAX_NORMALISED`; every extreme finite value predicts a probability.
#[test]
fn the_largest_finite_features_predict_probabilities() {
    for model in models() {
        let k = model.features();
        for v in [f64::MAX, f64::MIN, 1e300, -1e300] {
            let zero = vec![0.0; k];
            let mut far = vec![0.0; k];
            far[1] = v;
            let all_far = vec![v; k];
            for (a, b) in [
                (&zero, &far),
                (&far, &zero),
                (&all_far, &zero),
                (&all_far, &all_far),
            ] {
                let p = model.predict_one(a, b).unwrap();
                assert!((0.0..=1.0).contains(&p), "{p} for a feature of {v}");
            }
        }
    }
}

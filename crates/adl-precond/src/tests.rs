//! Tests on synthetic data with a known rule.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::*;

const K: usize = 4;

/// Tasks in 6 families (centres in [0, 0.1]^4 plus small noise). A skill learned on a succeeds
/// on b with probability sigmoid(300 (t - |a0 - b0| - |a1 - b1|)) where the tolerance t is 0.04
/// for skills learned on tasks with a2 > 0.05 and 0.015 otherwise (an interaction a linear model
/// cannot express); feature 3 is irrelevant. Labels are success rates over 10 trials.
pub(crate) fn synthetic_set(n_train: usize, n_test: usize, seed: u64) -> TrainingSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let centres: Vec<[f64; K]> = (0..6)
        .map(|_| std::array::from_fn(|_| rng.random_range(0.0..0.1)))
        .collect();
    let task = |rng: &mut ChaCha8Rng| -> Vec<f64> {
        let c = centres[rng.random_range(0..centres.len())];
        c.iter()
            .map(|&v| (v + rng.random_range(-0.01..0.01f64)).clamp(0.0, 0.1))
            .collect()
    };
    let test_tasks: Vec<Vec<f64>> = (0..n_test).map(|_| task(&mut rng)).collect();
    let mut samples = Vec::new();
    for g in 0..n_train {
        let a = task(&mut rng);
        for b in &test_tasks {
            let d = (a[0] - b[0]).abs() + (a[1] - b[1]).abs();
            let tolerance = if a[2] > 0.05 { 0.04 } else { 0.015 };
            let p = 1.0 / (1.0 + (-300.0 * (tolerance - d)).exp());
            let successes = (0..10).filter(|_| rng.random_bool(p)).count();
            samples.push(Sample {
                a: a.clone(),
                b: b.clone(),
                skill: Vec::new(),
                target: successes as f64 / 10.0,
                group: g,
            });
        }
    }
    TrainingSet {
        domain: "synthetic".into(),
        dataset_hash: "0123".into(),
        feature_names: (0..K).map(|i| format!("f{i}_m")).collect(),
        feature_ranges: vec![(0.0, 0.1); K],
        skill_feature_names: Vec::new(),
        skill_feature_ranges: Vec::new(),
        samples,
    }
}

fn quick_config() -> PrecondConfig {
    PrecondConfig {
        max_epochs: 40,
        patience: 10,
        ..PrecondConfig::new(K)
    }
}

fn queries(set: &TrainingSet) -> Vec<(&[f64], &[f64])> {
    set.samples
        .iter()
        .take(200)
        .map(|s| (s.a.as_slice(), s.b.as_slice()))
        .collect()
}

#[test]
fn training_on_a_known_rule_reaches_high_auc_and_beats_baselines() {
    let set = synthetic_set(40, 40, 1);
    let config = PrecondConfig {
        max_epochs: 200,
        patience: 20,
        ..quick_config()
    };
    let mut epochs = 0;
    let trained = train(&config, &set, &mut |r| epochs = r.epoch).unwrap();
    assert_eq!(epochs, trained.history.len());
    let cmp = compare_on_validation(&trained, &set).unwrap();
    eprintln!(
        "epochs {} best {} seconds {:.2}\nmlp {:?}\nlogistic {:?}\nnn {:?}",
        trained.history.len(),
        trained.best_epoch,
        trained.seconds,
        cmp.mlp,
        cmp.logistic,
        cmp.knn
    );
    assert!(cmp.mlp.roc_auc > 0.9, "{:?}", cmp.mlp);
    assert!(cmp.mlp.roc_auc > cmp.logistic.roc_auc && cmp.mlp.brier < cmp.logistic.brier);
    assert!(cmp.mlp.roc_auc > cmp.knn.roc_auc && cmp.mlp.brier < cmp.knn.brier);
    assert_eq!(cmp.validation_skills, 8);
    assert_eq!(cmp.validation_pairs, 8 * 40);
}

#[test]
fn validation_split_separates_training_tasks() {
    let groups: Vec<usize> = (0..50).flat_map(|g| [g; 3]).collect();
    let split = split_by_group(&groups, 0.2, 7).unwrap();
    assert_eq!(split.validation_groups.len(), 10);
    assert_eq!(split.train_groups, 40);
    assert_eq!(split.train.len() + split.validation.len(), groups.len());
    for &i in &split.train {
        assert!(!split.validation_groups.contains(&groups[i]));
    }
    assert_eq!(split, split_by_group(&groups, 0.2, 7).unwrap());
    assert!(split_by_group(&[3, 3, 3], 0.2, 0).is_err());
}

#[test]
fn same_seed_gives_identical_weights_and_save_load_round_trips() {
    let set = synthetic_set(10, 12, 2);
    let config = PrecondConfig {
        max_epochs: 8,
        ..quick_config()
    };
    let first = train(&config, &set, &mut |_| {}).unwrap();
    let second = train(&config, &set, &mut |_| {}).unwrap();
    let (json, weights) = first.predictor.to_bytes().unwrap();
    assert_eq!(
        (json.clone(), weights.clone()),
        second.predictor.to_bytes().unwrap()
    );
    let other_seed = train(&PrecondConfig { seed: 1, ..config }, &set, &mut |_| {}).unwrap();
    assert_ne!(weights, other_seed.predictor.to_bytes().unwrap().1);

    let loaded = Predictor::from_bytes(&json, &weights).unwrap();
    assert_eq!(loaded.info(), first.predictor.info());
    let q = queries(&set);
    let before = first.predictor.predict(&q).unwrap();
    assert_eq!(before, loaded.predict(&q).unwrap());
    assert!(before.iter().all(|p| (0.0..=1.0).contains(p)));
    // Batched and one-at-a-time inference agree.
    assert_eq!(before[3], loaded.predict_one(q[3].0, q[3].1).unwrap());
    assert_eq!(loaded.to_bytes().unwrap().1, weights);
    let tasks: Vec<Vec<f64>> = set.samples.iter().take(3).map(|s| s.b.clone()).collect();
    let table = loaded.transfer_matrix(&tasks[..2], &tasks).unwrap();
    assert_eq!((table.len(), table[1].len()), (2, 3));
    assert_eq!(
        table[1][2],
        loaded.predict_one(&tasks[1], &tasks[2]).unwrap()
    );
}

#[test]
fn mismatched_input_width_features_or_corrupt_bytes_are_errors() {
    let set = synthetic_set(4, 5, 3);
    let config = PrecondConfig {
        max_epochs: 2,
        ..quick_config()
    };
    let trained = train(&config, &set, &mut |_| {}).unwrap();
    let (json, weights) = trained.predictor.to_bytes().unwrap();

    // A config claiming 3 features per task (input width 9) cannot load 4-feature weights.
    let mut info = trained.predictor.info().clone();
    info.config.features = 3;
    info.feature_names.pop();
    info.feature_ranges.pop();
    let narrow = serde_json::to_string(&info).unwrap();
    let err = Predictor::from_bytes(&narrow, &weights).unwrap_err();
    assert!(matches!(err, PrecondError::WeightsDoNotFit(_)), "{err}");
    assert!(!err.to_string().contains('\n'), "{err}");

    // Queries of the wrong width.
    let short = [0.0; 3];
    let err = trained
        .predictor
        .predict(&[(&short[..], &short[..])])
        .unwrap_err();
    assert!(matches!(err, PrecondError::InputWidth(_)), "{err}");

    // Feature names of another domain.
    let p = &trained.predictor;
    p.check_features(&set.feature_names).unwrap();
    let mut names = set.feature_names.clone();
    names.swap(0, 1);
    assert!(matches!(
        p.check_features(&names),
        Err(PrecondError::FeatureMismatch(_))
    ));
    assert!(matches!(
        p.check_features(&names[..3]),
        Err(PrecondError::FeatureMismatch(_))
    ));

    // Corrupt files.
    assert!(matches!(
        Predictor::from_bytes("{", &weights),
        Err(PrecondError::CorruptConfig(_))
    ));
    let inconsistent = json.replace("\"features\": 4", "\"features\": 5");
    assert!(matches!(
        Predictor::from_bytes(&inconsistent, &weights),
        Err(PrecondError::CorruptConfig(_))
    ));
    let err = Predictor::from_bytes(&json, &weights[..weights.len() / 2]).unwrap_err();
    assert!(matches!(err, PrecondError::CorruptWeights(_)), "{err}");
    assert!(Predictor::from_bytes(&json, b"garbage").is_err());
    // A field name with a newline, quoted back by serde, stays one line (fuzzing found it:
    // crates/adl-fuzz/regressions/model-config/).
    let odd = json.replacen("\"config\"", "\"con\\nfig\"", 1);
    let err = Predictor::from_bytes(&odd, &weights).unwrap_err();
    assert!(matches!(err, PrecondError::CorruptConfig(_)), "{err}");
    let message = err.to_string();
    assert!(
        message.contains("con\\nfig") && !message.contains('\n'),
        "{message}"
    );

    // Training set inconsistent with the config.
    assert!(train(&PrecondConfig::new(3), &set, &mut |_| {}).is_err());
}

#[test]
fn predictor_can_be_shared_between_threads() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Predictor>();
}

/// The committed block-insertion model's `config.json` without its skill features: the
/// config of the model the fuzzing regressions were found on.
fn tasks_only_config(root: &std::path::Path) -> String {
    let text = std::fs::read_to_string(root.join("models/precond/config.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in ["skill_features", "ensemble"] {
        v["config"].as_object_mut().unwrap().remove(key);
    }
    for key in ["skill_feature_names", "skill_feature_ranges", "spread"] {
        v.as_object_mut().unwrap().remove(key);
    }
    v.to_string()
}

#[test]
fn weights_that_are_not_finite_numbers_are_refused() {
    // What fuzzing found (crates/adl-fuzz/regressions/model-weights/): weights that decode, fit
    // the config the committed model had then (the tasks only) and hold NaN, which predicted NaN.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let config = tasks_only_config(&root);
    let weights = std::fs::read(
        root.join("crates/adl-fuzz/regressions/model-weights/nan-weights-predicted-nan.bpk"),
    )
    .unwrap();
    let err = Predictor::from_bytes(&config, &weights).unwrap_err();
    assert!(matches!(err, PrecondError::CorruptWeights(_)), "{err}");
    assert_eq!(
        err.to_string(),
        "corrupt model weights: a weight is NaN or infinite"
    );
}

#[test]
fn weights_stored_as_integers_are_refused() {
    // What fuzzing found (crates/adl-fuzz/regressions/model-weights/): weights that decode and
    // have the shapes the committed model had then but hold a tensor of integers, on which
    // burn panicked.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let config = tasks_only_config(&root);
    let weights = std::fs::read(
        root.join("crates/adl-fuzz/regressions/model-weights/integer-weights-panicked.bpk"),
    )
    .unwrap();
    let err = Predictor::from_bytes(&config, &weights).unwrap_err();
    assert!(matches!(err, PrecondError::CorruptWeights(_)), "{err}");
    let message = err.to_string();
    assert!(
        message.contains("values, expected f32") && !message.contains('\n'),
        "{message}"
    );
}

/// [`synthetic_set`] where the tolerance is the skill's, not its task's: each skill draws
/// `h` in {0, 1} at random (0.04 or 0.015), which no task feature shows, and describes
/// itself by `[h]`.
fn skill_described_set(n_train: usize, n_test: usize, seed: u64) -> TrainingSet {
    let mut set = synthetic_set(n_train, n_test, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5c11);
    let hidden: Vec<f64> = (0..n_train)
        .map(|_| f64::from(u8::from(rng.random_bool(0.5))))
        .collect();
    for s in &mut set.samples {
        let h = hidden[s.group];
        let d = (s.a[0] - s.b[0]).abs() + (s.a[1] - s.b[1]).abs();
        let tolerance = if h > 0.5 { 0.04 } else { 0.015 };
        s.target = 1.0 / (1.0 + (-300.0 * (tolerance - d)).exp());
        s.skill = vec![h];
    }
    set.skill_feature_names = vec!["wide".into()];
    set.skill_feature_ranges = vec![(0.0, 1.0)];
    set
}

#[test]
fn a_model_given_the_skills_description_predicts_what_the_tasks_cannot_show() {
    let set = skill_described_set(40, 40, 3);
    let config = PrecondConfig {
        max_epochs: 200,
        patience: 20,
        skill_features: 1,
        ..quick_config()
    };
    let trained = train(&config, &set, &mut |_| {}).unwrap();
    assert_eq!(trained.predictor.skill_features(), 1);
    assert_eq!(trained.predictor.info().skill_feature_names, ["wide"]);
    let cmp = compare_on_validation(&trained, &set).unwrap();
    let undescribed = cmp.mlp_undescribed.clone().unwrap();
    eprintln!("described {:?}\nundescribed {undescribed:?}", cmp.mlp);
    // Half of the validation skills are wide, half narrow, and only the description says
    // which: without it the model can only predict their mixture.
    assert!(
        cmp.mlp.brier_rate < 0.6 * undescribed.brier_rate,
        "{} vs {}",
        cmp.mlp.brier_rate,
        undescribed.brier_rate
    );
    // The same network without skill features is the paper's model, whose undescribed and
    // only prediction is no better than the mixture.
    let tasks_only = train(
        &PrecondConfig {
            skill_features: 0,
            ..config.clone()
        },
        &set,
        &mut |_| {},
    )
    .unwrap();
    let plain = compare_on_validation(&tasks_only, &set).unwrap();
    assert!(plain.mlp_undescribed.is_none());
    assert!(cmp.mlp.brier_rate < 0.6 * plain.mlp.brier_rate);
    // Each kind of prediction has its own spread, fitted on the same skills: an undescribed
    // prediction (the skills' mixture) is less sure than a described one.
    let info = trained.predictor.info();
    let (known, unknown) = (info.spread.unwrap(), info.spread_unknown.unwrap());
    assert!(unknown.sd(0.0) > known.sd(0.0), "{known:?} {unknown:?}");
    let s0 = &set.samples[0];
    let both = trained
        .predictor
        .predict_spread(&[
            (s0.a.as_slice(), s0.b.as_slice(), Some(s0.skill.as_slice())),
            (s0.a.as_slice(), s0.b.as_slice(), None),
        ])
        .unwrap();
    assert_eq!(both[0].sd, Some(known.sd(both[0].member_sd)));
    assert_eq!(both[1].sd, Some(unknown.sd(both[1].member_sd)));
    assert!(tasks_only.predictor.info().spread_unknown.is_none());

    // The description survives saving, and a description of the wrong length or with a NaN
    // is an error naming it.
    let (json, weights) = trained.predictor.to_bytes().unwrap();
    assert!(json.contains("\"skill_features\": 1"), "{json}");
    let back = Predictor::from_bytes(&json, &weights).unwrap();
    let s = &set.samples[0];
    let pair = [(s.a.as_slice(), s.b.as_slice(), Some(s.skill.as_slice()))];
    assert_eq!(
        back.predict_described(&pair).unwrap(),
        trained.predictor.predict_described(&pair).unwrap()
    );
    let two = [0.0, 1.0];
    let err = back
        .predict_described(&[(s.a.as_slice(), s.b.as_slice(), Some(&two[..]))])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("skill has 2 features, the model expects 1"),
        "{err}"
    );
    let nan = [f64::NAN];
    let err = back
        .predict_described(&[(s.a.as_slice(), s.b.as_slice(), Some(&nan[..]))])
        .unwrap_err()
        .to_string();
    assert!(err.contains("skill feature 0 (wide) is NaN"), "{err}");
    // A config naming a different number of skill features than it has names is corrupt.
    let broken = json.replace("\"skill_features\": 1", "\"skill_features\": 2");
    let err = Predictor::from_bytes(&broken, &weights)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("2 skill features but 1 skill feature names"),
        "{err}"
    );
}

#[test]
fn the_input_of_an_unknown_skill_is_zeros_and_a_zero_flag() {
    let enc = InputEncoder::with_skill(
        vec![(0.0, 1.0); 2],
        vec![(0.0, 2.0), (-1.0, 1.0)],
        InputLayout::ConcatAbsDiff,
    );
    assert_eq!(enc.width(), 3 * 2 + 2 + 1);
    let known = enc
        .encode_described(&[0.0, 1.0], &[1.0, 1.0], Some(&[2.0, 0.0]))
        .unwrap();
    assert_eq!(known, [-1.0, 1.0, 1.0, 1.0, 2.0, 0.0, 1.0, 0.0, 1.0]);
    let unknown = enc.encode(&[0.0, 1.0], &[1.0, 1.0]).unwrap();
    assert_eq!(unknown, [-1.0, 1.0, 1.0, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
}

#[test]
fn a_calibrated_model_predicts_through_its_map_and_a_broken_map_is_refused() {
    let set = synthetic_set(20, 20, 4);
    let config = PrecondConfig {
        calibrate: true,
        ..quick_config()
    };
    let trained = train(&config, &set, &mut |_| {}).unwrap();
    let map = trained
        .predictor
        .info()
        .calibration
        .clone()
        .expect("fitted");
    assert!(map.is_valid());
    let plain = train(
        &PrecondConfig {
            calibrate: false,
            ..config.clone()
        },
        &set,
        &mut |_| {},
    )
    .unwrap();
    // The same network (same seed), its predictions mapped.
    let q = queries(&set);
    let raw = plain.predictor.predict(&q).unwrap();
    let calibrated = trained.predictor.predict(&q).unwrap();
    for (r, c) in raw.iter().zip(&calibrated) {
        assert!((map.apply(*r) - c).abs() < 1e-12, "{r} -> {c}");
    }
    let (json, weights) = trained.predictor.to_bytes().unwrap();
    let back = Predictor::from_bytes(&json, &weights).unwrap();
    assert_eq!(back.predict(&q).unwrap(), calibrated);
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["calibration"]["y"][0] = serde_json::json!(1.5);
    let err = Predictor::from_bytes(&v.to_string(), &weights)
        .unwrap_err()
        .to_string();
    assert!(err.contains("calibration: knots must increase"), "{err}");
}

#[test]
fn an_ensemble_predicts_its_members_mean_with_their_spread_and_round_trips() {
    let set = synthetic_set(30, 30, 4);
    let config = PrecondConfig {
        ensemble: 3,
        held_out_test_tasks: 0.2,
        ..quick_config()
    };
    let trained = train(&config, &set, &mut |_| {}).unwrap();
    assert_eq!(trained.member_epochs.len(), 3);
    let p = &trained.predictor;
    assert_eq!(p.members().len(), 3);
    // The members differ (their own seeds), and the prediction is their mean probability.
    let described: Vec<Described<'_>> = queries(&set).iter().map(|&(a, b)| (a, b, None)).collect();
    let spread = p.predict_spread(&described).unwrap();
    let fitted = p
        .info()
        .spread
        .expect("a spread fitted on the validation skills");
    assert!(fitted.is_valid() && fitted.skills >= 2, "{fitted:?}");
    assert!(
        spread.iter().any(|x| x.member_sd > 1e-3),
        "members that never disagree"
    );
    let encoded = p.encoder().encode_batch(&described[..1]).unwrap();
    let width = p.encoder().width();
    let mean = p
        .members()
        .iter()
        .map(|m| {
            let x = burn::tensor::Tensor::<2>::from_data(
                burn::tensor::TensorData::new(encoded.clone(), [1, width]),
                &crate::predictor::cpu_device(),
            );
            m.forward(x).into_data().iter::<f32>().next().unwrap() as f64
        })
        .sum::<f64>()
        / 3.0;
    assert!(
        (spread[0].p - mean).abs() < 1e-12,
        "{} vs {mean}",
        spread[0].p
    );
    for x in &spread {
        assert_eq!(x.sd, Some(fitted.sd(x.member_sd)));
    }
    // Held-out test tasks: no training pair runs on one; their validation pairs are a subset.
    let split = &trained.split;
    assert!(!split.unseen_tasks.is_empty());
    let held: Vec<&Vec<f64>> = split
        .unseen_tasks
        .iter()
        .map(|&i| &set.samples[i].b)
        .collect();
    assert!(
        split
            .unseen_tasks
            .iter()
            .all(|i| split.validation.contains(i))
    );
    assert!(
        split
            .train
            .iter()
            .all(|&i| !held.contains(&&set.samples[i].b))
    );
    // Saved and loaded: the same predictions, the same bytes; the same config and set train
    // the same ensemble (threads do not matter).
    let (json, weights) = p.to_bytes().unwrap();
    let back = Predictor::from_bytes(&json, &weights).unwrap();
    assert_eq!(back.predict_spread(&described).unwrap(), spread);
    assert_eq!(back.to_bytes().unwrap(), (json.clone(), weights.clone()));
    let again = train(&config, &set, &mut |_| {}).unwrap();
    assert_eq!(again.predictor.to_bytes().unwrap().1, weights);
    // Weights of three members under a config of two (or of one) do not fit.
    for members in [1, 2] {
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["config"]["ensemble"] = serde_json::json!(members);
        let err = Predictor::from_bytes(&v.to_string(), &weights).unwrap_err();
        assert!(matches!(err, PrecondError::WeightsDoNotFit(_)), "{err}");
    }
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["spread"]["scale"] = serde_json::json!(-1.0);
    let err = Predictor::from_bytes(&v.to_string(), &weights).unwrap_err();
    assert!(err.to_string().contains("spread: scale and floor"), "{err}");
    v["config"]["ensemble"] = serde_json::json!(0);
    let err = Predictor::from_bytes(&v.to_string(), &weights).unwrap_err();
    assert!(
        err.to_string().contains("ensemble 0 must be from 1 to 64"),
        "{err}"
    );
}

#[test]
fn a_model_of_one_member_trains_as_before_ensembles() {
    // Member 0 is the config's own seed and a one-member model is saved as that network
    // alone: an ensemble's first member is the one-member model, weight for weight.
    let set = synthetic_set(20, 20, 6);
    let one = train(&quick_config(), &set, &mut |_| {}).unwrap();
    let three = train(
        &PrecondConfig {
            ensemble: 3,
            ..quick_config()
        },
        &set,
        &mut |_| {},
    )
    .unwrap();
    use burn::module::Module;
    let record = |m: &PrecondMlp| m.clone().into_record().into_bytes().unwrap().to_vec();
    assert_eq!(
        record(&one.predictor.members()[0]),
        record(&three.predictor.members()[0])
    );
    assert_eq!(
        one.predictor.to_bytes().unwrap().1,
        record(one.predictor.model())
    );
    assert_eq!(
        one.predictor
            .predict_spread(&[(&set.samples[0].a, &set.samples[0].b, None)])
            .unwrap()[0]
            .member_sd,
        0.0
    );
}

/// Skills whose success is `sigmoid(2 - 6 |a - b|_1 + e_s)` on tasks in `[0, 1]^2`, each skill
/// off by its own `e_s ~ N(0, offset_sd^2)` that no feature shows; rates over 20 trials.
fn offset_set(skills: usize, tests: usize, offset_sd: f64, seed: u64) -> TrainingSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let point = |rng: &mut ChaCha8Rng| vec![rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)];
    let test_tasks: Vec<Vec<f64>> = (0..tests).map(|_| point(&mut rng)).collect();
    let mut samples = Vec::new();
    for g in 0..skills {
        let a = point(&mut rng);
        // Box-Muller from two uniforms.
        let (u1, u2): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random_range(0.0..1.0));
        let e = offset_sd * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
        for b in &test_tasks {
            let d = (a[0] - b[0]).abs() + (a[1] - b[1]).abs();
            let p = metrics::sigmoid(2.0 - 6.0 * d + e);
            let successes = (0..20).filter(|_| rng.random_bool(p)).count();
            samples.push(Sample {
                a: a.clone(),
                b: b.clone(),
                skill: Vec::new(),
                target: successes as f64 / 20.0,
                group: g,
            });
        }
    }
    TrainingSet {
        domain: "offsets".into(),
        dataset_hash: "0".into(),
        feature_names: vec!["x".into(), "y".into()],
        feature_ranges: vec![(0.0, 1.0); 2],
        skill_feature_names: Vec::new(),
        skill_feature_ranges: Vec::new(),
        samples,
    }
}

#[test]
fn the_fitted_spread_matches_the_offsets_of_skills_and_tasks_never_seen() {
    // Trained on one world's skills, the spread is checked on 60 new skills on 30 new test
    // tasks: each skill's offset divided by its pairs' spread should be distributed as the
    // spread's own shape says (a share beyond 2 within a factor 1.6 of its tail's).
    let set = offset_set(60, 30, 0.8, 11);
    let config = PrecondConfig {
        held_out_test_tasks: 0.2,
        max_epochs: 80,
        patience: 15,
        ..PrecondConfig::new(2)
    };
    let trained = train(&config, &set, &mut |_| {}).unwrap();
    let spread = trained.predictor.info().spread.unwrap();
    let fresh = offset_set(60, 30, 0.8, 12);
    let pairs: Vec<Described<'_>> = fresh
        .samples
        .iter()
        .map(|s| (s.a.as_slice(), s.b.as_slice(), None))
        .collect();
    let predicted = trained.predictor.predict_spread(&pairs).unwrap();
    let probs: Vec<f64> = predicted.iter().map(|p| p.p).collect();
    let rates: Vec<f64> = fresh.samples.iter().map(|s| s.target).collect();
    let groups: Vec<usize> = fresh.samples.iter().map(|s| s.group).collect();
    let z: Vec<f64> = metrics::skill_offsets(&probs, &rates, &groups)
        .into_iter()
        .map(|(g, e)| {
            let sds: Vec<f64> = predicted
                .iter()
                .zip(&groups)
                .filter(|(_, h)| **h == g)
                .map(|(p, _)| p.sd.unwrap())
                .collect();
            e / (sds.iter().map(|s| s * s).sum::<f64>() / sds.len() as f64).sqrt()
        })
        .collect();
    // P(|U| > 2) under the fitted shape, by the midpoint rule on its density.
    let h = 1e-3;
    let inside: f64 = (0..2000)
        .map(|i| spread.log_density((i as f64 + 0.5) * h).exp() * h)
        .sum::<f64>()
        * 2.0;
    let expected = 1.0 - inside;
    let beyond = z.iter().filter(|z| z.abs() > 2.0).count() as f64 / z.len() as f64;
    eprintln!("{spread:?}: beyond 2 {beyond:.3}, expected {expected:.3}");
    assert!(
        beyond < 1.6 * expected + 0.03 && beyond > expected / 1.6 - 0.03,
        "{spread:?}: {beyond} of the new skills beyond 2, the spread expects {expected}"
    );
    let rms = (z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64).sqrt();
    assert!(rms > 0.5, "a spread far too wide: rms {rms}");
}

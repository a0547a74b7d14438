//! The labelled-pair data set that Algorithm 1 writes and the precondition model trains on.
//!
//! A data set is a directory:
//! - `pairs.csv`: one row per (train task, test task) pair, with a header row (pandas reads it
//!   with `pd.read_csv`). Columns: `train_idx` (index of the outer loop iteration, i.e. of the
//!   skill), `train_task`, `test_task` (task ids), `train_<feature>` and `test_<feature>` for every
//!   feature of the domain, `trials` (executions of the skill on the test task, each with fresh
//!   noise), `successes`, and `success_rate` (= successes / trials).
//! - `tasks.json`: the m test tasks S and the n training tasks, serialized by the domain.
//! - `skills.json`: the n learned skills, `skills[i]` learned on `train_tasks[i]`.
//! - `manifest.json`: parameters, seed, versions, feature names and ranges, wall-clock time and a
//!   summary ([`Manifest`]).
//!
//! Every file is written atomically; `manifest.json` is written last, so a directory with a
//! manifest is complete.

use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::fsutil;

/// Name of the pair table inside a data set directory.
pub const PAIRS_FILE: &str = "pairs.csv";
/// Name of the manifest inside a data set directory.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Name of the task list inside a data set directory.
pub const TASKS_FILE: &str = "tasks.json";
/// Name of the skill list inside a data set directory.
pub const SKILLS_FILE: &str = "skills.json";
/// Version of the data set layout; bumped on incompatible changes.
pub const FORMAT_VERSION: u32 = 1;

/// One labelled pair x = (tau, tau'), y = outcome of the skill learned on tau, run on tau'.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairRecord {
    /// Index i of the outer loop iteration (the skill) that produced the pair.
    pub train_idx: usize,
    /// Id of the training task tau.
    pub train_task: String,
    /// Id of the test task tau'.
    pub test_task: String,
    /// Features of tau, in the manifest's feature order.
    pub train_features: Vec<f64>,
    /// Features of tau', in the manifest's feature order.
    pub test_features: Vec<f64>,
    /// Number of executions of the skill on tau'.
    pub trials: u32,
    /// Number of those executions that succeeded.
    pub successes: u32,
}

impl PairRecord {
    /// Observed success rate, successes / trials, in [0, 1].
    pub fn success_rate(&self) -> f64 {
        if self.trials == 0 {
            0.0
        } else {
            self.successes as f64 / self.trials as f64
        }
    }
}

/// Summary statistics of a data set, printed at the end of `gen-data` and kept in the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of pairs.
    pub n_pairs: usize,
    /// Fraction of pairs whose success rate is >= 0.5 (the binary label's positive class).
    pub positive_fraction: f64,
    /// Mean success rate over all pairs.
    pub mean_success: f64,
    /// Mean success of each skill on its own training task (from the own-task check).
    pub own_task_success: f64,
    /// Mean success rate of skills on test tasks of another family than their training task.
    pub other_family_success: f64,
    /// Mean success rate of skills on test tasks of the same family as their training task.
    pub same_family_success: f64,
    /// Number of distinct task families among the training and test tasks.
    pub n_families: usize,
}

/// Everything needed to interpret and reproduce a data set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Data set layout version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// Domain name (`Domain::name`).
    pub domain: String,
    /// Feature names, in column order.
    pub feature_names: Vec<String>,
    /// Documented `(min, max)` range of each feature.
    pub feature_ranges: Vec<(f64, f64)>,
    /// Number of test tasks m.
    pub m: usize,
    /// Number of training tasks (skills) n.
    pub n: usize,
    /// Executions per pair.
    pub trials: u32,
    /// Base seed.
    pub seed: u64,
    /// Version of the adl crates that wrote the data set.
    pub adl_version: String,
    /// Domain configuration, as the domain serializes it (e.g. simulator and learner settings).
    pub domain_config: serde_json::Value,
    /// Active Algorithm 1's budget (`gen-data --acquire`): then `trials` is the most any pair
    /// was executed and the pairs are the labelled ones only, each with its own trials;
    /// absent for uniform Algorithm 1 (every pair, `trials` times).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acquire: Option<crate::acquire::Acquire>,
    /// Summary statistics.
    pub summary: Summary,
    /// How long the run took. The only part of a data set that differs between two runs with
    /// the same parameters (every other file and field is identical byte for byte).
    pub run: RunInfo,
}

/// Timing of a gen-data run (not part of the data set's identity).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Wall-clock seconds of the run (summed over shards for a merged data set).
    pub wall_clock_s: f64,
    /// Seconds spent in skill learning, summed over iterations (they overlap in parallel runs).
    pub learn_s: f64,
    /// Seconds spent evaluating skills, summed over iterations (they overlap in parallel runs).
    pub evaluate_s: f64,
    /// Number of skill executions (rollouts), own-task checks included.
    pub n_rollouts: u64,
    /// Rollouts per wall-clock second.
    pub rollouts_per_s: f64,
    /// With `--acquire`: seconds spent training the models that chose the batches (inside
    /// the wall-clock time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acquire_train_s: Option<f64>,
}

/// A loaded data set: the manifest and the pairs.
#[derive(Clone, Debug)]
pub struct Dataset {
    /// The manifest.
    pub manifest: Manifest,
    /// The pairs, in file order (by `train_idx`, then test task order).
    pub pairs: Vec<PairRecord>,
    /// SHA-256 of `pairs.csv`, `tasks.json` and `skills.json`, hex: identifies the data set a
    /// model saw (timings in the manifest do not change it).
    pub hash: String,
    /// Family (`Domain::task_family`) of each training task, by `train_idx` (from `tasks.json`;
    /// empty when it lists no training tasks).
    pub train_families: Vec<String>,
}

impl Dataset {
    /// Load a data set directory written by `gen-data` (or `merge`).
    pub fn load(dir: &Path) -> Result<Self> {
        let manifest_path = dir.join(MANIFEST_FILE);
        if !manifest_path.is_file() {
            bail!(
                "{} is not a data set (no {MANIFEST_FILE}; run `cargo xtask gen-data` first)",
                dir.display()
            );
        }
        let manifest: Manifest = fsutil::read_json(&manifest_path)?;
        ensure!(
            manifest.format_version == FORMAT_VERSION,
            "{}: data set format {} is not supported (expected {FORMAT_VERSION})",
            manifest_path.display(),
            manifest.format_version
        );
        let pairs_path = dir.join(PAIRS_FILE);
        let csv_bytes = std::fs::read(&pairs_path)
            .with_context(|| format!("cannot read {}", pairs_path.display()))?;
        let pairs = parse_pairs_csv(&csv_bytes, &manifest.feature_names)
            .with_context(|| format!("malformed {}", pairs_path.display()))?;
        let tasks = std::fs::read(dir.join(TASKS_FILE))
            .with_context(|| format!("cannot read {}", dir.join(TASKS_FILE).display()))?;
        let skills = std::fs::read(dir.join(SKILLS_FILE))
            .with_context(|| format!("cannot read {}", dir.join(SKILLS_FILE).display()))?;
        let hash = sha256_hex(&[&csv_bytes, &tasks, &skills]);
        // Families of the training tasks; empty when tasks.json has no train list (a hand-made
        // data set), which only the split by family needs.
        let listed: serde_json::Value = serde_json::from_slice(&tasks).unwrap_or_default();
        let train_families: Vec<String> = listed["train"]
            .as_array()
            .map(|train| {
                train
                    .iter()
                    .map(|t| t["family"].as_str().unwrap_or_default().to_string())
                    .collect()
            })
            .unwrap_or_default();
        Ok(Self {
            manifest,
            pairs,
            hash,
            train_families,
        })
    }
}

/// What the domain says of each skill of a data set (`Domain::skill_features`), for a
/// precondition model that sees the skill as well as the tasks.
#[derive(Clone, Debug, PartialEq)]
pub struct SkillDescriptions {
    /// The skill feature names.
    pub names: Vec<String>,
    /// Their documented `(min, max)` ranges.
    pub ranges: Vec<(f64, f64)>,
    /// The description of skill `train_idx`, by `train_idx` (`None` where `skills.json` lists
    /// no such skill).
    pub by_skill: Vec<Option<Vec<f64>>>,
}

/// The descriptions of the skills in `skills.json` of the data set `dir`, read as `domain`'s
/// skills; `None` when the domain describes no skill. A skill the domain cannot read, or a
/// description of the wrong length or with a NaN, is an error naming the file and the skill.
pub fn skill_descriptions<D: adl_domain::Domain>(
    domain: &D,
    dir: &Path,
) -> Result<Option<SkillDescriptions>> {
    let names = domain.skill_feature_names();
    if names.is_empty() {
        return Ok(None);
    }
    #[derive(Deserialize)]
    struct Entry<S> {
        train_idx: usize,
        skill: S,
    }
    let path = dir.join(SKILLS_FILE);
    let entries: Vec<Entry<D::Skill>> = fsutil::read_json(&path)?;
    let mut by_skill: Vec<Option<Vec<f64>>> = Vec::new();
    for e in entries {
        let d = domain.skill_features(&e.skill);
        ensure!(
            d.len() == names.len() && d.iter().all(|v| v.is_finite()),
            "{}: skill {} is described by {} values {d:?}, expected {} finite ones",
            path.display(),
            e.train_idx,
            d.len(),
            names.len()
        );
        if by_skill.len() <= e.train_idx {
            by_skill.resize(e.train_idx + 1, None);
        }
        by_skill[e.train_idx] = Some(d);
    }
    Ok(Some(SkillDescriptions {
        names,
        ranges: domain.skill_feature_ranges(),
        by_skill,
    }))
}

/// The bytes that define a data set directory: `pairs.csv`, `tasks.json`, `skills.json` and the
/// manifest without its `run` section (timings and thread count, which vary between runs of the
/// same parameters). Two directories hold the same data set exactly when these are equal; used
/// to check determinism across threads, sharding and resumption.
pub fn identity(dir: &Path) -> Result<Vec<Vec<u8>>> {
    let manifest_path = dir.join(MANIFEST_FILE);
    let mut manifest: serde_json::Value = fsutil::read_json(&manifest_path)?;
    match manifest.as_object_mut() {
        Some(fields) => fields.remove("run"),
        None => bail!("{}: not a JSON object", manifest_path.display()),
    };
    let mut files = Vec::with_capacity(4);
    for name in [PAIRS_FILE, TASKS_FILE, SKILLS_FILE] {
        let path = dir.join(name);
        files
            .push(std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?);
    }
    files.push(serde_json::to_vec(&manifest)?);
    Ok(files)
}

/// Hex SHA-256 of the concatenation of `parts`.
pub fn sha256_hex(parts: &[&[u8]]) -> String {
    use sha2::{Digest, Sha256};
    let mut hasher = Sha256::new();
    for p in parts {
        hasher.update(p);
    }
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The CSV header for a domain with these feature names.
pub fn pairs_header(feature_names: &[String]) -> Vec<String> {
    let mut header = vec![
        "train_idx".to_string(),
        "train_task".to_string(),
        "test_task".to_string(),
    ];
    header.extend(feature_names.iter().map(|f| format!("train_{f}")));
    header.extend(feature_names.iter().map(|f| format!("test_{f}")));
    header.extend(["trials", "successes", "success_rate"].map(String::from));
    header
}

/// Render pairs as CSV with a header row. Floats use Rust's shortest round-trip formatting, so
/// the same pairs always give the same bytes.
pub fn pairs_to_csv(feature_names: &[String], pairs: &[PairRecord]) -> Result<Vec<u8>> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(pairs_header(feature_names))?;
    for p in pairs {
        ensure!(
            p.train_features.len() == feature_names.len()
                && p.test_features.len() == feature_names.len(),
            "pair ({}, {}) has {} and {} features, expected {}",
            p.train_task,
            p.test_task,
            p.train_features.len(),
            p.test_features.len(),
            feature_names.len()
        );
        let mut row = vec![
            p.train_idx.to_string(),
            p.train_task.clone(),
            p.test_task.clone(),
        ];
        row.extend(p.train_features.iter().map(|v| v.to_string()));
        row.extend(p.test_features.iter().map(|v| v.to_string()));
        row.extend([
            p.trials.to_string(),
            p.successes.to_string(),
            p.success_rate().to_string(),
        ]);
        writer.write_record(row)?;
    }
    writer.into_inner().context("cannot render CSV")
}

/// Parse a pair table written by [`pairs_to_csv`], checking the header against the features.
pub fn parse_pairs_csv(bytes: &[u8], feature_names: &[String]) -> Result<Vec<PairRecord>> {
    let mut reader = csv::Reader::from_reader(bytes);
    let header: Vec<String> = reader.headers()?.iter().map(String::from).collect();
    let expected = pairs_header(feature_names);
    ensure!(
        header == expected,
        "header {:?} does not match the manifest's features (expected {:?})",
        header,
        expected
    );
    let k = feature_names.len();
    let mut pairs = Vec::new();
    for (row_idx, record) in reader.records().enumerate() {
        let record = record?;
        let line = row_idx + 2;
        let num = |col: usize| -> Result<f64> {
            let text = &record[col];
            let v: f64 = text.parse().with_context(|| {
                format!(
                    "line {line}, column {}: {text:?} is not a number",
                    expected[col]
                )
            })?;
            ensure!(
                v.is_finite(),
                "line {line}, column {}: {text:?} is not finite",
                expected[col]
            );
            Ok(v)
        };
        let int = |col: usize| -> Result<u64> {
            let text = &record[col];
            text.parse().with_context(|| {
                format!(
                    "line {line}, column {}: {text:?} is not a count",
                    expected[col]
                )
            })
        };
        let pair = PairRecord {
            train_idx: int(0)? as usize,
            train_task: record[1].to_string(),
            test_task: record[2].to_string(),
            train_features: (0..k).map(|i| num(3 + i)).collect::<Result<_>>()?,
            test_features: (0..k).map(|i| num(3 + k + i)).collect::<Result<_>>()?,
            trials: int(3 + 2 * k)? as u32,
            successes: int(4 + 2 * k)? as u32,
        };
        ensure!(pair.trials > 0, "line {line}: trials is 0");
        ensure!(
            pair.successes <= pair.trials,
            "line {line}: successes {} exceed trials {}",
            pair.successes,
            pair.trials
        );
        pairs.push(pair);
    }
    Ok(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        vec!["a_m".into(), "b_m".into()]
    }

    #[test]
    fn csv_round_trips() {
        let pairs = vec![
            PairRecord {
                train_idx: 0,
                train_task: "t0".into(),
                test_task: "t1".into(),
                train_features: vec![0.1, 0.25],
                test_features: vec![1.0 / 3.0, 0.0],
                trials: 5,
                successes: 2,
            },
            PairRecord {
                train_idx: 1,
                train_task: "t2".into(),
                test_task: "t1".into(),
                train_features: vec![0.0, 0.05],
                test_features: vec![0.2, 0.1],
                trials: 5,
                successes: 5,
            },
        ];
        let bytes = pairs_to_csv(&names(), &pairs).unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.starts_with("train_idx,train_task,test_task,train_a_m,train_b_m,test_a_m,test_b_m,trials,successes,success_rate\n"));
        assert_eq!(parse_pairs_csv(&bytes, &names()).unwrap(), pairs);
    }

    #[test]
    fn csv_with_other_features_or_bad_counts_is_an_error() {
        let bytes = pairs_to_csv(&names(), &[]).unwrap();
        assert!(parse_pairs_csv(&bytes, &["x".to_string()]).is_err());
        let bad = b"train_idx,train_task,test_task,train_a_m,train_b_m,test_a_m,test_b_m,trials,successes,success_rate\n0,a,b,0,0,0,0,3,4,1.3\n";
        let err = parse_pairs_csv(bad, &names()).unwrap_err().to_string();
        assert!(err.contains("exceed"), "{err}");
    }
}

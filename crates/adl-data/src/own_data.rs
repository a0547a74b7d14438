//! A lab's own transfer data: a CSV of (train task, test task, outcome) records described by a
//! schema, turned into the same [`TrainingSet`] that gen-data's data sets give, and trained into
//! a model directory that records the schema (`schema.json`).
//!
//! # The CSV
//! One row per (train task, test task) pair with a header row: for every feature `f` of the
//! schema a column with its value on the training task (the task the skill was learned on,
//! default name `train_<f>`) and one with its value on the test task (default `test_<f>`); the
//! outcome, either a success count and a trial count (`successes`, `trials`) or one column
//! `success` holding a 0/1 outcome or a success rate in [0, 1] (several rows may then repeat a
//! pair); and the group column (default `train_task`) naming the skill, so that the validation
//! split holds out whole skills. Other columns are ignored.
//!
//! # The schema (JSON or TOML)
//! ```toml
//! domain = "franka-peg"           # recorded in the model (default "own-data")
//! group = "train_task"            # column naming the skill (default train_task)
//! [outcome]                       # successes + trials, or success
//! successes = "successes"
//! trials = "trials"
//! [[features]]
//! name = "clearance_mm"
//! range = [0.1, 2.0]              # optional: default the data's min and max
//! # train_column = "train_clearance_mm", test_column = "test_clearance_mm" (the defaults)
//! ```
//! Without a schema file, `--features a,b,c` names the features with the default columns and
//! ranges, the outcome `successes` + `trials` when both columns exist, else `success`.
//!
//! Errors are one line naming the file, the line (the header is line 1) and the column.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use adl_precond::{Sample, TrainingSet};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::dataset::sha256_hex;
use crate::fsutil;
use crate::model::{
    MetricsFile, SplitBy, TrainEvent, TrainOverrides, held_out, train_set, write_model_dir_with,
};

/// The schema file written into a model directory trained on own data.
pub const SCHEMA_FILE: &str = "schema.json";
/// Default group column.
pub const DEFAULT_GROUP: &str = "train_task";
/// Default domain name recorded in the model.
pub const DEFAULT_DOMAIN: &str = "own-data";

/// One feature of the schema.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Feature name (the model's input name).
    pub name: String,
    /// Column of the training task's value (default `train_<name>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_column: Option<String>,
    /// Column of the test task's value (default `test_<name>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_column: Option<String>,
    /// `[min, max]` of the feature, used to normalise the model's inputs (default: the data's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<(f64, f64)>,
}

impl FeatureSpec {
    fn train_col(&self) -> String {
        self.train_column
            .clone()
            .unwrap_or_else(|| format!("train_{}", self.name))
    }
    fn test_col(&self) -> String {
        self.test_column
            .clone()
            .unwrap_or_else(|| format!("test_{}", self.name))
    }
}

/// The outcome columns: `successes` and `trials`, or `success`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutcomeSpec {
    /// Column of the number of successful executions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub successes: Option<String>,
    /// Column of the number of executions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trials: Option<String>,
    /// Column of a 0/1 outcome or a success rate in [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub success: Option<String>,
}

/// A schema: the features, the outcome and the group column of a CSV of pairs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schema {
    /// Name recorded in the model as its domain (default `own-data`).
    #[serde(default = "default_domain")]
    pub domain: String,
    /// Column naming the skill of each pair; the validation split holds out whole groups
    /// (default `train_task`; when the CSV has no such column, pairs are grouped by the
    /// training task's feature vector).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
    /// The outcome columns.
    #[serde(default)]
    pub outcome: OutcomeSpec,
    /// The features, in the model's input order.
    pub features: Vec<FeatureSpec>,
}

fn default_domain() -> String {
    DEFAULT_DOMAIN.to_string()
}

impl Schema {
    /// A schema naming only the features (default columns, ranges and outcome).
    pub fn from_feature_names(names: &[String]) -> Schema {
        Schema {
            domain: default_domain(),
            group: None,
            outcome: OutcomeSpec::default(),
            features: names
                .iter()
                .map(|n| FeatureSpec {
                    name: n.clone(),
                    train_column: None,
                    test_column: None,
                    range: None,
                })
                .collect(),
        }
    }

    /// Parse a schema file: TOML when the name ends in `.toml`, JSON otherwise.
    pub fn load(path: &Path) -> Result<Schema> {
        Self::load_inner(path).map_err(fsutil::one_line_error)
    }

    fn load_inner(path: &Path) -> Result<Schema> {
        let text = fsutil::read_to_string(path)?;
        let name = path.display();
        let schema: Schema = if path.extension().is_some_and(|e| e == "toml") {
            toml::from_str(&text)
                .map_err(|e| anyhow::anyhow!("{}", adl_text::collapse(&e.to_string())))
                .with_context(|| format!("malformed schema {name}"))?
        } else {
            serde_json::from_str(&text).with_context(|| format!("malformed schema {name}"))?
        };
        schema.check().with_context(|| format!("schema {name}"))?;
        Ok(schema)
    }

    /// The feature names, in order.
    pub fn feature_names(&self) -> Vec<String> {
        self.features.iter().map(|f| f.name.clone()).collect()
    }

    fn check(&self) -> Result<()> {
        ensure!(!self.features.is_empty(), "features: none given");
        let mut seen = BTreeMap::new();
        for (i, f) in self.features.iter().enumerate() {
            ensure!(!f.name.trim().is_empty(), "features[{i}].name: is empty");
            if let Some(first) = seen.insert(f.name.as_str(), i) {
                bail!(
                    "features[{i}].name: duplicate feature \"{}\" (also features[{first}])",
                    f.name
                );
            }
            if let Some((lo, hi)) = f.range {
                ensure!(
                    lo.is_finite() && hi.is_finite() && lo < hi,
                    "features[{i}].range: [{lo}, {hi}] is not a finite range with min < max"
                );
            }
        }
        let o = &self.outcome;
        match (&o.successes, &o.trials, &o.success) {
            (Some(_), Some(_), None) | (None, None, Some(_)) | (None, None, None) => Ok(()),
            _ => bail!("outcome: give successes and trials, or success (a 0/1 outcome or rate)"),
        }
    }
}

/// The schema file beside a CSV, if any: `<stem>.schema.toml`, `<stem>.schema.json`,
/// `schema.toml` or `schema.json` in the CSV's directory.
pub fn schema_beside(csv: &Path) -> Option<PathBuf> {
    let dir = csv.parent().unwrap_or(Path::new("."));
    let stem = csv.file_stem()?.to_string_lossy().into_owned();
    [
        format!("{stem}.schema.toml"),
        format!("{stem}.schema.json"),
        "schema.toml".to_string(),
        "schema.json".to_string(),
    ]
    .into_iter()
    .map(|n| dir.join(n))
    .find(|p| p.is_file())
}

/// A CSV of pairs read against a schema: the training set and the resolved schema (every
/// column, range, outcome and group made explicit), which the model directory records.
#[derive(Clone, Debug)]
pub struct OwnData {
    /// The training set (group = index of the group value in order of first appearance).
    pub set: TrainingSet,
    /// The schema with the defaults filled in.
    pub schema: Schema,
    /// Group values in order of group index.
    pub groups: Vec<String>,
    /// Executions behind each sample of `set` (its trials; 1 for a row of one `success`).
    pub trials: Vec<f64>,
}

/// Parse a number cell, naming its place on error.
fn number(cell: &str, at: impl Fn() -> String) -> Result<f64> {
    let v: f64 = cell
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("{}: {cell:?} is not a number", at()))?;
    ensure!(v.is_finite(), "{}: {cell:?} is not a finite number", at());
    Ok(v)
}

/// Read `csv_bytes` (named `name` in errors) against `schema`.
/// Every error is one line (a header or cell quoted with a newline in it is escaped).
pub fn read_pairs(name: &str, csv_bytes: &[u8], schema: &Schema) -> Result<OwnData> {
    read_pairs_inner(name, csv_bytes, schema).map_err(fsutil::one_line_error)
}

/// A reader of the CSV `bytes` (named `name` in errors), cells trimmed, and its header row.
pub(crate) fn csv_with_header<'a>(
    name: &str,
    bytes: &'a [u8],
) -> Result<(csv::Reader<&'a [u8]>, Vec<String>)> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let headers: Vec<String> = reader
        .headers()
        .with_context(|| format!("{name}: cannot read the header row"))?
        .iter()
        .map(str::to_string)
        .collect();
    Ok((reader, headers))
}

fn read_pairs_inner(name: &str, csv_bytes: &[u8], schema: &Schema) -> Result<OwnData> {
    schema.check().context("schema")?;
    let (mut reader, headers) = csv_with_header(name, csv_bytes)?;
    let col = |c: &str, why: &str| -> Result<usize> {
        headers.iter().position(|h| h == c).with_context(|| {
            format!(
                "{name}: no column \"{c}\" ({why}); the header has {}",
                header_list(&headers)
            )
        })
    };
    let mut resolved = schema.clone();
    let mut feature_cols = Vec::new();
    for f in &mut resolved.features {
        let (tc, sc) = (f.train_col(), f.test_col());
        let why_t = format!("feature {} of the training task", f.name);
        let why_s = format!("feature {} of the test task", f.name);
        feature_cols.push((col(&tc, &why_t)?, col(&sc, &why_s)?));
        f.train_column = Some(tc);
        f.test_column = Some(sc);
    }
    let has = |c: &str| headers.iter().any(|h| h == c);
    let o = &mut resolved.outcome;
    if o.successes.is_none() && o.success.is_none() {
        if has("successes") && has("trials") {
            o.successes = Some("successes".into());
            o.trials = Some("trials".into());
        } else if has("success") {
            o.success = Some("success".into());
        } else {
            bail!(
                "{name}: no outcome columns (successes and trials, or success); the header has {}",
                header_list(&headers)
            );
        }
    }
    enum Outcome {
        Counts(usize, usize),
        Rate(usize),
    }
    let outcome = match (&o.successes, &o.trials, &o.success) {
        (Some(s), Some(t), _) => Outcome::Counts(col(s, "outcome")?, col(t, "outcome")?),
        (_, _, Some(s)) => Outcome::Rate(col(s, "outcome")?),
        _ => unreachable!("checked by Schema::check"),
    };
    if resolved.group.is_none() && has(DEFAULT_GROUP) {
        resolved.group = Some(DEFAULT_GROUP.into());
    }
    let group_col = match &resolved.group {
        Some(g) => Some(col(g, "the group column of the validation split")?),
        None => None,
    };

    let k = resolved.features.len();
    let mut samples = Vec::new();
    let mut trial_counts = Vec::new();
    let mut groups: Vec<String> = Vec::new();
    let mut group_index: BTreeMap<String, usize> = BTreeMap::new();
    for record in reader.records() {
        let record = record.map_err(|e| anyhow::anyhow!("{name}: {}", csv_error(&e)))?;
        let line = record.position().map_or(0, |p| p.line());
        let cell = |c: usize| record.get(c).unwrap_or("");
        let at = |c: usize| format!("{name}: line {line}, column {}", headers[c]);
        let mut a = Vec::with_capacity(k);
        let mut b = Vec::with_capacity(k);
        for &(tc, sc) in &feature_cols {
            a.push(number(cell(tc), || at(tc))?);
            b.push(number(cell(sc), || at(sc))?);
        }
        let (target, trials) = match outcome {
            Outcome::Counts(s, t) => {
                let successes = number(cell(s), || at(s))?;
                let trials = number(cell(t), || at(t))?;
                let count = |v: f64, c: usize| -> Result<()> {
                    ensure!(
                        v >= 0.0 && v.fract() == 0.0,
                        "{}: {v} is not a count (a whole number >= 0)",
                        at(c)
                    );
                    Ok(())
                };
                count(successes, s)?;
                count(trials, t)?;
                ensure!(trials > 0.0, "{}: 0 trials", at(t));
                ensure!(
                    successes <= trials,
                    "{}: {successes} successes in {trials} trials (rate {} is outside [0, 1])",
                    at(s),
                    successes / trials
                );
                (successes / trials, trials)
            }
            Outcome::Rate(c) => {
                let v = number(cell(c), || at(c))?;
                ensure!(
                    (0.0..=1.0).contains(&v),
                    "{}: {v} is outside [0, 1] (a 0/1 outcome or a success rate)",
                    at(c)
                );
                (v, 1.0)
            }
        };
        for (j, f) in resolved.features.iter().enumerate() {
            if let Some((lo, hi)) = f.range {
                for (v, c) in [(a[j], feature_cols[j].0), (b[j], feature_cols[j].1)] {
                    ensure!(
                        (lo..=hi).contains(&v),
                        "{}: {v} is outside the schema's range [{lo}, {hi}] of {}",
                        at(c),
                        f.name
                    );
                }
            }
        }
        let key = match group_col {
            Some(g) => cell(g).to_string(),
            None => format!("{a:?}"),
        };
        let next = groups.len();
        let group = *group_index.entry(key.clone()).or_insert_with(|| {
            groups.push(key);
            next
        });
        samples.push(Sample {
            a,
            b,
            skill: Vec::new(),
            target,
            group,
        });
        trial_counts.push(trials);
    }
    ensure!(!samples.is_empty(), "{name}: no rows after the header");
    ensure!(
        groups.len() >= 2,
        "{name}: the validation split holds out whole skills ({}) and needs at least 2, found {}",
        resolved
            .group
            .as_deref()
            .map_or("by training-task features".to_string(), |g| format!(
                "column {g}"
            )),
        groups.len()
    );
    for (j, f) in resolved.features.iter_mut().enumerate() {
        if f.range.is_none() {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for s in &samples {
                for v in [s.a[j], s.b[j]] {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            if hi <= lo {
                // A constant feature: any non-degenerate range around it.
                (lo, hi) = (lo - 0.5, hi + 0.5);
            }
            f.range = Some((lo, hi));
        }
    }
    let schema_json = serde_json::to_vec(&resolved)?;
    let set = TrainingSet {
        domain: resolved.domain.clone(),
        dataset_hash: sha256_hex(&[csv_bytes, &schema_json]),
        feature_names: resolved.feature_names(),
        feature_ranges: resolved.features.iter().filter_map(|f| f.range).collect(),
        skill_feature_names: Vec::new(),
        skill_feature_ranges: Vec::new(),
        samples,
    };
    Ok(OwnData {
        set,
        schema: resolved,
        groups,
        trials: trial_counts,
    })
}

/// The schema to read `csv` with: the named `features` (default columns), else the schema
/// file `schema`, else the schema file beside the CSV ([`schema_beside`]); also returns the
/// file found beside the CSV, if that is where the schema came from. Giving both is an error.
pub fn resolve_schema(
    csv: &Path,
    features: Option<&[String]>,
    schema: Option<&Path>,
) -> Result<(Schema, Option<PathBuf>)> {
    match (features, schema) {
        (Some(_), Some(_)) => bail!("give the features or a schema file, not both"),
        (Some(names), None) => Ok((Schema::from_feature_names(names), None)),
        (None, Some(path)) => Ok((Schema::load(path)?, None)),
        (None, None) => match schema_beside(csv) {
            Some(path) => Ok((Schema::load(&path)?, Some(path))),
            None => bail!(
                "{}: no schema (name the features or a schema file, or put schema.toml beside the CSV)",
                csv.display()
            ),
        },
    }
}

/// Train the model on the CSV `csv` read against `schema` (default config with `overrides`;
/// the split is by the schema's group column), evaluate against the baselines and write the
/// model directory `out_dir` with `schema.json` beside the usual files; training reports to
/// `on_event`.
pub fn train_own(
    csv: &Path,
    schema: &Schema,
    out_dir: &Path,
    overrides: &TrainOverrides,
    on_event: &mut dyn FnMut(TrainEvent),
) -> Result<(MetricsFile, OwnData)> {
    let bytes = std::fs::read(csv).with_context(|| format!("cannot read {}", csv.display()))?;
    let data = read_pairs(&csv.display().to_string(), &bytes, schema)?;
    let set = &data.set;
    let config = overrides.config(set.feature_names.len());
    let (trained, comparison) = train_set(&config, set, data.groups.len(), on_event)?;
    let metrics = MetricsFile::new(
        &trained,
        comparison,
        set,
        &csv.display().to_string(),
        SplitBy::Skill,
        held_out(&trained, &data.groups),
    );
    let mut schema_json = serde_json::to_string_pretty(&data.schema)?;
    schema_json.push('\n');
    write_model_dir_with(
        out_dir,
        &trained.predictor,
        &metrics,
        &[(SCHEMA_FILE, schema_json.into_bytes())],
    )?;
    Ok((metrics, data))
}

/// The schema recorded in a model directory trained on own data (`schema.json`), if any.
pub fn recorded_schema(model_dir: &Path) -> Result<Option<serde_json::Value>> {
    let path = model_dir.join(SCHEMA_FILE);
    if path.is_file() {
        Ok(Some(fsutil::read_json(&path)?))
    } else {
        Ok(None)
    }
}

/// One observed outcome as a row of an outcomes CSV ([`outcomes_csv`]): what a robot's session
/// records and `train --base` patches a model with.
#[derive(Clone, Debug, PartialEq)]
pub struct OutcomeRow {
    /// Features of the task the skill was learned on.
    pub train: Vec<f64>,
    /// Features of the task it was executed on.
    pub test: Vec<f64>,
    /// The skill's description, where it is known.
    pub skill: Option<Vec<f64>>,
    /// Whether the execution succeeded.
    pub success: bool,
    /// The skill's name (the group column: the task it was learned on).
    pub train_task: String,
    /// The id of the task it was executed on.
    pub test_task: String,
}

/// The header of an outcomes CSV for a model's feature and skill-feature names.
pub fn outcomes_header(features: &[String], skill_features: &[String]) -> Vec<String> {
    let mut h: Vec<String> = features.iter().map(|f| format!("train_{f}")).collect();
    h.extend(features.iter().map(|f| format!("test_{f}")));
    h.extend(skill_features.iter().map(|f| format!("skill_{f}")));
    h.extend(["success", DEFAULT_GROUP, "test_task"].map(String::from));
    h
}

/// `rows` as the lines of an outcomes CSV (the header first when `header`): the own-data
/// format with one `success` (0 or 1) per execution, the group column `train_task`, and
/// `skill_<name>` columns (empty where the skill is not described).
pub fn outcomes_csv(
    features: &[String],
    skill_features: &[String],
    rows: &[OutcomeRow],
    header: bool,
) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    if header {
        w.write_record(outcomes_header(features, skill_features))?;
    }
    for (i, r) in rows.iter().enumerate() {
        ensure!(
            r.train.len() == features.len() && r.test.len() == features.len(),
            "outcome {i}: {} and {} features, the model has {}",
            r.train.len(),
            r.test.len(),
            features.len()
        );
        let mut rec: Vec<String> = r.train.iter().chain(&r.test).map(f64::to_string).collect();
        match &r.skill {
            Some(d) => {
                ensure!(
                    d.len() == skill_features.len(),
                    "outcome {i}: a description of {} values, the model has {} skill features",
                    d.len(),
                    skill_features.len()
                );
                rec.extend(d.iter().map(f64::to_string));
            }
            None => rec.extend(skill_features.iter().map(|_| String::new())),
        }
        rec.push(if r.success { "1" } else { "0" }.into());
        rec.push(r.train_task.clone());
        rec.push(r.test_task.clone());
        w.write_record(rec)?;
    }
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("cannot write CSV: {e}"))
}

/// Append `rows` to the outcomes CSV `path` (created with its header when missing; an existing
/// file must have the same header). With `keep = Some(k)`, rows of the file past its first `k`
/// are dropped first: a writer that knows how many rows it has recorded (a session, from its
/// saved state) does not record an outcome twice when it was killed after appending and
/// before saving, and the outcome comes again. The file is rewritten atomically, so an
/// interrupted append leaves it as it was.
pub fn append_outcomes(
    path: &Path,
    features: &[String],
    skill_features: &[String],
    keep: Option<usize>,
    rows: &[OutcomeRow],
) -> Result<()> {
    let mut bytes = if path.exists() {
        let old = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        let want = outcomes_header(features, skill_features);
        let (mut reader, got) = csv_with_header(&path.display().to_string(), &old)?;
        ensure!(
            got == want,
            "{} holds outcomes of other columns ({}), not this model's; record into another file",
            path.display(),
            header_list(&got)
        );
        // Where the rows past the first `keep` start, if there are any.
        let mut cut = None;
        if let Some(k) = keep {
            let mut record = csv::ByteRecord::new();
            let mut kept = 0;
            while kept < k
                && reader
                    .read_byte_record(&mut record)
                    .with_context(|| format!("cannot read {}", path.display()))?
            {
                kept += 1;
            }
            // The reader stands at the start of the first row past the kept ones.
            let end = usize::try_from(reader.position().byte()).unwrap_or(old.len());
            if kept == k && end < old.len() {
                cut = Some(end);
            }
        }
        drop(reader);
        let mut old = old;
        if let Some(end) = cut {
            old.truncate(end);
        }
        if !old.is_empty() && !old.ends_with(b"\n") {
            old.push(b'\n');
        }
        old
    } else {
        Vec::new()
    };
    let header = bytes.is_empty();
    bytes.extend(outcomes_csv(features, skill_features, rows, header)?);
    fsutil::write_atomic(path, &bytes)
}

/// A CSV reader's error as one line that starts with the line it is on (`line L: ...`, as the
/// errors of a cell read), not the csv crate's `record R (line: L, byte: B)`.
fn csv_error(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            pos: Some(pos),
            expected_len,
            len,
        } => format!(
            "line {}: {len} fields, the header has {expected_len}",
            pos.line()
        ),
        csv::ErrorKind::Utf8 {
            pos: Some(pos),
            err,
        } => {
            format!("line {}: not UTF-8 ({err})", pos.line())
        }
        _ => match e.position() {
            Some(pos) => format!(
                "line {}: {}",
                pos.line(),
                adl_text::collapse(&e.to_string())
            ),
            None => adl_text::collapse(&e.to_string()),
        },
    }
}

/// The header row as an error quotes it: comma-joined, cut after 200 characters.
fn header_list(headers: &[String]) -> String {
    let all = headers.join(",");
    match all.char_indices().nth(200) {
        Some((at, _)) => format!("{} ...", &all[..at]),
        None => all,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schema() -> Schema {
        Schema::from_feature_names(&["a".to_string(), "b".to_string()])
    }

    const CSV: &str = "train_task,test_task,train_a,train_b,test_a,test_b,trials,successes\n\
                       s1,t1,0.1,0.2,0.1,0.2,10,9\n\
                       s1,t2,0.1,0.2,0.9,0.8,10,1\n\
                       s2,t1,0.9,0.8,0.1,0.2,10,2\n\
                       s2,t2,0.9,0.8,0.9,0.8,10,10\n";

    fn err(csv: &str, schema: &Schema) -> String {
        let e = format!(
            "{:#}",
            read_pairs("p.csv", csv.as_bytes(), schema).unwrap_err()
        );
        assert!(!e.contains('\n'), "{e}");
        e
    }

    #[test]
    fn a_csv_with_default_columns_reads_into_a_training_set_grouped_by_skill() {
        let d = read_pairs("p.csv", CSV.as_bytes(), &schema()).unwrap();
        assert_eq!(d.set.samples.len(), 4);
        assert_eq!(d.groups, ["s1", "s2"]);
        assert_eq!(d.set.samples[2].group, 1);
        assert_eq!(d.set.samples[0].target, 0.9);
        assert_eq!(d.set.samples[1].b, vec![0.9, 0.8]);
        assert_eq!(d.set.feature_ranges, vec![(0.1, 0.9), (0.2, 0.8)]);
        assert_eq!(d.schema.group.as_deref(), Some("train_task"));
        assert_eq!(d.schema.outcome.trials.as_deref(), Some("trials"));
        assert_eq!(d.schema.features[1].test_column.as_deref(), Some("test_b"));
        // Same bytes, same hash; the resolved schema reads the CSV identically.
        let again = read_pairs("p.csv", CSV.as_bytes(), &d.schema).unwrap();
        assert_eq!(again.set.samples, d.set.samples);
    }

    #[test]
    fn a_binary_outcome_column_is_a_rate() {
        let csv = "train_task,train_a,train_b,test_a,test_b,success\ns1,0,0,0,0,1\ns2,1,1,0,0,0\n";
        let d = read_pairs("p.csv", csv.as_bytes(), &schema()).unwrap();
        assert_eq!(
            d.set.samples.iter().map(|s| s.target).collect::<Vec<_>>(),
            [1.0, 0.0]
        );
    }

    #[test]
    fn bad_csvs_are_one_line_errors_naming_the_line_and_column() {
        let s = schema();
        let e = err(&CSV.replace("test_b,", "test_c,"), &s);
        assert!(e.contains("no column \"test_b\""), "{e}");
        let e = err(&CSV.replace("s1,t2,0.1,0.2,0.9", "s1,t2,0.1"), &s);
        assert!(
            e.contains("p.csv: line 3: 6 fields, the header has 8"),
            "{e}"
        );
        let e = err(&CSV.replace("s1,t2,0.1,0.2,0.9", "s1,t2,0.1,x,0.9"), &s);
        assert!(
            e.contains("line 3, column train_b: \"x\" is not a number"),
            "{e}"
        );
        let e = err(&CSV.replace("10,10", "10,11"), &s);
        assert!(
            e.contains("line 5, column successes") && e.contains("outside [0, 1]"),
            "{e}"
        );
        let rate = "train_task,train_a,train_b,test_a,test_b,success\ns1,0,0,0,0,1.5\n";
        let e = err(rate, &s);
        assert!(
            e.contains("line 2, column success: 1.5 is outside [0, 1]"),
            "{e}"
        );
        let mut ranged = s.clone();
        ranged.features[0].range = Some((0.0, 0.5));
        let e = err(CSV, &ranged);
        assert!(
            e.contains("line 3, column test_a: 0.9 is outside the schema's range"),
            "{e}"
        );
        let one = "train_task,train_a,train_b,test_a,test_b,success\ns1,0,0,0,0,1\n";
        assert!(err(one, &s).contains("at least 2"));
        let e = err("train_a,train_b,test_a,test_b\n0,0,0,0\n", &s);
        assert!(e.contains("no outcome columns"), "{e}");
        // A quoted header with a newline in it, quoted back by the error, stays one line
        // (fuzzing found it: crates/adl-fuzz/regressions/own-data/).
        let e = err(&CSV.replace("test_b,", "\"test\nb\","), &s);
        assert!(
            e.contains("no column \"test_b\"") && e.contains("test\\nb"),
            "{e}"
        );
        assert!(!e.contains('\n'), "{e}");
        let mut bad = s.clone();
        bad.outcome.success = Some("success".into());
        bad.outcome.trials = Some("trials".into());
        assert!(err(CSV, &bad).contains("outcome: give successes and trials, or success"));
    }

    #[test]
    fn schema_files_in_toml_and_json_parse_and_unknown_fields_fail() {
        let dir = tempfile::tempdir().unwrap();
        let toml_path = dir.path().join("schema.toml");
        std::fs::write(
            &toml_path,
            "domain = \"x\"\ngroup = \"skill\"\n[outcome]\nsuccess = \"ok\"\n\
             [[features]]\nname = \"a\"\nrange = [0, 1]\n",
        )
        .unwrap();
        let s = Schema::load(&toml_path).unwrap();
        assert_eq!(s.features[0].range, Some((0.0, 1.0)));
        assert_eq!(s.group.as_deref(), Some("skill"));
        let json_path = dir.path().join("s.json");
        std::fs::write(
            &json_path,
            r#"{"features": [{"name": "a", "rnage": [0, 1]}]}"#,
        )
        .unwrap();
        let e = format!("{:#}", Schema::load(&json_path).unwrap_err());
        assert!(e.contains("rnage") && !e.contains('\n'), "{e}");
        let csv = dir.path().join("pairs.csv");
        std::fs::write(&csv, CSV).unwrap();
        assert_eq!(schema_beside(&csv), Some(toml_path));
    }

    #[test]
    fn appended_outcomes_keep_the_rows_their_writer_recorded_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("outcomes.csv");
        let names = vec!["a".to_string()];
        let row = |k: usize| OutcomeRow {
            train: vec![k as f64],
            test: vec![0.5],
            skill: None,
            success: k.is_multiple_of(2),
            train_task: format!("s{k}"),
            test_task: format!("t{k}"),
        };
        append_outcomes(&path, &names, &[], None, &[row(0), row(1), row(2)]).unwrap();
        // A writer that recorded two rows and comes again with its third outcome: the stray
        // third row (appended, never saved) goes, the new one takes its place.
        append_outcomes(&path, &names, &[], Some(2), &[row(3)]).unwrap();
        // More kept than the file holds: nothing goes.
        append_outcomes(&path, &names, &[], Some(10), &[row(4)]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "train_a,test_a,success,train_task,test_task");
        let tasks: Vec<&str> = lines[1..]
            .iter()
            .map(|l| l.rsplit(',').nth(1).unwrap())
            .collect();
        assert_eq!(tasks, ["s0", "s1", "s3", "s4"]);
        let data = read_pairs(
            "outcomes.csv",
            text.as_bytes(),
            &Schema::from_feature_names(&names),
        )
        .unwrap();
        assert_eq!(data.set.samples.len(), 4);
        assert_eq!(data.trials, [1.0; 4]);
        let other = append_outcomes(&path, &["b".to_string()], &[], None, &[]).unwrap_err();
        assert!(
            format!("{other:#}").contains("holds outcomes of other columns"),
            "{other:#}"
        );
    }
}

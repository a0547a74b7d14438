//! A model patched with a lab's own outcomes (`train --base MODEL_DIR --pairs outcomes.csv`):
//! the base model's networks kept as they are, a [`Patch`] (a logit shift, and a slope for [`PatchForm::Affine`]) fitted on
//! the outcomes and applied to every prediction last.
//!
//! # The CSV
//! The own-data format (crates/adl-data's README, "Own data"), with the base model's feature
//! names: `train_<f>` and `test_<f>` for each of its features (or the columns of a schema
//! given), the outcome (`success`, or `successes` and `trials`), and the group column (default
//! `train_task`, naming the skill). A model trained on own data keeps the schema of its training
//! CSV, but the outcomes are read with the default columns, the ones `session --record` writes,
//! whatever columns that CSV had. For a model that takes a skill's
//! description, columns `skill_<name>` for each of its skill features give it where known: a
//! row with all of them filled is predicted with its skill described, a row with them empty
//! (or a CSV without them) as a skill not known yet. `session --record` writes this format.
//!
//! # The output
//! A model directory: the base's files (weights, metrics, calibration, schema) with
//! `config.json` gaining the patch (composed with the base's own patch, if it had one) and
//! [`PATCH_FILE`], the [`PatchReport`]: what the fit found and the log loss of the outcomes
//! before and after, in sample and cross-validated by skill.

use std::path::Path;

use adl_precond::patch::{Observed, log_loss};
use adl_precond::{Described, Patch, PatchForm};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::fsutil;
use crate::model::{CONFIG_FILE, load_model_unchecked};
use crate::own_data::{Schema, read_pairs};

/// The report of a patch inside the model directory it wrote.
pub const PATCH_FILE: &str = "patch.json";
/// Folds of the cross-validation by skill (fewer when there are fewer skills).
pub const CV_FOLDS: usize = 5;

/// What patching found ([`PATCH_FILE`]). Log losses are nats per execution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatchReport {
    /// The base model directory.
    pub base: String,
    /// The CSV of outcomes.
    pub pairs_file: String,
    /// Its rows.
    pub rows: usize,
    /// Executions in them.
    pub outcomes: f64,
    /// Distinct skills (groups).
    pub skills: usize,
    /// Rows whose skill was described (`skill_<name>` columns filled).
    pub described: usize,
    /// What the fit adapted (`shift`: the shift alone; `affine`: shift and slope).
    pub form: PatchForm,
    /// The patch these outcomes alone give.
    pub fitted: Patch,
    /// The patch the model now applies (`fitted` after the base's own, if any).
    pub patch: Patch,
    /// Success rate observed.
    pub observed_rate: f64,
    /// Mean predicted success before the patch (per execution).
    pub predicted_before: f64,
    /// Mean predicted success after it.
    pub predicted_after: f64,
    /// Log loss of the outcomes under the base model.
    pub log_loss_before: f64,
    /// Under the patched model (in sample).
    pub log_loss_after: f64,
    /// Folds of the cross-validation (skills held out whole).
    pub cv_folds: usize,
    /// Cross-validated log loss under the base model (the same as `log_loss_before`, summed
    /// fold by fold).
    pub cv_log_loss_before: f64,
    /// Cross-validated log loss of a patch fitted on the other folds' outcomes.
    pub cv_log_loss_after: f64,
}

impl PatchReport {
    /// The report as a few lines of text.
    pub fn describe(&self) -> String {
        format!(
            "patched on {} outcomes ({} rows, {} skills, {} described), form {}: logit shift {:+.3}, slope {:.3}\n\
             observed success {:.3}; predicted {:.3} before, {:.3} after\n\
             log loss per execution {:.4} -> {:.4} in sample, {:.4} -> {:.4} cross-validated by skill ({} folds)",
            self.outcomes,
            self.rows,
            self.skills,
            self.described,
            self.form.name(),
            self.fitted.shift,
            self.fitted.slope,
            self.observed_rate,
            self.predicted_before,
            self.predicted_after,
            self.log_loss_before,
            self.log_loss_after,
            self.cv_log_loss_before,
            self.cv_log_loss_after,
            self.cv_folds,
        )
    }
}

/// Patch the model in `base_dir` with the outcomes of `csv` (read with `schema`, default: the
/// base's feature names with the default columns), fitting `form`,
/// and write the patched model directory `out_dir` (replaced as a whole; it may be `base_dir`).
pub fn patch_model(
    base_dir: &Path,
    csv: &Path,
    schema: Option<&Schema>,
    form: PatchForm,
    out_dir: &Path,
) -> Result<PatchReport> {
    let base = load_model_unchecked(base_dir)?;
    let info = base.info().clone();
    let mut schema = schema
        .cloned()
        .unwrap_or_else(|| Schema::from_feature_names(&info.feature_names));
    ensure!(
        schema.feature_names() == info.feature_names,
        "the schema names the features {:?}, the model in {} takes {:?}",
        schema.feature_names(),
        base_dir.display(),
        info.feature_names
    );
    // The ranges are the base model's business: the outcomes may lie outside its data's.
    for f in &mut schema.features {
        f.range = None;
    }
    let name = csv.display().to_string();
    let bytes = std::fs::read(csv).with_context(|| format!("cannot read {name}"))?;
    let data = read_pairs(&name, &bytes, &schema)?;
    let descriptions =
        skill_columns(&name, &bytes, &info.skill_feature_names).map_err(fsutil::one_line_error)?;
    let samples = &data.set.samples;
    let pairs: Vec<Described<'_>> = samples
        .iter()
        .zip(&descriptions)
        .map(|(s, d)| (s.a.as_slice(), s.b.as_slice(), d.as_deref()))
        .collect();
    let predicted = base
        .predict_described(&pairs)
        .with_context(|| format!("cannot predict the pairs of {name}"))?;
    let observed: Vec<Observed> = samples
        .iter()
        .zip(&predicted)
        .zip(&data.trials)
        .map(|((s, &p), &n)| Observed {
            p,
            successes: s.target * n,
            trials: n,
        })
        .collect();
    let fitted = Patch::fit(&observed, form);
    let patch = fitted.after(&info.patch.unwrap_or(Patch::IDENTITY));

    // Cross-validation by skill: each fold's outcomes predicted by a patch fitted on the others.
    let skills = data.groups.len();
    let folds = CV_FOLDS.min(skills);
    let fold = |i: usize| samples[i].group % folds;
    let mut cv_after = 0.0;
    for f in 0..folds {
        let (train, test): (Vec<usize>, Vec<usize>) =
            (0..samples.len()).partition(|&i| fold(i) != f);
        let part = |ix: &[usize]| ix.iter().map(|&i| observed[i]).collect::<Vec<_>>();
        let p = Patch::fit(&part(&train), form);
        let held = part(&test);
        cv_after += log_loss(&held, |o| p.apply(o.p)) * held.iter().map(|o| o.trials).sum::<f64>();
    }
    let outcomes: f64 = observed.iter().map(|o| o.trials).sum();
    let mean = |f: &dyn Fn(&Observed) -> f64| -> f64 {
        observed.iter().map(|o| f(o) * o.trials).sum::<f64>() / outcomes
    };
    let log_loss_before = log_loss(&observed, |o| o.p);
    let report = PatchReport {
        base: base_dir.display().to_string(),
        pairs_file: name,
        rows: samples.len(),
        outcomes,
        skills,
        described: descriptions.iter().filter(|d| d.is_some()).count(),
        form,
        fitted,
        patch,
        observed_rate: mean(&|o| o.successes / o.trials),
        predicted_before: mean(&|o| o.p),
        predicted_after: mean(&|o| fitted.apply(o.p)),
        log_loss_before,
        log_loss_after: log_loss(&observed, |o| fitted.apply(o.p)),
        cv_folds: folds,
        cv_log_loss_before: log_loss_before,
        cv_log_loss_after: cv_after / outcomes,
    };

    let patched = base.with_patch(Some(patch))?;
    let (config_json, _) = patched.to_bytes()?;
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    let entries = std::fs::read_dir(base_dir)
        .with_context(|| format!("cannot read directory {}", base_dir.display()))?;
    for entry in entries {
        let entry =
            entry.with_context(|| format!("cannot read directory {}", base_dir.display()))?;
        let file = entry.file_name().to_string_lossy().into_owned();
        if !entry.path().is_file()
            || file == CONFIG_FILE
            || file == PATCH_FILE
            || file.starts_with('.')
        {
            continue;
        }
        let bytes = std::fs::read(entry.path())
            .with_context(|| format!("cannot read {}", entry.path().display()))?;
        files.push((file, bytes));
    }
    files.sort();
    files.push((CONFIG_FILE.to_string(), config_json.into_bytes()));
    let mut report_json = serde_json::to_string_pretty(&report)?;
    report_json.push('\n');
    files.push((PATCH_FILE.to_string(), report_json.into_bytes()));
    let files: Vec<(&str, Vec<u8>)> = files.iter().map(|(n, b)| (n.as_str(), b.clone())).collect();
    fsutil::replace_dir(out_dir, &files)?;
    Ok(report)
}

/// Each row's skill description from the columns `skill_<name>` (`names`: the model's skill
/// features): `Some` where all are filled, `None` where all are empty or the CSV has none of
/// the columns. Some of the columns but not all, a row with some filled, or a cell that is not
/// a finite number, is an error naming the place.
fn skill_columns(name: &str, bytes: &[u8], names: &[String]) -> Result<Vec<Option<Vec<f64>>>> {
    let (mut reader, headers) = crate::own_data::csv_with_header(name, bytes)?;
    let wanted: Vec<String> = names.iter().map(|n| format!("skill_{n}")).collect();
    let cols: Vec<Option<usize>> = wanted
        .iter()
        .map(|w| headers.iter().position(|h| h == w))
        .collect();
    let found = cols.iter().filter(|c| c.is_some()).count();
    let mut out = Vec::new();
    if found == 0 {
        for record in reader.records() {
            record.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            out.push(None);
        }
        return Ok(out);
    }
    if found < cols.len() {
        let missing: Vec<&str> = wanted
            .iter()
            .zip(&cols)
            .filter(|(_, c)| c.is_none())
            .map(|(w, _)| w.as_str())
            .collect();
        bail!(
            "{name}: the skill's description needs every column of {} (missing {})",
            wanted.join(", "),
            missing.join(", ")
        );
    }
    let cols: Vec<usize> = cols.into_iter().flatten().collect();
    for record in reader.records() {
        let record = record.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        let line = record.position().map_or(0, |p| p.line());
        let cells: Vec<&str> = cols.iter().map(|&c| record.get(c).unwrap_or("")).collect();
        let filled = cells.iter().filter(|c| !c.is_empty()).count();
        if filled == 0 {
            out.push(None);
            continue;
        }
        ensure!(
            filled == cells.len(),
            "{name}: line {line}: the skill's description is partly empty (fill every skill_ column or none)"
        );
        let mut d = Vec::with_capacity(cells.len());
        for (cell, &c) in cells.iter().zip(&cols) {
            let v: f64 = cell
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .with_context(|| {
                    format!(
                        "{name}: line {line}, column {}: {cell:?} is not a finite number",
                        headers[c]
                    )
                })?;
            d.push(v);
        }
        out.push(Some(d));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::fixture::{names, write_dataset};
    use crate::model::{METRICS_FILE, TrainOverrides, load_model, train_model};
    use crate::own_data::{OutcomeRow, outcomes_csv};
    use adl_precond::metrics::{logit, sigmoid};

    /// The fixture's model, and outcomes of its pairs in a world whose logit is `shift` below
    /// the model's (each pair executed 6 times, outcomes from a fixed sequence).
    fn setup(dir: &Path, shift: f64) -> (std::path::PathBuf, std::path::PathBuf) {
        let data = dir.join("data");
        let model_dir = dir.join("model");
        write_dataset(&data);
        let overrides = TrainOverrides {
            epochs: Some(60),
            ..Default::default()
        };
        train_model(&data, &model_dir, &overrides, None, &mut |_| {}).unwrap();
        let model = load_model(&model_dir, &names()).unwrap();
        let ds = crate::dataset::Dataset::load(&data).unwrap();
        let mut rows = Vec::new();
        let mut k = 0usize;
        for p in &ds.pairs {
            let q = model
                .predict_one(&p.train_features, &p.test_features)
                .unwrap();
            let q = sigmoid(logit(q) + shift);
            for _ in 0..6 {
                k += 1;
                let u = (k as f64 * 0.618_033_988_7) % 1.0;
                rows.push(OutcomeRow {
                    train: p.train_features.clone(),
                    test: p.test_features.clone(),
                    skill: None,
                    success: u < q,
                    train_task: p.train_task.clone(),
                    test_task: p.test_task.clone(),
                });
            }
        }
        let csv = dir.join("outcomes.csv");
        fsutil::write_atomic(&csv, &outcomes_csv(&names(), &[], &rows, true).unwrap()).unwrap();
        (model_dir, csv)
    }

    #[test]
    fn a_patch_finds_the_worlds_shift_and_the_patched_model_predicts_through_it() {
        let tmp = tempfile::tempdir().unwrap();
        let (base, csv) = setup(tmp.path(), -1.0);
        let out = tmp.path().join("patched");
        let r = patch_model(&base, &csv, None, PatchForm::Shift, &out).unwrap();
        assert_eq!(
            (r.rows, r.outcomes, r.skills, r.described),
            (720, 720.0, 12, 0)
        );
        assert!((r.fitted.shift + 1.0).abs() < 0.3, "{r:?}");
        assert!(r.log_loss_after < r.log_loss_before, "{r:?}");
        assert!(r.cv_log_loss_after < r.cv_log_loss_before, "{r:?}");
        assert!(r.predicted_before > r.observed_rate + 0.05, "{r:?}");
        assert!((r.predicted_after - r.observed_rate).abs() < 0.03, "{r:?}");
        // The base's files are kept, the config gains the patch, the report is beside them.
        for f in [METRICS_FILE, PATCH_FILE, "weights.bpk", "calibration.csv"] {
            assert!(out.join(f).is_file(), "{f}");
        }
        assert_eq!(
            std::fs::read(base.join("weights.bpk")).unwrap(),
            std::fs::read(out.join("weights.bpk")).unwrap()
        );
        let written: PatchReport = fsutil::read_json(&out.join(PATCH_FILE)).unwrap();
        assert_eq!(written, r);
        let (b, p) = (
            load_model(&base, &names()).unwrap(),
            load_model(&out, &names()).unwrap(),
        );
        assert_eq!(p.info().patch, Some(r.patch));
        let (x, y) = ([0.02, 0.04, 0.06, 0.0], [0.04, 0.06, 0.0, 0.02]);
        let (pb, pp) = (
            b.predict_one(&x, &y).unwrap(),
            p.predict_one(&x, &y).unwrap(),
        );
        assert!((pp - r.patch.apply(pb)).abs() < 1e-12, "{pb} {pp}");
        // Patching the patched model again composes: the world is matched already, so the
        // second fit is near the identity and the total near the first.
        let again = patch_model(&out, &csv, None, PatchForm::Shift, &out).unwrap();
        assert!(again.fitted.shift.abs() < 0.1, "{again:?}");
        assert!(
            (again.patch.shift - r.patch.shift).abs() < 0.15,
            "{again:?}"
        );
        assert_eq!(again.patch.outcomes, 1440.0);
    }

    #[test]
    fn a_model_trained_on_own_data_reads_recorded_outcomes_whatever_its_training_columns() {
        let tmp = tempfile::tempdir().unwrap();
        let (base, csv) = setup(tmp.path(), -1.0);
        // The schema of a training CSV with counts and columns of its own, as `train --pairs`
        // keeps it beside the model: the recorded outcomes (`success`, default columns) are
        // read all the same.
        let mut schema = Schema::from_feature_names(&names());
        schema.outcome.successes = Some("wins".into());
        schema.outcome.trials = Some("tries".into());
        schema.features[0].train_column = Some("a_of_skill".into());
        std::fs::write(
            base.join(crate::own_data::SCHEMA_FILE),
            serde_json::to_vec(&schema).unwrap(),
        )
        .unwrap();
        let r = patch_model(&base, &csv, None, PatchForm::Shift, &tmp.path().join("p")).unwrap();
        assert_eq!(r.outcomes, 720.0);
        assert!((r.fitted.shift + 1.0).abs() < 0.3, "{r:?}");
    }

    #[test]
    fn bad_outcome_files_are_one_line_errors() {
        let tmp = tempfile::tempdir().unwrap();
        let (base, csv) = setup(tmp.path(), 0.0);
        let out = tmp.path().join("patched");
        let text = std::fs::read_to_string(&csv).unwrap();
        let cases: Vec<(String, &str)> = vec![
            (
                text.replace("train_wall_px_m", "train_x"),
                "no column \"train_wall_px_m\"",
            ),
            (text.lines().next().unwrap().to_string() + "\n", "no rows"),
            (
                text.replacen(",1,train", ",7,train", 1)
                    .replacen(",0,train", ",7,train", 1),
                "outside [0, 1]",
            ),
        ];
        for (i, (body, want)) in cases.iter().enumerate() {
            let bad = tmp.path().join(format!("bad{i}.csv"));
            std::fs::write(&bad, body).unwrap();
            let e = format!(
                "{:#}",
                patch_model(&base, &bad, None, PatchForm::Shift, &out).unwrap_err()
            );
            assert!(e.contains(want), "{e}");
            assert!(!e.contains('\n'), "{e}");
            assert!(!out.exists(), "a failed patch wrote {}", out.display());
        }
        let e = format!(
            "{:#}",
            patch_model(
                &base,
                &tmp.path().join("missing.csv"),
                None,
                PatchForm::Shift,
                &out
            )
            .unwrap_err()
        );
        assert!(e.contains("cannot read"), "{e}");
    }

    #[test]
    fn skill_columns_are_all_or_none() {
        let names = ["a".to_string(), "b".to_string()];
        let ok = b"x,skill_a,skill_b\n1,0.5,2\n2,,\n";
        assert_eq!(
            skill_columns("f", ok, &names).unwrap(),
            [Some(vec![0.5, 2.0]), None]
        );
        assert_eq!(skill_columns("f", b"x\n1\n", &names).unwrap(), [None]);
        let e = skill_columns("f", b"x,skill_a\n1,2\n", &names)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing skill_b"), "{e}");
        let e = skill_columns("f", b"x,skill_a,skill_b\n1,2,\n", &names)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("partly empty"), "{e}");
        let e = skill_columns("f", b"x,skill_a,skill_b\n1,2,nan\n", &names)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("skill_b") && e.contains("not a finite number"),
            "{e}"
        );
    }
}

//! `view figure`: a figure directory's sequences task by task, from its `trace.json` (each
//! policy's action, outcome and running cost at every task; the model's and the simulator's
//! success tables), checked against its `report.json`.
//!
//! The trace and the report are adl-eval's types; [`read_checked`] is the one function that
//! reads into them.

use std::path::{Path, PathBuf};

use adl_data::fsutil::{read_json, write_json};
use adl_eval::evaluation::{
    EvaluationConfig, EvaluationReport, EvaluationTrace, NamedSequenceTrace, display_name,
};
use anyhow::{Result, ensure};
use serde::Serialize;

/// `view figure`'s arguments.
#[derive(Clone, Debug)]
pub struct ViewFigureRequest {
    /// A directory written by `figure` (or `merge-figure`): its `trace.json` and `report.json`.
    pub dir: PathBuf,
    /// The JSON recording to write.
    pub out: PathBuf,
}

/// A figure recording (`view figure`): the figure's trace, checked against its report, with the
/// policies' display names.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FigureRecording {
    /// `"figure"`.
    pub kind: &'static str,
    /// The figure directory read.
    pub dir: String,
    /// The evaluation's settings.
    pub config: EvaluationConfig,
    /// Each policy of the trace with the name legends use (`adl` -> `ADL`), in the report's
    /// order.
    pub policies: Vec<(String, String)>,
    /// Each sequence task by task, with the model's and the measured success tables.
    pub sequences: Vec<NamedSequenceTrace>,
}

/// Read the trace of the figure in `request.dir`, check it against the figure's `report.json`
/// ([`read_checked`]) and write the JSON recording to `request.out`.
pub fn view_figure(request: &ViewFigureRequest) -> Result<FigureRecording> {
    let dir = &request.dir;
    ensure!(
        dir.join("report.json").is_file(),
        "{} holds no report.json: is it a finished `figure` directory?",
        dir.display()
    );
    ensure!(
        dir.join("trace.json").is_file(),
        "{} holds no trace.json: run `figure` again (figures written before trace.json existed have none; a cost study has none)",
        dir.display()
    );
    let recording = read_checked(dir)?;
    write_json(&request.out, &recording)?;
    Ok(recording)
}

/// The recording of the figure in `dir`: its `trace.json` checked against its `report.json`
/// (the same settings; one trace per execution, each with a step per task, ending at the
/// execution's realised cost), the policies in the report's order with their display names.
fn read_checked(dir: &Path) -> Result<FigureRecording> {
    let trace_path = dir.join("trace.json");
    let report_path = dir.join("report.json");
    let trace: EvaluationTrace = read_json(&trace_path)?;
    let report: EvaluationReport = read_json(&report_path)?;
    let mismatch = |what: String| {
        anyhow::anyhow!(
            "{} and {} are not of the same run: {what}",
            trace_path.display(),
            report_path.display()
        )
    };
    if trace.config != report.config {
        return Err(mismatch("their settings differ".into()));
    }
    let mut traced = 0;
    for seq in &trace.sequences {
        for t in &seq.executions {
            traced += 1;
            let e = report
                .executions
                .iter()
                .find(|e| {
                    e.sequence == seq.sequence
                        && e.pretrained == t.pretrained
                        && e.policy == t.policy
                })
                .ok_or_else(|| {
                    mismatch(format!(
                        "sequence {} at {} pre-trained with {} is not in the report",
                        seq.sequence, t.pretrained, t.policy
                    ))
                })?;
            let last = t.steps.last().map_or(0.0, |s| s.total);
            if t.steps.len() != trace.config.n_tasks || last != e.realised_cost {
                return Err(mismatch(format!(
                    "sequence {} at {} pre-trained with {}: {} steps ending at cost {last}, the report's realised cost is {}",
                    seq.sequence,
                    t.pretrained,
                    t.policy,
                    t.steps.len(),
                    e.realised_cost
                )));
            }
        }
    }
    if traced != report.executions.len() {
        return Err(mismatch(format!(
            "{traced} executions traced, {} reported",
            report.executions.len()
        )));
    }
    let mut policies: Vec<(String, String)> = Vec::new();
    for e in &report.executions {
        if !policies.iter().any(|(p, _)| *p == e.policy) {
            policies.push((e.policy.clone(), display_name(&e.policy)));
        }
    }
    Ok(FigureRecording {
        kind: "figure",
        dir: dir.display().to_string(),
        config: trace.config,
        policies,
        sequences: trace.sequences,
    })
}

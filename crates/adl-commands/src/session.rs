//! `session`: a planning session a robot controller drives step by step over JSON lines.
//!
//! # Protocol
//! One JSON object per line on stdin, one answer per line on stdout:
//! - `{"op": "next"}`: the next decision, `{"op": "next", "task": ID, "action": "act" |
//!   "delegate" | "learn", "skill": NAME | null, "success": P | null, "expected_cost": C,
//!   "remaining": N}` (the same decision until its outcome arrives), or `{"op": "next",
//!   "done": true, "total_cost": C}` when every task is done;
//! - `{"op": "observe", "task": ID, "success": true | false}` (`success` only for an act; a
//!   learn means the demonstration was given): `{"op": "observe", "task": ID, "cost": C,
//!   "total_cost": C, "remaining": N}`;
//! - `{"op": "status"}`: `{"op": "status", "done": K, "remaining": N, "total_cost": C,
//!   "pending": ID | null, "world_offset": G}` (the shared logit offset the outcomes imply).
//!
//! With `--record FILE` (tasks given by feature vectors), every act's outcome is appended to
//! FILE, a CSV of outcomes (`adl_data::own_data::outcomes_csv`: the skill's task and the task's
//! features, the outcome) that `train --base MODEL --pairs FILE` patches a model with. The row
//! is written before the state file; a row a session killed between the two appended is
//! replaced when the outcome comes again after the resume, so none is recorded twice.
//!
//! A malformed line, an unknown `op`, an outcome for another task than the one waiting or
//! before any decision: `{"error": "line L: ..."}` on the same channel; nothing changes. With a
//! state file the session is written (atomically) after every line that changed it, and a
//! session started on an existing state file resumes from it; one session at a time keeps a
//! state file ([`lock_state`]).

use std::path::{Path, PathBuf};

use adl_data::fsutil;
use adl_data::own_data::{OutcomeRow, append_outcomes};
use adl_eval::beliefs::UpdatePrior;
use adl_eval::features::{feature_tables, parse_task_list};
use adl_eval::session::Session;
use adl_eval::tables::Tables;
use adl_planner::{Costs, Problem, SkillRef};
use anyhow::{Context, Result, bail};
use serde_json::{Value, json};

use crate::domains;
use crate::or_default;
use crate::plan::solver_options;

/// What a session plans.
#[derive(Clone, Debug)]
pub enum SessionSource {
    /// A problem file.
    Problem(PathBuf),
    /// Tasks given by feature vectors, with the library's feature vectors and the model.
    Features {
        /// The task list (`--tasks-file`).
        tasks: PathBuf,
        /// The library (`--library`), if any.
        library: Option<PathBuf>,
    },
}

/// `session`'s arguments.
#[derive(Clone, Debug)]
pub struct SessionRequest {
    /// What it plans.
    pub source: SessionSource,
    /// The model directory of feature-vector tasks (default: the domain's).
    pub model: Option<PathBuf>,
    /// The domain whose default model applies.
    pub domain: String,
    /// Default costs (default: a task list's own, else the paper's).
    pub costs: Option<Costs>,
    /// `adl`, `adl-free-order`, `adl-replan` or `adl-replan-free-order`.
    pub policy: String,
    /// Update the estimates from outcomes (re-planning policies).
    pub update: bool,
    /// HiGHS time limit per plan, seconds.
    pub time_limit: Option<f64>,
    /// HiGHS relative gap.
    pub gap: f64,
    /// Where the session is kept (resumed from when it exists).
    pub state: Option<PathBuf>,
    /// The CSV every act's outcome is appended to (tasks given by feature vectors only).
    pub record: Option<PathBuf>,
}

/// Where a session's outcomes go (`--record`) and what a row needs: the model's feature
/// names, and the features of the tasks and the library's skills.
#[derive(Clone, Debug)]
pub struct Recorder {
    path: PathBuf,
    features: Vec<String>,
    skill_features: Vec<String>,
    tasks: Vec<Vec<f64>>,
    library: Vec<Vec<f64>>,
}

impl Recorder {
    /// The row of an act's outcome (`None` for a step that is not an act or has no skill).
    fn row(&self, session: &Session, step: &adl_eval::session::Step) -> Option<OutcomeRow> {
        let d = &step.decision;
        let (Some(skill), Some(success)) = (d.skill, step.success) else {
            return None;
        };
        let train = match skill {
            SkillRef::Learned(j) => self.tasks.get(j)?,
            SkillRef::Pretrained(Some(l)) => self.library.get(l)?,
            SkillRef::Pretrained(None) => return None,
        };
        Some(OutcomeRow {
            train: train.clone(),
            test: self.tasks.get(d.index)?.clone(),
            skill: None,
            success,
            train_task: session.tables.skill_name(skill),
            test_task: d.task.clone(),
        })
    }

    /// Append rows to the file (`keep`: the rows it must hold already, the rest dropped).
    fn append(&self, keep: Option<usize>, rows: &[OutcomeRow]) -> Result<()> {
        append_outcomes(&self.path, &self.features, &self.skill_features, keep, rows)
    }

    /// The rows `session` has recorded so far: one per step with an act's outcome.
    fn recorded(&self, session: &Session) -> usize {
        session
            .steps
            .iter()
            .filter(|s| self.row(session, s).is_some())
            .count()
    }
}

/// The recorder of `request` (`None` without `--record`); an existing file must have the
/// columns this model's outcomes have.
pub fn recorder(request: &SessionRequest) -> Result<Option<Recorder>> {
    let Some(path) = &request.record else {
        return Ok(None);
    };
    let SessionSource::Features { tasks, library } = &request.source else {
        bail!(
            "--record needs tasks given by feature vectors (--tasks-file): a problem file has no features to record"
        );
    };
    let model_dir = or_default(&request.model, domains::get(&request.domain)?.model);
    let model = adl_data::model::load_model_unchecked(&model_dir)?;
    let info = model.info();
    let read = |path: &Path, what: &str| -> Result<Vec<Vec<f64>>> {
        let value: Value = fsutil::read_json(path)?;
        Ok(parse_task_list(&value, &info.feature_names, what)
            .with_context(|| path.display().to_string())?
            .tasks
            .into_iter()
            .map(|t| t.features)
            .collect())
    };
    let recorder = Recorder {
        path: path.clone(),
        features: info.feature_names.clone(),
        skill_features: info.skill_feature_names.clone(),
        tasks: read(tasks, "tasks")?,
        library: match library {
            Some(l) => read(l, "library")?,
            None => Vec::new(),
        },
    };
    if path.exists() {
        recorder.append(None, &[])?;
    }
    Ok(Some(recorder))
}

/// Open the session `request` asks for: from its state file when that exists (it must be of
/// the same tables and policy), else a new one.
pub fn open(request: &SessionRequest) -> Result<Session> {
    let options = solver_options(request.time_limit, request.gap, 0)?;
    let (tables, update) = tables(request)?;
    let update = request.update.then_some(update);
    let fresh = Session::new(tables, &request.policy, update, options)?;
    match &request.state {
        Some(path) if path.exists() => {
            let saved: Session = fsutil::read_json(path)
                .with_context(|| format!("{} is not a session state", path.display()))?;
            if saved.tables != fresh.tables
                || saved.policy != fresh.policy
                || saved.config != fresh.config
            {
                bail!(
                    "{} holds a session of other tasks or another policy; use another --state or delete it",
                    path.display()
                );
            }
            saved
                .check()
                .with_context(|| format!("{} is not a session state", path.display()))?;
            Ok(saved)
        }
        _ => Ok(fresh),
    }
}

/// The tables and the update's prior of a request.
fn tables(request: &SessionRequest) -> Result<(Tables, UpdatePrior)> {
    match &request.source {
        SessionSource::Problem(path) => {
            let name = path.display().to_string();
            let text =
                std::fs::read_to_string(path).with_context(|| format!("cannot read {name}"))?;
            let mut problem = Problem::from_json_str(&text).with_context(|| name.clone())?;
            if let Some(c) = request.costs {
                problem.costs = c;
            }
            Ok((Tables::from_problem(&problem), UpdatePrior::DEFAULT))
        }
        SessionSource::Features { tasks, library } => {
            let model_dir = or_default(&request.model, domains::get(&request.domain)?.model);
            let model = adl_data::model::load_model_unchecked(&model_dir)?;
            let value: Value = fsutil::read_json(tasks)?;
            let library_value = library
                .as_deref()
                .map(fsutil::read_json::<Value>)
                .transpose()?;
            let tables = feature_tables(&model, &value, library_value.as_ref(), request.costs)
                .map_err(|e| crate::plan::in_files(e, tasks, library.as_deref()))?;
            let prior = UpdatePrior::of_model(
                model.info().spread.as_ref(),
                adl_data::model::skill_offset_sd(&model_dir)?,
            );
            Ok((tables, prior))
        }
    }
}

/// Answer one line of the protocol (`line_no` counts from 1); the session changes only when
/// the answer is not an error. Returns the answer and whether the session changed.
/// With a [`Recorder`], an act's outcome is appended to its file before the session changes
/// (a failed append is an error answer and changes nothing).
pub fn answer(
    session: &mut Session,
    line: &str,
    line_no: usize,
    recorder: Option<&Recorder>,
) -> (Value, bool) {
    match step(session, line, recorder) {
        Ok(answer) => answer,
        Err(e) => (json!({"error": format!("line {line_no}: {e:#}")}), false),
    }
}

fn step(session: &mut Session, line: &str, recorder: Option<&Recorder>) -> Result<(Value, bool)> {
    let request: Value =
        serde_json::from_str(line).map_err(|e| anyhow::anyhow!("not a JSON object ({e})"))?;
    let Some(fields) = request.as_object() else {
        bail!("not a JSON object");
    };
    let op = fields
        .get("op")
        .and_then(Value::as_str)
        .context("no \"op\" (next, observe or status)")?;
    let allowed: &[&str] = match op {
        "next" | "status" => &["op"],
        "observe" => &["op", "task", "success"],
        other => bail!("unknown op {other:?} (next, observe or status)"),
    };
    if let Some(key) = fields.keys().find(|k| !allowed.contains(&k.as_str())) {
        bail!("op {op}: unknown field {key:?}");
    }
    match op {
        "next" => {
            let was_pending = session.pending.is_some();
            Ok(match session.next()? {
                Some(d) => (
                    json!({
                        "op": "next",
                        "task": d.task,
                        "action": d.action.as_str(),
                        "skill": d.skill.map(|s| session.tables.skill_name(s)),
                        "success": d.success,
                        "expected_cost": d.expected_cost,
                        "remaining": session.remaining().len(),
                    }),
                    !was_pending,
                ),
                None => (
                    json!({"op": "next", "done": true, "total_cost": session.total_cost()}),
                    false,
                ),
            })
        }
        "observe" => {
            let task = fields
                .get("task")
                .and_then(Value::as_str)
                .context("observe: no \"task\" (the id of the task the decision was for)")?;
            let success = match fields.get("success") {
                None | Some(Value::Null) => None,
                Some(Value::Bool(b)) => Some(*b),
                Some(other) => bail!("observe: \"success\" is {other}, not true or false"),
            };
            let step = match recorder {
                None => session.observe(task, success)?,
                Some(r) => {
                    let mut next = session.clone();
                    let step = next.observe(task, success)?;
                    if let Some(row) = r.row(&next, &step) {
                        // The rows of the steps before this one, as the saved session knows
                        // them: a row a killed run appended without saving goes.
                        r.append(Some(r.recorded(session)), &[row])?;
                    }
                    *session = next;
                    step
                }
            };
            Ok((
                json!({
                    "op": "observe",
                    "task": task,
                    "cost": step.cost,
                    "total_cost": session.total_cost(),
                    "remaining": session.remaining().len(),
                }),
                true,
            ))
        }
        _ => Ok((
            json!({
                "op": "status",
                "done": session.steps.len(),
                "remaining": session.remaining().len(),
                "total_cost": session.total_cost(),
                "pending": session.pending.as_ref().map(|p| p.task.clone()),
                "world_offset": session.beliefs.world_offset().0,
            }),
            false,
        )),
    }
}

/// Lock the state file of `request` (when it has one) for this process, before [`open`]: a
/// second session on the same file is refused with a one-line error naming the process that
/// holds it; the lock of a killed session does not block ([`adl_data::lock::DirLock`]). Hold
/// the lock until the session ends.
pub fn lock_state(request: &SessionRequest) -> Result<Option<adl_data::lock::DirLock>> {
    request
        .state
        .as_deref()
        .map(adl_data::lock::DirLock::acquire_file)
        .transpose()
}

/// Write the session to its state file (atomically).
pub fn save(session: &Session, path: &Path) -> Result<()> {
    fsutil::write_json(path, session)
}

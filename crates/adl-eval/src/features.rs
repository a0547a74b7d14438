//! Tasks given by feature vectors, a lab's own tasks with no domain: the task-list format, its
//! parser, and [`feature_tables`], the one way a task list, a library list and a model become
//! the tables a plan ([`crate::tables::Tables::problem_of_all`]) or a session is made from.
//! `adl plan --tasks-file`, `adl session --tasks-file`, `adl.Predictor.problem` and
//! `adl.Predictor.session` all call it, so they accept and refuse the same inputs with the same
//! messages.
//!
//! # Task lists given by feature vectors (JSON)
//! ```json
//! {"costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
//!  "tasks": [{"id": "t1", "features": {"clearance_mm": 0.4, "peg_d_mm": 12}, "costs": {"hum": 80}},
//!            {"id": "t2", "features": [0.8, 10]},
//!            [1.2, 16]]}
//! ```
//! `tasks` (or the whole file, when it is a list) holds the tasks in order: an object with
//! `features` (by name, every feature of the model exactly once, or a list in the model's
//! feature order), an optional `id` (default `t<position>`, from 1) and optional per-task
//! `costs` overriding the defaults field by field; or just the list of numbers. `costs`
//! (optional) gives the default costs. A library list has the same form (its `costs` are not
//! allowed): the tasks the robot's pretrained skills were learned on.

use adl_data::fsutil;
use adl_planner::{CostOverrides, Costs};
use adl_precond::Predictor;
use anyhow::{Context, Result, bail, ensure};
use serde_json::Value;

use crate::tables::{Tables, model_tables};

/// One task given by its feature vector.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureTask {
    /// The task's id (unique in its list).
    pub id: String,
    /// Its features, in the model's order.
    pub features: Vec<f64>,
    /// Per-task cost overrides.
    pub costs: CostOverrides,
}

/// A parsed task list: the default costs it gives (if any) and its tasks.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureTaskList {
    /// The file's `costs`, if it has them.
    pub costs: Option<Costs>,
    /// The tasks, in order.
    pub tasks: Vec<FeatureTask>,
}

/// Whether a JSON value looks like a feature-vector task list (rather than a list of domain
/// task ids): an object, or a list whose first element is not a string (an empty list too, so
/// that it is refused as every feature-vector entry point refuses it: no tasks to plan).
pub fn is_feature_task_list(value: &Value) -> bool {
    match value {
        Value::Object(_) => true,
        Value::Array(items) => items.first().is_none_or(|v| !v.is_string()),
        _ => false,
    }
}

fn feature_vector(value: &Value, names: &[String], at: &str) -> Result<Vec<f64>> {
    let k = names.len();
    let number = |v: &Value, at: String| -> Result<f64> {
        v.as_f64()
            .filter(|x| x.is_finite())
            .with_context(|| format!("{at}: {v} is not a number"))
    };
    match value {
        Value::Array(values) => {
            ensure!(
                values.len() == k,
                "{at}: {} values, the model takes {k} ({})",
                values.len(),
                names.join(", ")
            );
            values
                .iter()
                .enumerate()
                .map(|(j, v)| number(v, format!("{at}[{j}] ({})", names[j])))
                .collect()
        }
        Value::Object(map) => {
            if let Some(unknown) = map.keys().find(|key| !names.contains(key)) {
                bail!(
                    "{at}: unknown feature \"{unknown}\" (the model takes {})",
                    names.join(", ")
                );
            }
            names
                .iter()
                .map(|n| {
                    let v = map.get(n).with_context(|| {
                        format!(
                            "{at}: missing feature \"{n}\" (the model takes {})",
                            names.join(", ")
                        )
                    })?;
                    number(v, format!("{at}.{n}"))
                })
                .collect()
        }
        other => bail!("{at}: {other} is not a feature vector (a list of numbers or an object)"),
    }
}

/// Parse a task list (see the module documentation) for a model with these feature names.
/// `what` names the list in errors (`tasks`, `library`). Every error is one line (a key, an
/// id or a feature name quoted with a control character in it is escaped).
pub fn parse_task_list(value: &Value, names: &[String], what: &str) -> Result<FeatureTaskList> {
    parse_task_list_inner(value, names, what).map_err(fsutil::one_line_error)
}

fn parse_task_list_inner(value: &Value, names: &[String], what: &str) -> Result<FeatureTaskList> {
    let (costs, items) = match value {
        Value::Array(items) => (None, items),
        Value::Object(map) => {
            if let Some(key) = map
                .keys()
                .find(|k| !matches!(k.as_str(), "tasks" | "costs"))
            {
                bail!("unknown field \"{key}\" (expected tasks and costs)");
            }
            let costs = match map.get("costs") {
                Some(c) => Some(
                    serde_json::from_value::<Costs>(c.clone())
                        .map_err(|e| anyhow::anyhow!("costs: {e}"))?,
                ),
                None => None,
            };
            let items = map
                .get("tasks")
                .and_then(Value::as_array)
                .context("tasks: missing, or not a list")?;
            (costs, items)
        }
        _ => bail!("not a task list (an object with tasks, or a list of tasks)"),
    };
    let mut tasks = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let at = format!("{what}[{i}]");
        let task = match item {
            Value::Array(_) => FeatureTask {
                id: format!("t{}", i + 1),
                features: feature_vector(item, names, &at)?,
                costs: CostOverrides::default(),
            },
            Value::Object(map) => {
                if let Some(key) = map
                    .keys()
                    .find(|k| !matches!(k.as_str(), "id" | "features" | "costs"))
                {
                    bail!("{at}: unknown field \"{key}\" (expected id, features and costs)");
                }
                let id = match map.get("id") {
                    None => format!("t{}", i + 1),
                    Some(Value::String(s)) => s.clone(),
                    Some(other) => bail!("{at}.id: {other} is not a string"),
                };
                let features = feature_vector(
                    map.get("features")
                        .with_context(|| format!("{at}: no features"))?,
                    names,
                    &format!("{at}.features"),
                )?;
                let costs = match map.get("costs") {
                    Some(c) => serde_json::from_value::<CostOverrides>(c.clone())
                        .map_err(|e| anyhow::anyhow!("{at}.costs: {e}"))?,
                    None => CostOverrides::default(),
                };
                FeatureTask {
                    id,
                    features,
                    costs,
                }
            }
            other => bail!("{at}: {other} is not a task (an object with features, or a list)"),
        };
        tasks.push(task);
    }
    Ok(FeatureTaskList { costs, tasks })
}

/// Which input of [`feature_tables`] an error is about (so a command can name its file).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeatureInput {
    /// The task list (and what the model makes of its tasks).
    Tasks,
    /// The library's list.
    Library,
}

/// An error of [`feature_tables`]: one line, and the input it is about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FeatureError {
    /// The input the error is about.
    pub input: FeatureInput,
    /// The message, one line.
    pub message: String,
}

impl std::fmt::Display for FeatureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for FeatureError {}

/// The tables of tasks given by feature vectors: `tasks` a task list (see the module
/// documentation) with at least one task, `library` the list of the tasks the robot's
/// pretrained skills were learned on (same format, without costs; `None`: an empty library),
/// `costs` the default costs, which override the task list's own (else the paper's), and
/// `model` filling the tables ([`model_tables`]); each task keeps its cost overrides. The
/// library's skills are named by their tasks' ids. The one way plan and session, in the CLI
/// and in Python, make their tables from feature vectors.
pub fn feature_tables(
    model: &Predictor,
    tasks: &Value,
    library: Option<&Value>,
    costs: Option<Costs>,
) -> Result<Tables, FeatureError> {
    let fail = |input: FeatureInput| {
        move |e: anyhow::Error| FeatureError {
            input,
            message: format!("{:#}", fsutil::one_line_error(e)),
        }
    };
    let names = &model.info().feature_names;
    let list = parse_task_list(tasks, names, "tasks").map_err(fail(FeatureInput::Tasks))?;
    if list.tasks.is_empty() {
        return Err(fail(FeatureInput::Tasks)(anyhow::anyhow!(
            "no tasks to plan"
        )));
    }
    let library = match library {
        Some(v) => {
            let l = parse_task_list(v, names, "library").map_err(fail(FeatureInput::Library))?;
            if l.costs.is_some() {
                return Err(fail(FeatureInput::Library)(anyhow::anyhow!(
                    "a library has no costs (they belong to the task list)"
                )));
            }
            l.tasks
        }
        None => Vec::new(),
    };
    let costs = costs.or(list.costs).unwrap_or(Costs::PAPER);
    let lib: Vec<Vec<f64>> = library.iter().map(|t| t.features.clone()).collect();
    let seq: Vec<(String, Vec<f64>)> = list
        .tasks
        .iter()
        .map(|t| (t.id.clone(), t.features.clone()))
        .collect();
    let names = library.into_iter().map(|t| t.id).collect();
    let mut tables =
        model_tables(&lib, &[], names, &seq, model, &costs).map_err(fail(FeatureInput::Tasks))?;
    for (t, task) in tables.tasks.iter_mut().zip(&list.tasks) {
        t.costs = task.costs;
    }
    tables.check().map_err(fail(FeatureInput::Tasks))?;
    Ok(tables)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn names() -> Vec<String> {
        vec!["a".into(), "b".into()]
    }

    fn err(v: Value) -> String {
        let e = format!("{:#}", parse_task_list(&v, &names(), "tasks").unwrap_err());
        assert!(!e.contains('\n'), "{e}");
        e
    }

    #[test]
    fn task_lists_by_name_by_position_and_as_bare_vectors_parse_alike() {
        let v = json!({"costs": {"rob": 1, "hum": 2, "fail": 3, "demo": 4},
            "tasks": [{"id": "x", "features": {"b": 2, "a": 1}, "costs": {"hum": 5}},
                      {"features": [3, 4]}, [5, 6]]});
        let l = parse_task_list(&v, &names(), "tasks").unwrap();
        assert_eq!(l.costs.unwrap().demo, 4.0);
        let ids: Vec<&str> = l.tasks.iter().map(|t| t.id.as_str()).collect();
        assert_eq!(ids, ["x", "t2", "t3"]);
        assert_eq!(l.tasks[0].features, [1.0, 2.0]);
        assert_eq!(l.tasks[0].costs.hum, Some(5.0));
        assert_eq!(l.tasks[2].features, [5.0, 6.0]);
        let bare = parse_task_list(&json!([[1, 2]]), &names(), "tasks").unwrap();
        assert_eq!((bare.costs, bare.tasks.len()), (None, 1));
        assert!(is_feature_task_list(&v) && is_feature_task_list(&json!([[1, 2]])));
        assert!(!is_feature_task_list(&json!(["env1@0.0,0.0"])));
        assert!(
            is_feature_task_list(&json!([])),
            "an empty list is no tasks either way"
        );
    }

    #[test]
    fn wrong_lengths_unknown_or_missing_names_are_one_line_errors_naming_the_task() {
        let e = err(json!({"tasks": [[1, 2], [1, 2, 3]]}));
        assert!(
            e.contains("tasks[1]: 3 values, the model takes 2 (a, b)"),
            "{e}"
        );
        let e = err(json!({"tasks": [{"features": {"a": 1, "c": 2}}]}));
        assert!(
            e.contains("tasks[0].features: unknown feature \"c\""),
            "{e}"
        );
        let e = err(json!({"tasks": [{"features": {"a": 1}}]}));
        assert!(
            e.contains("tasks[0].features: missing feature \"b\""),
            "{e}"
        );
        let e = err(json!({"tasks": [{"features": {"a": 1, "b": "x"}}]}));
        assert!(
            e.contains("tasks[0].features.b: \"x\" is not a number"),
            "{e}"
        );
        let e = err(json!({"tasks": [{"feature": [1, 2]}]}));
        assert!(e.contains("unknown field \"feature\""), "{e}");
        let e = err(json!({"tasks": [], "cost": {}}));
        assert!(e.contains("unknown field \"cost\""), "{e}");
    }

    #[test]
    fn a_key_quoted_with_a_control_character_is_escaped_on_one_line() {
        for (list, needle) in [
            (
                json!({"tasks": [], "\rcosts": {}}),
                r#"unknown field "\rcosts""#,
            ),
            (
                json!({"tasks": [{"features\n": [1, 2]}]}),
                r#"unknown field "features\n""#,
            ),
            (
                json!({"tasks": [], "costs": {"\rob": 1}}),
                r"costs: unknown field `\rob`",
            ),
            (
                json!({"tasks": [{"features": [1, 2], "costs": {"h\num": 1}}]}),
                r"tasks[0].costs: unknown field `h\num`",
            ),
        ] {
            let e = err(list);
            assert!(!e.contains('\n') && !e.contains('\r'), "{e:?}");
            assert!(e.contains(needle), "{e}");
        }
    }
}

//! Planning with a precondition model: the model fills the planning tables (`rho_pre` from the
//! robot's library, `T` between the tasks) from feature vectors, then the policies plan
//! ([`adl_planner::plan_all`]).
//!
//! The tasks come either from a domain (its tasks, in order, and a library of skills learned on
//! some of its tasks: [`plan_tasks`]) or as feature vectors, a lab's own tasks with no domain
//! ([`parse_task_list`], [`feature_problem`]).
//!
//! # Library files
//! A library file is a JSON list of `{"train_task": ID, "skill": SKILL}` objects (other fields
//! are ignored), the format of gen-data's `skills.json`, so the skills of an earlier data set can
//! serve as the library directly.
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
//! (optional) gives the default costs. A library file has the same form (its `costs` are not
//! allowed): the tasks the robot's pretrained skills were learned on.

use std::path::Path;

use adl_data::fsutil;
use adl_domain::{Domain, derive_seed};
use adl_planner::{CostOverrides, Costs, Plan, Policy, Problem, SolverOptions, plan_all};
use adl_precond::Predictor;
use anyhow::{Context, Result, bail, ensure};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::session::{TableTask, Tables};

/// One skill of a library file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LibraryEntry<S> {
    /// Id of the task the skill was learned on.
    pub train_task: String,
    /// The skill.
    pub skill: S,
}

/// Read a library file (see the module documentation).
pub fn read_library<S: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<LibraryEntry<S>>> {
    fsutil::read_json(path).with_context(|| format!("{} is not a library file", path.display()))
}

/// Learn a skill on each of `tasks` (seed `derive_seed(seed, [k])` for the k-th) and return them
/// as library entries, in order.
pub fn learn_library<D: Domain>(
    domain: &D,
    tasks: &[D::Task],
    seed: u64,
) -> Vec<LibraryEntry<D::Skill>> {
    tasks
        .par_iter()
        .enumerate()
        .map(|(k, t)| LibraryEntry {
            train_task: domain.task_id(t),
            skill: domain.learn_skill(t, derive_seed(seed, &[k as u64])),
        })
        .collect()
}

/// The plans of a task sequence.
#[derive(Clone, Debug, Serialize)]
pub struct TaskPlans {
    /// The problem the model produced (`adl plan --problem` replans it exactly).
    pub problem: Problem,
    /// Ids of the tasks the library's skills were learned on.
    pub library: Vec<String>,
    /// One plan per policy. A decision that acts with the library names the skill:
    /// `pretrained:<task id>`, the library skill with the highest predicted success.
    pub plans: Vec<Plan>,
}

/// Plan `tasks` (in order) for a robot whose library was learned on `library`, with `model`
/// filling the tables.
pub fn plan_tasks<D: Domain>(
    domain: &D,
    model: &Predictor,
    tasks: &[D::Task],
    library: &[D::Task],
    costs: &Costs,
    policies: &[Policy],
    options: &SolverOptions,
) -> Result<TaskPlans> {
    let lib_features: Vec<Vec<f64>> = library.iter().map(|t| domain.features(t)).collect();
    let seq: Vec<(String, Vec<f64>)> = tasks
        .iter()
        .enumerate()
        .map(|(i, t)| (position_id(i, &domain.task_id(t)), domain.features(t)))
        .collect();
    let (problem, best) = problem_from_features(&lib_features, &seq, model, costs)?;
    let library_ids: Vec<String> = library.iter().map(|t| domain.task_id(t)).collect();
    let names: Vec<Option<String>> = best
        .iter()
        .map(|b| b.map(|k| library_ids[k].clone()))
        .collect();
    let plans = plan_all(&problem, policies, options, &names)?;
    Ok(TaskPlans {
        problem,
        library: library_ids,
        plans,
    })
}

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
/// task ids): an object, or a list whose first element is not a string.
pub fn is_feature_task_list(value: &Value) -> bool {
    match value {
        Value::Object(_) => true,
        Value::Array(items) => items.first().is_some_and(|v| !v.is_string()),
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

/// The planning problem of `tasks` (in order) for a robot whose pretrained skills were learned
/// on `library`, with `model` filling rho_pre and T: the problem's task ids are the tasks' ids,
/// with their cost overrides. Also returns, per task, the id of the library task whose skill
/// attains rho_pre (`None` when the library is empty or predicts 0).
pub fn feature_problem(
    model: &Predictor,
    tasks: &[FeatureTask],
    library: &[FeatureTask],
    costs: &Costs,
) -> Result<(Problem, Vec<Option<String>>)> {
    let lib: Vec<Vec<f64>> = library.iter().map(|t| t.features.clone()).collect();
    let seq: Vec<(String, Vec<f64>)> = tasks
        .iter()
        .map(|t| (t.id.clone(), t.features.clone()))
        .collect();
    let (mut problem, best) = problem_from_features(&lib, &seq, model, costs)?;
    for (p, t) in problem.tasks.iter_mut().zip(tasks) {
        p.costs = t.costs;
    }
    problem.validate()?;
    let best = best
        .into_iter()
        .map(|b| b.map(|k| library[k].id.clone()))
        .collect();
    Ok((problem, best))
}

/// The tables of `tasks` (in order, with their cost overrides) for a robot whose pretrained
/// skills were learned on `library` (named by their ids), filled by `model` ([`model_tables`]):
/// what a session of feature-vector tasks plans from.
pub fn feature_tables(
    model: &Predictor,
    tasks: &[FeatureTask],
    library: &[FeatureTask],
    costs: &Costs,
) -> Result<Tables> {
    let lib: Vec<Vec<f64>> = library.iter().map(|t| t.features.clone()).collect();
    let seq: Vec<(String, Vec<f64>)> = tasks
        .iter()
        .map(|t| (t.id.clone(), t.features.clone()))
        .collect();
    let names = library.iter().map(|t| t.id.clone()).collect();
    let mut tables = model_tables(&lib, names, &seq, model, costs)?;
    for (t, task) in tables.tasks.iter_mut().zip(tasks) {
        t.costs = task.costs;
    }
    Ok(tables)
}

/// Problem task ids: the position and the task id (`03:env2@0.0734,-0.0412`), unique per
/// position (a sequence may hold the same task twice).
pub fn position_id(i: usize, task_id: &str) -> String {
    format!("{:02}:{task_id}", i + 1)
}

/// The highest success on task `i` among the skills whose rates are the rows of `rates`, and
/// the first row attaining it: `(0, None)` when no row exceeds 0.
pub(crate) fn best_source(rates: &[Vec<f64>], i: usize) -> (f64, Option<usize>) {
    let (mut rho, mut arg) = (0.0, None);
    for (p, row) in rates.iter().enumerate() {
        if row[i] > rho {
            (rho, arg) = (row[i], Some(p));
        }
    }
    (rho, arg)
}

/// The tables of a task sequence `tasks` (problem id and feature vector of each, in order) for
/// a robot whose library holds skills learned on tasks with the features `library` (named
/// `library_names`), filled by the model: `pre[l][i]` the predicted success of library skill l
/// on task i, `transfer[j][i]` that on task i of the skill learned on task j, for every j != i
/// (the given order uses j < i, a free order all of them; the diagonal is 0).
pub fn model_tables(
    library: &[Vec<f64>],
    library_names: Vec<String>,
    tasks: &[(String, Vec<f64>)],
    model: &Predictor,
    costs: &Costs,
) -> Result<Tables> {
    let features: Vec<Vec<f64>> = tasks.iter().map(|(_, f)| f.clone()).collect();
    let pre = if library.is_empty() {
        Vec::new()
    } else {
        model.transfer_matrix(library, &features)?
    };
    let transfer = model
        .transfer_matrix(&features, &features)?
        .into_iter()
        .enumerate()
        .map(|(j, row)| {
            row.into_iter()
                .enumerate()
                .map(|(i, p)| if j != i { p } else { 0.0 })
                .collect()
        })
        .collect();
    Ok(Tables {
        costs: *costs,
        tasks: tasks
            .iter()
            .map(|(id, _)| TableTask {
                id: id.clone(),
                costs: CostOverrides::default(),
            })
            .collect(),
        library: library_names,
        pre,
        transfer,
    })
}

/// The planning problem of a task sequence `tasks` (problem id and feature vector of each, in
/// order) for a robot whose library holds skills learned on tasks with the features `library`:
/// `rho_pre(i)` is the model's best predicted success of a library skill on task i and `T[j][i]`
/// its predicted success on task i of the skill learned on task j ([`model_tables`]). Also
/// returns, per task, the index of the library skill attaining `rho_pre` (`None` when the
/// library is empty or predicts 0).
pub fn problem_from_features(
    library: &[Vec<f64>],
    tasks: &[(String, Vec<f64>)],
    model: &Predictor,
    costs: &Costs,
) -> Result<(Problem, Vec<Option<usize>>)> {
    let names = (0..library.len()).map(|l| l.to_string()).collect();
    let t = model_tables(library, names, tasks, model, costs)?;
    let (rho_pre, best_pre): (Vec<f64>, Vec<Option<usize>>) =
        (0..tasks.len()).map(|i| best_source(&t.pre, i)).unzip();
    let ids = tasks.iter().map(|(id, _)| id.clone()).collect();
    let problem = Problem::from_tables(*costs, rho_pre, t.transfer, Some(ids), None)?;
    Ok((problem, best_pre))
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

//! Tasks given by their feature vectors (a lab's own tasks, no domain needed): parsing task
//! lists and libraries, and planning them with the precondition model filling the tables
//! ([`problem_from_features`], as for a domain's tasks).
//!
//! # Task list (JSON)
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

use adl_planner::{CostOverrides, Costs, PRETRAINED, Plan, Policy, Problem, SolverOptions, plan};
use adl_precond::Predictor;
use anyhow::{Context, Result, bail, ensure};
use serde_json::Value;

use crate::evaluation::problem_from_features;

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
/// `what` names the list in errors (`tasks`, `library`).
pub fn parse_task_list(value: &Value, names: &[String], what: &str) -> Result<FeatureTaskList> {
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

/// Plan `problem` with `policy`, naming the library skill a pretrained act uses
/// (`pretrained:<library task id>`) from `best` (one entry per task, from [`feature_problem`]).
pub fn plan_named(
    problem: &Problem,
    best: &[Option<String>],
    policy: &Policy,
    options: &SolverOptions,
) -> Result<Plan> {
    let mut p = plan(problem, policy, options)?;
    for (d, b) in p.decisions.iter_mut().zip(best) {
        if d.skill.as_deref() == Some(PRETRAINED)
            && let Some(id) = b
        {
            d.skill = Some(format!("{PRETRAINED}:{id}"));
        }
    }
    Ok(p)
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
}

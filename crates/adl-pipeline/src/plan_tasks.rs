//! Planning a sequence of the domain's own tasks with the precondition model: the model fills
//! the planning tables from the tasks' features (and those of the tasks the robot's library was
//! learned on), then the policies plan. Generic over [`Domain`].
//!
//! A library file is a JSON list of `{"train_task": ID, "skill": SKILL}` objects (other fields
//! are ignored), the format of gen-data's `skills.json`, so the skills of an earlier data set can
//! serve as the library directly.

use std::path::Path;

use adl_domain::{Domain, derive_seed};
use adl_planner::{Costs, PRETRAINED, Plan, Policy, Problem, SolverOptions, plan};
use adl_precond::Predictor;
use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::evaluation::{position_id, problem_from_features};
use crate::fsutil;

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
    let mut plans = Vec::with_capacity(policies.len());
    for policy in policies {
        let mut p = plan(&problem, policy, options)?;
        for (d, b) in p.decisions.iter_mut().zip(&best) {
            if d.skill.as_deref() == Some(PRETRAINED)
                && let Some(k) = b
            {
                d.skill = Some(format!("{PRETRAINED}:{}", library_ids[*k]));
            }
        }
        plans.push(p);
    }
    Ok(TaskPlans {
        problem,
        library: library_ids,
        plans,
    })
}

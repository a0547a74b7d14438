//! Planning a domain's tasks with a precondition model: the model fills the tables of a task
//! sequence ([`sequence_tables`]) for a robot whose library was learned on some of the domain's
//! tasks, and the policies plan the problem made from them ([`plan_tasks`],
//! [`adl_planner::plan_all`]). Tasks given by feature vectors are in [`crate::features`].
//!
//! # Library files
//! A library file is a JSON list of `{"train_task": ID, "skill": SKILL}` objects (other fields
//! are ignored), the format of gen-data's `skills.json`, so the skills of an earlier data set can
//! serve as the library directly.

use std::path::Path;

use adl_data::fsutil;
use adl_domain::{Domain, derive_seed};
use adl_planner::{Costs, Plan, Policy, Problem, SolverOptions, plan_all};
use adl_precond::Predictor;
use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::tables::{Tables, model_tables};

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
#[derive(Clone, Debug)]
pub struct TaskPlans {
    /// The problem the model produced (`adl plan --problem` replans it exactly).
    pub problem: Problem,
    /// Ids of the tasks the library's skills were learned on (the names of its skills).
    pub library: Vec<String>,
    /// One plan per policy. A decision that acts with the library holds the library skill
    /// with the highest predicted success; as text, `pretrained:<task id>`.
    pub plans: Vec<Plan>,
    /// The model's tables the problem was made from, with each prediction's spread where
    /// the model has one.
    pub tables: Tables,
}

/// Plan `tasks` (in order) for a robot whose library was learned on `library`, with `model`
/// filling the tables ([`sequence_tables`]).
pub fn plan_tasks<D: Domain>(
    domain: &D,
    model: &Predictor,
    tasks: &[D::Task],
    library: &[D::Task],
    costs: &Costs,
    policies: &[Policy],
    options: &SolverOptions,
) -> Result<TaskPlans> {
    let entry = |t: &D::Task| (domain.task_id(t), domain.features(t));
    let library: Vec<(String, Vec<f64>)> = library.iter().map(entry).collect();
    let tasks: Vec<(String, Vec<f64>)> = tasks.iter().map(entry).collect();
    let tables = sequence_tables(model, &library, &[], &tasks, costs)?;
    let problem = tables.problem_of_all()?;
    let plans = plan_all(&problem, policies, options)?;
    Ok(TaskPlans {
        problem,
        library: library.into_iter().map(|(id, _)| id).collect(),
        plans,
        tables,
    })
}

/// The tables of a domain's task sequence `tasks` (each task's id and features, in order) for
/// a robot whose library holds the skills learned on `library` (id and features of each),
/// filled by `model` ([`model_tables`]): the tasks are named by their position ids
/// ([`position_id`]; a sequence may hold a task twice), the library's skills by their tasks'
/// ids. `library_skills` describes the library's skills where they are known (see
/// [`model_tables`]).
pub fn sequence_tables(
    model: &Predictor,
    library: &[(String, Vec<f64>)],
    library_skills: &[Option<Vec<f64>>],
    tasks: &[(String, Vec<f64>)],
    costs: &Costs,
) -> Result<Tables> {
    let lib: Vec<Vec<f64>> = library.iter().map(|(_, f)| f.clone()).collect();
    let names = library.iter().map(|(id, _)| id.clone()).collect();
    let seq: Vec<(String, Vec<f64>)> = tasks
        .iter()
        .enumerate()
        .map(|(i, (id, f))| (position_id(i, id), f.clone()))
        .collect();
    model_tables(&lib, library_skills, names, &seq, model, costs)
}

/// Problem task ids: the position and the task id (`03:env2@0.0734,-0.0412`), unique per
/// position (a sequence may hold the same task twice).
pub fn position_id(i: usize, task_id: &str) -> String {
    format!("{:02}:{task_id}", i + 1)
}

/// The task id of a [`position_id`] (`None` for text that is not one).
pub fn task_of_position_id(id: &str) -> Option<&str> {
    match id.split_once(':') {
        Some((pos, task)) if !pos.is_empty() && pos.bytes().all(|b| b.is_ascii_digit()) => {
            Some(task)
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::toy_model;
    use adl_domain::toy::Toy;
    use adl_planner::{Action, SkillRef};

    /// An edge value: a library larger than the sequence is no special case. The planner sees
    /// each task's best library skill only (`rho_pre`), and the plan names that skill.
    #[test]
    fn a_library_larger_than_the_sequence_gives_each_task_its_best_library_skill() {
        let model = toy_model();
        let toy = Toy::default();
        let library: Vec<[u8; 2]> = (0..4).flat_map(|x| (0..4).map(move |y| [x, y])).collect();
        let tasks = vec![[1u8, 2u8], [3u8, 0u8]];
        let costs = Costs::PAPER;
        let policies = Policy::all(tasks.len(), adl_planner::Order::Given);
        let plans = plan_tasks(
            &toy,
            &model,
            &tasks,
            &library,
            &costs,
            &policies,
            &SolverOptions::default(),
        )
        .unwrap();
        assert_eq!(plans.problem.n(), 2);
        assert_eq!(plans.library.len(), 16);
        let lib: Vec<Vec<f64>> = library.iter().map(|t| toy.features(t)).collect();
        let seq: Vec<Vec<f64>> = tasks.iter().map(|t| toy.features(t)).collect();
        let pre = model.transfer_matrix(&lib, &seq).unwrap();
        for (i, task) in plans.problem.tasks.iter().enumerate() {
            let best = (0..16).map(|l| pre[l][i]).fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(task.rho_pre, best, "task {i}");
        }
        // The first task can only act with the library: the plan holds the best skill, and
        // its text names it by the task it was learned on.
        for plan in &plans.plans {
            let first = &plan.decisions[0];
            if first.action == Action::Act {
                let l = (0..16)
                    .find(|&l| pre[l][0] == plans.problem.tasks[0].rho_pre)
                    .unwrap();
                assert_eq!(
                    first.skill,
                    Some(SkillRef::Pretrained(Some(l))),
                    "{}",
                    plan.policy
                );
                let name = plan.skill_name(first, &plans.library).unwrap();
                assert_eq!(name, format!("pretrained:{}", plans.library[l]));
            }
        }
    }
}

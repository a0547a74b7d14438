//! The success tables a plan is made from, skill by skill: what the robot's library skills and
//! the skills a demonstration would teach are predicted to do on each task of a sequence.
//!
//! Every plan of adl starts here. The model fills a [`Tables`] ([`model_tables`]) for a
//! domain's tasks, for tasks given by feature vectors ([`crate::features`]) and for the
//! evaluation's sequences; the oracle fills one with measured rates; a problem file gives one
//! whose library is a single unnamed skill ([`Tables::from_problem`]). The planner's
//! [`Problem`] is made from a [`Tables`] ([`Tables::problem`]), with each task's best library
//! skill recorded, so a plan's decisions name their skills as [`SkillRef`]s that index these
//! tables; [`Tables::skill_name`] turns one into text.

use adl_planner::{CostOverrides, Costs, Problem, SkillRef};
use adl_precond::Predictor;
use anyhow::{Result, ensure};
use serde::{Deserialize, Serialize};

/// One task of the tables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableTask {
    /// Unique id.
    pub id: String,
    /// Cost overrides of the task.
    #[serde(default, skip_serializing_if = "CostOverrides::is_empty")]
    pub costs: CostOverrides,
}

/// What a plan is made from: the tasks, and the predicted success of each skill on each task.
/// Skills are [`SkillRef`]s: `Pretrained(Some(l))` is library skill l, `Learned(j)` the skill a
/// demonstration on task j teaches.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tables {
    /// Default costs.
    pub costs: Costs,
    /// The tasks, in the given order.
    pub tasks: Vec<TableTask>,
    /// The robot's library skills by name (the id of the task each was learned on); `None`
    /// for a problem file's library, one skill known only by its success `rho_pre`.
    pub library: Vec<Option<String>>,
    /// `pre[l][i]`: predicted success of library skill l on task i.
    pub pre: Vec<Vec<f64>>,
    /// `transfer[j][i]`: predicted success on task i of the skill a demonstration on task j
    /// teaches (the diagonal unused).
    pub transfer: Vec<Vec<f64>>,
}

impl Tables {
    /// The tables of a problem: its library is one unnamed skill whose success on each task is
    /// the task's `rho_pre`.
    pub fn from_problem(problem: &Problem) -> Tables {
        Tables {
            costs: problem.costs,
            tasks: problem
                .tasks
                .iter()
                .map(|t| TableTask {
                    id: t.id.clone(),
                    costs: t.costs,
                })
                .collect(),
            library: vec![None],
            pre: vec![problem.tasks.iter().map(|t| t.rho_pre).collect()],
            // Dense here whichever way the problem file held it (`transfer_sparse`).
            transfer: problem.dense_transfer(),
        }
    }

    /// Number of tasks.
    pub fn n(&self) -> usize {
        self.tasks.len()
    }

    /// The library's skills, in order.
    pub fn library_skills(&self) -> impl Iterator<Item = SkillRef> + use<> {
        (0..self.library.len()).map(|l| SkillRef::Pretrained(Some(l)))
    }

    /// The problem of every task in the given order with the whole library: what a plan of
    /// these tables is made for.
    pub fn problem_of_all(&self) -> Result<Problem> {
        let tasks: Vec<usize> = (0..self.n()).collect();
        let library: Vec<SkillRef> = self.library_skills().collect();
        self.problem(&tasks, &library, &|s, i| self.predicted(s, i))
    }

    /// The problem of `tasks` (indices, in this order) for a robot whose library holds the
    /// skills `library` and whose estimate of skill s on task i is `estimate(s, i)`: `rho_pre`
    /// the best of the library on each task (the first attaining it recorded as the task's
    /// `pre_skill`, an index into `library`), `T` from the skills of `tasks` themselves.
    pub fn problem(
        &self,
        tasks: &[usize],
        library: &[SkillRef],
        estimate: &dyn Fn(SkillRef, usize) -> f64,
    ) -> Result<Problem> {
        let (rho_pre, pre_skills): (Vec<f64>, Vec<Option<usize>>) = tasks
            .iter()
            .map(|&i| {
                let (mut rho, mut best) = (0.0, None);
                for (x, &s) in library.iter().enumerate() {
                    let p = estimate(s, i);
                    if p > rho {
                        (rho, best) = (p, Some(x));
                    }
                }
                (rho, best)
            })
            .unzip();
        let transfer = tasks
            .iter()
            .map(|&j| {
                tasks
                    .iter()
                    .map(|&i| {
                        if i == j {
                            0.0
                        } else {
                            estimate(SkillRef::Learned(j), i)
                        }
                    })
                    .collect()
            })
            .collect();
        let ids = tasks.iter().map(|&i| self.tasks[i].id.clone()).collect();
        let overrides = tasks.iter().map(|&i| self.tasks[i].costs).collect();
        Ok(
            Problem::from_tables(self.costs, rho_pre, transfer, Some(ids), Some(overrides))?
                .with_pre_skills(pre_skills)?,
        )
    }

    /// The tables' prediction for skill `s` on task `i` (0 for a library skill the tables do
    /// not hold: a problem's unknown library skill).
    pub fn predicted(&self, s: SkillRef, i: usize) -> f64 {
        match s {
            SkillRef::Pretrained(Some(l)) => self.pre.get(l).map_or(0.0, |row| row[i]),
            SkillRef::Pretrained(None) => 0.0,
            SkillRef::Learned(j) => self.transfer[j][i],
        }
    }

    /// The name of skill `s` where text is written ([`SkillRef::name`]): `pretrained:<task id>`
    /// for a named library skill, `pretrained` for a problem file's, the id of the task a
    /// learned skill was learned on.
    pub fn skill_name(&self, s: SkillRef) -> String {
        s.name(
            |l| self.library.get(l).and_then(|n| n.as_deref()),
            |j| self.tasks[j].id.as_str(),
        )
    }

    /// The names of the library's skills, for a plan's text ([`adl_planner::Plan::named`]);
    /// an unnamed skill (a problem file's) is named by the empty list.
    pub fn library_names(&self) -> Vec<String> {
        self.library.iter().map_while(Clone::clone).collect()
    }

    /// Check the tables: shapes, probabilities in [0, 1], and everything a problem checks
    /// (ids, costs, the transfer table).
    pub fn check(&self) -> Result<()> {
        let n = self.n();
        ensure!(
            self.pre.len() == self.library.len(),
            "pre: {} rows for {} library skills",
            self.pre.len(),
            self.library.len()
        );
        for (l, row) in self.pre.iter().enumerate() {
            ensure!(
                row.len() == n,
                "pre[{l}]: {} entries for {n} tasks",
                row.len()
            );
        }
        for (l, row) in self.pre.iter().enumerate() {
            for (i, &p) in row.iter().enumerate() {
                ensure!(
                    (0.0..=1.0).contains(&p),
                    "pre[{l}][{i}]: {p} is outside [0, 1]"
                );
            }
        }
        ensure!(
            self.transfer.len() == n,
            "transfer: has {} rows, expected {n} (one per task)",
            self.transfer.len()
        );
        // The problem of every task with the whole library checks the rest (ids, costs, T).
        self.problem_of_all()?;
        Ok(())
    }
}

/// The tables of a task sequence `tasks` (id and feature vector of each, in order) for a robot
/// whose library holds skills learned on tasks with the features `library` (named
/// `library_names`), filled by the model: `pre[l][i]` the predicted success of library skill l
/// on task i, `transfer[j][i]` that on task i of the skill learned on task j, for every j != i
/// (the given order uses j < i, a free order all of them; the diagonal is 0).
/// `library_skills` describes the library's skills (`Domain::skill_features`) where they are
/// known, for a model that takes descriptions (empty or `None`: not known); a skill a
/// demonstration would teach is never known yet ([`learned_row`] once it is).
pub fn model_tables(
    library: &[Vec<f64>],
    library_skills: &[Option<Vec<f64>>],
    library_names: Vec<String>,
    tasks: &[(String, Vec<f64>)],
    model: &Predictor,
    costs: &Costs,
) -> Result<Tables> {
    let features: Vec<Vec<f64>> = tasks.iter().map(|(_, f)| f.clone()).collect();
    let pre = if library_skills.iter().all(Option::is_none) {
        if library.is_empty() {
            Vec::new()
        } else {
            model.transfer_matrix(library, &features)?
        }
    } else {
        library
            .iter()
            .enumerate()
            .map(|(l, a)| {
                let skill = library_skills.get(l).and_then(Option::as_deref);
                model.transfer_row(a, skill, &features)
            })
            .collect::<Result<_, _>>()?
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
        library: library_names.into_iter().map(Some).collect(),
        pre,
        transfer,
    })
}

/// The predicted success on each task of `tasks` (features, in order) of the skill a
/// demonstration on task `j` taught, now that its description `skill` is known: the row
/// `transfer[j]` of tables made by [`model_tables`] (0 on the diagonal).
pub fn learned_row(
    model: &Predictor,
    tasks: &[Vec<f64>],
    j: usize,
    skill: &[f64],
) -> Result<Vec<f64>> {
    let mut row = model.transfer_row(&tasks[j], Some(skill), tasks)?;
    row[j] = 0.0;
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tables() -> Tables {
        Tables {
            costs: Costs::PAPER,
            tasks: ["a", "b", "c"]
                .map(|id| TableTask {
                    id: id.into(),
                    costs: CostOverrides::default(),
                })
                .to_vec(),
            library: vec![Some("lib0".into()), Some("lib1".into())],
            pre: vec![vec![0.2, 0.7, 0.0], vec![0.5, 0.7, 0.0]],
            transfer: vec![
                vec![0.0, 0.9, 0.8],
                vec![0.1, 0.0, 0.6],
                vec![0.3, 0.2, 0.0],
            ],
        }
    }

    #[test]
    fn the_problem_of_the_tables_records_the_first_library_skill_attaining_rho_pre() {
        let t = tables();
        let p = t.problem_of_all().unwrap();
        let rho: Vec<f64> = p.tasks.iter().map(|t| t.rho_pre).collect();
        assert_eq!(rho, [0.5, 0.7, 0.0]);
        let best: Vec<Option<usize>> = p.tasks.iter().map(|t| t.pre_skill).collect();
        assert_eq!(
            best,
            [Some(1), Some(0), None],
            "ties keep the first; 0 is no skill"
        );
        assert_eq!(p.transfer, t.transfer);
        assert_eq!(
            t.skill_name(SkillRef::Pretrained(Some(1))),
            "pretrained:lib1"
        );
        assert_eq!(t.skill_name(SkillRef::Learned(2)), "c");
        let file = Tables::from_problem(&p);
        assert_eq!(file.skill_name(SkillRef::Pretrained(Some(0))), "pretrained");
        assert!(file.library_names().is_empty());
        assert_eq!(t.library_names(), ["lib0", "lib1"]);
    }

    #[test]
    fn broken_tables_are_refused_naming_the_field() {
        let mut t = tables();
        t.pre[1][2] = 1.5;
        assert_eq!(
            t.check().unwrap_err().to_string(),
            "pre[1][2]: 1.5 is outside [0, 1]"
        );
        let mut t = tables();
        t.pre.pop();
        assert_eq!(
            t.check().unwrap_err().to_string(),
            "pre: 1 rows for 2 library skills"
        );
    }
}

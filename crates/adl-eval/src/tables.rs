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
use anyhow::{Result, bail, ensure};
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
    /// How sure each prediction is, where the model says ([`adl_precond::Spread`]); `None` for
    /// a problem file's tables or a model without a spread.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread: Option<Spreads>,
}

/// The spread of each prediction of [`Tables`], in logits: the standard deviation of the
/// model's error there (`adl_precond::Prediction::sd`), the same shapes as `pre` and
/// `transfer`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spreads {
    /// Of `pre`.
    pub pre: Vec<Vec<f64>>,
    /// Of `transfer`.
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
            spread: None,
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

    /// The spread of the tables' prediction for skill `s` on task `i`, in logits (`None`
    /// where the tables hold none).
    pub fn sd(&self, s: SkillRef, i: usize) -> Option<f64> {
        let spread = self.spread.as_ref()?;
        match s {
            SkillRef::Pretrained(Some(l)) => spread.pre.get(l).and_then(|row| row.get(i)).copied(),
            SkillRef::Pretrained(None) => None,
            SkillRef::Learned(j) => spread.transfer.get(j).and_then(|row| row.get(i)).copied(),
        }
    }

    /// The tables at quantile `q` of each prediction: `sigmoid(logit(p) + z sd)`, `z` the
    /// standard normal's quantile `q` and `sd` the prediction's spread (an exact 0 stays 0:
    /// no skill). Tables without spreads are an error.
    pub fn at_quantile(&self, q: f64) -> Result<Tables> {
        use adl_precond::metrics::{logit, sigmoid};
        ensure!(q > 0.0 && q < 1.0, "quantile {q} is not in (0, 1)");
        let Some(spread) = &self.spread else {
            bail!(
                "planning at a quantile needs the model's spreads: train the model anew (`cargo xtask train`)"
            );
        };
        let z = normal_quantile(q);
        let shift = |p: &[Vec<f64>], sd: &[Vec<f64>]| -> Vec<Vec<f64>> {
            p.iter()
                .zip(sd)
                .map(|(row, sds)| {
                    row.iter()
                        .zip(sds)
                        .map(|(&p, &sd)| {
                            if p == 0.0 {
                                0.0
                            } else {
                                sigmoid(logit(p) + z * sd)
                            }
                        })
                        .collect()
                })
                .collect()
        };
        Ok(Tables {
            pre: shift(&self.pre, &spread.pre),
            transfer: shift(&self.transfer, &spread.transfer),
            ..self.clone()
        })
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
        if let Some(spread) = &self.spread {
            let shape = |rows: &[Vec<f64>]| rows.iter().map(Vec::len).collect::<Vec<_>>();
            ensure!(
                shape(&spread.pre) == shape(&self.pre)
                    && shape(&spread.transfer) == shape(&self.transfer),
                "spread: its tables are not the shape of pre and transfer"
            );
            if let Some(sd) = spread
                .pre
                .iter()
                .chain(&spread.transfer)
                .flatten()
                .find(|sd| !(sd.is_finite() && **sd >= 0.0))
            {
                bail!("spread: {sd} is not a standard deviation (finite, >= 0)");
            }
        }
        // The problem of every task with the whole library checks the rest (ids, costs, T).
        self.problem_of_all()?;
        Ok(())
    }
}

/// The standard normal's quantile `q` in (0, 1) (Acklam's rational approximation, relative
/// error below 1.2e-9).
pub fn normal_quantile(q: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |r: f64| {
        let t = (-2.0 * r.ln()).sqrt();
        (((((C[0] * t + C[1]) * t + C[2]) * t + C[3]) * t + C[4]) * t + C[5])
            / ((((D[0] * t + D[1]) * t + D[2]) * t + D[3]) * t + 1.0)
    };
    if q < 0.02425 {
        tail(q)
    } else if q > 1.0 - 0.02425 {
        -tail(1.0 - q)
    } else {
        let r = q - 0.5;
        let t = r * r;
        (((((A[0] * t + A[1]) * t + A[2]) * t + A[3]) * t + A[4]) * t + A[5]) * r
            / (((((B[0] * t + B[1]) * t + B[2]) * t + B[3]) * t + B[4]) * t + 1.0)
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
    let n = features.len();
    // Every library skill's row, described where it is known; then every task's skill.
    let mut pairs: Vec<adl_precond::Described<'_>> = Vec::with_capacity((library.len() + n) * n);
    for (l, a) in library.iter().enumerate() {
        let skill = library_skills.get(l).and_then(Option::as_deref);
        pairs.extend(features.iter().map(|b| (a.as_slice(), b.as_slice(), skill)));
    }
    for a in &features {
        pairs.extend(features.iter().map(|b| (a.as_slice(), b.as_slice(), None)));
    }
    let predicted = model.predict_spread(&pairs)?;
    // Rows `first..first + count` of the predictions, by `value`; the tasks' own skills 0 on
    // the diagonal.
    let rows =
        |first: usize, count: usize, own: bool, value: &dyn Fn(&adl_precond::Prediction) -> f64| {
            (0..count)
                .map(|r| {
                    (0..n)
                        .map(|i| {
                            if own && r == i {
                                0.0
                            } else {
                                value(&predicted[(first + r) * n + i])
                            }
                        })
                        .collect()
                })
                .collect::<Vec<Vec<f64>>>()
        };
    let m = library.len();
    let pre = rows(0, m, false, &|p| p.p);
    let transfer = rows(m, n, true, &|p| p.p);
    let spread = predicted.first().and_then(|p| p.sd).map(|_| Spreads {
        pre: rows(0, m, false, &|p| p.sd.unwrap_or(0.0)),
        transfer: rows(m, n, true, &|p| p.sd.unwrap_or(0.0)),
    });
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
        spread,
    })
}

/// The predicted success on each task of `tasks` (features, in order) of the skill a
/// demonstration on task `j` taught, now that its description `skill` is known: the row
/// `transfer[j]` of tables made by [`model_tables`] (0 on the diagonal), and its spreads where
/// the model has them.
pub fn learned_row(
    model: &Predictor,
    tasks: &[Vec<f64>],
    j: usize,
    skill: &[f64],
) -> Result<(Vec<f64>, Option<Vec<f64>>)> {
    let pairs: Vec<adl_precond::Described<'_>> = tasks
        .iter()
        .map(|b| (tasks[j].as_slice(), b.as_slice(), Some(skill)))
        .collect();
    let predicted = model.predict_spread(&pairs)?;
    let own = |i: usize, v: f64| if i == j { 0.0 } else { v };
    let row = predicted
        .iter()
        .enumerate()
        .map(|(i, p)| own(i, p.p))
        .collect();
    let sd = predicted
        .iter()
        .enumerate()
        .map(|(i, p)| p.sd.map(|sd| own(i, sd)))
        .collect::<Option<Vec<f64>>>();
    Ok((row, sd))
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
            spread: None,
        }
    }

    #[test]
    fn the_normal_quantile_is_the_inverse_of_known_values() {
        for (q, z) in [
            (0.5, 0.0),
            (0.975, 1.959_963_984_540_054),
            (0.25, -0.674_489_750_196_081_7),
            (0.001, -3.090_232_306_167_813),
        ] {
            assert!(
                (normal_quantile(q) - z).abs() < 1e-8,
                "{q}: {}",
                normal_quantile(q)
            );
        }
    }

    #[test]
    fn tables_at_a_quantile_move_each_prediction_by_its_spread() {
        let mut t = tables();
        assert!(
            t.at_quantile(0.25)
                .unwrap_err()
                .to_string()
                .contains("spreads")
        );
        t.spread = Some(Spreads {
            pre: vec![vec![1.0, 0.0, 1.0], vec![2.0, 1.0, 1.0]],
            transfer: vec![vec![0.0, 1.0, 1.0]; 3],
        });
        t.check().unwrap();
        let low = t.at_quantile(0.25).unwrap();
        let z = normal_quantile(0.25);
        use adl_precond::metrics::{logit, sigmoid};
        assert!((low.pre[0][0] - sigmoid(logit(0.2) + z)).abs() < 1e-15);
        assert_eq!(low.pre[0][1], 0.7, "spread 0: unchanged");
        assert_eq!(low.pre[0][2], 0.0, "no skill stays none");
        assert!((low.pre[1][0] - sigmoid(logit(0.5) + 2.0 * z)).abs() < 1e-15);
        assert!(low.transfer[0][1] < 0.9 && t.at_quantile(0.75).unwrap().transfer[0][1] > 0.9);
        let mut bad = t.clone();
        bad.spread.as_mut().unwrap().pre[0][0] = -1.0;
        assert!(
            bad.check()
                .unwrap_err()
                .to_string()
                .contains("not a standard deviation")
        );
        bad.spread.as_mut().unwrap().pre[0] = vec![1.0];
        assert!(
            bad.check()
                .unwrap_err()
                .to_string()
                .contains("not the shape")
        );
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

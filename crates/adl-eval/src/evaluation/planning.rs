//! The evaluation's plans: for every (sequence, level, policy) under one cost setting, the
//! session that executes it ([`Run`]). A planner's policy plans once on the model's tables and
//! its session follows that plan; the oracle plans ADL once on the measured rates; a
//! re-planning policy's session plans as it goes. Every run is then executed by the one
//! executor ([`super::execute`]).

use adl_domain::Domain;
use adl_planner::{Action, Costs, Policy, SolverOptions, plan};
use adl_precond::Predictor;
use anyhow::{Context, Result};

use super::config::{EvaluationConfig, Policies, Runs};
use super::oracle::Measured;
use super::sequences::Sequence;
use crate::plan::sequence_tables;
use crate::session::Session;
use crate::tables::Tables;

/// One policy's run on one (sequence, level).
pub(crate) struct Run {
    /// Sequence index.
    pub sequence: usize,
    /// Number of pre-trained skills.
    pub level: usize,
    /// The policy's name in the report.
    pub policy: String,
    /// The session that executes it.
    pub session: Session,
    /// The tasks its plan learns, when it was planned up front (the skills to learn before
    /// executing, with progress); empty for a re-planning run.
    pub learns: Vec<usize>,
}

/// The model's tables of sequence `seq` with its first `k` pool skills as the library, under
/// `costs`.
pub(crate) fn level_tables<D: Domain>(
    seq: &Sequence<D>,
    k: usize,
    model: &Predictor,
    costs: &Costs,
) -> Result<Tables> {
    let (library, described, tasks) = seq.library_and_tasks(k);
    sequence_tables(model, &library, &described, &tasks, costs)
}

/// The runs of every evaluated (sequence, level, policy) under `costs`, by sequence, then
/// level (in the order of `config.pretrained_levels`), then policy (in the order of
/// `policies`).
pub(crate) fn plan_runs<D: Domain>(
    sequences: &[Sequence<D>],
    model: &Predictor,
    config: &EvaluationConfig,
    policies: &Policies,
    measured: &[Measured],
    costs: &Costs,
) -> Result<Vec<Run>> {
    let options = SolverOptions::default();
    let mut runs = Vec::new();
    for (s, seq) in sequences.iter().enumerate() {
        if !config.is_active(s) {
            continue;
        }
        for &k in &config.pretrained_levels {
            let tables = level_tables(seq, k, model, costs)?;
            let problem = tables.problem_of_all()?;
            for (name, how) in &policies.runs {
                let run = |policy: String, session: Session, learns: Vec<usize>| Run {
                    sequence: s,
                    level: k,
                    policy,
                    session,
                    learns,
                };
                runs.push(match how {
                    Runs::Planned(policy) => {
                        let p = plan(&problem, policy, &options).with_context(|| {
                            format!(
                                "planning sequence {s} with {k} pretrained skills, policy {policy}"
                            )
                        })?;
                        let learns = learns(&p);
                        run(
                            p.policy.clone(),
                            Session::following(tables.clone(), &p)?,
                            learns,
                        )
                    }
                    Runs::Oracle { full } => {
                        let m = &measured[s];
                        let rates = if *full {
                            m.full.as_ref().context("unscreened rates measured")?
                        } else {
                            &m.screened
                        };
                        let oracle = rates.tables(k, &tables);
                        let mut p = plan(&oracle.problem_of_all()?, &Policy::Adl, &options)
                            .with_context(|| format!("oracle plan of sequence {s}, level {k}"))?;
                        p.policy = name.clone();
                        let learns = learns(&p);
                        run(name.clone(), Session::following(oracle, &p)?, learns)
                    }
                    Runs::Quantile(q) => {
                        let shifted = tables
                            .at_quantile(*q)
                            .with_context(|| format!("{name} on sequence {s}, level {k}"))?;
                        let mut p = plan(&shifted.problem_of_all()?, &Policy::Adl, &options)
                            .with_context(|| format!("{name} plan of sequence {s}, level {k}"))?;
                        p.policy = name.clone();
                        let learns = learns(&p);
                        run(name.clone(), Session::following(shifted, &p)?, learns)
                    }
                    Runs::Replanning(policy, update) => {
                        let session = Session::new(tables.clone(), policy, *update, options)
                            .with_context(|| format!("{name} on sequence {s}, level {k}"))?;
                        run(name.clone(), session, Vec::new())
                    }
                });
            }
        }
    }
    Ok(runs)
}

/// The tasks a plan learns.
fn learns(p: &adl_planner::Plan) -> Vec<usize> {
    p.decisions
        .iter()
        .enumerate()
        .filter(|(_, d)| d.action == Action::Learn)
        .map(|(i, _)| i)
        .collect()
}

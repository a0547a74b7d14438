//! `plan`: a task sequence planned from a problem file, from a domain's tasks (the model
//! filling the tables), or from tasks given by feature vectors (a lab's own); and `bench-plan`.

use std::path::PathBuf;

use adl_data::fsutil;
use adl_domain::Domain;
use adl_eval::features::{FeatureError, FeatureInput, feature_tables, is_feature_task_list};
use adl_eval::plan::{TaskPlans, learn_library, plan_tasks, read_library};
use adl_eval::tables::Tables;
use adl_planner::bench::{BenchConfig, BenchRow, MemoryProbe};
use adl_planner::{Costs, Order, Plan, Policy, Problem, SolverOptions, plan_all};
use anyhow::{Context, Result, bail};

use crate::domains::{self, Registered, WithDomain};
use crate::or_default;

/// Where `plan`'s tasks come from.
#[derive(Clone, Debug)]
pub enum PlanSource {
    /// A problem file (JSON).
    Problem(PathBuf),
    /// The domain's task ids, comma-separated.
    Tasks(String),
    /// A JSON file: a list of the domain's task ids, or tasks given by feature vectors.
    TasksFile(PathBuf),
    /// `n` tasks drawn from the domain's D.
    Sample(usize),
}

/// `plan`'s arguments.
#[derive(Clone, Debug)]
pub struct PlanRequest {
    /// The tasks.
    pub source: PlanSource,
    /// The domain of `Tasks`, `Sample` and a `TasksFile` of ids.
    pub domain: String,
    /// The domain's files (default: the domain's).
    pub scenes: Option<PathBuf>,
    /// The model directory (default: the domain's).
    pub model: Option<PathBuf>,
    /// The tasks the library's skills were learned on (the domain's ids).
    pub pretrained: Option<String>,
    /// A library file: the domain's skills, or feature vectors for feature-vector tasks.
    pub library: Option<PathBuf>,
    /// Learn the `pretrained` skills and save them here.
    pub save_library: Option<PathBuf>,
    /// Seed of `Sample` and of the skills `save_library` learns.
    pub seed: u64,
    /// The default costs (default: a feature task list's own, else the paper's).
    pub costs: Option<Costs>,
    /// A policy, or `all`.
    pub policy: String,
    /// The task order.
    pub order: Order,
    /// HiGHS time limit, seconds.
    pub time_limit: Option<f64>,
    /// HiGHS relative gap at which to stop.
    pub gap: f64,
    /// Refuse a MIP with more assignment variables (0: no limit).
    pub max_assignments: usize,
    /// Write the problem the plans were made for here.
    pub emit_problem: Option<PathBuf>,
    /// Write the model's tables (predictions and their spreads) here.
    pub emit_tables: Option<PathBuf>,
}

/// What was planned.
#[derive(Clone, Debug, PartialEq)]
pub enum Planned {
    /// A problem file.
    ProblemFile,
    /// Tasks given by feature vectors, with the ids of the library's tasks.
    FeatureVectors {
        /// The library's task ids.
        library: Vec<String>,
    },
    /// The domain's tasks, with the ids of the tasks the library's skills were learned on.
    DomainTasks {
        /// The library's task ids.
        library: Vec<String>,
    },
}

/// What `plan` did.
#[derive(Clone, Debug)]
pub struct PlanReport {
    /// What was planned.
    pub planned: Planned,
    /// The problem the plans are for.
    pub problem: Problem,
    /// One plan per policy, in the order of [`Policy::named`].
    pub plans: Vec<Plan>,
    /// Where the problem was written, when asked.
    pub emitted: Option<PathBuf>,
    /// Where the learned library was saved and how many skills it holds, when asked.
    pub saved_library: Option<(PathBuf, usize)>,
}

/// The MIP's options from the command line's values, checked.
pub fn solver_options(
    time_limit: Option<f64>,
    gap: f64,
    max_assignments: usize,
) -> Result<SolverOptions> {
    if !(gap.is_finite() && gap >= 0.0) {
        bail!("--gap: {gap} is not a non-negative number");
    }
    if let Some(t) = time_limit
        && !(t.is_finite() && t >= 0.0)
    {
        bail!("--time-limit: {t} is not a non-negative number of seconds");
    }
    Ok(SolverOptions {
        time_limit_s: time_limit,
        mip_rel_gap: gap,
        max_assignments: Some(max_assignments).filter(|&m| m > 0),
        ..SolverOptions::default()
    })
}

/// Plan `problem` with `policy` (a name or `all`) in `order`: the plans `plan` prints and
/// `adl.plan` returns.
pub fn plan_problem(
    problem: &Problem,
    policy: &str,
    order: Order,
    options: &SolverOptions,
) -> Result<Vec<Plan>> {
    let policies = Policy::named(policy, problem.n(), order)?;
    Ok(plan_all(problem, &policies, options)?)
}

impl PlanReport {
    /// The names of the library's skills (the ids of the tasks they were learned on; none for
    /// a problem file's library), for the plans' text ([`Plan::named`]).
    pub fn library(&self) -> &[String] {
        match &self.planned {
            Planned::ProblemFile => &[],
            Planned::FeatureVectors { library } | Planned::DomainTasks { library } => library,
        }
    }
}

/// Run `plan`.
pub fn plan(request: &PlanRequest) -> Result<PlanReport> {
    let options = solver_options(request.time_limit, request.gap, request.max_assignments)?;
    let (planned, problem, plans, saved_library, tables) = match &request.source {
        PlanSource::Problem(path) => {
            let name = path.display().to_string();
            let text =
                std::fs::read_to_string(path).with_context(|| format!("cannot read {name}"))?;
            let problem = Problem::from_json_str(&text).with_context(|| name.clone())?;
            let plans = plan_problem(&problem, &request.policy, request.order, &options)?;
            let tables = Tables::from_problem(&problem);
            (Planned::ProblemFile, problem, plans, None, tables)
        }
        PlanSource::TasksFile(file) => {
            let value: serde_json::Value = fsutil::read_json(file)?;
            if is_feature_task_list(&value) {
                feature_plans(request, file, &value, &options)?
            } else {
                let ids = serde_json::from_value::<Vec<String>>(value)
                    .with_context(|| {
                        format!("{} must hold a JSON list of task ids", file.display())
                    })
                    .map_err(fsutil::one_line_error)?;
                domain_plans(request, TaskSource::IdList(ids), &options)?
            }
        }
        PlanSource::Tasks(list) => domain_plans(request, TaskSource::Ids(list.clone()), &options)?,
        PlanSource::Sample(n) => domain_plans(request, TaskSource::Sample(*n), &options)?,
    };
    if let Some(path) = &request.emit_problem {
        fsutil::write_json(path, &problem)?;
    }
    if let Some(path) = &request.emit_tables {
        fsutil::write_json(path, &tables)?;
    }
    Ok(PlanReport {
        planned,
        problem,
        plans,
        emitted: request.emit_problem.clone(),
        saved_library,
    })
}

type Planning = (
    Planned,
    Problem,
    Vec<Plan>,
    Option<(PathBuf, usize)>,
    Tables,
);

/// The tasks of a plan of the domain's tasks.
#[derive(Clone, Debug)]
enum TaskSource {
    /// Task ids in order, as one comma-separated list (`--tasks`).
    Ids(String),
    /// Task ids in order (a `--tasks-file`).
    IdList(Vec<String>),
    /// `n` tasks drawn from D with the request's seed (`--sample`).
    Sample(usize),
}

/// A domain's tasks, the library and the model that turn them into a problem.
fn domain_plans(
    request: &PlanRequest,
    tasks: TaskSource,
    options: &SolverOptions,
) -> Result<Planning> {
    let r = domains::with(
        &request.domain,
        DomainPlans {
            request,
            tasks,
            options,
        },
    )?;
    let saved = request.save_library.clone().map(|p| (p, r.library.len()));
    Ok((
        Planned::DomainTasks { library: r.library },
        r.problem,
        r.plans,
        saved,
        r.tables,
    ))
}

/// `domain_plans`' body: build the domain, read its tasks and the library's, load the model
/// (learning and saving the library's skills when asked), plan ([`plan_tasks`]).
struct DomainPlans<'a> {
    request: &'a PlanRequest,
    tasks: TaskSource,
    options: &'a SolverOptions,
}

impl WithDomain for DomainPlans<'_> {
    type Out = TaskPlans;

    fn run<R: Registered>(self, entry: &R) -> Result<TaskPlans> {
        let request = self.request;
        let d = entry.defaults();
        let (domain, _) = entry.load(&or_default(&request.scenes, d.scenes))?;
        let ids: Vec<String> = match self.tasks {
            TaskSource::Ids(list) => entry.split_ids(&list),
            TaskSource::IdList(ids) => ids,
            TaskSource::Sample(n) => (0..n)
                .map(|k| {
                    domain.task_id(
                        &domain
                            .sample_task(adl_domain::derive_seed(request.seed, &[0x5a, k as u64])),
                    )
                })
                .collect(),
        };
        if ids.is_empty() {
            bail!("no tasks to plan (--tasks, --tasks-file or --sample gave none)");
        }
        let tasks = tasks_of(entry, &domain, &ids)?;
        let library_ids: Vec<String> = match (&request.pretrained, &request.library) {
            (Some(list), _) => entry.split_ids(list),
            (None, Some(file)) => read_library::<<R::D as Domain>::Skill>(file)?
                .into_iter()
                .map(|e| e.train_task)
                .collect(),
            (None, None) => Vec::new(),
        };
        let library = tasks_of(entry, &domain, &library_ids).context("in the library")?;
        let model = adl_data::model::load_model(
            &or_default(&request.model, d.model),
            &domain.feature_names(),
        )?;
        if let Some(path) = &request.save_library {
            let skills = learn_library(&domain, &library, request.seed);
            adl_data::fsutil::write_json(path, &skills)?;
        }
        let policies = Policy::named(&request.policy, tasks.len(), request.order)?;
        plan_tasks(
            &domain,
            &model,
            &tasks,
            &library,
            &request.costs.unwrap_or(Costs::PAPER),
            &policies,
            self.options,
        )
    }
}

/// The tasks named by `ids`, in order; an id that is not a task of the domain is a one-line
/// error naming it and saying what an id looks like.
fn tasks_of<R: Registered>(
    entry: &R,
    domain: &R::D,
    ids: &[String],
) -> Result<Vec<<R::D as Domain>::Task>> {
    ids.iter()
        .map(|id| {
            let id = id.trim();
            domain.task_from_id(id).with_context(|| {
                format!(
                    "{id:?} is not a {} task: expected {}",
                    domain.name(),
                    entry.id_form(domain)
                )
            })
        })
        .collect()
}

/// Tasks given by feature vectors (a `--tasks-file`), the library's feature vectors
/// (`--library`), the model (any feature names): the problem the model fills
/// ([`feature_tables`], the one way of every feature-vector entry point).
fn feature_plans(
    request: &PlanRequest,
    file: &std::path::Path,
    value: &serde_json::Value,
    options: &SolverOptions,
) -> Result<Planning> {
    let entry = domains::get(&request.domain)?;
    if request.pretrained.is_some() || request.save_library.is_some() {
        bail!(
            "--pretrained and --save-library name {} tasks; with tasks given by feature vectors, --library gives the library's feature vectors",
            entry.name
        );
    }
    let model_dir = or_default(&request.model, entry.model);
    let model = adl_data::model::load_model_unchecked(&model_dir)?;
    let library = request
        .library
        .as_deref()
        .map(fsutil::read_json::<serde_json::Value>)
        .transpose()?;
    let tables = feature_tables(&model, value, library.as_ref(), request.costs)
        .map_err(|e| in_files(e, file, request.library.as_deref()))?;
    let problem = tables.problem_of_all()?;
    let plans = plan_problem(&problem, &request.policy, request.order, options)?;
    Ok((
        Planned::FeatureVectors {
            library: tables.library_names(),
        },
        problem,
        plans,
        None,
        tables,
    ))
}

/// A [`FeatureError`] naming the file of the input it is about: `FILE: message`.
pub fn in_files(
    e: FeatureError,
    tasks: &std::path::Path,
    library: Option<&std::path::Path>,
) -> anyhow::Error {
    let file = match (e.input, library) {
        (FeatureInput::Library, Some(library)) => library,
        _ => tasks,
    };
    anyhow::anyhow!("{}: {}", file.display(), e.message)
}

/// Peak resident memory of this process from `/proc/self` (Linux).
pub struct ProcMemory;

impl MemoryProbe for ProcMemory {
    /// Reset the peak to the current resident memory (`5` into `/proc/self/clear_refs`).
    fn reset(&self) -> bool {
        std::fs::write("/proc/self/clear_refs", "5").is_ok()
    }

    /// `VmHWM` of `/proc/self/status`, MiB.
    fn peak_mib(&self) -> Option<f64> {
        let status = std::fs::read_to_string("/proc/self/status").ok()?;
        let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
        let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kib / 1024.0)
    }
}

/// Run `bench-plan` with this process's memory measured; rows go to `on_row` as they come.
pub fn bench_plan(
    config: &BenchConfig,
    on_row: &mut dyn FnMut(&BenchRow),
) -> Result<Vec<BenchRow>> {
    Ok(adl_planner::bench::run(config, &ProcMemory, on_row)?)
}

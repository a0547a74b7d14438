//! The registry of domains: every domain the commands run, each with its defaults in one place.
//!
//! A domain is a crate implementing [`adl_domain::Domain`] plus one entry here: a type
//! implementing [`Registered`] (its [`Defaults`], how to build it from a directory of its files,
//! and optionally how to split a list of its task ids), listed in [`all`]. The command line, the
//! figure and the Python package find it by name; Algorithm 1, the model and the planner do not
//! change for it.

use std::path::Path;

use adl_data::algorithm1::Params;
use adl_data::gen_data::{self, GenDataOptions, GenDataOutcome, Shard};
use adl_data::model::SplitBy;
use adl_domain::{Domain, Progress};
use adl_eval::evaluation::{self, EvaluationConfig, EvaluationReport};
use adl_eval::figure::ChartKind;
use adl_eval::plan::{TaskPlans, learn_library, plan_tasks, read_library};
use adl_planner::{Costs, Order, Policy, SolverOptions};
use adl_sim::report::BenchResult;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use serde_json::{Value, json};

use crate::scenes::{load_parts, load_scenes};

/// A domain's defaults: where its files are, how Algorithm 1 samples it, how its model is
/// validated and how its figure looks.
#[derive(Clone, Debug, Serialize)]
pub struct Defaults {
    /// The domain's name (`--domain`; `Domain::name`, recorded in data sets and models).
    pub name: &'static str,
    /// Its name in a figure's title.
    pub title: &'static str,
    /// One line on what it is, for `--help`.
    pub about: &'static str,
    /// The directory of its environment files (`--scenes`).
    pub scenes: &'static str,
    /// What those files are, for messages (`scene files`, `part files`).
    pub scene_files: &'static str,
    /// gen-data's output directory.
    pub data: &'static str,
    /// The committed model directory the commands use.
    pub model: &'static str,
    /// The figure's output directory.
    pub figure_out: &'static str,
    /// Algorithm 1's test tasks m (`None`: the whole ground set).
    pub m: Option<usize>,
    /// Algorithm 1's training tasks n (`None`: the whole ground set).
    pub n: Option<usize>,
    /// Executions per (skill, test task) pair.
    pub trials: u32,
    /// How training holds validation pairs out.
    pub split: SplitBy,
    /// The figure.
    pub figure: FigureDefaults,
}

/// A domain's figure: its settings, and those of `--quick`.
#[derive(Clone, Debug, Serialize)]
pub struct FigureDefaults {
    /// How the points are drawn.
    pub chart: ChartKind,
    /// Numbers of pre-trained skills.
    pub levels: &'static [usize],
    /// Task sequences averaged per point.
    pub sequences: usize,
    /// Tasks per sequence.
    pub tasks: usize,
    /// `--quick`: levels, sequences, tasks and oracle rollouts of a smoke run.
    pub quick: (&'static [usize], usize, usize, usize),
}

/// Everything a command can do with a domain, whatever its type (object safe; implemented for
/// every [`Registered`] domain).
pub trait DomainEntry: Sync {
    /// The domain's defaults.
    fn defaults(&self) -> &'static Defaults;
    /// The feature names of the domain built from `scenes`.
    fn feature_names(&self, scenes: &Path) -> Result<Vec<String>>;
    /// Algorithm 1's parameters for the domain built from `scenes` (checked).
    fn params(&self, scenes: &Path, spec: &RunSpec) -> Result<Params>;
    /// Run (or resume) gen-data with `spec`'s parameters; `run` says where to, which shard and
    /// with how many threads (its `params` are `spec`'s, resolved for the domain).
    fn gen_data(
        &self,
        scenes: &Path,
        spec: &RunSpec,
        run: RunPlace,
        on_progress: &Progress,
    ) -> Result<(Params, GenDataOutcome)>;
    /// Evaluate with the model in `model_dir` under each cost setting (sequences and skills
    /// shared; [`evaluation::evaluate_costs`]), in the world `config.shift` names.
    fn evaluate(
        &self,
        scenes: &Path,
        model_dir: &Path,
        config: &EvaluationConfig,
        cost_settings: &[Costs],
        on_progress: &Progress,
    ) -> Result<Vec<EvaluationReport>>;
    /// Plan the domain's tasks with the model ([`plan_tasks`]).
    fn plan_tasks(&self, scenes: &Path, request: &TasksRequest) -> Result<TaskPlans>;
    /// The simulator report of the domain (where it has one).
    fn sim_report(
        &self,
        scenes: &Path,
        request: &SimRequest,
        on_progress: &Progress,
    ) -> Result<crate::sim_report::SimReportOutput>;
    /// The rollout benchmark of the domain (where it has one).
    fn bench_sim(&self, scenes: &Path, request: &BenchSimRequest) -> Result<BenchResult>;
}

/// What `sim-report` asks of a domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimRequest {
    /// Tasks sampled from D.
    pub tasks: usize,
    /// Rollouts per (skill, task) pair.
    pub trials: usize,
    /// Base seed.
    pub seed: u64,
}

/// What `bench-sim` asks of a domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BenchSimRequest {
    /// Rollouts to time.
    pub rollouts: usize,
    /// Learn calls to time.
    pub learns: usize,
    /// Base seed.
    pub seed: u64,
}

/// Algorithm 1's parameters as the user gives them: m and n default to the domain's (the whole
/// ground set when its defaults say so).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSpec {
    /// Test tasks m.
    pub m: Option<usize>,
    /// Training tasks n.
    pub n: Option<usize>,
    /// Executions per pair (default: the domain's).
    pub trials: Option<u32>,
    /// Base seed.
    pub seed: u64,
}

impl RunSpec {
    fn params<D: Domain>(&self, domain: &D, d: &Defaults) -> Result<Params> {
        let ground = domain.ground_set().map(|g| g.len());
        let default = |v: Option<usize>| v.or(ground).unwrap_or(1);
        let params = Params {
            m: self.m.unwrap_or_else(|| default(d.m)),
            n: self.n.unwrap_or_else(|| default(d.n)),
            trials: self.trials.unwrap_or(d.trials),
            seed: self.seed,
        };
        gen_data::validate_params(&params)?;
        Ok(params)
    }
}

/// Where and how a gen-data run goes.
#[derive(Clone, Copy, Debug)]
pub struct RunPlace<'a> {
    /// The output directory.
    pub out: &'a Path,
    /// The part of the outer loop.
    pub shard: Shard,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
}

/// What `plan` asks of a domain's tasks.
#[derive(Clone, Debug)]
pub struct TasksRequest {
    /// Where the tasks come from.
    pub tasks: TaskSource,
    /// The tasks the library's skills were learned on, as ids (`--pretrained`).
    pub pretrained: Option<String>,
    /// A library file (`--library`).
    pub library: Option<std::path::PathBuf>,
    /// Learn the `pretrained` skills (seeded by `seed`) and save them here.
    pub save_library: Option<std::path::PathBuf>,
    /// Seed of `Sample` and of the skills `save_library` learns.
    pub seed: u64,
    /// The model directory.
    pub model: std::path::PathBuf,
    /// The default costs.
    pub costs: Costs,
    /// A policy, or `all` (the list depends on the number of tasks).
    pub policy: String,
    /// The task order.
    pub order: Order,
    /// The MIP's options.
    pub options: SolverOptions,
}

/// The tasks of a plan of the domain's tasks.
#[derive(Clone, Debug)]
pub enum TaskSource {
    /// Task ids in order, as one comma-separated list (`--tasks`).
    Ids(String),
    /// Task ids in order (a `--tasks-file`).
    IdList(Vec<String>),
    /// `n` tasks drawn from D with the request's seed (`--sample`).
    Sample(usize),
}

/// A domain known to the registry: its type, its defaults and how to build it from files.
pub trait Registered: Sync {
    /// The domain.
    type D: Domain;
    /// Its defaults.
    fn defaults(&self) -> &'static Defaults;
    /// The domain built from its directory of files, with its configuration as data sets record
    /// it (the files' content included, so a data set says what produced it).
    fn load(&self, dir: &Path) -> Result<(Self::D, Value)>;
    /// A comma-separated list of task ids, split into ids (default: at every comma).
    fn split_ids(&self, text: &str) -> Vec<String> {
        text.split(',')
            .map(str::trim)
            .filter(|p| !p.is_empty())
            .map(String::from)
            .collect()
    }
    /// What a task id of this domain looks like, for the error naming a bad one.
    fn id_form(&self, domain: &Self::D) -> String;
    /// The world changed from the one that trained the model: `key` set to `value` (`--shift
    /// key=value`; default: no shift is known).
    fn shift(&self, _domain: &mut Self::D, key: &str, _value: f64) -> Result<()> {
        bail!(
            "the {} domain knows no shift {key:?}",
            Registered::defaults(self).name
        )
    }
    /// The simulator report (default: none).
    fn sim_report(
        &self,
        _domain: &Self::D,
        _request: &SimRequest,
        _on_progress: &Progress,
    ) -> Result<crate::sim_report::SimReportOutput> {
        bail!(
            "the {} domain has no simulator report (sim-report and bench-sim run block-insertion)",
            Registered::defaults(self).name
        )
    }
    /// The rollout benchmark (default: none).
    fn bench_sim(&self, _domain: &Self::D, _request: &BenchSimRequest) -> Result<BenchResult> {
        bail!(
            "the {} domain has no rollout benchmark (bench-sim runs block-insertion)",
            Registered::defaults(self).name
        )
    }
}

impl<R: Registered> DomainEntry for R {
    fn defaults(&self) -> &'static Defaults {
        Registered::defaults(self)
    }

    fn feature_names(&self, scenes: &Path) -> Result<Vec<String>> {
        Ok(self.load(scenes)?.0.feature_names())
    }

    fn params(&self, scenes: &Path, spec: &RunSpec) -> Result<Params> {
        spec.params(&self.load(scenes)?.0, Registered::defaults(self))
    }

    fn gen_data(
        &self,
        scenes: &Path,
        spec: &RunSpec,
        run: RunPlace,
        on_progress: &Progress,
    ) -> Result<(Params, GenDataOutcome)> {
        let (domain, config) = self.load(scenes)?;
        let options = GenDataOptions {
            params: spec.params(&domain, Registered::defaults(self))?,
            out: run.out.to_path_buf(),
            shard: run.shard,
            threads: run.threads,
        };
        let outcome = gen_data::gen_data(&domain, config, &options, on_progress)?;
        Ok((options.params, outcome))
    }

    fn evaluate(
        &self,
        scenes: &Path,
        model_dir: &Path,
        config: &EvaluationConfig,
        cost_settings: &[Costs],
        on_progress: &Progress,
    ) -> Result<Vec<EvaluationReport>> {
        let (mut domain, _) = self.load(scenes)?;
        if let Some(shift) = &config.shift {
            for (key, value) in parse_shift(shift)? {
                self.shift(&mut domain, &key, value)
                    .with_context(|| format!("--shift {shift}"))?;
            }
        }
        let model = adl_data::model::load_model(model_dir, &domain.feature_names())?;
        evaluation::evaluate_costs(&domain, &model, config, cost_settings, on_progress)
    }

    fn plan_tasks(&self, scenes: &Path, request: &TasksRequest) -> Result<TaskPlans> {
        let (domain, _) = self.load(scenes)?;
        let ids: Vec<String> = match &request.tasks {
            TaskSource::Ids(list) => self.split_ids(list),
            TaskSource::IdList(ids) => ids.clone(),
            TaskSource::Sample(n) => (0..*n)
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
        let tasks = self.tasks(&domain, &ids)?;
        let library_ids: Vec<String> = match (&request.pretrained, &request.library) {
            (Some(list), _) => self.split_ids(list),
            (None, Some(file)) => read_library::<<R::D as Domain>::Skill>(file)?
                .into_iter()
                .map(|e| e.train_task)
                .collect(),
            (None, None) => Vec::new(),
        };
        let library = self
            .tasks(&domain, &library_ids)
            .context("in the library")?;
        let model = adl_data::model::load_model(&request.model, &domain.feature_names())?;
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
            &request.costs,
            &policies,
            &request.options,
        )
    }

    fn sim_report(
        &self,
        scenes: &Path,
        request: &SimRequest,
        on_progress: &Progress,
    ) -> Result<crate::sim_report::SimReportOutput> {
        Registered::sim_report(self, &self.load(scenes)?.0, request, on_progress)
    }

    fn bench_sim(&self, scenes: &Path, request: &BenchSimRequest) -> Result<BenchResult> {
        Registered::bench_sim(self, &self.load(scenes)?.0, request)
    }
}

trait Tasks: Registered {
    /// The tasks named by `ids`, in order; an id that is not a task of the domain is a one-line
    /// error naming it.
    fn tasks(&self, domain: &Self::D, ids: &[String]) -> Result<Vec<<Self::D as Domain>::Task>> {
        ids.iter()
            .map(|id| {
                let id = id.trim();
                domain.task_from_id(id).with_context(|| {
                    format!(
                        "{id:?} is not a {} task: expected {}",
                        domain.name(),
                        self.id_form(domain)
                    )
                })
            })
            .collect()
    }
}

impl<R: Registered> Tasks for R {}

/// Block insertion in the rapier simulator, scenes in `scenes/`.
pub struct BlockInsertionEntry;

/// The defaults of block insertion.
pub static BLOCK_INSERTION: Defaults = Defaults {
    name: "block-insertion",
    title: "Block insertion",
    about: "block insertion in the rapier simulator (scenes in scenes/)",
    scenes: "scenes",
    scene_files: "scene files",
    data: "out/gen-data",
    model: "models/precond",
    figure_out: "out/figure",
    // 64 slot positions per skill trace each skill's transfer basin; the distribution is
    // continuous, so every skill is new: 96 skills cover the walls at many distances and leave
    // 19 unseen skills for a validation split by skill (README of adl-data).
    m: Some(64),
    n: Some(96),
    trials: 10,
    split: SplitBy::Skill,
    figure: FigureDefaults {
        chart: ChartKind::Lines,
        levels: &[0, 2, 4, 6, 8, 10],
        sequences: 60,
        tasks: 20,
        quick: (&[0, 3], 2, 6, 4),
    },
};

impl Registered for BlockInsertionEntry {
    type D = adl_sim::BlockInsertion;

    fn defaults(&self) -> &'static Defaults {
        &BLOCK_INSERTION
    }

    fn load(&self, dir: &Path) -> Result<(adl_sim::BlockInsertion, Value)> {
        let scenes = load_scenes(dir)?;
        let domain = adl_sim::BlockInsertion::new(scenes)
            .context("cannot build the block-insertion domain")?;
        let config = json!({
            "scenes": domain.scenes(),
            "sim": domain.sim,
            "task": domain.task,
            "learn": domain.learn,
        });
        Ok((domain, config))
    }

    /// An id `<scene>@<x>,<z>` holds a comma itself: a part without `@` continues the previous
    /// id.
    fn split_ids(&self, text: &str) -> Vec<String> {
        let mut ids: Vec<String> = Vec::new();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            match ids.last_mut() {
                Some(last) if !part.contains('@') => {
                    last.push(',');
                    last.push_str(part);
                }
                _ => ids.push(part.to_string()),
            }
        }
        ids
    }

    fn id_form(&self, domain: &adl_sim::BlockInsertion) -> String {
        let scenes: Vec<&str> = domain.scenes().iter().map(|s| s.name.as_str()).collect();
        format!(
            "<scene>@<x>,<z> (metres, 4 decimals) with a scene of {} and a slot that fits on its board",
            scenes.join(", ")
        )
    }

    /// `noise`: the slot-estimate noise per horizontal axis, m (default 0.003); `friction`: the
    /// friction coefficient of every contact (default 0.3).
    fn shift(&self, domain: &mut adl_sim::BlockInsertion, key: &str, value: f64) -> Result<()> {
        match key {
            "noise" => domain.task.noise_sigma = value,
            "friction" => domain.sim.friction = value,
            _ => bail!("unknown shift {key:?} (block-insertion knows noise and friction)"),
        }
        Ok(())
    }

    fn sim_report(
        &self,
        domain: &adl_sim::BlockInsertion,
        request: &SimRequest,
        on_progress: &Progress,
    ) -> Result<crate::sim_report::SimReportOutput> {
        crate::sim_report::block_insertion(domain, request, on_progress)
    }

    fn bench_sim(
        &self,
        domain: &adl_sim::BlockInsertion,
        request: &BenchSimRequest,
    ) -> Result<BenchResult> {
        Ok(adl_sim::report::bench(
            domain,
            request.rollouts,
            request.learns,
            request.seed,
        )?)
    }
}

/// Lego stacking in the coverage simulation, parts in `scenes/lego/`.
pub struct LegoEntry;

/// The defaults of Lego stacking: the paper's 150 tasks, its 10 sets of 10 tasks with an empty
/// library.
pub static LEGO: Defaults = Defaults {
    name: "lego",
    title: "Lego",
    about: "Lego stacking in the coverage simulation (parts in scenes/lego/)",
    scenes: "scenes/lego",
    scene_files: "part files",
    data: "out/gen-data-lego",
    model: "models/precond-lego",
    figure_out: "out/figure-lego",
    m: None,
    n: None,
    trials: 10,
    split: SplitBy::Family,
    figure: FigureDefaults {
        chart: ChartKind::Bars,
        levels: &[0],
        sequences: 10,
        tasks: 10,
        quick: (&[0], 2, 5, 4),
    },
};

impl Registered for LegoEntry {
    type D = adl_lego::Lego;

    fn defaults(&self) -> &'static Defaults {
        &LEGO
    }

    fn load(&self, dir: &Path) -> Result<(adl_lego::Lego, Value)> {
        let parts = load_parts(dir)?;
        let domain = adl_lego::Lego::new(parts)
            .with_context(|| format!("cannot build the Lego domain from {}", dir.display()))?;
        let config = json!({
            "parts": domain.parts(),
            "lego": domain.config,
        });
        Ok((domain, config))
    }

    /// `noise`: the tap position noise per axis, m (default 0.002).
    fn shift(&self, domain: &mut adl_lego::Lego, key: &str, value: f64) -> Result<()> {
        match key {
            "noise" => domain.config.tap.tap_noise_m = value,
            _ => bail!("unknown shift {key:?} (lego knows noise)"),
        }
        Ok(())
    }

    fn id_form(&self, domain: &adl_lego::Lego) -> String {
        format!(
            "<part>#<image> with a part of {} and an image below {}",
            domain
                .parts()
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            domain.config.images_per_part
        )
    }
}

/// A shift as the user writes it, `key=value[,key=value...]`, each value a finite number >= 0.
pub fn parse_shift(text: &str) -> Result<Vec<(String, f64)>> {
    text.split(',')
        .map(|part| {
            let (key, value) = part.split_once('=').with_context(|| {
                format!("--shift: {part:?} is not key=value (e.g. noise=0.0045)")
            })?;
            let v: f64 = value
                .trim()
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                .with_context(|| format!("--shift: {value:?} is not a finite number >= 0"))?;
            Ok((key.trim().to_string(), v))
        })
        .collect()
}

/// Every domain, the default first.
pub fn all() -> &'static [&'static dyn DomainEntry] {
    &[&BlockInsertionEntry, &LegoEntry]
}

/// The names of every domain, the default first.
pub fn names() -> Vec<&'static str> {
    all().iter().map(|d| d.defaults().name).collect()
}

/// The default domain's name.
pub fn default_name() -> &'static str {
    all()[0].defaults().name
}

/// The domain called `name`; an unknown name is an error listing the known ones.
pub fn get(name: &str) -> Result<&'static dyn DomainEntry> {
    all()
        .iter()
        .copied()
        .find(|d| d.defaults().name == name)
        .with_context(|| {
            format!(
                "unknown domain {name:?} (expected {})",
                names().join(" or ")
            )
        })
}

/// `[default: <first>; <other>: <value>, ...]` of a default that differs between domains, for
/// `--help` (values equal to the first domain's are left out).
pub fn per_domain_default(value: impl Fn(&Defaults) -> String) -> String {
    let first = value(all()[0].defaults());
    let others: Vec<String> = all()[1..]
        .iter()
        .map(|d| (d.defaults().name, value(d.defaults())))
        .filter(|(_, v)| *v != first)
        .map(|(n, v)| format!("{n}: {v}"))
        .collect();
    if others.is_empty() {
        format!("[default: {first}]")
    } else {
        format!("[default: {first}; {}]", others.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_domain_is_found_by_name_and_an_unknown_one_is_a_one_line_error() {
        for name in names() {
            assert_eq!(get(name).unwrap().defaults().name, name);
        }
        let e = format!("{:#}", get("chess").err().unwrap());
        assert_eq!(
            e,
            "unknown domain \"chess\" (expected block-insertion or lego)"
        );
        assert_eq!(default_name(), "block-insertion");
        assert_eq!(
            per_domain_default(|d| d.model.to_string()),
            "[default: models/precond; lego: models/precond-lego]"
        );
        assert_eq!(
            per_domain_default(|d| d.trials.to_string()),
            "[default: 10]"
        );
    }

    #[test]
    fn block_insertion_ids_keep_their_comma_and_lego_ids_split_at_every_comma() {
        assert_eq!(
            BlockInsertionEntry.split_ids("env2@0.0734,-0.0412, env1@-0.0300,0.0250"),
            ["env2@0.0734,-0.0412", "env1@-0.0300,0.0250"]
        );
        assert_eq!(
            LegoEntry.split_ids("l-6x6#3,plate-4x4#1,"),
            ["l-6x6#3", "plate-4x4#1"]
        );
    }

    #[test]
    fn the_committed_files_load_for_every_domain() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for d in all() {
            let names = d.feature_names(&root.join(d.defaults().scenes)).unwrap();
            assert!(!names.is_empty(), "{}", d.defaults().name);
        }
        let spec = RunSpec {
            m: None,
            n: Some(7),
            trials: Some(3),
            seed: 1,
        };
        let lego = LegoEntry.params(&root.join("scenes/lego"), &spec).unwrap();
        assert_eq!(
            (lego.m, lego.n, lego.trials),
            (150, 7, 3),
            "m: the whole ground set"
        );
        let bi = BlockInsertionEntry
            .params(&root.join("scenes"), &spec)
            .unwrap();
        assert_eq!((bi.m, bi.n), (64, 7));
    }
}

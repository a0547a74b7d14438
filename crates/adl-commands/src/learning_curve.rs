//! `learning-curve`: Algorithm 1 at growing budgets of labelled rollouts, a model trained on
//! each, its metrics on a held-out data set and ADL's figure cost against the oracle
//! ([`adl_eval::learning_curve`] makes the rows, the CSV and the chart).
//!
//! This is the one command built from other commands: each budget is `gen-data`, `train` and
//! `figure` as the user would run them ([`crate::gen_data`], [`crate::train`],
//! [`crate::figure`]), into a directory of its own, so every stage resumes the way that command
//! does: gen-data from its finished skills, a model kept when it was trained on the same data
//! (its `config.json` names the data set's hash), a figure kept once its `report.json` is
//! written. The settings are recorded in `settings.json` at the first run; a later run into
//! the same directory must repeat them.
//!
//! Layout of the output directory:
//! - `held-out/`: the held-out data set (gen-data with its own seed: other skills, other
//!   test tasks);
//! - `budgets/NxMxT/data`, `model`, `figure`: one budget (n skills, m test tasks, T trials);
//!   `budgets/NxMxT@R/...`: an active one (`gen-data --acquire R`: at most R of the n m T
//!   executions, chosen by the model in batches); the largest budget (uniform) runs the
//!   oracle beside ADL, the others ADL alone, all on the same sequences;
//! - `learning-curve.csv`, `.json`, `.svg`, `.png`: the curve.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use adl_data::dataset::{Dataset, skill_descriptions};
use adl_data::fsutil;
use adl_data::model::{HeldOutMetrics, TrainEvent, TrainOverrides, held_out_metrics, load_model};
use adl_domain::{Domain, Progress};
use adl_eval::evaluation::{EvaluationReport, ORACLE};
use adl_eval::learning_curve::{
    ACTIVE, Budget, CurveRow, POLICY, UNIFORM, curve_rows, smallest_within, write_learning_curve,
};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};

use crate::domains::{self, Registered, WithDomain};
use crate::figure::FigureRequest;
use crate::gen_data::{GenDataRequest, RunSpec};
use crate::or_default;
use crate::slurm::ShardSpec;
use crate::train::TrainRequest;

/// Default output directory.
pub const DEFAULT_OUT: &str = "out/learning-curve";

/// The default budgets, 1,024 to 61,440 labelled rollouts: trials first come down from
/// gen-data's default 10 to 1 (96 skills), then skills from 96 to 16 (one trial each); and
/// active Algorithm 1 on gen-data's default grid (96 skills x 64 test tasks x 10 trials) at
/// 1,536, 3,072, 6,144 and 15,360 (a quarter) labelled rollouts.
pub const DEFAULT_BUDGETS: &str = "16x64x1,32x64x1,48x64x1,96x64x1,96x64x2,96x64x5,96x64x10,96x64x10@1536,96x64x10@3072,96x64x10@6144,96x64x10@15360";

/// The default held-out data set: 32 skills on 64 test tasks, 10 trials per pair.
pub const DEFAULT_HELD_OUT: &str = "32x64x10";

/// The held-out data set's default gen-data seed (gen-data's default is 1).
pub const DEFAULT_HELD_OUT_SEED: u64 = 2;

/// Default sequences of each budget's figure run: the figure's own 60. At 20 no budget of the
/// default curve (1,024 to 61,440 rollouts) could be told from the largest (every paired
/// interval held 0); at 60 the smallest is worse beyond noise at half the levels.
pub const DEFAULT_SEQUENCES: usize = 60;

/// The settings file in the output directory.
pub const SETTINGS_FILE: &str = "settings.json";

/// One gen-data size: n skills (training tasks), m test tasks, trials per pair; written
/// `NxMxT`. With `@R` (`NxMxT@R`), active Algorithm 1 on that grid: at most R labelled
/// executions, each pair at most T times (`gen-data --acquire R`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BudgetSpec {
    /// Training tasks n.
    pub n: usize,
    /// Test tasks m.
    pub m: usize,
    /// Executions per pair (at most, for an active budget).
    pub trials: u32,
    /// Active Algorithm 1's budget R; `None`: uniform.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acquire: Option<u64>,
}

impl BudgetSpec {
    /// Labelled rollouts: n m trials, or R for an active budget.
    pub fn rollouts(&self) -> u64 {
        self.acquire
            .unwrap_or(self.n as u64 * self.m as u64 * u64::from(self.trials))
    }

    /// The order of a curve: by rollouts, active before uniform at equal rollouts.
    fn order_key(&self) -> (u64, bool, usize, usize) {
        (self.rollouts(), self.acquire.is_none(), self.n, self.m)
    }
}

impl fmt::Display for BudgetSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}x{}", self.n, self.m, self.trials)?;
        match self.acquire {
            Some(r) => write!(f, "@{r}"),
            None => Ok(()),
        }
    }
}

impl FromStr for BudgetSpec {
    type Err = String;

    fn from_str(text: &str) -> Result<BudgetSpec, String> {
        let bad = || {
            format!(
                "{text:?} is not a budget NxMxT (skills x test tasks x trials, e.g. 96x64x10) or NxMxT@R (active, at most R labelled rollouts, e.g. 96x64x10@6144)"
            )
        };
        let (grid, acquire) = match text.trim().split_once('@') {
            Some((grid, r)) => (grid, Some(r.trim().parse::<u64>().map_err(|_| bad())?)),
            None => (text.trim(), None),
        };
        let parts: Vec<&str> = grid.trim().split('x').collect();
        let [n, m, t] = parts.as_slice() else {
            return Err(bad());
        };
        let (n, m, trials) = (
            n.parse::<usize>().map_err(|_| bad())?,
            m.parse::<usize>().map_err(|_| bad())?,
            t.parse::<u32>().map_err(|_| bad())?,
        );
        if n < 2 || m == 0 || trials == 0 {
            return Err(format!(
                "budget {text}: at least 2 skills (a validation split needs one), 1 test task and 1 trial"
            ));
        }
        let grid = n as u64 * m as u64 * u64::from(trials);
        if let Some(r) = acquire
            && !(1..grid).contains(&r)
        {
            return Err(format!(
                "budget {text}: an active budget labels 1 to {} of the grid's {grid} executions (all of them is the uniform budget {n}x{m}x{trials})",
                grid - 1
            ));
        }
        Ok(BudgetSpec {
            n,
            m,
            trials,
            acquire,
        })
    }
}

/// A comma-separated list of budgets.
pub fn parse_budgets(text: &str) -> Result<Vec<BudgetSpec>, String> {
    let budgets: Vec<BudgetSpec> = text
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    if budgets.is_empty() {
        return Err("no budget given".into());
    }
    for (k, b) in budgets.iter().enumerate() {
        if budgets[..k].contains(b) {
            return Err(format!("budget {b} is given twice"));
        }
    }
    Ok(budgets)
}

/// `learning-curve`'s arguments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearningCurveRequest {
    /// The domain's name.
    pub domain: String,
    /// The budgets (default [`DEFAULT_BUDGETS`]).
    pub budgets: Vec<BudgetSpec>,
    /// Batches of every active budget (default [`adl_data::acquire::DEFAULT_BATCHES`]).
    #[serde(default = "default_batches")]
    pub batches: usize,
    /// gen-data's seed of every budget (default gen-data's).
    pub seed: Option<u64>,
    /// The held-out data set's size (default [`DEFAULT_HELD_OUT`]).
    pub held_out: BudgetSpec,
    /// Its gen-data seed (default [`DEFAULT_HELD_OUT_SEED`]; must differ from `seed`).
    pub held_out_seed: u64,
    /// Sequences of each figure run (default [`DEFAULT_SEQUENCES`]).
    pub sequences: usize,
    /// Numbers of pre-trained skills (default the figure's).
    pub pretrained: Option<Vec<usize>>,
    /// The figure's base seed (default the figure's).
    pub figure_seed: Option<u64>,
    /// A small smoke run of each figure (the figure's `--quick`).
    pub quick: bool,
    /// Training's seed (default train's).
    pub train_seed: Option<u64>,
    /// Training's maximum epochs (default train's).
    pub epochs: Option<usize>,
    /// Ensemble members (default train's).
    pub ensemble: Option<usize>,
    /// Directory of the domain's files (default the domain's).
    pub scenes: Option<PathBuf>,
    /// The output directory (default [`DEFAULT_OUT`]).
    pub out: Option<PathBuf>,
    /// Worker threads (`None`: one per core); results do not depend on it.
    #[serde(skip)]
    pub threads: Option<usize>,
}

fn default_batches() -> usize {
    adl_data::acquire::DEFAULT_BATCHES
}

impl Default for LearningCurveRequest {
    fn default() -> Self {
        LearningCurveRequest {
            domain: domains::default_name().to_string(),
            budgets: parse_budgets(DEFAULT_BUDGETS).expect("the default budgets parse"),
            batches: default_batches(),
            seed: None,
            held_out: DEFAULT_HELD_OUT
                .parse()
                .expect("the default held-out size parses"),
            held_out_seed: DEFAULT_HELD_OUT_SEED,
            sequences: DEFAULT_SEQUENCES,
            pretrained: None,
            figure_seed: None,
            quick: false,
            train_seed: None,
            epochs: None,
            ensemble: None,
            scenes: None,
            out: None,
            threads: None,
        }
    }
}

/// What `learning-curve` did.
#[derive(Clone, Debug)]
pub struct LearningCurveReport {
    /// The output directory.
    pub out: PathBuf,
    /// The rows (budgets in rollout order, then levels).
    pub rows: Vec<CurveRow>,
    /// The smallest uniform budget from which on ADL is within the largest budget's 95 %
    /// interval at every level ([`smallest_within`] on [`CurveRow::within_largest_ci`]).
    pub smallest_within: Option<u64>,
    /// The smallest uniform budget from which on ADL's paired difference to the largest
    /// budget is within noise at every level ([`CurveRow::within_largest_paired`]).
    pub smallest_within_paired: Option<u64>,
    /// The same two for the active budgets (`None` also when there are none).
    pub active_smallest_within: Option<u64>,
    /// See [`LearningCurveReport::active_smallest_within`].
    pub active_smallest_within_paired: Option<u64>,
    /// Stages run and stages kept from an earlier run.
    pub ran: usize,
    /// Stages kept.
    pub kept: usize,
}

/// Run `learning-curve`; `on_progress` hears of every stage's work, its phase prefixed with
/// the budget (`96x64x10: train`).
pub fn learning_curve(
    request: &LearningCurveRequest,
    on_progress: &Progress,
) -> Result<LearningCurveReport> {
    let d = domains::get(&request.domain)?;
    let seed = request.seed.unwrap_or(crate::gen_data::SEED);
    ensure!(
        seed != request.held_out_seed,
        "the held-out data set's seed ({}) must differ from the budgets' ({seed}), or it would hold their skills",
        request.held_out_seed
    );
    ensure!(!request.budgets.is_empty(), "no budget given");
    ensure!(request.sequences > 0, "--sequences must be at least 1");
    let out = or_default(&request.out, DEFAULT_OUT);
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let _lock = adl_data::lock::DirLock::acquire(&out)?;
    check_settings(&out, request)?;
    let scenes = or_default(&request.scenes, d.scenes);
    let mut budgets = request.budgets.clone();
    budgets.sort_by_key(BudgetSpec::order_key);
    let largest = *budgets.last().expect("budgets is not empty");
    ensure!(
        largest.acquire.is_none(),
        "the largest budget ({largest}) must be uniform: it is the yardstick the others are paired with"
    );
    let mut stages = Stages::default();

    // The held-out data set.
    let held_out_dir = out.join("held-out");
    gen_data(
        request,
        request.held_out,
        request.held_out_seed,
        &held_out_dir,
        &format!("held-out {}", request.held_out),
        on_progress,
    )?;
    let held_out_data = Dataset::load(&held_out_dir)?;

    let mut results: Vec<(BudgetSpec, HeldOutMetrics, EvaluationReport)> = Vec::new();
    for &b in &budgets {
        let name = b.to_string();
        let dir = out.join("budgets").join(&name);
        let (data, model, figure) = (dir.join("data"), dir.join("model"), dir.join("figure"));
        gen_data(request, b, seed, &data, &name, on_progress)?;
        let dataset = Dataset::load(&data)?;
        if model_of(&model, &dataset.hash) {
            stages.kept += 1;
        } else {
            train(request, &data, &model, &name, on_progress)?;
            stages.ran += 1;
        }
        let metrics = domains::with(
            d.name,
            HeldOut {
                scenes: &scenes,
                data: &held_out_dir,
                dataset: &held_out_data,
                model: &model,
            },
        )
        .with_context(|| format!("budget {name}: the held-out metrics"))?;
        let report_path = figure.join("report.json");
        if !report_path.is_file() {
            let mut policies = vec![POLICY.to_string()];
            if b == largest {
                policies.push(ORACLE.to_string());
            }
            let figure_request = FigureRequest {
                domain: request.domain.clone(),
                pretrained: request.pretrained.clone(),
                sequences: Some(request.sequences),
                policies: Some(policies),
                quick: request.quick,
                seed: request.figure_seed,
                model: Some(model.clone()),
                scenes: request.scenes.clone(),
                out: Some(figure.clone()),
                threads: request.threads,
                ..FigureRequest::default()
            };
            let prefixed = |phase: &str, done: u64, total: u64| {
                on_progress(&format!("{name}: {phase}"), done, total)
            };
            crate::figure::figure(&figure_request, &prefixed)
                .with_context(|| format!("budget {name}: the figure"))?;
            stages.ran += 1;
        } else {
            stages.kept += 1;
        }
        let report: EvaluationReport = fsutil::read_json(&report_path)?;
        results.push((b, metrics, report));
    }
    let oracle = &results.last().expect("budgets is not empty").2;
    let rows = curve_rows(
        &results
            .iter()
            .map(|(b, m, r)| Budget {
                name: b.to_string(),
                rollouts: b.rollouts(),
                active: b.acquire.is_some(),
                n: b.n,
                m: b.m,
                trials: b.trials,
                described: &m.described,
                undescribed: &m.undescribed,
                figure: r,
            })
            .collect::<Vec<_>>(),
        oracle,
    )?;
    write_learning_curve(&out, &rows)?;
    Ok(LearningCurveReport {
        out,
        smallest_within: smallest_within(&rows, UNIFORM, |r| r.within_largest_ci),
        smallest_within_paired: smallest_within(&rows, UNIFORM, |r| r.within_largest_paired),
        active_smallest_within: smallest_within(&rows, ACTIVE, |r| r.within_largest_ci),
        active_smallest_within_paired: smallest_within(&rows, ACTIVE, |r| r.within_largest_paired),
        rows,
        ran: stages.ran,
        kept: stages.kept,
    })
}

/// Stages run and kept.
#[derive(Default)]
struct Stages {
    ran: usize,
    kept: usize,
}

/// The settings of a run (what `settings.json` records: the request less its threads and
/// with its budgets in order).
fn check_settings(out: &Path, request: &LearningCurveRequest) -> Result<()> {
    let path = out.join(SETTINGS_FILE);
    let mut settings = request.clone();
    settings.budgets.sort_by_key(BudgetSpec::order_key);
    settings.threads = None;
    settings.out = None;
    if path.is_file() {
        let earlier: LearningCurveRequest = fsutil::read_json(&path)
            .with_context(|| format!("{} is not a learning curve's settings", path.display()))?;
        if earlier != settings {
            bail!(
                "{} holds a learning curve with other settings ({}); repeat them to resume, or choose another --out",
                out.display(),
                path.display()
            );
        }
        return Ok(());
    }
    fsutil::write_json(&path, &settings)
}

/// gen-data of `size` with `seed` into `dir` (resuming what is there).
fn gen_data(
    request: &LearningCurveRequest,
    size: BudgetSpec,
    seed: u64,
    dir: &Path,
    name: &str,
    on_progress: &Progress,
) -> Result<()> {
    let gen_request = GenDataRequest {
        domain: request.domain.clone(),
        spec: RunSpec {
            m: Some(size.m),
            n: Some(size.n),
            trials: Some(size.trials),
            seed: Some(seed),
        },
        out: Some(dir.to_path_buf()),
        scenes: request.scenes.clone(),
        threads: request.threads,
        shard: ShardSpec::Whole,
        // The model that chooses the batches is trained as the budgets' models are.
        acquire: size.acquire.map(|r| adl_data::acquire::Acquire {
            ensemble: request
                .ensemble
                .unwrap_or(adl_data::model::DEFAULT_ENSEMBLE),
            max_epochs: request.epochs,
            ..adl_data::acquire::Acquire::new(r, request.batches)
        }),
    };
    let prefixed =
        |phase: &str, done: u64, total: u64| on_progress(&format!("{name}: {phase}"), done, total);
    crate::gen_data::gen_data(&gen_request, &prefixed)
        .with_context(|| format!("{name}: gen-data"))?;
    Ok(())
}

/// Whether `model` holds a model trained on the data set of hash `hash`.
fn model_of(model: &Path, hash: &str) -> bool {
    #[derive(Deserialize)]
    struct Config {
        dataset_hash: String,
    }
    model.join(adl_data::model::WEIGHTS_FILE).is_file()
        && fsutil::read_json::<Config>(&model.join(adl_data::model::CONFIG_FILE))
            .is_ok_and(|c| c.dataset_hash == hash)
}

/// Train on `data` into `model` with the request's training settings.
fn train(
    request: &LearningCurveRequest,
    data: &Path,
    model: &Path,
    name: &str,
    on_progress: &Progress,
) -> Result<()> {
    let train_request = TrainRequest {
        domain: request.domain.clone(),
        data: Some(data.to_path_buf()),
        out: Some(model.to_path_buf()),
        overrides: TrainOverrides {
            seed: request.train_seed,
            epochs: request.epochs,
            ensemble: request.ensemble,
            ..TrainOverrides::default()
        },
        split: None,
        own: None,
    };
    let phase = format!("{name}: train (epochs)");
    crate::train::train(&train_request, &mut |event| {
        if let TrainEvent::Epoch(r) = event {
            on_progress(&phase, r.epoch as u64, r.max_epochs as u64);
        }
    })
    .with_context(|| format!("{name}: train"))?;
    Ok(())
}

/// A budget's model measured on the held-out data set, its skills described by the domain.
struct HeldOut<'a> {
    scenes: &'a Path,
    data: &'a Path,
    dataset: &'a Dataset,
    model: &'a Path,
}

impl WithDomain for HeldOut<'_> {
    type Out = HeldOutMetrics;

    fn run<R: Registered>(self, entry: &R) -> Result<HeldOutMetrics> {
        let (domain, _) = entry.load(self.scenes)?;
        let predictor = load_model(self.model, &domain.feature_names())?;
        let skills = skill_descriptions(&domain, self.data)?;
        held_out_metrics(&predictor, self.dataset, skills.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_parse_print_and_refuse_what_is_not_one() {
        let b: BudgetSpec = "96x64x10".parse().unwrap();
        assert_eq!((b.n, b.m, b.trials, b.rollouts()), (96, 64, 10, 61_440));
        assert_eq!(b.to_string(), "96x64x10");
        let all = parse_budgets(DEFAULT_BUDGETS).unwrap();
        assert_eq!(all.len(), 11);
        assert_eq!(all.first().unwrap().rollouts(), 1_024);
        assert_eq!(all[6].rollouts(), 61_440);
        let mut sorted = all.clone();
        sorted.sort_by_key(BudgetSpec::order_key);
        assert_eq!(
            sorted.last(),
            all.get(6),
            "the largest is the uniform 96x64x10"
        );
        let a: BudgetSpec = "96x64x10@6144".parse().unwrap();
        assert_eq!(
            (a.n, a.trials, a.acquire, a.rollouts()),
            (96, 10, Some(6_144), 6_144)
        );
        assert_eq!(a.to_string(), "96x64x10@6144");
        // At equal rollouts the active budget comes first.
        let u: BudgetSpec = "96x64x1".parse().unwrap();
        assert!(a.order_key() < u.order_key());
        for bad in ["96x64x10@0", "96x64x10@61440", "96x64x10@x", "96x64x10@"] {
            assert!(parse_budgets(bad).is_err(), "{bad:?} parsed");
        }
        for bad in [
            "96x64",
            "96x64x10x2",
            "ax64x10",
            "96x0x10",
            "1x64x10",
            "96x64x0",
            "",
        ] {
            assert!(parse_budgets(bad).is_err(), "{bad:?} parsed");
        }
        assert!(parse_budgets("8x8x1,8x8x1").unwrap_err().contains("twice"));
    }
}

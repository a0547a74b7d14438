//! The figure's settings, resolved once: a [`FigureRequest`] (what the user gave; `None` takes
//! the default) becomes one [`FigureConfig`] (everything the run uses), checked, with messages
//! naming the command line's flags.
//!
//! Each default is defined in one place: a domain's own (levels, sequences, tasks, `--quick`,
//! directories) in its registry entry (`domains::FigureDefaults`), the ones every domain shares
//! here ([`COSTS`], [`POLICIES`], [`ORACLE_ROLLOUTS`], [`ORACLE_SCREEN`], [`SEED`]). The command
//! line's flags are `Option`s whose help shows these values; nothing else holds a copy.

use std::path::PathBuf;

use adl_domain::Shift;
use adl_eval::beliefs::UpdatePrior;
use adl_eval::evaluation::{EvaluationConfig, ORACLE, ORACLE_FULL, cost_sweep};
use adl_eval::figure::ChartKind;
use adl_eval::session::REPLAN;
use adl_planner::Costs;
use anyhow::{Context, Result, bail, ensure};

use crate::domains::{self, Defaults};
use crate::or_default;
use crate::slurm::ShardSpec;

/// The costs of the figure (`--costs`): the paper's, rob 10, hum 100, fail 100, demo 200.
pub const COSTS: Costs = Costs::PAPER;

/// The policies compared (`--policies`): ADL, its baselines, ADL re-planning after every
/// outcome and ADL planned on measured rates (the oracle).
pub const POLICIES: &[&str] = &["adl", "ad", "cba:0.5", "cba:0.2", "alm", REPLAN, ORACLE];

/// Rollouts per (skill, task) pair measuring the oracle's success rates (`--oracle-rollouts`;
/// the most a pair gets when screened).
pub const ORACLE_ROLLOUTS: usize = 20;

/// The oracle's screening rollouts per pair (`--oracle-screen`; 0: no screen).
pub const ORACLE_SCREEN: usize = 5;

/// The base seed (`--seed`).
pub const SEED: u64 = 1;

/// Costs as `--costs` takes them: `rob,hum,fail,demo` (`10,100,100,200`).
pub fn costs_flag(c: &Costs) -> String {
    format!("{},{},{},{}", c.rob, c.hum, c.fail, c.demo)
}

/// `figure`'s arguments; `None` takes the default (the domain's, or this module's).
#[derive(Clone, Debug)]
pub struct FigureRequest {
    /// The domain's name.
    pub domain: String,
    /// Numbers of pre-trained skills.
    pub pretrained: Option<Vec<usize>>,
    /// Task sequences averaged per point.
    pub sequences: Option<usize>,
    /// Tasks per sequence.
    pub tasks: Option<usize>,
    /// Costs (ignored by the cost study, which sets its own; default [`COSTS`]).
    pub costs: Option<Costs>,
    /// Policies to compare (default [`POLICIES`]).
    pub policies: Option<Vec<String>>,
    /// Rollouts per (skill, task) pair measuring the oracle's rates (at most, when screened;
    /// default [`ORACLE_ROLLOUTS`]).
    pub oracle_rollouts: Option<usize>,
    /// The oracle's screening rollouts per pair (0: no screen; default [`ORACLE_SCREEN`]).
    pub oracle_screen: Option<usize>,
    /// A small smoke run: the domain's quick levels, sequences, tasks and oracle rollouts
    /// (over the request's).
    pub quick: bool,
    /// The cost study instead of the figure.
    pub cost_sweep: bool,
    /// CBA thresholds to grid-search.
    pub cba_grid: Vec<f64>,
    /// Base seed (default [`SEED`]).
    pub seed: Option<u64>,
    /// The model directory.
    pub model: Option<PathBuf>,
    /// The domain's files.
    pub scenes: Option<PathBuf>,
    /// The output directory.
    pub out: Option<PathBuf>,
    /// The world differing from the one that trained the model, as the user wrote it
    /// (`key=value,...`: block insertion `noise` in m, `friction`; Lego `noise` in m); parsed
    /// into an [`adl_domain::Shift`] when resolved.
    pub shift: Option<String>,
    /// Worker threads (`None`: one per core); the results do not depend on it.
    pub threads: Option<usize>,
    /// The part of the sequences to evaluate: a shard writes `figure::SHARD_FILE` for
    /// `merge_figure` instead of the figure's files.
    pub shard: ShardSpec,
}

impl Default for FigureRequest {
    /// The default domain's figure, every setting its default.
    fn default() -> Self {
        FigureRequest {
            domain: domains::default_name().to_string(),
            pretrained: None,
            sequences: None,
            tasks: None,
            costs: None,
            policies: None,
            oracle_rollouts: None,
            oracle_screen: None,
            quick: false,
            cost_sweep: false,
            cba_grid: Vec::new(),
            seed: None,
            model: None,
            scenes: None,
            out: None,
            shift: None,
            threads: None,
            shard: ShardSpec::Whole,
        }
    }
}

/// A figure run, every setting resolved and checked.
#[derive(Clone, Debug)]
pub struct FigureConfig {
    /// The domain's defaults.
    pub domain: &'static Defaults,
    /// The evaluation (its `shard` this process's part, if it runs one).
    pub evaluation: EvaluationConfig,
    /// The cost settings evaluated: the cost study's, or the one of `evaluation.costs`.
    pub cost_settings: Vec<Costs>,
    /// Whether this is the cost study.
    pub cost_sweep: bool,
    /// The model directory.
    pub model: PathBuf,
    /// The domain's files.
    pub scenes: PathBuf,
    /// The output directory.
    pub out: PathBuf,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
}

impl FigureRequest {
    /// Every setting resolved (the request's, else the default) and checked; errors name the
    /// flags. Reads the model's `metrics.json` for the re-planning prior and, for
    /// `ShardSpec::FromSlurm`, the job array's environment.
    pub fn resolve(&self) -> Result<FigureConfig> {
        let d = domains::get(&self.domain)?;
        let f = &d.figure;
        let (levels, sequences, tasks, oracle_rollouts) = if self.quick {
            let q = &f.quick;
            (q.levels.to_vec(), q.sequences, q.tasks, q.oracle_rollouts)
        } else {
            (
                self.pretrained.clone().unwrap_or_else(|| f.levels.to_vec()),
                self.sequences.unwrap_or(f.sequences),
                self.tasks.unwrap_or(f.tasks),
                self.oracle_rollouts.unwrap_or(ORACLE_ROLLOUTS),
            )
        };
        let model = or_default(&self.model, d.model);
        let update = UpdatePrior::of_model(
            adl_data::model::spread(&model)?.as_ref(),
            adl_data::model::skill_offset_sd(&model)?,
        );
        let shift = self
            .shift
            .as_deref()
            .map(str::parse::<Shift>)
            .transpose()
            .context("--shift")?;
        let evaluation = EvaluationConfig {
            pretrained_levels: levels,
            sequences,
            n_tasks: tasks,
            costs: self.costs.unwrap_or(COSTS),
            policies: self
                .policies
                .clone()
                .unwrap_or_else(|| POLICIES.iter().map(|p| p.to_string()).collect()),
            oracle_rollouts,
            oracle_screen: self.oracle_screen.unwrap_or(ORACLE_SCREEN),
            cba_grid: self.cba_grid.clone(),
            seed: self.seed.unwrap_or(SEED),
            update,
            shift,
            shard: None,
        };
        if self.cost_sweep && f.chart != ChartKind::Lines {
            bail!(
                "--cost-sweep draws lines against the number of pre-trained skills; the {} figure is a bar plot at one level",
                d.name
            );
        }
        check(&evaluation)?;
        let cost_settings = if self.cost_sweep {
            cost_sweep()
        } else {
            vec![evaluation.costs]
        };
        Ok(FigureConfig {
            domain: d,
            evaluation: EvaluationConfig {
                shard: self.shard.resolve()?,
                ..evaluation
            },
            cost_settings,
            cost_sweep: self.cost_sweep,
            model,
            scenes: or_default(&self.scenes, d.scenes),
            out: or_default(&self.out, d.figure_out),
            threads: self.threads,
        })
    }
}

/// The checks of an evaluation's settings, naming the flags that set them.
fn check(e: &EvaluationConfig) -> Result<()> {
    ensure!(e.sequences > 0, "--sequences must be at least 1");
    ensure!(e.n_tasks > 0, "--tasks must be at least 1");
    ensure!(
        !e.pretrained_levels.is_empty(),
        "--pretrained needs at least one level"
    );
    for &theta in &e.cba_grid {
        ensure!(
            (0.0..=1.0).contains(&theta),
            "--cba-grid: {theta} is not a threshold in [0, 1]"
        );
    }
    let with_oracle = e.policies.iter().any(|p| p == ORACLE || p == ORACLE_FULL);
    ensure!(
        !with_oracle || e.oracle_rollouts > 0,
        "--oracle-rollouts must be at least 1"
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    fn request(domain: &str) -> FigureRequest {
        let d = domains::get(domain).unwrap();
        FigureRequest {
            domain: domain.into(),
            model: Some(root().join(d.model)),
            ..FigureRequest::default()
        }
    }

    #[test]
    fn a_request_without_settings_takes_the_domains_and_the_shared_defaults() {
        let c = request("block-insertion").resolve().unwrap();
        let e = &c.evaluation;
        assert_eq!(e.pretrained_levels, [0, 2, 4, 6, 8, 10]);
        assert_eq!((e.sequences, e.n_tasks), (60, 20));
        assert_eq!(e.costs, Costs::PAPER);
        assert_eq!(costs_flag(&e.costs), "10,100,100,200");
        assert_eq!(
            e.policies,
            [
                "adl",
                "ad",
                "cba:0.5",
                "cba:0.2",
                "alm",
                "adl-replan",
                "adl-oracle"
            ]
        );
        assert_eq!((e.oracle_rollouts, e.oracle_screen, e.seed), (20, 5, 1));
        assert_eq!((e.shift.as_ref(), e.shard), (None, None));
        assert_eq!(c.cost_settings, [Costs::PAPER]);
        assert_eq!(c.out, PathBuf::from("out/figure"));
        let lego = request("lego").resolve().unwrap();
        assert_eq!(lego.evaluation.pretrained_levels, [0]);
        assert_eq!(
            (lego.evaluation.sequences, lego.evaluation.n_tasks),
            (10, 10)
        );
    }

    #[test]
    fn quick_overrides_the_request_and_given_settings_are_kept() {
        let quick = FigureRequest {
            quick: true,
            sequences: Some(9),
            oracle_rollouts: Some(30),
            seed: Some(4),
            shift: Some("noise=0.0045".into()),
            ..request("block-insertion")
        }
        .resolve()
        .unwrap();
        let e = &quick.evaluation;
        assert_eq!(
            (
                e.pretrained_levels.as_slice(),
                e.sequences,
                e.n_tasks,
                e.oracle_rollouts
            ),
            (&[0, 3][..], 2, 6, 4)
        );
        assert_eq!(e.seed, 4);
        let shift = e.shift.as_ref().unwrap();
        assert_eq!(shift.to_string(), "noise=0.0045");
        assert_eq!(shift.pairs(), [("noise".to_string(), 0.0045)]);
        let sweep = FigureRequest {
            cost_sweep: true,
            ..request("block-insertion")
        }
        .resolve()
        .unwrap();
        assert_eq!(sweep.cost_settings, cost_sweep());
    }

    #[test]
    fn bad_settings_are_one_line_errors_naming_the_flag() {
        let err = |r: FigureRequest| format!("{:#}", r.resolve().unwrap_err());
        let bi = || request("block-insertion");
        assert_eq!(
            err(FigureRequest {
                sequences: Some(0),
                ..bi()
            }),
            "--sequences must be at least 1"
        );
        assert_eq!(
            err(FigureRequest {
                tasks: Some(0),
                ..bi()
            }),
            "--tasks must be at least 1"
        );
        assert_eq!(
            err(FigureRequest {
                pretrained: Some(vec![]),
                ..bi()
            }),
            "--pretrained needs at least one level"
        );
        assert_eq!(
            err(FigureRequest {
                cba_grid: vec![0.5, 1.5],
                ..bi()
            }),
            "--cba-grid: 1.5 is not a threshold in [0, 1]"
        );
        assert_eq!(
            err(FigureRequest {
                oracle_rollouts: Some(0),
                ..bi()
            }),
            "--oracle-rollouts must be at least 1"
        );
        // Without an oracle among the policies, no rollouts are needed.
        FigureRequest {
            oracle_rollouts: Some(0),
            policies: Some(vec!["adl".into()]),
            ..bi()
        }
        .resolve()
        .unwrap();
        assert_eq!(
            err(FigureRequest {
                shift: Some("noise".into()),
                ..bi()
            }),
            "--shift: \"noise\" is not key=value (e.g. noise=0.0045)"
        );
        assert_eq!(
            err(FigureRequest {
                shift: Some("noise=-1".into()),
                ..bi()
            }),
            "--shift: \"-1\" is not a finite number >= 0"
        );
        assert_eq!(
            err(FigureRequest {
                cost_sweep: true,
                ..request("lego")
            }),
            "--cost-sweep draws lines against the number of pre-trained skills; the lego figure is a bar plot at one level"
        );
        assert_eq!(
            err(FigureRequest {
                domain: "chess".into(),
                ..bi()
            }),
            "unknown domain \"chess\" (expected block-insertion or lego)"
        );
    }
}

//! `sim-report` (learn skills on sampled tasks, run every skill on every task, summarise, and
//! draw the transfer heatmap and one rollout) and `bench-sim` (rollout timings): each runs the
//! hook of the named domain that has one (`sim_hooks`; block insertion's), and `sim-report`
//! writes its files.

use std::path::{Path, PathBuf};

use adl_data::fsutil::write_json;
use adl_domain::Progress;
use adl_sim::report::BenchResult;
use anyhow::{Context, Result, bail};

use crate::domains::{self, Registered, WithDomain, hook};
use crate::or_default;
pub use crate::sim_hooks::{
    BenchSimHook, BenchSimRequest, SimReportHook, SimReportOutput, SimRequest,
};

/// `sim-report`'s arguments.
#[derive(Clone, Debug)]
pub struct SimReportRequest {
    /// The domain's name.
    pub domain: String,
    /// Tasks, trials, seed.
    pub sim: SimRequest,
    /// The domain's files (default: the domain's).
    pub scenes: Option<PathBuf>,
    /// Where the report and its pictures go.
    pub out: PathBuf,
}

/// Run `sim-report`: compute the report, then write `report.json`, the heatmap and the rollout
/// picture into `out`; `on_progress` hears of every learned skill and evaluated pair.
pub fn sim_report(request: &SimReportRequest, on_progress: &Progress) -> Result<SimReportOutput> {
    if request.sim.tasks < 2 {
        bail!("--tasks must be at least 2");
    }
    if request.sim.trials == 0 {
        bail!("--trials must be at least 1");
    }
    let d = domains::get(&request.domain)?;
    let scenes = or_default(&request.scenes, d.scenes);
    let output = domains::with(
        d.name,
        Report {
            scenes: &scenes,
            request: &request.sim,
            on_progress,
        },
    )?;
    let out = &request.out;
    adl_eval::figure::write_chart(&out.join("heatmap"), &output.heatmap)?;
    if let Some(rollout) = &output.rollout {
        adl_eval::figure::write_chart(&out.join("rollout"), rollout)?;
    }
    write_json(&out.join("report.json"), &output.report)?;
    Ok(output)
}

/// Run `bench-sim` on the domain.
pub fn bench_sim(
    domain: &str,
    scenes: Option<PathBuf>,
    request: &BenchSimRequest,
) -> Result<BenchResult> {
    if request.rollouts == 0 {
        bail!("--rollouts must be at least 1");
    }
    let d = domains::get(domain)?;
    domains::with(
        d.name,
        Bench {
            scenes: &or_default(&scenes, d.scenes),
            request,
        },
    )
}

/// `sim-report`'s body: the domain's report hook on the domain built from `scenes`.
struct Report<'a> {
    scenes: &'a Path,
    request: &'a SimRequest,
    on_progress: &'a Progress<'a>,
}

impl WithDomain for Report<'_> {
    type Out = SimReportOutput;

    fn run<R: Registered>(self, entry: &R) -> Result<SimReportOutput> {
        let report = hook::<SimReportHook<R::D>, R>(entry).with_context(|| {
            format!(
                "the {} domain has no simulator report (sim-report and bench-sim run {})",
                entry.defaults().name,
                having(Has::Report)
            )
        })?;
        (report.run)(&entry.load(self.scenes)?.0, self.request, self.on_progress)
    }
}

/// `bench-sim`'s body: the domain's benchmark hook on the domain built from `scenes`.
struct Bench<'a> {
    scenes: &'a Path,
    request: &'a BenchSimRequest,
}

impl WithDomain for Bench<'_> {
    type Out = BenchResult;

    fn run<R: Registered>(self, entry: &R) -> Result<BenchResult> {
        let bench = hook::<BenchSimHook<R::D>, R>(entry).with_context(|| {
            format!(
                "the {} domain has no rollout benchmark (bench-sim runs {})",
                entry.defaults().name,
                having(Has::Bench)
            )
        })?;
        (bench.run)(&entry.load(self.scenes)?.0, self.request)
    }
}

/// One of this module's hooks, asked of every entry by [`having`].
#[derive(Clone, Copy)]
enum Has {
    Report,
    Bench,
}

impl WithDomain for Has {
    /// The entry's name when it has the hook.
    type Out = Option<&'static str>;

    fn run<R: Registered>(self, entry: &R) -> Result<Option<&'static str>> {
        let has = match self {
            Has::Report => hook::<SimReportHook<R::D>, R>(entry).is_some(),
            Has::Bench => hook::<BenchSimHook<R::D>, R>(entry).is_some(),
        };
        Ok(has.then_some(entry.defaults().name))
    }
}

/// The domains that have the hook, for the error of one that has not (`block-insertion`).
fn having(has: Has) -> String {
    let names: Vec<&str> = domains::each(has)
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect();
    names.join(" or ")
}

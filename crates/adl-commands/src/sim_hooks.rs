//! The simulator report and the rollout benchmark as optional hooks of a domain: what
//! `sim-report` and `bench-sim` ask of a domain ([`SimRequest`], [`BenchSimRequest`]), what they
//! get back ([`SimReportOutput`], adl-sim's `BenchResult`), the hook types a registry entry may
//! hold ([`SimReportHook`], [`BenchSimHook`]; `domains::Registered::hooks`) and block
//! insertion's ([`BLOCK_INSERTION_REPORT`]: adl-sim's report with its transfer heatmap and the
//! shown rollout from above; [`BLOCK_INSERTION_BENCH`]: adl-sim's benchmark).
//!
//! The hooks' types name adl-sim's report types, so they live here and not in the registry:
//! the registry holds them as `Any` values and names no domain crate's type; the commands in
//! `sim_report` look them up by type. This module imports nothing of the crate (a leaf), so
//! neither the registry nor the commands form a cycle through it.

use adl_domain::Progress;
use adl_figures::{Chart, Group, Heatmap, Rect, TopDown};
use adl_sim::BlockInsertion;
use adl_sim::report::{
    BenchResult, SimReport, compute, family_order, shown_rollout, success_by_family,
};
use anyhow::Result;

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

/// A computed simulator report and its pictures.
#[derive(Clone, Debug)]
pub struct SimReportOutput {
    /// The report (`report.json`).
    pub report: SimReport,
    /// The transfer heatmap (`heatmap.svg`, `heatmap.png`).
    pub heatmap: Chart,
    /// The shown rollout from above (`rollout.svg`, `rollout.png`), when it could be recorded.
    pub rollout: Option<Chart>,
}

/// The hook of a domain `D` with a simulator report (`sim-report`).
pub struct SimReportHook<D> {
    /// The report on the domain, with its pictures; `on_progress` hears of every learned skill
    /// and evaluated pair.
    pub run: fn(&D, &SimRequest, &Progress) -> Result<SimReportOutput>,
}

/// The hook of a domain `D` with a rollout benchmark (`bench-sim`).
pub struct BenchSimHook<D> {
    /// Time the domain's rollouts and learn calls (on the calling thread).
    pub run: fn(&D, &BenchSimRequest) -> Result<BenchResult>,
}

/// Block insertion's simulator report.
pub static BLOCK_INSERTION_REPORT: SimReportHook<BlockInsertion> = SimReportHook {
    run: block_insertion_report,
};

/// Block insertion's rollout benchmark.
pub static BLOCK_INSERTION_BENCH: BenchSimHook<BlockInsertion> = BenchSimHook {
    run: |domain, request| {
        Ok(adl_sim::report::bench(
            domain,
            request.rollouts,
            request.learns,
            request.seed,
        )?)
    },
};

/// The block-insertion report with its heatmap and rollout picture.
fn block_insertion_report(
    domain: &adl_sim::BlockInsertion,
    request: &SimRequest,
    on_progress: &Progress,
) -> Result<SimReportOutput> {
    let report = compute(
        domain,
        request.tasks,
        request.trials,
        request.seed,
        on_progress,
    );
    let heatmap = heatmap(&report);
    let rollout = shown_rollout(domain, &report).map(|(task, r)| top_down(domain, &task, &r));
    Ok(SimReportOutput {
        report,
        heatmap,
        rollout,
    })
}

/// The success of each skill (rows) on each task (columns), both ordered by family, families
/// separated by lines.
fn heatmap(report: &SimReport) -> Chart {
    let order = family_order(report);
    let mut groups: Vec<Group> = Vec::new();
    for &k in &order {
        let family = &report.tasks[k].family;
        match groups.last_mut() {
            Some(g) if &g.name == family => g.len += 1,
            _ => groups.push(Group {
                name: family.clone(),
                len: 1,
            }),
        }
    }
    Chart::Heatmap(Heatmap {
        cell: 12,
        title: format!(
            "success of each skill on each task ({} trials per pair)",
            report.summary.trials
        ),
        x_label: "task (ordered by family)".into(),
        y_label: "skill, by the task it was learned on".into(),
        scale_label: "success rate".into(),
        values: success_by_family(report),
        groups,
    })
}

/// The rollout seen from above: board, walls, slot and estimate, path, waypoints, footprint.
fn top_down(domain: &adl_sim::BlockInsertion, task: &adl_sim::Task, r: &adl_sim::Rollout) -> Chart {
    let scene = domain.scene_of(task);
    let square = |c: [f64; 2], half: f64| Rect {
        x: c[0],
        z: c[1],
        half_x: half,
        half_z: half,
    };
    let xz = |p: &[f64; 3]| (p[0], p[2]);
    Chart::TopDown(TopDown {
        width: 640,
        title: task.id.clone(),
        board_m: scene.spec.board_size,
        walls: scene
            .spec
            .walls
            .iter()
            .map(|w| Rect {
                x: w.center[0],
                z: w.center[1],
                half_x: w.size[0] / 2.0,
                half_z: w.size[1] / 2.0,
            })
            .collect(),
        slot: square(r.slot, adl_sim::scene::SLOT_HALF),
        estimate: square(r.estimate, adl_sim::scene::SLOT_HALF),
        path: r.trajectory.iter().flatten().map(xz).collect(),
        footprint: r
            .trajectory
            .as_ref()
            .and_then(|t| t.last())
            .map(|p| square([p[0], p[2]], adl_sim::scene::BLOCK_HALF)),
        waypoint_ends: r.waypoint_ends.iter().map(xz).collect(),
        targets: r.targets.iter().map(xz).collect(),
        success: r.success,
    })
}

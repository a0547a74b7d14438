//! `adl sim-report` (learn skills on sampled tasks, run every skill on every task, summarise,
//! draw the transfer heatmap and a rollout) and `adl bench-sim` (rollout and learn-call timings
//! on one thread): flags in, `adl_commands::sim_report` called, the summary printed.

use std::path::PathBuf;

use adl_commands::sim_report::{BenchSimRequest, SimReportRequest, SimRequest};
use anyhow::{Context, Result};

use crate::flags::{DomainArg, per_domain};
use crate::progress::Phases;

/// Arguments of `adl sim-report`.
#[derive(clap::Args)]
pub struct Args {
    /// Number of tasks sampled from the task distribution D.
    #[arg(long, default_value_t = 40)]
    tasks: usize,
    /// Trials (noise draws) per (skill, task) pair.
    #[arg(long, default_value_t = 20)]
    trials: usize,
    /// Base seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    json: bool,
    /// The domain (sim-report runs block-insertion).
    #[command(flatten)]
    domain: DomainArg,
    /// Directory of the domain's files (*.toml).
    #[arg(long, help = format!("Directory of the domain's files (*.toml) {}", per_domain(|d| d.scenes.into())))]
    scenes: Option<PathBuf>,
    /// Output directory for report.json and the heatmap and rollout pictures (SVG and PNG).
    #[arg(long, default_value = "out/sim-report")]
    out: PathBuf,
}

/// Arguments of `adl bench-sim`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Rollouts to time (learned skills on their tasks and the naive skill, alternately).
    #[arg(long, default_value_t = 200)]
    rollouts: usize,
    /// Learn calls to time.
    #[arg(long, default_value_t = 6)]
    learns: usize,
    /// Base seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The domain (bench-sim runs block-insertion).
    #[command(flatten)]
    domain: DomainArg,
    /// Directory of the domain's files (*.toml).
    #[arg(long, help = format!("Directory of the domain's files (*.toml) {}", per_domain(|d| d.scenes.into())))]
    scenes: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Also write the timed rollouts (settings, block, each task's static boxes, skills,
    /// estimate errors and outcomes) to this JSON file, for a peer simulator (`cargo xtask
    /// bench sim --mujoco`).
    #[arg(long)]
    workload: Option<PathBuf>,
}

/// Run `adl sim-report`.
pub fn run(args: Args) -> Result<()> {
    let request = SimReportRequest {
        domain: args.domain.name.clone(),
        sim: SimRequest {
            tasks: args.tasks,
            trials: args.trials,
            seed: args.seed,
        },
        scenes: args.scenes.clone(),
        out: args.out.clone(),
    };
    let bars = Phases::new("");
    let output = adl_commands::sim_report::sim_report(&request, &|phase, done, total| {
        bars.report(phase, done, total)
    });
    bars.finish();
    let report = output?.report;
    let s = &report.summary;
    if args.json {
        println!(
            "{}",
            serde_json::to_string(s).context("cannot serialize the summary")?
        );
    } else {
        println!(
            "{:<22} {:<12} {:>6} {:>6}",
            "task", "family", "own", "naive"
        );
        for t in &report.tasks {
            println!(
                "{:<22} {:<12} {:>6.2} {:>6.2}",
                t.id, t.family, t.own_success, t.naive_success
            );
        }
        println!();
        println!(
            "tasks                   {} ({} distinct), {} trials per pair, seed {}",
            s.tasks, s.distinct_tasks, s.trials, s.seed
        );
        println!("naive_success           {:.3}", s.naive_success);
        println!(
            "own_task_success        {:.3} (wall within reach: {:.3} over {}, open: {:.3} over {})",
            s.own_task_success,
            s.own_task_success_wall,
            s.wall_tasks,
            s.own_task_success_open,
            s.open_tasks
        );
        println!("transfer_high_fraction  {:.3}", s.transfer_high_fraction);
        println!("transfer_zero_fraction  {:.3}", s.transfer_zero_fraction);
        println!("transfer_graded_fraction {:.3}", s.transfer_graded_fraction);
        println!();
        println!(
            "cross-task success by L-infinity feature distance (mm): all skills | localising skills"
        );
        for (b, l) in s
            .success_by_distance
            .iter()
            .zip(&s.success_by_distance_localising)
        {
            let to = b
                .to_m
                .map_or("inf".to_string(), |v| format!("{:.0}", v * 1000.0));
            println!(
                "  [{:>2.0}, {:>3})  {:>5} pairs  mean {:.3} | {:>5} pairs  mean {:.3}",
                b.from_m * 1000.0,
                to,
                b.pairs,
                b.mean_success,
                l.pairs,
                l.mean_success
            );
        }
        let st = &s.settings;
        println!(
            "settings: lock_rotations {}, stiffness {}/{} N/m, wrist {}/{} N m/rad, hand inertia {} kg m^2",
            st.lock_rotations,
            st.stiffness_stiff,
            st.stiffness_soft,
            st.rot_stiffness_stiff,
            st.rot_stiffness_soft,
            st.hand_inertia
        );
        println!("rollout_ms_median       {:.2}", s.rollout_ms_median);
        println!("steps_per_second        {:.0}", s.steps_per_second);
        println!("learn_ms_median         {:.0}", s.learn_ms_median);
        println!("wrote {}", args.out.display());
    }
    Ok(())
}

/// Run `adl bench-sim`: on a one-thread rayon pool, time rollouts and learn calls.
pub fn bench(args: BenchArgs) -> Result<()> {
    let b = adl_commands::sim_report::bench_sim(
        &args.domain.name,
        args.scenes.clone(),
        &BenchSimRequest {
            rollouts: args.rollouts,
            learns: args.learns,
            seed: args.seed,
        },
    )?;
    if let Some(path) = &args.workload {
        adl_data::fsutil::write_json(path, &b.workload)?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&b).context("cannot serialize the result")?
        );
    } else {
        println!("rollouts            {} (1 thread)", b.rollouts);
        println!("successes           {}", b.successes);
        println!("steps               {}", b.steps);
        println!("rollout_ms_median   {:.3}", b.rollout_ms_median);
        println!("steps_per_second    {:.0}", b.steps_per_second);
        println!(
            "learn_ms_median     {:.0} ({} calls)",
            b.learn_ms_median, b.learn_calls
        );
    }
    Ok(())
}

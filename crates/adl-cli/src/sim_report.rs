//! `adl sim-report` (learn skills on sampled block-insertion tasks, run every skill on every
//! task, summarise) and `adl bench-sim` (rollout and learn-call timings on one thread).

use std::path::PathBuf;

use adl_pipeline::scenes::load_scenes;
use adl_pipeline::sim_report::{compute, write_outputs};
use adl_sim::BlockInsertion;
use anyhow::{Context, Result, bail};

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
    /// Directory of scene files (*.toml).
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// Output directory for heatmap.png, rollout.png and report.json.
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
    /// Directory of scene files (*.toml).
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Run `adl sim-report`.
pub fn run(args: Args) -> Result<()> {
    if args.tasks < 2 {
        bail!("--tasks must be at least 2");
    }
    if args.trials == 0 {
        bail!("--trials must be at least 1");
    }
    let domain = BlockInsertion::new(load_scenes(&args.scenes)?)?;
    let report = compute(&domain, args.tasks, args.trials, args.seed, true);
    write_outputs(&domain, &report, &args.out)?;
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
    let domain = BlockInsertion::new(load_scenes(&args.scenes)?)?;
    let b = adl_pipeline::sim_report::bench(&domain, args.rollouts, args.learns, args.seed)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&b).context("cannot serialize the result")?
        );
    } else {
        println!("rollouts            {} (1 thread)", b.rollouts);
        println!("rollout_ms_median   {:.3}", b.rollout_ms_median);
        println!("steps_per_second    {:.0}", b.steps_per_second);
        println!(
            "learn_ms_median     {:.0} ({} calls)",
            b.learn_ms_median, b.learn_calls
        );
    }
    Ok(())
}

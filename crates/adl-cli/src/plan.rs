//! `adl plan` (plan a task sequence from a problem file) and `adl bench-plan` (solve times of
//! the ADL MIP and of the exact search on seeded random instances).
//!
//! The problem file format is documented in `adl_planner::problem` (example:
//! `scenes/example-problem.json`).

use std::path::PathBuf;

use adl_domain::{Domain, derive_seed};
use adl_pipeline::plan_tasks::{learn_library, plan_tasks, read_library};
use adl_planner::generate::clustered_with;
use adl_planner::{
    Action, EXACT_MAX_TASKS, Plan, Policy, Problem, SolveStatus, SolverOptions, exact_search, plan,
    solve_adl,
};
use anyhow::{Context, bail};

/// Arguments of `adl plan`: one source of tasks (a problem file, or the domain's tasks, which
/// the precondition model turns into a problem).
#[derive(clap::Args)]
#[command(group(
    clap::ArgGroup::new("source")
        .required(true)
        .args(["problem", "tasks", "tasks_file", "sample"])
))]
pub struct Args {
    /// Problem file (JSON): {"costs": {"rob", "hum", "fail", "demo"}, "tasks": [{"id",
    /// "rho_pre", "costs"?}], "transfer": n x n}; see scenes/example-problem.json
    #[arg(long)]
    pub problem: Option<PathBuf>,
    /// Block-insertion task ids in order, comma-separated (an id `<scene>@<x>,<z>` holds a comma
    /// itself: a part without `@` continues the previous id), e.g.
    /// env2@0.0734,-0.0412,env1@-0.0300,0.0250
    #[arg(long)]
    pub tasks: Option<String>,
    /// JSON file with a list of task ids, in order
    #[arg(long)]
    pub tasks_file: Option<PathBuf>,
    /// Draw a sequence of N tasks from the task distribution D (with --seed)
    #[arg(long)]
    pub sample: Option<usize>,
    /// Seed of --sample and of the skills --save-library learns
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Tasks whose learned skills form the robot's library (ids as for --tasks) [default: none]
    #[arg(long, conflicts_with = "library")]
    pub pretrained: Option<String>,
    /// Library file of skills saved earlier (JSON list of {"train_task", "skill"}, e.g. a gen-data
    /// skills.json or a file written by --save-library)
    #[arg(long)]
    pub library: Option<PathBuf>,
    /// Learn the --pretrained skills (seeded by --seed) and save them as a library file (the
    /// plan itself needs only the tasks' features)
    #[arg(long, requires = "pretrained")]
    pub save_library: Option<PathBuf>,
    /// Precondition model directory
    #[arg(long, default_value = "models/precond")]
    pub model: PathBuf,
    /// Directory of scene files (`*.toml`)
    #[arg(long, default_value = "scenes")]
    pub scenes: PathBuf,
    /// Costs rob,hum,fail,demo of every task (the paper's 10,100,100,200)
    #[arg(long, default_value = "10,100,100,200")]
    pub costs: String,
    /// Write the problem the model produced to this file (`--problem FILE` replans it exactly)
    #[arg(long)]
    pub emit_problem: Option<PathBuf>,
    /// adl | ad | cba:THETA | alm | delegate | exact | all
    #[arg(long, default_value = "adl")]
    pub policy: String,
    /// Print JSON (one plan object, or a list of them for `all`) instead of a table
    #[arg(long)]
    pub json: bool,
    /// HiGHS time limit in seconds (adl only; the best plan found so far is reported)
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// HiGHS relative MIP gap at which to stop (adl only; 0 = prove optimality)
    #[arg(long, default_value_t = 0.0)]
    pub gap: f64,
}

/// Arguments of `adl bench-plan`.
///
/// Instances: `adl_planner::generate::clustered(n, seed)`: costs rob 10, hum 100, fail 100,
/// demo 200; ceil(n/P) clusters (P = --tasks-per-cluster, default 10), each task in a uniform cluster
/// with a parameter u ~ U(0,1);
/// rho_pre ~ U(0, 0.6); T[j][i] = 0.95 exp(-|u_i - u_j| / 0.3) within a cluster, else U(0, 0.1).
#[derive(clap::Args)]
#[command(after_help = GENERATOR)]
pub struct BenchArgs {
    /// Numbers of tasks for the ADL MIP
    #[arg(long, value_delimiter = ',', default_value = "20,100,500,1000")]
    pub sizes: Vec<usize>,
    /// Numbers of tasks for the exact search (and the MIP, for comparison); at most 20
    #[arg(long, value_delimiter = ',', default_value = "4,8,12,16,18,20")]
    pub exact_sizes: Vec<usize>,
    /// Seeded instances per size (seeds seed, seed+1, ...)
    #[arg(long, default_value_t = 5)]
    pub instances: u64,
    /// First seed
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// HiGHS time limit per solve, in seconds
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
    /// Mean tasks per cluster of the generator (larger: more transfer, harder MIP)
    #[arg(long, default_value_t = 10)]
    pub tasks_per_cluster: usize,
}

const GENERATOR: &str = "Instances (adl_planner::generate::clustered): costs rob 10, hum 100, \
fail 100, demo 200; ceil(n/P) clusters (P = --tasks-per-cluster, default 10), each task in a uniform cluster \
with parameter u ~ U(0,1); \
rho_pre ~ U(0, 0.6); T[j][i] = 0.95 exp(-|u_i - u_j|/0.3) within a cluster, else U(0, 0.1). \
HiGHS with 1 thread, seed 0, mip_rel_gap 0. Rows: adl = the MIP (vars = 2n binaries plus the \
assignment variables kept after pruning); exact = branch and bound over learn sets (nodes \
visited); 2^n = the same search without pruning (all 2^n learn sets). Status: optimal count for \
adl, agreement with adl's cost for the searches.";

/// Split a list of task ids at commas, keeping the comma inside `<scene>@<x>,<z>`: a part
/// without `@` continues the previous id.
fn split_ids(text: &str) -> Vec<String> {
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

/// The problem file, or the domain's tasks with the library and the model that turn them into a
/// problem; learns and saves the library first when --save-library asks for it.
fn source_problem(args: &Args) -> anyhow::Result<SourcePlan> {
    if let Some(path) = &args.problem {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {name}"))?;
        let problem = Problem::from_json_str(&text).with_context(|| name.clone())?;
        return Ok(SourcePlan::Problem(problem));
    }
    let (domain, _) = adl_pipeline::domains::block_insertion(&args.scenes)?;
    let ids: Vec<String> = if let Some(list) = &args.tasks {
        split_ids(list)
    } else if let Some(file) = &args.tasks_file {
        adl_pipeline::fsutil::read_json::<Vec<String>>(file)
            .with_context(|| format!("{} must hold a JSON list of task ids", file.display()))?
    } else {
        let n = args.sample.unwrap_or(0);
        (0..n)
            .map(|k| domain.task_id(&domain.sample_task(derive_seed(args.seed, &[0x5a, k as u64]))))
            .collect()
    };
    if ids.is_empty() {
        bail!("no tasks to plan (--tasks, --tasks-file or --sample gave none)");
    }
    let tasks = adl_pipeline::domains::block_insertion_tasks(&domain, &ids)?;
    let library_ids: Vec<String> = match (&args.pretrained, &args.library) {
        (Some(list), _) => split_ids(list),
        (None, Some(file)) => read_library::<adl_sim::Skill>(file)?
            .into_iter()
            .map(|e| e.train_task)
            .collect(),
        (None, None) => Vec::new(),
    };
    let library = adl_pipeline::domains::block_insertion_tasks(&domain, &library_ids)
        .context("in the library")?;
    let model = adl_pipeline::train::load_model(&args.model, &domain.feature_names())?;
    if let Some(path) = &args.save_library {
        let skills = learn_library(&domain, &library, args.seed);
        adl_pipeline::fsutil::write_json(path, &skills)?;
        eprintln!("wrote {} ({} skills)", path.display(), skills.len());
    }
    Ok(SourcePlan::Tasks {
        domain: Box::new(domain),
        model: Box::new(model),
        tasks,
        library,
    })
}

/// Where the problem comes from.
enum SourcePlan {
    /// A problem file.
    Problem(Problem),
    /// The domain's tasks, with the library and the model that fill the tables.
    Tasks {
        domain: Box<adl_sim::BlockInsertion>,
        model: Box<adl_precond::Predictor>,
        tasks: Vec<adl_sim::Task>,
        library: Vec<adl_sim::Task>,
    },
}

/// `adl plan`: read and validate the problem (or make it from the domain's tasks with the
/// model), plan with one policy or `all`, print.
pub fn run(args: Args) -> anyhow::Result<()> {
    let source = source_problem(&args)?;
    let n = match &source {
        SourcePlan::Problem(p) => p.n(),
        SourcePlan::Tasks { tasks, .. } => tasks.len(),
    };
    let policies = if args.policy == "all" {
        Policy::all(n)
    } else {
        vec![args.policy.parse::<Policy>()?]
    };
    if !(args.gap.is_finite() && args.gap >= 0.0) {
        bail!("--gap: {} is not a non-negative number", args.gap);
    }
    if let Some(t) = args.time_limit
        && !(t.is_finite() && t >= 0.0)
    {
        bail!("--time-limit: {t} is not a non-negative number of seconds");
    }
    let options = SolverOptions {
        time_limit_s: args.time_limit,
        mip_rel_gap: args.gap,
        ..SolverOptions::default()
    };
    let (problem, plans) = match source {
        SourcePlan::Problem(problem) => {
            let plans = policies
                .iter()
                .map(|policy| plan(&problem, policy, &options))
                .collect::<Result<Vec<Plan>, _>>()?;
            (problem, plans)
        }
        SourcePlan::Tasks {
            domain,
            model,
            tasks,
            library,
        } => {
            let costs = crate::figure::parse_costs(&args.costs)?;
            let r = plan_tasks(
                domain.as_ref(),
                model.as_ref(),
                &tasks,
                &library,
                &costs,
                &policies,
                &options,
            )?;
            if !args.json {
                let library = match r.library.len() {
                    0 => "empty".to_string(),
                    k @ 1..=8 => format!("{k} skills, learned on {}", r.library.join(" ")),
                    k => format!("{k} skills"),
                };
                println!("{} tasks; library: {library}", tasks.len());
            }
            (r.problem, r.plans)
        }
    };
    if let Some(path) = &args.emit_problem {
        adl_pipeline::fsutil::write_json(path, &problem)?;
        if !args.json {
            println!("wrote {}", path.display());
        }
    }
    if args.json {
        let text = if args.policy == "all" {
            serde_json::to_string_pretty(&plans)?
        } else {
            serde_json::to_string_pretty(&plans[0])?
        };
        println!("{text}");
    } else if args.policy == "all" {
        print_comparison(&plans);
    } else {
        print_plan(&plans[0]);
    }
    Ok(())
}

/// A relative gap as a percentage, `-` when there is none.
fn fmt_gap(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |g| format!("{:.3}%", 100.0 * g))
}

fn counts(plan: &Plan) -> [usize; 3] {
    let count = |a| plan.decisions.iter().filter(|d| d.action == a).count();
    [
        count(Action::Learn),
        count(Action::Delegate),
        count(Action::Act),
    ]
}

fn print_plan(plan: &Plan) {
    println!(
        "policy {}: expected cost {:.2}, status {}, bound {}, gap {}, {:.1} ms",
        plan.policy,
        plan.expected_cost,
        plan.status.as_str(),
        plan.bound.map_or("-".to_string(), |b| format!("{b:.2}")),
        fmt_gap(plan.gap),
        plan.solve_ms
    );
    let width = plan
        .decisions
        .iter()
        .map(|d| d.task.len())
        .max()
        .unwrap_or(4)
        .max(4);
    let skill_width = plan
        .decisions
        .iter()
        .filter_map(|d| d.skill.as_ref().map(String::len))
        .max()
        .unwrap_or(0)
        .max(5);
    println!(
        "{:<width$}  {:<8}  {:<skill_width$}  {:>7}  {:>13}",
        "task", "action", "skill", "success", "expected cost"
    );
    for d in &plan.decisions {
        println!(
            "{:<width$}  {:<8}  {:<skill_width$}  {:>7}  {:>13.2}",
            d.task,
            d.action.as_str(),
            d.skill.as_deref().unwrap_or("-"),
            d.success.map_or("-".to_string(), |p| format!("{p:.3}")),
            d.expected_cost
        );
    }
    let [learn, delegate, act] = counts(plan);
    println!(
        "total: {learn} learn, {delegate} delegate, {act} act; expected cost {:.2}",
        plan.expected_cost
    );
}

fn print_comparison(plans: &[Plan]) {
    println!(
        "{:<15}  {:>13}  {:>5}  {:>8}  {:>5}  {:<10}  {:>9}  {:>9}",
        "policy", "expected cost", "learn", "delegate", "act", "status", "gap", "ms"
    );
    for plan in plans {
        let [learn, delegate, act] = counts(plan);
        println!(
            "{:<15}  {:>13.2}  {:>5}  {:>8}  {:>5}  {:<10}  {:>9}  {:>9.2}",
            adl_pipeline::evaluation::display_name(&plan.policy),
            plan.expected_cost,
            learn,
            delegate,
            act,
            plan.status.as_str(),
            fmt_gap(plan.gap),
            plan.solve_ms
        );
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// `adl bench-plan`: median solve times of the ADL MIP and the exact search.
pub fn bench(args: BenchArgs) -> anyhow::Result<()> {
    if args.tasks_per_cluster == 0 {
        bail!("--tasks-per-cluster: must be at least 1");
    }
    if args.instances == 0 {
        bail!("--instances: must be at least 1");
    }
    if let Some(&n) = args.exact_sizes.iter().find(|&&n| n > EXACT_MAX_TASKS) {
        bail!("--exact-sizes: {n} is above the exact search's limit of {EXACT_MAX_TASKS} tasks");
    }
    println!("{GENERATOR}");
    println!(
        "{} instances per n (seeds {}..{}), {} tasks per cluster, time limit {} s; medians",
        args.instances,
        args.seed,
        args.seed + args.instances - 1,
        args.tasks_per_cluster,
        args.time_limit
    );
    println!(
        "{:>5}  {:<6}  {:>10}  {:>10}  {:<12}  {:>9}  {:>10}  {:>11}",
        "n", "policy", "median ms", "max ms", "status", "gap", "vars/nodes", "median cost"
    );
    let options = SolverOptions {
        time_limit_s: Some(args.time_limit),
        ..SolverOptions::default()
    };
    let seeds = args.seed..args.seed + args.instances;
    let row = |n: usize,
               policy: &str,
               ms: Vec<f64>,
               status: String,
               gap: f64,
               size: f64,
               cost: Vec<f64>| {
        println!(
            "{n:>5}  {policy:<6}  {:>10.2}  {:>10.2}  {status:<12}  {gap:>9.2e}  {size:>10.0}  {:>11.2}",
            median(ms.clone()),
            ms.iter().cloned().fold(0.0, f64::max),
            median(cost)
        );
    };
    let mut sizes: Vec<(usize, bool)> = args.exact_sizes.iter().map(|&n| (n, true)).collect();
    sizes.extend(args.sizes.iter().map(|&n| (n, false)));
    // Sizes with the exact search first, so that dedup keeps them.
    sizes.sort_by_key(|&(n, exact)| (n, !exact));
    sizes.dedup_by_key(|s| s.0);
    for (n, with_exact) in sizes {
        let problems: Vec<Problem> = seeds
            .clone()
            .map(|s| clustered_with(n, s, args.tasks_per_cluster))
            .collect();
        let mut ms = Vec::new();
        let mut gaps = Vec::new();
        let mut vars = Vec::new();
        let mut costs = Vec::new();
        let mut optimal = 0;
        for p in &problems {
            let r = solve_adl(p, &options)?;
            ms.push(r.solve_ms);
            gaps.push(r.gap);
            vars.push((2 * n + r.assignments) as f64);
            costs.push(adl_planner::evaluate(p, &r.actions)?.expected_cost);
            optimal += usize::from(r.status == SolveStatus::Optimal);
        }
        let status = format!("{optimal}/{} optimal", problems.len());
        row(
            n,
            "adl",
            ms,
            status,
            median(gaps),
            median(vars),
            costs.clone(),
        );
        if with_exact {
            let mut ms = Vec::new();
            let mut nodes = Vec::new();
            let mut exact_costs = Vec::new();
            for p in &problems {
                let start = std::time::Instant::now();
                let r = exact_search(p)?;
                ms.push(start.elapsed().as_secs_f64() * 1e3);
                nodes.push(r.nodes as f64);
                exact_costs.push(r.expected_cost);
            }
            let agree = costs
                .iter()
                .zip(&exact_costs)
                .filter(|(a, b)| (*a - *b).abs() <= 1e-6 * (1.0 + a.abs()))
                .count();
            let status = format!("{agree}/{} = adl", problems.len());
            row(n, "exact", ms, status, 0.0, median(nodes), exact_costs);
            let mut ms = Vec::new();
            let mut nodes = Vec::new();
            let mut exh_costs = Vec::new();
            for p in &problems {
                let start = std::time::Instant::now();
                let r = adl_planner::exhaustive_search(p)?;
                ms.push(start.elapsed().as_secs_f64() * 1e3);
                nodes.push(r.nodes as f64);
                exh_costs.push(r.expected_cost);
            }
            let agree = costs
                .iter()
                .zip(&exh_costs)
                .filter(|(a, b)| (*a - *b).abs() <= 1e-6 * (1.0 + a.abs()))
                .count();
            let status = format!("{agree}/{} = adl", problems.len());
            row(n, "2^n", ms, status, 0.0, median(nodes), exh_costs);
        }
    }
    Ok(())
}

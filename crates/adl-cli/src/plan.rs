//! `adl plan` (plan a task sequence from a problem file) and `adl bench-plan` (solve times of
//! the ADL MIP and of the exact search on seeded random instances).
//!
//! The problem file format is documented in `adl_planner::problem` (example:
//! `scenes/example-problem.json`); task lists given by feature vectors (`--tasks-file`, a lab's
//! own tasks) in `adl_pipeline::feature_tasks` (example: `scenes/own-data/tasks.json`).

use std::path::PathBuf;

use adl_domain::{Domain, derive_seed};
use adl_pipeline::feature_tasks::{
    feature_problem, is_feature_task_list, parse_task_list, plan_named,
};
use adl_pipeline::plan_tasks::{learn_library, plan_tasks, read_library};
use adl_planner::generate::clustered_with;
use adl_planner::{
    Action, EXACT_MAX_TASKS, Order, Plan, Policy, Problem, SolveStatus, SolverOptions,
    exact_search, plan,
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
    /// JSON file with a list of task ids, in order; or tasks given by their feature vectors
    /// (a lab's own tasks, the model's feature names): {"costs"?, "tasks": [{"id"?, "features":
    /// {name: value} or [values], "costs"?} or [values]]}, see scenes/own-data/tasks.json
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
    /// skills.json or a file written by --save-library); with tasks given by feature vectors,
    /// the feature vectors of the tasks the pretrained skills were learned on (the task-list
    /// format of --tasks-file)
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
    /// Costs rob,hum,fail,demo of every task [default: a feature task list's own "costs", else
    /// the paper's 10,100,100,200]
    #[arg(long)]
    pub costs: Option<String>,
    /// Write the problem the model produced to this file (`--problem FILE` replans it exactly)
    #[arg(long)]
    pub emit_problem: Option<PathBuf>,
    /// adl | ad | cba:THETA | alm | delegate | greedy | exact | all (the free-order versions
    /// adl-free-order, greedy-free-order and exact-free-order can also be named directly)
    #[arg(long, default_value = "adl")]
    pub policy: String,
    /// Task order: `given` (the tasks run as listed; a learned skill serves later tasks) or
    /// `free` (the planner also chooses the order: a learned skill serves every task run after
    /// it, and the plan runs the learned tasks first). Applies to adl, greedy and exact; with
    /// `all`, the free-order policies are listed before the given-order ones
    #[arg(long, default_value = "given", value_parser = ["given", "free"])]
    pub order: String,
    /// Print JSON (one plan object, or a list of them for `all`) instead of a table
    #[arg(long)]
    pub json: bool,
    /// HiGHS time limit in seconds (adl only; the best plan found so far is reported)
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// HiGHS relative MIP gap at which to stop (adl only; 0 = prove optimality)
    #[arg(long, default_value_t = 0.0)]
    pub gap: f64,
    /// Refuse a MIP with more assignment variables than this (about 4.4 KB of memory each;
    /// 0 = no limit)
    #[arg(long, default_value_t = adl_planner::DEFAULT_MAX_ASSIGNMENTS)]
    pub max_assignments: usize,
}

/// Arguments of `adl bench-plan` (the generators are described in the help's footer).
#[derive(clap::Args)]
#[command(after_help = GENERATOR)]
pub struct BenchArgs {
    /// Numbers of tasks for the MIP and the greedy
    #[arg(long, value_delimiter = ',', default_value = "20,100,1000,5000,10000")]
    pub sizes: Vec<usize>,
    /// Numbers of tasks for the exact searches too (and the plain 2^n enumeration up to 20);
    /// at most 20
    #[arg(long, value_delimiter = ',', default_value = "8,12,16,20")]
    pub exact_sizes: Vec<usize>,
    /// Instance generators: clustered, random
    #[arg(long, value_delimiter = ',', default_value = "clustered,random")]
    pub generators: Vec<String>,
    /// Task orders: given, free
    #[arg(long, value_delimiter = ',', default_value = "given,free")]
    pub orders: Vec<String>,
    /// Seeded instances per size below --large (seeds seed, seed+1, ...)
    #[arg(long, default_value_t = 3)]
    pub instances: u64,
    /// Sizes from this n on get --large-instances instances (a 10,000-task table is 800 MB)
    #[arg(long, default_value_t = 5000)]
    pub large: usize,
    /// Seeded instances per size from --large on
    #[arg(long, default_value_t = 1)]
    pub large_instances: u64,
    /// First seed
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// HiGHS time limit per solve, in seconds
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
    /// Mean tasks per cluster of the clustered generator
    #[arg(long, default_value_t = 10)]
    pub tasks_per_cluster: usize,
    /// Mean number of tasks a skill transfers to in the random generator
    #[arg(long, default_value_t = 20)]
    pub degree: usize,
    /// Skip the MIP (row `too large`) above this many assignment variables (0 = no limit)
    #[arg(long, default_value_t = adl_planner::DEFAULT_MAX_ASSIGNMENTS)]
    pub max_assignments: usize,
}

const GENERATOR: &str = "Generators (adl_planner::generate), costs rob 10, hum 100, fail 100, demo 200, \
rho_pre ~ U(0, 0.6): clustered = ceil(n/P) clusters (P = --tasks-per-cluster), a uniform cluster \
and u ~ U(0,1) per task, T[j][i] = 0.95 exp(-|u_i - u_j|/0.3) within a cluster, else U(0, 0.1); \
random = each T[j][i] ~ U(0,1) with probability --degree/(n-1), else 0 (no structure). \
Rows: adl = the MIP (HiGHS, 1 thread, seed 0, mip_rel_gap 0, --time-limit), greedy = the \
facility-location greedy (within H_n of the optimum), exact = branch and bound over learn sets, \
2^n = the given-order search without pruning. Columns: median wall time; status (adl: how many \
proved optimal, else time-limited; searches: agreement with adl's cost); median cost; median best \
bound = the largest lower bound known on that order's optimum (the MIP's dual bound, the \
greedy's certified bound, and for the given order also the free order's); median gap = (cost - \
best bound) / cost; size = variables (adl: 2n binaries + assignments kept), useful pairs \
(greedy) or search nodes; peak RSS of the process during the solve, the n x n table included \
(n^2 x 8 bytes).";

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
    if let Some(file) = &args.tasks_file {
        let value: serde_json::Value = adl_pipeline::fsutil::read_json(file)?;
        if is_feature_task_list(&value) {
            return feature_source(args, file, &value);
        }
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

/// Tasks given by feature vectors (`--tasks-file`), the library's feature vectors
/// (`--library`), the model (any feature names): the problem the model fills.
fn feature_source(
    args: &Args,
    file: &std::path::Path,
    value: &serde_json::Value,
) -> anyhow::Result<SourcePlan> {
    if args.pretrained.is_some() || args.save_library.is_some() {
        bail!(
            "--pretrained and --save-library name block-insertion tasks; with tasks given by \
             feature vectors, --library gives the library's feature vectors"
        );
    }
    let model = adl_pipeline::train::load_model_unchecked(&args.model)?;
    let names = model.info().feature_names.clone();
    let list =
        parse_task_list(value, &names, "tasks").with_context(|| format!("{}", file.display()))?;
    if list.tasks.is_empty() {
        bail!("{}: no tasks to plan", file.display());
    }
    let library = match &args.library {
        Some(path) => {
            let v: serde_json::Value = adl_pipeline::fsutil::read_json(path)?;
            let lib = parse_task_list(&v, &names, "library")
                .with_context(|| format!("{}", path.display()))?;
            if lib.costs.is_some() {
                bail!("{}: a library has no costs", path.display());
            }
            lib.tasks
        }
        None => Vec::new(),
    };
    let costs = match (&args.costs, list.costs) {
        (Some(text), _) => crate::figure::parse_costs(text)?,
        (None, Some(c)) => c,
        (None, None) => adl_planner::Costs::PAPER,
    };
    let (problem, best) = feature_problem(&model, &list.tasks, &library, &costs)
        .with_context(|| format!("{}", file.display()))?;
    Ok(SourcePlan::Features {
        problem,
        best,
        library: library.into_iter().map(|t| t.id).collect(),
    })
}

/// Where the problem comes from.
enum SourcePlan {
    /// A problem file.
    Problem(Problem),
    /// Tasks given by feature vectors: the problem the model filled, and per task the library
    /// task whose skill attains rho_pre.
    Features {
        problem: Problem,
        best: Vec<Option<String>>,
        library: Vec<String>,
    },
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
        SourcePlan::Problem(p) | SourcePlan::Features { problem: p, .. } => p.n(),
        SourcePlan::Tasks { tasks, .. } => tasks.len(),
    };
    let order: Order = args.order.parse()?;
    let policies = if args.policy == "all" {
        Policy::all(n, order)
    } else {
        vec![args.policy.parse::<Policy>()?.in_order(order)?]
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
        max_assignments: Some(args.max_assignments).filter(|&m| m > 0),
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
        SourcePlan::Features {
            problem,
            best,
            library,
        } => {
            let plans = policies
                .iter()
                .map(|policy| plan_named(&problem, &best, policy, &options))
                .collect::<anyhow::Result<Vec<Plan>>>()?;
            if !args.json {
                println!(
                    "{} tasks (feature vectors); library: {}",
                    problem.n(),
                    library_text(&library)
                );
            }
            (problem, plans)
        }
        SourcePlan::Tasks {
            domain,
            model,
            tasks,
            library,
        } => {
            let costs = match &args.costs {
                Some(text) => crate::figure::parse_costs(text)?,
                None => adl_planner::Costs::PAPER,
            };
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
                println!(
                    "{} tasks; library: {}",
                    tasks.len(),
                    library_text(&r.library)
                );
            }
            (r.problem, r.plans)
        }
    };
    let mut plans = plans;
    tighten_greedy_bounds(&mut plans);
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

/// The library as the table's header says it.
fn library_text(library: &[String]) -> String {
    match library.len() {
        0 => "empty".to_string(),
        k @ 1..=8 => format!("{k} skills, learned on {}", library.join(" ")),
        k => format!("{k} skills"),
    }
}

/// A greedy plan's bound is its own certified one; when the MIP of the same order was solved
/// too, its dual bound is a valid lower bound on the same optimum, so the greedy reports the
/// larger of the two and the gap to it.
fn tighten_greedy_bounds(plans: &mut [Plan]) {
    let mip_bound = |name: &str| {
        plans
            .iter()
            .find(|p| p.policy == name)
            .and_then(|p| p.bound)
    };
    let bounds = [
        ("greedy", mip_bound("adl")),
        ("greedy-free-order", mip_bound("adl-free-order")),
    ];
    for (name, bound) in bounds {
        if let (Some(b), Some(plan)) = (bound, plans.iter_mut().find(|p| p.policy == name)) {
            let best = plan.bound.map_or(b, |own| own.max(b));
            plan.bound = Some(best);
            plan.gap = Some((plan.expected_cost - best).max(0.0) / plan.expected_cost.max(1.0));
        }
    }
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
    // A free-order plan is listed in its order of execution.
    let listed: Vec<&adl_planner::Decision> = match &plan.order {
        Some(order) => order
            .iter()
            .filter_map(|id| plan.decisions.iter().find(|d| &d.task == id))
            .collect(),
        None => plan.decisions.iter().collect(),
    };
    if plan.order.is_some() {
        println!("(free order: tasks listed in the order the plan runs them, learned ones first)");
    }
    for d in listed {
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
        "{:<20}  {:>13}  {:>5}  {:>8}  {:>5}  {:<10}  {:>10}  {:>9}  {:>9}",
        "policy", "expected cost", "learn", "delegate", "act", "status", "bound", "gap", "ms"
    );
    for plan in plans {
        let [learn, delegate, act] = counts(plan);
        println!(
            "{:<20}  {:>13.2}  {:>5}  {:>8}  {:>5}  {:<10}  {:>10}  {:>9}  {:>9.2}",
            adl_pipeline::evaluation::display_name(&plan.policy),
            plan.expected_cost,
            learn,
            delegate,
            act,
            plan.status.as_str(),
            plan.bound.map_or("-".to_string(), |b| format!("{b:.2}")),
            fmt_gap(plan.gap),
            plan.solve_ms
        );
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// `-` for NaN (a MIP too large to build has no cost), else `f(v)`.
fn dash_nan(v: f64, f: impl Fn(f64) -> String) -> String {
    if v.is_nan() { "-".to_string() } else { f(v) }
}

/// Peak resident memory of this process (`VmHWM`), in MiB; `None` where /proc is unavailable.
fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Reset the peak to the current resident memory (Linux: `5` into `/proc/self/clear_refs`), so
/// that the next [`peak_rss_mib`] measures one solve; false when the kernel does not allow it.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// One solve's measurements.
struct Solved {
    ms: f64,
    cost: f64,
    bound: f64,
    optimal: bool,
    size: f64,
    rss: Option<f64>,
}

/// Time `f`, with the process's peak memory during it.
fn measured(f: impl FnOnce() -> anyhow::Result<(f64, f64, bool, f64)>) -> anyhow::Result<Solved> {
    let reset = reset_peak_rss();
    let start = std::time::Instant::now();
    let (cost, bound, optimal, size) = f()?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let rss = if reset { peak_rss_mib() } else { None };
    Ok(Solved {
        ms,
        cost,
        bound,
        optimal,
        size,
        rss,
    })
}

/// `adl bench-plan`: median times, costs and gaps of the MIP, the greedy and the exact searches
/// in both orders, on both generators.
pub fn bench(args: BenchArgs) -> anyhow::Result<()> {
    if args.tasks_per_cluster == 0 {
        bail!("--tasks-per-cluster: must be at least 1");
    }
    if args.instances == 0 || args.large_instances == 0 {
        bail!("--instances and --large-instances: must be at least 1");
    }
    if let Some(&n) = args.exact_sizes.iter().find(|&&n| n > EXACT_MAX_TASKS) {
        bail!("--exact-sizes: {n} is above the exact search's limit of {EXACT_MAX_TASKS} tasks");
    }
    if !(args.time_limit.is_finite() && args.time_limit >= 0.0) {
        bail!(
            "--time-limit: {} is not a non-negative number of seconds",
            args.time_limit
        );
    }
    for g in &args.generators {
        if g != "clustered" && g != "random" {
            bail!("--generators: unknown generator `{g}` (expected clustered or random)");
        }
    }
    let orders: Vec<Order> = args
        .orders
        .iter()
        .map(|o| o.parse::<Order>())
        .collect::<Result<_, _>>()?;
    println!("{GENERATOR}");
    println!(
        "{} instances per n below {} and {} from it on (first seed {}), {} tasks per cluster, \
         random degree {}, time limit {} s; medians",
        args.instances,
        args.large,
        args.large_instances,
        args.seed,
        args.tasks_per_cluster,
        args.degree,
        args.time_limit
    );
    if !reset_peak_rss() {
        println!("(peak RSS per solve unavailable: /proc/self/clear_refs is not writable)");
    }
    println!(
        "{:>6}  {:<9}  {:<5}  {:<6}  {:>10}  {:<14}  {:>11}  {:>11}  {:>8}  {:>10}  {:>8}",
        "n",
        "generator",
        "order",
        "policy",
        "median ms",
        "status",
        "median cost",
        "best bound",
        "gap",
        "size",
        "RSS MiB"
    );
    let options = SolverOptions {
        time_limit_s: Some(args.time_limit),
        max_assignments: Some(args.max_assignments).filter(|&m| m > 0),
        ..SolverOptions::default()
    };
    let mut sizes: Vec<(usize, bool)> = args.exact_sizes.iter().map(|&n| (n, true)).collect();
    sizes.extend(args.sizes.iter().map(|&n| (n, false)));
    // Sizes with the exact search first, so that dedup keeps them.
    sizes.sort_by_key(|&(n, exact)| (n, !exact));
    sizes.dedup_by_key(|s| s.0);
    // Sizes outermost and increasing: memory a larger instance leaves with the allocator would
    // otherwise inflate the peak RSS of the smaller ones after it.
    for &(n, with_exact) in &sizes {
        for generator in &args.generators {
            let count = if n >= args.large {
                args.large_instances
            } else {
                args.instances
            };
            // rows[(order, policy)] = one Solved per instance
            let mut rows: Vec<(Order, &str, Vec<Solved>)> = Vec::new();
            let mut push = |order: Order, policy: &'static str, s: Solved| match rows
                .iter_mut()
                .find(|(o, p, _)| *o == order && *p == policy)
            {
                Some((_, _, v)) => v.push(s),
                None => rows.push((order, policy, vec![s])),
            };
            let mut best_bounds: Vec<Vec<f64>> = vec![vec![0.0; count as usize]; 2];
            for (k, seed) in (args.seed..args.seed + count).enumerate() {
                let problem = match generator.as_str() {
                    "clustered" => clustered_with(n, seed, args.tasks_per_cluster),
                    _ => adl_planner::generate::random(n, seed, args.degree),
                };
                for &order in &orders {
                    let o = usize::from(order == Order::Free);
                    let mip = measured(|| {
                        match adl_planner::solve_adl_ordered(&problem, order, &options) {
                            Ok(r) => {
                                let cost =
                                    adl_planner::evaluate_in_order(&problem, &r.order, &r.actions)?
                                        .expected_cost;
                                let vars = (2 * n + r.assignments) as f64;
                                Ok((cost, r.bound, r.status == SolveStatus::Optimal, vars))
                            }
                            // Too large to build: a row without cost or bound.
                            Err(adl_planner::PlanError::ModelTooLarge { assignments, .. }) => {
                                Ok((f64::NAN, 0.0, false, (2 * n + assignments) as f64))
                            }
                            Err(e) => Err(e.into()),
                        }
                    })?;
                    best_bounds[o][k] = best_bounds[o][k].max(mip.bound);
                    push(order, "adl", mip);
                    let greedy = measured(|| {
                        let r = adl_planner::greedy(&problem, order)?;
                        Ok((r.expected_cost, r.lower_bound, false, r.pairs as f64))
                    })?;
                    best_bounds[o][k] = best_bounds[o][k].max(greedy.bound);
                    push(order, "greedy", greedy);
                    if with_exact {
                        let exact = measured(|| {
                            let r = match order {
                                Order::Given => exact_search(&problem)?,
                                Order::Free => adl_planner::exact_search_free(&problem)?,
                            };
                            Ok((r.expected_cost, r.expected_cost, true, r.nodes as f64))
                        })?;
                        best_bounds[o][k] = best_bounds[o][k].max(exact.bound);
                        push(order, "exact", exact);
                        if order == Order::Given {
                            let all = measured(|| {
                                let r = adl_planner::exhaustive_search(&problem)?;
                                Ok((r.expected_cost, r.expected_cost, true, r.nodes as f64))
                            })?;
                            push(order, "2^n", all);
                        }
                    }
                }
                // The free order's optimum is at most the given order's: its bounds hold for
                // the given order too.
                best_bounds[0][k] = best_bounds[0][k].max(best_bounds[1][k]);
            }
            for (order, policy, solved) in &rows {
                let o = usize::from(*order == Order::Free);
                let bounds = &best_bounds[o];
                let gaps: Vec<f64> = solved
                    .iter()
                    .zip(bounds)
                    .map(|(s, b)| {
                        if s.cost.is_nan() {
                            f64::NAN
                        } else {
                            (s.cost - b).max(0.0) / s.cost.max(1.0)
                        }
                    })
                    .collect();
                let status = match *policy {
                    "adl" if solved.iter().any(|s| s.cost.is_nan()) => "too large".to_string(),
                    "adl" => {
                        let optimal = solved.iter().filter(|s| s.optimal).count();
                        format!("{optimal}/{} optimal", solved.len())
                    }
                    "greedy" => "heuristic".to_string(),
                    _ => {
                        let mip = rows
                            .iter()
                            .find(|(o2, p, _)| o2 == order && *p == "adl")
                            .map(|(_, _, v)| v);
                        let agree = mip.map_or(0, |m| {
                            m.iter()
                                .zip(solved.iter())
                                .filter(|(a, b)| (a.cost - b.cost).abs() <= 1e-6 * (1.0 + a.cost))
                                .count()
                        });
                        format!("{agree}/{} = adl", solved.len())
                    }
                };
                let rss: Vec<f64> = solved.iter().filter_map(|s| s.rss).collect();
                println!(
                    "{n:>6}  {generator:<9}  {:<5}  {policy:<6}  {:>10.2}  {status:<14}  {:>11}  \
                     {:>11.2}  {:>9}  {:>10.0}  {:>8}",
                    match order {
                        Order::Given => "given",
                        Order::Free => "free",
                    },
                    median(solved.iter().map(|s| s.ms).collect()),
                    dash_nan(
                        median(solved.iter().map(|s| s.cost).collect()),
                        |c| format!("{c:.2}")
                    ),
                    median(bounds.clone()),
                    dash_nan(100.0 * median(gaps), |g| format!("{g:.3}%")),
                    median(solved.iter().map(|s| s.size).collect()),
                    if rss.is_empty() {
                        "-".to_string()
                    } else {
                        format!("{:.0}", median(rss))
                    },
                );
            }
        }
    }
    Ok(())
}

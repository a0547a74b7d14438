//! `adl plan` (plan a task sequence from a problem file, a domain's tasks or feature vectors)
//! and `adl bench-plan` (the planners on seeded instances): flags in, `adl_commands::plan`
//! called, plans printed as a table or JSON.
//!
//! The problem file format is documented in `adl_planner::problem` (example:
//! `scenes/example-problem.json`); task lists given by feature vectors (`--tasks-file`, a lab's
//! own tasks) in `adl_eval::plan` (example: `scenes/own-data/tasks.json`).

use std::path::PathBuf;

use adl_commands::plan::{PlanRequest, PlanSource, Planned};
use adl_planner::bench::{BenchConfig, BenchPolicy, DESCRIPTION, Generator};
use adl_planner::{Action, Costs, Order, Plan};
use anyhow::Result;

use crate::flags::{DomainArg, per_domain};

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
    /// The domain's task ids in order, comma-separated (a block-insertion id `<scene>@<x>,<z>`
    /// holds a comma itself: a part without `@` continues the previous id), e.g.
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
    #[arg(long, help = format!("Precondition model directory {}", per_domain(|d| d.model.into())))]
    pub model: Option<PathBuf>,
    /// Directory of the domain's files (`*.toml`)
    #[arg(long, help = format!("Directory of the domain's files (*.toml) {}", per_domain(|d| d.scenes.into())))]
    pub scenes: Option<PathBuf>,
    /// The domain of --tasks, --sample and a --tasks-file of task ids
    #[command(flatten)]
    pub domain: DomainArg,
    /// Costs rob,hum,fail,demo of every task [default: a feature task list's own "costs", else
    /// the paper's 10,100,100,200]
    #[arg(long)]
    pub costs: Option<Costs>,
    /// Write the problem the model produced to this file (`--problem FILE` replans it exactly)
    #[arg(long)]
    pub emit_problem: Option<PathBuf>,
    /// Write the model's tables to this file (JSON: `pre`, `transfer` and, for a model with a
    /// fitted spread, `spread`, each prediction's standard deviation of error in logits)
    #[arg(long)]
    pub emit_tables: Option<PathBuf>,
    /// adl | ad | cba:THETA | alm | delegate | greedy | lagrange | exact | all (the free-order
    /// versions adl-free-order, greedy-free-order, lagrange-free-order and exact-free-order can
    /// also be named directly)
    #[arg(long, default_value = "adl")]
    pub policy: String,
    /// Task order: `given` (the tasks run as listed; a learned skill serves later tasks) or
    /// `free` (the planner also chooses the order: a learned skill serves every task run after
    /// it, and the plan runs the learned tasks first). Applies to adl, greedy, lagrange and exact; with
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
#[command(after_help = DESCRIPTION)]
pub struct BenchArgs {
    /// Numbers of tasks for the MIP and the greedy
    #[arg(long, value_delimiter = ',', default_value = "20,100,1000,5000,10000")]
    pub sizes: Vec<usize>,
    /// Numbers of tasks for the exact searches too (and the plain 2^n enumeration up to 20);
    /// at most 20
    #[arg(long, value_delimiter = ',', default_value = "8,12,16,20")]
    pub exact_sizes: Vec<usize>,
    /// Instance generators: clustered, random, kg-a, kg-b, kg-c (Koerkel-Ghosh families, dense)
    #[arg(long, value_delimiter = ',', default_value = "clustered,random")]
    pub generators: Vec<String>,
    /// Planners run at every size: adl, greedy, lagrange, certify (the exact searches run at
    /// --exact-sizes)
    #[arg(long, value_delimiter = ',', default_value = "adl,greedy,lagrange")]
    pub policies: Vec<String>,
    /// Hold the random generator's tables sparsely (transfer_sparse: no n x n table in memory)
    #[arg(long)]
    pub sparse: bool,
    /// Also measure each instance's problem file: the size of its JSON (column JSON MiB)
    #[arg(long)]
    pub json_size: bool,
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
    /// HiGHS time limit per solve, in seconds (certify: of the whole run)
    #[arg(long, default_value_t = 60.0)]
    pub time_limit: f64,
    /// Branch-and-bound nodes of certify's HiGHS solve (0 = no limit, only --time-limit)
    #[arg(long, default_value_t = 0)]
    pub max_nodes: u64,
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

/// `adl plan`: the plans of one policy or `all`, printed.
pub fn run(args: Args) -> Result<()> {
    let source = match (&args.problem, &args.tasks, &args.tasks_file, args.sample) {
        (Some(p), _, _, _) => PlanSource::Problem(p.clone()),
        (_, Some(t), _, _) => PlanSource::Tasks(t.clone()),
        (_, _, Some(f), _) => PlanSource::TasksFile(f.clone()),
        (_, _, _, Some(n)) => PlanSource::Sample(n),
        _ => unreachable!("clap requires one source"),
    };
    let request = PlanRequest {
        source,
        domain: args.domain.name.clone(),
        scenes: args.scenes.clone(),
        model: args.model.clone(),
        pretrained: args.pretrained.clone(),
        library: args.library.clone(),
        save_library: args.save_library.clone(),
        seed: args.seed,
        costs: args.costs,
        policy: args.policy.clone(),
        order: args.order.parse()?,
        time_limit: args.time_limit,
        gap: args.gap,
        max_assignments: args.max_assignments,
        emit_problem: args.emit_problem.clone(),
        emit_tables: args.emit_tables.clone(),
    };
    let report = adl_commands::plan::plan(&request)?;
    if let Some((path, n)) = &report.saved_library {
        eprintln!("wrote {} ({n} skills)", path.display());
    }
    if !args.json {
        match &report.planned {
            Planned::ProblemFile => {}
            Planned::FeatureVectors { library } => println!(
                "{} tasks (feature vectors); library: {}",
                report.problem.n(),
                library_text(library)
            ),
            Planned::DomainTasks { library } => println!(
                "{} tasks; library: {}",
                report.problem.n(),
                library_text(library)
            ),
        }
        if let Some(path) = &report.emitted {
            println!("wrote {}", path.display());
        }
    }
    let plans = &report.plans;
    let library = report.library();
    if args.json {
        let named: Vec<_> = plans.iter().map(|p| p.named(library)).collect();
        let text = if args.policy == "all" {
            serde_json::to_string_pretty(&named)?
        } else {
            serde_json::to_string_pretty(&named[0])?
        };
        println!("{text}");
    } else if args.policy == "all" {
        print_comparison(plans);
    } else {
        print_plan(&plans[0], library);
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

/// One plan as a table, its skills named with the library's names.
fn print_plan(plan: &Plan, library: &[String]) {
    let skills: Vec<Option<String>> = plan
        .decisions
        .iter()
        .map(|d| plan.skill_name(d, library))
        .collect();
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
    let skill_width = skills
        .iter()
        .filter_map(|s| s.as_ref().map(String::len))
        .max()
        .unwrap_or(0)
        .max(5);
    println!(
        "{:<width$}  {:<8}  {:<skill_width$}  {:>7}  {:>13}",
        "task", "action", "skill", "success", "expected cost"
    );
    // A free-order plan is listed in its order of execution.
    if plan.order.is_some() {
        println!("(free order: tasks listed in the order the plan runs them, learned ones first)");
    }
    for i in plan.execution_order() {
        let d = &plan.decisions[i];
        println!(
            "{:<width$}  {:<8}  {:<skill_width$}  {:>7}  {:>13.2}",
            d.task,
            d.action.as_str(),
            skills[i].as_deref().unwrap_or("-"),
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
            adl_eval::evaluation::display_name(&plan.policy),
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

/// `-` for NaN (a MIP too large to build has no cost), else `f(v)`.
fn dash_nan(v: f64, f: impl Fn(f64) -> String) -> String {
    if v.is_nan() { "-".to_string() } else { f(v) }
}

/// `adl bench-plan`: median times, costs and gaps of the MIP, the greedy, the Lagrangian policy
/// and the exact searches in both orders, on the chosen generators, a row as each is measured.
pub fn bench(args: BenchArgs) -> Result<()> {
    let config = BenchConfig {
        sizes: args.sizes,
        exact_sizes: args.exact_sizes,
        generators: args
            .generators
            .iter()
            .map(|g| g.parse::<Generator>())
            .collect::<Result<_, _>>()?,
        orders: args
            .orders
            .iter()
            .map(|o| o.parse::<Order>())
            .collect::<Result<_, _>>()?,
        instances: args.instances,
        large: args.large,
        large_instances: args.large_instances,
        seed: args.seed,
        time_limit_s: args.time_limit,
        max_nodes: Some(args.max_nodes).filter(|&m| m > 0),
        tasks_per_cluster: args.tasks_per_cluster,
        degree: args.degree,
        max_assignments: Some(args.max_assignments).filter(|&m| m > 0),
        policies: args
            .policies
            .iter()
            .map(|p| p.parse::<BenchPolicy>())
            .collect::<Result<_, _>>()?,
        sparse: args.sparse,
        json_size: args.json_size,
    };
    config.validate()?;
    println!("{DESCRIPTION}");
    println!(
        "{} instances per n below {} and {} from it on (first seed {}), {} tasks per cluster, \
         random degree {}{}, time limit {} s{}; medians",
        config.instances,
        config.large,
        config.large_instances,
        config.seed,
        config.tasks_per_cluster,
        config.degree,
        if config.sparse {
            " (sparse tables)"
        } else {
            ""
        },
        config.time_limit_s,
        config
            .max_nodes
            .map_or(String::new(), |m| format!(", at most {m} nodes"))
    );
    println!(
        "{:>6}  {:<9}  {:<5}  {:<8}  {:>10}  {:<14}  {:>11}  {:>11}  {:>8}  {:>10}  {:>17}  {:>8}  {:>9}",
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
        "left learn/arcs",
        "RSS MiB",
        "JSON MiB"
    );
    adl_commands::plan::bench_plan(&config, &mut |r| {
        println!(
            "{:>6}  {:<9}  {:<5}  {:<8}  {:>10.2}  {:<14}  {:>11}  {:>11.2}  {:>9}  {:>10.0}  {:>17}  {:>8}  {:>9}",
            r.n,
            r.generator.as_str(),
            match r.order {
                Order::Given => "given",
                Order::Free => "free",
            },
            r.policy,
            r.median_ms,
            r.status,
            dash_nan(r.median_cost, |c| format!("{c:.2}")),
            r.best_bound,
            dash_nan(100.0 * r.median_gap, |g| format!("{g:.3}%")),
            r.size,
            r.left
                .map_or("-".to_string(), |(x, a)| format!("{x:.0}/{a:.0}")),
            r.rss_mib.map_or("-".to_string(), |m| format!("{m:.0}")),
            r.json_mib.map_or("-".to_string(), |m| format!("{m:.1}")),
        );
    })?;
    Ok(())
}

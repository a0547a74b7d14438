//! `cargo xtask`: the entry point for users and developers.
//!
//! It has no dependencies so that it builds in seconds on a bare machine. Before anything that
//! compiles the workspace it checks the native build prerequisites of HiGHS (`cmake` and
//! `libclang`), and before the tests also Slurm (`slurm-wlm` and `munge`, for the end-to-end
//! test against a real single-node Slurm); where they are missing it installs them with
//! `apt-get` when it can do so non-interactively (as root), and otherwise prints the exact
//! command and exits non-zero.
//!
//! Every command other than `test`, `test-python` and `bench python` is forwarded to the `adl`
//! binary (`crates/adl-cli`), built in the workspace's single, optimised profile.
//!
//! `test-python` (also the last step of `test`) builds the Python package `adl`
//! (`crates/adl-py`) into a virtual environment under the target directory (`py-venv`, with the
//! pinned tools of `crates/adl-py/requirements-test.txt`) and runs its pytest suite; `bench
//! python` runs `crates/adl-py/bench/bench.py` there.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const HELP: &str = "\
cargo xtask <command> [args]

Commands for users (each forwards to the `adl` binary; `cargo xtask <command> --help` for flags):
  figure        reproduce the paper's block-insertion figure with the committed model
                (plans from the model, executed in the simulator; writes out/figure/);
                --domain lego: the paper's Lego bar plot (writes out/figure-lego/);
                --shift noise=0.0045: execute in a world the model was not trained in
  plan          plan a task sequence from a problem file (see scenes/example-problem.json),
                the simulator's tasks, or tasks given by feature vectors (--tasks-file, see
                scenes/own-data/tasks.json); --order free: the planner also orders the tasks
  gen-data      Algorithm 1: labelled (train task, test task) pairs from the simulator
                (--domain lego: from the Lego coverage simulation)
  merge         join the shards of a sharded gen-data run
  merge-figure  join the shards of a sharded figure run (figure --shard I/K) and draw it
  slurm gen-data --shards K [gen-data flags] [--cpus C --time T --partition P] [--submit]
                sbatch scripts for gen-data as a Slurm job array plus a merge job
  slurm figure --shards K [figure flags] [--cpus C --time T --partition P] [--submit]
                the same for figure: each array task evaluates every K-th sequence, the
                merge job draws the figure (the same bytes as one machine's run)
  train         train the precondition model (writes models/precond/ by default;
                --domain lego: models/precond-lego/; --pairs FILE.csv: on your own data,
                see scenes/own-data/)
  session       a planning session a robot drives over JSON lines on stdin/stdout (next,
                observe, status), re-planned after every outcome; --state FILE resumes
  sim-report    learn skills on sampled tasks, cross-evaluate them, print a JSON summary
  bench <what>  benchmarks printing medians: plan | sim | train | python (the Python
                package against the CLI: planning n = 100, inference on 10,000 pairs)

Commands for developers:
  test          check prerequisites (HiGHS's, and Slurm for its end-to-end test), then run the
                whole test suite (cargo test --workspace, then test-python)
  test-python   build the Python package into target/py-venv (pinned maturin, numpy, pytest)
                and run its pytest suite (crates/adl-py/tests)
  prereqs       only check (and if possible install) the native prerequisites
";

/// A native prerequisite: what needs it, how to tell it is there, the Debian packages that
/// provide it.
struct Prerequisite {
    /// What is missing, as the messages name it.
    name: &'static str,
    /// Who needs it, e.g. "HiGHS builds from source and needs".
    why: &'static str,
    present: fn() -> bool,
    packages: &'static [&'static str],
}

/// Needed to build the workspace: HiGHS (built from source by `highs-sys`).
const BUILD: [Prerequisite; 2] = [
    Prerequisite {
        name: "cmake",
        why: "HiGHS builds from source and needs",
        present: || on_path("cmake"),
        packages: &["cmake"],
    },
    Prerequisite {
        name: "libclang",
        why: "HiGHS builds from source and needs",
        present: libclang_present,
        packages: &["libclang-dev"],
    },
];

/// Needed by the tests on top of [`BUILD`]: the Slurm end-to-end test runs a real single-node
/// Slurm (controller, node daemon and munge, all started and stopped by the test).
const TEST: [Prerequisite; 1] = [Prerequisite {
    name: "Slurm (sbatch, slurmctld, slurmd, munged)",
    why: "the Slurm end-to-end test needs",
    present: || {
        ["sbatch", "squeue", "sinfo"].iter().all(|p| on_path(p))
            && ["slurmctld", "slurmd", "munged"]
                .iter()
                .all(|p| on_path(p) || Path::new("/usr/sbin").join(p).is_file())
    },
    packages: &["slurm-wlm", "munge"],
}];

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(command) = args.first().map(String::as_str) else {
        print!("{HELP}");
        return ExitCode::SUCCESS;
    };
    let result = match command {
        "-h" | "--help" | "help" => {
            print!("{HELP}");
            return ExitCode::SUCCESS;
        }
        "prereqs" => ensure_prerequisites().and_then(|()| ensure(&TEST)),
        "test" => ensure_prerequisites()
            .and_then(|()| ensure(&TEST))
            .and_then(|()| cargo(&["test", "--workspace", "--exclude", "adl-py"], &args[1..]))
            .and_then(|()| python::test(&[])),
        "test-python" => ensure_prerequisites().and_then(|()| python::test(&args[1..])),
        "bench" if args.get(1).is_some_and(|a| a == "python") => {
            ensure_prerequisites().and_then(|()| python::bench(&args[2..]))
        }
        "bench" => match args.get(1) {
            Some(what) => {
                ensure_prerequisites().and_then(|()| adl(&format!("bench-{what}"), &args[2..]))
            }
            None => Err("usage: cargo xtask bench <plan|sim|train|python> [args]".to_string()),
        },
        other => ensure_prerequisites().and_then(|()| adl(other, &args[1..])),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("xtask: {message}");
            ExitCode::FAILURE
        }
    }
}

/// Run `cargo run -p adl-cli -- <command> <rest>` in the workspace root.
fn adl(command: &str, rest: &[String]) -> Result<(), String> {
    let mut args = vec![
        "run",
        "--quiet",
        "--package",
        "adl-cli",
        "--bin",
        "adl",
        "--",
        command,
    ];
    args.extend(rest.iter().map(String::as_str));
    cargo(&args, &[])
}

mod python;

fn cargo(args: &[&str], extra: &[String]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let status = Command::new(&cargo)
        .args(args)
        .args(extra)
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("cannot run {cargo}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        // The child already printed its error; only pass the failure on.
        Err(format!(
            "`cargo {}` failed ({status})",
            args.first().copied().unwrap_or("")
        ))
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Check the build prerequisites (cmake and libclang for HiGHS).
fn ensure_prerequisites() -> Result<(), String> {
    ensure(&BUILD)
}

/// Check `prerequisites`; install the missing ones with apt-get when possible (as root), else
/// print the exact command to run.
fn ensure(prerequisites: &[Prerequisite]) -> Result<(), String> {
    let missing: Vec<&Prerequisite> = prerequisites.iter().filter(|p| !(p.present)()).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let names: Vec<&str> = missing.iter().map(|p| p.name).collect();
    let packages: Vec<&str> = missing
        .iter()
        .flat_map(|p| p.packages.iter().copied())
        .collect();
    let packages = packages.join(" ");
    let why = missing[0].why;
    let is_root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    if !(is_root && on_path("apt-get")) {
        return Err(format!(
            "{why} {}; install them with: \
             sudo apt-get update && sudo apt-get install -y {packages}",
            names.join(" and ")
        ));
    }
    eprintln!(
        "xtask: {} missing; installing {packages} with apt-get",
        names.join(" and ")
    );
    let run = |args: &[&str]| {
        Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    };
    let mut install = vec!["install", "-y", "-q"];
    install.extend(packages.split(' '));
    if !(run(&["update", "-q"]) && run(&install)) {
        return Err(format!(
            "installing the prerequisites failed; run: apt-get update && apt-get install -y {packages}"
        ));
    }
    let still: Vec<&str> = missing
        .iter()
        .filter(|p| !(p.present)())
        .map(|p| p.name)
        .collect();
    if still.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} still missing after installing {packages}",
            still.join(" and ")
        ))
    }
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .map(|paths| std::env::split_paths(&paths).any(|dir| dir.join(program).is_file()))
        .unwrap_or(false)
}

/// Whether a `libclang` shared library that bindgen can load is installed, looking where
/// `clang-sys` looks: `LIBCLANG_PATH`, then the usual system library directories.
fn libclang_present() -> bool {
    let mut dirs: Vec<PathBuf> = std::env::var_os("LIBCLANG_PATH")
        .map(PathBuf::from)
        .into_iter()
        .collect();
    dirs.extend(
        [
            "/usr/lib",
            "/usr/lib64",
            "/usr/local/lib",
            "/usr/lib/x86_64-linux-gnu",
            "/usr/lib/aarch64-linux-gnu",
        ]
        .map(PathBuf::from),
    );
    if let Ok(entries) = std::fs::read_dir("/usr/lib") {
        dirs.extend(
            entries
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with("llvm"))
                .map(|e| e.path().join("lib")),
        );
    }
    dirs.iter().any(|dir| {
        std::fs::read_dir(dir).is_ok_and(|entries| {
            entries.flatten().any(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                name.starts_with("libclang")
                    && !name.starts_with("libclang-cpp")
                    && name.contains(".so")
            })
        })
    })
}

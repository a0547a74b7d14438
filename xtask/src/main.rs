//! `cargo xtask`: the entry point for users and developers.
//!
//! It has no dependencies so that it builds in seconds on a bare machine. Before anything that
//! compiles the workspace it checks the native build prerequisites of HiGHS (`cmake` and
//! `libclang`), and before the tests also Slurm (`slurm-wlm` and `munge`, for the end-to-end
//! test against a real single-node Slurm); where they are missing it installs them with
//! `apt-get` when it can do so non-interactively (as root), and otherwise prints the exact
//! command and exits non-zero.
//!
//! `view` and `test-view` make and check recordings for the rerun viewer (the `view` module).
//!
//! `bench sim --mujoco` runs our rollouts and MuJoCo's on the same geometry (the `peer`
//! module, `xtask/peer/`).
//!
//! Every command other than `test`, `test-python`, `test-view`, `view`, `bench python` and
//! `bench sim --mujoco` is forwarded to the `adl` binary (`crates/adl-cli`), built in the
//! workspace's single, optimised profile. Every build step shows cargo's progress when cargo
//! compiles anything, with a note when a first build starts (15-25 minutes on 2 cores), and
//! nothing when there is nothing to build (the `build` module); all of it on stderr,
//! so that stdout is the forwarded command's alone (`plan --json`, `session`).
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
                see scenes/own-data/; --base MODEL --pairs OUTCOMES.csv: that model patched
                with real outcomes, out/patched-model/)
  session       a planning session a robot drives over JSON lines on stdin/stdout (next,
                observe, status), re-planned after every outcome; --state FILE resumes;
                --record FILE.csv appends every act's outcome (what train --base reads)
  learning-curve
                gen-data, train and a figure run at growing budgets of labelled rollouts
                (--budgets NxMxT,...: skills x test tasks x trials; default 1,024 to 61,440),
                each model measured on a held-out data set and ADL against the oracle;
                writes out/learning-curve/ (CSV, JSON, chart); rerunning resumes
  outcomes --trace DIR/trace.json --out FILE.csv
                a figure's executed acts as such a CSV of outcomes (--policy, --limit N)
  sim-report    learn skills on sampled tasks, cross-evaluate them, print a JSON summary
  view rollout --task ID [--skill learn|FILE|pretrained:ID] [--seed S] [--trials K] --out F.rrd
                a recording for the rerun viewer (pip install rerun-sdk; rerun F.rrd): the
                world, the block at every physics step, targets, forces, contacts, stiffness,
                depth and outcome of each trial (F.json beside it: the simulator's own data)
  view learn --task ID [--seed S] --out F.rrd
                a skill's learning: the demonstration, each CEM iteration's mean, the scores
  view lego --task PART#IMG [--skill learn|FILE|pretrained:ID] [--trials K] --out F.rrd
                a Lego tapping skill on a task's image: taps, the 3 cm discs, pressed studs
  bench <what>  benchmarks printing medians: plan | sim | train | python (the Python
                package against the CLI: planning n = 100, inference on 10,000 pairs);
                bench sim --mujoco [--repeat N]: ours and MuJoCo's steps per second on the
                same rollouts, side by side, and the ratio (venv target/mujoco-venv)

Commands for developers:
  test          check prerequisites (HiGHS's, Slurm for its end-to-end test, a C++ compiler
                for libFuzzer), then run the whole test suite (cargo test --workspace, then
                fuzz --ci, then test-python, then test-view); cargo test replays the fuzz
                targets' seeds and committed regression inputs
  test-python   build the Python package into target/py-venv (pinned maturin, numpy, pytest)
                and run its pytest suite (crates/adl-py/tests)
  test-view     record a wall and an open-board task for rerun into target/view-test and read
                each .rrd back with rerun's own tools (venv target/view-venv, pinned rerun-sdk)
  fuzz TARGET [--time S] | --all [--time S] | --list
                coverage-guided fuzzing of one input format (or all of them) with
                libFuzzer for S seconds each (default 60); --run FILE... replays inputs;
                --runs N instead of --time: N inputs each, deterministic (fixed seed, one
                process, from the seeds and regressions only)
  fuzz --ci     every target for its committed number of inputs, deterministically: the
                fuzzing step of `test`, whose outcome depends only on the commit
  crash [--kills N]
                kill -9 gen-data, merge, train, figure and a session N times each at random
                moments (default 50) and check the outputs and the resumed runs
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

/// Needed by the fuzz targets on top of [`BUILD`]: libFuzzer is C++, compiled by the
/// `libfuzzer-sys` crate with the machine's C++ compiler.
const FUZZ: [Prerequisite; 1] = [Prerequisite {
    name: "a C++ compiler (c++)",
    why: "libFuzzer (the fuzz targets' engine) builds from source and needs",
    present: || on_path("c++"),
    packages: &["g++"],
}];

fn main() -> ExitCode {
    if let Some(code) = fuzz::as_rustc_wrapper() {
        return code;
    }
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
            .and_then(|()| ensure(&FUZZ))
            .and_then(|()| build::test_targets(&WORKSPACE_TESTS, &args[1..]))
            .and_then(|()| cargo(&[&["test"][..], &WORKSPACE_TESTS].concat(), &args[1..]))
            .and_then(|()| fuzz::ci())
            .and_then(|()| python::test(&[]))
            .and_then(|()| view::test()),
        "test-view" => ensure_prerequisites().and_then(|()| view::test()),
        "view" => ensure_prerequisites().and_then(|()| view::view(&args[1..])),
        "crash" => ensure_prerequisites().and_then(|()| crash(&args[1..])),
        "test-python" => ensure_prerequisites().and_then(|()| python::test(&args[1..])),
        "fuzz" => ensure_prerequisites()
            .and_then(|()| ensure(&FUZZ))
            .and_then(|()| fuzz::run(&args[1..])),
        "bench" if args.get(1).is_some_and(|a| a == "python") => {
            ensure_prerequisites().and_then(|()| python::bench(&args[2..]))
        }
        "bench"
            if args.get(1).is_some_and(|a| a == "sim") && args.iter().any(|a| a == "--mujoco") =>
        {
            let rest: Vec<String> = args[2..]
                .iter()
                .filter(|a| *a != "--mujoco")
                .cloned()
                .collect();
            ensure_prerequisites().and_then(|()| peer::bench(&rest))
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

/// What `cargo xtask test` tests with `cargo test` (the Python bindings are maturin's).
const WORKSPACE_TESTS: [&str; 3] = ["--workspace", "--exclude", "adl-py"];

/// `cargo xtask crash [--kills N]`: the crash tests (`tests/e2e_crash.rs`) with N kills per
/// command (default 50).
fn crash(args: &[String]) -> Result<(), String> {
    let kills = match args {
        [] => "50".to_string(),
        [flag, n] if flag == "--kills" && n.parse::<usize>().is_ok() => n.clone(),
        _ => return Err("usage: cargo xtask crash [--kills N]".into()),
    };
    build::test_targets(&["--package", "adl-e2e", "--test", "e2e_crash"], &[])?;
    let cargo_bin = build::cargo_program();
    let status = Command::new(&cargo_bin)
        .args([
            "test",
            "-p",
            "adl-e2e",
            "--test",
            "e2e_crash",
            "--",
            "--nocapture",
        ])
        .env("ADL_CRASH_KILLS", &kills)
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("cannot run {cargo_bin}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "the crash tests with {kills} kills per command failed ({status})"
        ))
    }
}

/// Build `adl` if anything changed (see the `build` module), then run `adl <command> <rest>`
/// in the workspace root, as `cargo run` would (which would only check the build again).
fn adl(command: &str, rest: &[String]) -> Result<(), String> {
    let bin = build::adl()?;
    let status = Command::new(&bin)
        .arg(command)
        .args(rest)
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("cannot run {}: {e}", bin.display()))?;
    if status.success() {
        Ok(())
    } else {
        // adl already printed its error; only pass the failure on.
        Err(format!("`adl {command}` failed ({status})"))
    }
}

mod build;
mod fuzz;
mod peer;
mod python;
mod view;

fn cargo(args: &[&str], extra: &[String]) -> Result<(), String> {
    let cargo = build::cargo_program();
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

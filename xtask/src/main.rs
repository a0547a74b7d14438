//! `cargo xtask`: the entry point for users and developers.
//!
//! It has no dependencies so that it builds in seconds on a bare machine. Before anything that
//! compiles the workspace it checks the native build prerequisites of HiGHS (`cmake` and
//! `libclang`); where they are missing it installs them with `apt-get` when it can do so
//! non-interactively (as root), and otherwise prints the exact command and exits non-zero.
//!
//! Every command other than `test` is forwarded to the `adl` binary (`crates/adl-cli`), built in
//! the workspace's single, optimised profile.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const HELP: &str = "\
cargo xtask <command> [args]

Commands for users (each forwards to the `adl` binary; `cargo xtask <command> --help` for flags):
  figure        reproduce the paper's block-insertion figure with the committed model
                (plans from the model, executed in the simulator; writes out/figure/)
  plan          plan a task sequence from a problem file (see scenes/example-problem.json)
  gen-data      Algorithm 1: labelled (train task, test task) pairs from the simulator
  merge         join the shards of a sharded gen-data run
  train         train the precondition model (writes models/precond/ by default)
  sim-report    learn skills on sampled tasks, cross-evaluate them, print a JSON summary
  bench <what>  benchmarks printing medians: plan | sim | train

Commands for developers:
  test          check prerequisites, then run the whole test suite (cargo test --workspace)
  prereqs       only check (and if possible install) the native build prerequisites
";

/// Debian packages that HiGHS (built from source by `highs-sys`) needs.
const APT_PACKAGES: [&str; 2] = ["cmake", "libclang-dev"];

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
        "prereqs" => ensure_prerequisites(),
        "test" => ensure_prerequisites().and_then(|()| cargo(&["test", "--workspace"], &args[1..])),
        "bench" => match args.get(1) {
            Some(what) => {
                ensure_prerequisites().and_then(|()| adl(&format!("bench-{what}"), &args[2..]))
            }
            None => Err("usage: cargo xtask bench <plan|sim|train> [args]".to_string()),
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

/// Check for `cmake` and `libclang`; install them with apt-get when possible, else explain.
fn ensure_prerequisites() -> Result<(), String> {
    let missing = missing_prerequisites();
    if missing.is_empty() {
        return Ok(());
    }
    let packages = APT_PACKAGES.join(" ");
    let command = format!("apt-get update && apt-get install -y {packages}");
    let is_root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    if !(is_root && on_path("apt-get")) {
        return Err(format!(
            "HiGHS builds from source and needs {}; install them with: \
             sudo apt-get update && sudo apt-get install -y {packages}",
            missing.join(" and ")
        ));
    }
    eprintln!(
        "xtask: {} missing; installing {packages} with apt-get",
        missing.join(" and ")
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
    install.extend(APT_PACKAGES);
    if !(run(&["update", "-q"]) && run(&install)) {
        return Err(format!(
            "installing the prerequisites failed; run: {command}"
        ));
    }
    let still = missing_prerequisites();
    if still.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} still missing after installing {packages}",
            still.join(" and ")
        ))
    }
}

fn missing_prerequisites() -> Vec<&'static str> {
    let mut missing = Vec::new();
    if !on_path("cmake") {
        missing.push("cmake");
    }
    if !libclang_present() {
        missing.push("libclang");
    }
    missing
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

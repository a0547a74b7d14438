//! Shared helpers of the end-to-end tests (`tests/e2e_*.rs`): they run the `adl` binary as a
//! user would.
//!
//! A test in this package cannot use `env!("CARGO_BIN_EXE_adl")` (the binary belongs to the
//! `adl-cli` package), so the binary is run through `$CARGO run --quiet -p adl-cli --bin adl --`
//! in the workspace root, with the cargo that runs the tests (`CARGO`); after the first call the
//! binary is up to date and cargo only checks freshness.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A command that runs `adl <args>` in the workspace root (not started).
pub fn adl_command(args: &[&str]) -> Command {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let mut command = Command::new(cargo);
    command
        .args(["run", "--quiet", "-p", "adl-cli", "--bin", "adl", "--"])
        .args(args)
        .current_dir(workspace());
    command
}

/// Run `adl <args>` to completion and capture its output.
pub fn adl(args: &[&str]) -> Output {
    adl_command(args).output().expect("cannot run cargo")
}

/// Run `adl <args>` (without `SLURM_ARRAY_TASK_ID` in its environment) and check that it fails
/// with a one-line error on stderr that contains `needle`.
pub fn assert_one_line_error(args: &[&str], needle: &str) {
    let o = adl_command(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .expect("cannot run cargo");
    assert!(!o.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        err.trim().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    assert!(err.contains(needle), "{args:?}: {err}");
}

/// The path of the `adl` binary, built first if needed (`cargo build -p adl-cli --bin adl`),
/// for tests that must signal the process itself (a `cargo run` child would take the signal).
pub fn adl_binary() -> PathBuf {
    static BINARY: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BINARY
        .get_or_init(|| {
            let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
            let out = Command::new(cargo)
                .args([
                    "build",
                    "--quiet",
                    "-p",
                    "adl-cli",
                    "--bin",
                    "adl",
                    "--message-format=json",
                ])
                .current_dir(workspace())
                .output()
                .expect("cannot run cargo");
            assert!(
                out.status.success(),
                "cannot build adl: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let text = String::from_utf8_lossy(&out.stdout);
            let key = "\"executable\":\"";
            let path = text
                .lines()
                .filter(|l| l.contains("\"name\":\"adl\""))
                .find_map(|l| {
                    let start = l.find(key)? + key.len();
                    let end = start + l[start..].find('"')?;
                    Some(PathBuf::from(&l[start..end]))
                })
                .expect("cargo names the adl executable");
            assert!(path.is_file(), "{}", path.display());
            path
        })
        .clone()
}

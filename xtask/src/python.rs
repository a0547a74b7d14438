//! `cargo xtask test-python` and `cargo xtask bench python`: the Python package `adl`
//! (`crates/adl-py`) in a virtual environment under the target directory.
//!
//! Steps, each timed on stderr: create `<target>/py-venv` with `python3` (or `$ADL_PYTHON`) if
//! it is missing; install the pinned tools of `crates/adl-py/requirements-test.txt` when they
//! changed (a copy of the file in the venv says what is installed); build the `adl` binary (the
//! tests compare the package with it; cargo's progress shows when it compiles, see the `build`
//! module); `pip install --no-build-isolation ./crates/adl-py` (maturin, the workspace's dev
//! profile and target directory, so only the bindings compile; pip shows nothing of it, so a
//! line says it started); then pytest, or the benchmark script.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::{build, workspace_root};

const REQUIREMENTS: &str = "crates/adl-py/requirements-test.txt";

/// The target directory cargo uses (`CARGO_TARGET_DIR`, else `<root>/target`).
pub(crate) fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => {
            let dir = PathBuf::from(dir);
            if dir.is_absolute() {
                dir
            } else {
                workspace_root().join(dir)
            }
        }
        None => workspace_root().join("target"),
    }
}

pub(crate) fn run(what: &str, command: &mut Command) -> Result<(), String> {
    let start = Instant::now();
    let status = command
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    eprintln!("xtask: {what}: {:.1} s", start.elapsed().as_secs_f64());
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

/// Create `<target>/<name>` with `python3` (or `$ADL_PYTHON`) if it is missing and install
/// the pinned `requirements` (a file under the workspace root) when they changed since the last
/// install (a copy in the venv says what is installed); `needs` names who needs which Python in
/// the error; `what` names the install step. Returns the venv's python.
pub fn venv(name: &str, requirements: &str, needs: &str, what: &str) -> Result<PathBuf, String> {
    let root = workspace_root();
    let venv = target_dir().join(name);
    let python = venv.join("bin").join("python");
    if !python.is_file() {
        let base = std::env::var("ADL_PYTHON").unwrap_or_else(|_| "python3".to_string());
        run(
            &format!("{base} -m venv {}", venv.display()),
            Command::new(&base).args(["-m", "venv"]).arg(&venv),
        )
        .map_err(|e| {
            format!(
                "{e}; {needs} with venv and pip (Debian: apt-get install python3-venv), or set ADL_PYTHON"
            )
        })?;
    }
    let wanted = std::fs::read_to_string(root.join(requirements))
        .map_err(|e| format!("cannot read {requirements}: {e}"))?;
    let stamp = venv.join(format!("adl-{name}-requirements.txt"));
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        run(
            what,
            Command::new(&python)
                .args(["-m", "pip", "install", "-q", "-r"])
                .arg(root.join(requirements)),
        )?;
        std::fs::write(&stamp, &wanted)
            .map_err(|e| format!("cannot write {}: {e}", stamp.display()))?;
    }
    Ok(python)
}

/// Create the venv, install the pinned tools, build the CLI and install the package; returns
/// the venv's python and the `adl` binary.
fn prepare() -> Result<(PathBuf, PathBuf), String> {
    let root = workspace_root();
    let python = venv(
        "py-venv",
        REQUIREMENTS,
        "the Python tests need CPython >= 3.11",
        "pip install the pinned tools",
    )?;
    let start = Instant::now();
    let adl = build::adl()?;
    eprintln!(
        "xtask: cargo build adl: {:.1} s",
        start.elapsed().as_secs_f64()
    );
    eprintln!(
        "xtask: pip install ./crates/adl-py: maturin builds the bindings (the first time it \
         compiles pyo3, numpy and adl-py, a few minutes on 2 cores; the rest is the adl binary's)"
    );
    run(
        "pip install ./crates/adl-py",
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "-q",
                "--no-build-isolation",
                "--force-reinstall",
                "--no-deps",
            ])
            .arg(root.join("crates/adl-py"))
            .env("CARGO_TARGET_DIR", target_dir())
            .env(
                "PATH",
                path_with(python.parent().expect("the venv's bin directory")),
            ),
    )?;
    Ok((python, adl))
}

/// `PATH` with `dir` first (the build backend runs the venv's `maturin` executable).
fn path_with(dir: &Path) -> std::ffi::OsString {
    let mut dirs = vec![dir.to_path_buf()];
    if let Some(path) = std::env::var_os("PATH") {
        dirs.extend(std::env::split_paths(&path));
    }
    std::env::join_paths(dirs).unwrap_or_default()
}

/// Environment of the tests and the benchmark: the `adl` binary and the workspace root.
fn with_env<'c>(command: &'c mut Command, adl: &Path) -> &'c mut Command {
    command
        .env("ADL_BIN", adl)
        .env("ADL_ROOT", workspace_root())
}

/// `cargo xtask test-python [pytest args]`.
pub fn test(extra: &[String]) -> Result<(), String> {
    let total = Instant::now();
    let (python, adl) = prepare()?;
    let result = run(
        "pytest",
        with_env(
            Command::new(&python)
                .args(["-m", "pytest", "-q", "crates/adl-py/tests"])
                .args(extra),
            &adl,
        ),
    );
    eprintln!(
        "xtask: test-python: {:.1} s in all",
        total.elapsed().as_secs_f64()
    );
    result
}

/// `cargo xtask bench python [script args]`.
pub fn bench(extra: &[String]) -> Result<(), String> {
    let (python, adl) = prepare()?;
    run(
        "bench.py",
        with_env(
            Command::new(&python)
                .arg(Path::new("crates/adl-py/bench/bench.py"))
                .args(extra),
            &adl,
        ),
    )
}

//! `cargo xtask bench sim --mujoco [--repeat N] [--json] [bench-sim flags]`: our rollouts and
//! MuJoCo's on the same geometry, side by side in one run.
//!
//! Builds the `adl` binary, makes `<target>/mujoco-venv` with the pinned packages of
//! `xtask/peer/requirements.txt` (the [`python::venv`] helper), then runs
//! `xtask/peer/mujoco_peer.py`: N rounds (default 3) of `adl bench-sim --workload W.json`
//! (ours, which also writes the rollouts it timed to `<target>/mujoco-peer/workload.json`) and
//! the same rollouts in MuJoCo; it prints the medians of both steps-per-second rates and their
//! ratio. The peer script's docstring says what is the same in both and what differs.

use std::path::Path;
use std::process::Command;

use crate::python::{self, target_dir};
use crate::{build, workspace_root};

const REQUIREMENTS: &str = "xtask/peer/requirements.txt";
const SCRIPT: &str = "xtask/peer/mujoco_peer.py";

/// `cargo xtask bench sim --mujoco ...` (`args`: everything after `sim`, `--mujoco` removed).
pub fn bench(args: &[String]) -> Result<(), String> {
    let mut repeat = "3".to_string();
    let mut json = false;
    let mut rest = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--repeat" => match it.next() {
                Some(n) if n.parse::<usize>().is_ok_and(|n| n >= 1) => repeat = n.clone(),
                _ => return Err("--repeat needs a whole number of rounds, at least 1".into()),
            },
            "--json" => json = true,
            "--workload" => {
                return Err("--workload is set by `bench sim --mujoco` itself".into());
            }
            _ => rest.push(a.clone()),
        }
    }
    let python = python::venv(
        "mujoco-venv",
        REQUIREMENTS,
        "the MuJoCo peer needs CPython >= 3.11",
        "pip install the MuJoCo peer's pinned packages",
    )?;
    let adl = build::adl()?;
    let dir = target_dir().join("mujoco-peer");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut command = Command::new(&python);
    command
        .arg(workspace_root().join(Path::new(SCRIPT)))
        .arg("--adl")
        .arg(&adl)
        .arg("--workload")
        .arg(dir.join("workload.json"))
        .args(["--repeat", &repeat]);
    if json {
        command.arg("--json");
    }
    command.arg("--").args(&rest);
    python::run("mujoco_peer.py", &mut command)
}

//! `cargo xtask view rollout|learn|lego|figure ... --out FILE.rrd` and `cargo xtask test-view`:
//! recordings for the rerun viewer.
//!
//! `view` runs `adl view <what> ... --out FILE.json` (the simulator's recording, written beside
//! the `.rrd`), then `xtask/view/log_rerun.py FILE.json FILE.rrd` in a virtual environment under
//! the target directory (`view-venv`, with the pinned `xtask/view/requirements.txt`: rerun-sdk,
//! numpy, pyarrow; created on first use, reinstalled when the file changes).
//!
//! `test-view` (also the last step of `test`) records a wall task (two trials) and an open-board
//! task (a skill transferred from another task), a learning run and a Lego skill on its own
//! part and on another, and two small figures (block insertion, one sequence, and Lego, two; 4
//! tasks, 2 levels of pre-training, the default policies with the oracle) through `figure` then
//! `view figure`, writes
//! each `.rrd`, and
//! reads each back with rerun's own tools (`xtask/view/check_recording.py`: `rerun rrd verify`,
//! the SDK's `RrdReader`) against the JSON (a figure's also against its own `report.json`);
//! then records the wall task again and checks that
//! the JSON is byte-identical and `rerun rrd compare` finds the two `.rrd` files equal.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use crate::python::{run, target_dir};
use crate::{adl, build, workspace_root};

const REQUIREMENTS: &str = "xtask/view/requirements.txt";
const LOG: &str = "xtask/view/log_rerun.py";
const CHECK: &str = "xtask/view/check_recording.py";

/// `<target>/view-venv` with the pinned requirements (see [`crate::python::venv`]); returns the
/// venv's python.
fn venv() -> Result<PathBuf, String> {
    crate::python::venv(
        "view-venv",
        REQUIREMENTS,
        "view needs CPython >= 3.10",
        "pip install rerun-sdk (xtask/view/requirements.txt)",
    )
}

/// `--out FILE.rrd` (or `--out=FILE.rrd`) of `args`, and the other arguments.
fn split_out(args: &[String]) -> Result<(PathBuf, Vec<String>), String> {
    let mut out = None;
    let mut rest = Vec::new();
    let mut k = 0;
    while k < args.len() {
        let a = &args[k];
        if a == "--out" {
            out = Some(
                args.get(k + 1)
                    .ok_or("--out needs a value (FILE.rrd)")?
                    .clone(),
            );
            k += 2;
            continue;
        }
        match a.strip_prefix("--out=") {
            Some(v) => out = Some(v.to_string()),
            None => rest.push(a.clone()),
        }
        k += 1;
    }
    let out = PathBuf::from(out.ok_or("view needs --out FILE.rrd")?);
    if out.extension().is_none_or(|e| e != "rrd") {
        return Err(format!("--out {} must end in .rrd", out.display()));
    }
    Ok((out, rest))
}

/// Log the JSON recording `json` into `rrd` with the venv's `python`.
fn log(python: &Path, json: &Path, rrd: &Path) -> Result<(), String> {
    run(
        &format!("log {} to rerun", json.display()),
        Command::new(python)
            .arg(workspace_root().join(LOG))
            .arg(json)
            .arg(rrd),
    )
}

/// `path` resolved like every other path of a forwarded command: from the workspace root,
/// where `adl` runs.
fn absolute(path: &Path) -> PathBuf {
    workspace_root().join(path)
}

/// `cargo xtask view rollout|learn|lego|figure [adl view flags] --out FILE.rrd`.
pub fn view(args: &[String]) -> Result<(), String> {
    let what = args.first().map(String::as_str);
    if !matches!(what, Some("rollout" | "learn" | "lego" | "figure")) {
        return Err(
            "usage: cargo xtask view (rollout | learn | lego) --task ID [...] --out FILE.rrd, \
             or cargo xtask view figure [--dir FIGURE_DIR] --out FILE.rrd \
             (cargo xtask view rollout --help for the flags)"
                .into(),
        );
    }
    if args.iter().any(|a| a == "--help" || a == "-h") {
        return adl("view", args);
    }
    let (rrd, rest) = split_out(&args[1..])?;
    let rrd = absolute(&rrd);
    let json = rrd.with_extension("json");
    let mut adl_args = vec![args[0].clone()];
    adl_args.extend(rest);
    adl_args.extend(["--out".to_string(), json.display().to_string()]);
    // The simulator first: a bad task id or skill file fails before any Python is installed.
    adl("view", &adl_args)?;
    let python = venv()?;
    log(&python, &json, &rrd)?;
    let size = std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0);
    println!(
        "wrote {} ({size} bytes; the JSON it was logged from: {}); open it with: rerun {}",
        rrd.display(),
        json.display(),
        rrd.display()
    );
    Ok(())
}

/// `cargo xtask test-view`.
pub fn test() -> Result<(), String> {
    let total = Instant::now();
    let python = venv()?;
    let adl_bin = build::adl()?;
    let dir = target_dir().join("view-test");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let record = |name: &str, args: &[&str]| -> Result<(PathBuf, PathBuf), String> {
        let json = dir.join(format!("{name}.json"));
        let rrd = dir.join(format!("{name}.rrd"));
        run(
            &format!("adl view {}", args.join(" ")),
            Command::new(&adl_bin)
                .arg("view")
                .args(args)
                .arg("--out")
                .arg(&json),
        )?;
        log(&python, &json, &rrd)?;
        run(
            &format!("check {name}.rrd"),
            Command::new(&python)
                .arg(workspace_root().join(CHECK))
                .arg(&json)
                .arg(&rrd),
        )?;
        Ok((json, rrd))
    };
    // A slot 8 mm from a wall (family pz), learned there; an open-board slot with the wall
    // task's skill (a transfer).
    let wall = "env1@-0.0750,0.0400";
    let (wall_json, wall_rrd) = record(
        "wall",
        &["rollout", "--task", wall, "--trials", "2", "--seed", "3"],
    )?;
    record(
        "open",
        &[
            "rollout",
            "--task",
            "env2@0.0734,-0.0412",
            "--skill",
            &format!("pretrained:{wall}"),
            "--seed",
            "3",
        ],
    )?;
    record("learn", &["learn", "--task", wall, "--seed", "3"])?;
    // A Lego skill on its own part's image, and a 4 x 4 plate's skill on the L.
    record(
        "lego",
        &["lego", "--task", "l-6x6#3", "--trials", "2", "--seed", "3"],
    )?;
    record(
        "lego-transfer",
        &[
            "lego",
            "--task",
            "l-6x6#3",
            "--skill",
            "pretrained:plate-4x4#1",
            "--seed",
            "3",
        ],
    )?;
    let (again_json, again_rrd) = record(
        "wall-again",
        &["rollout", "--task", wall, "--trials", "2", "--seed", "3"],
    )?;
    // Small figures, then their recordings: block insertion (2 levels, so pretrained skills
    // act and the pool tables are shown) and Lego.
    let figure = |name: &str, flags: &[&str]| -> Result<(), String> {
        let fig_dir = dir.join(name);
        run(
            &format!("adl figure {}", flags.join(" ")),
            Command::new(&adl_bin)
                .arg("figure")
                .args(flags)
                .arg("--out")
                .arg(&fig_dir)
                .stdout(std::process::Stdio::null()),
        )?;
        let dir_arg = fig_dir.display().to_string();
        let (_, rrd) = record(name, &["figure", "--dir", &dir_arg])?;
        let size = std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0);
        eprintln!("xtask: test-view: {name}.rrd is {size} bytes");
        Ok(())
    };
    let small = |sequences: &'static str| {
        [
            "--pretrained",
            "0,2",
            "--sequences",
            sequences,
            "--tasks",
            "4",
            "--oracle-rollouts",
            "2",
            "--seed",
            "3",
        ]
    };
    // One block-insertion sequence (its 6 skills take the CEM learner most of 10 s), two Lego
    // ones (a second).
    figure("figure", &small("1"))?;
    let mut lego = vec!["--domain", "lego"];
    lego.extend(small("2"));
    figure("figure-lego", &lego)?;
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    if read(&wall_json)? != read(&again_json)? {
        return Err("the same request gave different JSON recordings".into());
    }
    let rerun = python.with_file_name("rerun");
    run(
        "rerun rrd compare wall.rrd wall-again.rrd",
        Command::new(rerun)
            .args(["rrd", "compare"])
            .arg(&wall_rrd)
            .arg(&again_rrd),
    )?;
    eprintln!(
        "xtask: test-view: {:.1} s in all",
        total.elapsed().as_secs_f64()
    );
    Ok(())
}

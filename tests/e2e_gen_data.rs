//! End-to-end tests of `adl gen-data` on the block-insertion simulator: a run killed part-way
//! and rerun gives the same files as an uninterrupted run; bad flags are one-line errors.
//!
//! The binary runs through `adl_e2e::adl` (see `tests/lib.rs`).

use std::path::Path;
use std::process::{Output, Stdio};

use adl_e2e::{adl, adl_command, assert_one_line_error};
use std::time::{Duration, Instant};

fn identity(dir: &Path) -> Vec<Vec<u8>> {
    adl_data::dataset::identity(dir).unwrap()
}

const SMALL: [&str; 8] = ["--m", "4", "--n", "4", "--trials", "2", "--seed", "7"];

fn gen_data(out: &Path, extra: &[&str]) -> Output {
    let out = out.display().to_string();
    let mut args = vec!["gen-data"];
    args.extend(SMALL);
    args.extend(["--out", out.as_str()]);
    args.extend(extra);
    adl(&args)
}

#[test]
fn killed_run_resumes_to_the_same_data_set() {
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("full");
    let o = gen_data(&full, &["--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // Start the same run elsewhere on one thread and kill it once the first skill is on disk.
    let part = tmp.path().join("part");
    let part_s = part.display().to_string();
    let mut args = vec!["gen-data"];
    args.extend(SMALL);
    args.extend(["--out", part_s.as_str(), "--threads", "1"]);
    let mut child = adl_command(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let mut killed_early = false;
    while started.elapsed() < Duration::from_secs(300) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        let finished = std::fs::read_dir(part.join("progress"))
            .map(|d| {
                d.flatten()
                    .filter(|e| e.file_name().to_string_lossy().starts_with("iter-"))
                    .count()
            })
            .unwrap_or(0);
        if finished >= 1 {
            child.kill().unwrap();
            killed_early = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait().unwrap();
    assert!(
        killed_early,
        "the run finished before it could be interrupted"
    );
    assert!(
        !part.join("manifest.json").exists(),
        "an interrupted run must not look complete"
    );

    let o = gen_data(&part, &["--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        log.contains("resum"),
        "the rerun should report resuming: {log}"
    );
    assert_eq!(identity(&full), identity(&part));
}

#[test]
fn slurm_scripts_refuse_bad_flags_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s").display().to_string();
    for (flags, needle) in [
        (vec!["--shards", "0"], "--shards"),
        (vec!["--shards", "2", "--cpus", "0"], "--cpus"),
        (vec!["--shards", "2", "--time", "1 h"], "--time"),
        (vec!["--shards", "2", "--n", "0"], "--n"),
    ] {
        let mut args = vec!["slurm", "gen-data", "--script-dir", dir.as_str()];
        args.extend(flags.iter().copied());
        assert_one_line_error(&args, needle);
    }
    assert!(!tmp.path().join("s").exists(), "no scripts for bad flags");
}

#[test]
fn bad_flags_are_one_line_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x").display().to_string();
    for (flags, needle) in [
        (vec!["--n", "0"], "--n"),
        (vec!["--m", "0"], "--m"),
        (vec!["--trials", "0"], "--trials"),
        (vec!["--shard", "3/3"], "out of range"),
        (vec!["--shard", "auto"], "SLURM_ARRAY_TASK_ID is not set"),
        (
            vec!["--scenes", "/nonexistent/scenes"],
            "/nonexistent/scenes",
        ),
        (vec!["--acquire", "40", "--batches", "1"], "at least 2"),
        (vec!["--acquire", "40", "--shard", "0/2"], "one machine"),
        (
            vec!["--n", "2", "--m", "2", "--trials", "1", "--acquire", "4"],
            "uniform gen-data",
        ),
        (vec!["--batches", "3"], "--acquire"),
    ] {
        let mut args = vec!["gen-data", "--out", out.as_str()];
        args.extend(flags.iter().copied());
        assert_one_line_error(&args, needle);
    }
    assert!(!tmp.path().join("x").join("manifest.json").exists());
}

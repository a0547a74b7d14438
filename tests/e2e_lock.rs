//! One writer per directory: a second `gen-data`, `train` or `figure` pointed at a directory
//! another process is writing, or a second `session` on the state file another session keeps,
//! is refused with a one-line error naming that process, and the lock a killed (SIGKILL)
//! writer leaves behind does not block the next run.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use adl_e2e::{adl_binary, workspace};

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn start(args: &[String]) -> Child {
    Command::new(adl_binary())
        .args(args)
        .current_dir(workspace())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("cannot run adl")
}

fn run(args: &[String]) -> std::process::Output {
    Command::new(adl_binary())
        .args(args)
        .current_dir(workspace())
        .output()
        .expect("cannot run adl")
}

/// Wait until the lock file `lock` names process `pid` (the writer has locked its directory).
fn wait_for_lock(lock: &Path, pid: u32, child: &mut Child) {
    let start = Instant::now();
    let want = format!("process {pid} (");
    while !std::fs::read_to_string(lock).is_ok_and(|t| t.starts_with(&want)) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the first writer ended before it was seen holding {}",
            lock.display()
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no lock appeared"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// While `first` writes `dir`, `second` is refused naming it; `first` killed with SIGKILL,
/// `again` runs as if no lock were there.
fn second_refused_then_stale_lock_ignored(
    dir: &Path,
    first: &[String],
    second: &[String],
    again: &[String],
) {
    let lock = dir.parent().unwrap().join(format!(
        ".{}.lock",
        dir.file_name().unwrap().to_string_lossy()
    ));
    let mut child = start(first);
    let pid = child.id();
    wait_for_lock(&lock, pid, &mut child);
    let o = run(second);
    assert!(!o.status.success(), "{second:?} ran beside {first:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(
        err.contains(&format!("is being written by process {pid} (")) && err.contains(&first[0]),
        "{second:?}: {err}"
    );
    assert!(
        child.try_wait().unwrap().is_none(),
        "the first writer ended before the second ran"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    // The kill leaves the lock file with the dead writer's record; it does not block.
    assert!(
        std::fs::read_to_string(&lock)
            .unwrap()
            .starts_with(&format!("process {pid} ("))
    );
    let o = run(again);
    assert!(
        o.status.success(),
        "{again:?} after the writer was killed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn args(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

#[test]
fn a_second_writer_is_refused_and_a_killed_writers_lock_does_not_block() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let data = t.join("data");
    let data_s = s(&data);
    // gen-data: a long run holds the directory; a short one into it is refused; after the
    // kill the same run resumes.
    let long = args(&[
        "gen-data",
        "--domain",
        "lego",
        "--m",
        "40",
        "--n",
        "60",
        "--trials",
        "3",
        "--threads",
        "1",
        "--out",
        &data_s,
    ]);
    let short = args(&[
        "gen-data", "--domain", "lego", "--m", "2", "--n", "2", "--out", &data_s,
    ]);
    second_refused_then_stale_lock_ignored(&data, &long, &short, &long);

    // train: the same with the model directory.
    let model = t.join("model");
    let model_s = s(&model);
    let train = |epochs: &str| {
        args(&[
            "train", "--domain", "lego", "--data", &data_s, "--epochs", epochs, "--out", &model_s,
        ])
    };
    second_refused_then_stale_lock_ignored(&model, &train("100000"), &train("5"), &train("5"));

    // figure: the same with its output directory.
    let fig = t.join("figure");
    let fig_s = s(&fig);
    let figure = |sequences: &str| {
        args(&[
            "figure",
            "--domain",
            "lego",
            "--model",
            &model_s,
            "--sequences",
            sequences,
            "--out",
            &fig_s,
        ])
    };
    second_refused_then_stale_lock_ignored(&fig, &figure("4000"), &figure("2"), &figure("2"));
}

#[test]
fn a_second_session_on_a_state_file_is_refused_and_a_killed_sessions_lock_does_not_block() {
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("state.json");
    let lock = tmp.path().join(".state.json.lock");
    let session = |stdin: Stdio| {
        Command::new(adl_binary())
            .args([
                "session",
                "--problem",
                "scenes/example-problem.json",
                "--state",
            ])
            .arg(&state)
            .current_dir(workspace())
            .stdin(stdin)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("cannot run adl")
    };
    // The first session answers a line (its state file written), then waits for the next.
    let mut first = session(Stdio::piped());
    let pid = first.id();
    let mut to_first = first.stdin.take().unwrap();
    std::io::Write::write_all(&mut to_first, b"{\"op\":\"next\"}\n").unwrap();
    let mut answer = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(first.stdout.as_mut().unwrap()),
        &mut answer,
    )
    .unwrap();
    assert!(answer.contains("\"action\""), "{answer}");
    assert!(state.is_file());
    assert!(
        std::fs::read_to_string(&lock)
            .unwrap()
            .starts_with(&format!("process {pid} ("))
    );
    // A second session on the same file is refused, before it reads a line.
    let second = session(Stdio::null()).wait_with_output().unwrap();
    assert!(
        !second.status.success(),
        "a second session ran beside the first"
    );
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(
        err.contains(&format!("is being written by process {pid} (")) && err.contains("session"),
        "{err}"
    );
    assert!(second.stdout.is_empty());
    // Killed (SIGKILL), the first leaves its lock file; the next session resumes the state.
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(
        std::fs::read_to_string(&lock)
            .unwrap()
            .starts_with(&format!("process {pid} ("))
    );
    let mut again = session(Stdio::piped());
    let mut to_again = again.stdin.take().unwrap();
    std::io::Write::write_all(&mut to_again, b"{\"op\":\"status\"}\n").unwrap();
    drop(to_again);
    let o = again.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let status: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Resumed: the decision the first session gave is still pending.
    assert!(status["pending"].is_string(), "{status}");
    drop(to_first);
}

//! Crash tests: `gen-data` (uniform and `--acquire`), `merge`, `train`, `figure` and a `session` with `--state`, each
//! killed with SIGKILL at random moments, over and over. After every kill each output file is
//! absent, the old one or a whole new one (a model directory as a whole: absent, the old
//! model or the new one); after the last kill a rerun finishes, leaves no temporary behind and
//! gives the bytes of an uninterrupted run.
//!
//! Timing fields differ between any two runs and are compared as zero: the manifest's `run`
//! (wall clock, learn and evaluate seconds, rollouts per second), `learn_s` and `evaluate_s` of
//! gen-data's `progress/iter-*.json`, `wall_clock_s` of its `progress/shard-*.json`,
//! `train_s` and `evaluate_s` of `--acquire`'s `progress/batch-*.json`, and
//! `train_seconds` of a model's `metrics.json`. Everything else is compared byte for byte.
//!
//! Kills per command: `ADL_CRASH_KILLS` (default 4; `cargo xtask crash --kills N` runs this
//! test with N), at moments drawn from a fixed seed (`ADL_CRASH_SEED`, default 1) over 1.2
//! times the length of an uninterrupted run.

use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use adl_e2e::{adl_binary, workspace};
use serde_json::Value;

fn kills() -> usize {
    std::env::var("ADL_CRASH_KILLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4)
}

/// The kill moments' generator (SplitMix64).
struct Moments(u64);

impl Moments {
    fn new(stream: u64) -> Moments {
        let seed = std::env::var("ADL_CRASH_SEED")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(1u64);
        Moments(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ stream)
    }

    /// A moment in `[0, 1.2 * of)`.
    fn within(&mut self, of: Duration) -> Duration {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        let u = (z ^ (z >> 31)) as f64 / u64::MAX as f64;
        of.mul_f64(1.2 * u)
    }
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Run `adl args` to completion; returns how long it took (the binary built beforehand).
fn run(args: &[String]) -> Duration {
    let binary = adl_binary();
    let start = Instant::now();
    let out = Command::new(binary)
        .args(args)
        .current_dir(workspace())
        .output()
        .expect("cannot run adl");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    start.elapsed()
}

/// Start `adl args` and SIGKILL it after `delay`; false when it had finished before.
fn kill_after(args: &[String], delay: Duration) -> bool {
    let mut child = Command::new(adl_binary())
        .args(args)
        .current_dir(workspace())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("cannot run adl");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("cannot wait for adl") {
            assert!(status.success(), "{args:?} failed on its own: {status}");
            return false;
        }
        if start.elapsed() >= delay {
            break;
        }
        std::thread::sleep(Duration::from_millis(2).min(delay - start.elapsed()));
    }
    child.kill().expect("cannot kill adl");
    child.wait().expect("cannot wait for adl");
    true
}

/// Whether a file name is a temporary of an interrupted write or swap, or a lock file.
fn is_temporary(name: &str) -> bool {
    name.starts_with(adl_data::fsutil::TEMP_PREFIX)
        || name.ends_with(".lock")
        || name.contains(".new-")
        || name.contains(".old-")
}

/// The files under `dir` (relative path -> bytes with timing fields zeroed), temporaries
/// apart; also returns the temporaries found.
fn snapshot(dir: &Path) -> (BTreeMap<String, Vec<u8>>, Vec<String>) {
    let mut files = BTreeMap::new();
    let mut temporaries = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let rel = path
                .strip_prefix(dir)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let name = entry.file_name().to_string_lossy().into_owned();
            if is_temporary(&name) {
                temporaries.push(rel);
            } else if path.is_dir() {
                stack.push(path);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                files.insert(rel.clone(), without_timings(&rel, bytes));
            }
        }
    }
    (files, temporaries)
}

/// `bytes` of file `rel` with its timing fields set to 0 (see the module documentation).
fn without_timings(rel: &str, bytes: Vec<u8>) -> Vec<u8> {
    let name = rel.rsplit('/').next().unwrap_or(rel);
    let fields: &[&str] = match name {
        "manifest.json" => &["run"],
        "metrics.json" => &["train_seconds"],
        n if n.starts_with("iter-") => &["learn_s", "evaluate_s"],
        n if n.starts_with("shard-") => &["wall_clock_s"],
        n if n.starts_with("batch-") => &["train_s", "evaluate_s"],
        _ => return bytes,
    };
    let mut value: Value =
        serde_json::from_slice(&bytes).unwrap_or_else(|e| panic!("{rel} is not whole JSON ({e})"));
    for f in fields {
        let slot = value
            .get_mut(*f)
            .unwrap_or_else(|| panic!("{rel} has no {f}"));
        *slot = Value::from(0);
    }
    serde_json::to_vec(&value).unwrap()
}

/// Every file of `now` is one of `old` or of `new` (same path, same bytes).
fn each_file_old_or_new(
    now: &BTreeMap<String, Vec<u8>>,
    old: &BTreeMap<String, Vec<u8>>,
    new: &BTreeMap<String, Vec<u8>>,
    what: &str,
) {
    for (rel, bytes) in now {
        let is_old = old.get(rel) == Some(bytes);
        let is_new = new.get(rel) == Some(bytes);
        assert!(
            is_old || is_new,
            "{what}: {rel} is neither the old file nor the new one ({} bytes)",
            bytes.len()
        );
    }
}

/// What [`kill_repeatedly`] did.
struct Kills {
    /// Kills that hit a running process.
    hits: usize,
    /// Runs started.
    runs: usize,
    /// Runs (resumed or not) that finished before their kill, and the final run: each ended
    /// with the bytes of an uninterrupted run.
    finished: usize,
}

/// Start `args` again and again, each time SIGKILLed at a random moment in `[0, 1.2 length)`,
/// until `kills()` kills have hit a running process (at most `10 kills() + 20` runs): each run
/// resumes what the killed ones left. `check(k)` runs after every kill; when a run finishes
/// before its kill, `finished()` checks what it left and `reset()` puts the outputs back as
/// they were before the first run, so that the next kills hit a run again. A last run
/// finishes what the kills left, and `finished()` checks it.
fn kill_repeatedly(
    args: &[String],
    length: Duration,
    stream: u64,
    check: &dyn Fn(usize),
    finished: &dyn Fn(),
    reset: &dyn Fn(),
) -> Kills {
    let mut moments = Moments::new(stream);
    let mut k = Kills {
        hits: 0,
        runs: 0,
        finished: 0,
    };
    while k.hits < kills() && k.runs < 10 * kills() + 20 {
        k.runs += 1;
        if kill_after(args, moments.within(length)) {
            check(k.hits);
            k.hits += 1;
        } else {
            finished();
            k.finished += 1;
            reset();
        }
    }
    run(args);
    finished();
    k.finished += 1;
    eprintln!(
        "{}: {} kills hit a running process ({} runs; {} finished runs, each with the bytes of an uninterrupted run)",
        args[0], k.hits, k.runs, k.finished
    );
    assert!(
        k.hits > 0 || kills() == 0,
        "no kill hit a running {}",
        args[0]
    );
    k
}

/// A copy of directory `from` at `to` (`to` removed first; nothing when `from` is absent).
fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    if !from.exists() {
        return;
    }
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap().flatten() {
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Gen-data's arguments: a small Lego run.
fn gen_data_args(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "gen-data",
        "--domain",
        "lego",
        "--m",
        "12",
        "--n",
        "10",
        "--trials",
        "2",
        "--threads",
        "2",
        "--out",
    ]
    .map(String::from)
    .to_vec();
    a.push(s(out));
    a.extend(extra.iter().map(|e| e.to_string()));
    a
}

#[test]
fn killed_gen_data_merge_train_and_figure_leave_whole_files_and_resume_to_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();

    // gen-data: nothing old; every file absent or whole new, progress files included.
    let reference = t.join("data");
    let length = run(&gen_data_args(&reference, &[]));
    let (want, _) = snapshot(&reference);
    assert!(want.contains_key("manifest.json") && want.contains_key("pairs.csv"));
    let killed = t.join("data-killed");
    let args = gen_data_args(&killed, &[]);
    let check = |k: usize| {
        let (now, _) = snapshot(&killed);
        each_file_old_or_new(&now, &BTreeMap::new(), &want, &format!("gen-data kill {k}"));
    };
    let finished = || {
        let (got, temporaries) = snapshot(&killed);
        assert_eq!(got, want, "gen-data resumed to other bytes");
        assert!(temporaries.is_empty(), "{temporaries:?}");
    };
    let reset = || {
        let _ = std::fs::remove_dir_all(&killed);
    };
    kill_repeatedly(&args, length, 1, &check, &finished, &reset);

    // gen-data --acquire: batches chosen by a model; the same, batch files included.
    let acquire = ["--acquire", "100", "--batches", "3"];
    let reference = t.join("acquired");
    let length = run(&gen_data_args(&reference, &acquire));
    let (want_acquired, _) = snapshot(&reference);
    assert!(want_acquired.contains_key("progress/batch-02.json"));
    let killed = t.join("acquired-killed");
    let args = gen_data_args(&killed, &acquire);
    let check = |k: usize| {
        let (now, _) = snapshot(&killed);
        each_file_old_or_new(
            &now,
            &BTreeMap::new(),
            &want_acquired,
            &format!("gen-data --acquire kill {k}"),
        );
    };
    let finished = || {
        let (got, temporaries) = snapshot(&killed);
        assert_eq!(
            got, want_acquired,
            "gen-data --acquire resumed to other bytes"
        );
        assert!(temporaries.is_empty(), "{temporaries:?}");
    };
    let reset = || {
        let _ = std::fs::remove_dir_all(&killed);
    };
    kill_repeatedly(&args, length, 7, &check, &finished, &reset);

    // merge: two shards joined; every file absent or whole new.
    let shards: Vec<PathBuf> = (0..2).map(|i| t.join(format!("shard-{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        run(&gen_data_args(dir, &["--shard", &format!("{i}/2")]));
    }
    let merge_args = |out: &Path| -> Vec<String> {
        let mut a = vec!["merge".to_string(), "--out".into(), s(out)];
        a.extend(shards.iter().map(|d| s(d)));
        a
    };
    let merged = t.join("merged");
    let length = run(&merge_args(&merged));
    let (want_merged, _) = snapshot(&merged);
    // The merged data set is the one-machine data set (the shard files aside).
    for name in ["pairs.csv", "tasks.json", "skills.json", "manifest.json"] {
        assert_eq!(want_merged.get(name), want.get(name), "{name}");
    }
    let killed = t.join("merged-killed");
    let check = |k: usize| {
        let (now, _) = snapshot(&killed);
        each_file_old_or_new(
            &now,
            &BTreeMap::new(),
            &want_merged,
            &format!("merge kill {k}"),
        );
    };
    let finished = || {
        let (got, temporaries) = snapshot(&killed);
        assert_eq!(got, want_merged, "merge resumed to other bytes");
        assert!(temporaries.is_empty(), "{temporaries:?}");
    };
    let reset = || {
        let _ = std::fs::remove_dir_all(&killed);
    };
    kill_repeatedly(&merge_args(&killed), length, 2, &check, &finished, &reset);

    // train: an old model in place; after each kill the directory is absent, the old model
    // or the new one, as a whole.
    let train_args = |out: &Path, seed: &str| -> Vec<String> {
        [
            "train",
            "--domain",
            "lego",
            "--data",
            &s(&reference),
            "--epochs",
            "25",
            "--seed",
            seed,
            "--out",
            &s(out),
        ]
        .map(String::from)
        .to_vec()
    };
    let new_model = t.join("model-new");
    let length = run(&train_args(&new_model, "0"));
    let (want_model, _) = snapshot(&new_model);
    let old_dir = t.join("model-old");
    run(&train_args(&old_dir, "1"));
    let (old_model, _) = snapshot(&old_dir);
    let killed = t.join("model");
    copy_dir(&old_dir, &killed);
    assert_ne!(
        old_model, want_model,
        "the old model must differ from the new"
    );
    let check = |k: usize| {
        let (now, _) = snapshot(&killed);
        assert!(
            now.is_empty() || now == old_model || now == want_model,
            "train kill {k}: the model directory is neither absent, the old nor the new model: {:?}",
            now.keys().collect::<Vec<_>>()
        );
    };
    let finished = || {
        assert_eq!(
            snapshot(&killed).0,
            want_model,
            "train resumed to other bytes"
        );
        let left: Vec<String> = std::fs::read_dir(t)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".new-") || n.contains(".old-"))
            .collect();
        assert!(left.is_empty(), "train left {left:?}");
    };
    let reset = || copy_dir(&old_dir, &killed);
    kill_repeatedly(
        &train_args(&killed, "0"),
        length,
        3,
        &check,
        &finished,
        &reset,
    );

    // figure: old files in place (another seed); each file after a kill is the old or the
    // new one.
    let figure_args = |out: &Path, seed: &str| -> Vec<String> {
        [
            "figure",
            "--domain",
            "lego",
            "--quick",
            "--model",
            &s(&new_model),
            "--seed",
            seed,
            "--out",
            &s(out),
        ]
        .map(String::from)
        .to_vec()
    };
    let new_figure = t.join("figure-new");
    let length = run(&figure_args(&new_figure, "1"));
    let (want_figure, _) = snapshot(&new_figure);
    let old_dir = t.join("figure-old");
    run(&figure_args(&old_dir, "2"));
    let (old_figure, _) = snapshot(&old_dir);
    let killed = t.join("figure");
    copy_dir(&old_dir, &killed);
    assert_ne!(
        old_figure.get("report.json"),
        want_figure.get("report.json")
    );
    let check = |k: usize| {
        let (now, temporaries) = snapshot(&killed);
        let names: BTreeSet<&String> = now.keys().collect();
        assert_eq!(
            names,
            old_figure.keys().collect(),
            "figure kill {k}: {temporaries:?}"
        );
        each_file_old_or_new(&now, &old_figure, &want_figure, &format!("figure kill {k}"));
    };
    let finished = || {
        let (got, temporaries) = snapshot(&killed);
        assert_eq!(got, want_figure, "figure resumed to other bytes");
        assert!(temporaries.is_empty(), "{temporaries:?}");
    };
    let reset = || copy_dir(&old_dir, &killed);
    kill_repeatedly(
        &figure_args(&killed, "1"),
        length,
        4,
        &check,
        &finished,
        &reset,
    );
}

/// A robot controller on the example problem: asks where the session is, then answers
/// decisions (an act fails on every third task) until it is done or the process dies. Returns
/// whether it reached the end.
fn drive(state: &Path, kill_at: Option<Duration>) -> bool {
    let problem = workspace().join("scenes/example-problem.json");
    let binary = adl_binary();
    let mut child = Command::new(binary)
        .args(["session", "--problem", &s(&problem), "--state", &s(state)])
        .current_dir(workspace())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("cannot run adl session");
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let pid = child.id();
    // The killer waits for the moment, or for the controller to say that it is through (then
    // it does not kill; the process is reaped below).
    let (through, wait) = std::sync::mpsc::channel::<()>();
    let killer = kill_at.map(|at| {
        std::thread::spawn(move || {
            if wait.recv_timeout(at).is_err() {
                // SIGKILL by pid; the process is not reaped before this thread is joined.
                let _ = Command::new("kill")
                    .args(["-KILL", &pid.to_string()])
                    .status();
            }
        })
    });
    let mut ask = |line: String| -> Option<Value> {
        writeln!(stdin, "{line}").ok()?;
        stdin.flush().ok()?;
        let mut answer = String::new();
        stdout.read_line(&mut answer).ok()?;
        serde_json::from_str(&answer).ok()
    };
    let mut done = false;
    if let Some(status) = ask(r#"{"op":"status"}"#.into()) {
        let mut pending = status["pending"].as_str().map(String::from);
        let mut k = status["done"].as_u64().unwrap_or(0);
        loop {
            let Some(task) = pending.take() else {
                let Some(next) = ask(r#"{"op":"next"}"#.into()) else {
                    break;
                };
                if next["done"] == true {
                    done = true;
                    break;
                }
                pending = next["task"].as_str().map(String::from);
                continue;
            };
            // An act's outcome depends on its position, the same in every run (the session
            // ignores `success` for a delegation or a demonstration).
            let line = serde_json::json!({"op": "observe", "task": task, "success": k % 3 != 2});
            let Some(answer) = ask(line.to_string()) else {
                break;
            };
            assert!(answer.get("error").is_none(), "{answer}");
            k += 1;
        }
    }
    drop(stdin);
    let _ = through.send(());
    if let Some(k) = killer {
        k.join().unwrap();
    }
    if !done {
        // Killed, or (should an answer have been lost) ended here.
        let _ = child.kill();
    }
    let _ = child.wait();
    done
}

#[test]
fn a_killed_session_leaves_a_state_it_passed_through_and_resumes_to_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    // The uninterrupted run, and every state it passes through (the state file's bytes after
    // each line that changed it are those of the run's states in order).
    let reference = tmp.path().join("reference.json");
    adl_binary();
    let start = Instant::now();
    assert!(drive(&reference, None));
    let length = start.elapsed();
    let want = std::fs::read(&reference).unwrap();
    let session: Value = serde_json::from_slice(&want).unwrap();
    assert_eq!(session["steps"].as_array().unwrap().len(), 9);

    let killed = tmp.path().join("state.json");
    let mut moments = Moments::new(5);
    let mut seen_steps = BTreeSet::new();
    let (mut hits, mut runs, mut finished) = (0, 0, 0);
    // As for the commands: runs until kills() kills hit a running session; a run that reaches
    // the end must have the reference's bytes, and the next one starts afresh.
    while hits < kills() && runs < 10 * kills() + 20 {
        runs += 1;
        if drive(&killed, Some(moments.within(length))) {
            assert_eq!(
                std::fs::read(&killed).unwrap(),
                want,
                "a resumed session ended in other bytes"
            );
            finished += 1;
            std::fs::remove_file(&killed).unwrap();
            continue;
        }
        hits += 1;
        if killed.exists() {
            let bytes = std::fs::read(&killed).unwrap();
            let state: Value = serde_json::from_slice(&bytes)
                .unwrap_or_else(|e| panic!("kill {hits}: the state file is not whole ({e})"));
            // What it holds so far is the reference's beginning.
            let steps = state["steps"].as_array().unwrap();
            let want_steps = session["steps"].as_array().unwrap();
            assert_eq!(steps[..], want_steps[..steps.len()], "kill {hits}");
            seen_steps.insert(steps.len());
        } else {
            seen_steps.insert(0);
        }
    }
    assert!(drive(&killed, None), "the resumed session did not finish");
    assert_eq!(
        std::fs::read(&killed).unwrap(),
        want,
        "the resumed session ended in other bytes"
    );
    eprintln!(
        "session: {hits} kills hit a running session ({runs} runs; {} finished runs, each with the bytes of an uninterrupted run); the states left held {seen_steps:?} steps",
        finished + 1
    );
    assert!(hits > 0 || kills() == 0, "no kill hit a running session");
}

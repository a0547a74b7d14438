//! End-to-end test of `adl session`: a robot controller (this test, with the block-insertion
//! simulator standing in for the robot) drives a 20-task session over JSON lines; killed
//! midway and resumed from `--state`, it gives the same decisions and total as an
//! uninterrupted run and records the same outcomes (`--record`), which patch the model
//! (`train --base`); protocol errors are one line and change nothing.
//!
//! `cargo test -p adl-e2e --test e2e_session -- --nocapture` prints the transcript.

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Stdio};

use adl_commands::domains::{BlockInsertionEntry, Registered};
use adl_domain::{Domain, derive_seed};
use adl_e2e::{adl_command, workspace};
use serde_json::{Value, json};

/// The robot: the simulator, its tasks, and the skills it holds.
struct Robot<'a> {
    domain: &'a adl_sim::BlockInsertion,
    tasks: HashMap<String, (usize, adl_sim::Task)>,
    skills: HashMap<String, adl_sim::Skill>,
}

impl Robot<'_> {
    /// Act on task `id` with skill `skill` (a library skill `pretrained:<task>` or the id of a
    /// task learned earlier); the noise of the act depends on the task's position only.
    fn act(&self, id: &str, skill: Option<&str>) -> bool {
        let (k, task) = &self.tasks[id];
        let Some(skill) = skill else { return false };
        let name = skill.strip_prefix("pretrained:").unwrap_or(skill);
        let skill = &self.skills[name];
        self.domain
            .execute(skill, task, derive_seed(5, &[*k as u64]))
    }

    /// A demonstration on task `id`: the robot learns its skill.
    fn learn(&mut self, id: &str) {
        let (k, task) = self.tasks[id].clone();
        let skill = self.domain.learn_skill(&task, derive_seed(13, &[k as u64]));
        self.skills.insert(id.to_string(), skill);
    }
}

struct Process {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Process {
    fn start(dir: &Path) -> Process {
        let s = |p: &str| dir.join(p).display().to_string();
        let mut child = adl_command(&[
            "session",
            "--tasks-file",
            &s("tasks.json"),
            "--library",
            &s("library.json"),
            "--state",
            &s("state.json"),
            "--record",
            &s("outcomes.csv"),
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("cannot start adl session");
        let stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        Process {
            child,
            stdin,
            stdout,
        }
    }

    fn say(&mut self, line: &str) -> Value {
        writeln!(self.stdin, "{line}").unwrap();
        self.stdin.flush().unwrap();
        let mut answer = String::new();
        self.stdout.read_line(&mut answer).unwrap();
        assert!(answer.ends_with('\n') && answer.trim().lines().count() == 1);
        serde_json::from_str(&answer).unwrap_or_else(|e| panic!("{answer:?}: {e}"))
    }
}

/// Drive the session until it is done or `stop_after` decisions were observed; returns the
/// transcript (requests and answers) and whether it finished.
fn drive(
    p: &mut Process,
    robot: &mut Robot<'_>,
    stop_after: usize,
    transcript: &mut Vec<String>,
) -> bool {
    for _ in 0..stop_after {
        let request = json!({"op": "next"}).to_string();
        let d = p.say(&request);
        transcript.push(format!("> {request}\n< {d}"));
        if d["done"] == true {
            return true;
        }
        let task = d["task"].as_str().unwrap().to_string();
        let request = match d["action"].as_str().unwrap() {
            "act" => {
                let ok = robot.act(&task, d["skill"].as_str());
                json!({"op": "observe", "task": task, "success": ok})
            }
            "learn" => {
                robot.learn(&task);
                json!({"op": "observe", "task": task})
            }
            _ => json!({"op": "observe", "task": task}),
        }
        .to_string();
        let answer = p.say(&request);
        assert!(answer.get("error").is_none(), "{answer}");
        transcript.push(format!("> {request}\n< {answer}"));
    }
    false
}

#[test]
fn a_robot_drives_a_session_killed_midway_and_resumed_to_the_same_decisions() {
    let root = workspace();
    let (domain, _) = BlockInsertionEntry.load(&root.join("scenes")).unwrap();
    let sample = |stream: u64, k: usize| domain.sample_task(derive_seed(7, &[stream, k as u64]));
    let tasks: Vec<adl_sim::Task> = (0..20).map(|k| sample(0, k)).collect();
    // One pretrained skill, learned on a task whose slot sits by a wall: it works on tasks
    // like its own and fails elsewhere, so the session learns, delegates and sees failures.
    let library: Vec<adl_sim::Task> = (0..50)
        .map(|k| sample(1, k))
        .filter(|t| domain.has_wall_within_reach(t))
        .take(1)
        .collect();
    let library_skills: HashMap<String, adl_sim::Skill> = library
        .iter()
        .enumerate()
        .map(|(k, t)| {
            (
                t.id.clone(),
                domain.learn_skill(t, derive_seed(17, &[k as u64])),
            )
        })
        .collect();
    let list = |ts: &[adl_sim::Task]| -> Value {
        json!({"tasks": ts.iter().map(|t| json!({"id": t.id, "features": domain.features(t)})).collect::<Vec<_>>()})
    };
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("tasks.json"), list(&tasks).to_string()).unwrap();
    std::fs::write(tmp.path().join("library.json"), list(&library).to_string()).unwrap();
    let robot = || Robot {
        domain: &domain,
        tasks: tasks
            .iter()
            .enumerate()
            .map(|(k, t)| (t.id.clone(), (k, t.clone())))
            .collect(),
        skills: library_skills.clone(),
    };

    // Uninterrupted.
    let whole = tmp.path().join("whole");
    std::fs::create_dir(&whole).unwrap();
    for f in ["tasks.json", "library.json"] {
        std::fs::copy(tmp.path().join(f), whole.join(f)).unwrap();
    }
    let mut r = robot();
    let mut p = Process::start(&whole);
    // Protocol errors: one line each, and the state file is not touched.
    for (line, needle) in [
        (
            "{\"op\": \"observe\", \"task\": \"x\", \"success\": true}",
            "no decision is waiting",
        ),
        ("not json", "not a JSON object"),
        ("{\"op\": \"jump\"}", "unknown op"),
        ("{\"op\": \"next\", \"extra\": 1}", "unknown field"),
    ] {
        let a = p.say(line);
        let e = a["error"].as_str().unwrap_or_else(|| panic!("{a}"));
        assert!(e.contains(needle) && e.starts_with("line "), "{e}");
    }
    assert!(!whole.join("state.json").exists(), "errors write nothing");
    let mut transcript = Vec::new();
    assert!(drive(&mut p, &mut r, 100, &mut transcript));
    let status = p.say("{\"op\": \"status\"}");
    drop(p.stdin);
    assert!(p.child.wait().unwrap().success());
    assert_eq!(status["remaining"], 0);
    let total = status["total_cost"].as_f64().unwrap();
    println!("{}", transcript.join("\n"));
    println!("total cost {total}");
    let said = |word: &str| transcript.iter().filter(|t| t.contains(word)).count();
    assert!(
        said("\"action\":\"learn\"") > 0 && said("\"success\":false") > 0,
        "a transcript with a demonstration and a failure"
    );

    // Killed after 8 decisions (a decision handed out and not yet observed), then resumed.
    let mut r = robot();
    let mut p = Process::start(tmp.path());
    let mut first = Vec::new();
    assert!(!drive(&mut p, &mut r, 8, &mut first));
    let pending = p.say("{\"op\": \"next\"}");
    p.child.kill().unwrap();
    p.child.wait().unwrap();
    let mut p = Process::start(tmp.path());
    let again = p.say("{\"op\": \"next\"}");
    assert_eq!(
        again, pending,
        "the decision handed out before the kill, not a new one"
    );
    // Observe it, then go on.
    let task = again["task"].as_str().unwrap().to_string();
    let request = match again["action"].as_str().unwrap() {
        "act" => {
            json!({"op": "observe", "task": task, "success": r.act(&task, again["skill"].as_str())})
        }
        "learn" => {
            r.learn(&task);
            json!({"op": "observe", "task": task})
        }
        _ => json!({"op": "observe", "task": task}),
    };
    let answer = p.say(&request.to_string());
    let mut rest = vec![
        format!("> {}\n< {again}", json!({"op": "next"})),
        format!("> {request}\n< {answer}"),
    ];
    assert!(drive(&mut p, &mut r, 100, &mut rest));
    let status = p.say("{\"op\": \"status\"}");
    drop(p.stdin);
    assert!(p.child.wait().unwrap().success());
    first.extend(rest);
    assert_eq!(
        first, transcript,
        "the same decisions and answers as the uninterrupted run"
    );
    assert_eq!(status["total_cost"].as_f64().unwrap(), total);

    // The outcomes recorded: one row per act, as the robot reported it, the same after the
    // kill and resume; the file patches the model.
    let recorded = std::fs::read_to_string(whole.join("outcomes.csv")).unwrap();
    assert_eq!(
        recorded,
        std::fs::read_to_string(tmp.path().join("outcomes.csv")).unwrap(),
        "the resumed session records what the uninterrupted one did"
    );
    let acts: Vec<bool> = transcript
        .iter()
        .filter_map(|t| {
            let request: Value =
                serde_json::from_str(t.lines().next()?.strip_prefix("> ")?).ok()?;
            request["success"].as_bool()
        })
        .collect();
    let mut lines = recorded.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let success = header.iter().position(|h| *h == "success").unwrap();
    let outcomes: Vec<bool> = lines
        .map(|l| l.split(',').nth(success).unwrap() == "1")
        .collect();
    assert_eq!(outcomes, acts, "{recorded}");
    assert!(header.contains(&"train_task") && header.iter().any(|h| h.starts_with("skill_")));
    let out = tmp.path().join("patched");
    let o = adl_e2e::adl(&[
        "train",
        "--base",
        "models/precond",
        "--pairs",
        &whole.join("outcomes.csv").display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains(&format!("patched on {} outcomes", acts.len())),
        "{said}"
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("patch.json")).unwrap()).unwrap();
    assert_eq!(report["outcomes"].as_f64().unwrap(), acts.len() as f64);
    let config: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("config.json")).unwrap()).unwrap();
    assert_eq!(config["patch"], report["patch"]);
    // A problem file has no features to record.
    adl_e2e::assert_one_line_error(
        &[
            "session",
            "--problem",
            "scenes/example-problem.json",
            "--record",
            &tmp.path().join("x.csv").display().to_string(),
        ],
        "--record needs tasks given by feature vectors",
    );
}

//! End-to-end tests of `adl plan`: the example problem plans, `--json` parses, bad files exit
//! non-zero with a one-line error naming the field.
//!
//! The binary runs through `adl_e2e::adl` (see `tests/lib.rs`).

use std::process::Output;

use adl_e2e::{adl, workspace};

fn example() -> String {
    workspace()
        .join("scenes/example-problem.json")
        .display()
        .to_string()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn plan_json_parses_and_adl_is_optimal() {
    let out = adl(&["plan", "--problem", &example(), "--policy", "adl", "--json"]);
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON output");
    assert_eq!(v["policy"], "adl");
    assert_eq!(v["status"], "optimal");
    let decisions = v["decisions"].as_array().unwrap();
    assert_eq!(decisions.len(), 9);
    let total: f64 = decisions
        .iter()
        .map(|d| d["expected_cost"].as_f64().unwrap())
        .sum();
    assert!((total - v["expected_cost"].as_f64().unwrap()).abs() < 1e-6);
    for d in decisions {
        let action = d["action"].as_str().unwrap();
        assert!(["act", "delegate", "learn"].contains(&action));
        assert_eq!(d["skill"].is_null(), action != "act");
    }
}

#[test]
fn plan_all_json_is_a_list_and_adl_is_cheapest() {
    let out = adl(&["plan", "--problem", &example(), "--policy", "all", "--json"]);
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON output");
    let plans = v.as_array().unwrap();
    let cost = |name: &str| {
        plans.iter().find(|p| p["policy"] == name).unwrap()["expected_cost"]
            .as_f64()
            .unwrap()
    };
    assert!((cost("adl") - cost("exact")).abs() < 1e-6);
    for p in plans {
        assert!(cost("adl") <= p["expected_cost"].as_f64().unwrap() + 1e-6);
    }
}

#[test]
fn plan_table_for_people() {
    let out = adl(&["plan", "--problem", &example(), "--policy", "cba:0.2"]);
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let text = stdout(&out);
    assert!(text.starts_with("policy cba:0.2: expected cost"), "{text}");
    assert!(text.contains("peg-a1"));
    assert!(text.contains("total: "));
}

fn assert_one_line_error(args: &[&str], needle: &str) {
    let out = adl(args);
    assert!(!out.status.success(), "expected failure for {args:?}");
    let err = stderr(&out);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "not one line: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    assert!(lines[0].contains(needle), "{err} does not contain {needle}");
    assert!(!lines[0].ends_with('.'), "{err}");
}

/// A change that breaks a valid problem file.
type Edit = Box<dyn Fn(&mut serde_json::Value)>;

#[test]
fn bad_problem_files_fail_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example()).unwrap()).unwrap();
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|v| v["tasks"][3]["rho_pre"] = 1.2.into()),
            "tasks[3].rho_pre: 1.2 is outside [0, 1]",
        ),
        (
            Box::new(|v| v["costs"]["hum"] = (-3.0).into()),
            "costs.hum: -3 is negative",
        ),
        (
            Box::new(|v| v["tasks"][2]["costs"]["demo"] = (-1).into()),
            "tasks[2].costs.demo: -1 is negative",
        ),
        (
            Box::new(|v| v["tasks"][4]["id"] = "peg-a1".into()),
            "tasks[4].id: duplicate id \"peg-a1\"",
        ),
        (
            Box::new(|v| {
                v["transfer"].as_array_mut().unwrap().pop();
            }),
            "transfer: has 8 rows, expected 9",
        ),
        (
            Box::new(|v| {
                v["transfer"][5].as_array_mut().unwrap().pop();
            }),
            "transfer[5]: has 8 entries, expected 9",
        ),
        (
            Box::new(|v| v["transfer"][0][1] = 1.5.into()),
            "transfer[0][1]: 1.5 is outside [0, 1]",
        ),
        (
            Box::new(|v| v["tasks"][0]["rho"] = 0.5.into()),
            "unknown field `rho`",
        ),
    ];
    for (k, (edit, needle)) in cases.iter().enumerate() {
        let mut v = good.clone();
        edit(&mut v);
        let path = dir.path().join(format!("bad{k}.json"));
        std::fs::write(&path, v.to_string()).unwrap();
        assert_one_line_error(&["plan", "--problem", path.to_str().unwrap()], needle);
    }
    let path = dir.path().join("not-json.json");
    std::fs::write(&path, "{ nope").unwrap();
    assert_one_line_error(
        &["plan", "--problem", path.to_str().unwrap()],
        "invalid problem JSON",
    );
    assert_one_line_error(
        &["plan", "--problem", "/nonexistent/p.json"],
        "cannot read /nonexistent/p.json",
    );
}

#[test]
fn unknown_policy_fails() {
    assert_one_line_error(
        &["plan", "--problem", &example(), "--policy", "greedy"],
        "policy: unknown policy `greedy`",
    );
    assert_one_line_error(
        &["plan", "--problem", &example(), "--policy", "cba:2"],
        "policy: cba threshold `2` is not a probability in [0, 1]",
    );
}

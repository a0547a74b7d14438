//! End-to-end tests of `adl plan`: the example problem plans, `--json` parses, bad files exit
//! non-zero with a one-line error naming the field.
//!
//! The binary runs through `adl_e2e::adl` (see `tests/lib.rs`).

use std::process::Output;

use adl_e2e::{adl, adl_binary, assert_one_line_error, workspace};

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

/// A reader that goes away (`adl plan --json | head -1`) made `println!` panic with "failed
/// printing to stdout: Broken pipe" and a backtrace; now the command stops quietly with
/// SIGPIPE's status, as a Unix tool does.
#[test]
fn a_closed_stdout_stops_the_command_quietly_instead_of_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = std::process::Command::new(adl_binary())
        .args(["plan", "--problem", &example(), "--policy", "all", "--json"])
        .current_dir(workspace())
        .stdout(writer)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.is_empty(), "{err}");
    assert_eq!(
        (out.status.code(), out.status.signal()),
        (Some(141), None),
        "{:?}",
        out.status
    );
}

#[test]
fn unknown_policy_fails() {
    assert_one_line_error(
        &["plan", "--problem", &example(), "--policy", "greedier"],
        "policy: unknown policy `greedier`",
    );
    assert_one_line_error(
        &["plan", "--problem", &example(), "--policy", "cba:2"],
        "policy: cba threshold `2` is not a probability in [0, 1]",
    );
}

#[test]
fn plan_from_sampled_tasks_uses_the_model_and_its_emitted_problem_replans_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let problem = tmp.path().join("problem.json");
    let p = problem.display().to_string();
    let tables = tmp.path().join("tables.json");
    let from_tasks = adl(&[
        "plan",
        "--sample",
        "12",
        "--seed",
        "7",
        "--json",
        "--emit-problem",
        &p,
        "--emit-tables",
        &tables.display().to_string(),
    ]);
    assert!(from_tasks.status.success(), "{}", stderr(&from_tasks));
    // The tables hold the problem's transfer table and, the committed model being an ensemble
    // with a fitted spread, a spread for every prediction (0 on the diagonal, no skill there).
    let t: serde_json::Value = serde_json::from_slice(&std::fs::read(&tables).unwrap()).unwrap();
    let sd = t["spread"]["transfer"].as_array().unwrap();
    assert_eq!(sd.len(), 12);
    for (j, row) in sd.iter().enumerate() {
        for (i, v) in row.as_array().unwrap().iter().enumerate() {
            let v = v.as_f64().unwrap();
            assert!(
                if i == j {
                    v == 0.0
                } else {
                    v.is_finite() && v > 0.0
                },
                "{j} {i} {v}"
            );
        }
    }
    let replanned = adl(&["plan", "--problem", &p, "--json"]);
    assert!(replanned.status.success(), "{}", stderr(&replanned));
    let (a, b): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&stdout(&from_tasks)).unwrap(),
        serde_json::from_str(&stdout(&replanned)).unwrap(),
    );
    assert_eq!(a["expected_cost"], b["expected_cost"]);
    assert_eq!(
        a["decisions"], b["decisions"],
        "the same plan, decision by decision"
    );
    let problem: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&problem).unwrap()).unwrap();
    let tasks = problem["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 12);
    assert!(tasks[0]["id"].as_str().unwrap().starts_with("01:env"));
    // The model filled the transfer table: not all zero, all probabilities.
    let t: Vec<f64> = problem["transfer"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()))
        .collect();
    assert!(t.iter().all(|v| (0.0..=1.0).contains(v)) && t.iter().any(|v| *v > 0.5));
    // Costs add up: decisions sum to the plan's expected cost.
    let sum: f64 = a["decisions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["expected_cost"].as_f64().unwrap())
        .sum();
    assert!((sum - a["expected_cost"].as_f64().unwrap()).abs() < 1e-6);
}

#[test]
fn plan_from_tasks_names_the_library_skill_it_acts_with() {
    let tmp = tempfile::tempdir().unwrap();
    let lib = tmp.path().join("lib.json");
    let l = lib.display().to_string();
    let tasks = "env2@0.0734,-0.0412,env1@-0.0300,0.0250";
    let o = adl(&[
        "plan",
        "--tasks",
        tasks,
        "--pretrained",
        "env1@-0.0300,0.0250",
        "--save-library",
        &l,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("2 tasks; library: 1 skills, learned on env1@-0.0300,0.0250"),
        "{text}"
    );
    assert!(text.contains("01:env2@0.0734,-0.0412"), "{text}");
    assert!(text.contains("pretrained:env1@-0.0300,0.0250"), "{text}");
    // The saved library plans the same way.
    let again = adl(&["plan", "--tasks", tasks, "--library", &l]);
    assert!(again.status.success(), "{}", stderr(&again));
    let body = |s: &str| s.lines().skip(1).collect::<Vec<_>>().join("\n");
    let strip_ms = |s: String| {
        s.lines()
            .filter(|l| !l.starts_with("policy "))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip_ms(body(&text)), strip_ms(body(&stdout(&again))));
}

#[test]
fn plan_from_tasks_errors_are_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    // A model trained for other features: the committed model with renamed features.
    let model = tmp.path().join("model");
    std::fs::create_dir(&model).unwrap();
    for f in ["config.json", "weights.bpk"] {
        std::fs::copy(workspace().join("models/precond").join(f), model.join(f)).unwrap();
    }
    let config = std::fs::read_to_string(model.join("config.json")).unwrap();
    std::fs::write(
        model.join("config.json"),
        config.replace("dist_px_m", "width_m"),
    )
    .unwrap();
    let m = model.display().to_string();
    for (args, needle) in [
        (
            vec!["--tasks", "env2@0.0734,-0.0412,nowhere@0.0,0.0"],
            "\"nowhere@0.0,0.0\" is not a block-insertion task",
        ),
        (
            vec!["--tasks", "env2@0.07341,-0.0412"],
            "is not a block-insertion task",
        ),
        (
            vec!["--tasks", "env2@0.0734,-0.0412", "--model", m.as_str()],
            "feature",
        ),
        (
            vec!["--sample", "3", "--pretrained", "env1@9.0000,0.0000"],
            "in the library",
        ),
        (vec!["--sample", "0"], "no tasks to plan"),
        (
            vec!["--tasks", "env2@0.0734,-0.0412", "--problem", "x.json"],
            "cannot be used with",
        ),
    ] {
        let mut full = vec!["plan"];
        full.extend(args.iter().copied());
        assert_one_line_error(&full, needle);
    }
}

/// Three tasks where only the last one's skill helps the first two: a free order learns it first.
const LAST_HELPS_FIRST: &str = r#"{"costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
 "tasks": [{"id": "a"}, {"id": "b"}, {"id": "c"}],
 "transfer": [[0, 0, 0], [0, 0, 0], [0.95, 0.95, 0]]}"#;

#[test]
fn free_order_learns_a_later_task_first_and_lists_its_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.json");
    std::fs::write(&path, LAST_HELPS_FIRST).unwrap();
    let path = path.to_str().unwrap();
    let given = adl(&["plan", "--problem", path, "--json"]);
    assert!(given.status.success(), "{}", stderr(&given));
    let given: serde_json::Value = serde_json::from_str(&stdout(&given)).unwrap();
    // Given order: nothing helps a or b, and c's skill would come too late; delegate all three.
    assert_eq!(given["expected_cost"].as_f64().unwrap(), 300.0);
    assert!(given.get("order").is_none());
    let free = adl(&["plan", "--problem", path, "--order", "free", "--json"]);
    assert!(free.status.success(), "{}", stderr(&free));
    let free: serde_json::Value = serde_json::from_str(&stdout(&free)).unwrap();
    assert_eq!(free["policy"], "adl-free-order");
    assert_eq!(free["status"], "optimal");
    // Learn c (200), then act on a and b with its skill (10 + 0.05 x 100 each).
    assert!((free["expected_cost"].as_f64().unwrap() - 230.0).abs() < 1e-9);
    assert_eq!(free["order"], serde_json::json!(["c", "a", "b"]));
    assert_eq!(free["decisions"][0]["skill"], "c");
    // The table lists the plan in its order, and `all` compares both orders and the greedy.
    let table = adl(&[
        "plan",
        "--problem",
        path,
        "--order",
        "free",
        "--policy",
        "all",
    ]);
    let text = stdout(&table);
    for name in [
        "ADL (free order)",
        "greedy (free order)",
        "exact (free order)",
        "ADL ",
        "greedy ",
    ] {
        assert!(text.contains(name), "{name} missing: {text}");
    }
    let one = stdout(&adl(&[
        "plan",
        "--problem",
        path,
        "--order",
        "free",
        "--policy",
        "greedy",
    ]));
    let rows: Vec<&str> = one
        .lines()
        .filter(|l| l.starts_with(['a', 'b', 'c']))
        .collect();
    assert!(rows[0].starts_with("c "), "learned task first: {one}");
}

#[test]
fn a_free_order_for_a_rule_or_an_unknown_order_is_a_one_line_error() {
    assert_one_line_error(
        &[
            "plan",
            "--problem",
            &example(),
            "--policy",
            "alm",
            "--order",
            "free",
        ],
        "order: policy alm follows the given order; a free order applies to adl, greedy, lagrange and exact",
    );
    assert_one_line_error(
        &["plan", "--problem", &example(), "--order", "sideways"],
        "invalid value 'sideways' for '--order <ORDER>'",
    );
}

#[test]
fn bench_plan_prints_both_orders_the_greedy_and_agreeing_searches() {
    let out = adl(&[
        "bench-plan",
        "--sizes",
        "40",
        "--exact-sizes",
        "7",
        "--instances",
        "2",
        "--time-limit",
        "20",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let rows = |pattern: &[&str]| {
        text.lines()
            .filter(|l| {
                let cols: Vec<&str> = l.split_whitespace().collect();
                cols.len() > 4 && pattern.iter().zip(&cols).all(|(p, c)| p == c)
            })
            .count()
    };
    for generator in ["clustered", "random"] {
        for order in ["given", "free"] {
            for n in ["7", "40"] {
                assert_eq!(
                    rows(&[n, generator, order, "adl"]),
                    1,
                    "{n} {generator} {order}"
                );
                assert_eq!(rows(&[n, generator, order, "greedy"]), 1, "{text}");
            }
            assert_eq!(rows(&["7", generator, order, "exact"]), 1, "{text}");
        }
    }
    // Every MIP proved optimal and every exact search agreed with it.
    assert_eq!(text.matches("2/2 optimal").count(), 8, "{text}");
    assert_eq!(text.matches("2/2 = adl").count(), 6, "{text}");
}

#[test]
fn a_free_order_of_model_planned_tasks_uses_skills_learned_on_later_tasks() {
    let out = adl(&[
        "plan", "--sample", "20", "--seed", "1", "--policy", "all", "--order", "free", "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let plans: Vec<serde_json::Value> = serde_json::from_str(&stdout(&out)).unwrap();
    let cost = |name: &str| {
        plans.iter().find(|p| p["policy"] == name).unwrap()["expected_cost"]
            .as_f64()
            .unwrap()
    };
    // The model fills T[j][i] for j > i too, so the free order can learn a later task first
    // (this sequence's best teacher is its fifth task).
    assert!(cost("adl-free-order") < cost("adl") - 1.0, "{plans:?}");
    assert!((cost("adl-free-order") - cost("exact-free-order")).abs() < 1e-6);
    assert!(cost("greedy-free-order") >= cost("adl-free-order") - 1e-6);
}

#[test]
fn a_sparse_problem_file_plans_like_the_dense_one_and_a_bad_entry_is_a_one_line_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example()).unwrap()).unwrap();
    let rows = v["transfer"].as_array().unwrap().clone();
    let entries: Vec<serde_json::Value> = rows
        .iter()
        .enumerate()
        .flat_map(|(j, row)| {
            let row = row.as_array().unwrap().clone();
            row.into_iter()
                .enumerate()
                .filter(|(_, t)| t.as_f64().unwrap() != 0.0)
                .map(move |(i, t)| serde_json::json!([j, i, t]))
        })
        .collect();
    assert!(!entries.is_empty());
    v.as_object_mut().unwrap().remove("transfer");
    v["transfer_sparse"] = entries.into();
    let sparse = dir.path().join("sparse.json");
    std::fs::write(&sparse, v.to_string()).unwrap();
    for (policy, order) in [
        ("adl", "given"),
        ("lagrange", "given"),
        ("lagrange", "free"),
    ] {
        let run = |path: &str| {
            let out = adl(&[
                "plan",
                "--problem",
                path,
                "--policy",
                policy,
                "--order",
                order,
                "--json",
            ]);
            assert!(out.status.success(), "{policy}: {}", stderr(&out));
            let mut plan: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
            plan.as_object_mut().unwrap().remove("solve_ms");
            plan
        };
        assert_eq!(
            run(sparse.to_str().unwrap()),
            run(&example()),
            "{policy} {order}"
        );
    }
    let out = adl(&[
        "plan",
        "--problem",
        sparse.to_str().unwrap(),
        "--policy",
        "lagrange",
        "--json",
    ]);
    let p: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(p["policy"], "lagrange");
    assert_eq!(p["status"], "heuristic");
    assert!(p["bound"].as_f64().unwrap() <= p["expected_cost"].as_f64().unwrap());
    v["transfer_sparse"][0][1] = 9.into();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, v.to_string()).unwrap();
    assert_one_line_error(
        &["plan", "--problem", bad.to_str().unwrap()],
        "transfer_sparse[0]: task index 9 is not below the number of tasks, 9",
    );
}

//! End-to-end tests of a lab's own data: `adl train --pairs` on the example CSV and schema of
//! `scenes/own-data/`, then `adl plan --tasks-file` with feature-vector tasks and a feature-vector
//! `--library`, and their one-line errors.

use adl_e2e::{adl, assert_one_line_error, workspace};

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn train(out: &std::path::Path) {
    let o = adl(&[
        "train",
        "--pairs",
        "scenes/own-data/pairs.csv",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout(&o).contains("split by column train_task"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn train_on_the_example_csv_then_plan_its_feature_vector_tasks() {
    let tmp = tempfile::tempdir().unwrap();
    let model = tmp.path().join("model");
    train(&model);
    for f in ["config.json", "weights.bpk", "metrics.json", "schema.json"] {
        assert!(model.join(f).is_file(), "{f} missing");
    }
    // Same seed, same model.
    let again = tmp.path().join("again");
    train(&again);
    for f in ["config.json", "weights.bpk", "schema.json"] {
        assert_eq!(
            std::fs::read(model.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
    let schema: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model.join("schema.json")).unwrap()).unwrap();
    assert_eq!(
        schema["features"][1]["range"],
        serde_json::json!([0.1, 2.0])
    );
    assert_eq!(schema["domain"], "peg-in-hole-example");

    let m = model.to_str().unwrap();
    let emitted = tmp.path().join("problem.json");
    let o = adl(&[
        "plan",
        "--tasks-file",
        "scenes/own-data/tasks.json",
        "--library",
        "scenes/own-data/library.json",
        "--model",
        m,
        "--json",
        "--emit-problem",
        emitted.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let decisions = plan["decisions"].as_array().unwrap();
    assert_eq!(decisions.len(), 16);
    assert_eq!(decisions[0]["task"], "peg01");
    assert_eq!(decisions[15]["task"], "t16");
    assert!(decisions.iter().any(|d| d["action"] == "learn"));
    assert!(decisions.iter().any(|d| {
        d["skill"]
            .as_str()
            .is_some_and(|s| s.starts_with("pretrained:lib"))
    }));
    // peg04's own costs ({"hum": 60}) are in the problem.
    let problem: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&emitted).unwrap()).unwrap();
    assert_eq!(problem["tasks"][3]["costs"]["hum"], 60.0);
    // The emitted problem replans to the same cost.
    let o = adl(&["plan", "--problem", emitted.to_str().unwrap(), "--json"]);
    let replanned: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(replanned["expected_cost"], plan["expected_cost"]);
    // Without a library nothing is pretrained; --costs overrides the file's costs.
    let o = adl(&[
        "plan",
        "--tasks-file",
        "scenes/own-data/tasks.json",
        "--model",
        m,
        "--costs",
        "10,100,100,100000",
        "--json",
    ]);
    let plan: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(
        plan["decisions"]
            .as_array()
            .unwrap()
            .iter()
            .all(|d| d["action"] != "learn")
    );
}

#[test]
fn a_tasks_file_of_block_insertion_ids_still_plans_the_simulators_tasks() {
    let tmp = tempfile::tempdir().unwrap();
    let ids = tmp.path().join("ids.json");
    std::fs::write(&ids, r#"["env2@0.0734,-0.0412", "env1@-0.0300,0.0250"]"#).unwrap();
    let o = adl(&["plan", "--tasks-file", ids.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout(&o).starts_with("2 tasks; library: empty"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn own_data_errors_are_one_line_and_name_the_row_column_or_task() {
    let tmp = tempfile::tempdir().unwrap();
    let model = tmp.path().join("model");
    train(&model);
    let m = model.to_str().unwrap();
    let csv = std::fs::read_to_string(workspace().join("scenes/own-data/pairs.csv")).unwrap();
    // A CSV without a schema beside it.
    let lonely = tmp.path().join("lonely.csv");
    std::fs::write(&lonely, &csv).unwrap();
    let l = lonely.to_str().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    assert_one_line_error(&["train", "--pairs", l, "--out", o], "no schema");
    assert_one_line_error(
        &[
            "train",
            "--pairs",
            l,
            "--features",
            "clearance_mm,depth",
            "--out",
            o,
        ],
        "no column \"train_depth\"",
    );
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    lines[5] = lines[5].replacen(",10,", ",10,11", 1);
    let bad = tmp.path().join("bad.csv");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let features = "peg_diameter_mm,clearance_mm,friction";
    assert_one_line_error(
        &[
            "train",
            "--pairs",
            bad.to_str().unwrap(),
            "--features",
            features,
            "--out",
            o,
        ],
        "line 6, column successes",
    );
    // The same with the schema beside the CSV: still one line on stderr.
    let beside = tmp.path().join("beside");
    std::fs::create_dir(&beside).unwrap();
    std::fs::copy(
        workspace().join("scenes/own-data/schema.toml"),
        beside.join("schema.toml"),
    )
    .unwrap();
    std::fs::write(beside.join("pairs.csv"), lines.join("\n")).unwrap();
    let p = beside.join("pairs.csv");
    assert_one_line_error(
        &["train", "--pairs", p.to_str().unwrap(), "--out", o],
        "line 6, column successes",
    );
    assert!(!out.exists(), "a failed training wrote {}", out.display());

    let tasks = tmp.path().join("tasks.json");
    for (text, needle) in [
        (
            r#"{"tasks": [[1, 2]]}"#,
            "tasks[0]: 2 values, the model takes 3",
        ),
        (
            r#"{"tasks": [{"features": {"clearance_mm": 1, "depth": 2}}]}"#,
            "tasks[0].features: unknown feature \"depth\"",
        ),
        (r#"{"tasks": []}"#, "no tasks to plan"),
    ] {
        std::fs::write(&tasks, text).unwrap();
        let t = tasks.to_str().unwrap();
        assert_one_line_error(&["plan", "--tasks-file", t, "--model", m], needle);
    }
    std::fs::write(&tasks, "[[10, 1, 0.5]]").unwrap();
    let t = tasks.to_str().unwrap();
    let lib = tmp.path().join("lib.json");
    std::fs::write(&lib, "[[10, 1]]").unwrap();
    assert_one_line_error(
        &[
            "plan",
            "--tasks-file",
            t,
            "--model",
            m,
            "--library",
            lib.to_str().unwrap(),
        ],
        "library[0]: 2 values, the model takes 3",
    );
}

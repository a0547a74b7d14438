//! Every kind of file a user hands adl, broken, through the command that reads it: the error is
//! one line that names the file (the command layer adds it) and the field or the line.

use std::path::Path;

use adl_e2e::{adl_command, workspace};

/// Run `adl <args>`; it must fail with one line on stderr holding every one of `needles`.
fn refused(args: &[&str], needles: &[&str]) {
    let o = adl_command(args).output().expect("cannot run cargo");
    assert!(!o.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        err.trim().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    for needle in needles {
        assert!(err.contains(needle), "{args:?}: no {needle:?} in {err}");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A copy of the committed block-insertion model in `dir` with `file` replaced by `bytes`.
fn model_with(dir: &Path, file: &str, bytes: &[u8]) {
    std::fs::create_dir_all(dir).unwrap();
    for name in ["config.json", "weights.bpk", "metrics.json"] {
        let from = workspace().join("models/precond").join(name);
        if name == file {
            std::fs::write(dir.join(name), bytes).unwrap();
        } else {
            std::fs::copy(from, dir.join(name)).unwrap();
        }
    }
}

#[test]
fn a_broken_file_of_every_kind_is_a_one_line_error_naming_the_file_and_the_field_or_line() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();

    // A scene (TOML): a field of the wrong type, on line 2.
    let scenes = t.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    std::fs::write(scenes.join("env9.toml"), "# a scene\nwalls = 3\n").unwrap();
    refused(
        &["bench-sim", "--scenes", s(&scenes), "--rollouts", "1"],
        &["env9.toml", "(line 2)"],
    );

    // A Lego part (TOML): an unknown key on line 6.
    let parts = t.join("parts");
    std::fs::create_dir_all(&parts).unwrap();
    std::fs::write(
        parts.join("bad-part.toml"),
        "[[bricks]]\nx = 0\ny = 0\nw = 2\nh = 2\nz = 1\n",
    )
    .unwrap();
    let out = t.join("out");
    refused(
        &[
            "gen-data",
            "--domain",
            "lego",
            "--scenes",
            s(&parts),
            "--m",
            "2",
            "--n",
            "2",
            "--out",
            s(&out),
        ],
        &["bad-part.toml", "unknown field `z`", "(line 6)"],
    );

    // A problem (JSON): broken syntax on line 3; a value out of range names its field.
    let problem = t.join("problem.json");
    std::fs::write(&problem, "{\n  \"costs\": {\"rob\": 10,\n  @\n}\n").unwrap();
    refused(
        &["plan", "--problem", s(&problem)],
        &["problem.json", "line 3"],
    );
    let example = std::fs::read_to_string(workspace().join("scenes/example-problem.json")).unwrap();
    std::fs::write(
        &problem,
        example.replace("\"rho_pre\": 0.2", "\"rho_pre\": 1.2"),
    )
    .unwrap();
    refused(
        &["plan", "--problem", s(&problem)],
        &["problem.json", "tasks[0].rho_pre"],
    );

    // A task list and a library of feature vectors (JSON), for the committed model (4 features).
    let m = workspace().join("models/precond");
    let tasks = t.join("tasks.json");
    let library = t.join("library.json");
    std::fs::write(&tasks, "{\"tasks\": [\n  [0.1, 0.2, 0.3]\n]}\n").unwrap();
    refused(
        &["plan", "--tasks-file", s(&tasks), "--model", s(&m)],
        &["tasks.json", "tasks[0]: 3 values"],
    );
    std::fs::write(
        &tasks,
        "{\"tasks\": [\n  [0.1, 0.2, 0.3, 0.4],\n  [0.1, 0.2, 0.3, 0.4]\n]}\n",
    )
    .unwrap();
    std::fs::write(
        &library,
        "[\n  {\"features\": [0.1, 0.2, 0.3, 0.4], \"cost\": 1}\n]\n",
    )
    .unwrap();
    refused(
        &[
            "plan",
            "--tasks-file",
            s(&tasks),
            "--library",
            s(&library),
            "--model",
            s(&m),
        ],
        &["library.json", "library[0]: unknown field \"cost\""],
    );
    std::fs::write(&library, "[\n  [0.1, 0.2, 0.3, 0.4],\n  [0.1 0.2]\n]\n").unwrap();
    refused(
        &[
            "plan",
            "--tasks-file",
            s(&tasks),
            "--library",
            s(&library),
            "--model",
            s(&m),
        ],
        &["library.json", "line 3"],
    );

    // Each file of a model directory: config and metrics (JSON) by line, weights by name.
    let model = t.join("model");
    model_with(
        &model,
        "config.json",
        b"{\n  \"format_version\": 1,\n  oops\n}\n",
    );
    refused(
        &["plan", "--tasks-file", s(&tasks), "--model", s(&model)],
        &["config.json", "line 3"],
    );
    model_with(&model, "weights.bpk", b"not weights");
    refused(
        &["plan", "--tasks-file", s(&tasks), "--model", s(&model)],
        &["weights.bpk"],
    );
    // The committed metrics (read as a whole, typed) with a spread that is not one.
    let committed = std::fs::read(workspace().join("models/precond/metrics.json")).unwrap();
    let mut metrics: serde_json::Value = serde_json::from_slice(&committed).unwrap();
    metrics["validation"]["skill_offset_sd"] = serde_json::Value::from(-1);
    let metrics = serde_json::to_string_pretty(&metrics).unwrap();
    model_with(&model, "metrics.json", metrics.as_bytes());
    refused(
        &["session", "--tasks-file", s(&tasks), "--model", s(&model)],
        &["metrics.json", "validation.skill_offset_sd"],
    );
    model_with(&model, "metrics.json", b"{\n  \"validation\": {\n  ]\n}\n");
    refused(
        &["session", "--tasks-file", s(&tasks), "--model", s(&model)],
        &["metrics.json", "line 3"],
    );

    // Own data: a CSV row of the wrong length names its line; a schema (TOML) its line.
    let own = t.join("own");
    std::fs::create_dir_all(&own).unwrap();
    let csv = std::fs::read_to_string(workspace().join("scenes/own-data/pairs.csv")).unwrap();
    let mut rows: Vec<&str> = csv.lines().collect();
    rows[3] = "skill00,test02,12.216";
    std::fs::write(own.join("pairs.csv"), rows.join("\n") + "\n").unwrap();
    std::fs::copy(
        workspace().join("scenes/own-data/schema.toml"),
        own.join("schema.toml"),
    )
    .unwrap();
    let pairs = own.join("pairs.csv");
    let model_out = t.join("own-model");
    refused(
        &["train", "--pairs", s(&pairs), "--out", s(&model_out)],
        &["pairs.csv", "line 4"],
    );
    std::fs::write(own.join("schema.toml"), "domain = \"x\"\ngroup = [\n").unwrap();
    refused(
        &["train", "--pairs", s(&pairs), "--out", s(&model_out)],
        &["schema.toml", "line 2"],
    );

    // A session's state file (JSON): broken syntax on line 2.
    let state = t.join("state.json");
    std::fs::write(&state, "{\n  \"steps\": [,\n}\n").unwrap();
    refused(
        &[
            "session",
            "--problem",
            "scenes/example-problem.json",
            "--state",
            s(&state),
        ],
        &["state.json", "line 2"],
    );
}

//! End-to-end tests of the Lego domain through the `adl` binary: a small gen-data run is the
//! same byte for byte on 1 and 2 threads, trains a model split by part and feeds the bar plot;
//! malformed part files and flags that do not fit the domain are one-line errors.
//!
//! The binary runs through `adl_e2e::adl` (see `tests/lib.rs`).

use std::path::Path;

use adl_e2e::{adl, assert_one_line_error, workspace};

fn ok(args: &[&str]) -> std::process::Output {
    let o = adl(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn gen_data(out: &Path, threads: &str) {
    ok(&[
        "gen-data",
        "--domain",
        "lego",
        "--m",
        "40",
        "--n",
        "40",
        "--trials",
        "3",
        "--threads",
        threads,
        "--out",
        out.to_str().unwrap(),
    ]);
}

#[test]
fn small_lego_run_is_deterministic_trains_by_part_and_draws_the_bar_plot() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    gen_data(&one, "1");
    gen_data(&two, "2");
    let identity = |d: &Path| adl_data::dataset::identity(d).unwrap();
    assert_eq!(identity(&one), identity(&two), "1 and 2 threads differ");
    let ds = adl_data::dataset::Dataset::load(&one).unwrap();
    assert_eq!(ds.pairs.len(), 40 * 40);
    assert_eq!(ds.manifest.domain, "lego");
    assert_eq!(ds.manifest.feature_names.len(), 66);
    // Drawn without replacement from the ground set: 40 distinct tasks.
    let mut ids: Vec<&str> = ds.pairs[..40]
        .iter()
        .map(|p| p.test_task.as_str())
        .collect();
    ids.dedup();
    assert_eq!(ids.len(), 40);
    let s = &ds.manifest.summary;
    assert!(
        s.same_family_success > s.other_family_success + 0.2,
        "{s:?}"
    );

    let model = tmp.path().join("model");
    let o = ok(&[
        "train",
        "--domain",
        "lego",
        "--data",
        one.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
        "--epochs",
        "30",
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("split by family"));
    let metrics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(model.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["split_by"], "family");
    assert!(
        !metrics["validation_families"]
            .as_array()
            .unwrap()
            .is_empty()
    );

    let fig = tmp.path().join("fig");
    let o = ok(&[
        "figure",
        "--domain",
        "lego",
        "--quick",
        "--json",
        "--model",
        model.to_str().unwrap(),
        "--out",
        fig.to_str().unwrap(),
    ]);
    let points: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let points = points.as_array().unwrap();
    assert_eq!(points.len(), 7, "one bar per default policy");
    let get = |policy: &str, field: &str| {
        points.iter().find(|p| p["policy"] == policy).unwrap()[field]
            .as_f64()
            .unwrap()
    };
    // With an empty library AD delegates every task and ALM never asks for a demo.
    assert_eq!(get("ad", "mean_delegations"), 5.0);
    assert_eq!(get("alm", "mean_demos"), 0.0);
    assert!(get("adl", "mean_expected_cost") <= get("ad", "mean_expected_cost") + 1e-9);
    for f in ["figure.svg", "figure.png", "figure.csv", "report.json"] {
        assert!(fig.join(f).is_file(), "{f} missing");
    }
    // Six bars, one in each of the first six series colours (Tableau 10).
    let svg = std::fs::read_to_string(fig.join("figure.svg")).unwrap();
    for colour in [
        "#1F77B4", "#FF7F0E", "#2CA02C", "#D62728", "#9467BD", "#8C564B",
    ] {
        let bars = svg
            .split("<rect")
            .filter(|r| r.contains(&format!("fill=\"{colour}\"")))
            .count();
        assert_eq!(bars, 1, "one bar in {colour}");
    }
}

#[test]
fn bad_part_files_and_misfit_flags_are_one_line_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out").display().to_string();
    for (text, needle) in [
        (
            "[[bricks]]\nx = 0\ny = 0\nw = 0\nh = 2\n",
            "field bricks[0].w",
        ),
        ("[[bricks]]\nx = 0\ny = 0\nw = 2\n", "missing field `h`"),
        ("bricks = 3\n", "malformed TOML"),
        (
            "[[bricks]]\nx = 0\ny = 0\nw = 2\nh = 2\nz = 1\n",
            "unknown field `z`",
        ),
        (
            "[[bricks]]\nx = 0\ny = 0\nw = 2\nh = 2\n[[bricks]]\nx = 5\ny = 5\nw = 2\nh = 2\n",
            "not one connected piece",
        ),
        (
            "[[bricks]]\nx = 20\ny = 0\nw = 8\nh = 2\n",
            "field bricks[0]",
        ),
    ] {
        let dir = tmp.path().join("parts");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("bad-part.toml"), text).unwrap();
        let dir_s = dir.display().to_string();
        let args = [
            "gen-data", "--domain", "lego", "--scenes", &dir_s, "--m", "2", "--n", "2", "--out",
            &out,
        ];
        assert_one_line_error(&args, needle);
        assert_one_line_error(&args, "bad-part.toml");
    }
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let empty_s = empty.display().to_string();
    assert_one_line_error(
        &[
            "gen-data", "--domain", "lego", "--scenes", &empty_s, "--out", &out,
        ],
        "no part files",
    );
    assert_one_line_error(
        &["gen-data", "--domain", "lego", "--m", "151", "--out", &out],
        "ground set",
    );
    // The block-insertion model does not fit the Lego features.
    let bi_model = workspace().join("models/precond").display().to_string();
    assert_one_line_error(
        &[
            "figure", "--domain", "lego", "--quick", "--model", &bi_model, "--out", &out,
        ],
        "feature",
    );
}

#[test]
fn lego_tasks_plan_with_the_committed_model_and_sim_report_is_block_insertions() {
    // --sample and --tasks are generic: the registry's Lego entry splits its ids at every comma
    // and its default model is models/precond-lego.
    let o = ok(&[
        "plan", "--domain", "lego", "--sample", "6", "--seed", "3", "--policy", "all", "--json",
    ]);
    let plans: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let plans = plans.as_array().unwrap();
    assert!(plans.iter().any(|p| p["policy"] == "adl"));
    let adl = plans.iter().find(|p| p["policy"] == "adl").unwrap();
    for p in plans {
        assert!(
            adl["expected_cost"].as_f64().unwrap() <= p["expected_cost"].as_f64().unwrap() + 1e-9
        );
    }
    let o = ok(&[
        "plan",
        "--domain",
        "lego",
        "--tasks",
        "l-6x6#3,plate-4x4#1,l-12x12#0",
        "--json",
    ]);
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let tasks: Vec<&str> = plan["decisions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["task"].as_str().unwrap())
        .collect();
    assert_eq!(tasks, ["01:l-6x6#3", "02:plate-4x4#1", "03:l-12x12#0"]);
    assert_one_line_error(
        &["plan", "--domain", "lego", "--tasks", "l-6x6#3,nope#1"],
        "\"nope#1\" is not a lego task",
    );
    assert_one_line_error(
        &["sim-report", "--domain", "lego", "--tasks", "2"],
        "no simulator report",
    );
    assert_one_line_error(&["figure", "--domain", "chess"], "chess");
}

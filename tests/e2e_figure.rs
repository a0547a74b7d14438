//! End-to-end test of `adl figure` with the committed scenes and model: a small run writes the
//! figure files and its numbers add up, and its trace's acts become a CSV of outcomes
//! (`adl outcomes`); bad flags are one-line errors.
//!
//! The binary runs through `adl_e2e::adl` (see `tests/lib.rs`).

use adl_e2e::adl;

#[test]
fn small_figure_writes_files_and_adl_is_never_worse_in_expectation() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fig");
    let o = adl(&[
        "figure",
        "--quick",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let points: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    let points = points.as_array().unwrap();
    assert_eq!(points.len(), 2 * 7, "2 levels x 7 default policies");
    assert!(points.iter().any(|p| p["policy"] == "adl-oracle"));
    assert!(points.iter().any(|p| p["policy"] == "adl-replan"));
    for f in ["figure.svg", "figure.png", "figure.csv", "report.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // The MIP minimises expected cost on the model's tables, so ADL's mean expected cost is
    // never above any baseline's at the same level (realised costs include execution noise;
    // the oracle's expected cost is on other, measured tables).
    for level in [0, 3] {
        let at: Vec<&serde_json::Value> =
            points.iter().filter(|p| p["pretrained"] == level).collect();
        let adl = at.iter().find(|p| p["policy"] == "adl").unwrap()["mean_expected_cost"]
            .as_f64()
            .unwrap();
        // The re-plan's expected cost is that of its first plan, ADL's.
        for p in at.iter().filter(|p| p["policy"] != "adl-oracle") {
            assert!(
                adl <= p["mean_expected_cost"].as_f64().unwrap() + 1e-6,
                "level {level}: {p}"
            );
        }
    }

    // `adl outcomes`: ADL's acts in the trace, one row each.
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
    let mut acts = Vec::new();
    for seq in trace["sequences"].as_array().unwrap() {
        for exec in seq["executions"].as_array().unwrap() {
            if exec["policy"] != "adl" {
                continue;
            }
            for step in exec["steps"].as_array().unwrap() {
                if step["action"] == "act" && step["success"].is_boolean() {
                    acts.push(step["success"].as_bool().unwrap());
                }
            }
        }
    }
    assert!(!acts.is_empty(), "the quick figure's ADL acts");
    let csv = tmp.path().join("outcomes.csv");
    let trace = out.join("trace.json");
    let args = [
        "outcomes",
        "--trace",
        trace.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ];
    let o = adl(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "success").unwrap();
    let got: Vec<bool> = lines
        .map(|l| l.split(',').nth(col).unwrap() == "1")
        .collect();
    // Every act once (the CSV takes the sessions in rotation, not in the trace's order).
    assert_eq!(got.len(), acts.len());
    assert_eq!(
        got.iter().filter(|s| **s).count(),
        acts.iter().filter(|s| **s).count()
    );
    let o = adl(&[&args[..], &["--limit", "1"]].concat());
    assert!(o.status.success());
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 2);
    adl_e2e::assert_one_line_error(
        &[&args[..], &["--policy", "nope"]].concat(),
        "has no executions of policy \"nope\"",
    );
}

#[test]
fn bad_figure_flags_are_one_line_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x").display().to_string();
    for (flags, needle) in [
        (vec!["--costs", "1,2,3"], "--costs"),
        (vec!["--costs", "1,-2,3,4"], "hum"),
        (vec!["--policies", "adl,best"], "best"),
        (vec!["--model", "/nonexistent/model"], "/nonexistent/model"),
        (vec!["--sequences", "0"], "--sequences"),
        (vec!["--oracle-rollouts", "0"], "--oracle-rollouts"),
    ] {
        let mut args = vec![
            "figure",
            "--out",
            out.as_str(),
            "--pretrained",
            "0",
            "--tasks",
            "2",
        ];
        args.extend(flags.iter().copied());
        let o = adl(&args);
        assert!(!o.status.success(), "{flags:?} should fail");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            err.trim().lines().count(),
            1,
            "{flags:?}: not one line: {err}"
        );
        assert!(err.contains(needle), "{flags:?}: {err}");
    }
}

//! End-to-end test of `adl figure` with the committed scenes and model: a small run writes the
//! figure files and its numbers add up; bad flags are one-line errors.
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

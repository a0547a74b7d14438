//! End-to-end test of `adl figure` with the committed scenes and model: a small run writes the
//! figure files and its numbers add up, and its trace's acts become a CSV of outcomes
//! (`adl outcomes`); bad flags are one-line errors. A tiny learning curve (`adl
//! learning-curve`) runs, resumes without redoing anything and refuses other settings.
//!
//! The binary runs through `adl_e2e::adl` (see `tests/lib.rs`).

use adl_e2e::{adl, assert_one_line_error};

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

/// The train task ids of a data set's pairs, in order of first appearance.
fn train_tasks(data: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(data.join("pairs.csv")).unwrap();
    let mut ids: Vec<String> = Vec::new();
    for line in text.lines().skip(1) {
        let id = line.split('"').nth(1).unwrap().to_string();
        if ids.last() != Some(&id) {
            ids.push(id);
        }
    }
    ids
}

#[test]
fn a_tiny_learning_curve_runs_resumes_and_refuses_other_settings() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("curve");
    let out_arg = out.to_str().unwrap();
    let args = [
        "learning-curve",
        "--budgets",
        "6x8x2,4x8x1,6x8x2@40",
        "--batches",
        "2",
        "--held-out",
        "4x8x2",
        "--quick",
        "--epochs",
        "5",
        "--ensemble",
        "2",
        "--json",
        "--out",
        out_arg,
    ];
    let o = adl(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    let rows = rows.as_array().unwrap();
    // Three budgets (in rollout order, whatever the order given) at the quick levels 0 and 3,
    // one of them active (40 of the 6x8x2 grid's 96 executions, chosen by the model).
    let key = |r: &serde_json::Value| {
        (
            r["budget"].as_str().unwrap().to_string(),
            r["pretrained"].as_u64().unwrap(),
        )
    };
    let keys: Vec<_> = rows.iter().map(key).collect();
    assert_eq!(
        keys,
        [
            ("4x8x1", 0),
            ("4x8x1", 3),
            ("6x8x2@40", 0),
            ("6x8x2@40", 3),
            ("6x8x2", 0),
            ("6x8x2", 3)
        ]
        .map(|(b, l)| (b.to_string(), l))
    );
    for r in rows {
        let largest = r["budget"] == "6x8x2";
        let active = r["budget"] == "6x8x2@40";
        assert_eq!(
            r["rollouts"],
            if largest {
                96
            } else if active {
                40
            } else {
                32
            }
        );
        assert_eq!(r["sampling"], if active { "active" } else { "uniform" });
        assert_eq!(r["held_out_pairs"], 32, "4 held-out skills x 8 test tasks");
        for metric in ["auc", "brier_rate", "ece", "brier_rate_undescribed"] {
            assert!(r[metric].is_number(), "{metric}: {r}");
        }
        // The largest budget against itself: no difference, within its own interval.
        if largest {
            assert_eq!(r["adl_minus_largest"]["mean"], 0.0);
            assert_eq!(r["within_largest_ci"], true);
            assert_eq!(r["within_largest_paired"], true);
        }
        assert_eq!(r["sequences"], 2);
    }
    // Budgets of one seed share their first skills (Algorithm 1's iterations depend on their
    // index alone), and the held-out set, of another seed, shares none.
    let small = train_tasks(&out.join("budgets/4x8x1/data"));
    let large = train_tasks(&out.join("budgets/6x8x2/data"));
    assert_eq!((small.len(), large.len()), (4, 6));
    assert_eq!(small[..], large[..4]);
    let held_out = train_tasks(&out.join("held-out"));
    assert!(held_out.iter().all(|t| !large.contains(t)), "{held_out:?}");
    // The active budget: the uniform grid's skills, 40 labelled executions, none beyond 2 a pair.
    let active = out.join("budgets/6x8x2@40/data");
    assert_eq!(
        std::fs::read(active.join("skills.json")).unwrap(),
        std::fs::read(out.join("budgets/6x8x2/data/skills.json")).unwrap()
    );
    let pairs = std::fs::read_to_string(active.join("pairs.csv")).unwrap();
    let header: Vec<&str> = pairs.lines().next().unwrap().split(',').collect();
    let trials = header.iter().position(|c| *c == "trials").unwrap();
    let per_pair: Vec<u64> = pairs
        .lines()
        .skip(1)
        .map(|l| {
            // The task ids are quoted and hold commas: count columns from the end.
            let from_end: Vec<&str> = l.rsplit(',').collect();
            from_end[header.len() - 1 - trials].parse().unwrap()
        })
        .collect();
    assert_eq!(per_pair.iter().sum::<u64>(), 40, "{pairs}");
    assert!(per_pair.iter().all(|t| (1..=2).contains(t)));
    let csv = std::fs::read_to_string(out.join("learning-curve.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6);
    assert!(csv.starts_with("budget,sampling,n,m,trials,rollouts,pretrained,"));
    for f in [
        "learning-curve.svg",
        "learning-curve.png",
        "learning-curve.json",
        "settings.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }

    // Again: everything is kept (nothing retrained or re-run) and the rows are the same.
    let again = adl(&args[..args.len() - 3]
        .iter()
        .copied()
        .chain(["--out", out_arg])
        .collect::<Vec<_>>());
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(
        String::from_utf8_lossy(&again.stdout).contains("0 stages run, 6 kept"),
        "{}",
        String::from_utf8_lossy(&again.stdout)
    );
    let rows_again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("learning-curve.json")).unwrap())
            .unwrap();
    assert_eq!(rows_again.as_array().unwrap(), rows);

    // Other settings into the same directory, a bad budget, the held-out seed of the budgets.
    let mut other = args.to_vec();
    other[2] = "6x8x2";
    assert_one_line_error(&other, "other settings");
    assert_one_line_error(
        &["learning-curve", "--budgets", "96x64", "--out", out_arg],
        "NxMxT",
    );
    let fresh = tmp.path().join("fresh");
    assert_one_line_error(
        &[
            "learning-curve",
            "--held-out-seed",
            "1",
            "--out",
            fresh.to_str().unwrap(),
        ],
        "must differ",
    );
    assert!(
        !fresh.join("held-out").exists(),
        "nothing is run before the check"
    );
}

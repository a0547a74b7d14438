//! End-to-end test of `adl view rollout`, `learn`, `lego` and `figure`, the JSON recordings that
//! `cargo xtask view` turns into rerun files (the rerun side, reading the `.rrd` back with
//! rerun's own tools, is `cargo xtask test-view`): the same request writes the same bytes, a
//! skill file of the learned skill replays its rollouts exactly, each trial has one frame per
//! physics step ending in the pose its depth reports, and bad input is a one-line error.

use std::os::unix::fs::PermissionsExt;

use adl_e2e::{adl, assert_one_line_error};
use serde_json::Value;

const WALL: &str = "env1@-0.0750,0.0400";

fn record(args: &[&str], out: &std::path::Path) -> (Vec<u8>, Value) {
    let mut all = vec!["view"];
    all.extend_from_slice(args);
    all.extend(["--out", out.to_str().unwrap()]);
    let o = adl(&all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(out).unwrap();
    let mode = std::fs::metadata(out).unwrap().permissions().mode();
    assert_ne!(mode & 0o044, 0, "{} has mode {mode:o}", out.display());
    let v = serde_json::from_slice(&bytes).unwrap();
    (bytes, v)
}

#[test]
fn rollout_recordings_are_deterministic_and_replayable() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.json");
    let b = dir.path().join("b.json");
    let args = ["rollout", "--task", WALL, "--trials", "2", "--seed", "5"];
    let (bytes_a, rec) = record(&args, &a);
    let (bytes_b, _) = record(&args, &b);
    assert!(bytes_a == bytes_b, "the same request wrote different bytes");

    assert_eq!(rec["kind"], "rollout");
    assert_eq!(rec["world"]["task"], WALL);
    assert_eq!(rec["world"]["family"], "pz");
    let boxes = rec["world"]["boxes"].as_array().unwrap();
    let count = |kind: &str| boxes.iter().filter(|b| b["kind"] == kind).count();
    assert_eq!((count("board"), count("floor")), (4, 1));
    assert!(count("wall") >= 1);
    let trials = rec["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 2);
    let block_half_y = rec["world"]["block_half"][1].as_f64().unwrap();
    for t in trials {
        let frames = t["frames"].as_array().unwrap();
        assert_eq!(frames.len() as u64, t["steps"].as_u64().unwrap());
        for (k, f) in frames.iter().enumerate() {
            assert_eq!(f["step"].as_u64().unwrap(), k as u64 + 1);
        }
        let last_y = frames.last().unwrap()["centre"][1].as_f64().unwrap();
        let depth = t["depth"].as_f64().unwrap();
        assert!(
            (-(last_y - block_half_y) - depth).abs() < 1e-9,
            "final frame at y = {last_y}, depth {depth}"
        );
        assert_eq!(t["success"], t["outcome"] == "inserted");
        let wp = rec["skill"]["waypoints"].as_array().unwrap().len();
        assert_eq!(t["nominal"].as_array().unwrap().len(), wp + 1);
    }
    // The two trials draw different slot estimates.
    assert_ne!(trials[0]["estimate"], trials[1]["estimate"]);

    // The learned skill written to a file replays the same rollouts.
    let skill = dir.path().join("skill.json");
    std::fs::write(&skill, serde_json::to_vec(&rec["skill"]).unwrap()).unwrap();
    let c = dir.path().join("c.json");
    let skill_arg = skill.to_str().unwrap();
    let (_, replay) = record(
        &[
            "rollout", "--task", WALL, "--skill", skill_arg, "--trials", "2", "--seed", "5",
        ],
        &c,
    );
    assert_eq!(replay["trials"], rec["trials"]);
    assert_eq!(replay["skill_source"], skill_arg);
}

#[test]
fn a_pretrained_skill_and_learning_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let open = "env2@0.0734,-0.0412";
    let (_, rec) = record(
        &[
            "rollout",
            "--task",
            open,
            "--skill",
            &format!("pretrained:{WALL}"),
        ],
        &dir.path().join("t.json"),
    );
    assert_eq!(rec["world"]["family"], "open");
    assert_eq!(rec["skill"]["id"], format!("skill-{WALL}"));
    assert_eq!(rec["skill_source"], format!("pretrained:{WALL}"));
    assert_eq!(rec["trials"].as_array().unwrap().len(), 1);

    let (_, learn) = record(
        &["learn", "--task", WALL, "--seed", "5"],
        &dir.path().join("l.json"),
    );
    assert_eq!(learn["kind"], "learn");
    let its = learn["iterations"].as_array().unwrap();
    assert_eq!(its.len(), 3, "the default learner runs 3 CEM iterations");
    for it in its {
        let scores = it["scores"].as_array().unwrap();
        let elites = it["elite_scores"].as_array().unwrap();
        assert_eq!((scores.len(), elites.len()), (12, 4));
        let best = scores
            .iter()
            .map(|s| s.as_f64().unwrap())
            .fold(f64::MIN, f64::max);
        assert_eq!(elites[0].as_f64().unwrap(), best);
    }
    assert!(learn["kept"] == "refined" || learn["kept"] == "demonstration");
}

#[test]
fn bad_input_is_a_one_line_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.json");
    let out = out.to_str().unwrap();
    assert_one_line_error(
        &["view", "rollout", "--task", "env9@0.0,0.0", "--out", out],
        "is not a block-insertion task",
    );
    assert_one_line_error(
        &[
            "view",
            "rollout",
            "--task",
            WALL,
            "--skill",
            "/nonexistent/skill.json",
            "--out",
            out,
        ],
        "cannot read /nonexistent/skill.json",
    );
    assert_one_line_error(
        &[
            "view",
            "rollout",
            "--task",
            WALL,
            "--skill",
            "pretrained:nope",
            "--out",
            out,
        ],
        "\"nope\" is not a block-insertion task",
    );
    assert_one_line_error(
        &[
            "view", "rollout", "--task", WALL, "--trials", "0", "--out", out,
        ],
        "--trials must be at least 1",
    );
    assert_one_line_error(
        &["view", "learn", "--task", "nope", "--out", out],
        "is not a block-insertion task",
    );
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"id\": 3}").unwrap();
    assert_one_line_error(
        &[
            "view",
            "rollout",
            "--task",
            WALL,
            "--skill",
            bad.to_str().unwrap(),
            "--out",
            out,
        ],
        "neither a block-insertion skill nor a library file",
    );
    assert!(!std::path::Path::new(out).exists());
}

#[test]
fn lego_recordings_show_taps_studs_and_the_image() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["lego", "--task", "l-6x6#3", "--trials", "2", "--seed", "5"];
    let (a, rec) = record(&args, &dir.path().join("a.json"));
    let (b, _) = record(&args, &dir.path().join("b.json"));
    assert!(a == b, "the same request wrote different bytes");
    assert_eq!(rec["kind"], "lego");
    let side = rec["side"].as_u64().unwrap() as usize;
    assert_eq!(rec["image"].as_array().unwrap().len(), side * side);
    let studs = |t: &Value| t["studs_m"].as_array().unwrap().len();
    for t in rec["trials"].as_array().unwrap() {
        let taps = rec["skill"]["taps"].as_array().unwrap().len();
        assert_eq!(t["taps_px"].as_array().unwrap().len(), taps);
        assert_eq!(t["acting"].as_array().unwrap().len(), taps);
        assert_eq!(t["studs_px"].as_array().unwrap().len(), studs(t));
        let all = t["pressed"].as_array().unwrap().iter().all(|p| p == true);
        assert_eq!(t["success"], all);
    }
    // The skill written to a file replays the same executions.
    let skill = dir.path().join("skill.json");
    std::fs::write(&skill, serde_json::to_vec(&rec["skill"]).unwrap()).unwrap();
    let (_, replay) = record(
        &[
            "lego",
            "--task",
            "l-6x6#3",
            "--skill",
            skill.to_str().unwrap(),
            "--trials",
            "2",
            "--seed",
            "5",
        ],
        &dir.path().join("c.json"),
    );
    assert_eq!(replay["trials"], rec["trials"]);
    let out = dir.path().join("x.json");
    let out = out.to_str().unwrap();
    assert_one_line_error(
        &["view", "lego", "--task", "l-6x6#99", "--out", out],
        "is not a lego task",
    );
    assert_one_line_error(
        &[
            "view",
            "lego",
            "--task",
            "l-6x6#3",
            "--skill",
            "pretrained:nope#1",
            "--out",
            out,
        ],
        "is not a lego task",
    );
}

/// A small Lego figure (a second) into `out`, with the default policies and the oracle.
fn small_figure(out: &std::path::Path, seed: &str) {
    let o = adl(&[
        "figure",
        "--domain",
        "lego",
        "--pretrained",
        "0,2",
        "--sequences",
        "2",
        "--tasks",
        "4",
        "--oracle-rollouts",
        "2",
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn figure_recordings_trace_every_execution_to_its_realised_cost() {
    let dir = tempfile::tempdir().unwrap();
    let fig = dir.path().join("fig");
    small_figure(&fig, "3");
    let report: Value =
        serde_json::from_slice(&std::fs::read(fig.join("report.json")).unwrap()).unwrap();
    assert!(report.get("trace").is_none(), "report.json holds no trace");
    let fig_arg = fig.to_str().unwrap();
    let args = ["figure", "--dir", fig_arg];
    let (a, rec) = record(&args, &dir.path().join("a.json"));
    let (b, _) = record(&args, &dir.path().join("b.json"));
    assert!(a == b, "the same request wrote different bytes");
    assert_eq!(rec["kind"], "figure");
    let sequences = rec["sequences"].as_array().unwrap();
    assert_eq!(sequences.len(), 2);
    let executions = report["executions"].as_array().unwrap();
    assert_eq!(
        executions.len(),
        2 * 2 * 7,
        "2 sequences x 2 levels x 7 policies"
    );
    let mut traced = 0;
    for seq in sequences {
        let s = &seq["sequence"];
        assert_eq!(seq["tasks"].as_array().unwrap().len(), 4);
        assert_eq!(seq["pool"].as_array().unwrap().len(), 2);
        assert!(seq["measured_transfer"].is_array(), "the oracle ran");
        for t in seq["executions"].as_array().unwrap() {
            traced += 1;
            let e = executions
                .iter()
                .find(|e| {
                    &e["sequence"] == s
                        && e["pretrained"] == t["pretrained"]
                        && e["policy"] == t["policy"]
                })
                .unwrap();
            let steps = t["steps"].as_array().unwrap();
            assert_eq!(steps.len(), 4);
            let mut total = 0.0;
            let count = |action: &str| steps.iter().filter(|x| x["action"] == action).count();
            for x in steps {
                total += x["cost"].as_f64().unwrap();
                assert_eq!(x["total"].as_f64().unwrap(), total);
                assert_eq!(x["success"].is_boolean(), x["action"] == "act", "{x}");
            }
            assert_eq!(total, e["realised_cost"].as_f64().unwrap(), "{t}");
            assert_eq!(count("learn") as u64, e["demos"].as_u64().unwrap());
            assert_eq!(count("delegate") as u64, e["delegations"].as_u64().unwrap());
            assert_eq!(count("act") as u64, e["attempts"].as_u64().unwrap());
            let failed = steps.iter().filter(|x| x["success"] == false).count();
            assert_eq!(failed as u64, e["failures"].as_u64().unwrap());
        }
    }
    assert_eq!(traced, executions.len());

    // A figure directory without a trace, or a trace of another run, is refused.
    let out = dir.path().join("x.json");
    let out = out.to_str().unwrap();
    assert_one_line_error(
        &["view", "figure", "--dir", "/nonexistent", "--out", out],
        "holds no report.json",
    );
    let other = dir.path().join("other");
    small_figure(&other, "4");
    std::fs::copy(other.join("report.json"), fig.join("report.json")).unwrap();
    assert_one_line_error(
        &["view", "figure", "--dir", fig_arg, "--out", out],
        "are not of the same run",
    );
    std::fs::remove_file(fig.join("trace.json")).unwrap();
    assert_one_line_error(
        &["view", "figure", "--dir", fig_arg, "--out", out],
        "holds no trace.json",
    );
    assert!(!std::path::Path::new(out).exists());
}

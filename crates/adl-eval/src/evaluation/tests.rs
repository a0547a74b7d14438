//! The evaluation's tests, on the toy domain (a 4 x 4 grid) with a model trained on its own
//! transfer data.

use super::*;
use crate::session::{REPLAN, REPLAN_FREE_ORDER};
use crate::testing::{config, toy_model};
use adl_data::gen_data::Shard;
use adl_domain::toy::Toy;
use adl_planner::{Action, SkillRef};

#[test]
fn evaluation_executes_plans_and_accounts_costs() {
    let model = toy_model();
    let config = EvaluationConfig {
        pretrained_levels: vec![0, 3],
        sequences: 3,
        n_tasks: 6,
        policies: ["adl", "ad", "delegate", "cba:0.5"]
            .map(String::from)
            .to_vec(),
        ..config()
    };
    let report = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
    assert_eq!(report.executions.len(), 3 * 2 * 4);
    assert_eq!(report.points.len(), 2 * 4);
    let c = &config.costs;
    for e in &report.executions {
        assert_eq!(e.demos + e.delegations + e.attempts, 6);
        let cost = e.demos as f64 * c.demo
            + e.delegations as f64 * c.hum
            + e.attempts as f64 * c.rob
            + e.failures as f64 * c.fail;
        assert!((cost - e.realised_cost).abs() < 1e-9, "{e:?}");
        match e.policy.as_str() {
            "delegate" => assert_eq!(e.delegations, 6),
            "ad" => assert_eq!(e.demos, 0),
            _ => {}
        }
        if e.pretrained == 0 && e.policy == "ad" {
            // An empty library: acting costs rob + fail > hum, so AD delegates everything.
            assert_eq!(e.delegations, 6);
        }
    }
    // The trace: every execution task by task, its running cost ending at the realised
    // cost, one step per task, the model's tables beside it (no oracle ran: no measured).
    assert_eq!(report.trace.len(), 3);
    for (s, seq) in report.trace.iter().enumerate() {
        assert_eq!(seq.sequence, s);
        assert_eq!((seq.tasks.len(), seq.pool.len()), (6, 3));
        assert_eq!(seq.model_pool.len(), 3);
        assert!((0..6).all(|i| seq.model_transfer[i][i] == 0.0));
        assert_eq!(seq.measured_transfer, None);
        let mine: Vec<&Execution> = report
            .executions
            .iter()
            .filter(|e| e.sequence == s)
            .collect();
        assert_eq!(seq.executions.len(), mine.len());
        for (t, e) in seq.executions.iter().zip(mine) {
            assert_eq!((t.pretrained, &t.policy), (e.pretrained, &e.policy));
            let mut indexes: Vec<usize> = t.steps.iter().map(|x| x.index).collect();
            indexes.sort_unstable();
            assert_eq!(indexes, (0..6).collect::<Vec<_>>());
            assert_eq!(t.steps.last().unwrap().total, e.realised_cost);
            let failures = t.steps.iter().filter(|x| x.success == Some(false)).count();
            assert_eq!(failures, e.failures);
            for x in &t.steps {
                assert_eq!(x.success.is_some(), x.action == Action::Act);
                assert_eq!(x.measured, None);
                match x.skill {
                    Some(SkillRef::Pretrained(Some(l))) => assert!(l < e.pretrained),
                    Some(SkillRef::Learned(j)) => {
                        assert!(
                            j < 6
                                && t.steps
                                    .iter()
                                    .any(|y| y.index == j && y.action == Action::Learn)
                        )
                    }
                    Some(SkillRef::Pretrained(None)) => panic!("a pool skill without index"),
                    None => {}
                }
            }
        }
    }
    // Same seed, same report (thread count aside, everything is seeded).
    assert_eq!(
        report,
        evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap()
    );
    let csv = String::from_utf8(points_csv(&report.points).unwrap()).unwrap();
    assert!(csv.starts_with("pretrained,policy,sequences,mean_cost"));
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains("diff_vs_adl,diff_ci95_low,diff_ci95_high")
    );
    // Paired differences: recomputed from the executions, ADL has none.
    for p in &report.points {
        assert!(p.ci95_low <= p.mean_cost && p.mean_cost <= p.ci95_high);
        if p.policy == "adl" {
            assert_eq!(p.diff_vs_adl, None);
            continue;
        }
        let diffs: Vec<f64> = (0..3)
            .map(|s| {
                let cost = |policy: &str| {
                    report
                        .executions
                        .iter()
                        .find(|e| {
                            e.sequence == s && e.pretrained == p.pretrained && e.policy == policy
                        })
                        .unwrap()
                        .realised_cost
                };
                cost(&p.policy) - cost("adl")
            })
            .collect();
        let (mean, _, lo, hi) = adl_stats::mean_ci95(&diffs);
        assert_eq!(p.diff_vs_adl, Some(mean));
        assert_eq!((p.diff_ci95_low, p.diff_ci95_high), (Some(lo), Some(hi)));
    }
}

#[test]
fn a_skill_aware_model_predicts_learned_skills_once_known_and_the_replan_plans_on_that() {
    let toy = Toy::described();
    let model = crate::testing::toy_model_of(&toy);
    assert_eq!(model.skill_features(), 2);
    let config = EvaluationConfig {
        pretrained_levels: vec![0, 2],
        sequences: 3,
        n_tasks: 6,
        policies: ["adl", "adl-replan-fixed", ORACLE]
            .map(String::from)
            .to_vec(),
        oracle_rollouts: 4,
        ..config()
    };
    let r = evaluate(&toy, &model, &config, &|_, _, _| {}).unwrap();
    for seq in &r.trace {
        // The oracle learned every task's skill: each is known, but on its own task.
        let known = seq
            .model_transfer_known
            .as_ref()
            .expect("a skill-aware model");
        for (j, row) in known.iter().enumerate() {
            for (i, cell) in row.iter().enumerate() {
                assert_eq!(cell.is_some(), i != j, "cell ({j}, {i})");
            }
        }
        let json = serde_json::to_value(seq.named()).unwrap();
        assert_eq!(json["model_transfer_known"][2][2], serde_json::Value::Null);
        for t in &seq.executions {
            for x in t.steps.iter().filter(|x| x.action == Action::Act) {
                let Some(SkillRef::Learned(j)) = x.skill else {
                    continue;
                };
                let predicted = x.predicted.unwrap();
                let (before, after) = (seq.model_transfer[j][x.index], known[j][x.index].unwrap());
                // The open-loop plan acts on what the model said before the skill existed;
                // the re-plan (without updates) on what it says once the skill is known.
                match t.policy.as_str() {
                    "adl" => assert_eq!(predicted, before),
                    "adl-replan-fixed" => assert_eq!(predicted, after),
                    _ => {}
                }
            }
        }
    }
    // Described or not changes what the model predicts of a skill.
    let seq = &r.trace[0];
    let known = seq.model_transfer_known.as_ref().unwrap();
    assert!(
        (0..6).any(|j| (0..6).any(|i| known[j][i].is_some_and(|k| k != seq.model_transfer[j][i]))),
        "the descriptions change nothing"
    );
    // A model of the tasks only writes no such table.
    let plain = evaluate(&Toy::default(), &toy_model(), &config, &|_, _, _| {}).unwrap();
    assert!(plain.trace.iter().all(|s| s.model_transfer_known.is_none()));
}

#[test]
fn the_oracle_plans_on_measured_rates_and_adl_on_the_model() {
    let model = toy_model();
    let config = EvaluationConfig {
        pretrained_levels: vec![0, 2],
        sequences: 3,
        n_tasks: 6,
        policies: ["adl", ORACLE].map(String::from).to_vec(),
        oracle_rollouts: 4,
        ..config()
    };
    let toy = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
    let universal = evaluate(&Toy::always_succeeding(), &model, &config, &|_, _, _| {}).unwrap();
    let expected = |r: &EvaluationReport, policy: &str| -> Vec<f64> {
        r.executions
            .iter()
            .filter(|e| e.policy == policy)
            .map(|e| e.expected_cost)
            .collect()
    };
    // Same features, same model: ADL plans the same whatever the true rates.
    assert_eq!(expected(&toy, "adl"), expected(&universal, "adl"));
    // The oracle sees that every skill works: after one demonstration (or with a pretrained
    // skill) every task costs rob.
    let c = &config.costs;
    for e in universal.executions.iter().filter(|e| e.policy == ORACLE) {
        let best = if e.pretrained == 0 {
            c.demo + 5.0 * c.rob
        } else {
            6.0 * c.rob
        };
        assert!((e.expected_cost - best).abs() < 1e-9, "{e:?}");
        assert_eq!(e.realised_cost, e.expected_cost);
    }
    assert_ne!(expected(&toy, ORACLE), expected(&universal, ORACLE));
    // The trace holds the measured tables, and each act its skill's measured rate on the
    // task (known for a pool skill and for a skill learned earlier in the sequence).
    for seq in &toy.trace {
        let pool = seq.measured_pool.as_ref().unwrap();
        let transfer = seq.measured_transfer.as_ref().unwrap();
        // Measured exactly where j < i; the diagonal and j > i were never measured and are
        // null in trace.json, not a 0 a reader would take for a measured rate.
        for (j, row) in transfer.iter().enumerate() {
            for (i, cell) in row.iter().enumerate() {
                assert_eq!(cell.is_some(), j < i, "cell ({j}, {i}): {cell:?}");
            }
        }
        let json = serde_json::to_value(seq.named()).unwrap();
        assert_eq!(json["measured_transfer"][1][0], serde_json::Value::Null);
        assert_eq!(json["measured_transfer"][0][0], serde_json::Value::Null);
        assert!(json["measured_transfer"][0][1].is_f64());
        for t in seq.executions.iter() {
            for x in t.steps.iter().filter(|x| x.action == Action::Act) {
                let Some(skill) = x.skill else { continue };
                let want = match skill {
                    SkillRef::Pretrained(Some(l)) => pool[l][x.index],
                    SkillRef::Learned(j) => transfer[j][x.index]
                        .expect("a skill learned earlier in the sequence was measured"),
                    SkillRef::Pretrained(None) => panic!("a pool skill without index"),
                };
                assert_eq!(x.measured, Some(want), "{skill:?} on task {}", x.index);
                if t.policy == ORACLE {
                    assert_eq!(
                        x.predicted,
                        Some(want),
                        "the oracle counts on what it measured"
                    );
                }
            }
        }
    }
    let names: Vec<String> = universal
        .points
        .iter()
        .map(|p| display_name(&p.policy))
        .collect();
    assert!(names.contains(&"ADL (oracle)".to_string()));
}

#[test]
fn the_screened_oracle_reads_a_prefix_of_the_unscreened_ones_rollouts() {
    let model = toy_model();
    let (n, levels, r) = (6usize, vec![0, 2], 6usize);
    let pairs_per_sequence = 2 * n + n * (n - 1) / 2;
    let config = |screen: usize, policies: &[&str]| EvaluationConfig {
        pretrained_levels: levels.clone(),
        sequences: 3,
        n_tasks: n,
        policies: policies.iter().map(|p| p.to_string()).collect(),
        oracle_rollouts: r,
        oracle_screen: screen,
        ..config()
    };
    let costs = |rep: &EvaluationReport, policy: &str| -> Vec<(f64, f64)> {
        rep.executions
            .iter()
            .filter(|e| e.policy == policy)
            .map(|e| (e.expected_cost, e.realised_cost))
            .collect()
    };
    // A screen as long as the measurement is no screen: both oracles plan and fare alike.
    let both = evaluate(
        &Toy::default(),
        &model,
        &config(r, &[ORACLE, ORACLE_FULL]),
        &|_, _, _| {},
    )
    .unwrap();
    assert_eq!(costs(&both, ORACLE), costs(&both, ORACLE_FULL));
    assert!(
        paired(&both, ORACLE, ORACLE_FULL)
            .iter()
            .all(|&(_, d, _, _)| d == 0.0)
    );
    for w in &both.work {
        assert_eq!(w.oracle_pairs, pairs_per_sequence);
        assert_eq!(w.oracle_rollouts, pairs_per_sequence * r);
        assert_eq!(w.oracle_screened_rollouts, pairs_per_sequence * r);
    }
    // Where every skill works every pair agrees after the screen: 2 rollouts each, and
    // the same plans as measuring all 6.
    let screened = evaluate(
        &Toy::always_succeeding(),
        &model,
        &config(2, &[ORACLE]),
        &|_, _, _| {},
    )
    .unwrap();
    let full = evaluate(
        &Toy::always_succeeding(),
        &model,
        &config(0, &[ORACLE]),
        &|_, _, _| {},
    )
    .unwrap();
    assert_eq!(costs(&screened, ORACLE), costs(&full, ORACLE));
    let work = screened.total_work();
    assert_eq!(work.oracle_pairs, 3 * pairs_per_sequence);
    assert_eq!(work.oracle_rollouts, 3 * pairs_per_sequence * 2);
    assert_eq!(work.oracle_screened_rollouts, work.oracle_rollouts);
    assert_eq!(
        full.total_work().oracle_rollouts,
        3 * pairs_per_sequence * r
    );
    // Run beside the unscreened oracle, the screened one still reads 2 of each pair's 6.
    let beside = evaluate(
        &Toy::always_succeeding(),
        &model,
        &config(2, &[ORACLE, ORACLE_FULL]),
        &|_, _, _| {},
    )
    .unwrap()
    .total_work();
    assert_eq!(beside.oracle_rollouts, 3 * pairs_per_sequence * r);
    assert_eq!(beside.oracle_screened_rollouts, 3 * pairs_per_sequence * 2);
    // Each sequence learns its pool (2) and, for the oracle, every task (6).
    assert!(screened.work.iter().all(|w| w.learns == 2 + n));
}

#[test]
fn the_cba_grid_reports_every_threshold_and_names_the_cheapest() {
    let model = toy_model();
    let config = EvaluationConfig {
        pretrained_levels: vec![2, 0],
        sequences: 2,
        n_tasks: 5,
        policies: ["adl", "cba:0.5"].map(String::from).to_vec(),
        cba_grid: vec![0.9, 0.2, 0.5],
        ..config()
    };
    let r = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
    let grid = r.cba_grid.clone().unwrap();
    assert_eq!(grid.thetas, [0.2, 0.5, 0.9]);
    assert_eq!(grid.levels, [0, 2]);
    for (theta, row) in grid.thetas.iter().zip(&grid.mean_cost) {
        for (level, cost) in grid.levels.iter().zip(row) {
            let p = r
                .points
                .iter()
                .find(|p| p.policy == cba_name(*theta) && p.pretrained == *level)
                .unwrap();
            assert_eq!(p.mean_cost, *cost);
        }
    }
    let means: Vec<f64> = grid
        .mean_cost
        .iter()
        .map(|row| (row[0] + row[1]) / 2.0)
        .collect();
    let best = means.iter().cloned().fold(f64::INFINITY, f64::min);
    let k = grid
        .thetas
        .iter()
        .position(|t| *t == grid.best_theta)
        .unwrap();
    assert_eq!(means[k], best);
    // cba:0.5 is both compared and in the grid: run once.
    assert_eq!(r.points.iter().filter(|p| p.policy == "cba:0.5").count(), 2);
    let csv = String::from_utf8(cba_grid_csv(&grid).unwrap()).unwrap();
    assert!(
        csv.starts_with("theta,cost_at_0,cost_at_2,mean_over_levels\n0.2,"),
        "{csv}"
    );
    let mut bad = config.clone();
    bad.cba_grid = vec![1.5];
    assert!(evaluate(&Toy::default(), &model, &bad, &|_, _, _| {}).is_err());
}

#[test]
fn cost_settings_share_the_sequences_and_change_the_plans() {
    let model = toy_model();
    let config = EvaluationConfig {
        pretrained_levels: vec![0],
        sequences: 2,
        n_tasks: 5,
        policies: ["adl", "delegate"].map(String::from).to_vec(),
        ..config()
    };
    let settings = cost_sweep();
    assert_eq!(settings.len(), 5);
    assert_eq!(settings[0], config.costs);
    let reports =
        evaluate_costs(&Toy::default(), &model, &config, &settings, &|_, _, _| {}).unwrap();
    assert_eq!(reports.len(), 5);
    for (r, c) in reports.iter().zip(&settings) {
        assert_eq!(r.config.costs, *c);
        for e in r.executions.iter().filter(|e| e.policy == "delegate") {
            assert_eq!(e.realised_cost, 5.0 * c.hum);
        }
    }
    // The paper's setting alone gives the same report as in the sweep, but for the work:
    // the sweep's counts the skills every setting's plans learned (each once).
    let alone = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
    for (a, b) in alone.work.iter().zip(&reports[0].work) {
        assert!(a.learns <= b.learns, "{a:?} {b:?}");
    }
    let (learned_alone, learned_sweep) =
        (alone.total_work().learns, reports[0].total_work().learns);
    assert!(
        learned_alone < learned_sweep,
        "the other settings learn more"
    );
    assert!(reports.iter().all(|r| r.work == reports[0].work));
    assert_eq!(
        EvaluationReport {
            work: Vec::new(),
            ..alone
        },
        EvaluationReport {
            work: Vec::new(),
            ..reports[0].clone()
        }
    );
}

#[test]
fn replanning_policies_run_beside_the_others_and_recover_from_a_world_where_nothing_fails() {
    let model = toy_model();
    let config = EvaluationConfig {
        pretrained_levels: vec![0, 2],
        sequences: 3,
        n_tasks: 6,
        policies: ["adl", REPLAN, REPLAN_FIXED, REPLAN_FREE_ORDER, ORACLE]
            .map(String::from)
            .to_vec(),
        oracle_rollouts: 4,
        ..config()
    };
    let report = evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap();
    assert_eq!(report.executions.len(), 3 * 2 * 5);
    let c = &config.costs;
    for e in &report.executions {
        assert_eq!(e.demos + e.delegations + e.attempts, 6, "{e:?}");
        let cost = e.demos as f64 * c.demo
            + e.delegations as f64 * c.hum
            + e.attempts as f64 * c.rob
            + e.failures as f64 * c.fail;
        assert!((cost - e.realised_cost).abs() < 1e-9, "{e:?}");
    }
    // Re-planning starts from ADL's plan: the same expected cost.
    let expected = |policy: &str| -> Vec<f64> {
        report
            .executions
            .iter()
            .filter(|e| e.policy == policy)
            .map(|e| e.expected_cost)
            .collect()
    };
    for (a, b) in expected("adl").iter().zip(expected(REPLAN)) {
        assert!((a - b).abs() < 1e-9);
    }
    assert_eq!(
        report.replan.len(),
        2 * 3,
        "three re-planning policies at two levels"
    );
    assert_eq!(
        report,
        evaluate(&Toy::default(), &model, &config, &|_, _, _| {}).unwrap(),
        "deterministic"
    );
    // With fixed estimates the re-plan of the remaining tasks is the rest of ADL's plan
    // (the library grows as the plan said), whatever the outcomes: the same executions.
    for world in [Toy::default(), Toy::always_succeeding()] {
        let r = evaluate(&world, &model, &config, &|_, _, _| {}).unwrap();
        let run = |policy: &str| -> Vec<(f64, usize, usize)> {
            r.executions
                .iter()
                .filter(|e| e.policy == policy)
                .map(|e| (e.realised_cost, e.demos, e.failures))
                .collect()
        };
        assert_eq!(run(REPLAN_FIXED), run("adl"), "{world:?}");
    }
}

#[test]
fn shards_of_an_evaluation_merge_into_the_whole_run() {
    let model = toy_model();
    let config = EvaluationConfig {
        pretrained_levels: vec![0, 2],
        sequences: 5,
        n_tasks: 5,
        policies: ["adl", "ad", REPLAN, ORACLE].map(String::from).to_vec(),
        oracle_rollouts: 3,
        ..config()
    };
    let costs = cost_sweep();
    let whole =
        evaluate_costs(&Toy::default(), &model, &config, &costs[..2], &|_, _, _| {}).unwrap();
    let shard = |index: usize| {
        let c = EvaluationConfig {
            shard: Some(Shard { index, count: 2 }),
            ..config.clone()
        };
        evaluate_costs(&Toy::default(), &model, &c, &costs[..2], &|_, _, _| {}).unwrap()
    };
    let (a, b) = (shard(0), shard(1));
    assert!(a[0].executions.iter().all(|e| e.sequence % 2 == 0));
    assert_eq!(merge_shards(&[b.clone(), a.clone()]).unwrap(), whole);
    let e = merge_shards(std::slice::from_ref(&a))
        .unwrap_err()
        .to_string();
    assert!(e.contains("sequences [1, 3] of 5 are in no shard"), "{e}");
    let e = merge_shards(&[a.clone(), a.clone()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("sequence 0 is in two shards"), "{e}");
    let mut other = b.clone();
    other[0].config.seed = 9;
    assert!(
        merge_shards(&[a, other])
            .unwrap_err()
            .to_string()
            .contains("another evaluation")
    );
}

#[test]
fn policy_names_are_the_papers() {
    assert_eq!(display_name("cba:0.2"), "CBA (θ=0.2)");
    assert_eq!(display_name("adl"), "ADL");
    assert_eq!(display_name(ORACLE), "ADL (oracle)");
}

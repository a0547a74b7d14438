//! Hand-made cases: each baseline follows its rule, costs are evaluated as documented, the
//! problem is validated field by field, policies parse, problems round-trip through JSON and plans
//! write their skills by name.

use adl_planner::{
    Action, CostOverrides, Costs, Order, PRETRAINED, Plan, PlanError, Policy, Problem, SkillRef,
    SolveStatus, SolverOptions, Task, evaluate, plan,
};

fn problem(rho: &[f64], transfer: &[(usize, usize, f64)], costs: Costs) -> Problem {
    let n = rho.len();
    let mut t = vec![vec![0.0; n]; n];
    for &(j, i, p) in transfer {
        t[j][i] = p;
    }
    Problem {
        costs,
        tasks: rho
            .iter()
            .enumerate()
            .map(|(i, &r)| Task {
                id: format!("t{}", i + 1),
                rho_pre: r,
                costs: CostOverrides::default(),
                pre_skill: None,
            })
            .collect(),
        transfer: t,
        transfer_sparse: None,
    }
}

fn actions(p: &Plan) -> Vec<Action> {
    p.decisions.iter().map(|d| d.action).collect()
}

fn run(problem: &Problem, policy: &str) -> Plan {
    plan(problem, &policy.parse().unwrap(), &SolverOptions::default()).unwrap()
}

use Action::{Act, Delegate, Learn};

#[test]
fn ad_acts_when_act_cost_at_most_c_hum_and_never_learns() {
    // act costs: 10 + 80 = 90 (act), 10 + 95 = 105 (delegate), 10 + 90 = 100 (tie: act)
    let p = problem(&[0.2, 0.05, 0.1], &[(0, 1, 1.0), (0, 2, 1.0)], Costs::PAPER);
    let plan = run(&p, "ad");
    assert_eq!(actions(&plan), [Act, Delegate, Act]);
    assert_eq!(plan.decisions[0].skill, Some(SkillRef::Pretrained(None)));
    assert!((plan.expected_cost - (90.0 + 100.0 + 100.0)).abs() < 1e-9);
    assert_eq!(plan.status, SolveStatus::Rule);
    assert_eq!(plan.gap, None);
}

#[test]
fn cba_acts_above_theta_else_learns() {
    let p = problem(
        &[0.0, 0.0, 0.0, 0.6],
        &[(0, 1, 0.9), (0, 2, 0.5)],
        Costs::PAPER,
    );
    let plan = run(&p, "cba:0.5");
    // t1: 0 -> learn; t2: 0.9 > 0.5 -> act with t1; t3: 0.5 not > 0.5 -> learn; t4: 0.6 -> act
    assert_eq!(actions(&plan), [Learn, Act, Learn, Act]);
    assert_eq!(plan.decisions[1].skill, Some(SkillRef::Learned(0)));
    assert_eq!(plan.decisions[1].success, Some(0.9));
    assert_eq!(plan.decisions[3].skill, Some(SkillRef::Pretrained(None)));
    let expected = 200.0 + (10.0 + 10.0) + 200.0 + (10.0 + 40.0);
    assert!((plan.expected_cost - expected).abs() < 1e-9);
}

#[test]
fn alm_compares_act_cost_with_c_demo() {
    // With c_demo = 200 acting (at most 110) always wins: ALM never learns.
    let p = problem(&[0.0, 0.0], &[(0, 1, 1.0)], Costs::PAPER);
    assert_eq!(actions(&run(&p, "alm")), [Act, Act]);
    // With c_demo = 50: t1 acts at 110 > 50 -> learn; t2 acts with t1 at 10 + 10 = 20 <= 50.
    // t3: 10 + 100 = 110 > 50 -> learn; tie case t4: 10 + 40 = 50 <= 50 -> act.
    let costs = Costs {
        demo: 50.0,
        ..Costs::PAPER
    };
    let p = problem(&[0.0, 0.0, 0.0, 0.6], &[(0, 1, 0.9)], costs);
    let plan = run(&p, "alm");
    assert_eq!(actions(&plan), [Learn, Act, Learn, Act]);
    assert!((plan.expected_cost - (50.0 + 20.0 + 50.0 + 50.0)).abs() < 1e-9);
}

#[test]
fn delegate_uses_per_task_c_hum() {
    let mut p = problem(&[0.9, 0.9], &[], Costs::PAPER);
    p.tasks[1].costs.hum = Some(80.0);
    let plan = run(&p, "delegate");
    assert_eq!(actions(&plan), [Delegate, Delegate]);
    assert_eq!(plan.expected_cost, 180.0);
}

#[test]
fn adl_learns_when_transfer_pays_off() {
    let costs = Costs {
        demo: 150.0,
        ..Costs::PAPER
    };
    let p = problem(&[0.0, 0.0, 0.0], &[(0, 1, 1.0), (0, 2, 1.0)], costs);
    let adl = run(&p, "adl");
    assert_eq!(actions(&adl), [Learn, Act, Act]);
    assert!((adl.expected_cost - 170.0).abs() < 1e-6);
    assert_eq!(adl.status, SolveStatus::Optimal);
    assert_eq!(run(&p, "exact").expected_cost, adl.expected_cost);
    assert_eq!(run(&p, "ad").expected_cost, 300.0);
}

#[test]
fn evaluate_uses_best_learned_skill_and_no_failure_cost_for_learn() {
    let p = problem(&[0.3, 0.0, 0.0], &[(0, 2, 0.5), (1, 2, 0.8)], Costs::PAPER);
    let e = evaluate(&p, &[Learn, Learn, Act]).unwrap();
    assert_eq!(e.decisions[0].expected_cost, 200.0);
    assert_eq!(e.decisions[0].skill, None);
    assert_eq!(e.decisions[2].skill, Some(SkillRef::Learned(1)));
    assert!((e.decisions[2].expected_cost - 30.0).abs() < 1e-9);
    assert!((e.expected_cost - 430.0).abs() < 1e-9);
    // Entries with j >= i are ignored.
    let mut q = p.clone();
    q.transfer[2][0] = 1.0;
    q.transfer[0][0] = 1.0;
    assert_eq!(evaluate(&q, &[Learn, Learn, Act]).unwrap(), e);
    let err = evaluate(&p, &[Act]).unwrap_err();
    assert_eq!(err.to_string(), "actions: 1 actions given for 3 tasks");
}

#[test]
fn validation_names_the_field() {
    let base = problem(&[0.2, 0.1, 0.0, 0.4], &[], Costs::PAPER);
    let check = |edit: &dyn Fn(&mut Problem), expected: &str| {
        let mut p = base.clone();
        edit(&mut p);
        assert_eq!(p.validate().unwrap_err().to_string(), expected);
        let err = plan(&p, &Policy::Adl, &SolverOptions::default()).unwrap_err();
        assert_eq!(err.to_string(), expected);
    };
    check(
        &|p| p.tasks[3].rho_pre = 1.2,
        "tasks[3].rho_pre: 1.2 is outside [0, 1]",
    );
    check(
        &|p| p.tasks[1].rho_pre = f64::NAN,
        "tasks[1].rho_pre: NaN is outside [0, 1]",
    );
    check(&|p| p.costs.demo = -1.0, "costs.demo: -1 is negative");
    check(
        &|p| p.costs.fail = f64::INFINITY,
        "costs.fail: inf is not a finite number",
    );
    check(
        &|p| p.tasks[2].costs.hum = Some(-5.0),
        "tasks[2].costs.hum: -5 is negative",
    );
    check(
        &|p| p.tasks[2].id = "t1".into(),
        "tasks[2].id: duplicate id \"t1\" (also tasks[0].id)",
    );
    check(
        &|p| p.tasks[0].id = "pretrained".into(),
        "tasks[0].id: \"pretrained\" is reserved for the pretrained library",
    );
    check(
        &|p| {
            p.transfer.pop();
        },
        "transfer: has 3 rows, expected 4 (one per task)",
    );
    check(
        &|p| {
            p.transfer[1].push(0.0);
        },
        "transfer[1]: has 5 entries, expected 4 (one per task)",
    );
    check(
        &|p| p.transfer[0][3] = -0.1,
        "transfer[0][3]: -0.1 is outside [0, 1]",
    );
}

#[test]
fn json_errors_name_the_field() {
    let err = Problem::from_json_str(r#"{"costs": {"rob": 1, "hum": 1, "fail": 1}, "tasks": []}"#)
        .unwrap_err();
    assert!(err.to_string().contains("missing field `demo`"), "{err}");
    let err = Problem::from_json_str(
        r#"{"costs": {"rob": 1, "hum": 1, "fail": 1, "demo": 1}, "tasks": [{"id": "a", "rho_pr": 0.1}], "transfer": [[0]]}"#,
    )
    .unwrap_err();
    assert!(err.to_string().contains("unknown field `rho_pr`"), "{err}");
    let err = Problem::from_json_str(
        r#"{"costs": {"rob": 1, "hum": 1, "fail": 1, "demo": 1}, "tasks": [{"id": "a", "rho_pre": 2}], "transfer": [[0]]}"#,
    )
    .unwrap_err();
    assert_eq!(err.to_string(), "tasks[0].rho_pre: 2 is outside [0, 1]");
}

#[test]
fn policies_parse_and_display() {
    for s in [
        "adl",
        "ad",
        "cba:0.2",
        "cba:0.5",
        "alm",
        "delegate",
        "greedy",
        "lagrange",
        "exact",
        "adl-free-order",
        "greedy-free-order",
        "lagrange-free-order",
        "exact-free-order",
    ] {
        assert_eq!(s.parse::<Policy>().unwrap().to_string(), s);
    }
    let err = |s: &str| s.parse::<Policy>().unwrap_err().to_string();
    assert_eq!(
        err("greedy-ish"),
        "policy: unknown policy `greedy-ish` (expected adl, ad, cba:THETA, alm, delegate, greedy, \
         lagrange, exact, adl-free-order, greedy-free-order, lagrange-free-order or \
         exact-free-order)"
    );
    assert_eq!(err("cba"), "policy: cba needs a threshold, e.g. cba:0.2");
    assert_eq!(
        err("cba:1.5"),
        "policy: cba threshold `1.5` is not a probability in [0, 1]"
    );
}

#[test]
fn exact_refuses_more_than_20_tasks() {
    let p = problem(&[0.0; 21], &[], Costs::PAPER);
    let err = plan(&p, &Policy::Exact, &SolverOptions::default()).unwrap_err();
    assert_eq!(err, PlanError::TooLarge { n: 21, max: 20 });
    assert_eq!(
        err.to_string(),
        "exact search supports at most 20 tasks, the problem has 21"
    );
}

#[test]
fn empty_problem_plans_to_nothing() {
    let p = problem(&[], &[], Costs::PAPER);
    for policy in Policy::all(0, Order::Free) {
        let plan = plan(&p, &policy, &SolverOptions::default()).unwrap();
        assert_eq!(plan.expected_cost, 0.0);
        assert!(plan.decisions.is_empty());
    }
}

#[test]
fn problems_round_trip_and_plans_write_their_skills_by_name() {
    let mut p = problem(&[0.2, 0.0, 0.5], &[(0, 1, 0.7), (1, 2, 0.9)], Costs::PAPER);
    p.tasks[0].costs.hum = Some(80.0);
    let text = serde_json::to_string(&p).unwrap();
    assert_eq!(Problem::from_json_str(&text).unwrap(), p);
    for policy in Policy::all(3, Order::Free) {
        let plan = plan(&p, &policy, &SolverOptions::default()).unwrap();
        let json = serde_json::to_value(plan.named(&[])).unwrap();
        for key in [
            "policy",
            "expected_cost",
            "status",
            "gap",
            "solve_ms",
            "decisions",
        ] {
            assert!(json.get(key).is_some(), "{key} missing");
        }
        let d = &json["decisions"][0];
        for key in ["task", "action", "skill", "success", "expected_cost"] {
            assert!(d.get(key).is_some(), "decisions[0].{key} missing");
        }
        for (k, d) in plan.decisions.iter().enumerate() {
            let want = match d.skill {
                None => serde_json::Value::Null,
                Some(SkillRef::Pretrained(_)) => PRETRAINED.into(),
                Some(SkillRef::Learned(j)) => p.tasks[j].id.clone().into(),
            };
            assert_eq!(json["decisions"][k]["skill"], want, "{policy}");
        }
    }
}

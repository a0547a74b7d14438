//! The sparse transfer format (`transfer_sparse`): the same plans as the dense table, JSON that
//! round-trips, and one-line errors naming the entry.

use adl_planner::generate::{random, random_sparse, varied};
use adl_planner::{Order, Policy, Problem, SolverOptions, SparseTransfer, plan};

#[test]
fn a_sparse_table_plans_exactly_like_the_dense_one() {
    let options = SolverOptions::default();
    for seed in 0..6u64 {
        let n = 6 + seed as usize * 3;
        let dense = if seed % 2 == 0 {
            random(n, seed, 4)
        } else {
            varied(n, seed)
        };
        let sparse = dense.clone().into_sparse();
        assert!(sparse.transfer.is_empty());
        assert_eq!(sparse.transfer_sparse.as_ref().unwrap().len(), {
            dense
                .transfer
                .iter()
                .flatten()
                .filter(|&&t| t != 0.0)
                .count()
        });
        assert_eq!(sparse.dense_transfer(), dense.transfer);
        assert_eq!(sparse.clone().into_dense(), dense);
        for j in 0..n {
            for i in 0..n {
                assert_eq!(sparse.transfer_to(j, i), dense.transfer[j][i]);
            }
        }
        for policy in Policy::all(n, Order::Free) {
            let a = plan(&dense, &policy, &options).unwrap();
            let b = plan(&sparse, &policy, &options).unwrap();
            assert_eq!(a.decisions, b.decisions, "seed {seed} {policy}");
            assert_eq!(a.expected_cost, b.expected_cost);
            assert_eq!(a.order, b.order);
        }
    }
    // The sparse generator draws the same problem without the n x n table.
    let dense = random(40, 3, 5);
    assert_eq!(random_sparse(40, 3, 5), dense.clone().into_sparse());
    assert_eq!(random_sparse(40, 3, 5).into_dense(), dense);
}

#[test]
fn sparse_json_round_trips_and_both_formats_parse() {
    let sparse = r#"{"costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
        "tasks": [{"id": "a"}, {"id": "b", "rho_pre": 0.1}, {"id": "c"}],
        "transfer_sparse": [[0, 1, 0.9], [2, 0, 0.5]]}"#;
    let p = Problem::from_json_str(sparse).unwrap();
    assert_eq!(p.transfer_to(0, 1), 0.9);
    assert_eq!(p.transfer_to(2, 0), 0.5);
    assert_eq!(p.transfer_to(1, 0), 0.0);
    assert_eq!(p.transfer(2, 0), 0.0, "the given order ignores j >= i");
    let text = serde_json::to_string(&p).unwrap();
    assert!(
        text.contains("\"transfer_sparse\":[[0,1,0.9],[2,0,0.5]]"),
        "{text}"
    );
    assert!(!text.contains("\"transfer\""), "{text}");
    assert_eq!(Problem::from_json_str(&text).unwrap(), p);
    let dense = p.clone().into_dense();
    let text = serde_json::to_string(&dense).unwrap();
    assert!(text.contains("\"transfer\":[[0.0,0.9,0.0],"), "{text}");
    assert_eq!(Problem::from_json_str(&text).unwrap(), dense);
    // An empty list is an all-zero table.
    let empty = r#"{"costs": {"rob": 1, "hum": 1, "fail": 1, "demo": 1},
        "tasks": [{"id": "a"}, {"id": "b"}], "transfer_sparse": []}"#;
    let p = Problem::from_json_str(empty).unwrap();
    assert_eq!(p.dense_transfer(), vec![vec![0.0; 2]; 2]);
}

#[test]
fn bad_sparse_entries_are_one_line_errors_naming_the_entry() {
    let with = |entries: &str| {
        format!(
            r#"{{"costs": {{"rob": 10, "hum": 100, "fail": 100, "demo": 200}},
            "tasks": [{{"id": "a"}}, {{"id": "b"}}, {{"id": "c"}}], {entries}}}"#
        )
    };
    for (entries, expected) in [
        (
            r#""transfer_sparse": [[0, 1, 0.5], [0, 3, 0.5]]"#,
            "transfer_sparse[1]: task index 3 is not below the number of tasks, 3",
        ),
        (
            r#""transfer_sparse": [[99999999999999999999, 1, 0.5]]"#,
            "transfer_sparse[0]:",
        ),
        (
            r#""transfer_sparse": [[0, 1, 1.5]]"#,
            "transfer_sparse[0]: 1.5 is outside [0, 1]",
        ),
        (
            r#""transfer_sparse": [[0, 1, 0.5], [2, 1, 0.1], [0, 1, 0.7]]"#,
            "transfer_sparse[2]: entry (0, 1) is given twice (also transfer_sparse[0])",
        ),
        (
            r#""transfer_sparse": [[0, 1]]"#,
            "transfer_sparse[0]: expected [j, i, p] with task indices j, i and a probability p",
        ),
        (
            r#""transfer_sparse": [[0, -1, 0.5]]"#,
            "transfer_sparse[0]: expected [j, i, p]",
        ),
        (
            r#""transfer_sparse": [[0.5, 1, 0.5]]"#,
            "transfer_sparse[0]: expected [j, i, p]",
        ),
        (
            r#""transfer_sparse": [[0, 1, 0.5]], "transfer": [[0, 0, 0], [0, 0, 0], [0, 0, 0]]"#,
            "transfer_sparse: given together with transfer; give one of them",
        ),
        (
            r#""transfer_sparse": {"a": 1}"#,
            "a list of [j, i, p] entries",
        ),
    ] {
        let e = Problem::from_json_str(&with(entries))
            .unwrap_err()
            .to_string();
        assert!(e.contains(expected), "{entries}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
    // Built in code, the same checks apply when planning.
    let mut p = random(3, 1, 2).into_sparse();
    p.transfer_sparse = Some(SparseTransfer::new(vec![(0, 1, 0.5), (1, 7, 0.5)]));
    let e = plan(&p, &Policy::Lagrange, &SolverOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "transfer_sparse[1]: task index 7 is not below the number of tasks, 3"
    );
}

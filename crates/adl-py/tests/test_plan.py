"""adl.Problem and adl.plan: problems from dicts and numpy arrays, every policy and order, and the
same costs and decisions as `cargo xtask plan --problem ... --json`."""

import json

import numpy as np
import pytest

import adl
from conftest import adl_cli

EXAMPLE = {
    "costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
    "tasks": [{"id": "t1", "rho_pre": 0.2, "costs": {"hum": 80}}, {"id": "t2"}],
    "transfer": [[0, 0.9], [0, 0]],
}


def test_problem_from_a_dict_and_from_arrays_are_the_same():
    a = adl.Problem(EXAMPLE)
    b = adl.Problem(
        rho_pre=np.array([0.2, 0.0]),
        transfer=np.array([[0, 0.9], [0, 0]]),
        costs=EXAMPLE["costs"],
        ids=["t1", "t2"],
        task_costs=[{"hum": 80}, {}],
    )
    assert a.to_dict() == b.to_dict()
    assert a.n == len(a) == 2 and a.ids == ["t1", "t2"]
    assert a.rho_pre.dtype == np.float64 and a.rho_pre.tolist() == [0.2, 0.0]
    assert a.transfer.shape == (2, 2) and a.transfer[0, 1] == 0.9
    assert adl.Problem(json.dumps(EXAMPLE)).to_dict() == a.to_dict()
    # integer arrays and plain lists are converted
    c = adl.Problem(rho_pre=[0, 0], transfer=np.zeros((2, 2), dtype=int))
    assert c.ids == ["t1", "t2"] and c.costs["demo"] == 200


def test_plan_returns_decisions_and_expected_cost():
    p = adl.plan(adl.Problem(EXAMPLE))
    assert p.policy == "adl" and p.status == "optimal"
    assert p.actions == [d.action for d in p.decisions]
    assert p.expected_cost == pytest.approx(sum(d.expected_cost for d in p.decisions))
    assert p.to_dict()["expected_cost"] == p.expected_cost
    free = adl.plan(adl.Problem(EXAMPLE), "adl", order="free")
    assert free.policy == "adl-free-order" and free.order is not None
    assert free.expected_cost <= p.expected_cost + 1e-9
    plans = adl.plan(adl.Problem(EXAMPLE), "all")
    assert isinstance(plans, list) and plans[0].policy == "adl"
    assert min(q.expected_cost for q in plans) == pytest.approx(p.expected_cost)


def test_plans_match_the_command_line_on_the_example_problem(root):
    problem = adl.Problem.load(root / "scenes" / "example-problem.json")
    for order in ["given", "free"]:
        cli = json.loads(
            adl_cli("plan", "--problem", "scenes/example-problem.json", "--policy", "all",
                    "--order", order, "--json").stdout
        )
        py = adl.plan(problem, "all", order=order)
        assert [q.policy for q in py] == [c["policy"] for c in cli]
        for q, c in zip(py, cli):
            assert q.expected_cost == c["expected_cost"], q.policy
            d = q.to_dict()
            assert d["decisions"] == c["decisions"], q.policy
            assert d.get("order") == c.get("order")


def test_bad_problems_raise_adl_error_with_the_command_lines_message(root, tmp_path):
    bad = json.loads(json.dumps(EXAMPLE))
    bad["tasks"][1]["rho_pre"] = 1.2
    with pytest.raises(adl.AdlError) as e:
        adl.Problem(bad)
    assert str(e.value) == "tasks[1].rho_pre: 1.2 is outside [0, 1]"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    cli = adl_cli("plan", "--problem", str(path), check=False)
    assert cli.returncode != 0 and cli.stderr.strip().endswith(str(e.value))
    assert len(cli.stderr.strip().splitlines()) == 1
    with pytest.raises(adl.AdlError, match="transfer: has 1 rows, expected 2"):
        adl.Problem(rho_pre=[0, 0], transfer=[[0, 0]], ids=["a", "b"])
    with pytest.raises(adl.AdlError, match="duplicate id"):
        adl.Problem(rho_pre=[0, 0], transfer=np.zeros((2, 2)), ids=["a", "a"])
    with pytest.raises(adl.AdlError, match="unknown policy `nope`"):
        adl.plan(adl.Problem(EXAMPLE), "nope")
    with pytest.raises(adl.AdlError, match="policy cba:0.5 follows the given order"):
        adl.plan(adl.Problem(EXAMPLE), "cba:0.5", order="free")
    with pytest.raises(adl.AdlError, match="unknown order"):
        adl.plan(adl.Problem(EXAMPLE), order="sideways")
    assert issubclass(adl.AdlError, ValueError)

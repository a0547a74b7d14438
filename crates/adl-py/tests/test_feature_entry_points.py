"""Tasks given by feature vectors reach a plan four ways: `adl plan --tasks-file`, `adl session
--tasks-file`, `adl.Predictor.problem` (then `adl.plan`) and `adl.Predictor.session`. All four call
one Rust function (`adl_eval::features::feature_tables`), so on the same inputs, good and bad, they
give the same plans, the same decisions and the same one-line errors (the command line's naming
the file the error is about)."""

import json
import os
import subprocess

import pytest

import adl
from conftest import OWN, ROOT, adl_cli
from test_session import outcome


def drive_python(session: adl.Session) -> list:
    log = []
    while (d := session.next()) is not None:
        success = outcome(d["task"]) if d["action"] == "act" else None
        cost = session.observe(d["task"], success)
        log.append((d["task"], d["action"], d["skill"], d["success"], d["expected_cost"], cost))
    return log


def drive_cli(args: list):
    """`adl session ARGS` answered with `outcome`: the log, or the error it exits with."""
    binary = os.environ.get("ADL_BIN", str(ROOT / "target" / "debug" / "adl"))
    p = subprocess.Popen([binary, "session", *args], cwd=ROOT, stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = []

    def say(obj):
        p.stdin.write(json.dumps(obj) + "\n")
        p.stdin.flush()
        line = p.stdout.readline()
        return json.loads(line) if line else None

    try:
        while (d := say({"op": "next"})) is not None and not d.get("done"):
            req = {"op": "observe", "task": d["task"]}
            if d["action"] == "act":
                req["success"] = outcome(d["task"])
            a = say(req)
            log.append((d["task"], d["action"], d["skill"], d["success"], d["expected_cost"],
                        a["cost"]))
    except BrokenPipeError:
        pass
    try:
        p.stdin.close()
    except BrokenPipeError:
        pass
    err = p.stderr.read().strip()
    if p.wait() != 0:
        return None, err
    return log, None


def without_times(plans: list) -> list:
    return [{k: v for k, v in p.items() if k != "solve_ms"} for p in plans]


GOOD_TASKS = json.loads((OWN / "tasks.json").read_text())
GOOD_LIBRARY = json.loads((OWN / "library.json").read_text())

# (name, tasks, library or None, costs "rob,hum,fail,demo" or None)
GOOD = [
    ("the README's example", GOOD_TASKS, GOOD_LIBRARY, None),
    ("no library", GOOD_TASKS, None, None),
    ("costs given", GOOD_TASKS, GOOD_LIBRARY, "10,80,120,150"),
    ("bare vectors", [[22.5, 2.0, 0.77], [13.4, 0.8, 0.9], [20.0, 1.0, 0.5]],
     [[22.0, 2.0, 0.7]], None),
]
BAD = [
    ("a short vector", {"tasks": [[1, 2]]}, None, "tasks", "tasks[0]: 2 values, the model takes 3"),
    ("an unknown feature",
     {"tasks": [{"features": {"friction": 0.2, "colour": 1}}]}, None, "tasks",
     'unknown feature "colour"'),
    ("no tasks", {"tasks": []}, None, "tasks", "no tasks to plan"),
    ("an empty list", [], None, "tasks", "no tasks to plan"),
    ("a library with costs", GOOD_TASKS, {"costs": GOOD_TASKS["costs"], "tasks": [[1, 1, 0.5]]},
     "library", "a library has no costs"),
    ("a short library vector", GOOD_TASKS, [[1, 2]], "library",
     "library[0]: 2 values, the model takes 3"),
    ("two tasks of one id",
     {"tasks": [{"id": "a", "features": [10, 1, 0.5]}, {"id": "a", "features": [12, 1, 0.5]}]},
     None, "tasks", 'duplicate id "a"'),
    ("a negative cost",
     {"tasks": [{"id": "a", "features": [10, 1, 0.5], "costs": {"hum": -5}}]}, None, "tasks",
     "is negative"),
    ("not a task list", {"jobs": []}, None, "tasks", 'unknown field "jobs"'),
]


def files(tmp_path, tasks, library):
    t = tmp_path / "tasks.json"
    t.write_text(json.dumps(tasks))
    args = ["--tasks-file", str(t)]
    lib = None
    if library is not None:
        lib = tmp_path / "library.json"
        lib.write_text(json.dumps(library))
        args += ["--library", str(lib)]
    return args, t, lib


def costs_dict(costs):
    if costs is None:
        return None
    rob, hum, fail, demo = (float(c) for c in costs.split(","))
    return {"rob": rob, "hum": hum, "fail": fail, "demo": demo}


@pytest.mark.parametrize("name,tasks,library,costs", GOOD, ids=[g[0] for g in GOOD])
def test_good_inputs_give_the_same_plans_and_sessions_four_ways(
        own_model, tmp_path, name, tasks, library, costs):
    model = adl.Predictor.load(own_model)
    args, _, _ = files(tmp_path, tasks, library)
    args += ["--model", str(own_model)] + (["--costs", costs] if costs else [])
    # plan: the command line against Predictor.problem + adl.plan, every policy.
    cli = json.loads(adl_cli("plan", *args, "--policy", "all", "--json").stdout)
    problem = model.problem(tasks, library=library, costs=costs_dict(costs))
    py = [p.to_dict() for p in adl.plan(problem, "all")]
    assert without_times(cli) == without_times(py), name
    # session: the command line against Predictor.session, re-planning and open loop.
    for policy in ["adl-replan", "adl"]:
        log, err = drive_cli([*args, "--policy", policy])
        assert err is None, err
        session = model.session(tasks, library=library, costs=costs_dict(costs), policy=policy)
        assert drive_python(session) == log, (name, policy)
        assert len(log) == problem.n
    # The open-loop session hands out the plan's decisions (ADL's, planned once).
    adl_plan = next(p for p in py if p["policy"] == "adl")
    open_loop = model.session(tasks, library=library, costs=costs_dict(costs), policy="adl")
    handed = []
    while (d := open_loop.next()) is not None:
        handed.append((d["task"], d["action"], d["skill"], d["expected_cost"]))
        open_loop.observe(d["task"], True if d["action"] == "act" else None)
    planned = [(d["task"], d["action"], d["skill"], d["expected_cost"])
               for d in adl_plan["decisions"]]
    assert handed == planned, name


@pytest.mark.parametrize("name,tasks,library,about,needle", BAD, ids=[b[0] for b in BAD])
def test_bad_inputs_give_the_same_one_line_error_four_ways(
        own_model, tmp_path, name, tasks, library, about, needle):
    model = adl.Predictor.load(own_model)
    args, t, lib = files(tmp_path, tasks, library)
    args += ["--model", str(own_model)]
    with pytest.raises(adl.AdlError) as problem_error:
        model.problem(tasks, library=library)
    with pytest.raises(adl.AdlError) as session_error:
        model.session(tasks, library=library)
    message = str(problem_error.value)
    assert needle in message and "\n" not in message, message
    assert str(session_error.value) == message
    file = lib if about == "library" else t
    plan = adl_cli("plan", *args, check=False)
    assert plan.returncode != 0
    assert plan.stderr.strip() == f"error: {file}: {message}"
    log, err = drive_cli(args)
    assert log is None
    assert err == f"error: {file}: {message}"

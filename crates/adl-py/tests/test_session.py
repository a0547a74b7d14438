"""adl.Session: the same decisions, costs and errors as `adl session` on the same outcomes, and
the state file of one resumed by the other."""

import json
import subprocess

import pytest

import adl
from conftest import OWN, ROOT, adl_cli


def outcome(task: str) -> bool:
    """A fixed world: acts on tasks whose id ends in an odd digit fail."""
    return not task[-1].isdigit() or int(task[-1]) % 2 == 0


def drive_python(session: adl.Session) -> list:
    log = []
    while (d := session.next()) is not None:
        success = outcome(d["task"]) if d["action"] == "act" else None
        cost = session.observe(d["task"], success)
        log.append((d["task"], d["action"], d["skill"], round(d["expected_cost"], 9), cost))
    return log


def drive_cli(args: list, state=None) -> list:
    """Run `adl session ARGS`, answering each decision with `outcome`, line by line."""
    cmd = [str(ROOT / "target" / "debug" / "adl"), "session", *args]
    if state:
        cmd += ["--state", str(state)]
    p = subprocess.Popen(cmd, cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    log = []

    def say(obj):
        p.stdin.write(json.dumps(obj) + "\n")
        p.stdin.flush()
        return json.loads(p.stdout.readline())

    while not (d := say({"op": "next"})).get("done"):
        req = {"op": "observe", "task": d["task"]}
        if d["action"] == "act":
            req["success"] = outcome(d["task"])
        a = say(req)
        log.append((d["task"], d["action"], d["skill"], round(d["expected_cost"], 9), a["cost"]))
    p.stdin.close()
    assert p.wait() == 0
    return log


def test_a_problem_session_decides_as_the_command_line(tmp_path):
    problem = adl.Problem.load(ROOT / "scenes" / "example-problem.json")
    for policy in ["adl-replan", "adl", "adl-replan-free-order"]:
        py = drive_python(adl.Session(problem, policy=policy))
        cli = drive_cli(["--problem", "scenes/example-problem.json", "--policy", policy])
        assert py == cli, policy
        assert len(py) == problem.n
    # Re-planning with failures costs no more than following the plan blindly here.
    replan = sum(c for *_, c in drive_python(adl.Session(problem)))
    blind = sum(c for *_, c in drive_python(adl.Session(problem, policy="adl")))
    assert replan <= blind


def test_a_feature_vector_session_and_the_state_file_of_the_command_line(own_model, tmp_path):
    tasks = json.loads((OWN / "tasks.json").read_text())
    library = json.loads((OWN / "library.json").read_text())
    model = adl.Predictor.load(own_model)
    py = drive_python(model.session(tasks, library=library))
    args = ["--tasks-file", str(OWN / "tasks.json"), "--library", str(OWN / "library.json"),
            "--model", str(own_model)]
    state = tmp_path / "state.json"
    assert drive_cli(args, state) == py
    # The command line's state, read by Python: the session is over, at the same cost.
    done = adl.Session.from_json(state.read_text())
    assert done.done and done.total_cost == pytest.approx(sum(c for *_, c in py))
    # A session saved halfway by Python goes on as one never saved.
    s = model.session(tasks, library=library)
    for _ in range(5):
        d = s.next()
        s.observe(d["task"], outcome(d["task"]) if d["action"] == "act" else None)
    resumed = adl.Session.from_json(s.to_json())
    assert drive_python(resumed) == py[5:]


def test_session_errors_are_adl_errors_with_the_command_lines_message():
    s = adl.Session(adl.Problem.load(ROOT / "scenes" / "example-problem.json"))
    with pytest.raises(adl.AdlError, match="no decision is waiting"):
        s.observe("peg-a1", True)
    d = s.next()
    with pytest.raises(adl.AdlError, match="the decision waiting is for task"):
        s.observe("nope", True)
    assert s.next() == d
    with pytest.raises(adl.AdlError, match="a session runs adl"):
        adl.Session(adl.Problem.load(ROOT / "scenes" / "example-problem.json"), policy="cba:0.5")
    cli = adl_cli("session", "--problem", "scenes/example-problem.json", "--policy", "cba:0.5",
                  check=False)
    assert cli.returncode != 0 and "a session runs adl" in cli.stderr

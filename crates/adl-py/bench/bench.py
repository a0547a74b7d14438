"""Python overhead of the `adl` package against the command line (run: cargo xtask bench python).

Prints medians over repeated runs:
- planning one n = 100 problem (seeded, clustered transfer like adl_planner::generate) with the
  ADL MIP: `adl.plan` in this process against `adl plan --problem F --json` as a process (whose
  time includes starting it, reading the file and printing JSON; its own `solve_ms` is shown too);
- inference with the committed block-insertion model on 10,000 (train task, test task) pairs
  given as numpy arrays: `Predictor.predict`, pairs per second.
"""

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import adl

ROOT = Path(os.environ.get("ADL_ROOT", Path(__file__).resolve().parents[3]))
BIN = os.environ.get("ADL_BIN", str(ROOT / "target" / "debug" / "adl"))


def clustered(n: int, seed: int) -> dict:
    """rho_pre ~ U(0, 0.6); clusters of ~10 tasks, T = 0.95 exp(-|u_i - u_j| / 0.3) within a
    cluster, else U(0, 0.1)."""
    rng = np.random.default_rng(seed)
    cluster = rng.integers(0, max(1, n // 10), n)
    u = rng.random(n)
    same = cluster[:, None] == cluster[None, :]
    t = np.where(same, 0.95 * np.exp(-np.abs(u[:, None] - u[None, :]) / 0.3), rng.random((n, n)) * 0.1)
    return {
        "costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
        "tasks": [{"id": f"t{i + 1}", "rho_pre": float(r)} for i, r in enumerate(rng.random(n) * 0.6)],
        "transfer": np.round(t, 6).tolist(),
    }


def median_ms(f, runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        f()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--runs", type=int, default=21)
    ap.add_argument("--pairs", type=int, default=10_000)
    args = ap.parse_args()

    doc = clustered(args.n, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "problem.json"
        path.write_text(json.dumps(doc))
        problem = adl.Problem(doc)
        py_plan = adl.plan(problem)
        py_plans = []
        py_ms = median_ms(lambda: py_plans.append(adl.plan(problem)), args.runs)
        py_dict_ms = median_ms(lambda: adl.plan(adl.Problem(doc)), args.runs)
        cli_runs = []

        def cli() -> None:
            out = subprocess.run([BIN, "plan", "--problem", str(path), "--json"], check=True,
                                 capture_output=True, text=True).stdout
            cli_runs.append(json.loads(out))

        cli_ms = median_ms(cli, args.runs)
    assert all(r["expected_cost"] == py_plan.expected_cost for r in cli_runs), "plans differ"
    print(f"planning n = {args.n} (adl MIP, {args.runs} runs, medians; same cost "
          f"{py_plan.expected_cost:.2f} from both):")
    print(f"  python adl.plan(problem)              {py_ms:8.2f} ms  (solve_ms "
          f"{statistics.median(q.solve_ms for q in py_plans):.2f})")
    print(f"  python adl.plan(adl.Problem(dict))    {py_dict_ms:8.2f} ms")
    print(f"  cli `adl plan --problem F --json`     {cli_ms:8.2f} ms  (solve_ms "
          f"{statistics.median(r['solve_ms'] for r in cli_runs):.2f})")

    model = adl.Predictor.load(ROOT / "models" / "precond")
    lo, hi = np.array(model.feature_ranges).T
    rng = np.random.default_rng(1)
    k = len(model.feature_names)
    a = lo + (hi - lo) * rng.random((args.pairs, k))
    b = lo + (hi - lo) * rng.random((args.pairs, k))
    ms = median_ms(lambda: model.predict(a, b), args.runs)
    print(f"inference, {args.pairs} pairs of {k} features as numpy arrays ({args.runs} runs): "
          f"{ms:.2f} ms, {args.pairs / ms * 1e3:,.0f} pairs/s")


if __name__ == "__main__":
    main()

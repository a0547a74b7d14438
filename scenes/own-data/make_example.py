"""Writes the example own-data files beside this script (seeded, standard library only).

A made-up peg-in-hole task family for a lab's arm: a task is a peg diameter, a clearance and a
friction coefficient. A skill learned on task A succeeds on task B with probability

    p = 0.95 * exp(-((dB - dA) / 8 mm)^2) * exp(-max(0, cA - cB) / 0.8 mm) * (1 - 0.6 max(0, fB - fA))

(it transfers to pegs of similar size, to looser fits, and to less sticky ones); each pair is run
10 times. Run: python3 scenes/own-data/make_example.py
"""

import json
import math
import random
from pathlib import Path

HERE = Path(__file__).resolve().parent
FEATURES = ["peg_diameter_mm", "clearance_mm", "friction"]
RANGES = [(6.0, 30.0), (0.1, 2.0), (0.1, 0.9)]


def task(rng):
    return [round(rng.uniform(lo, hi), 3) for lo, hi in RANGES]


def success(a, b):
    (da, ca, fa), (db, cb, fb) = a, b
    return (
        0.95
        * math.exp(-(((db - da) / 8.0) ** 2))
        * math.exp(-max(0.0, ca - cb) / 0.8)
        * (1.0 - 0.6 * max(0.0, fb - fa))
    )


def main():
    rng = random.Random(13)
    skills = [task(rng) for _ in range(30)]
    tests = [task(rng) for _ in range(16)]
    header = ["train_task", "test_task"]
    header += [f"train_{f}" for f in FEATURES] + [f"test_{f}" for f in FEATURES]
    header += ["trials", "successes"]
    lines = [",".join(header)]
    for i, a in enumerate(skills):
        for j, b in enumerate(tests):
            p = success(a, b)
            s = sum(rng.random() < p for _ in range(10))
            row = [f"skill{i:02}", f"test{j:02}"] + [str(v) for v in a + b] + ["10", str(s)]
            lines.append(",".join(row))
    (HERE / "pairs.csv").write_text("\n".join(lines) + "\n")

    named = lambda f: dict(zip(FEATURES, f))
    # 16 tasks around 3 kinds of peg (a skill learned on one serves the others of its kind)
    kinds = [task(rng) for _ in range(3)]
    seq = []
    for _ in range(16):
        d, c, f = rng.choice(kinds)
        seq.append([round(d + rng.uniform(-1, 1), 3), round(min(2.0, max(0.1, c + rng.uniform(0, 0.2))), 3),
                    round(min(0.9, max(0.1, f + rng.uniform(-0.05, 0.05))), 3)])
    tasks = [{"id": f"peg{k + 1:02}", "features": named(f)} for k, f in enumerate(seq)]
    tasks[3]["costs"] = {"hum": 60}  # a task the human finds easy
    tasks[15] = seq[15]  # a bare feature vector (id t16)
    doc = {"costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200}, "tasks": tasks}
    (HERE / "tasks.json").write_text(json.dumps(doc, indent=1) + "\n")
    library = {"tasks": [{"id": f"lib{k + 1}", "features": named(task(rng))} for k in range(2)]}
    (HERE / "library.json").write_text(json.dumps(library, indent=1) + "\n")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Paired differences of realised cost between two figure runs of the same sequences: for each
level of pre-trained skills, the mean of B's cost minus A's over the sequences both ran, with
its 95 % interval (Student's t, as the figure's own `diff_vs_adl`).

A figure's own table pairs its policies with ADL within one run; this pairs across runs, for
example the same boards planned with two models (execution noise depends on the sequence and
the task only, so runs of the same seed and sequences pair exactly):

    python3 crates/adl-eval/tools/paired.py out/held-out-tasks/report.json \\
        out/held-out/report.json

prints, per level, the committed model's run (B) minus the other model's (A). `--policy P`
(default adl) picks the policy of both runs; `--policy-b Q` another policy for B. A level is
printed only where both runs have the policy; sequences one run lacks are left out and counted.
Plain Python (json only).

Usage: paired.py A/report.json B/report.json [--policy P] [--policy-b Q]"""

import json
import math
import sys

# Student's t at 0.975 for 1..30 degrees of freedom (adl-stats' `t_975`).
T975 = [12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
        2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
        2.0796, 2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423]


def t975(df):
    if df <= 30:
        return T975[df - 1]
    z, v = 1.959964, float(df)
    return z + (z**3 + z) / (4 * v) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * v * v)


def costs(path, policy):
    try:
        with open(path) as f:
            executions = json.load(f)["executions"]
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"{path}: not a figure's report.json ({e})")
    out = {(e["pretrained"], e["sequence"]): e["realised_cost"]
           for e in executions if e["policy"] == policy}
    if not out:
        sys.exit(f"{path}: no executions of policy `{policy}`")
    return out


def main(argv):
    args, flags = [], {"--policy": "adl", "--policy-b": None}
    it = iter(argv)
    for a in it:
        if a in flags:
            flags[a] = next(it, None)
            if flags[a] is None:
                sys.exit(f"{a} needs a value")
        elif a.startswith("-"):
            sys.exit(__doc__.strip().splitlines()[-1])
        else:
            args.append(a)
    if len(args) != 2:
        sys.exit(__doc__.strip().splitlines()[-1])
    pa = flags["--policy"]
    pb = flags["--policy-b"] or pa
    a, b = costs(args[0], pa), costs(args[1], pb)
    print(f"{pb} ({args[1]}) minus {pa} ({args[0]}), paired by sequence, 95 % interval")
    for level in sorted({k[0] for k in a} & {k[0] for k in b}):
        keys = sorted(k for k in a if k[0] == level and k in b)
        left = sum(1 for k in a if k[0] == level) + sum(1 for k in b if k[0] == level) - 2 * len(keys)
        d = [b[k] - a[k] for k in keys]
        n = len(d)
        m = sum(d) / n
        half = 0.0
        if n > 1:
            sd = math.sqrt(sum((x - m) ** 2 for x in d) / (n - 1))
            half = t975(n - 1) * sd / math.sqrt(n)
        note = f" ({left} unpaired left out)" if left else ""
        print(f"  {level:3d} pre-trained: {m:+8.1f} [{m - half:+8.1f}, {m + half:+8.1f}]  "
              f"{n} sequences{note}")


if __name__ == "__main__":
    main(sys.argv[1:])

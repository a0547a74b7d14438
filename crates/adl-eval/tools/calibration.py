#!/usr/bin/env python3
"""The model's calibration on a figure's oracle tables: expected calibration error (10
equal-width bins, weighted by pairs) and the reliability table of the model's predictions against
the rates the oracle measured, on the pool skills' pairs and the learned skills' pairs (j < i).

Run it on the trace of a figure whose oracle measured every pair in full, for example
`cargo xtask figure --oracle-screen 0 --sequences 12 --out out/calib`:

    python3 crates/adl-eval/tools/calibration.py out/calib/trace.json

It reports the predictions a plan makes (`model_pool`, `model_transfer`: a learned skill not
known yet) and, for a skill-aware model, those once the learned skills are known
(`model_transfer_known`). With the default screen the measured rates of stopped pairs are 0 or
1, which biases them toward the ends: the script says so when the trace's config screened.

`--patch DIR/patch.json` applies the patch `train --base` wrote (`logit p' = shift + slope *
logit p`, as the patched model applies it) to every prediction first: the patched model's
calibration on the same tables, without running the figure again. Brier is the mean squared
difference between prediction and measured rate. Last, the log loss of ADL's executed acts
(each act's outcome against the prediction its plan used, patched where asked). Plain Python (json only).

`--measured OTHER/trace.json` takes the measured rates from another figure's trace of the same
sequences (the same seed, tasks, pools and scenes; checked): a figure run with another model
and without the oracle (`--policies adl`, minutes instead of the oracle's measurement) is then
measured against the oracle of the first run.

Usage: calibration.py trace.json [--patch patch.json] [--measured other/trace.json]"""

import json
import math
import sys

BINS = 10


def pairs(trace, transfer_key):
    out = []
    for seq in trace:
        mp, mt = seq.get("measured_pool"), seq.get("measured_transfer")
        if mp is None or mt is None:
            sys.exit("the trace has no measured rates (run the figure with the oracle)")
        for p, row in enumerate(seq["model_pool"]):
            out += [(row[i], mp[p][i]) for i in range(len(row))]
        table = seq.get(transfer_key)
        if table is None:
            return None
        for j, row in enumerate(table):
            for i, pred in enumerate(row):
                if j < i and pred is not None and mt[j][i] is not None:
                    out.append((pred, mt[j][i]))
    return out


def patched(ps, patch):
    """The pairs with `patch` (patch.json's `patch`) applied to each prediction."""
    def f(p):
        p = min(max(p, 1e-4), 1 - 1e-4)
        return 1 / (1 + math.exp(-(patch["shift"] + patch["slope"] * math.log(p / (1 - p)))))
    return [(f(p), r) for p, r in ps]


def reliability(ps):
    bins = [[] for _ in range(BINS)]
    for pred, rate in ps:
        bins[min(int(pred * BINS), BINS - 1)].append((pred, rate))
    rows, ece = [], 0.0
    for b, items in enumerate(bins):
        if not items:
            continue
        mp = sum(p for p, _ in items) / len(items)
        mr = sum(r for _, r in items) / len(items)
        ece += len(items) / len(ps) * abs(mp - mr)
        rows.append((b / BINS, (b + 1) / BINS, len(items), mp, mr))
    return ece, rows


def with_measured(trace, other):
    """`trace` with the measured rates of `other`, a trace of the same sequences."""
    if len(trace) != len(other):
        sys.exit(f"--measured: {len(other)} sequences, the trace has {len(trace)}")
    out = []
    for seq, o in zip(trace, other):
        if (seq["sequence"], seq["tasks"], seq["pool"]) != (o["sequence"], o["tasks"], o["pool"]):
            sys.exit(f"--measured: sequence {seq['sequence']} has other tasks or pools there")
        out.append(dict(seq, measured_pool=o.get("measured_pool"), measured_transfer=o.get("measured_transfer")))
    return out


def main():
    args = sys.argv[1:]
    patch, measured = None, None
    while len(args) >= 3 and args[-2] in ("--patch", "--measured"):
        with open(args[-1]) as f:
            if args[-2] == "--patch":
                patch = json.load(f)["patch"]
            else:
                measured = json.load(f)
        args = args[:-2]
    if len(args) != 1:
        sys.exit(__doc__)
    with open(args[0]) as f:
        doc = json.load(f)
    trace = doc["sequences"]
    screened = doc["config"].get("oracle_screen", 0) != 0
    if measured is not None:
        trace = with_measured(trace, measured["sequences"])
        screened = measured["config"].get("oracle_screen", 0) != 0
    for key, what in [
        ("model_transfer", "pool skills and learned skills not known yet"),
        ("model_transfer_known", "pool skills and learned skills once known"),
    ]:
        ps = pairs(trace, key)
        if ps is None:
            continue
        if patch is not None:
            ps = patched(ps, patch)
        ece, rows = reliability(ps)
        brier = sum((p - r) ** 2 for p, r in ps) / len(ps)
        print(f"{what}: {len(ps)} pairs, ECE {ece:.4f}, Brier {brier:.4f}")
        print("  bin          pairs  predicted  measured")
        for lo, hi, n, mp, mr in rows:
            print(f"  [{lo:.1f}, {hi:.1f})  {n:6d}  {mp:9.3f}  {mr:8.3f}")
    acts = [
        (step["predicted"], 1.0 if step["success"] else 0.0)
        for seq in trace
        for e in seq["executions"]
        if e["policy"] == "adl"
        for step in e["steps"]
        if step["action"] == "act" and step["predicted"] is not None and step["success"] is not None
    ]
    if acts:
        if patch is not None:
            acts = patched(acts, patch)
        loss = -sum(y * math.log(min(max(p, 1e-12), 1)) + (1 - y) * math.log(min(max(1 - p, 1e-12), 1)) for p, y in acts)
        print(f"ADL's acts: {len(acts)}, log loss {loss / len(acts):.4f}")
    if screened:
        print("note: the oracle screened pairs (0 or 1 after equal outcomes): run the figure with --oracle-screen 0")


if __name__ == "__main__":
    main()

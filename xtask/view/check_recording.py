"""Read a `.rrd` written by `log_rerun.py` back with rerun's own tools and check it against the
JSON recording the simulator wrote.

    python check_recording.py RECORDING.json OUT.rrd

Checks: `rerun rrd verify` accepts the file; the entity paths the JSON implies are all there;
per trial, the block's Transform3D has one row per physics step (steps 1..n, n = the rollout's
step count) and every row, the final pose included, equals the simulator's block pose (as the
32-bit floats rerun stores); the contact points add up to the JSON's; the depth plot ends at
the JSON's final depth; the outcome text names the outcome. For learn recordings: one CEM mean
path and one elite score per iteration, equal to the JSON's. For figure recordings: per
execution, one action state, one decision text and one running cost per task at steps 1..n, the
states and costs equal to the JSON's and the last running cost equal to the execution's
realised cost in the figure's own `report.json`; the transfer and pool images are the tables'
size, grey exactly where nothing was predicted or measured and coloured as the JSON's values;
one calibration point per measured pair at (predicted, measured). Prints one line per check,
exits non-zero on the first failure.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader


def fail(message: str) -> None:
    print(f"check_recording: FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def ok(message: str) -> None:
    print(f"check_recording: ok: {message}")


def column(chunks, entity: str, component: str, index: str):
    """The (index, values) rows of `component` of `entity` on timeline `index`, sorted."""
    rows = []
    for c in chunks:
        if c.entity_path != "/" + entity or c.is_static:
            continue
        rb = c.to_record_batch()
        if component not in rb.schema.names or index not in rb.schema.names:
            continue
        idx = rb.column(index).to_pylist()
        values = rb.column(component).to_pylist()
        rows.extend(zip(idx, values))
    rows.sort(key=lambda r: r[0])
    return rows


def static_value(chunks, entity: str, component: str):
    for c in chunks:
        if c.entity_path == "/" + entity and c.is_static:
            rb = c.to_record_batch()
            if component in rb.schema.names:
                return rb.column(component).to_pylist()[-1]
    return None


def check_lego(data: dict, chunks, entities) -> int:
    expected = {"lego/image"}
    for t in data["trials"]:
        expected |= {f"trial/{t['index']}/{e}" for e in ("studs", "taps", "discs", "outcome")}
    missing = sorted(expected - entities)
    if missing:
        fail(f"entity paths missing: {missing}")
    ok(f"{len(expected)} entity paths present")
    buffer = (static_value(chunks, "lego/image", "Image:buffer") or [None])[0]
    if buffer is None or len(buffer) != data["side"] ** 2:
        fail("lego/image is not the side x side image")
    fg = np.array(buffer, dtype=np.uint8) > 0
    if not np.array_equal(fg, np.array(data["image"], dtype=np.uint8) == 1):
        fail("lego/image differs from the JSON's binarised image")
    ok(f"lego/image: {data['side']} x {data['side']} pixels, {int(fg.sum())} foreground = the JSON's")
    for t in data["trials"]:
        base = f"trial/{t['index']}"
        taps = static_value(chunks, f"{base}/taps", "Points2D:positions")
        studs = static_value(chunks, f"{base}/studs", "Points2D:positions")
        discs = static_value(chunks, f"{base}/discs", "LineStrips2D:strips")
        if not np.array_equal(np.array(taps, dtype=np.float32), np.array(t["taps_px"], dtype=np.float32)):
            fail(f"{base}/taps differ from the JSON's")
        if not np.array_equal(np.array(studs, dtype=np.float32), np.array(t["studs_px"], dtype=np.float32)):
            fail(f"{base}/studs differ from the JSON's")
        if len(discs or []) != sum(t["acting"]):
            fail(f"{base}/discs: {len(discs or [])} discs, {sum(t['acting'])} acting taps")
        ok(f"{base}: {len(taps)} taps ({sum(t['acting'])} acting, one disc each), {len(studs)} studs "
           f"({sum(t['pressed'])} pressed) = the JSON's")
    return 0


def check_figure(data: dict, chunks, entities) -> int:
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from log_rerun import UNDEFINED, action_state, calibration_pairs, entity_name, heat_image, \
        transfer_defined

    with open(os.path.join(data["dir"], "report.json"), encoding="utf-8") as f:
        report = json.load(f)
    realised = {(e["sequence"], e["pretrained"], e["policy"]): e["realised_cost"]
                for e in report["executions"]}
    expected = set()
    for seq in data["sequences"]:
        base = f"sequence/{seq['sequence']}"
        expected.add(f"{base}/transfer/model")
        if seq["measured_transfer"] is not None:
            expected |= {f"{base}/transfer/measured", f"{base}/calibration"}
        if seq["pool"]:
            expected.add(f"{base}/pool/model")
            if seq["measured_pool"] is not None:
                expected.add(f"{base}/pool/measured")
        for e in seq["executions"]:
            path = f"{base}/pretrained/{e['pretrained']}/{entity_name(e['policy'])}"
            expected |= {path, f"plots/{path}"}
    missing = sorted(expected - entities)
    if missing:
        fail(f"entity paths missing: {missing}")
    ok(f"{len(expected)} entity paths present")
    n_exec = 0
    for seq in data["sequences"]:
        s = seq["sequence"]
        n = len(seq["tasks"])
        finals = []
        for e in seq["executions"]:
            path = f"sequence/{s}/pretrained/{e['pretrained']}/{entity_name(e['policy'])}"
            want_steps = list(range(1, len(e["steps"]) + 1))
            states = column(chunks, path, "StateChange:state", "step")
            texts = column(chunks, path, "TextLog:text", "step")
            costs = column(chunks, f"plots/{path}", "Scalars:scalars", "step")
            for name, rows in (("states", states), ("decisions", texts), ("running costs", costs)):
                if [i for i, _ in rows] != want_steps or len(rows) != n:
                    fail(f"{path}: {name} at steps {[i for i, _ in rows]}, the sequence has {n} tasks")
            if [v[0] for _, v in states] != [action_state(st) for st in e["steps"]]:
                fail(f"{path}: action states differ from the JSON's")
            got = [v[0] for _, v in costs]
            if got != [st["total"] for st in e["steps"]]:
                fail(f"{path}: running costs {got} differ from the JSON's")
            want = realised[(s, e["pretrained"], e["policy"])]
            if got[-1] != want:
                fail(f"{path}: the running cost ends at {got[-1]}, report.json's realised cost is {want}")
            finals.append(f"{e['policy']}@{e['pretrained']}={got[-1]:g}")
            n_exec += 1
        ok(f"sequence {s}: {len(seq['executions'])} executions, {n} steps each; final running "
           f"costs = report.json's realised costs: {', '.join(finals)}")

        def image(entity: str, table, defined) -> None:
            buffer = (static_value(chunks, entity, "Image:buffer") or [None])[0]
            rows, cols = np.asarray(defined).shape
            if buffer is None or len(buffer) != rows * cols * 3:
                fail(f"{entity} is not a {rows} x {cols} RGB image")
            got = np.array(buffer, dtype=np.uint8).reshape(rows, cols, 3)
            grey = np.all(got == np.array(UNDEFINED, dtype=np.uint8), axis=2)
            if not np.array_equal(grey, ~np.asarray(defined, dtype=bool)):
                fail(f"{entity}: grey cells are not the undefined ones")
            if not np.array_equal(got, heat_image(table, defined)):
                fail(f"{entity}: colours differ from the JSON's values")
            ok(f"{entity}: {rows} x {cols} cells, {int((~grey).sum())} with values = the JSON's")

        image(f"sequence/{s}/transfer/model", seq["model_transfer"], transfer_defined(n, False))
        if seq["measured_transfer"] is not None:
            image(f"sequence/{s}/transfer/measured", seq["measured_transfer"], transfer_defined(n, True))
        if seq["pool"]:
            full = np.ones((len(seq["pool"]), n), dtype=bool)
            image(f"sequence/{s}/pool/model", seq["model_pool"], full)
            if seq["measured_pool"] is not None:
                image(f"sequence/{s}/pool/measured", seq["measured_pool"], full)
        pairs = calibration_pairs(seq)
        if pairs:
            points = static_value(chunks, f"sequence/{s}/calibration", "Points2D:positions")
            want = np.array([(100.0 * p, 100.0 * (1.0 - m)) for p, m, _ in pairs], dtype=np.float32)
            if points is None or not np.array_equal(np.array(points, dtype=np.float32), want):
                fail(f"sequence/{s}/calibration: points differ from the measured pairs")
            pool = len(seq["pool"]) * n if seq["measured_pool"] is not None else 0
            ok(f"sequence/{s}/calibration: {len(pairs)} measured pairs ({pool} of pool skills, "
               f"{len(pairs) - pool} of transfers) at (predicted, measured)")
    if n_exec != len(report["executions"]):
        fail(f"{n_exec} executions recorded, report.json has {len(report['executions'])}")
    ok(f"{n_exec} executions = report.json's")
    return 0


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print("usage: check_recording.py RECORDING.json OUT.rrd", file=sys.stderr)
        return 2
    with open(argv[1], encoding="utf-8") as f:
        data = json.load(f)
    rrd = argv[2]
    rerun_cli = os.path.join(os.path.dirname(sys.executable), "rerun")
    verify = subprocess.run([rerun_cli, "rrd", "verify", rrd], capture_output=True, text=True)
    if verify.returncode != 0:
        fail(f"rerun rrd verify {rrd}: {verify.stderr.strip()}")
    ok(f"rerun rrd verify {rrd}")

    reader = RrdReader(rrd)
    stores = reader.recordings()
    if len(stores) != 1:
        fail(f"{rrd} holds {len(stores)} recordings, expected 1")
    chunks = list(reader.stream())
    entities = {c.entity_path.lstrip("/") for c in chunks}
    if data["kind"] == "lego":
        return check_lego(data, chunks, entities)
    if data["kind"] == "figure":
        return check_figure(data, chunks, entities)
    world = data["world"]
    expected = {"world/board", "world/floor", "world/slot"}
    if any(b["kind"] == "wall" for b in world["boxes"]):
        expected.add("world/walls")
    boxes = static_value(chunks, "world/board", "Boxes3D:half_sizes")
    board = [b for b in world["boxes"] if b["kind"] == "board"]
    if boxes is None or len(boxes) != len(board):
        fail(f"world/board has {0 if boxes is None else len(boxes)} boxes, the JSON {len(board)}")

    if data["kind"] == "rollout":
        for t in data["trials"]:
            base = f"trial/{t['index']}"
            expected |= {f"{base}/{e}" for e in (
                "block", "estimate", "nominal", "nominal/poses", "targets", "path", "target",
                "force", "contacts", "contacts/forces", "outcome")}
            expected |= {f"plots/{base}/{e}" for e in (
                "stiffness/x", "stiffness/y", "stiffness/z", "stiffness/rot", "depth_mm",
                "waypoint", "force_N")}
        missing = sorted(expected - entities)
        if missing:
            fail(f"entity paths missing: {missing}")
        ok(f"{len(expected)} entity paths present")
        for t in data["trials"]:
            base = f"trial/{t['index']}"
            frames = t["frames"]
            tr = column(chunks, f"{base}/block", "Transform3D:translation", "step")
            rot = column(chunks, f"{base}/block", "Transform3D:quaternion", "step")
            steps = [s for s, _ in tr]
            if len(frames) != t["steps"] or steps != list(range(1, t["steps"] + 1)):
                fail(f"{base}/block: {len(steps)} steps logged, the rollout ran {t['steps']}")
            want_tr = np.array([f["centre"] for f in frames], dtype=np.float32)
            want_rot = np.array([f["rotation"] for f in frames], dtype=np.float32)
            got_tr = np.array([v[0] for _, v in tr], dtype=np.float32)
            got_rot = np.array([v[0] for _, v in rot], dtype=np.float32)
            if not (np.array_equal(got_tr, want_tr) and np.array_equal(got_rot, want_rot)):
                fail(f"{base}/block: poses differ from the simulator's")
            ok(f"{base}/block: {len(steps)} frames, final centre {got_tr[-1].tolist()} "
               f"quaternion {got_rot[-1].tolist()} = the simulator's")
            contacts = column(chunks, f"{base}/contacts", "Points3D:positions", "step")
            n_logged = sum(len(v or []) for _, v in contacts)
            n_json = sum(len(f["contacts"]) for f in frames)
            if len(contacts) != len(frames) or n_logged != n_json:
                fail(f"{base}/contacts: {n_logged} points in {len(contacts)} rows, JSON {n_json}")
            ok(f"{base}/contacts: {n_logged} contact points over {len(contacts)} steps")
            depth = column(chunks, f"plots/{base}/depth_mm", "Scalars:scalars", "step")
            want_depth = -(frames[-1]["centre"][1] - world["block_half"][1]) * 1e3
            if len(depth) != len(frames) or abs(depth[-1][1][0] - want_depth) > 1e-9 \
                    or abs(want_depth - t["depth"] * 1e3) > 1e-6:
                fail(f"plots/{base}/depth_mm ends at {depth[-1][1]}, the rollout's depth is "
                     f"{t['depth'] * 1e3} mm")
            ok(f"plots/{base}/depth_mm ends at {depth[-1][1][0]:.3f} mm = the rollout's depth")
            text = column(chunks, f"{base}/outcome", "TextLog:text", "step")
            if len(text) != 1 or text[0][0] != t["steps"] or t["outcome"] not in text[0][1][0]:
                fail(f"{base}/outcome: {text}")
            ok(f"{base}/outcome at step {text[0][0]}: {text[0][1][0]}")
    else:
        expected |= {"learn/demonstration", "learn/mean", "learn/refined", "plots/learn/elite_best"}
        missing = sorted(expected - entities)
        if missing:
            fail(f"entity paths missing: {missing}")
        ok(f"{len(expected)} entity paths present")
        means = column(chunks, "learn/mean", "LineStrips3D:strips", "iteration")
        best = column(chunks, "plots/learn/elite_best", "Scalars:scalars", "iteration")
        its = data["iterations"]
        if [i for i, _ in means] != list(range(len(its))) or len(best) != len(its):
            fail(f"learn/mean: {len(means)} iterations logged, the JSON has {len(its)}")
        for (i, strip), it in zip(means, its):
            want = np.array([p["position"] for p in it["mean"]["nominal"]], dtype=np.float32)
            if not np.array_equal(np.array(strip[0], dtype=np.float32), want):
                fail(f"learn/mean at iteration {i} differs from the JSON's mean skill")
        if [b[1][0] for b in best] != [it["elite_scores"][0] for it in its]:
            fail("plots/learn/elite_best differs from the JSON's elite scores")
        ok(f"learn: {len(its)} CEM iterations, mean paths and best elite scores "
           f"{[b[1][0] for b in best]} = the JSON's")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

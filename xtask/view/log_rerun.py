"""Turn a JSON recording of `adl view rollout|learn|lego|figure` into a rerun `.rrd` file.

    python log_rerun.py RECORDING.json OUT.rrd

Run by `cargo xtask view ...` in a venv with the pinned `requirements.txt` (rerun-sdk, numpy).
Everything shown comes from the JSON the simulator wrote; this script only converts it.

Rollout recordings (world frame: metres, `y` up, board top at `y = 0`):

- `world/board`, `world/floor`, `world/walls`: the static boxes of the task's world;
  `world/slot`: the true slot (a wireframe box, the hole the board pieces leave).
- `trial/<k>/...` for each trial `k` (all trials share the world and the timelines):
  `block` (the block as a box moved by a Transform3D at *every* physics step: centre and
  orientation), `estimate` (the estimated slot, wireframe), `nominal` (the skill's waypoint poses
  from the start above the estimate, as a line strip and labelled points), `targets` (the final
  target of each executed waypoint), `path` (the end-effector's path), `target` (the impedance
  target of the step), `force` (the commanded force at the end-effector, 1 cm per N),
  `contacts` (contact points of the step) and `contacts/forces` (their normal forces, 1 cm per N),
  `outcome` (a text log at the last step: outcome, depth, offset).
- `plots/trial/<k>/...`: scalars per step: `stiffness/x|y|z` (N/m), `stiffness/rot` (N m/rad),
  `depth_mm` (block bottom below the board top), `waypoint` (index), `force_N` (norm).

Timelines: `step` (physics step, a sequence) and `time` (simulated seconds, a duration).

Learn recordings: `world/...` as above; `learn/demonstration` and `learn/refined` (waypoint
paths, static); `learn/mean` (the CEM mean's path at iteration `i` of the `iteration`
timeline); `plots/learn/elite_best`, `plots/learn/elite_mean`, `plots/learn/candidate_mean`.

Lego recordings (image pixels, `(column, row)`): `lego/image` (the task's binarised camera
image), `trial/<k>/studs` (green: pressed home, red: not), `trial/<k>/taps` (blue: the pad
touched the part and acts, grey: missed), `trial/<k>/discs` (the effect radius around each
acting tap), `trial/<k>/outcome` (on the `trial` timeline).

Figure recordings (`adl view figure`, from a figure directory's `trace.json`), per sequence `s`:

- `sequence/<s>/pretrained/<k>/<policy>` (policy names with `:` written `-`: `cba-0.5`): the
  action the policy chose at each task as a `StateChange` (`learn`, `delegate`, `act: success`,
  `act: failure`) on the `step` timeline (1 = the first task done), and a `TextLog` per task
  (task, action, skill, the success the policy counted on and the oracle's measured one, the
  outcome, its cost and the running cost);
- `plots/sequence/<s>/pretrained/<k>/<policy>`: the running cost after each step (its last
  value is the execution's realised cost in `report.json`);
- `sequence/<s>/transfer/model` and `sequence/<s>/transfer/measured`: the transfer tables as
  images, row j (the task a skill was learned on) by column i (the task it is tried on), colour
  from 0 (dark blue) to 1 (yellow), grey where nothing is predicted (the diagonal) or measured
  (j >= i); `sequence/<s>/pool/model` and `.../pool/measured`: the same for the pretraining
  pool's skills (row p), when there is a pool;
- `sequence/<s>/calibration`: each measured pair as a point, the model's predicted success
  against the measured one (x right, y up, both 0 to 100 %), with the diagonal.

The file is written to a temporary name and renamed, so `OUT.rrd` is never half written.
"""

from __future__ import annotations

import json
import os
import sys

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

BOX_COLOURS = {"board": (150, 120, 90), "floor": (90, 70, 50), "wall": (120, 120, 140)}
FORCE_SCALE = 0.01  # metres of arrow per newton


def quaternions(values):
    return [rr.Quaternion(xyzw=q) for q in values]


def log_world(rec: rr.RecordingStream, world: dict) -> None:
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Y_UP, static=True)
    for kind, entity in (("board", "world/board"), ("floor", "world/floor"), ("wall", "world/walls")):
        boxes = [b for b in world["boxes"] if b["kind"] == kind]
        if not boxes:
            continue
        rec.log(
            entity,
            rr.Boxes3D(
                centers=[b["centre"] for b in boxes],
                half_sizes=[b["half"] for b in boxes],
                colors=[BOX_COLOURS[kind]] * len(boxes),
                fill_mode="solid",
            ),
            static=True,
        )
    sx, sz = world["slot"]
    hx, depth, hz = world["slot_half"]
    rec.log(
        "world/slot",
        rr.Boxes3D(
            centers=[[sx, -depth / 2, sz]],
            half_sizes=[[hx, depth / 2, hz]],
            colors=[(0, 200, 0)],
            labels=["slot"],
            fill_mode="MajorWireframe",
        ),
        static=True,
    )


def log_rollout(rec: rr.RecordingStream, data: dict) -> None:
    world = data["world"]
    log_world(rec, world)
    hx, depth, hz = world["slot_half"]
    block_half = world["block_half"]
    for trial in data["trials"]:
        k = trial["index"]
        base = f"trial/{k}"
        frames = trial["frames"]
        steps = np.array([f["step"] for f in frames], dtype=np.int64)
        times = np.array([f["time"] for f in frames], dtype=np.float64)
        indexes = [rr.TimeColumn("step", sequence=steps), rr.TimeColumn("time", duration=times)]
        centre = np.array([f["centre"] for f in frames])
        rotation = np.array([f["rotation"] for f in frames])
        ee = np.array([f["ee"] for f in frames])
        target = np.array([f["target"] for f in frames])
        force = np.array([f["force"] for f in frames])
        stiffness = np.array([f["stiffness"] for f in frames])
        colour = (40, 110, 230) if trial["success"] else (230, 60, 40)

        rec.log(
            f"{base}/block",
            rr.Boxes3D(half_sizes=[block_half], colors=[colour], fill_mode="solid"),
            static=True,
        )
        rec.send_columns(
            f"{base}/block",
            indexes=indexes,
            columns=rr.Transform3D.columns(translation=centre, quaternion=rotation),
        )
        ex, ez = trial["estimate"]
        rec.log(
            f"{base}/estimate",
            rr.Boxes3D(
                centers=[[ex, -depth / 2, ez]],
                half_sizes=[[hx, depth / 2, hz]],
                colors=[(240, 180, 0)],
                labels=[f"estimate {k}"],
                show_labels=False,
                fill_mode="MajorWireframe",
            ),
            static=True,
        )
        nominal = [p["position"] for p in trial["nominal"]]
        rec.log(f"{base}/nominal", rr.LineStrips3D([nominal], colors=[(200, 200, 0)]), static=True)
        rec.log(
            f"{base}/nominal/poses",
            rr.Points3D(
                nominal, labels=[f"wp{i}" for i in range(len(nominal))], radii=0.0008, show_labels=False
            ),
            static=True,
        )
        rec.log(
            f"{base}/targets",
            rr.Points3D(
                trial["targets"],
                labels=[f"target {i}" for i in range(len(trial["targets"]))],
                colors=[(255, 0, 255)],
                radii=0.0008,
                show_labels=False,
            ),
            static=True,
        )
        rec.log(f"{base}/path", rr.LineStrips3D([ee], colors=[colour]), static=True)
        rec.send_columns(
            f"{base}/target",
            indexes=indexes,
            columns=rr.Points3D.columns(positions=target, radii=np.full(len(frames), 0.0006)),
        )
        rec.send_columns(
            f"{base}/force",
            indexes=indexes,
            columns=rr.Arrows3D.columns(origins=ee, vectors=force * FORCE_SCALE),
        )
        lengths = np.array([len(f["contacts"]) for f in frames], dtype=np.int64)
        points = np.array(
            [c["point"] for f in frames for c in f["contacts"]], dtype=np.float64
        ).reshape(-1, 3)
        forces = np.array(
            [c["force"] for f in frames for c in f["contacts"]], dtype=np.float64
        ).reshape(-1, 3)
        rec.send_columns(
            f"{base}/contacts",
            indexes=indexes,
            columns=rr.Points3D.columns(positions=points).partition(lengths),
        )
        rec.send_columns(
            f"{base}/contacts/forces",
            indexes=indexes,
            columns=rr.Arrows3D.columns(origins=points, vectors=forces * FORCE_SCALE).partition(
                lengths
            ),
        )
        plots = f"plots/trial/{k}"
        for axis, name in enumerate("xyz"):
            rec.send_columns(
                f"{plots}/stiffness/{name}",
                indexes=indexes,
                columns=rr.Scalars.columns(scalars=stiffness[:, axis]),
            )
        rec.send_columns(
            f"{plots}/stiffness/rot",
            indexes=indexes,
            columns=rr.Scalars.columns(scalars=np.array([f["rot_stiffness"] for f in frames])),
        )
        bottom_depth = -(centre[:, 1] - block_half[1])
        rec.send_columns(
            f"{plots}/depth_mm", indexes=indexes, columns=rr.Scalars.columns(scalars=bottom_depth * 1e3)
        )
        rec.send_columns(
            f"{plots}/waypoint",
            indexes=indexes,
            columns=rr.Scalars.columns(scalars=np.array([f["waypoint"] for f in frames], dtype=np.float64)),
        )
        rec.send_columns(
            f"{plots}/force_N",
            indexes=indexes,
            columns=rr.Scalars.columns(scalars=np.linalg.norm(force, axis=1)),
        )
        last = frames[-1]
        rec.set_time("step", sequence=last["step"])
        rec.set_time("time", duration=last["time"])
        rec.log(
            f"{base}/outcome",
            rr.TextLog(
                f"trial {k}: {trial['outcome']}, depth {trial['depth'] * 1e3:.1f} mm, "
                f"offset {trial['final_offset'] * 1e3:.1f} mm, {trial['steps']} steps, "
                f"skill {data['skill']['id']} ({data['skill_source']})",
                level="INFO" if trial["success"] else "WARN",
            ),
        )
        rec.reset_time()


def log_learn(rec: rr.RecordingStream, data: dict) -> None:
    log_world(rec, data["world"])

    def path(entity: str, skill_path: dict, colour) -> None:
        nominal = [p["position"] for p in skill_path["nominal"]]
        rec.log(
            entity,
            rr.LineStrips3D(
                [nominal], colors=[colour], labels=[skill_path["skill"]["id"]], show_labels=False
            ),
        )
        rec.log(
            f"{entity}/poses",
            rr.Points3D(
                nominal, labels=[f"wp{i}" for i in range(len(nominal))], radii=0.0008, show_labels=False
            ),
        )

    rec.reset_time()
    path("learn/demonstration", data["demonstration"], (200, 200, 0))
    for i, it in enumerate(data["iterations"]):
        rec.set_time("iteration", sequence=i)
        path("learn/mean", it["mean"], (0, 160, 255))
        rec.log("plots/learn/elite_best", rr.Scalars(it["elite_scores"][0]))
        rec.log("plots/learn/elite_mean", rr.Scalars(float(np.mean(it["elite_scores"]))))
        rec.log("plots/learn/candidate_mean", rr.Scalars(float(np.mean(it["scores"]))))
    rec.set_time("iteration", sequence=len(data["iterations"]))
    path("learn/refined", data["refined"], (0, 200, 0))
    rec.log("learn/kept", rr.TextLog(f"learn keeps the {data['kept']} skill; final comparison "
                                    f"(score, success) demonstration vs refined: {data['final_comparison']}"))


def log_lego(rec: rr.RecordingStream, data: dict) -> None:
    side = data["side"]
    image = np.array(data["image"], dtype=np.uint8).reshape(side, side)
    component = np.array(data["component"], dtype=np.uint8).reshape(side, side)
    # Background black, the part's component white, other foreground (noise) grey.
    pixels = np.where(component == 1, 255, np.where(image == 1, 110, 0)).astype(np.uint8)
    rec.log("lego/image", rr.Image(pixels, color_model="L"), static=True)
    radius = data["effect_radius_m"] * data["px_per_m"]
    angles = np.linspace(0.0, 2.0 * np.pi, 49)
    for t in data["trials"]:
        base = f"trial/{t['index']}"
        rec.log(
            f"{base}/studs",
            rr.Points2D(
                t["studs_px"],
                colors=[(0, 200, 0) if p else (230, 40, 40) for p in t["pressed"]],
                radii=1.5,
            ),
            static=True,
        )
        rec.log(
            f"{base}/taps",
            rr.Points2D(
                t["taps_px"],
                colors=[(40, 110, 230) if a else (150, 150, 150) for a in t["acting"]],
                radii=2.5,
                labels=[f"tap {i}" for i in range(len(t["taps_px"]))],
                show_labels=False,
            ),
            static=True,
        )
        circles = [
            np.stack([c[0] + radius * np.cos(angles), c[1] + radius * np.sin(angles)], axis=1)
            for c, a in zip(t["taps_px"], t["acting"])
            if a
        ]
        rec.log(f"{base}/discs", rr.LineStrips2D(circles, colors=[(40, 110, 230)]), static=True)
        pressed = sum(t["pressed"])
        rec.set_time("trial", sequence=t["index"])
        rec.log(
            f"{base}/outcome",
            rr.TextLog(
                f"trial {t['index']}: {'success' if t['success'] else 'failure'}, {pressed} of "
                f"{len(t['pressed'])} studs pressed, {sum(t['acting'])} of {len(t['acting'])} taps "
                f"acting; skill {data['skill_source']} on {data['task']}",
                level="INFO" if t["success"] else "WARN",
            ),
        )
    rec.reset_time()


ACTION_STATES = {
    "learn": (40, 110, 230),
    "delegate": (150, 150, 150),
    "act: success": (40, 180, 70),
    "act: failure": (230, 60, 40),
}
# Viridis at 0, 0.25, 0.5, 0.75 and 1.
HEAT = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], dtype=np.float64)
UNDEFINED = (90, 90, 90)


def entity_name(policy: str) -> str:
    """A policy name as one entity-path part (`cba:0.5` -> `cba-0.5`)."""
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in policy)


def heat_image(table, defined) -> np.ndarray:
    """An RGB image of `table` (rows x columns in [0, 1]; `null` cells, never measured, read as
    NaN), grey where `defined` is false."""
    values = np.clip(np.nan_to_num(np.array(table, dtype=np.float64), nan=0.0), 0.0, 1.0)
    x = values * (len(HEAT) - 1)
    lo = np.minimum(np.floor(x).astype(int), len(HEAT) - 2)
    frac = (x - lo)[..., None]
    rgb = HEAT[lo] * (1.0 - frac) + HEAT[lo + 1] * frac
    rgb = np.round(rgb).astype(np.uint8)
    rgb[~np.asarray(defined, dtype=bool)] = UNDEFINED
    return rgb


def transfer_defined(n: int, measured: bool) -> np.ndarray:
    """Which cells of an n x n transfer table hold a value: j != i predicted, j < i measured."""
    j, i = np.indices((n, n))
    return j < i if measured else j != i


def action_state(step: dict) -> str:
    if step["action"] == "act":
        return "act: success" if step["success"] else "act: failure"
    return step["action"]


def calibration_pairs(seq: dict):
    """(predicted, measured, label) of every pair the oracle measured: pool skill p on task i,
    and the skill learned on task j on task i > j."""
    pairs = []
    n = len(seq["tasks"])
    if seq["measured_pool"] is not None:
        for p, row in enumerate(seq["measured_pool"]):
            for i, m in enumerate(row):
                pairs.append((seq["model_pool"][p][i], m, f"pool {p} on task {i + 1}"))
    if seq["measured_transfer"] is not None:
        for j in range(n):
            for i in range(j + 1, n):
                pairs.append((seq["model_transfer"][j][i], seq["measured_transfer"][j][i],
                              f"task {j + 1}'s skill on task {i + 1}"))
    return pairs


def log_figure(rec: rr.RecordingStream, data: dict) -> None:
    names = dict((p, d) for p, d in data["policies"])
    for seq in data["sequences"]:
        s = seq["sequence"]
        base = f"sequence/{s}"
        n = len(seq["tasks"])
        for e in seq["executions"]:
            k, policy = e["pretrained"], e["policy"]
            path = f"{base}/pretrained/{k}/{entity_name(policy)}"
            plot = f"plots/{path}"
            rec.log(path, rr.StateConfiguration(values=list(ACTION_STATES),
                                                colors=list(ACTION_STATES.values())), static=True)
            rec.log(plot, rr.SeriesLines(names=f"{names.get(policy, policy)}, {k} pre-trained"),
                    static=True)
            steps = e["steps"]
            order = np.arange(1, len(steps) + 1, dtype=np.int64)
            rec.send_columns(
                plot,
                indexes=[rr.TimeColumn("step", sequence=order)],
                columns=rr.Scalars.columns(scalars=np.array([st["total"] for st in steps])),
            )
            texts = []
            for st in steps:
                i = st["index"]
                what = st["action"]
                if st["action"] == "act":
                    counted = "-" if st["predicted"] is None else f"{st['predicted']:.2f}"
                    measured = "-" if st["measured"] is None else f"{st['measured']:.2f}"
                    what = (f"act with {st['skill'] or 'no skill'} (counted on {counted}, "
                            f"measured {measured}): {'success' if st['success'] else 'failure'}")
                texts.append(f"{names.get(policy, policy)}, {k} pre-trained: task {i + 1} "
                             f"{seq['tasks'][i]}: {what}; cost {st['cost']:g}, "
                             f"running {st['total']:g}")
            rec.send_columns(
                path,
                indexes=[rr.TimeColumn("step", sequence=order)],
                columns=[
                    *rr.StateChange.columns(state=[action_state(st) for st in steps]),
                    *rr.TextLog.columns(text=texts),
                ],
            )
        rec.log(f"{base}/transfer/model",
                rr.Image(heat_image(seq["model_transfer"], transfer_defined(n, False)),
                         color_model="RGB", magnification_filter="Nearest"), static=True)
        if seq["measured_transfer"] is not None:
            rec.log(f"{base}/transfer/measured",
                    rr.Image(heat_image(seq["measured_transfer"], transfer_defined(n, True)),
                             color_model="RGB", magnification_filter="Nearest"), static=True)
        if seq["pool"]:
            rec.log(f"{base}/pool/model",
                    rr.Image(heat_image(seq["model_pool"], np.ones((len(seq["pool"]), n), bool)),
                             color_model="RGB", magnification_filter="Nearest"), static=True)
            if seq["measured_pool"] is not None:
                rec.log(f"{base}/pool/measured",
                        rr.Image(heat_image(seq["measured_pool"], np.ones((len(seq["pool"]), n), bool)),
                                 color_model="RGB", magnification_filter="Nearest"), static=True)
        pairs = calibration_pairs(seq)
        if pairs:
            rec.log(
                f"{base}/calibration",
                rr.Points2D(
                    [(100.0 * p, 100.0 * (1.0 - m)) for p, m, _ in pairs],
                    labels=[f"{label}: predicted {p:.2f}, measured {m:.2f}" for p, m, label in pairs],
                    show_labels=False,
                    colors=[(230, 140, 30) if label.startswith("pool") else (40, 110, 230)
                            for _, _, label in pairs],
                    radii=2.0,
                ),
                static=True,
            )
            rec.log(
                f"{base}/calibration/axes",
                rr.LineStrips2D(
                    [[(0, 100), (100, 0)], [(0, 0), (0, 100), (100, 100)]],
                    colors=[(200, 200, 200), (120, 120, 120)],
                    radii=0.4,
                ),
                static=True,
            )


def figure_blueprint(data: dict) -> rrb.Blueprint:
    tabs = []
    for seq in data["sequences"]:
        s = seq["sequence"]
        images = [rrb.Spatial2DView(name=f"model: T[j][i]", origin=f"/sequence/{s}/transfer/model")]
        if seq["measured_transfer"] is not None:
            images.append(rrb.Spatial2DView(name="measured: T[j][i]",
                                            origin=f"/sequence/{s}/transfer/measured"))
        if seq["pool"]:
            images.append(rrb.Spatial2DView(name="model: pool skill on task",
                                            origin=f"/sequence/{s}/pool/model"))
            if seq["measured_pool"] is not None:
                images.append(rrb.Spatial2DView(name="measured: pool skill on task",
                                                origin=f"/sequence/{s}/pool/measured"))
        if seq["measured_transfer"] is not None or seq["measured_pool"] is not None:
            images.append(rrb.Spatial2DView(name="predicted (x) vs measured (y)",
                                            origin=f"/sequence/{s}/calibration"))
        tabs.append(rrb.Vertical(
            rrb.Horizontal(
                rrb.StateTimelineView(name="action per task", origin=f"/sequence/{s}/pretrained"),
                rrb.TimeSeriesView(name="running cost", origin=f"/plots/sequence/{s}"),
                column_shares=[3, 2],
            ),
            rrb.Horizontal(*images),
            rrb.TextLogView(name="decisions", origin=f"/sequence/{s}/pretrained"),
            row_shares=[3, 2, 2],
            name=f"sequence {s}",
        ))
    return rrb.Blueprint(rrb.Tabs(*tabs), rrb.SelectionPanel(state="collapsed"))


def eye(world: dict) -> rrb.EyeControls3D:
    """A camera above the slot and off to the diagonal side with the most room (the one whose
    nearest wall is farthest), so that no wall hides the slot, looking at it."""
    sx, sz = world["slot"]
    walls = [b["centre"] for b in world["boxes"] if b["kind"] == "wall"]

    def room(dx: float, dz: float) -> float:
        ahead = [np.hypot(w[0] - sx, w[2] - sz) for w in walls
                 if dx * (w[0] - sx) + dz * (w[2] - sz) > 0]
        return min(ahead, default=np.inf)

    dx, dz = max([(1, 1), (1, -1), (-1, 1), (-1, -1)], key=lambda d: room(*d))
    return rrb.EyeControls3D(
        position=[sx + 0.08 * dx, 0.14, sz + 0.08 * dz], look_target=[sx, 0.0, sz], eye_up=[0.0, 1.0, 0.0]
    )


def blueprint(data: dict) -> rrb.Blueprint:
    """The default layout: the 3-D world large on the left, the plots and the outcome on the right."""
    if data["kind"] == "figure":
        return figure_blueprint(data)
    if data["kind"] == "lego":
        views = [
            rrb.Spatial2DView(
                name=f"trial {t['index']}",
                origin="/",
                contents=["+ /lego/**", f"+ /trial/{t['index']}/**"],
            )
            for t in data["trials"]
        ]
        return rrb.Blueprint(
            rrb.Vertical(
                rrb.Grid(*views),
                rrb.TextLogView(name="outcome", contents=["+ /trial/**"]),
                row_shares=[4, 1],
            ),
            rrb.SelectionPanel(state="collapsed"),
        )
    world = data["world"]
    if data["kind"] == "rollout":
        trials = [t["index"] for t in data["trials"]]
        plots = [
            rrb.TimeSeriesView(
                name="block depth below the board top (mm)",
                contents=[f"+ /plots/trial/{k}/depth_mm" for k in trials],
            ),
            rrb.TimeSeriesView(
                name="stiffness (N/m)",
                contents=[f"+ /plots/trial/{k}/stiffness/{a}" for k in trials for a in "xyz"],
            ),
            rrb.TimeSeriesView(
                name="commanded force (N)", contents=[f"+ /plots/trial/{k}/force_N" for k in trials]
            ),
            rrb.TextLogView(name="outcome", contents=[f"+ /trial/{k}/outcome" for k in trials]),
        ]
        contents = ["+ /world/**", "+ /trial/**"]
    else:
        plots = [
            rrb.TimeSeriesView(name="CEM scores", contents=["+ /plots/learn/**"]),
            rrb.TextLogView(name="kept", contents=["+ /learn/kept"]),
        ]
        contents = ["+ /world/**", "+ /learn/**"]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="world", origin="/", contents=contents, eye_controls=eye(world)),
            rrb.Vertical(*plots),
            column_shares=[3, 2],
        ),
        rrb.SelectionPanel(state="collapsed"),
    )


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print("usage: log_rerun.py RECORDING.json OUT.rrd", file=sys.stderr)
        return 2
    source, out = argv[1], argv[2]
    try:
        with open(source, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        print(f"error: cannot read {source}: {e}", file=sys.stderr)
        return 1
    kind = data.get("kind")
    if kind not in ("rollout", "learn", "lego", "figure"):
        print(f"error: {source} is not an adl view recording", file=sys.stderr)
        return 1
    if kind == "figure":
        c = data["config"]
        task = f"{c['sequences']}x{c['n_tasks']}"
        seed = c["seed"]
    else:
        task = data["task"] if kind == "lego" else data["world"]["task"]
        seed = data["seed"]
    recording_id = f"adl-{kind}-{task}-seed{seed}"
    rr.set_strict_mode(True)
    rec = rr.RecordingStream(f"adl_{kind}", recording_id=recording_id)
    rec.set_log_time_enabled(False)
    directory = os.path.dirname(os.path.abspath(out))
    os.makedirs(directory, exist_ok=True)
    tmp = os.path.join(directory, f".{os.path.basename(out)}.{os.getpid()}.tmp")
    rec.save(tmp, default_blueprint=blueprint(data))
    rec.send_recording_name(f"{kind} {task} seed {seed}")
    if kind == "figure":
        log_figure(rec, data)
    elif kind == "rollout":
        log_rollout(rec, data)
    elif kind == "lego":
        log_lego(rec, data)
    else:
        log_learn(rec, data)
    rec.flush()
    rec.disconnect()
    os.chmod(tmp, 0o666 & ~current_umask())
    os.replace(tmp, out)
    return 0


def current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


if __name__ == "__main__":
    sys.exit(main(sys.argv))

"""The MuJoCo peer of `adl bench-sim`: the same rollouts in MuJoCo, timed the same way.

`cargo xtask bench sim --mujoco` runs this script with the `adl` binary: in each round it runs
`adl bench-sim --workload W.json --json` (ours), then the same rollouts here, and prints both
rates (medians over the rounds) and their ratio. W.json (written by adl-sim's
`report::bench`) holds the settings, the block, each task's static boxes (four board pieces
around the hole, the floor at the slot bottom, the walls), the skills and, per timed rollout,
the task, the skill and the slot-estimate error.

Each rollout here builds the same world in MJCF and drives the block as `crates/adl-sim/src/
rollout.rs` does: the same 500 Hz Cartesian impedance law (`control.rs`, ported below), the same
waypoint composition, ramp, settle phase and the same stops (inserted, left the board, jammed,
time limit). What is the same and what differs:

- Same: geometry (box sizes and positions, metres, `y` up), timestep (one physics step per
  control step), the body's mass and principal inertia (block + hand), no gravity on it (ours
  has gravity scale 0 and no other dynamic body), friction coefficient (0.3 on every geom;
  rapier averages the pair's coefficients, MuJoCo takes the larger: both 0.3).
- Differs: the contact model. MuJoCo's soft contacts (default solref/solimp, margin 0, the
  default Newton solver and pyramidal friction cone, `condim` 3) against rapier's PGS with 2
  iterations, 0.2 mm speculative margin and twist friction. So the same skill does not end
  the same way in both; the rollouts run the same control loop and stop by the same rules, and
  the script prints MuJoCo's success count and steps next to ours.
- Timing: ours is wall time per rollout, world construction and controller included. MuJoCo's
  `steps_per_second` counts only the time inside `mj_step` (the Python controller would
  otherwise dominate); its model is compiled once per task, outside the timing, and reset per
  rollout. Both favour MuJoCo. `loop_steps_per_second` is the whole Python loop, for reference.

Run: `python mujoco_peer.py --workload W.json [--adl BIN] [--repeat N] [--json] [-- bench-sim
flags]`; with `--adl` each round runs `BIN bench-sim --json --workload W.json` first (which
writes W.json), then MuJoCo on it. Python >= 3.11, the pinned
packages of `xtask/peer/requirements.txt`.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time

import mujoco

FORMAT = "adl-bench-sim-workload/1"


# --- control.rs, ported (quaternions [x, y, z, w] as there) ---------------------------------


def cross(a, b):
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def rotate(q, v):
    x, y, z, w = q
    t = cross((x, y, z), v)
    t = (2.0 * t[0], 2.0 * t[1], 2.0 * t[2])
    c = cross((x, y, z), t)
    return (v[0] + w * t[0] + c[0], v[1] + w * t[1] + c[1], v[2] + w * t[2] + c[2])


def conj(q):
    return (-q[0], -q[1], -q[2], q[3])


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def norm(v):
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def from_rotvec(r):
    a = norm(r)
    if a < 1e-12:
        return (r[0] / 2.0, r[1] / 2.0, r[2] / 2.0, 1.0)
    s = math.sin(a / 2.0) / a
    return (r[0] * s, r[1] * s, r[2] * s, math.cos(a / 2.0))


def to_rotvec(q):
    if q[3] < 0.0:
        q = (-q[0], -q[1], -q[2], -q[3])
    s = norm(q[:3])
    if s < 1e-12:
        return (2.0 * q[0], 2.0 * q[1], 2.0 * q[2])
    angle = 2.0 * math.atan2(s, q[3])
    return (q[0] / s * angle, q[1] / s * angle, q[2] / s * angle)


def clamp_norm(v, limit):
    n = norm(v)
    if n > limit and n > 0.0:
        return (v[0] * limit / n, v[1] * limit / n, v[2] * limit / n)
    return v


def diag_in_frame(q, g, v):
    loc = rotate(conj(q), v)
    return rotate(q, (g[0] * loc[0], g[1] * loc[1], g[2] * loc[2]))


def gains(k, k_rot, mass, inertia, zeta, force_limit, torque_limit):
    def crit(kk, m):
        return 2.0 * zeta * math.sqrt(max(kk, 0.0) * m)

    return {
        "k": k,
        "d": tuple(crit(kk, mass) for kk in k),
        "k_rot": k_rot,
        "d_rot": tuple(crit(k_rot[i], inertia[i]) for i in range(3)),
        "force_limit": force_limit,
        "torque_limit": torque_limit,
    }


def impedance_wrench(g, x, q, v, w, x_t, q_t):
    e = (x_t[0] - x[0], x_t[1] - x[1], x_t[2] - x[2])
    kp = diag_in_frame(q, g["k"], e)
    dv = diag_in_frame(q, g["d"], v)
    f = (kp[0] - dv[0], kp[1] - dv[1], kp[2] - dv[2])
    e_r = to_rotvec(qmul(q_t, conj(q)))
    kr = diag_in_frame(q, g["k_rot"], e_r)
    dw = diag_in_frame(q, g["d_rot"], w)
    tau = (kr[0] - dw[0], kr[1] - dw[1], kr[2] - dw[2])
    return clamp_norm(f, g["force_limit"]), clamp_norm(tau, g["torque_limit"])


# --- the world -------------------------------------------------------------------------------


def mjcf(work, task):
    """The MJCF of one task's world; the block body starts at the origin (set per rollout)."""
    sim = work["sim"]
    f = sim["friction"]
    geoms = []
    for k, b in enumerate(task["boxes"]):
        c, h = b["centre"], b["half"]
        geoms.append(
            f'<geom name="{b["kind"]}{k}" type="box" pos="{c[0]!r} {c[1]!r} {c[2]!r}" '
            f'size="{h[0]!r} {h[1]!r} {h[2]!r}"/>'
        )
    bh, inertia = work["block_half"], work["block_inertia"]
    geoms = "\n    ".join(geoms)
    return f"""<mujoco model="adl-block-insertion">
  <option timestep="{sim["dt"]!r}" gravity="0 0 0"/>
  <default><geom friction="{f!r} 0.005 0.0001"/></default>
  <worldbody>
    {geoms}
    <body name="block" pos="0 0 0">
      <freejoint/>
      <inertial pos="0 0 0" mass="{sim["mass"]!r}"
                diaginertia="{inertia[0]!r} {inertia[1]!r} {inertia[2]!r}"/>
      <geom name="block" type="box" size="{bh[0]!r} {bh[1]!r} {bh[2]!r}"/>
    </body>
  </worldbody>
</mujoco>
"""


def rollout(model, data, body, work, task, skill, estimate_error):
    """One rollout (rollout.rs's loop); returns (steps, outcome, seconds inside mj_step)."""
    sim = work["sim"]
    dt = sim["dt"]
    half_len = work["block_half"][1]
    inertia = work["block_inertia"]
    sx, sz = task["slot"]
    est = (sx + estimate_error[0], sz + estimate_error[1])
    mujoco.mj_resetData(model, data)
    data.qpos[0:3] = (est[0], sim["start_height"] + half_len, est[1])
    data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    mujoco.mj_forward(model, data)
    ee_local = (0.0, half_len, 0.0)

    def ee_state():
        qw, qx, qy, qz = data.qpos[3:7]
        q = (float(qx), float(qy), float(qz), float(qw))
        c = (float(data.qpos[0]), float(data.qpos[1]), float(data.qpos[2]))
        off = rotate(q, ee_local)
        # A free joint's angular velocity is in the body frame; the linear one in the world's.
        w = rotate(q, (float(data.qvel[3]), float(data.qvel[4]), float(data.qvel[5])))
        v = (float(data.qvel[0]), float(data.qvel[1]), float(data.qvel[2]))
        wxr = cross(w, off)
        x = (c[0] + off[0], c[1] + off[1], c[2] + off[2])
        return x, q, (v[0] + wxr[0], v[1] + wxr[1], v[2] + wxr[2]), w, off, c

    board_half = task["board_half"]
    wps = skill["waypoints"]
    n_wp = len(wps)
    total = sum(min(max(w["duration"], 0.05), 2.0) for w in wps) + sim["settle_time"]
    max_steps = round(min(total, sim["time_limit"]) / dt)
    jam_steps = max(round(sim["jam_time"] / dt), 1)
    slow_steps = 0
    steps = 0
    outcome = "timeout"
    targets = []
    stepping = 0.0
    xfrc = data.xfrc_applied
    for k in range(n_wp + 1):
        x0, q0, *_ = ee_state()
        if k < n_wp:
            wp = wps[k]
            dx = rotate(q0, wp["translation"])
            tx = (x0[0] + dx[0], x0[1] + dx[1], x0[2] + dx[2])
            tq = qmul(q0, from_rotvec(wp["rotation"]))
            k_rot = max(wp["rot_stiffness"], 0.0)
            g = gains(
                tuple(min(max(s, 0.0), 5000.0) for s in wp["stiffness"]),
                (k_rot,) * 3,
                sim["mass"],
                inertia,
                sim["damping_ratio"],
                sim["force_limit"],
                sim["torque_limit"],
            )
            targets.append(tx)
            dur = min(max(wp["duration"], 0.05), 2.0)
            ramp = dur * sim["ramp_fraction"]
        else:
            if n_wp == 0:
                break
            wp = wps[n_wp - 1]
            g = gains(
                tuple(wp["stiffness"]),
                (wp["rot_stiffness"],) * 3,
                sim["mass"],
                inertia,
                sim["damping_ratio"],
                sim["force_limit"],
                sim["torque_limit"],
            )
            tx, tq, dur, ramp = targets[n_wp - 1], q0, sim["settle_time"], 0.0
        wp_steps = max(round(dur / dt), 1)
        ramp_steps = round(ramp / dt)
        for s in range(wp_steps):
            if steps >= max_steps:
                return steps, outcome, stepping
            x, q, v, w, off, _ = ee_state()
            a = 1.0 if ramp_steps == 0 else min((s + 1) / ramp_steps, 1.0)
            xt = tuple(x0[i] + a * (tx[i] - x0[i]) for i in range(3))
            f, tau = impedance_wrench(g, x, q, v, w, xt, tq)
            rxf = cross(off, f)
            xfrc[body, 0:3] = f
            xfrc[body, 3:6] = (tau[0] + rxf[0], tau[1] + rxf[1], tau[2] + rxf[2])
            t0 = time.perf_counter()
            mujoco.mj_step(model, data)
            stepping += time.perf_counter() - t0
            steps += 1
            c = (float(data.qpos[0]), float(data.qpos[1]), float(data.qpos[2]))
            bottom = c[1] - half_len
            if (
                not all(math.isfinite(u) for u in c)
                or abs(c[0]) > board_half
                or abs(c[2]) > board_half
                or c[1] > 0.3
            ):
                return steps, "left_board", stepping
            if (
                -bottom >= sim["success_depth"]
                and abs(c[0] - sx) <= work["slot_half"]
                and abs(c[2] - sz) <= work["slot_half"]
            ):
                return steps, "inserted", stepping
            if k + 1 >= n_wp and (k == n_wp or s >= ramp_steps):
                if norm((float(data.qvel[0]), float(data.qvel[1]), float(data.qvel[2]))) < sim["jam_speed"]:
                    slow_steps += 1
                    if slow_steps >= jam_steps:
                        return steps, "jammed", stepping
                else:
                    slow_steps = 0
    return steps, outcome, stepping


def run(work):
    if work.get("format") != FORMAT:
        raise ValueError(f"not a bench-sim workload (format {work.get('format')!r}, expected {FORMAT})")
    if work["sim"]["lock_rotations"]:
        raise ValueError("the peer runs the free (6-D) body only: lock_rotations must be false")
    models = []
    for task in work["tasks"]:
        m = mujoco.MjModel.from_xml_string(mjcf(work, task))
        models.append((m, mujoco.MjData(m), mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "block")))
    steps = successes = 0
    stepping = 0.0
    outcomes = {}
    t_all = time.perf_counter()
    for r in work["rollouts"]:
        m, d, body = models[r["task"]]
        n, outcome, t = rollout(m, d, body, work, work["tasks"][r["task"]], work["skills"][r["skill"]], r["estimate_error"])
        steps += n
        stepping += t
        successes += outcome == "inserted"
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
    loop = time.perf_counter() - t_all
    return {
        "simulator": f"MuJoCo {mujoco.__version__}",
        "rollouts": len(work["rollouts"]),
        "successes": successes,
        "steps": steps,
        "outcomes": outcomes,
        "steps_per_second": steps / stepping if stepping > 0 else 0.0,
        "loop_steps_per_second": steps / loop if loop > 0 else 0.0,
    }


def median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else (xs[n // 2 - 1] + xs[n // 2]) / 2.0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--adl", help="the adl binary: run `adl bench-sim` (ours) before each MuJoCo run")
    p.add_argument("--workload", required=True, help="the workload file (written by adl bench-sim --workload when --adl is given)")
    p.add_argument("--repeat", type=int, default=3, help="rounds of ours then MuJoCo (default 3); medians are reported")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("bench_args", nargs="*", help="flags for adl bench-sim (after --)")
    a = p.parse_args(argv)
    if a.repeat < 1:
        print("mujoco_peer: --repeat must be at least 1", file=sys.stderr)
        return 2
    rounds = []
    try:
        for _ in range(a.repeat):
            ours = None
            if a.adl:
                out = subprocess.run(
                    [a.adl, "bench-sim", "--json", "--workload", a.workload, *a.bench_args],
                    check=True,
                    stdout=subprocess.PIPE,
                    text=True,
                ).stdout
                ours = json.loads(out)
            with open(a.workload, encoding="utf-8") as fh:
                work = json.load(fh)
            rounds.append((ours, run(work)))
    except subprocess.CalledProcessError as e:
        print(f"mujoco_peer: adl bench-sim failed ({e.returncode})", file=sys.stderr)
        return 1
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"mujoco_peer: {e}", file=sys.stderr)
        return 1
    mj = [r for _, r in rounds]
    ours = [o for o, _ in rounds if o is not None]
    summary = {
        "mujoco": mj[-1] | {"steps_per_second": median([r["steps_per_second"] for r in mj]),
                            "loop_steps_per_second": median([r["loop_steps_per_second"] for r in mj]),
                            "steps_per_second_rounds": [r["steps_per_second"] for r in mj]},
        "ours": None,
        "ratio": None,
    }
    if ours:
        rate = median([o["steps_per_second"] for o in ours])
        summary["ours"] = ours[-1] | {"steps_per_second": rate, "steps_per_second_rounds": [o["steps_per_second"] for o in ours]}
        summary["ratio"] = rate / summary["mujoco"]["steps_per_second"]
    if a.json:
        print(json.dumps(summary))
        return 0
    m, o = summary["mujoco"], summary["ours"]
    print(f"medians of {a.repeat} rounds (ours then MuJoCo in each), one thread each")
    print(f"{'':24}{'adl (rapier)':>16}{m['simulator']:>16}")
    if o:
        for key in ("rollouts", "successes", "steps"):
            print(f"{key:24}{o[key]:>16}{m[key]:>16}")
        print(f"{'steps_per_second':24}{o['steps_per_second']:>16.0f}{m['steps_per_second']:>16.0f}")
        print(f"{'ratio adl / MuJoCo':24}{summary['ratio']:>16.2f}")
        print(f"rounds, adl:    {' '.join(f'{x:.0f}' for x in o['steps_per_second_rounds'])}")
        print(f"rounds, MuJoCo: {' '.join(f'{x:.0f}' for x in m['steps_per_second_rounds'])}")
    else:
        for key in ("rollouts", "successes", "steps"):
            print(f"{key:24}{'':>16}{m[key]:>16}")
        print(f"{'steps_per_second':24}{'':>16}{m['steps_per_second']:>16.0f}")
    print(f"{'MuJoCo with its loop':24}{'':>16}{m['loop_steps_per_second']:>16.0f}  (Python controller included)")
    print(f"{'MuJoCo outcomes':24}{'':>16}  {m['outcomes']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

//! One execution of a skill on a task: a fresh rapier world, the impedance controller, the
//! success test.
//!
//! World (SI units, `y` up, board top at `y = 0`): the board is four static cuboids around the
//! 1.2 cm x 1.2 cm hole plus a floor at the slot bottom (`y = -0.02`); walls are static cuboids;
//! the end-effector holding the block is one dynamic 1 x 6 x 1 cm cuboid with gravity scale 0
//! (gravity compensated), free to translate and rotate (6-D), whose rotational inertia includes
//! the hand's ([`SimConfig::hand_inertia`]). `length_unit = 0.01` scales rapier's
//! tolerances to the centimetre: allowed penetration 0.05 mm, prediction distance 0.2 mm
//! (at the default `length_unit = 1` they would be 5 mm and 2 cm, larger than the 1 mm clearance).

use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::control::{Gains, from_rotvec, impedance_wrench, qmul, rotate};
use crate::scene::{BLOCK_HALF, BLOCK_LENGTH, SLOT_DEPTH, SLOT_HALF, Scene};
use crate::skill::Skill;

/// Simulation and controller settings. Defaults in parentheses.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Control and physics step, seconds (default 0.002: 500 Hz, one physics step per control step).
    pub dt: f64,
    /// Mass of the end-effector + block body, kg (default 0.1).
    pub mass: f64,
    /// Damping ratio of the impedance law, 1 = critical (default 1.0).
    pub damping_ratio: f64,
    /// Maximum controller force norm, N (default 8).
    pub force_limit: f64,
    /// Maximum controller torque norm, N m (default 0.5).
    pub torque_limit: f64,
    /// Fraction of each waypoint's duration over which the target is interpolated linearly from
    /// the start pose (default 0.5); the rest of the duration tracks the final target.
    pub ramp_fraction: f64,
    /// Time the last target is held after the last waypoint, seconds (default 0.2).
    pub settle_time: f64,
    /// Hard time limit of a rollout, seconds (default 3.0): the sum of waypoint durations plus the settle
    /// time, capped at this value. Not inserted by then = failure (timeout).
    pub time_limit: f64,
    /// Friction coefficient of every contact (default 0.3).
    pub friction: f64,
    /// Height of the block bottom above the board at the start, metres (default 0.005).
    pub start_height: f64,
    /// Insertion depth (block bottom below the board top) that counts as success, metres (default 0.015).
    pub success_depth: f64,
    /// Lock the body's rotations, turning the 6-D skill into a 3-D one (default false: the
    /// block rotates under the rotational impedance and can tilt against a wall and jam).
    /// Locked, the demonstrations' tilted insertion cannot tilt and mostly fails.
    pub lock_rotations: bool,
    /// Rotational inertia of the hand holding the block, added to the block's own about each
    /// axis through the body centre, kg m^2 (default 1e-3, the order of a parallel gripper of
    /// 0.7 kg with its fingers). It keeps the rotational impedance loop well damped at the 2 ms
    /// step: the 1 x 6 x 1 cm block alone has 3e-5 kg m^2.
    pub hand_inertia: f64,
    /// rapier `length_unit` (default 0.01).
    pub length_unit: f64,
    /// rapier solver iterations per step (default 2; rapier's own default is 4). Two are within
    /// the noise of four on every `sim-report` statistic and about 30 % faster (adl-sim README,
    /// "Solver settings").
    pub solver_iterations: usize,
    /// rapier internal stabilization (position-correction) iterations per solver iteration
    /// (default 0; rapier's own default is 1). Checked together with `solver_iterations`.
    pub stabilization_iterations: usize,
    /// Record the trajectory every this many steps when recording (default 5).
    pub record_every: u32,
    /// Jam detection: speed threshold, m/s (default 0.002).
    pub jam_speed: f64,
    /// Jam detection: time below `jam_speed` (after the last waypoint's ramp), seconds (default 0.06).
    pub jam_time: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            dt: 0.002,
            mass: 0.1,
            damping_ratio: 1.0,
            force_limit: 8.0,
            torque_limit: 0.5,
            ramp_fraction: 0.5,
            settle_time: 0.2,
            time_limit: 3.0,
            friction: 0.3,
            start_height: 0.005,
            success_depth: 0.015,
            lock_rotations: false,
            hand_inertia: 1e-3,
            length_unit: 0.01,
            solver_iterations: 2,
            stabilization_iterations: 0,
            record_every: 5,
            jam_speed: 0.002,
            jam_time: 0.06,
        }
    }
}

/// How a rollout ended.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The block reached the success depth inside the slot.
    Inserted,
    /// The time limit passed without insertion.
    Timeout,
    /// The block left the board area (or the simulation became non-finite).
    LeftBoard,
    /// The block came to rest outside the slot during the last waypoint or the settle phase
    /// (speed below `jam_speed` for `jam_time`): it can no longer succeed, stop early.
    Jammed,
}

/// The result of one rollout. Positions are end-effector positions `[x, y, z]`, metres; the
/// end-effector is at the top of the block, 6 cm above its bottom.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Rollout {
    /// `outcome == Inserted`.
    pub success: bool,
    /// How it ended.
    pub outcome: Outcome,
    /// Physics (= control) steps run.
    pub steps: u32,
    /// True slot centre `(x, z)`, metres.
    pub slot: [f64; 2],
    /// Estimated slot centre `(x, z)` (true + noise), where the skill starts.
    pub estimate: [f64; 2],
    /// Block-bottom depth below the board top at the end, metres (negative: above).
    pub depth: f64,
    /// Horizontal distance of the block centre from the slot centre at the end, metres.
    pub final_offset: f64,
    /// End-effector position at the end of each executed waypoint.
    pub waypoint_ends: Vec<[f64; 3]>,
    /// Final target of each executed waypoint.
    pub targets: Vec<[f64; 3]>,
    /// End-effector positions every `record_every` steps, when recording.
    pub trajectory: Option<Vec<[f64; 3]>>,
}

fn v3(v: Vector) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}
fn vr(a: [f64; 3]) -> Vector {
    Vector::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

/// One static cuboid of a rollout's world: what it is (`board`, `floor` or `wall`), its centre
/// and its half extents, metres (world frame, `y` up).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StaticBox {
    /// `board` (the four pieces around the hole), `floor` (at the slot bottom) or `wall`.
    pub kind: &'static str,
    /// Centre, metres.
    pub centre: [f64; 3],
    /// Half extents along `x, y, z`, metres.
    pub half: [f64; 3],
}

/// The static cuboids of the world for a slot centred at `(sx, sz)` of `scene`: four board
/// pieces around the hole, the floor at the slot bottom, then the walls (the colliders every
/// rollout builds, in that order; empty pieces are left out).
pub fn static_boxes(scene: &Scene, slot: [f64; 2]) -> Vec<StaticBox> {
    let [sx, sz] = slot;
    let h = scene.spec.board_size / 2.0;
    let s = SLOT_HALF;
    let d = SLOT_DEPTH;
    let mut out = Vec::new();
    let mut add = |kind: &'static str, x0: f64, x1: f64, y0: f64, y1: f64, z0: f64, z1: f64| {
        if x1 - x0 > 1e-6 && z1 - z0 > 1e-6 {
            out.push(StaticBox {
                kind,
                centre: [(x0 + x1) / 2.0, (y0 + y1) / 2.0, (z0 + z1) / 2.0],
                half: [(x1 - x0) / 2.0, (y1 - y0) / 2.0, (z1 - z0) / 2.0],
            });
        }
    };
    add("board", -h, sx - s, -d, 0.0, -h, h);
    add("board", sx + s, h, -d, 0.0, -h, h);
    add("board", sx - s, sx + s, -d, 0.0, -h, sz - s);
    add("board", sx - s, sx + s, -d, 0.0, sz + s, h);
    add("floor", -h, h, -d - 0.01, -d, -h, h);
    for w in &scene.spec.walls {
        let (cx, cz) = (w.center[0], w.center[1]);
        let (hx, hz) = (w.size[0] / 2.0, w.size[1] / 2.0);
        add("wall", cx - hx, cx + hx, 0.0, w.height, cz - hz, cz + hz);
    }
    out
}

/// Build the static world for a slot centred at `(sx, sz)` of `scene` (board, floor, walls).
fn build_static(world: &mut PhysicsWorld, scene: &Scene, sx: f64, sz: f64, friction: f32) {
    for b in static_boxes(scene, [sx, sz]) {
        let c = ColliderBuilder::cuboid(b.half[0] as f32, b.half[1] as f32, b.half[2] as f32)
            .translation(vr(b.centre))
            .friction(friction);
        world.colliders.insert(c);
    }
}

/// Principal rotational inertia of the end-effector body about its centre, kg m^2, along
/// `x, y, z` (the block is long along `y`): the block's own plus the hand's
/// ([`SimConfig::hand_inertia`]).
pub fn block_inertia(cfg: &SimConfig) -> [f64; 3] {
    let hand = cfg.hand_inertia.max(0.0);
    let i_side =
        cfg.mass * (4.0 * BLOCK_HALF * BLOCK_HALF + BLOCK_LENGTH * BLOCK_LENGTH) / 12.0 + hand;
    let i_axis = cfg.mass * (8.0 * BLOCK_HALF * BLOCK_HALF) / 12.0 + hand;
    [i_side, i_axis, i_side]
}

/// Execute `skill` on the slot centred at `slot` (metres, `(x, z)`) of `scene`, starting above
/// the estimated slot position `slot + estimate_error`. Pure and deterministic: the same inputs
/// give a bit-identical result. Records the trajectory when `record`.
pub fn rollout(
    scene: &Scene,
    slot: [f64; 2],
    skill: &Skill,
    estimate_error: [f64; 2],
    cfg: &SimConfig,
    record: bool,
) -> Rollout {
    rollout_recorded(scene, slot, skill, estimate_error, cfg, record, &mut ())
}

/// The state after one physics step of a rollout, as a [`Recorder`] sees it (SI units, world
/// frame: `y` up, board top at `y = 0`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Frame {
    /// Physics steps run so far (1 for the state after the first step).
    pub step: u32,
    /// Simulated time, `step * dt`, seconds.
    pub time: f64,
    /// Waypoint being tracked, `0..n`; `n` (the number of waypoints) during the settle phase.
    pub waypoint: usize,
    /// Centre of the block (the body's centre of mass), metres.
    pub centre: [f64; 3],
    /// Orientation of the block, unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
    /// End-effector position (top of the block), metres.
    pub ee: [f64; 3],
    /// Impedance target position the controller pulled towards in this step, metres.
    pub target: [f64; 3],
    /// Impedance target orientation, unit quaternion `[x, y, z, w]`.
    pub target_rotation: [f64; 4],
    /// Translational stiffness in use, N/m per end-effector axis (after clamping).
    pub stiffness: [f64; 3],
    /// Rotational stiffness in use, N m/rad.
    pub rot_stiffness: f64,
    /// Commanded force at the end-effector, N (after the force limit).
    pub force: [f64; 3],
    /// Commanded torque, N m (after the torque limit).
    pub torque: [f64; 3],
    /// The block's contact points with the board, the floor and the walls in this step.
    pub contacts: Vec<Contact>,
}

/// One contact point of the block, from rapier's solver contacts.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Contact {
    /// Contact point on the block's surface, metres, world frame.
    pub point: [f64; 3],
    /// Contact force on the block, N, world frame: the normal impulse of the step divided by
    /// `dt` along the contact normal (friction is not included; zero for a speculative contact
    /// that exerted nothing).
    pub force: [f64; 3],
    /// Signed distance between the surfaces, metres (negative: penetrating).
    pub distance: f64,
}

/// Sees every physics step of a rollout ([`rollout_recorded`]); it only reads, so a recorded
/// rollout is bit-identical to an unrecorded one.
pub trait Recorder {
    /// Whether the rollout builds [`Frame`]s for this recorder at all; `false` compiles the
    /// recording away (the unit recorder `()`).
    const ENABLED: bool = true;
    /// The state after one step.
    fn step(&mut self, frame: Frame);
}

/// No recording: [`rollout`] runs with it and builds no frames.
impl Recorder for () {
    const ENABLED: bool = false;
    fn step(&mut self, _frame: Frame) {}
}

/// Every frame, in order.
impl Recorder for Vec<Frame> {
    fn step(&mut self, frame: Frame) {
        self.push(frame);
    }
}

/// The block's contact points of the last step (see [`Contact`]).
fn block_contacts(world: &PhysicsWorld, block: ColliderHandle, dt: f64) -> Vec<Contact> {
    let mut out = Vec::new();
    for pair in world.contact_pairs_with(block) {
        // The normal points from collider 1 to collider 2: it pushes collider 2 away.
        let (sign, own_first) = if pair.collider1 == block {
            (-1.0, true)
        } else {
            (1.0, false)
        };
        let Some(own) = world.colliders.get(block) else {
            continue;
        };
        for m in pair.solver_manifolds() {
            let n = v3(m.data.normal);
            for p in &m.points {
                let local = if own_first { p.local_p1 } else { p.local_p2 };
                let f = f64::from(p.data.impulse) / dt * sign;
                out.push(Contact {
                    point: v3(own.position().transform_point(local)),
                    force: n.map(|c| c * f),
                    distance: f64::from(p.dist),
                });
            }
        }
    }
    out
}

/// [`rollout`] with a [`Recorder`] that sees the state after every physics step (every 2 ms
/// at the default `dt`); `&mut ()` records nothing and costs nothing.
pub fn rollout_recorded<R: Recorder>(
    scene: &Scene,
    slot: [f64; 2],
    skill: &Skill,
    estimate_error: [f64; 2],
    cfg: &SimConfig,
    record: bool,
    recorder: &mut R,
) -> Rollout {
    let [sx, sz] = slot;
    let est = [sx + estimate_error[0], sz + estimate_error[1]];
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, -9.81, 0.0);
    world.integration_parameters.dt = cfg.dt as f32;
    world.integration_parameters.length_unit = cfg.length_unit as f32;
    world.integration_parameters.num_solver_iterations = cfg.solver_iterations.max(1);
    world
        .integration_parameters
        .num_internal_stabilization_iterations = cfg.stabilization_iterations;
    build_static(&mut world, scene, sx, sz, cfg.friction as f32);

    let half_len = BLOCK_LENGTH / 2.0;
    let start_centre = [est[0], cfg.start_height + half_len, est[1]];
    let mut rb = RigidBodyBuilder::dynamic()
        .translation(vr(start_centre))
        .gravity_scale(0.0)
        .can_sleep(false);
    if cfg.lock_rotations {
        rb = rb.lock_rotations();
    }
    let inertia = block_inertia(cfg);
    let block = ColliderBuilder::cuboid(BLOCK_HALF as f32, half_len as f32, BLOCK_HALF as f32)
        .mass_properties(MassProperties::new(
            Vector::ZERO,
            cfg.mass as f32,
            vr(inertia),
        ))
        .friction(cfg.friction as f32);
    let (body, block_collider) = world.insert(rb, block);

    // End-effector offset from the body centre, body frame: the top of the block.
    let ee_local = [0.0, half_len, 0.0];
    let ee_state = |world: &PhysicsWorld| {
        let b = &world.bodies[body];
        let r = b.rotation();
        let q = [
            f64::from(r.x),
            f64::from(r.y),
            f64::from(r.z),
            f64::from(r.w),
        ];
        let c = v3(b.translation());
        let off = rotate(q, ee_local);
        let w = v3(b.angvel());
        let v = v3(b.linvel());
        let wxr = [
            w[1] * off[2] - w[2] * off[1],
            w[2] * off[0] - w[0] * off[2],
            w[0] * off[1] - w[1] * off[0],
        ];
        let x = [c[0] + off[0], c[1] + off[1], c[2] + off[2]];
        (x, q, [v[0] + wxr[0], v[1] + wxr[1], v[2] + wxr[2]], w, off)
    };

    let board_half = scene.spec.board_size / 2.0;
    let mut steps = 0u32;
    let mut traj = record.then(Vec::new);
    let mut ends = Vec::new();
    let mut targets = Vec::new();
    let total: f64 = skill
        .waypoints
        .iter()
        .map(|w| w.duration.clamp(0.05, 2.0))
        .sum::<f64>()
        + cfg.settle_time;
    let max_steps = (total.min(cfg.time_limit) / cfg.dt).round() as u32;
    let mut outcome = Outcome::Timeout;
    let n_wp = skill.waypoints.len();
    let jam_steps = (cfg.jam_time / cfg.dt).round().max(1.0) as u32;
    let mut slow_steps = 0u32;

    'outer: for k in 0..=n_wp {
        let (x0, q0, _, _, _) = ee_state(&world);
        if k > 0 {
            ends.push(x0);
        }
        // Waypoint k (or the settle phase after the last one, holding the last target).
        let (target_x, target_q, gains, dur, ramp) = if k < n_wp {
            let wp = &skill.waypoints[k];
            let dx = rotate(q0, wp.translation);
            let tx = [x0[0] + dx[0], x0[1] + dx[1], x0[2] + dx[2]];
            let tq = qmul(q0, from_rotvec(wp.rotation));
            let k_rot = wp.rot_stiffness.max(0.0);
            let g = Gains::with_damping(
                wp.stiffness.map(|s| s.clamp(0.0, 5000.0)),
                [k_rot; 3],
                cfg.mass,
                inertia,
                cfg.damping_ratio,
                cfg.force_limit,
                cfg.torque_limit,
            );
            targets.push(tx);
            let dur = wp.duration.clamp(0.05, 2.0);
            (tx, tq, g, dur, dur * cfg.ramp_fraction)
        } else {
            if n_wp == 0 {
                break;
            }
            let wp = &skill.waypoints[n_wp - 1];
            let g = Gains::with_damping(
                wp.stiffness,
                [wp.rot_stiffness; 3],
                cfg.mass,
                inertia,
                cfg.damping_ratio,
                cfg.force_limit,
                cfg.torque_limit,
            );
            (targets[n_wp - 1], q0, g, cfg.settle_time, 0.0)
        };
        let wp_steps = (dur / cfg.dt).round().max(1.0) as u32;
        let ramp_steps = (ramp / cfg.dt).round() as u32;
        for s in 0..wp_steps {
            if steps >= max_steps {
                break 'outer;
            }
            let (x, q, v, w, off) = ee_state(&world);
            let a = if ramp_steps == 0 {
                1.0
            } else {
                (f64::from(s + 1) / f64::from(ramp_steps)).min(1.0)
            };
            let xt = [
                x0[0] + a * (target_x[0] - x0[0]),
                x0[1] + a * (target_x[1] - x0[1]),
                x0[2] + a * (target_x[2] - x0[2]),
            ];
            let (f, tau) = impedance_wrench(&gains, x, q, v, w, xt, target_q);
            // Move the wrench from the end-effector to the centre of mass: tau_c = tau + r x F.
            let rxf = [
                off[1] * f[2] - off[2] * f[1],
                off[2] * f[0] - off[0] * f[2],
                off[0] * f[1] - off[1] * f[0],
            ];
            {
                let b = &mut world.bodies[body];
                b.reset_forces(false);
                b.reset_torques(false);
                b.add_force(vr(f), true);
                b.add_torque(
                    vr([tau[0] + rxf[0], tau[1] + rxf[1], tau[2] + rxf[2]]),
                    true,
                );
            }
            world.step();
            steps += 1;
            if R::ENABLED {
                let b = &world.bodies[body];
                let (ee, rotation, ..) = ee_state(&world);
                recorder.step(Frame {
                    step: steps,
                    time: f64::from(steps) * cfg.dt,
                    waypoint: k,
                    centre: v3(b.translation()),
                    rotation,
                    ee,
                    target: xt,
                    target_rotation: target_q,
                    stiffness: gains.k,
                    rot_stiffness: gains.k_rot[0],
                    force: f,
                    torque: tau,
                    contacts: block_contacts(&world, block_collider, cfg.dt),
                });
            }
            let c = v3(world.bodies[body].translation());
            if let Some(t) = traj.as_mut()
                && steps.is_multiple_of(cfg.record_every.max(1))
            {
                let (x, ..) = ee_state(&world);
                t.push(x);
            }
            let bottom = c[1] - half_len;
            if !c.iter().all(|v| v.is_finite())
                || c[0].abs() > board_half
                || c[2].abs() > board_half
                || c[1] > 0.3
            {
                outcome = Outcome::LeftBoard;
                break 'outer;
            }
            if -bottom >= cfg.success_depth
                && (c[0] - sx).abs() <= SLOT_HALF
                && (c[2] - sz).abs() <= SLOT_HALF
            {
                outcome = Outcome::Inserted;
                break 'outer;
            }
            if k + 1 >= n_wp && (k == n_wp || s >= ramp_steps) {
                let v = v3(world.bodies[body].linvel());
                if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() < cfg.jam_speed {
                    slow_steps += 1;
                    if slow_steps >= jam_steps {
                        outcome = Outcome::Jammed;
                        break 'outer;
                    }
                } else {
                    slow_steps = 0;
                }
            }
        }
    }
    let c = v3(world.bodies[body].translation());
    if let Some(t) = traj.as_mut() {
        t.push(ee_state(&world).0);
    }
    Rollout {
        success: outcome == Outcome::Inserted,
        outcome,
        steps,
        slot: [sx, sz],
        estimate: est,
        depth: -(c[1] - half_len),
        final_offset: ((c[0] - sx).powi(2) + (c[2] - sz).powi(2)).sqrt(),
        waypoint_ends: ends,
        targets,
        trajectory: traj,
    }
}

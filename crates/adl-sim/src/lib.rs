//! adl-sim: the block-insertion simulator (rapier), Cartesian impedance control, waypoint skills,
//! skill learning from a scripted demonstration refined by the cross-entropy method, and the
//! [`adl_domain::Domain`] implementation [`BlockInsertion`].
//!
//! # Model (SI units: metres, seconds, newtons)
//! * Block 1 x 1 x 6 cm held at its top by the end-effector; slot 1.2 x 1.2 cm, 2 cm deep,
//!   anywhere on a 20 x 20 cm board where it fits; walls are boxes standing on the board
//!   ([`scene`], files in `scenes/`).
//! * A task ([`Task`], id `env2@0.0734,-0.0412`) is a scene plus a slot centre `(x, z)` in
//!   metres, a multiple of 0.1 mm. D picks a scene uniformly, then the slot centre uniformly
//!   among the positions where the opening keeps 2 mm from every wall footprint and the centre
//!   2 cm from the board edge ([`TaskConfig::wall_margin`], [`TaskConfig::edge_margin`]).
//!   Features: distances from the slot centre to the nearest wall face along `+x, -x, +z, -z`
//!   by parry ray casts, capped at 0.1 m ([`TaskConfig::feature_cap`]); continuous, from 8 mm
//!   up to the cap.
//! * Each execution draws a slot-estimate error `N(0, (3 mm)^2)` per horizontal axis; the skill
//!   starts with the block 5 mm above the *estimated* slot.
//! * Controller ([`control`]): at 500 Hz (dt = 2 ms, one physics step per control step) the
//!   end-effector body is given `F = K (x_t - x) - D v`, `tau = K_r e_R - D_r w` with
//!   `D = 2 sqrt(K m)` and `D_r = 2 sqrt(K_r I)` (critical; mass 0.1 kg, inertia of the block plus
//!   the hand's 1e-3 kg m^2), |F| <= 8 N, |tau| <= 0.5 N m. Stiffness comes from the waypoint
//!   (typ. 600 N/m stiff, 40-60 N/m compliant; rotational 10 N m/rad stiff, 3 N m/rad while
//!   inserting: [`skill::WRIST_STIFF`] cites the source). The body is free in all 6 degrees of
//!   freedom, so the block tilts under contact and can jam; [`SimConfig::lock_rotations`]
//!   locks its rotations (off by default).
//! * A skill ([`Skill`]) is 4 waypoints, each a relative 6-D pose target in the end-effector frame
//!   (translation and rotation vector, relative to where the previous waypoint actually ended),
//!   a translational and a rotational stiffness and a duration (default 0.35 s; the translation
//!   target is ramped over the first half).
//! * Success: block bottom >= 1.5 cm below the board top inside the slot footprint, within the
//!   time limit = sum of waypoint durations + 0.2 s settle, capped at 3 s. Failures: timeout,
//!   jam (at rest outside the slot during the last waypoint), leaving the board.
//! * rapier: `length_unit = 0.01`, so allowed penetration is 0.05 mm and the prediction distance
//!   0.2 mm (at `length_unit = 1` they would be 5 mm and 2 cm, more than the 1 mm clearance).
//!
//! # Entry points
//! [`Scene::from_toml_str`], [`rollout()`] (pure; optional trajectory), [`naive_skill`],
//! [`demonstration`], [`learn()`], [`BlockInsertion`] (`Domain`), [`report`] (the simulator
//! report and the rollout benchmark; progress through a callback).

pub mod control;
pub mod rollout;
pub mod scene;
pub mod skill;

pub use rollout::{
    Contact, Frame, Outcome, Recorder, Rollout, SimConfig, StaticBox, block_inertia, rollout,
    rollout_recorded, static_boxes,
};
pub use scene::{Scene, SceneError, SceneFile, WallSpec};
pub use skill::{Pose, Skill, Waypoint, naive_skill, nominal_poses};
pub mod domain;
pub mod learn;
pub mod report;

pub use domain::{BlockInsertion, DomainError, Task, TaskConfig};
pub use learn::{
    CemIteration, LearnConfig, LearnTrace, demonstration, execution_noise, learn, learn_traced,
};

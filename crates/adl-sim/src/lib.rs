//! adl-sim: the block-insertion simulator (rapier), Cartesian impedance control, waypoint skills,
//! skill learning from a scripted demonstration refined by the cross-entropy method, and the
//! [`adl_domain::Domain`] implementation [`BlockInsertion`].
//!
//! # Model (SI units: metres, seconds, newtons)
//! * Block 1 x 1 x 6 cm held at its top by the end-effector; slot 1.2 x 1.2 cm, 2 cm deep, at a
//!   grid-cell centre of a 20 x 20 cm board (4 x 4 cells of 5 cm); walls are boxes on cell edges
//!   ([`scene`], files in `scenes/`).
//! * A task ([`Task`], id `env2-c3-1`) is a scene plus a cell. D picks a scene uniformly, then a
//!   slot cell uniformly. Features: distances from the slot centre to the nearest wall face along
//!   `+x, -x, +z, -z` by parry ray casts, capped at 0.1 m ([`TaskConfig`]).
//! * Each execution draws a slot-estimate error `N(0, (3 mm)^2)` per horizontal axis; the skill
//!   starts with the block 5 mm above the *estimated* slot.
//! * Controller ([`control`]): at 500 Hz (dt = 2 ms, one physics step per control step) the
//!   end-effector body is given `F = K (x_t - x) - D v`, `tau = K_r e_R - D_r w` with
//!   `D = 2 sqrt(K m)` (critical, mass 0.1 kg), |F| <= 8 N, |tau| <= 0.5 N m. Stiffness comes
//!   from the waypoint (typ. 600 N/m stiff, 40-60 N/m compliant, K_r = 2 N m/rad). Rotations are
//!   locked by default ([`SimConfig::lock_rotations`]); the torque is still computed and applied.
//! * A skill ([`Skill`]) is 4 waypoints, each a relative 6-D pose target in the end-effector frame
//!   (relative to where the previous waypoint actually ended), a stiffness and a duration
//!   (default 0.35 s; the target is ramped over the first half).
//! * Success: block bottom >= 1.5 cm below the board top inside the slot footprint, within the
//!   time limit = sum of waypoint durations + 0.2 s settle, capped at 3 s. Failures: timeout,
//!   jam (at rest outside the slot during the last waypoint), leaving the board.
//! * rapier: `length_unit = 0.01`, so allowed penetration is 0.05 mm and the prediction distance
//!   0.2 mm (at `length_unit = 1` they would be 5 mm and 2 cm, more than the 1 mm clearance).
//!
//! # Entry points
//! [`Scene::from_toml_str`], [`rollout()`] (pure; optional trajectory), [`naive_skill`],
//! [`demonstration`], [`learn()`], [`BlockInsertion`] (`Domain`).

pub mod control;
pub mod rollout;
pub mod scene;
pub mod skill;

pub use rollout::{Outcome, Rollout, SimConfig, rollout};
pub use scene::{Scene, SceneError, SceneFile, WallSpec};
pub use skill::{Skill, Waypoint, naive_skill};
pub mod domain;
pub mod learn;

pub use domain::{BlockInsertion, DomainError, Task, TaskConfig};
pub use learn::{LearnConfig, demonstration, execution_noise, learn};

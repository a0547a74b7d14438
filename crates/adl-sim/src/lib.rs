//! adl-sim: the block-insertion simulator (rapier), Cartesian impedance control, waypoint skills,
//! skill learning from a scripted demonstration refined by the cross-entropy method, and the
//! [`adl_domain::Domain`] implementation [`BlockInsertion`].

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

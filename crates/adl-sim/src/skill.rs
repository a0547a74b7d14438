//! Waypoint skills: four relative pose targets, each with the stiffness used to track it.

use serde::{Deserialize, Serialize};

/// One waypoint of a skill.
///
/// The target is relative to the end-effector pose reached at the end of the previous waypoint
/// (the actual pose, not the previous target), expressed in that end-effector frame; the
/// rotation target likewise composes with the actual orientation. With the block upright the
/// end-effector frame is the world frame: `x` and `z` horizontal, `y` up.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Translation `[dx, dy, dz]` of the target, metres, end-effector frame.
    pub translation: [f64; 3],
    /// Rotation of the target as a rotation vector (axis times angle), radians.
    #[serde(default)]
    pub rotation: [f64; 3],
    /// Translational stiffness per end-effector axis while tracking this waypoint, N/m.
    pub stiffness: [f64; 3],
    /// Rotational stiffness (all axes), N m/rad (default 10, [`WRIST_STIFF`]).
    #[serde(default = "default_rot_stiffness")]
    pub rot_stiffness: f64,
    /// Time spent tracking this waypoint, seconds (default 0.35; clamped to `[0.05, 2]`).
    #[serde(default = "default_duration")]
    pub duration: f64,
}

fn default_rot_stiffness() -> f64 {
    WRIST_STIFF
}
fn default_duration() -> f64 {
    0.35
}

/// A skill: a sequence of (normally 4) waypoints executed open-loop.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Skill {
    /// Stable id, e.g. `skill-env2-c3-1` for the skill learned on task `env2-c3-1`, or `naive`.
    pub id: String,
    /// The waypoints, executed in order.
    pub waypoints: Vec<Waypoint>,
}

/// Number of waypoints of every skill.
pub const NUM_WAYPOINTS: usize = 4;

/// Stiffness used for stiff (position-like) tracking, N/m.
pub const STIFF: f64 = 600.0;
/// Stiffness used for compliant motion (pushing into walls, descending), N/m.
pub const SOFT: f64 = 60.0;
/// Rotational stiffness of a stiff wrist, N m/rad: the default of the Cartesian impedance
/// example controller of `franka_ros` for the Franka Emika Panda (10 N m/rad; its
/// reconfigurable range is 0 to 30). The FZI `cartesian_controllers` examples use 50 to 100.
pub const WRIST_STIFF: f64 = 10.0;
/// Rotational stiffness of a compliant wrist while inserting, N m/rad (0.3 x [`WRIST_STIFF`]).
pub const WRIST_SOFT: f64 = 3.0;

impl Waypoint {
    /// A waypoint with no rotation and the default rotational stiffness and duration.
    pub fn new(translation: [f64; 3], stiffness: [f64; 3]) -> Waypoint {
        Waypoint {
            translation,
            rotation: [0.0; 3],
            stiffness,
            rot_stiffness: default_rot_stiffness(),
            duration: default_duration(),
        }
    }

    /// The same waypoint with rotational stiffness `k_rot` (N m/rad).
    pub fn wrist(mut self, k_rot: f64) -> Waypoint {
        self.rot_stiffness = k_rot;
        self
    }
}

/// The naive skill: straight down at the estimated slot position (stiff horizontally, compliant
/// vertically), pressing 3.5 cm below the start.
pub fn naive_skill() -> Skill {
    Skill {
        id: "naive".to_string(),
        waypoints: vec![
            Waypoint::new([0.0, -0.02, 0.0], [STIFF, SOFT, STIFF]),
            Waypoint::new([0.0, -0.015, 0.0], [STIFF, SOFT, STIFF]),
            Waypoint::new([0.0, -0.01, 0.0], [STIFF, SOFT, STIFF]),
            Waypoint::new([0.0, -0.01, 0.0], [STIFF, SOFT, STIFF]),
        ],
    }
}

/// An end-effector pose: position, metres, and orientation, a unit quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Pose {
    /// Position, metres.
    pub position: [f64; 3],
    /// Orientation, unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

/// The end-effector poses a skill aims at when every waypoint is reached exactly: `start` (an
/// end-effector position, metres, upright block), then each waypoint's target composed onto
/// the previous one (translation in the previous end-effector frame, rotation vector composed
/// on the right), as the controller composes them onto the poses actually reached;
/// `skill.waypoints.len() + 1` poses, the start first.
pub fn nominal_poses(skill: &Skill, start: [f64; 3]) -> Vec<Pose> {
    use crate::control::{from_rotvec, qmul, rotate};
    let mut pose = Pose {
        position: start,
        rotation: [0.0, 0.0, 0.0, 1.0],
    };
    let mut out = vec![pose];
    for wp in &skill.waypoints {
        let d = rotate(pose.rotation, wp.translation);
        let p = pose.position;
        pose = Pose {
            position: [p[0] + d[0], p[1] + d[1], p[2] + d[2]],
            rotation: qmul(pose.rotation, from_rotvec(wp.rotation)),
        };
        out.push(pose);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_poses_add_up_the_naive_skills_descent() {
        let poses = nominal_poses(&naive_skill(), [0.01, 0.065, -0.02]);
        assert_eq!(poses.len(), 5);
        let end = poses[4].position;
        // 2 + 1.5 + 1 + 1 cm straight down, no rotation.
        assert!((end[1] - (0.065 - 0.055)).abs() < 1e-12, "{end:?}");
        assert_eq!([end[0], end[2]], [0.01, -0.02]);
        assert_eq!(poses[4].rotation, [0.0, 0.0, 0.0, 1.0]);
    }
}

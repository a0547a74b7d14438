//! [`BlockInsertion`]: the block-insertion task domain (task distribution D, features, learning,
//! execution) implementing [`adl_domain::Domain`].

use adl_domain::{Domain, derive_seed};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::learn::{LearnConfig, execution_noise, learn};
use crate::rollout::{Rollout, SimConfig, rollout};
use crate::scene::Scene;
use crate::skill::Skill;

/// A task: an environment (scene) and the true slot centre on its board.
///
/// Slot coordinates are multiples of 0.1 mm, so the id `<scene>@<x>,<z>` (metres, four
/// decimals, e.g. `env2@0.0734,-0.0412`) names the position exactly; [`Task::new`] rounds and
/// [`Task::from_id`] parses. Serialized as its three fields; deserializing checks that the id
/// matches the scene and slot.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, try_from = "TaskFields")]
pub struct Task {
    /// Stable id `<scene>@<x>,<z>`, e.g. `env2@0.0734,-0.0412`.
    pub id: String,
    /// Scene name, e.g. `env2`.
    pub scene: String,
    /// True slot centre `[x, z]`, metres, board frame (multiples of 0.1 mm).
    pub slot: [f64; 2],
}

/// The serialized form of a [`Task`], checked on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFields {
    id: String,
    scene: String,
    slot: [f64; 2],
}

impl TryFrom<TaskFields> for Task {
    type Error = String;
    fn try_from(f: TaskFields) -> Result<Task, String> {
        let t = Task::new(&f.scene, f.slot[0], f.slot[1]);
        if t.id != f.id {
            return Err(format!(
                "task id {} does not match scene {} and slot {:?} (expected {})",
                f.id, f.scene, f.slot, t.id
            ));
        }
        Ok(t)
    }
}

impl Task {
    /// The task with its slot at `(x, z)` (metres, rounded to 0.1 mm) on scene `scene`.
    pub fn new(scene: &str, x: f64, z: f64) -> Task {
        // Round to 0.1 mm through the printed form, so that id and slot agree bit for bit.
        let fmt = |v: f64| format!("{:.4}", (v * 1e4).round() / 1e4 + 0.0);
        let (sx, sz) = (fmt(x), fmt(z));
        let parse = |s: &str| s.parse::<f64>().unwrap_or(0.0) + 0.0;
        Task {
            id: format!("{scene}@{sx},{sz}"),
            scene: scene.to_string(),
            slot: [parse(&sx), parse(&sz)],
        }
    }

    /// Parse an id `<scene>@<x>,<z>` (metres) into a task; `None` when malformed.
    pub fn from_id(id: &str) -> Option<Task> {
        let (scene, pos) = id.split_once('@')?;
        let (x, z) = pos.split_once(',')?;
        let (x, z) = (x.parse::<f64>().ok()?, z.parse::<f64>().ok()?);
        if scene.is_empty() || !x.is_finite() || !z.is_finite() {
            return None;
        }
        let t = Task::new(scene, x, z);
        (t.id == id).then_some(t)
    }
}

/// Settings of the task distribution and the features. Defaults in parentheses.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// Standard deviation of the slot-estimate error per horizontal axis, metres (default 0.003).
    pub noise_sigma: f64,
    /// Ray-cast distances are capped at this value, metres (default 0.1); features lie in `[0, cap]`.
    pub feature_cap: f64,
    /// Walls within this distance of the slot count for the task family, metres (default 0.05,
    /// the demonstrator's reach [`LearnConfig::reach`]).
    pub family_reach: f64,
    /// Smallest gap between the slot opening and any wall footprint, metres (default 0.002): the
    /// slot centre stays at least 8 mm (6 mm half opening + 2 mm) from a wall face.
    pub wall_margin: f64,
    /// Smallest distance from the slot centre to the board edge, metres (default 0.02), so that
    /// the sliding strategies stay on the board.
    pub edge_margin: f64,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            noise_sigma: 0.003,
            feature_cap: 0.1,
            family_reach: 0.05,
            wall_margin: 0.002,
            edge_margin: 0.02,
        }
    }
}

/// Errors constructing a domain.
#[derive(Debug, thiserror::Error)]
pub enum DomainError {
    /// No scenes given.
    #[error("no scenes given")]
    NoScenes,
    /// Two scenes share a name.
    #[error("duplicate scene name {0}")]
    DuplicateScene(String),
    /// A scene leaves no room for a slot within the margins.
    #[error("scene {0}: no position on the board fits a slot within the margins")]
    NoSlotSpace(String),
}

/// The block-insertion domain over a set of scenes.
///
/// D: pick a scene uniformly, then a slot centre uniformly among the positions of that board
/// where the slot fits ([`Scene::slot_fits`] with [`TaskConfig::wall_margin`] and
/// [`TaskConfig::edge_margin`]), rounded to 0.1 mm.
#[derive(Clone, Debug)]
pub struct BlockInsertion {
    scenes: Vec<Scene>,
    /// Simulator and controller settings.
    pub sim: SimConfig,
    /// Task distribution and feature settings.
    pub task: TaskConfig,
    /// Learner settings.
    pub learn: LearnConfig,
}

impl BlockInsertion {
    /// A domain over `scenes` with default configs.
    pub fn new(scenes: Vec<Scene>) -> Result<Self, DomainError> {
        Self::with_config(
            scenes,
            SimConfig::default(),
            TaskConfig::default(),
            LearnConfig::default(),
        )
    }

    /// A domain with explicit configs.
    pub fn with_config(
        scenes: Vec<Scene>,
        sim: SimConfig,
        task: TaskConfig,
        learn: LearnConfig,
    ) -> Result<Self, DomainError> {
        if scenes.is_empty() {
            return Err(DomainError::NoScenes);
        }
        for (k, s) in scenes.iter().enumerate() {
            if scenes[..k].iter().any(|o| o.name == s.name) {
                return Err(DomainError::DuplicateScene(s.name.clone()));
            }
            if s.slot_area_fraction(task.wall_margin, task.edge_margin) == 0.0 {
                return Err(DomainError::NoSlotSpace(s.name.clone()));
            }
        }
        Ok(BlockInsertion {
            scenes,
            sim,
            task,
            learn,
        })
    }

    /// The scenes, in the given order.
    pub fn scenes(&self) -> &[Scene] {
        &self.scenes
    }

    /// The scene of a task. Panics for a task of another scene set.
    pub fn scene_of(&self, task: &Task) -> &Scene {
        self.scenes
            .iter()
            .find(|s| s.name == task.scene)
            .unwrap_or_else(|| panic!("task {} refers to unknown scene {}", task.id, task.scene))
    }

    /// The task with its slot at `(x, z)` of scene `scene` (see [`Task::new`]); `None` when the
    /// slot does not fit there.
    pub fn task_at(&self, scene: &Scene, x: f64, z: f64) -> Option<Task> {
        let t = Task::new(&scene.name, x, z);
        let [x, z] = t.slot;
        scene
            .slot_fits(x, z, self.task.wall_margin, self.task.edge_margin)
            .then_some(t)
    }

    /// Slot-estimate error drawn for an execution seed, metres `(x, z)`.
    pub fn noise(&self, seed: u64) -> [f64; 2] {
        execution_noise(seed, self.task.noise_sigma)
    }

    /// One rollout of `skill` on `task` with the noise of `seed` (see [`Domain::execute`]).
    pub fn rollout(&self, skill: &Skill, task: &Task, seed: u64, record: bool) -> Rollout {
        rollout(
            self.scene_of(task),
            task.slot,
            skill,
            self.noise(seed),
            &self.sim,
            record,
        )
    }

    /// Whether a wall face lies within `family_reach` of the slot (the demonstrator can localise).
    pub fn has_wall_within_reach(&self, task: &Task) -> bool {
        self.features(task)
            .iter()
            .any(|d| *d <= self.task.family_reach)
    }
}

impl Domain for BlockInsertion {
    type Task = Task;
    type Skill = Skill;

    fn name(&self) -> &str {
        "block-insertion"
    }

    fn feature_names(&self) -> Vec<String> {
        ["dist_px_m", "dist_mx_m", "dist_pz_m", "dist_mz_m"]
            .map(String::from)
            .to_vec()
    }

    fn feature_ranges(&self) -> Vec<(f64, f64)> {
        vec![(0.0, self.task.feature_cap); 4]
    }

    /// The task of an id, if its scene is one of this domain's and its slot fits.
    fn task_from_id(&self, id: &str) -> Option<Task> {
        let t = Task::from_id(id)?;
        let scene = self.scenes.iter().find(|s| s.name == t.scene)?;
        self.task_at(scene, t.slot[0], t.slot[1])
    }

    fn sample_task(&self, seed: u64) -> Task {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[0x7a5c]));
        let scene = &self.scenes[rng.random_range(0..self.scenes.len())];
        let h = scene.spec.board_size / 2.0 - self.task.edge_margin;
        // Rejection sampling: the construction checked that the scene has room for a slot.
        loop {
            let x = rng.random_range(-h..=h);
            let z = rng.random_range(-h..=h);
            if let Some(t) = self.task_at(scene, x, z) {
                return t;
            }
        }
    }

    fn task_id(&self, task: &Task) -> String {
        task.id.clone()
    }

    /// The directions with a wall face within `family_reach`, e.g. `px-mz`, or `open`: the
    /// demonstrator's strategy (corner, wall + slide or slide) depends on this only.
    fn task_family(&self, task: &Task) -> String {
        let f = self.features(task);
        let parts: Vec<&str> = ["px", "mx", "pz", "mz"]
            .into_iter()
            .zip(&f)
            .filter(|(_, d)| **d <= self.task.family_reach)
            .map(|(n, _)| n)
            .collect();
        if parts.is_empty() {
            "open".to_string()
        } else {
            parts.join("-")
        }
    }

    fn features(&self, task: &Task) -> Vec<f64> {
        let [x, z] = task.slot;
        self.scene_of(task)
            .wall_distances(x, z, self.task.feature_cap)
            .to_vec()
    }

    /// The skill's strategy as the learner built it: whether it starts with a localising push
    /// into the walls (the demonstrator's wall strategy: its slide waypoint, the third, lasts
    /// longer than the second; CEM never changes durations), that push's target along x and z
    /// (metres, end-effector frame; 0 without a push) and the tilt of the block as it is put
    /// down (the rotation vector's x and z, radians: the diagonal it inserts along).
    fn skill_feature_names(&self) -> Vec<String> {
        [
            "wall_push",
            "push_x_m",
            "push_z_m",
            "tilt_x_rad",
            "tilt_z_rad",
        ]
        .map(String::from)
        .to_vec()
    }

    fn skill_feature_ranges(&self) -> Vec<(f64, f64)> {
        vec![
            (0.0, 1.0),
            (-0.05, 0.05),
            (-0.05, 0.05),
            (-TILT_RANGE, TILT_RANGE),
            (-TILT_RANGE, TILT_RANGE),
        ]
    }

    fn skill_features(&self, skill: &Skill) -> Vec<f64> {
        skill_description(skill).to_vec()
    }

    fn learn_skill(&self, task: &Task, seed: u64) -> Skill {
        learn(
            self.scene_of(task),
            task.slot,
            &format!("skill-{}", task.id),
            seed,
            self.task.noise_sigma,
            &self.sim,
            &self.learn,
        )
    }

    fn execute(&self, skill: &Skill, task: &Task, seed: u64) -> bool {
        self.rollout(skill, task, seed, false).success
    }
}

/// Range of a skill's tilt components in its description, radians (the demonstration's tilt
/// is 0.2 rad along a diagonal, about 0.14 per axis; CEM moves it a little).
const TILT_RANGE: f64 = 0.3;

/// [`Domain::skill_features`] of block insertion: `[wall_push, push_x_m, push_z_m,
/// tilt_x_rad, tilt_z_rad]`. A skill with other than four waypoints (not one the learner
/// made) is described as a tilt-only skill from its first waypoint (zeros where it has none).
pub fn skill_description(skill: &Skill) -> [f64; 5] {
    let w = &skill.waypoints;
    let wall = w.len() == crate::skill::NUM_WAYPOINTS && w[2].duration > w[1].duration;
    let put_down = if wall { w.get(1) } else { w.first() };
    let (push_x, push_z) = if wall {
        (w[0].translation[0], w[0].translation[2])
    } else {
        (0.0, 0.0)
    };
    let (tilt_x, tilt_z) = put_down.map_or((0.0, 0.0), |p| (p.rotation[0], p.rotation[2]));
    [f64::from(u8::from(wall)), push_x, push_z, tilt_x, tilt_z]
}

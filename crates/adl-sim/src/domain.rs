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

/// A task: an environment (scene) and a slot location (a grid cell) on its board.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq, Hash)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Stable id `<scene>-c<i>-<j>`, e.g. `env2-c3-1`.
    pub id: String,
    /// Scene name, e.g. `env2`.
    pub scene: String,
    /// Grid cell `[i, j]` (i along x, j along z) whose centre is the slot.
    pub cell: [u32; 2],
}

/// Settings of the task distribution and the features. Defaults in parentheses.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// Standard deviation of the slot-estimate error per horizontal axis, metres (default 0.003).
    pub noise_sigma: f64,
    /// Ray-cast distances are capped at this value, metres (default 0.1); features lie in `[0, cap]`.
    pub feature_cap: f64,
    /// Walls within this distance of the slot count for the task family, metres (default 0.03).
    pub family_reach: f64,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            noise_sigma: 0.003,
            feature_cap: 0.1,
            family_reach: 0.03,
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
}

/// The block-insertion domain over a set of scenes.
///
/// D: pick a scene uniformly, then one of its slot cells uniformly.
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

    /// The task for cell `(i, j)` of scene `scene`.
    pub fn task(scene: &Scene, i: u32, j: u32) -> Task {
        Task {
            id: format!("{}-c{i}-{j}", scene.name),
            scene: scene.name.clone(),
            cell: [i, j],
        }
    }

    /// Every task of the distribution's support, scene by scene.
    pub fn all_tasks(&self) -> Vec<Task> {
        self.scenes
            .iter()
            .flat_map(|s| {
                s.slot_cells()
                    .into_iter()
                    .map(move |(i, j)| Self::task(s, i, j))
            })
            .collect()
    }

    /// True slot centre `(x, z)` of a task, metres.
    pub fn slot_of(&self, task: &Task) -> [f64; 2] {
        let (x, z) = self.scene_of(task).cell_center(task.cell[0], task.cell[1]);
        [x, z]
    }

    /// Slot-estimate error drawn for an execution seed, metres `(x, z)`.
    pub fn noise(&self, seed: u64) -> [f64; 2] {
        execution_noise(seed, self.task.noise_sigma)
    }

    /// One rollout of `skill` on `task` with the noise of `seed` (see [`Domain::execute`]).
    pub fn rollout(&self, skill: &Skill, task: &Task, seed: u64, record: bool) -> Rollout {
        rollout(
            self.scene_of(task),
            (task.cell[0], task.cell[1]),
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

    fn sample_task(&self, seed: u64) -> Task {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(seed, &[0x7a5c]));
        let scene = &self.scenes[rng.random_range(0..self.scenes.len())];
        let cells = scene.slot_cells();
        let (i, j) = cells[rng.random_range(0..cells.len())];
        Self::task(scene, i, j)
    }

    fn task_id(&self, task: &Task) -> String {
        task.id.clone()
    }

    /// Walls within `family_reach`, by direction and distance in mm, e.g. `px23-mz23`, or `open`.
    fn task_family(&self, task: &Task) -> String {
        let f = self.features(task);
        let parts: Vec<String> = ["px", "mx", "pz", "mz"]
            .iter()
            .zip(&f)
            .filter(|(_, d)| **d <= self.task.family_reach)
            .map(|(n, d)| format!("{n}{}", (d * 1000.0).round() as i64))
            .collect();
        if parts.is_empty() {
            "open".to_string()
        } else {
            parts.join("-")
        }
    }

    fn features(&self, task: &Task) -> Vec<f64> {
        let [x, z] = self.slot_of(task);
        self.scene_of(task)
            .wall_distances(x, z, self.task.feature_cap)
            .to_vec()
    }

    fn learn_skill(&self, task: &Task, seed: u64) -> Skill {
        learn(
            self.scene_of(task),
            (task.cell[0], task.cell[1]),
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

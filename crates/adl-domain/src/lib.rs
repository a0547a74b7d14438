//! The domain interface that Algorithm 1 (data generation) and plan evaluation are generic over.
//!
//! A *domain* is a family of manipulation tasks with a way to learn a skill for one task and to
//! execute a skill on any task. Block insertion (`adl-sim`) is the first implementation; a second
//! domain (Lego stacking, a coverage simulation) implements the same trait and plugs into
//! `adl-data`, `adl-eval` and `adl-commands` without any change to Algorithm 1, the precondition model or the planner.
//!
//! [`Shift`] is a world changed from the one that trained the model (`noise=0.0045`), parsed
//! once from the user's text. With the `toy` feature, [`toy::Toy`] is a cheap deterministic
//! domain for tests.
//!
//! Randomness is passed as explicit `u64` seeds rather than as a shared generator, so that every
//! unit of work (learn one skill, run one trial) is reproducible on its own, whatever the thread
//! that runs it. [`derive_seed`] turns a base seed plus a path of indices into an independent seed.

use serde::{Serialize, de::DeserializeOwned};

/// A task domain: a task distribution D, task features, skill learning and skill execution.
///
/// Implementations must be deterministic: the same arguments (including seeds) give the same
/// result on any thread and in any order of calls.
pub trait Domain: Sync {
    /// A task: everything needed to execute a skill on it. Serialized into data sets.
    type Task: Clone + Send + Sync + Serialize + DeserializeOwned;
    /// A learned skill. Serialized beside data sets so later stages can execute it.
    type Skill: Clone + Send + Sync + Serialize + DeserializeOwned;

    /// Short machine name of the domain, e.g. `"block-insertion"`; recorded in manifests and
    /// checked when a model trained on one domain is used on another.
    fn name(&self) -> &str;

    /// Names of the entries of [`Domain::features`], in order (e.g. `["dist_px_m", ...]`).
    fn feature_names(&self) -> Vec<String>;

    /// Documented `(min, max)` range of each feature, in the same order as the names.
    fn feature_ranges(&self) -> Vec<(f64, f64)>;

    /// Sample one task from the distribution D, deterministically from `seed`.
    fn sample_task(&self, seed: u64) -> Self::Task;

    /// The finite ground set D is uniform over, when it is one (Lego: every image of every
    /// part); `None` (the default) for a continuous distribution. With a ground set, Algorithm 1
    /// draws its test and training tasks from it without replacement (all of it when m or n is
    /// its size, as in the paper); [`Domain::sample_task`] still draws with replacement.
    fn ground_set(&self) -> Option<Vec<Self::Task>> {
        None
    }

    /// A stable identifier of the task: the same task always has the same id and two tasks with
    /// the same id are the same task.
    fn task_id(&self, task: &Self::Task) -> String;

    /// The task an id names (the inverse of [`Domain::task_id`]), or `None` when the id names no
    /// task of this domain.
    fn task_from_id(&self, id: &str) -> Option<Self::Task>;

    /// The family the task belongs to: tasks of one family share the geometry that decides
    /// whether a skill transfers (used for summaries only, never by the learner or planner).
    fn task_family(&self, task: &Self::Task) -> String;

    /// The feature vector of a task, of length `feature_names().len()`.
    fn features(&self, task: &Self::Task) -> Vec<f64>;

    /// Names of the entries of [`Domain::skill_features`], in order: what the robot knows of a
    /// learned skill without executing it again (its parameters, say). Empty (the default)
    /// when the domain describes no skill; the precondition model then sees only the tasks.
    fn skill_feature_names(&self) -> Vec<String> {
        Vec::new()
    }

    /// Documented `(min, max)` range of each skill feature, in the same order as the names.
    fn skill_feature_ranges(&self) -> Vec<(f64, f64)> {
        Vec::new()
    }

    /// The description of a learned skill, of length `skill_feature_names().len()`.
    fn skill_features(&self, _skill: &Self::Skill) -> Vec<f64> {
        Vec::new()
    }

    /// "Learn policy for tau" (Algorithm 1): learn a skill for `task`, deterministically from `seed`.
    fn learn_skill(&self, task: &Self::Task, seed: u64) -> Self::Skill;

    /// Execute `skill` once on `task` with fresh execution noise drawn from `seed`;
    /// `true` when the task succeeds.
    fn execute(&self, skill: &Self::Skill, task: &Self::Task, seed: u64) -> bool;
}

/// How long work reports its progress: `on_progress(phase, done, total)` after each unit of
/// work of a phase (from any thread). The binaries turn it into progress bars.
pub type Progress<'a> = dyn Fn(&str, u64, u64) + Sync + 'a;

/// A progress callback that reports nothing.
pub fn no_progress(_phase: &str, _done: u64, _total: u64) {}

pub mod shift;
#[cfg(feature = "toy")]
pub mod toy;

pub use shift::{Shift, ShiftError};

/// Derive an independent 64-bit seed from a base seed and a path of indices
/// (SplitMix64 finaliser applied along the path). Stable across platforms and releases:
/// data sets depend on it.
pub fn derive_seed(base: u64, path: &[u64]) -> u64 {
    let mut state = splitmix64(base ^ 0x5_EED0_FAD1_u64);
    for &p in path {
        state = splitmix64(state ^ splitmix64(p.wrapping_add(0x9E37_79B9_7F4A_7C15)));
    }
    state
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derive_seed_depends_on_every_part_of_the_path() {
        let a = derive_seed(1, &[0, 1]);
        assert_eq!(a, derive_seed(1, &[0, 1]));
        assert_ne!(a, derive_seed(2, &[0, 1]));
        assert_ne!(a, derive_seed(1, &[1, 0]));
        assert_ne!(a, derive_seed(1, &[0, 1, 0]));
        assert_ne!(derive_seed(1, &[]), derive_seed(1, &[0]));
    }
}

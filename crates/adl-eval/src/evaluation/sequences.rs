//! The evaluation's sequences: each a pretraining pool and a task sequence drawn from the
//! domain's D, every draw with its own seed, so a sequence depends on its index alone.

use adl_data::algorithm1::TaskEntry;
use adl_domain::{Domain, derive_seed};

use super::config::EvaluationConfig;
use super::stream;

/// A sequence with its pretraining pool (level k pre-trains the first k) and, once learned,
/// the pool's skills.
pub(crate) struct Sequence<D: Domain> {
    /// The pretraining pool's tasks.
    pub pool: Vec<TaskEntry<D::Task>>,
    /// The skills learned on the pool's tasks ([`super::skills::learn_pool`]; empty for a
    /// sequence this run does not evaluate).
    pub pool_skills: Vec<D::Skill>,
    /// What the domain says of each pool skill (`Domain::skill_features`; `None` when it
    /// describes no skill), beside `pool_skills`.
    pub pool_descriptions: Vec<Option<Vec<f64>>>,
    /// The sequence's tasks, in order.
    pub tasks: Vec<TaskEntry<D::Task>>,
}

/// Tasks as (id, features), in order.
pub(crate) type Described = Vec<(String, Vec<f64>)>;

impl<D: Domain> Sequence<D> {
    /// The pool's first `k` tasks (level k's library), their skills' descriptions, and the
    /// sequence's tasks, each task as (id, features), for [`crate::plan::sequence_tables`].
    pub fn library_and_tasks(&self, k: usize) -> (Described, Vec<Option<Vec<f64>>>, Described) {
        let entry = |t: &TaskEntry<D::Task>| (t.id.clone(), t.features.clone());
        (
            self.pool[..k].iter().map(entry).collect(),
            self.pool_descriptions.iter().take(k).cloned().collect(),
            self.tasks.iter().map(entry).collect(),
        )
    }
}

/// Draw every sequence of `config` (all of them, also those another shard evaluates: each is
/// cheap to draw, and its index alone fixes it).
pub(crate) fn draw_sequences<D: Domain>(domain: &D, config: &EvaluationConfig) -> Vec<Sequence<D>> {
    (0..config.sequences)
        .map(|s| {
            let sample = |stream: u64, i: usize| {
                domain.sample_task(derive_seed(config.seed, &[stream, s as u64, i as u64]))
            };
            Sequence {
                pool: (0..config.max_level())
                    .map(|p| TaskEntry::new(domain, sample(stream::PRETRAIN_TASK, p)))
                    .collect(),
                pool_skills: Vec::new(),
                pool_descriptions: Vec::new(),
                tasks: (0..config.n_tasks)
                    .map(|i| TaskEntry::new(domain, sample(stream::SEQUENCE_TASK, i)))
                    .collect(),
            }
        })
        .collect()
}

//! The evaluation's skills: the pretraining pools' (learned up front) and the sequence tasks'
//! ([`TaskSkills`]: each learned at most once, whichever policies, levels and cost settings ask
//! for it; the same seed gives the same skill).

use std::collections::HashMap;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use adl_domain::{Domain, derive_seed};
use rayon::prelude::*;

use super::config::EvaluationConfig;
use super::sequences::Sequence;
use super::stream;
use adl_domain::Progress;

/// Learn the pool skills of every sequence this run evaluates, in parallel.
pub(crate) fn learn_pool<D: Domain>(
    domain: &D,
    sequences: &mut [Sequence<D>],
    config: &EvaluationConfig,
    on_progress: &Progress<'_>,
) {
    let jobs: Vec<(usize, usize)> = (0..sequences.len())
        .filter(|&s| config.is_active(s))
        .flat_map(|s| (0..config.max_level()).map(move |p| (s, p)))
        .collect();
    let total = jobs.len() as u64;
    let done = AtomicU64::new(0);
    let seqs: &[Sequence<D>] = sequences;
    let skills: Vec<D::Skill> = jobs
        .par_iter()
        .map(|&(s, p)| {
            let skill = domain.learn_skill(
                &seqs[s].pool[p].task,
                derive_seed(config.seed, &[stream::PRETRAIN_LEARN, s as u64, p as u64]),
            );
            on_progress(
                "learn pretrained skills",
                done.fetch_add(1, Ordering::Relaxed) + 1,
                total,
            );
            skill
        })
        .collect();
    let described = !domain.skill_feature_names().is_empty();
    for ((s, _), skill) in jobs.iter().zip(skills) {
        let seq = &mut sequences[*s];
        seq.pool_descriptions
            .push(described.then(|| domain.skill_features(&skill)));
        seq.pool_skills.push(skill);
    }
}

/// The skills of the sequences' tasks, each learned at most once (task i of sequence s with
/// the seed of `(s, i)`), whoever asks for it first: a batch up front ([`TaskSkills::learn`],
/// with progress) or one at a time while executing ([`TaskSkills::get`]).
pub(crate) struct TaskSkills<'a, D: Domain> {
    domain: &'a D,
    sequences: &'a [Sequence<D>],
    seed: u64,
    cache: HashMap<(usize, usize), OnceLock<D::Skill>>,
}

impl<'a, D: Domain> TaskSkills<'a, D> {
    /// None learned yet.
    pub fn new(domain: &'a D, sequences: &'a [Sequence<D>], config: &EvaluationConfig) -> Self {
        TaskSkills {
            domain,
            sequences,
            seed: config.seed,
            cache: (0..sequences.len())
                .flat_map(|s| (0..config.n_tasks).map(move |i| ((s, i), OnceLock::new())))
                .collect(),
        }
    }

    fn learn_one(&self, s: usize, i: usize) -> D::Skill {
        self.domain.learn_skill(
            &self.sequences[s].tasks[i].task,
            derive_seed(self.seed, &[stream::SEQUENCE_LEARN, s as u64, i as u64]),
        )
    }

    /// Learn the skills of the tasks `(s, i)` not learned yet, in parallel, with progress
    /// under `phase`.
    pub fn learn(
        &self,
        keys: impl IntoIterator<Item = (usize, usize)>,
        phase: &str,
        on_progress: &Progress<'_>,
    ) {
        let keys: Vec<(usize, usize)> = keys
            .into_iter()
            .filter(|k| self.cache[k].get().is_none())
            .collect();
        let total = keys.len() as u64;
        let done = AtomicU64::new(0);
        let learned: Vec<((usize, usize), D::Skill)> = keys
            .par_iter()
            .map(|&(s, i)| {
                let skill = self.learn_one(s, i);
                on_progress(phase, done.fetch_add(1, Ordering::Relaxed) + 1, total);
                ((s, i), skill)
            })
            .collect();
        for (key, skill) in learned {
            let _ = self.cache[&key].set(skill);
        }
    }

    /// The skill of task `i` of sequence `s`, learned now if it was not yet.
    pub fn get(&self, s: usize, i: usize) -> &D::Skill {
        self.cache[&(s, i)].get_or_init(|| self.learn_one(s, i))
    }

    /// The skill of task `i` of sequence `s` if it has been learned (never learns it).
    pub fn learned_skill(&self, s: usize, i: usize) -> Option<&D::Skill> {
        self.cache.get(&(s, i)).and_then(OnceLock::get)
    }

    /// How many of sequence `s`'s task skills have been learned.
    pub fn learned(&self, s: usize) -> usize {
        (0..self.sequences[s].tasks.len())
            .filter(|&i| self.cache[&(s, i)].get().is_some())
            .count()
    }
}

//! Joining the shards of one evaluation (each a run over every K-th sequence, on one machine
//! or one task of a Slurm array) into the whole run's reports, equal in every field to the
//! one-machine run's.

use std::collections::BTreeSet;

use anyhow::{Result, bail, ensure};

use super::config::EvaluationConfig;
use super::report::{EvaluationReport, Execution, SequenceWork};
use super::trace::SequenceTrace;

/// Join the reports of the shards of one evaluation (each a list with one report per cost
/// setting, from [`super::evaluate_costs`] with [`EvaluationConfig::shard`] set) into the reports of the
/// whole run: the executions of every sequence, in sequence order, summarised again. The result
/// is the one-machine run's, equal in every field. Shards of different runs, a sequence missing
/// or evaluated twice, are errors.
pub fn merge_shards(shards: &[Vec<EvaluationReport>]) -> Result<Vec<EvaluationReport>> {
    ensure!(!shards.is_empty(), "no shards to merge");
    let whole = |r: &EvaluationReport| EvaluationConfig {
        shard: None,
        ..r.config.clone()
    };
    let first = &shards[0];
    let mut merged = Vec::with_capacity(first.len());
    for (c, head) in first.iter().enumerate() {
        let config = whole(head);
        let mut executions: Vec<Execution> = Vec::new();
        let mut work: Vec<SequenceWork> = Vec::new();
        let mut trace: Vec<SequenceTrace> = Vec::new();
        let mut seen: BTreeSet<usize> = BTreeSet::new();
        for (k, shard) in shards.iter().enumerate() {
            ensure!(
                shard.len() == first.len(),
                "shard {k} holds {} cost settings, shard 0 {}",
                shard.len(),
                first.len()
            );
            let r = &shard[c];
            ensure!(
                whole(r) == config,
                "shard {k} is of another evaluation (its settings differ from shard 0's)"
            );
            let mine: BTreeSet<usize> = r.executions.iter().map(|e| e.sequence).collect();
            if let Some(s) = mine.intersection(&seen).next() {
                bail!("sequence {s} is in two shards");
            }
            seen.extend(mine);
            executions.extend(r.executions.iter().cloned());
            work.extend(r.work.iter().cloned());
            trace.extend(r.trace.iter().cloned());
        }
        let missing: Vec<usize> = (0..config.sequences)
            .filter(|s| !seen.contains(s))
            .collect();
        ensure!(
            missing.is_empty(),
            "sequences {missing:?} of {} are in no shard; run the missing shards first",
            config.sequences
        );
        // One machine lists the executions by sequence, then level and policy: a stable sort by
        // sequence restores that order.
        executions.sort_by_key(|e| e.sequence);
        work.sort_by_key(|w| w.sequence);
        trace.sort_by_key(|t| t.sequence);
        merged.push(EvaluationReport::summarised(
            config, executions, trace, work,
        ));
    }
    Ok(merged)
}

//! The planning problem: costs, pretrained success probabilities and the transfer table, with
//! validation that names the offending field.
//!
//! Units: every cost is in the user's cost unit (any unit, as long as it is the same for all
//! costs); every probability is a success probability in [0, 1].
//!
//! # File format (JSON)
//!
//! ```json
//! {
//!   "costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
//!   "tasks": [
//!     {"id": "t1", "rho_pre": 0.2, "costs": {"hum": 80}},
//!     {"id": "t2", "rho_pre": 0.0}
//!   ],
//!   "transfer": [[0.0, 0.9], [0.0, 0.0]]
//! }
//! ```
//!
//! * `costs`: the default costs of every task: `rob` (one robot attempt), `hum` (a human does the
//!   task), `fail` (a human repairs a failed robot attempt and completes the task), `demo` (a
//!   human demonstrates the task, which completes it and adds a skill to the library).
//! * `tasks`: in their fixed order. `id` is unique and not `"pretrained"`; `rho_pre` (default 0)
//!   is the success probability on this task of the best skill already in the library (0 for an
//!   empty library); `costs` (optional) overrides the default costs field by field.
//! * `transfer`: n x n, `transfer[j][i]` is T\[j\]\[i\], the success probability on task i of the
//!   skill learned from a demonstration on task j. Only entries with j < i are used in the given
//!   order (every j != i with a free order); the others are ignored but must still be
//!   probabilities. May be omitted only when there are no tasks.
//! * `transfer_sparse` (instead of `transfer`): the table as a list of its nonzero entries
//!   `[j, i, p]` (0-based task indices, T\[j\]\[i\] = p), every entry not listed being 0; e.g.
//!   `"transfer_sparse": [[0, 1, 0.9]]` for the table above. Each (j, i) at most once; indices
//!   below n; p in [0, 1]. A 10,000-task table with 20 nonzero entries per row is 200,000
//!   triples (about 5 MB of JSON, 10 MB in memory) instead of 10^8 numbers (about 0.5-1.5 GB
//!   of JSON, 763 MiB in memory). Giving both fields is an error.
//!
//! Unknown fields are rejected, so that a misspelt field is not silently ignored.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, SerializeStruct};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::PlanError;
use crate::skill::PRETRAINED;

/// The four costs of one task, in the user's cost unit; all finite and non-negative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Costs {
    /// Cost of one robot attempt (`c_rob`).
    pub rob: f64,
    /// Cost of delegating the task to a human (`c_hum`).
    pub hum: f64,
    /// Extra cost when a robot attempt fails: a human repairs and completes the task (`c_fail`).
    pub fail: f64,
    /// Cost of a demonstration, which completes the task and adds its skill (`c_demo`).
    pub demo: f64,
}

impl Costs {
    /// The paper's block-insertion and Lego costs: rob 10, hum 100, fail 100, demo 200.
    pub const PAPER: Costs = Costs {
        rob: 10.0,
        hum: 100.0,
        fail: 100.0,
        demo: 200.0,
    };

    /// Expected cost of acting with a skill of success probability `p`:
    /// `c_rob + (1 - p) c_fail`.
    pub fn act(&self, p: f64) -> f64 {
        self.rob + (1.0 - p) * self.fail
    }
}

/// `rob,hum,fail,demo`, e.g. `10,100,100,200` (the command line's `--costs`): four finite,
/// non-negative numbers.
impl std::str::FromStr for Costs {
    type Err = PlanError;

    fn from_str(text: &str) -> Result<Costs, PlanError> {
        let values: Vec<f64> = text
            .split(',')
            .map(|v| {
                v.trim().parse::<f64>().map_err(|_| {
                    PlanError::invalid("costs", format!("{:?} is not a number", v.trim()))
                })
            })
            .collect::<Result<_, _>>()?;
        if values.len() != 4 {
            return Err(PlanError::invalid(
                "costs",
                format!("needs 4 values rob,hum,fail,demo, got {}", values.len()),
            ));
        }
        for (name, v) in ["rob", "hum", "fail", "demo"].iter().zip(&values) {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(PlanError::invalid(
                    "costs",
                    format!("{name} = {v} must be a finite non-negative number"),
                ));
            }
        }
        Ok(Costs {
            rob: values[0],
            hum: values[1],
            fail: values[2],
            demo: values[3],
        })
    }
}

/// Per-task overrides of the default [`Costs`], field by field (`None` keeps the default).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostOverrides {
    /// Overrides `costs.rob`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rob: Option<f64>,
    /// Overrides `costs.hum`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hum: Option<f64>,
    /// Overrides `costs.fail`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fail: Option<f64>,
    /// Overrides `costs.demo`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demo: Option<f64>,
}

impl CostOverrides {
    /// True when nothing is overridden.
    pub fn is_empty(&self) -> bool {
        *self == CostOverrides::default()
    }

    /// The defaults with these overrides applied.
    pub fn apply(&self, defaults: &Costs) -> Costs {
        Costs {
            rob: self.rob.unwrap_or(defaults.rob),
            hum: self.hum.unwrap_or(defaults.hum),
            fail: self.fail.unwrap_or(defaults.fail),
            demo: self.demo.unwrap_or(defaults.demo),
        }
    }
}

/// One task of the sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Unique name of the task (not `"pretrained"`, which names the pretrained library).
    pub id: String,
    /// Success probability on this task of the best pretrained skill, in [0, 1] (0 when the
    /// library starts empty).
    #[serde(default)]
    pub rho_pre: f64,
    /// Per-task cost overrides.
    #[serde(default, skip_serializing_if = "CostOverrides::is_empty")]
    pub costs: CostOverrides,
    /// The library skill attaining `rho_pre` (its index in the library the tables were made
    /// from), when the problem was made from a library's skills; `None` for a problem file
    /// (whose library is known only by `rho_pre`) or when no library skill is predicted to
    /// succeed. Not part of the problem file.
    #[serde(skip)]
    pub pre_skill: Option<usize>,
}

/// A planning problem: tasks in a fixed order, their costs and the probability tables.
///
/// The transfer table is held densely (`transfer`) or as its nonzero entries
/// (`transfer_sparse`, with `transfer` empty); the planners read it through
/// [`Problem::transfer_row`] and [`Problem::transfer_to`], which serve both.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Problem {
    /// Default costs of every task.
    pub costs: Costs,
    /// The tasks, in the order they arrive.
    pub tasks: Vec<Task>,
    /// `transfer[j][i]` = T\[j\]\[i\]: success probability on task i of the skill learned on task
    /// j (n x n, only j < i used in the given order); empty when `transfer_sparse` is given.
    #[serde(default)]
    pub transfer: Vec<Vec<f64>>,
    /// The transfer table as its nonzero entries (`None`: the table is `transfer`).
    #[serde(default)]
    pub transfer_sparse: Option<SparseTransfer>,
}

/// Serialized with the one transfer field in use (`transfer` or `transfer_sparse`).
impl Serialize for Problem {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut s = serializer.serialize_struct("Problem", 3)?;
        s.serialize_field("costs", &self.costs)?;
        s.serialize_field("tasks", &self.tasks)?;
        match &self.transfer_sparse {
            Some(sparse) => s.serialize_field("transfer_sparse", sparse)?,
            None => s.serialize_field("transfer", &self.transfer)?,
        }
        s.end()
    }
}

/// A transfer table given by its nonzero entries `(j, i, p)`: T\[j\]\[i\] = p, every other
/// entry 0. Kept as given (for error messages and serialization, as `[[j, i, p], ...]`) and
/// sorted by (j, i), so that a row is one slice found by binary search.
#[derive(Debug, Clone, Default)]
pub struct SparseTransfer {
    /// The entries as given.
    given: Vec<(usize, usize, f64)>,
    /// The same entries sorted by (source j, target i).
    sorted: Vec<(usize, usize, f64)>,
    /// Positions in `given` of the first repeated (j, i) and of its earlier occurrence.
    duplicate: Option<(usize, usize)>,
}

impl SparseTransfer {
    /// A table from its entries `(j, i, p)` (checked by [`Problem::validate`]).
    pub fn new(entries: Vec<(usize, usize, f64)>) -> SparseTransfer {
        let mut perm: Vec<usize> = (0..entries.len()).collect();
        perm.sort_by_key(|&k| (entries[k].0, entries[k].1));
        let duplicate = perm
            .windows(2)
            .filter(|w| (entries[w[0]].0, entries[w[0]].1) == (entries[w[1]].0, entries[w[1]].1))
            .map(|w| (w[0].max(w[1]), w[0].min(w[1])))
            .min();
        let sorted = perm.iter().map(|&k| entries[k]).collect();
        SparseTransfer {
            given: entries,
            sorted,
            duplicate,
        }
    }

    /// The entries as given.
    pub fn entries(&self) -> &[(usize, usize, f64)] {
        &self.given
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.given.len()
    }

    /// True when no entry is given (an all-zero table).
    pub fn is_empty(&self) -> bool {
        self.given.is_empty()
    }

    /// The entries of source row `j`, sorted by target.
    fn row(&self, j: usize) -> &[(usize, usize, f64)] {
        let lo = self.sorted.partition_point(|e| e.0 < j);
        let hi = lo + self.sorted[lo..].partition_point(|e| e.0 == j);
        &self.sorted[lo..hi]
    }
}

impl PartialEq for SparseTransfer {
    fn eq(&self, other: &SparseTransfer) -> bool {
        self.given == other.given
    }
}

impl Serialize for SparseTransfer {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut s = serializer.serialize_seq(Some(self.given.len()))?;
        for &(j, i, p) in &self.given {
            s.serialize_element(&(j, i, p))?;
        }
        s.end()
    }
}

/// `[[j, i, p], ...]`; an entry of another shape is an error naming its position.
impl<'de> Deserialize<'de> for SparseTransfer {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<SparseTransfer, D::Error> {
        struct Entries;
        impl<'de> Visitor<'de> for Entries {
            type Value = SparseTransfer;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a list of [j, i, p] entries")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<SparseTransfer, A::Error> {
                let mut entries = Vec::with_capacity(seq.size_hint().unwrap_or(0));
                loop {
                    let k = entries.len();
                    match seq.next_element::<(u64, u64, f64)>() {
                        Ok(Some((j, i, p))) => entries.push((
                            usize::try_from(j).unwrap_or(usize::MAX),
                            usize::try_from(i).unwrap_or(usize::MAX),
                            p,
                        )),
                        Ok(None) => break,
                        Err(e) => {
                            return Err(de::Error::custom(format!(
                                "transfer_sparse[{k}]: expected [j, i, p] with task indices j, i \
                                 and a probability p ({e})"
                            )));
                        }
                    }
                }
                Ok(SparseTransfer::new(entries))
            }
        }
        deserializer.deserialize_seq(Entries)
    }
}

/// The entries of one source row of the transfer table, `(target i, T[j][i])` in increasing i
/// (a dense row yields every entry, zeros included; a sparse one only those given).
pub enum TransferRow<'a> {
    /// A row of the dense table.
    Dense(std::iter::Enumerate<std::slice::Iter<'a, f64>>),
    /// A row of the sparse table.
    Sparse(std::slice::Iter<'a, (usize, usize, f64)>),
}

impl Iterator for TransferRow<'_> {
    type Item = (usize, f64);
    fn next(&mut self) -> Option<(usize, f64)> {
        match self {
            TransferRow::Dense(it) => it.next().map(|(i, &t)| (i, t)),
            TransferRow::Sparse(it) => it.next().map(|&(_, i, t)| (i, t)),
        }
    }
}

fn check_cost(field: impl FnOnce() -> String, value: f64) -> Result<(), PlanError> {
    if !value.is_finite() {
        Err(PlanError::invalid(
            field(),
            format!("{value} is not a finite number"),
        ))
    } else if value < 0.0 {
        Err(PlanError::invalid(field(), format!("{value} is negative")))
    } else {
        Ok(())
    }
}

fn check_probability(field: impl FnOnce() -> String, value: f64) -> Result<(), PlanError> {
    if value.is_nan() || !(0.0..=1.0).contains(&value) {
        Err(PlanError::invalid(
            field(),
            format!("{value} is outside [0, 1]"),
        ))
    } else {
        Ok(())
    }
}

fn check_costs(prefix: &str, c: &Costs) -> Result<(), PlanError> {
    check_cost(|| format!("{prefix}.rob"), c.rob)?;
    check_cost(|| format!("{prefix}.hum"), c.hum)?;
    check_cost(|| format!("{prefix}.fail"), c.fail)?;
    check_cost(|| format!("{prefix}.demo"), c.demo)
}

impl Problem {
    /// A problem from its tables: `rho_pre` (n values) and `transfer` (n x n; may be empty
    /// when there are no tasks), the default `costs`, the task ids (default `t1`, `t2`, ...) and
    /// per-task cost overrides (default none), validated.
    pub fn from_tables(
        costs: Costs,
        rho_pre: Vec<f64>,
        transfer: Vec<Vec<f64>>,
        ids: Option<Vec<String>>,
        overrides: Option<Vec<CostOverrides>>,
    ) -> Result<Problem, PlanError> {
        let n = transfer.len().max(rho_pre.len());
        if rho_pre.len() != n {
            return Err(PlanError::invalid(
                "rho_pre",
                format!("{} values, the transfer table has {n} rows", rho_pre.len()),
            ));
        }
        let ids = ids.unwrap_or_else(|| (1..=n).map(|i| format!("t{i}")).collect());
        if ids.len() != n {
            return Err(PlanError::invalid(
                "ids",
                format!("{} ids for {n} tasks", ids.len()),
            ));
        }
        let overrides = overrides.unwrap_or_else(|| vec![CostOverrides::default(); n]);
        if overrides.len() != n {
            return Err(PlanError::invalid(
                "task_costs",
                format!("{} entries for {n} tasks", overrides.len()),
            ));
        }
        let problem = Problem {
            costs,
            tasks: ids
                .into_iter()
                .zip(rho_pre)
                .zip(overrides)
                .map(|((id, rho_pre), costs)| Task {
                    id,
                    rho_pre,
                    costs,
                    pre_skill: None,
                })
                .collect(),
            transfer,
            transfer_sparse: None,
        };
        problem.validate()?;
        Ok(problem)
    }

    /// The same problem with the library skill attaining each task's `rho_pre` recorded
    /// ([`Task::pre_skill`]; one entry per task).
    pub fn with_pre_skills(mut self, skills: Vec<Option<usize>>) -> Result<Problem, PlanError> {
        if skills.len() != self.n() {
            return Err(PlanError::invalid(
                "pre_skills",
                format!("{} entries for {} tasks", skills.len(), self.n()),
            ));
        }
        for (t, s) in self.tasks.iter_mut().zip(skills) {
            t.pre_skill = s;
        }
        Ok(self)
    }

    /// Parse a problem from JSON text (see the module documentation) and validate it.
    pub fn from_json_str(text: &str) -> Result<Problem, PlanError> {
        let problem: Problem = serde_json::from_str(text)
            .map_err(|e| PlanError::Parse(adl_text::escape_controls(&e.to_string())))?;
        problem.validate()?;
        Ok(problem)
    }

    /// Number of tasks n.
    pub fn n(&self) -> usize {
        self.tasks.len()
    }

    /// The costs of task `i` (0-based), defaults with the task's overrides applied.
    pub fn task_costs(&self, i: usize) -> Costs {
        self.tasks[i].costs.apply(&self.costs)
    }

    /// rho_pre(i): success probability of the pretrained library on task `i` (0-based).
    pub fn rho_pre(&self, i: usize) -> f64 {
        self.tasks[i].rho_pre
    }

    /// T\[j\]\[i\]: success probability on task `i` of the skill learned on task `j` (0-based);
    /// 0 when `j >= i` (a skill cannot help a task that came before it).
    pub fn transfer(&self, j: usize, i: usize) -> f64 {
        if j < i { self.transfer_to(j, i) } else { 0.0 }
    }

    /// The table's entry T\[j\]\[i\] whatever the order of j and i (the free order uses every
    /// j != i), from the dense or the sparse table.
    pub fn transfer_to(&self, j: usize, i: usize) -> f64 {
        match &self.transfer_sparse {
            None => self.transfer[j][i],
            Some(sparse) => {
                let row = sparse.row(j);
                row.binary_search_by_key(&i, |e| e.1)
                    .map_or(0.0, |k| row[k].2)
            }
        }
    }

    /// The entries `(i, T[j][i])` of source row `j` in increasing i: every entry of a dense
    /// table (zeros and the diagonal included), the given entries of a sparse one. Callers
    /// skip `i == j` and, in the given order, `i <= j`.
    pub fn transfer_row(&self, j: usize) -> TransferRow<'_> {
        match &self.transfer_sparse {
            None => TransferRow::Dense(self.transfer[j].iter().enumerate()),
            Some(sparse) => TransferRow::Sparse(sparse.row(j).iter()),
        }
    }

    /// Number of stored transfer entries: n^2 for a dense table, the entries of a sparse one.
    pub fn transfer_entries(&self) -> usize {
        match &self.transfer_sparse {
            None => self.transfer.iter().map(Vec::len).sum(),
            Some(sparse) => sparse.len(),
        }
    }

    /// The transfer table as n x n rows, whichever way it is stored.
    pub fn dense_transfer(&self) -> Vec<Vec<f64>> {
        match &self.transfer_sparse {
            None => self.transfer.clone(),
            Some(sparse) => {
                let n = self.n();
                let mut t = vec![vec![0.0; n]; n];
                for &(j, i, p) in sparse.entries() {
                    t[j][i] = p;
                }
                t
            }
        }
    }

    /// The same problem with its transfer table held sparsely: the nonzero entries, row by row
    /// (every plan costs the same; a table already sparse is kept as it is).
    pub fn into_sparse(self) -> Problem {
        if self.transfer_sparse.is_some() {
            return self;
        }
        let entries = self
            .transfer
            .iter()
            .enumerate()
            .flat_map(|(j, row)| {
                row.iter()
                    .enumerate()
                    .filter(|&(_, &t)| t != 0.0)
                    .map(move |(i, &t)| (j, i, t))
            })
            .collect();
        Problem {
            transfer: Vec::new(),
            transfer_sparse: Some(SparseTransfer::new(entries)),
            ..self
        }
    }

    /// The same problem with its transfer table held densely (n x n).
    pub fn into_dense(self) -> Problem {
        if self.transfer_sparse.is_none() {
            return self;
        }
        Problem {
            transfer: self.dense_transfer(),
            transfer_sparse: None,
            ..self
        }
    }

    /// Check sizes, probabilities, costs and ids; the error names the first offending field,
    /// e.g. `tasks[3].rho_pre: 1.2 is outside [0, 1]`.
    pub fn validate(&self) -> Result<(), PlanError> {
        check_costs("costs", &self.costs)?;
        let n = self.n();
        let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, task) in self.tasks.iter().enumerate() {
            if task.id.is_empty() {
                return Err(PlanError::invalid(format!("tasks[{i}].id"), "is empty"));
            }
            if task.id == PRETRAINED {
                return Err(PlanError::invalid(
                    format!("tasks[{i}].id"),
                    format!("\"{PRETRAINED}\" is reserved for the pretrained library"),
                ));
            }
            if let Some(first) = seen.insert(task.id.as_str(), i) {
                return Err(PlanError::invalid(
                    format!("tasks[{i}].id"),
                    format!("duplicate id \"{}\" (also tasks[{first}].id)", task.id),
                ));
            }
            check_probability(|| format!("tasks[{i}].rho_pre"), task.rho_pre)?;
            let o = &task.costs;
            for (name, value) in [
                ("rob", o.rob),
                ("hum", o.hum),
                ("fail", o.fail),
                ("demo", o.demo),
            ] {
                if let Some(v) = value {
                    check_cost(|| format!("tasks[{i}].costs.{name}"), v)?;
                }
            }
        }
        if let Some(sparse) = &self.transfer_sparse {
            return validate_sparse(sparse, !self.transfer.is_empty(), n);
        }
        if self.transfer.len() != n {
            return Err(PlanError::invalid(
                "transfer",
                format!(
                    "has {} rows, expected {n} (one per task)",
                    self.transfer.len()
                ),
            ));
        }
        for (j, row) in self.transfer.iter().enumerate() {
            if row.len() != n {
                return Err(PlanError::invalid(
                    format!("transfer[{j}]"),
                    format!("has {} entries, expected {n} (one per task)", row.len()),
                ));
            }
            for (i, &t) in row.iter().enumerate() {
                check_probability(|| format!("transfer[{j}][{i}]"), t)?;
            }
        }
        Ok(())
    }
}

/// The checks of a sparse table: alone (no dense table beside it), indices below `n`,
/// probabilities, no (j, i) twice.
fn validate_sparse(sparse: &SparseTransfer, dense_too: bool, n: usize) -> Result<(), PlanError> {
    if dense_too {
        return Err(PlanError::invalid(
            "transfer_sparse",
            "given together with transfer; give one of them",
        ));
    }
    for (k, &(j, i, p)) in sparse.entries().iter().enumerate() {
        for index in [j, i] {
            if index >= n {
                let shown = if index == usize::MAX {
                    "out of range".to_string()
                } else {
                    index.to_string()
                };
                return Err(PlanError::invalid(
                    format!("transfer_sparse[{k}]"),
                    format!("task index {shown} is not below the number of tasks, {n}"),
                ));
            }
        }
        check_probability(|| format!("transfer_sparse[{k}]"), p)?;
    }
    if let Some((later, earlier)) = sparse.duplicate {
        let (j, i, _) = sparse.entries()[later];
        return Err(PlanError::invalid(
            format!("transfer_sparse[{later}]"),
            format!("entry ({j}, {i}) is given twice (also transfer_sparse[{earlier}])"),
        ));
    }
    Ok(())
}

//! adl-commands: every command of adl as a library function, and the registry of domains.
//!
//! The `adl` binary and the Python package parse their arguments into one of the requests
//! here, call one function and print or convert its report; nothing they show is computed
//! anywhere else, so both give the same answers by construction.
//!
//! - [`domains`]: the registry; each domain's defaults, constructors and optional hooks in one
//!   place, and the one way to run a command's generic body on the domain a name selects;
//! - [`gen_data`]: `gen-data`, `merge`, `slurm gen-data`;
//! - [`train`]: `train` (a gen-data data set, or a lab's own CSV; with a base model, the
//!   base patched with the CSV's outcomes);
//! - [`outcomes`]: `outcomes` (a figure's executed acts as a CSV of outcomes);
//! - [`learning_curve`]: `learning-curve` (gen-data, train and figure at growing budgets of
//!   labelled rollouts, measured on a held-out data set and against the oracle);
//! - [`figure`]: `figure` (the paper's figures and the cost study; its settings resolved once
//!   in [`figure::config`]), `merge-figure`, `slurm figure`;
//! - [`plan`]: `plan` (a problem file, a domain's tasks, or feature vectors) and `bench-plan`;
//! - [`session`]: `session` (a robot drives a planning session over JSON lines);
//! - [`sim_report`]: `sim-report` and `bench-sim`, through the hooks of [`sim_hooks`];
//! - [`view`]: `view rollout`, `view learn`, `view lego` and `view figure` (recordings for the
//!   rerun viewer);
//! - [`slurm`]: shards and Slurm scripts, shared by `gen_data` and `figure`; [`scenes`]: loading
//!   a directory of scene or part files.
//!
//! No two files import each other: the commands import the registry and the shared modules
//! (`domains`, `slurm`, `sim_hooks`, `scenes`), never one another (but `session` uses `plan`'s
//! solver options, and `learning_curve`, the one command made of others, runs `gen_data`,
//! `train` and `figure`). Long work reports progress through callbacks; nothing here prints.

pub mod domains;
pub mod figure;
pub mod gen_data;
pub mod learning_curve;
pub mod outcomes;
pub mod plan;
pub mod scenes;
pub mod session;
pub mod sim_hooks;
pub mod sim_report;
pub mod slurm;
pub mod train;
pub mod view;

/// The directory `path` or, when none is given, the default `default`.
pub(crate) fn or_default(path: &Option<std::path::PathBuf>, default: &str) -> std::path::PathBuf {
    path.clone()
        .unwrap_or_else(|| std::path::PathBuf::from(default))
}

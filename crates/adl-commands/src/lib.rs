//! adl-commands: every command of adl as a library function, and the registry of domains.
//!
//! The `adl` binary and the Python package parse their arguments into one of the requests
//! here, call one function and print or convert its report; nothing they show is computed
//! anywhere else, so both give the same answers by construction.
//!
//! - [`domains`]: the registry; each domain's defaults in one place;
//! - [`gen_data`]: `gen-data`, `merge`, `slurm gen-data`;
//! - [`train`]: `train` (a gen-data data set, or a lab's own CSV);
//! - [`figure`]: `figure` (the paper's figures and the cost study);
//! - [`plan`]: `plan` (a problem file, a domain's tasks, or feature vectors) and `bench-plan`;
//! - [`session`]: `session` (a robot drives a planning session over JSON lines);
//! - [`sim_report`]: `sim-report` and `bench-sim`;
//! - [`view`]: `view rollout` and `view learn` (recordings for the rerun viewer).
//!
//! Long work reports progress through callbacks; nothing here prints.

pub mod domains;
pub mod figure;
pub mod gen_data;
pub mod plan;
pub mod scenes;
pub mod session;
pub mod sim_report;
pub mod train;
pub mod view;

/// The directory `path` or, when none is given, the default `default`.
pub(crate) fn or_default(path: &Option<std::path::PathBuf>, default: &str) -> std::path::PathBuf {
    path.clone()
        .unwrap_or_else(|| std::path::PathBuf::from(default))
}

//! The pipeline: Algorithm 1, data sets, model training, planning and evaluation glue.
//!
//! This is the only library crate that touches the file system. Engines (`adl-sim`,
//! `adl-precond`, `adl-planner`) are pure; this crate reads scenes and data sets, runs the engines
//! and writes results atomically (write a temporary file, then rename).

pub mod algorithm1;
pub mod bars;
pub mod dataset;
pub mod domains;
pub mod evaluation;
pub mod feature_tasks;
pub mod fsutil;
pub mod gen_data;
pub mod own_data;
pub mod plan_tasks;
pub mod plot;
pub mod progress;
pub mod scenes;
pub mod sim_report;
pub mod slurm;
pub mod train;

//! The pipeline: Algorithm 1, data sets, model training, planning and evaluation glue.
//!
//! This is the only library crate that touches the file system. Engines (`adl-sim`,
//! `adl-precond`, `adl-planner`) are pure; this crate reads scenes and data sets, runs the engines
//! and writes results atomically (write a temporary file, then rename).

pub mod dataset;
pub mod fsutil;
pub mod plot;
pub mod scenes;
pub mod sim_report;
pub mod train;

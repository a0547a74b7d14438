//! adl-data: making and storing the data and the models.
//!
//! - [`algorithm1`]: Algorithm 1 of the paper, `GetTrainingData(m, n)`, generic over any
//!   [`adl_domain::Domain`];
//! - [`acquire`]: active Algorithm 1, the labels spent in batches where the model is least
//!   sure;
//! - [`gen_data`]: its resumable, shardable runner and [`gen_data::merge`], writing a data set;
//! - [`dataset`]: the data set format (pairs CSV, tasks, skills, manifest);
//! - [`slurm`]: the shard of a job-array task and the `sbatch` scripts of a sharded run;
//! - [`own_data`]: a lab's own CSV of outcomes read against a schema;
//! - [`patch`]: a trained model patched with such outcomes (a logit shift and slope);
//! - [`model`]: training the precondition model and the self-describing model directory
//!   (writing, loading, its metrics file), a file per job;
//! - [`fsutil`]: atomic writes of files and whole directories with ordinary permissions,
//!   readable errors;
//! - [`lock`]: one writer per output directory (an advisory lock naming its holder), and the
//!   clean-up of what a killed writer left.
//!
//! Every output file is written atomically (a temporary file, then a rename); finished work is
//! on disk before it is counted, so an interrupted job resumes without losing it. Progress is
//! reported through callbacks ([`adl_domain::Progress`], [`model::TrainEvent`]); nothing here
//! prints.

pub mod acquire;
pub mod algorithm1;
pub mod dataset;
pub mod fsutil;
pub mod gen_data;
pub mod lock;
pub mod model;
pub mod own_data;
pub mod patch;
pub mod slurm;

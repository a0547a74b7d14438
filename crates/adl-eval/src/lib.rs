//! adl-eval: using a precondition model.
//!
//! - [`tables`]: the success tables every plan is made from, skill by skill, and the problem
//!   made from them (each task's best library skill recorded, so plans name skills as
//!   [`adl_planner::SkillRef`]s);
//! - [`plan`]: the model fills the tables of a domain's tasks, and the policies plan them;
//! - [`features`]: tasks given by feature vectors (a lab's own): the task-list format and the one
//!   way it becomes tables;
//! - [`evaluation`]: plans built from the model executed in the domain (the paper's figures),
//!   with paired 95 % intervals, the oracle planned on measured rates, the CBA grid and the
//!   cost study; generic over [`adl_domain::Domain`];
//! - [`beliefs`]: success estimates that learn from outcomes, the model's predictions the prior;
//! - [`session`]: a planning session a robot drives step by step (`next`, `observe`), open loop
//!   or re-planning after every outcome;
//! - [`figure`]: a report's files (the chart as SVG and PNG, the points as CSV, the report as
//!   JSON);
//! - [`learning_curve`]: a model and ADL's figure cost against the labelled rollouts that
//!   trained it (rows paired with an oracle run, the CSV and the chart).
//!
//! Progress is reported through a callback ([`adl_domain::Progress`]); nothing here prints.

pub mod beliefs;
pub mod evaluation;
pub mod features;
pub mod figure;
pub mod learning_curve;
pub mod plan;
pub mod session;
pub mod tables;
#[cfg(test)]
mod testing;

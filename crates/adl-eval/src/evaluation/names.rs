//! Names for text: a policy's as the paper writes it, a cost setting's as a panel title.

use adl_planner::Costs;

use super::config::{ORACLE, ORACLE_FULL, REPLAN_FIXED};
use crate::session::{REPLAN, REPLAN_FREE_ORDER};

/// The paper's name of a policy, for legends and tables: `ADL`, `AD`, `CBA (θ=0.2)`, `ALM`.
pub fn display_name(policy: &str) -> String {
    match policy {
        "adl" => "ADL".to_string(),
        "ad" => "AD".to_string(),
        "alm" => "ALM".to_string(),
        "delegate" => "always delegate".to_string(),
        ORACLE => "ADL (oracle)".to_string(),
        ORACLE_FULL => "ADL (oracle, unscreened)".to_string(),
        REPLAN => "ADL (replan)".to_string(),
        REPLAN_FREE_ORDER => "ADL (replan, free order)".to_string(),
        REPLAN_FIXED => "ADL (replan, fixed estimates)".to_string(),
        "exact" => "exact".to_string(),
        "greedy" => "greedy".to_string(),
        "lagrange" => "Lagrange".to_string(),
        "adl-free-order" => "ADL (free order)".to_string(),
        "greedy-free-order" => "greedy (free order)".to_string(),
        "lagrange-free-order" => "Lagrange (free order)".to_string(),
        "exact-free-order" => "exact (free order)".to_string(),
        other => match other.strip_prefix("cba:") {
            Some(theta) => format!("CBA (θ={theta})"),
            None => match other.strip_prefix(super::config::QUANTILE_PREFIX) {
                Some(q) => format!("ADL (quantile {q})"),
                None => other.to_string(),
            },
        },
    }
}

/// A panel title for a cost setting: `rob 10, hum 100, fail 100, demo 200`.
pub fn costs_title(c: &Costs) -> String {
    format!(
        "rob {}, hum {}, fail {}, demo {}",
        c.rob, c.hum, c.fail, c.demo
    )
}

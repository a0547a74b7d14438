//! `adl outcomes`: flags in, `adl_commands::outcomes::outcomes` called, what it wrote printed.

use std::path::PathBuf;

use adl_commands::outcomes::OutcomesRequest;
use anyhow::Result;

use crate::flags::{DomainArg, per_domain};

/// Flags of `adl outcomes`.
#[derive(clap::Args)]
pub struct Args {
    /// The figure's domain
    #[command(flatten)]
    domain: DomainArg,
    /// The domain's directory of environment files
    #[arg(long, help = format!("The domain's directory of environment files {}", per_domain(|d| d.scenes.into())))]
    scenes: Option<PathBuf>,
    /// A figure's trace.json (`figure --out DIR` writes DIR/trace.json)
    #[arg(long)]
    trace: PathBuf,
    /// The policy whose acts are taken
    #[arg(long, default_value = "adl")]
    policy: String,
    /// At most this many outcomes, the first in session order: each sequence in turn at one
    /// level, the level rotating from round to round, so the first outcomes come from as many
    /// sequences as there are [default: all]
    #[arg(long)]
    limit: Option<usize>,
    /// The CSV to write (columns train_<f>, test_<f>, skill_<name>, success, train_task,
    /// test_task: what `train --base MODEL --pairs` reads)
    #[arg(long)]
    out: PathBuf,
}

/// Run `adl outcomes`.
pub fn run(args: Args) -> Result<()> {
    let r = adl_commands::outcomes::outcomes(&OutcomesRequest {
        domain: args.domain.name,
        scenes: args.scenes,
        trace: args.trace,
        policy: args.policy,
        limit: args.limit,
        out: args.out.clone(),
    })?;
    println!(
        "{} outcomes ({} successes) of {} skills from {} sequences ({} acts in the trace)",
        r.rows, r.successes, r.skills, r.sequences, r.available
    );
    println!("wrote {}", args.out.display());
    Ok(())
}

//! `adl gen-data`: placeholder.

/// Arguments.
#[derive(clap::Args)]
pub struct Args {}
#[derive(clap::Args)]
pub struct MergeArgs {}

/// Placeholder.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("not built yet")
}

/// Placeholder.
pub fn merge(_args: MergeArgs) -> anyhow::Result<()> {
    anyhow::bail!("not built yet")
}

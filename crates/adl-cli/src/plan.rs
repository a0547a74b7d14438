//! `adl plan`: placeholder.

/// Arguments.
#[derive(clap::Args)]
pub struct Args {}
#[derive(clap::Args)]
pub struct BenchArgs {}

/// Placeholder.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("not built yet")
}

/// Placeholder.
pub fn bench(_args: BenchArgs) -> anyhow::Result<()> {
    anyhow::bail!("not built yet")
}

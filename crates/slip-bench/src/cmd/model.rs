//! `slip-bench model`: URDF inspection (filled in with the `magneto-model` crate).

use clap::Args;

/// Arguments of `slip-bench model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Path to the URDF file.
    #[arg(long)]
    pub urdf: std::path::PathBuf,
}

/// Runs the subcommand.
pub fn run(args: &ModelArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "`slip-bench model` is not implemented yet (requested for {})",
        args.urdf.display()
    )
}

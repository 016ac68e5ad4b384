//! `slip-bench plan`: one climbing step (filled in with the `centroidal-planner` crate).

use clap::Args;

/// Arguments of `slip-bench plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Path to the step description (JSON, see `docs/step-input.md`).
    #[arg(long)]
    pub input: std::path::PathBuf,
}

/// Runs the subcommand.
pub fn run(args: &PlanArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "`slip-bench plan` is not implemented yet (requested for {})",
        args.input.display()
    )
}

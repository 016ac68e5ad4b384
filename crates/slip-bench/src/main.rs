//! `slip-bench`: the command-line front end of the `climb` workspace.
//!
//! Subcommands:
//! - `status`: what the bench can run today, crate by crate;
//! - `model`: inspect a URDF model and dump reference quantities as JSON;
//! - `plan`: solve one climbing step with the centroidal planner;
//! - `steps`: write the paper's step problems from the simulator's settled state;
//! - `table3`: the paper's Table 3 (planner computation time) and Figure 5.
#![warn(missing_docs)]

use clap::{Parser, Subcommand};

mod cmd;

/// Benchmark and scenario runner for legged climbing robots with magnetic feet.
#[derive(Debug, Parser)]
#[command(name = "slip-bench", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print what the bench can run today.
    Status,
    /// Inspect a URDF model: summary, or random-state reference data as JSON.
    Model(cmd::model::ModelArgs),
    /// Solve one climbing step (section 3 of the paper) from a JSON step description.
    Plan(cmd::plan::PlanArgs),
    /// Write the paper's step problems (section 6.1) from the state the robot settles into in
    /// the simulator.
    Steps(cmd::steps::StepsArgs),
    /// Time the planner against the direct-transcription baseline on the paper's eight steps
    /// (Table 3) and draw Figure 5.
    Table3(cmd::table3::Table3Args),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Status => cmd::status::run(),
        Command::Model(args) => cmd::model::run(&args),
        Command::Plan(args) => cmd::plan::run(&args),
        Command::Steps(args) => cmd::steps::run(&args),
        Command::Table3(args) => cmd::table3::run(&args),
    }
}

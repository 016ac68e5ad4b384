//! `slip-bench`: the command-line front end of the `climb` workspace.
//!
//! Subcommands:
//! - `status`: what the bench can run today, crate by crate;
//! - `model`: inspect a URDF model and dump reference quantities as JSON;
//! - `plan`: solve one climbing step with the centroidal planner;
//! - `steps`: write the paper's step problems from the simulator's settled state;
//! - `table3`: the paper's Table 3 (planner computation time) and Figure 5;
//! - `climb`, `estimate`, `weights`: closed-loop climbing runs (Figures 8, 6, 7);
//! - `sweep`: the robustness map over the poor foot's true contact (on all cores or in shards);
//! - `all`: every study above with one index report.
#![warn(missing_docs)]

use clap::{Parser, Subcommand};

mod climb;
mod cmd;
mod replay;
mod sweep;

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
    /// Closed-loop climbing runs of the paper's controllers (section 6.4, Figure 8).
    Climb(cmd::climb::ClimbCmd),
    /// The estimation of one slip of the poor foot (section 6.2, Figure 6).
    Estimate(cmd::climb::ClimbArgs),
    /// Weight adaptation on the slipping foot (section 6.3, Figure 7).
    Weights(cmd::climb::ClimbArgs),
    /// A self-contained 3-D replay of a run directory in the browser (one HTML file).
    Replay(cmd::replay::ReplayArgs),
    /// Robustness map over the poor foot's true mu and f_m, every controller (`sweep merge`
    /// joins the shards of a cluster run).
    Sweep(cmd::sweep::SweepArgs),
    /// Every study (table3; climb, estimate, weights per shipped scenario; a quick sweep) with
    /// one report.md index.
    All(cmd::all::AllArgs),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Status => cmd::status::run(),
        Command::Model(args) => cmd::model::run(&args),
        Command::Plan(args) => cmd::plan::run(&args),
        Command::Steps(args) => cmd::steps::run(&args),
        Command::Table3(args) => cmd::table3::run(&args),
        Command::Climb(c) => {
            cmd::climb::run_study_with(&c.args, cmd::climb::Study::Climb, c.replay)
        }
        Command::Estimate(args) => cmd::climb::run_study(&args, cmd::climb::Study::Estimate),
        Command::Weights(args) => cmd::climb::run_study(&args, cmd::climb::Study::Weights),
        Command::Replay(args) => cmd::replay::run(&args),
        Command::Sweep(args) => cmd::sweep::run(&args),
        Command::All(args) => cmd::all::run(&args),
    }
}

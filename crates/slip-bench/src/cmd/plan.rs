//! `slip-bench plan`: one climbing step with the centroidal planner (section 3 of the paper).
//!
//! Reads a step description (JSON, `docs/step-input.md`), plans it, and writes the plan as
//! JSON (`--json OUT`, or stdout) plus a one-screen summary.

use std::path::PathBuf;

use anyhow::Context;
use centroidal_planner::{Phase, PlanOutput, PlanStatus, Planner, PlannerSettings, StepProblem};
use clap::{Args, ValueEnum};

/// Which variant of the planner to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Variant {
    /// The paper's method (exact swing bounds, 70 rows for four feet, corrected moment arm).
    Paper,
    /// The authors' implementation (three swing samples, printed moment arm, alpha <= 1.2).
    Authors,
}

/// Arguments of `slip-bench plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Path to the step description (JSON, see `docs/step-input.md`).
    #[arg(long)]
    pub input: PathBuf,
    /// Write the plan as JSON to this file (default: JSON on stdout).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Planner variant.
    #[arg(long, value_enum, default_value_t = Variant::Paper)]
    pub variant: Variant,
}

/// Runs the subcommand.
pub fn run(args: &PlanArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.input)
        .with_context(|| format!("reading {}", args.input.display()))?;
    let problem =
        StepProblem::from_json(&text).with_context(|| format!("in {}", args.input.display()))?;
    let settings = match args.variant {
        Variant::Paper => PlannerSettings::default(),
        Variant::Authors => PlannerSettings::authors(),
    };
    let mut planner = Planner::new(settings)?;
    let status = planner.plan(&problem)?;
    let out = PlanOutput::new(&planner, &problem);
    let json = out.to_json();
    match &args.json {
        Some(path) => {
            std::fs::write(path, json + "\n")
                .with_context(|| format!("writing {}", path.display()))?;
            print_summary(&planner, &problem, status);
        }
        None => println!("{json}"),
    }
    Ok(())
}

fn print_summary(planner: &Planner, problem: &StepProblem, status: PlanStatus) {
    let plan = planner.climb_plan();
    let swing = &problem.feet[problem.swing_foot].name;
    match status {
        PlanStatus::Solved => println!("step {swing}: solved"),
        PlanStatus::Infeasible(inf) => println!(
            "step {swing}: INFEASIBLE, worst violation {:.3} N at foot {} in {}",
            inf.violation, problem.feet[inf.foot].name, inf.phase
        ),
    }
    let d = plan.d();
    println!(
        "  gamma {:.4}  alpha {:.4} m/s^2  beta {:.4} m/s^2  d [{:.4}, {:.4}, {:.4}]  ({} rows)",
        plan.gamma(),
        plan.alpha(),
        plan.beta(),
        d[0],
        d[1],
        d[2],
        planner.constraints().d_x.len()
    );
    println!("  friction margins (N)   pre-swing      swing  post-swing");
    let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    for (i, f) in problem.feet.iter().enumerate() {
        println!(
            "  {:<20} {:>10} {:>10} {:>11}",
            f.name,
            fmt(plan.margin(i, Phase::PreSwing)),
            fmt(plan.margin(i, Phase::Swing)),
            fmt(plan.margin(i, Phase::PostSwing))
        );
    }
}

//! A tour of `centroidal-planner` through its public API and re-exports only: read a step file
//! (`docs/step-input.md`), plan the step (section 3 of the paper), then read the plan: status,
//! `alpha`, `beta`, `d`, the CoM at a few times, the contact forces and the friction margins
//! of every foot and phase.
//!
//! Run: `cargo run -p centroidal-planner --example plan_step [-- STEP.json]` (default: the
//! paper's flat-slope step of the right-bottom foot, `assets/steps/flat_slope_BR.json`).
//! `tests/examples.rs` runs it and checks what it prints.

use centroidal_planner::{Phase, PlanStatus, Planner, PlannerSettings, StepProblem};
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/steps/flat_slope_BR.json"
        )
        .to_owned()
    });
    run(&path, &mut std::io::stdout().lock())
}

/// Plans the step file at `path`, printing `key: value` lines to `out`.
pub fn run(path: &str, out: &mut dyn Write) -> Result<(), Box<dyn std::error::Error>> {
    // A missing file or a bad key is an error naming it.
    let problem = StepProblem::from_file(path)?;
    let swing = &problem.feet[problem.swing_foot].name;
    writeln!(out, "feet: {}", problem.feet.len())?;
    writeln!(out, "swing foot: {swing}")?;
    // Settings are validated once; the planner allocates here, never in `plan`.
    let mut planner = Planner::new(PlannerSettings::default())?;
    let status = planner.plan(&problem)?;
    writeln!(
        out,
        "status: {}",
        match status {
            PlanStatus::Solved => "solved",
            PlanStatus::Infeasible(_) => "infeasible",
        }
    )?;
    let plan = planner.climb_plan();
    let d = plan.d();
    writeln!(out, "alpha: {:.6} m/s^2", plan.alpha())?;
    writeln!(out, "beta: {:.6} m/s^2", plan.beta())?;
    writeln!(out, "gamma: {:.6}", plan.gamma())?;
    writeln!(out, "d: {:.6} {:.6} {:.6}", d.x, d.y, d.z)?;
    // The CoM trajectory: position, velocity, acceleration in W at any time.
    let end = plan.end_time();
    writeln!(out, "end time: {end:.6} s")?;
    for t in [0.0, 0.5 * end, end] {
        let (p, v, a) = plan.com(t);
        writeln!(
            out,
            "com at {t:.4} s: p {:.6} {:.6} {:.6} v {:.6} {:.6} {:.6} a {:.6} {:.6} {:.6} phase {}",
            p.x,
            p.y,
            p.z,
            v.x,
            v.y,
            v.z,
            a.x,
            a.y,
            a.z,
            plan.phase_at(t).name()
        )?;
    }
    writeln!(
        out,
        "com goal: {:.6} {:.6} {:.6}",
        problem.com_goal.x, problem.com_goal.y, problem.com_goal.z
    )?;
    // Contact forces (in each foot's contact frame C) and exact friction margins (N, > 0 is
    // inside the pyramid; none when the foot is not in contact in the phase).
    let mid_swing = plan.piece_start(Phase::Swing) + 0.5 * problem.durations.t2;
    for (k, foot) in problem.feet.iter().enumerate() {
        let f = plan
            .contact_force(mid_swing, k)
            .map_or("none".to_owned(), |f| {
                format!("{:.3} {:.3} {:.3}", f.x, f.y, f.z)
            });
        let m = |phase| {
            plan.margin(k, phase)
                .map_or("none".to_owned(), |m| format!("{m:.4}"))
        };
        writeln!(
            out,
            "foot {}: force mid-swing {f}; margins {} {} {}",
            foot.name,
            m(Phase::PreSwing),
            m(Phase::Swing),
            m(Phase::PostSwing)
        )?;
    }
    Ok(())
}

//! `slip-bench status`: what the bench can run today.

/// Prints the status of each layer of the pipeline.
pub fn run() -> anyhow::Result<()> {
    let rows = [
        (
            "climb-core",
            "spatial algebra, splines, friction cones, QP layer",
        ),
        ("magneto-model", "URDF model and rigid-body algorithms"),
        (
            "centroidal-planner",
            "one-step CoM trajectory optimisation (section 3, 4.2)",
        ),
        (
            "contact-estimator",
            "slip detection and friction/adhesion estimation (4.1, 5.1)",
        ),
        ("wbc-qp", "whole-body controller (2.2, 5) - not started"),
        (
            "climb-sim",
            "rigid-body simulator with Coulomb friction and magnets",
        ),
        (
            "slip-bench",
            "section 6 reproduction - subcommands: status, model, plan, steps, table3",
        ),
    ];
    println!("climb pipeline status");
    for (name, what) in rows {
        println!("  {name:<20} {what}");
    }
    Ok(())
}

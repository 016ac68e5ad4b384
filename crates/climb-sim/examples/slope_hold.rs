//! A tour of `climb-sim` through its public API and re-exports only: Magneto on the paper's
//! 1 rad slope, magnets on, every actuated joint held by a PD controller for one second, then
//! the drift of each foot (how far its pad centre moved in the second half second, after the
//! pads settled, and since the start) and its contact state.
//! Then the same hold with a weak foot (AR: `mu = 0.05`, magnet 5 N), which slides.
//!
//! Run: `cargo run --release -p climb-sim --example slope_hold [-- STEPS]` (default 1000 steps
//! of 1 ms). `tests/examples.rs` runs it and checks what it prints.

use climb_sim::magneto_model::{Model, RobotSpec};
use climb_sim::{Scene, SimSettings, Simulator};
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(1000);
    run(steps, &mut std::io::stdout().lock())
}

/// Holds Magneto on the slope for `steps` steps, twice (nominal feet, then a weak AR foot),
/// printing `key: value` lines to `out`.
pub fn run(steps: usize, out: &mut dyn Write) -> Result<(), Box<dyn std::error::Error>> {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(urdf)?;
    let spec = RobotSpec::magneto(&model)?;
    for (case, weak_ar) in [("nominal", false), ("weak AR", true)] {
        // The slope scene seats the feet on the panel (its initial state) with magnets on.
        let scene = Scene::try_from_spec(Scene::slope())?;
        let mut sim = Simulator::new(model.clone(), spec.clone(), scene, SimSettings::default())?;
        let ar = sim.foot_index("AR")?;
        if weak_ar {
            sim.set_foot_params(ar, 0.05, 5.0)?;
        }
        // The state is valid right after `new`: foot poses and contact flags.
        let start: Vec<_> = (0..sim.spec().feet.len())
            .map(|k| sim.foot_pose(k).translation)
            .collect();
        let in_contact = sim.sensors().feet.iter().filter(|f| f.in_contact).count();
        writeln!(out, "{case}: feet in contact at t = 0: {in_contact}")?;
        let mut hold = sim.pd_hold_here(20.0, 3.0);
        // First half: the pads settle flat on the panel (the passive gimbals turn them).
        for _ in 0..steps / 2 {
            sim.step_with(&mut hold)?;
        }
        let settled: Vec<_> = (0..start.len())
            .map(|k| sim.foot_pose(k).translation)
            .collect();
        for _ in steps / 2..steps {
            sim.step_with(&mut hold)?;
        }
        writeln!(out, "{case}: time: {:.3} s", sim.time())?;
        for (k, foot) in sim.spec().feet.iter().enumerate() {
            let p = sim.foot_pose(k).translation;
            let s = &sim.sensors().feet[k];
            writeln!(
                out,
                "{case}: foot {}: drift {:.3e} m, since t = 0 {:.3e} m, in contact {}, slip speed {:.3e} m/s",
                foot.name,
                (p - settled[k]).norm(),
                (p - start[k]).norm(),
                s.in_contact,
                s.slip_velocity_C.norm()
            )?;
        }
    }
    Ok(())
}

//! Magneto stands on the 1 rad slope under the WBC (issue: "Standing").
//!
//! The scene's initial state is not an equilibrium: the seated pads and the gimbals jolt in the
//! first ticks (the same happens under a plain joint PD hold, whose CoM then drifts 4 mm in
//! 0.3 s). The controller first settles that transient for 0.5 s; the 5 s hold is measured from
//! there.

mod common;

use climb_sim::Scene;
use common::{WbcDriver, com_of, sim};
use wbc_qp::TickStatus;

#[test]
fn stands_on_the_slope_for_five_seconds() {
    let mut sim = sim(Scene::slope());
    // The paper's contact values; the scene's default feet are mu 0.5, f_m 70 N.
    let mut driver = WbcDriver::new(&sim, common::settings(), 0.5, 70.0);
    driver.keep_report = true;
    let reference = driver.refs.com.position;
    for _ in 0..500 {
        sim.step_with(&mut driver).unwrap();
    }
    let c0 = com_of(&sim);
    let mut max_dev: f64 = 0.0;
    let mut max_tau: f64 = 0.0;
    let mut max_res: f64 = 0.0;
    for _ in 0..5000 {
        sim.step_with(&mut driver).unwrap();
        max_dev = max_dev.max((com_of(&sim) - c0).norm());
        max_tau = max_tau.max(sim.command().tau.amax());
        let rep = driver.last.as_ref().unwrap();
        assert_eq!(rep.status, TickStatus::Solved, "tick at t = {}", sim.time());
        max_res = max_res.max(rep.dynamics_residual);
    }
    let tracking = (com_of(&sim) - reference).norm();
    println!(
        "max CoM deviation {max_dev:.3e} m, final tracking error {tracking:.3e} m, max |tau| {max_tau:.3} N m, residual {max_res:.2e}"
    );
    assert!(max_dev < 1e-3, "CoM moved {max_dev} m");
    assert!(tracking < 1e-4, "CoM is {tracking} m from its reference");
    assert!(max_tau <= 5.0 + 1e-12);
    assert!(max_res < 1e-8, "dynamics residual {max_res}");
    assert_eq!(driver.fallbacks, 0);
}

//! Magneto stands on the 1 rad slope under the WBC (issue: "Standing").

mod common;

use climb_sim::Scene;
use common::{WbcDriver, com_of, sim};
use wbc_qp::{TickStatus, WbcSettings};

#[test]
fn stands_on_the_slope_for_five_seconds() {
    let mut sim = sim(Scene::slope());
    // The paper's contact values; the scene's default feet are mu 0.5, f_m 70 N.
    let mut driver = WbcDriver::new(&sim, common::settings(), 0.5, 70.0);
    driver.keep_report = true;
    let c0 = com_of(&sim);
    let mut max_dev: f64 = 0.0;
    let mut max_tau: f64 = 0.0;
    let mut max_res: f64 = 0.0;
    for _ in 0..5000 {
        sim.step_with(&mut driver).unwrap();
        let d = (com_of(&sim) - c0).norm();
        if sim.steps() % 250 == 0 {
            println!("t {:.3} dev {:.3e} {:?}", sim.time(), d, (com_of(&sim) - c0).as_slice());
        }
        max_dev = max_dev.max(d);
        max_tau = max_tau.max(sim.command().tau.amax());
        let rep = driver.last.as_ref().unwrap();
        assert_eq!(rep.status, TickStatus::Solved, "tick at t = {}", sim.time());
        max_res = max_res.max(rep.dynamics_residual);
    }
    println!("max CoM deviation {max_dev:.3e} m, max |tau| {max_tau:.3} N m, residual {max_res:.2e}");
    assert!(max_dev < 1e-3, "CoM moved {max_dev} m");
    assert!(max_tau <= 5.0 + 1e-12);
    assert!(max_res < 1e-8, "dynamics residual {max_res}");
    assert_eq!(driver.fallbacks, 0);
}

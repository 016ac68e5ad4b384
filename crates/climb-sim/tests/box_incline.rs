//! A box on an incline and under a ceiling: Coulomb stick/slide, the magnet's threshold shift
//! and the overhang (issue 6, "Tests").

mod common;

use climb_sim::Scene;
use common::{base_p, box_sim, run_passive};
use nalgebra::{UnitQuaternion, Vector3};

const G: f64 = 9.81;

fn incline_rot(theta: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), theta)
}

/// Down-slope acceleration measured between 0.2 s and 0.7 s, m/s^2, and the creep speed.
fn slide(theta: f64, mu: f64, f_m: f64) -> (f64, f64) {
    let mut sim = box_sim(Scene::incline(theta, 2.0), incline_rot(theta), mu, f_m);
    let down = Vector3::new(theta.cos(), 0.0, -theta.sin());
    run_passive(&mut sim, 200);
    let p0 = base_p(&sim);
    run_passive(&mut sim, 250);
    let p1 = base_p(&sim);
    run_passive(&mut sim, 250);
    let p2 = base_p(&sim);
    // Constant acceleration: a = (x2 - 2 x1 + x0) / T^2 with T = 0.25 s.
    let x0 = down.dot(&p0);
    let x1 = down.dot(&p1);
    let x2 = down.dot(&p2);
    let a = (x2 - 2.0 * x1 + x0) / 0.0625;
    let creep = (x2 - x0).abs() / 0.5;
    // A sticking pad does not rock either.
    if creep < 1e-5 {
        let w = sim.v().fixed_rows::<3>(3).norm();
        assert!(w < 1e-6, "seated pad rotates at {w} rad/s");
    }
    // Stays on the surface.
    let n = Vector3::new(theta.sin(), 0.0, theta.cos());
    assert!(
        (n.dot(&p2) - 0.1).abs() < 1e-4,
        "left the surface: {}",
        n.dot(&p2)
    );
    (a, creep)
}

#[test]
fn box_sticks_below_the_friction_angle_without_creep() {
    let (theta, mu): (f64, f64) = (0.3, 0.5);
    assert!(theta.tan() < mu);
    let (_, creep) = slide(theta, mu, 0.0);
    // Issue: a pad strictly inside the cone creeps < 0.01 mm/s.
    assert!(creep < 1e-5, "creep {creep} m/s");
}

#[test]
fn box_slides_with_coulomb_acceleration() {
    for (theta, mu) in [(0.6, 0.3), (0.8, 0.5), (1.0, 0.2)] {
        let (a, _) = slide(theta, mu, 0.0);
        let expected = G * (f64::sin(theta) - mu * f64::cos(theta));
        assert!(
            (a - expected).abs() < 0.01 * expected,
            "theta {theta} mu {mu}: a = {a}, expected {expected}"
        );
    }
}

#[test]
fn magnet_moves_the_stick_slide_threshold() {
    let (theta, mu, m) = (0.6, 0.3, 1.0);
    // m g sin = mu (m g cos + f_m).
    let threshold = m * G * f64::sin(theta) / mu - m * G * f64::cos(theta);
    let (_, creep) = slide(theta, mu, threshold * 1.05);
    assert!(creep < 1e-5, "above threshold must stick, creep {creep}");
    let f_m = threshold * 0.8;
    let (a, _) = slide(theta, mu, f_m);
    let expected = G * f64::sin(theta) - mu * (G * f64::cos(theta) + f_m / m);
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "a = {a}, expected {expected}"
    );
}

#[test]
fn overhang_holds_with_a_strong_magnet_and_drops_with_a_weak_one() {
    // Ceiling at z = 1, normal -z; the box hangs below it, pad facing up.
    let flip = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let mut strong = box_sim(Scene::ceiling(1.0, 1.0), flip, 0.5, 1.2 * G);
    let z0 = base_p(&strong).z;
    run_passive(&mut strong, 1000);
    assert!((base_p(&strong).z - z0).abs() < 1e-6, "strong magnet holds");
    let pull = strong.sensors().feet[0].magnet_pull;
    assert!((pull - 1.2 * G).abs() < 1e-9);
    // Net reaction at the sensor: contact (push down, + along z_C) minus magnet pull: -m g.
    let fz = strong.sensors().feet[0].wrench_F.linear.z;
    assert!((fz + G).abs() < 1e-6, "F/T normal {fz}");
    let mut weak = box_sim(Scene::ceiling(1.0, 1.0), flip, 0.5, 0.8 * G);
    run_passive(&mut weak, 300);
    assert!(base_p(&weak).z < z0 - 0.05, "weak magnet drops the box");
}

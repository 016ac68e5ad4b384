//! Sticking pads under a fast body motion: the contact rows at the step's midpoint
//! configuration (`SimSettings::midpoint_contacts`) make the pads' drift second order in the
//! time step; the plain velocity-level rows drift first order (`dt^2/2 Jdot v` per step).

use climb_sim::magneto_model::{Model, RobotSpec};
use climb_sim::{Scene, SimSettings, Simulator};

/// Magneto on the slope with every pad held by friction (`mu` 3, 300 N magnets), the actuated
/// joints on a PD hold whose coxa targets swing in phase (the body yaws on its pads at up to
/// about 1.1 rad/s): the largest pad displacement over 1 s after a 0.5 s settle (m), and the
/// largest sensed pad-centre speed (m/s).
fn yaw_on_stuck_pads(dt: f64, midpoint_contacts: bool) -> (f64, f64) {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
    let model = Model::from_urdf_file(urdf).unwrap();
    let spec = RobotSpec::magneto(&model).unwrap();
    let scene = Scene::try_from_spec(Scene::slope()).unwrap();
    let settings = SimSettings {
        dt,
        midpoint_contacts,
        ..SimSettings::default()
    };
    let mut sim = Simulator::new(model, spec, scene, settings).unwrap();
    let nf = sim.spec().feet.len();
    for k in 0..nf {
        sim.set_foot_params(k, 3.0, 300.0).unwrap();
    }
    let mut hold = sim.pd_hold_here(20.0, 3.0);
    let q0 = hold.q_des.clone();
    for _ in 0..(0.5 / dt).round() as usize {
        sim.step_with(&mut hold).unwrap();
    }
    let start: Vec<_> = (0..nf).map(|k| sim.foot_pose(k).translation).collect();
    let mut sensed = 0.0f64;
    for i in 0..(1.0 / dt).round() as usize {
        let phase = 2.0 * std::f64::consts::PI * 2.0 * i as f64 * dt;
        for leg in 0..nf {
            hold.q_des[3 * leg] = q0[3 * leg] + 0.4 * phase.sin();
        }
        sim.step_with(&mut hold).unwrap();
        for f in &sim.sensors().feet {
            assert!(f.in_contact);
            sensed = sensed.max(f.slip_velocity_C.norm());
        }
    }
    let drift = (0..nf)
        .map(|k| (sim.foot_pose(k).translation - start[k]).norm())
        .fold(0.0, f64::max);
    (drift, sensed)
}

#[test]
fn stuck_pads_drift_second_order_in_the_time_step() {
    let (d1, s1) = yaw_on_stuck_pads(1e-3, true);
    let (d2, s2) = yaw_on_stuck_pads(5e-4, true);
    let (e1, r1) = yaw_on_stuck_pads(1e-3, false);
    let (e2, _) = yaw_on_stuck_pads(5e-4, false);
    println!(
        "midpoint rows: drift {:.3} / {:.3} um, sensed {:.3} / {:.3} mm/s; start rows: drift {:.1} / {:.1} um, sensed {:.3} mm/s",
        d1 * 1e6,
        d2 * 1e6,
        s1 * 1e3,
        s2 * 1e3,
        e1 * 1e6,
        e2 * 1e6,
        r1 * 1e3
    );
    // The plain rows: first order (measured 84 and 42 um).
    assert!(e1 > 20e-6, "start rows drift {e1}");
    assert!((e1 / e2 - 2.0).abs() < 0.3, "start rows order {}", e1 / e2);
    // The midpoint rows: a thousandth of that (measured 0.04 um), and at least second order.
    assert!(d1 < 1e-3 * e1, "midpoint rows drift {d1} against {e1}");
    assert!(d1 / d2 > 3.0, "midpoint rows order {}", d1 / d2);
    // The sensed speed `J(q+) v+` is `dt/2 Jdot v`: half the plain rows' `dt Jdot v`, first
    // order.
    assert!((s1 / r1 - 0.5).abs() < 0.05, "sensed ratio {}", s1 / r1);
    assert!((s1 / s2 - 2.0).abs() < 0.2, "sensed order {}", s1 / s2);
}

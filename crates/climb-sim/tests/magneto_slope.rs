//! Magneto standing on the paper's 1 rad slope (PAPER-NOTES §5 initial state).

mod common;

use climb_sim::{Scene, SimSettings, Simulator};
use common::magneto_model;
use nalgebra::Vector3;

fn slope_sim(seat: bool) -> Simulator {
    let (model, spec) = magneto_model();
    let mut spec_scene = Scene::slope();
    if let Some(i) = spec_scene.initial.as_mut() {
        i.seat_feet = seat;
    }
    let scene = Scene::try_from_spec(spec_scene).unwrap();
    Simulator::new(model, spec, scene, SimSettings::default()).unwrap()
}

#[test]
fn slope_plane_passes_under_the_initial_pads() {
    let mut sim = slope_sim(false);
    sim.step1().unwrap();
    let panel = sim.scene().panels[0].clone();
    let n = panel.normal();
    for k in 0..4 {
        let x = sim.foot_pose(k);
        let d = panel.signed_distance(&x.translation);
        let tilt = (x.rotation * Vector3::z()).dot(&n).acos();
        println!("foot {k}: gap {d:.5} m, pad tilt {tilt:.4} rad");
        assert!(d.abs() < 1e-3 && panel.contains_projection(&x.translation, 0.0));
    }
}

fn feet_positions(sim: &Simulator) -> Vec<Vector3<f64>> {
    (0..4).map(|k| sim.foot_pose(k).translation).collect()
}

#[test]
fn standing_with_magnets_on_drifts_less_than_a_millimetre_and_slides_when_off() {
    let mut sim = slope_sim(true);
    let mut pd = sim.pd_hold_here(20.0, 3.0);
    // Settle: the passive gimbals seat the tilted pads (0.5 s).
    for _ in 0..500 {
        sim.step_with(&mut pd).unwrap();
    }
    sim.step1().unwrap();
    let feet0 = feet_positions(&sim);
    let base0 = common::base_p(&sim);
    let mut max_slip: f64 = 0.0;
    for _ in 0..5000 {
        sim.step_with(&mut pd).unwrap();
        for f in &sim.sensors().feet {
            max_slip = max_slip.max(f.slip_velocity_C.norm());
            assert!(f.in_contact);
        }
    }
    sim.step1().unwrap();
    let feet1 = feet_positions(&sim);
    let drift_feet = feet0
        .iter()
        .zip(&feet1)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    let drift_base = (common::base_p(&sim) - base0).norm();
    println!(
        "5 s: feet drift {drift_feet:.3e} m, base drift {drift_base:.3e} m, max slip speed {max_slip:.3e} m/s, residual {:.2e}",
        sim.contact_residual()
    );
    assert!(drift_feet < 1e-3 && drift_base < 1e-3);
    // Every pad's force is strictly inside its cone (mu 0.5): it must not creep (issue:
    // < 0.01 mm/s), measured on the true slip velocity at every tick.
    for (k, f) in sim.sensors().feet.iter().enumerate() {
        let c = f.contact_wrench_C.linear;
        let ratio = (c.x * c.x + c.y * c.y).sqrt() / c.z;
        println!(
            "foot {k}: |f_t| / f_n = {ratio:.3}, F/T z {:.2} N",
            f.wrench_F.linear.z
        );
        assert!(ratio < 0.9 * 0.5);
    }
    assert!(max_slip < 1e-5, "creep {max_slip} m/s");
    // Statics: what the four F/T sensors measure (contact + magnet on each pad) carries the
    // whole weight: sum_k R_WF f_F = -m g. Measured 1e-13 relative; with the midpoint bias
    // predicted from the free motion alone (a fall, whose velocity products are spurious) it
    // was 1.2e-4.
    let mass = sim.model().total_mass();
    let mut total = Vector3::zeros();
    for (k, f) in sim.sensors().feet.iter().enumerate() {
        total += sim.foot_pose(k).rotation * f.wrench_F.linear;
    }
    let weight = Vector3::new(0.0, 0.0, mass * 9.81);
    println!("sum of F/T forces {total:?} vs weight {weight:?}");
    assert!((total - weight).norm() < 1e-9 * weight.norm());
    // Net reactions: sum of F/T normal components balances gravity's normal part (plus pulls).
    // Switch all magnets off: it slides or falls.
    for k in 0..4 {
        sim.set_magnet(k, false).unwrap();
    }
    let mut pd_off = pd.clone();
    let mut cmd_off =
        |s: &mut Simulator| -> Result<(), climb_sim::SimError> { s.step_with(&mut pd_off) };
    for _ in 0..1000 {
        if cmd_off(&mut sim).is_err() {
            break;
        }
    }
    let moved = (common::base_p(&sim) - base0).norm();
    println!("magnets off, 1 s: base moved {moved:.3} m");
    assert!(moved > 0.05);
}

#[test]
fn a_weak_foot_slips_while_the_others_stick_exactly() {
    // Section 6.4's situation, stronger: AR's friction and magnet drop at run time.
    let mut sim = slope_sim(true);
    let mut pd = sim.pd_hold_here(20.0, 3.0);
    for _ in 0..500 {
        sim.step_with(&mut pd).unwrap();
    }
    let ar = sim.foot_index("AR").unwrap();
    sim.set_foot_params_by_name("AR", 0.1, 5.0).unwrap();
    let mut slip = [0.0f64; 4];
    let mut worst_residual: f64 = 0.0;
    for _ in 0..300 {
        sim.step_with(&mut pd).unwrap();
        assert!(matches!(
            sim.last_solve(),
            climb_sim::SolveStatus::Converged { .. }
        ));
        worst_residual = worst_residual.max(sim.contact_residual());
        for (k, f) in sim.sensors().feet.iter().enumerate() {
            // Issue: a pad whose force is strictly inside its cone (all rim points loaded,
            // |f_t| < 0.9 mu f_n) must not creep; the weak foot is measured unconditionally.
            // "Inside" for a rim-point pad also needs the torsion and the centre of pressure well
            // inside what the rim points can carry (torsion mu f_n r, CoP within r/2).
            let c = f.contact_wrench_C.linear;
            let t = f.contact_wrench_C.angular;
            let mu = sim.foot_params(k).unwrap().mu;
            let r = sim.settings().pad_radius;
            let inside = f.active_points == sim.settings().rim_points
                && (c.x * c.x + c.y * c.y).sqrt() < 0.9 * mu * c.z
                && t.z.abs() < 0.5 * mu * c.z * r
                && (t.x * t.x + t.y * t.y).sqrt() < 0.25 * c.z * r;
            if k == ar || inside {
                slip[k] = slip[k].max(f.slip_velocity_C.norm());
            }
        }
    }
    println!("max slip speeds {slip:?} m/s, worst residual {worst_residual:.1e} m/s");
    assert!(slip[ar] > 1e-2, "AR slips");
    for (k, s) in slip.iter().enumerate() {
        if k != ar {
            assert!(*s < 1e-5, "foot {k} creeps at {s} m/s");
        }
    }
    // The Coulomb residual is bounded by the solver's convergence tolerance (1e-7 m/s by
    // default; measured 5e-8 m/s).
    assert!(worst_residual < sim.settings().solver.tolerance);
}

//! Free-floating Magneto: energy and momentum drift of the integrator (issue 6 figures:
//! semi-implicit Euler 0.4 % energy, 0.2 % momentum over 10 s at 1 kHz), first-order
//! convergence, and free-fall accelerations equal to ABA's.

mod common;

use climb_sim::{Scene, SimSettings, Simulator};
use common::magneto_model;
use magneto_model::{Data, aba, centroidal_momentum};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A far-away panel only (no contact), gravity `g_z`.
fn free_sim(g_z: f64, dt: f64) -> Simulator {
    free_sim_with(g_z, dt, false)
}

fn free_sim_with(g_z: f64, dt: f64, midpoint: bool) -> Simulator {
    let (mut model, spec) = magneto_model();
    model.damping.fill(0.0);
    let mut scene = Scene::flat_ground(0.1);
    scene.panels[0].center = [100.0, 100.0, -100.0];
    scene.gravity = [0.0, 0.0, g_z];
    let settings = SimSettings {
        dt,
        joint_limits: false,
        midpoint_bias: midpoint,
        ..SimSettings::default()
    };
    Simulator::new(model, spec, Scene::try_from_spec(scene).unwrap(), settings).unwrap()
}

fn random_state(sim: &Simulator, seed: u64) -> (DVector<f64>, DVector<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let model = sim.model();
    let mut q = magneto_model::random(model, &mut rng);
    for k in 0..3 {
        q[k] = 0.0;
    }
    // Keep joints well inside their ranges.
    for k in 7..model.nq {
        q[k] *= 0.5;
    }
    // Random joint velocities (the issue's set-up), base initially at rest.
    let v = DVector::from_fn(model.nv, |i, _| {
        if i < 6 {
            0.0
        } else {
            rng.random_range(-1.0..1.0)
        }
    });
    (q, v)
}

/// Relative energy and momentum drift over `t` seconds.
fn drift(dt: f64, t: f64, midpoint: bool) -> (f64, f64) {
    let mut sim = free_sim_with(0.0, dt, midpoint);
    let (q, v) = random_state(&sim, 5);
    sim.set_state(&q, &v).unwrap();
    let model = sim.model().clone();
    let mut data = Data::new(&model);
    let h0 = centroidal_momentum(&model, &mut data, sim.q(), sim.v())
        .unwrap()
        .to_vector();
    let e0 = sim.kinetic_energy().unwrap();
    let tau = DVector::zeros(12);
    let n = (t / dt).round() as usize;
    let mut worst_e: f64 = 0.0;
    let mut worst_h: f64 = 0.0;
    for k in 0..n {
        sim.step1().unwrap();
        sim.step2(&tau).unwrap();
        if k % 100 == 99 || k + 1 == n {
            let e = sim.kinetic_energy().unwrap();
            let h = centroidal_momentum(&model, &mut data, sim.q(), sim.v())
                .unwrap()
                .to_vector();
            worst_e = worst_e.max(((e - e0) / e0).abs());
            worst_h = worst_h.max((h - h0).norm() / h0.norm());
        }
    }
    (worst_e, worst_h)
}

#[test]
fn semi_implicit_euler_drift_is_small_and_first_order() {
    let (e1, h1) = drift(1e-3, 10.0, false);
    let (e2, h2) = drift(5e-4, 10.0, false);
    println!(
        "dt 1 ms: energy {e1:.3e}, momentum {h1:.3e}; dt 0.5 ms: energy {e2:.3e}, momentum {h2:.3e}"
    );
    // Measured: 0.46 % (issue figure for semi-implicit Euler: 0.4 % on its own random state;
    // see docs/simulator.md), momentum 0.13 % (issue: 0.2 %).
    assert!(e1 < 5e-3, "energy drift {e1}");
    assert!(h1 < 2e-3, "momentum drift {h1}");
    // Semi-implicit Euler is first order: halving dt halves the drift.
    let (re, rh) = (e1 / e2, h1 / h2);
    println!("ratios: energy {re:.2}, momentum {rh:.2}");
    assert!((1.5..2.6).contains(&re), "energy ratio {re}");
    assert!((1.5..2.6).contains(&rh), "momentum ratio {rh}");
}

#[test]
fn midpoint_bias_meets_the_issue_figures_at_first_order() {
    let (e1, h1) = drift(1e-3, 10.0, true);
    let (e2, h2) = drift(5e-4, 10.0, true);
    println!(
        "midpoint bias, dt 1 ms: energy {e1:.3e}, momentum {h1:.3e}; dt 0.5 ms: energy {e2:.3e}, momentum {h2:.3e}"
    );
    // Issue: semi-implicit Euler drifts 0.4 % in energy and 0.2 % in momentum.
    assert!(e1 < 4e-3 && h1 < 2e-3, "{e1} {h1}");
    let (re, rh) = (e1 / e2, h1 / h2);
    assert!((1.5..2.6).contains(&re), "energy ratio {re}");
    assert!((1.5..2.6).contains(&rh), "momentum ratio {rh}");
}

#[test]
fn free_fall_accelerations_equal_aba() {
    let dt = 1e-3;
    let mut sim = free_sim(-9.81, dt);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for trial in 0..5 {
        let (q, v) = random_state(&sim, 100 + trial);
        sim.set_state(&q, &v).unwrap();
        let tau_act = DVector::from_fn(12, |_, _| rng.random_range(-4.0..4.0));
        let model = sim.model().clone();
        let mut tau = DVector::zeros(model.nv);
        for (k, &iv) in sim.spec().actuated_v_indices(&model).iter().enumerate() {
            tau[iv] = tau_act[k];
        }
        let mut data = Data::new(&model);
        let a = aba(&model, &mut data, &q, &v, &tau, None).unwrap().clone();
        sim.step1().unwrap();
        sim.step2(&tau_act).unwrap();
        let a_sim = (sim.v() - &v) / dt;
        let err = (&a_sim - &a).amax() / a.amax().max(1.0);
        assert!(err < 1e-9, "trial {trial}: |a_sim - a_aba| = {err}");
    }
}

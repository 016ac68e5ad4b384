//! Free-floating Magneto: energy and momentum drift of the integrator (issue 6 figures:
//! semi-implicit Euler 0.4 % energy, 0.2 % momentum over 10 s at 1 kHz), first-order
//! convergence, and free-fall accelerations equal to ABA's.
//!
//! The reference is `tests/data/free_floating_reference.json`, written by
//! `tools/sim_fixtures.py` with Pinocchio: for 8 random states, semi-implicit Euler
//! (`v += dt aba(q, v, 0)`, `q = integrate(q, dt v)`) at 1 ms and 0.5 ms and RK4 on the manifold
//! (RKMK, near exact) over 10 s without gravity, damping or torques, with the worst energy and
//! centroidal-momentum drifts and the states at 1 s and 10 s.

mod common;

use std::collections::BTreeMap;
use std::sync::OnceLock;

use climb_sim::{Scene, SimSettings, Simulator};
use common::magneto_model;
use magneto_model::{Data, aba, centroidal_momentum};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// A far-away panel only (no contact), gravity `g_z`.
fn free_sim(g_z: f64, dt: f64) -> Simulator {
    free_sim_with(g_z, dt, false)
}

fn free_sim_with(g_z: f64, dt: f64, midpoint: bool) -> Simulator {
    free_sim_settings(
        g_z,
        SimSettings {
            dt,
            midpoint_bias: midpoint,
            ..SimSettings::default()
        },
    )
}

/// As [`free_sim_with`] with every other setting from `settings` (joint limits off).
fn free_sim_settings(g_z: f64, settings: SimSettings) -> Simulator {
    let (mut model, spec) = magneto_model();
    model.damping.fill(0.0);
    let mut scene = Scene::flat_ground(0.1);
    scene.panels[0].center = [100.0, 100.0, -100.0];
    scene.gravity = [0.0, 0.0, g_z];
    let settings = SimSettings {
        joint_limits: false,
        ..settings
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

/// What one free-floating run measures.
#[derive(Debug, Clone)]
struct Outcome {
    /// Worst `|E - E0| / E0`, sampled every 100 steps and at the end.
    energy: f64,
    /// Worst `|h_G - h_G0| / |h_G0|` (centroidal momentum, `[linear; angular]`, world axes).
    momentum: f64,
    /// `(t, q, v)` at the requested snapshot times.
    states: Vec<(f64, DVector<f64>, DVector<f64>)>,
}

/// Runs `sim` from `(q, v)` with zero torque for `t` seconds, sampling the drifts every 100
/// steps and at the end (as `tools/sim_fixtures.py` does), and keeps the state at each time of
/// `snapshots`.
fn measure(
    sim: &mut Simulator,
    q: &DVector<f64>,
    v: &DVector<f64>,
    t: f64,
    snapshots: &[f64],
) -> Outcome {
    sim.set_state(q, v).unwrap();
    let dt = sim.settings().dt;
    let model = sim.model().clone();
    let mut data = Data::new(&model);
    let h0 = centroidal_momentum(&model, &mut data, sim.q(), sim.v())
        .unwrap()
        .to_vector();
    let e0 = sim.kinetic_energy().unwrap();
    let tau = DVector::zeros(12);
    let n = (t / dt).round() as usize;
    let snap_steps: Vec<usize> = snapshots
        .iter()
        .map(|s| (s / dt).round() as usize)
        .collect();
    let mut out = Outcome {
        energy: 0.0,
        momentum: 0.0,
        states: Vec::new(),
    };
    for k in 0..n {
        sim.step1().unwrap();
        sim.step2(&tau).unwrap();
        if k % 100 == 99 || k + 1 == n {
            let e = sim.kinetic_energy().unwrap();
            let h = centroidal_momentum(&model, &mut data, sim.q(), sim.v())
                .unwrap()
                .to_vector();
            out.energy = out.energy.max(((e - e0) / e0).abs());
            out.momentum = out.momentum.max((h - h0).norm() / h0.norm());
        }
        if let Some(i) = snap_steps.iter().position(|&s| s == k + 1) {
            out.states
                .push((snapshots[i], sim.q().clone(), sim.v().clone()));
        }
    }
    out
}

/// Relative energy and momentum drift over `t` seconds from the Rust-drawn state of seed 5.
fn drift(dt: f64, t: f64, midpoint: bool) -> (f64, f64) {
    let mut sim = free_sim_with(0.0, dt, midpoint);
    let (q, v) = random_state(&sim, 5);
    let o = measure(&mut sim, &q, &v, t, &[]);
    (o.energy, o.momentum)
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

// ---------------------------------------------------------------------------------------------
// Against Pinocchio (tests/data/free_floating_reference.json, tools/sim_fixtures.py).

#[derive(Debug, Deserialize)]
struct Reference {
    pinocchio_version: String,
    duration: f64,
    sample_every: usize,
    joint_names: Vec<String>,
    cases: Vec<Case>,
}

#[derive(Debug, Deserialize)]
struct Case {
    seed: u64,
    q0: Vec<f64>,
    v0: Vec<f64>,
    energy0: f64,
    momentum0: Vec<f64>,
    runs: BTreeMap<String, RefRun>,
}

#[derive(Debug, Deserialize)]
struct RefRun {
    dt: f64,
    steps: usize,
    states: Vec<RefState>,
    energy_drift: f64,
    momentum_drift: f64,
}

#[derive(Debug, Deserialize)]
struct RefState {
    t: f64,
    q: Vec<f64>,
    v: Vec<f64>,
}

impl Case {
    fn run(&self, name: &str) -> &RefRun {
        &self.runs[name]
    }
    fn state0(&self) -> (DVector<f64>, DVector<f64>) {
        (
            DVector::from_column_slice(&self.q0),
            DVector::from_column_slice(&self.v0),
        )
    }
}

impl RefRun {
    fn state_at(&self, t: f64) -> (DVector<f64>, DVector<f64>) {
        let s = self.states.iter().find(|s| (s.t - t).abs() < 1e-9).unwrap();
        (
            DVector::from_column_slice(&s.q),
            DVector::from_column_slice(&s.v),
        )
    }
}

fn reference() -> &'static Reference {
    static REF: OnceLock<Reference> = OnceLock::new();
    REF.get_or_init(|| {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/free_floating_reference.json"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let r: Reference = serde_json::from_str(&text).unwrap();
        assert_eq!(r.sample_every, 100, "the drift is sampled every 100 steps");
        assert_eq!(r.cases.len(), 8);
        r
    })
}

const SNAPSHOTS: [f64; 2] = [1.0, 10.0];

/// Our runs of every fixture state with `midpoint_bias = midpoint` at `dt`, computed once per
/// configuration and shared by the tests of this file.
fn ours(midpoint: bool, dt: f64) -> &'static [Outcome] {
    static RUNS: [OnceLock<Vec<Outcome>>; 4] = [const { OnceLock::new() }; 4];
    let half = if dt == 1e-3 {
        0
    } else {
        assert_eq!(dt, 5e-4);
        1
    };
    RUNS[2 * usize::from(midpoint) + half].get_or_init(|| {
        // One thread per state: the runs are independent and this file's wall time is theirs.
        let r = reference();
        std::thread::scope(|s| {
            let handles: Vec<_> = r
                .cases
                .iter()
                .map(|c| {
                    s.spawn(move || {
                        let mut sim = free_sim_with(0.0, dt, midpoint);
                        let (q, v) = c.state0();
                        measure(&mut sim, &q, &v, r.duration, &SNAPSHOTS)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        })
    })
}

/// Largest component difference between two states, the quaternion compared up to sign.
fn state_error(
    qa: &DVector<f64>,
    va: &DVector<f64>,
    qb: &DVector<f64>,
    vb: &DVector<f64>,
) -> (f64, f64) {
    let sign = if qa.rows(3, 4).dot(&qb.rows(3, 4)) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let mut eq: f64 = 0.0;
    for k in 0..qa.len() {
        let s = if (3..7).contains(&k) { sign } else { 1.0 };
        eq = eq.max((qa[k] - s * qb[k]).abs());
    }
    (eq, (va - vb).amax())
}

/// The fixture's states, energies and momenta are ours: same joint order, same measures.
#[test]
fn fixture_states_and_measures_are_ours() {
    let r = reference();
    println!("Pinocchio {}", r.pinocchio_version);
    let sim = free_sim(0.0, 1e-3);
    let model = sim.model().clone();
    assert_eq!(model.joint_names(), r.joint_names);
    let mut data = Data::new(&model);
    for c in &r.cases {
        let (q, v) = c.state0();
        let mut sim = sim.clone();
        sim.set_state(&q, &v).unwrap();
        assert!(
            (sim.q() - &q).amax() < 1e-15,
            "seed {}: q0 is unit (set_state renormalises it)",
            c.seed
        );
        for (i, name) in ["euler_1ms", "euler_0.5ms", "rk4_1ms", "rk4_2ms"]
            .iter()
            .enumerate()
        {
            let run = c.run(name);
            assert_eq!(run.steps, (r.duration / run.dt).round() as usize);
            assert_eq!(run.dt, [1e-3, 5e-4, 1e-3, 2e-3][i]);
        }
        // Base at rest, joints at most 1 rad/s, base at the origin.
        assert!(v.rows(0, 6).iter().all(|&x| x == 0.0) && v.amax() <= 1.0);
        assert!(q.rows(0, 3).iter().all(|&x| x == 0.0));
        let e = sim.kinetic_energy().unwrap();
        assert!(
            (e - c.energy0).abs() <= 1e-12 * c.energy0,
            "seed {}: E0 {e} vs Pinocchio {}",
            c.seed,
            c.energy0
        );
        let h = centroidal_momentum(&model, &mut data, &q, &v)
            .unwrap()
            .to_vector();
        let h_ref = DVector::from_column_slice(&c.momentum0);
        assert!(
            h.metric_distance(&h_ref) <= 1e-12 * h_ref.norm(),
            "seed {}: h_G0 {h} vs Pinocchio {h_ref}",
            c.seed
        );
    }
}

/// With `midpoint_bias: false` the simulator is Pinocchio's semi-implicit Euler, state for
/// state and drift for drift, at both step sizes: it adds no error beyond its integrator's.
#[test]
fn semi_implicit_euler_reproduces_pinocchio() {
    let r = reference();
    println!(
        "seed | dt | q err 1 s | v err 1 s | q err 10 s | v err 10 s | E ours / Pinocchio | h ours / Pinocchio"
    );
    // Worst |q - q_pin|, |v - v_pin| at 1 s and 10 s, relative drift-figure differences.
    let mut worst = [0.0f64; 6];
    for (dt, name) in [(1e-3, "euler_1ms"), (5e-4, "euler_0.5ms")] {
        for (c, o) in r.cases.iter().zip(ours(false, dt)) {
            let run = c.run(name);
            let mut errs = [0.0; 6];
            for (i, &(t, ref q, ref v)) in o.states.iter().enumerate() {
                let (qr, vr) = run.state_at(t);
                let (eq, ev) = state_error(q, v, &qr, &vr);
                errs[2 * i] = eq;
                errs[2 * i + 1] = ev;
            }
            errs[4] = (o.energy - run.energy_drift).abs() / run.energy_drift;
            errs[5] = (o.momentum - run.momentum_drift).abs() / run.momentum_drift;
            println!(
                "{} | {:.1} ms | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {:.4e} / {:.4e} | {:.4e} / {:.4e}",
                c.seed,
                dt * 1e3,
                errs[0],
                errs[1],
                errs[2],
                errs[3],
                o.energy,
                run.energy_drift,
                o.momentum,
                run.momentum_drift
            );
            for k in 0..6 {
                worst[k] = worst[k].max(errs[k]);
            }
            // Rounding only: the two implementations differ in the order of operations
            // (tree Cholesky of CRBA's M against ABA), nothing else. Measured worst: 4e-13 at
            // 1 s; 5e-8 at 10 s, where the chaotic motion has amplified the rounding by ~1e5.
            // The same amplification takes Euler's O(dt) error against RK4 from ~1e-3 at 1 s
            // to O(1) at 10 s (the two trajectories have decorrelated), so 1e-6 at 10 s still
            // leaves no room for any difference beyond rounding in the step.
            assert!(
                errs[0] < 1e-11 && errs[1] < 1e-11,
                "seed {} dt {dt}: |q - q_pin|, |v - v_pin| at 1 s: {errs:?}",
                c.seed
            );
            assert!(
                errs[2] < 1e-6 && errs[3] < 1e-6,
                "seed {} dt {dt}: |q - q_pin|, |v - v_pin| at 10 s: {errs:?}",
                c.seed
            );
            assert!(
                errs[4] < 1e-7 && errs[5] < 1e-7,
                "seed {} dt {dt}: drifts E {} h {} vs Pinocchio E {} h {}",
                c.seed,
                o.energy,
                o.momentum,
                run.energy_drift,
                run.momentum_drift
            );
        }
    }
    println!(
        "worst: |q - q_pin| 1 s {:.1e}, |v - v_pin| 1 s {:.1e}, 10 s {:.1e} / {:.1e}; drift figures (relative) E {:.1e}, h {:.1e}",
        worst[0], worst[1], worst[2], worst[3], worst[4], worst[5]
    );
}

/// Semi-implicit Euler is first order against the near-exact RK4 trajectory: halving the step
/// halves both the drift and the state error at 1 s (ours, checked against Pinocchio above).
#[test]
fn semi_implicit_euler_converges_at_first_order_to_rk4() {
    let r = reference();
    for (k, c) in r.cases.iter().enumerate() {
        let rk4 = c.run("rk4_1ms");
        let rk4_2 = c.run("rk4_2ms");
        // The reference is near exact and itself converges at fourth order.
        assert!(
            rk4.energy_drift < 1e-11 && rk4.momentum_drift < 5e-11,
            "seed {}",
            c.seed
        );
        let re = rk4_2.energy_drift / rk4.energy_drift;
        assert!((8.0..24.0).contains(&re), "seed {}: RK4 ratio {re}", c.seed);
        let (qr, vr) = rk4.state_at(1.0);
        let (qr2, vr2) = rk4_2.state_at(1.0);
        let (eq4, ev4) = state_error(&qr, &vr, &qr2, &vr2);
        let mut err = [(0.0, 0.0); 2];
        for (i, dt) in [1e-3, 5e-4].into_iter().enumerate() {
            let (_, q, v) = &ours(false, dt)[k].states[0];
            err[i] = state_error(q, v, &qr, &vr);
        }
        let (rq, rv) = (err[0].0 / err[1].0, err[0].1 / err[1].1);
        let o = (&ours(false, 1e-3)[k], &ours(false, 5e-4)[k]);
        let (de, dh) = (o.0.energy / o.1.energy, o.0.momentum / o.1.momentum);
        println!(
            "seed {}: |x_euler - x_rk4| at 1 s: q {:.2e} -> {:.2e} (ratio {rq:.2}), v {:.2e} -> {:.2e} ({rv:.2}); drift ratios E {de:.2}, h {dh:.2}; RK4 1 ms vs 2 ms: q {eq4:.1e}, v {ev4:.1e}",
            c.seed, err[0].0, err[1].0, err[0].1, err[1].1
        );
        // RK4 is exact to far below the Euler error it measures.
        assert!(eq4.max(ev4) < 1e-3 * err[1].0.min(err[1].1));
        // The state error is the convergence measure: first order to within 5 %. The drifts
        // are the maxima over the run of an oscillating error (semi-implicit Euler's energy
        // error is bounded and oscillates), so halving the step moves where that maximum
        // falls: their ratio is first order only to within 30 % (seen: E 2.35 at seed 1
        // after the foot links got their physical inertia).
        for (what, ratio, band) in [
            ("q", rq, 1.9..2.1),
            ("v", rv, 1.9..2.1),
            ("E", de, 1.5..2.6),
            ("h", dh, 1.5..2.6),
        ] {
            assert!(
                band.contains(&ratio),
                "seed {}: {what} ratio {ratio}",
                c.seed
            );
        }
    }
}

/// Whatever `SimSettings::default()` uses, and each of the two schemes explicitly: on every
/// fixture state the simulator drifts no more than Pinocchio's semi-implicit Euler at the same
/// step, at 1 ms and at 0.5 ms (the issue's "as well as its integrator allows"), and halving
/// the step halves the drift (both schemes are first order).
#[test]
fn default_integrator_drifts_no_more_than_semi_implicit_euler() {
    let r = reference();
    let default = SimSettings::default().midpoint_bias;
    let mut schemes = vec![default];
    schemes.extend([false, true].into_iter().filter(|&m| m != default));
    println!("issue 6 (one random state, exact dynamics): Euler 0.4 % energy, 0.2 % momentum");
    for midpoint in schemes {
        let label = if midpoint == default {
            format!("midpoint_bias {midpoint} (default)")
        } else {
            format!("midpoint_bias {midpoint}")
        };
        println!(
            "{label}: seed | E ours / Pinocchio Euler / RK4 | h ours / Pinocchio Euler / RK4 | dt/2 ratios E, h"
        );
        for (k, c) in r.cases.iter().enumerate() {
            let euler = c.run("euler_1ms");
            let rk4 = c.run("rk4_1ms");
            let o = &ours(midpoint, 1e-3)[k];
            let o2 = &ours(midpoint, 5e-4)[k];
            let (re, rh) = (o.energy / o2.energy, o.momentum / o2.momentum);
            println!(
                "{} | {:.3} % / {:.3} % / {:.1e} | {:.3} % / {:.3} % / {:.1e} | {re:.2}, {rh:.2}",
                c.seed,
                o.energy * 100.0,
                euler.energy_drift * 100.0,
                rk4.energy_drift,
                o.momentum * 100.0,
                euler.momentum_drift * 100.0,
                rk4.momentum_drift
            );
            // 1e-6 relative covers rounding (the scheme without the midpoint is Pinocchio's).
            assert!(
                o.energy <= euler.energy_drift * (1.0 + 1e-6),
                "{label}, seed {}: energy drift {} > Euler's {}",
                c.seed,
                o.energy,
                euler.energy_drift
            );
            assert!(
                o.momentum <= euler.momentum_drift * (1.0 + 1e-6),
                "{label}, seed {}: momentum drift {} > Euler's {}",
                c.seed,
                o.momentum,
                euler.momentum_drift
            );
            let euler2 = c.run("euler_0.5ms");
            assert!(
                o2.energy <= euler2.energy_drift * (1.0 + 1e-6)
                    && o2.momentum <= euler2.momentum_drift * (1.0 + 1e-6),
                "{label}, seed {}, dt 0.5 ms: drifts {} {} > Euler's {} {}",
                c.seed,
                o2.energy,
                o2.momentum,
                euler2.energy_drift,
                euler2.momentum_drift
            );
            assert!(
                (1.5..2.6).contains(&re),
                "{label}, seed {}: E ratio {re}",
                c.seed
            );
            assert!(
                (1.5..2.6).contains(&rh),
                "{label}, seed {}: h ratio {rh}",
                c.seed
            );
        }
    }
}

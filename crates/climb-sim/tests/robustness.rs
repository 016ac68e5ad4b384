//! Determinism, robustness (random episodes never produce NaN), bad input and allocation.

mod common;

use climb_sim::{Scene, SensorNoise, SimError, SimSettings, Simulator};
use common::magneto_model;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn slope_sim(settings: SimSettings) -> Simulator {
    let (model, spec) = magneto_model();
    let scene = Scene::try_from_spec(Scene::slope()).unwrap();
    Simulator::new(model, spec, scene, settings).unwrap()
}

fn noisy() -> SimSettings {
    SimSettings {
        noise: SensorNoise {
            joint_position: 1e-3,
            joint_velocity: 1e-2,
            base_position: 1e-3,
            base_orientation: 1e-3,
            base_twist: 1e-2,
            force: 0.5,
            torque: 0.05,
        },
        seed: 42,
        ..SimSettings::default()
    }
}

fn trajectory(seed: u64) -> Vec<f64> {
    let mut sim = slope_sim(SimSettings { seed, ..noisy() });
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut out = Vec::new();
    let mut tau = DVector::zeros(12);
    for _ in 0..300 {
        sim.step1().unwrap();
        // A noisy-sensor feedback so the noise enters the dynamics.
        for k in 0..12 {
            tau[k] = rng.random_range(-1.0..1.0) - 0.5 * sim.sensors().v[6 + k];
        }
        out.extend(sim.sensors().feet.iter().map(|f| f.wrench_F.linear.z));
        sim.step2(&tau).unwrap();
        out.extend(sim.q().iter().copied());
    }
    out
}

#[test]
fn same_seed_gives_bit_identical_trajectories() {
    let a = trajectory(42);
    let b = trajectory(42);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    let c = trajectory(43);
    assert!(a.iter().zip(&c).any(|(x, y)| x.to_bits() != y.to_bits()));
}

#[test]
fn random_episodes_never_produce_nan() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    // The solver's quality is measured at a tolerance below the residual bounds checked here
    // (the default is 1e-7 m/s).
    let mut sim = slope_sim(SimSettings {
        solver: climb_sim::SolverSettings {
            tolerance: 1e-10,
            ..Default::default()
        },
        ..SimSettings::default()
    });
    let q_init = sim.q().clone();
    let nv = sim.model().nv;
    let mut diverged = 0;
    let (mut max_sweeps, mut capped, mut total_sweeps, mut solves) = (0, 0, 0, 0);
    let (mut over_100, mut loose) = (0, 0);
    let mut worst_capped: f64 = 0.0;
    let mut worst_residual: f64 = 0.0;
    for _episode in 0..200 {
        let mut q = q_init.clone();
        for k in 0..3 {
            q[k] += rng.random_range(-0.02..0.02);
        }
        for k in 7..q.len() {
            q[k] += rng.random_range(-0.3..0.3);
        }
        let v = DVector::from_fn(nv, |_, _| rng.random_range(-0.5..0.5));
        sim.set_state(&q, &v).unwrap();
        for foot in 0..4 {
            sim.set_foot_params(
                foot,
                rng.random_range(0.0..1.2),
                rng.random_range(0.0..120.0),
            )
            .unwrap();
            sim.set_magnet(foot, rng.random_bool(0.7)).unwrap();
        }
        let mut tau = DVector::zeros(12);
        for _ in 0..50 {
            for k in 0..12 {
                tau[k] = rng.random_range(-5.0..5.0);
            }
            let r = sim.step1().and_then(|()| sim.step2(&tau));
            match r {
                Ok(()) => {
                    let residual = sim.contact_residual();
                    match sim.last_solve() {
                        climb_sim::SolveStatus::Converged { iterations } => {
                            max_sweeps = max_sweeps.max(iterations);
                            total_sweeps += iterations;
                            over_100 += usize::from(iterations > 100);
                        }
                        climb_sim::SolveStatus::MaxIterations { iterations, .. } => {
                            capped += 1;
                            total_sweeps += iterations;
                            worst_capped = worst_capped.max(residual);
                        }
                        climb_sim::SolveStatus::Empty => {}
                    }
                    if sim.last_solve() != climb_sim::SolveStatus::Empty {
                        solves += 1;
                        worst_residual = worst_residual.max(residual);
                        loose += usize::from(residual > 1e-8);
                    }
                    assert!(sim.q().iter().chain(sim.v().iter()).all(|x| x.is_finite()));
                    for f in &sim.sensors().feet {
                        assert!(f.wrench_F.is_finite());
                    }
                }
                Err(SimError::Diverged { .. }) => {
                    diverged += 1;
                    break;
                }
                Err(e) => panic!("unexpected error {e}"),
            }
        }
    }
    println!(
        "{diverged} of 200 episodes reported divergence; solver: {solves} solves, {total_sweeps} sweeps in all, max {max_sweeps} when converged ({over_100} above 100), {capped} hit the cap (worst residual then {worst_capped:.1e} m/s); {loose} with residual > 1e-8 m/s, worst {worst_residual:.1e} m/s"
    );
    assert_eq!(diverged, 0);
    // Measured: with per-point gap biases (part of b in the null space of the pads' Delassus
    // blocks) 305-320 solves hit the cap (worst residual 1.2e-2 m/s, 212 000 sweeps); with the
    // rigid pad bias 1 of 6808 (2.3e-3 m/s), 52 329 sweeps in all, 1 solve above 1e-8 m/s
    // (with the midpoint bias; without it 1 of 6818, 6.9e-3 m/s, 52 669 sweeps).
    assert!(capped <= 5, "{capped} solves hit the sweep cap");
    assert!(loose <= 5, "{loose} solves with residual > 1e-8 m/s");
    assert!(worst_capped < 2e-2, "{worst_capped}");
    assert!(total_sweeps <= 80_000, "{total_sweeps} sweeps");
}

#[test]
fn divergence_is_a_typed_error_with_the_step_index() {
    let mut sim = slope_sim(SimSettings {
        max_velocity: 1e-3,
        ..SimSettings::default()
    });
    let tau = DVector::from_element(12, 5.0);
    let mut result = Ok(());
    for _ in 0..100 {
        result = sim.step1().and_then(|()| sim.step2(&tau));
        if result.is_err() {
            break;
        }
    }
    match result {
        Err(SimError::Diverged { step, .. }) => assert_eq!(step, sim.steps()),
        other => panic!("expected divergence, got {other:?}"),
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut sim = slope_sim(SimSettings::default());
    let tau = DVector::zeros(12);
    assert!(matches!(sim.step2(&tau), Err(SimError::StepOrder)));
    sim.step1().unwrap();
    let mut bad = tau.clone();
    bad[3] = f64::NAN;
    assert!(matches!(
        sim.step2(&bad),
        Err(SimError::NonFinite {
            what: "tau",
            index: 3
        })
    ));
    bad[3] = f64::INFINITY;
    assert!(matches!(sim.step2(&bad), Err(SimError::NonFinite { .. })));
    assert!(matches!(
        sim.step2(&DVector::zeros(5)),
        Err(SimError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        sim.set_foot_params_by_name("ZZ", 0.5, 10.0),
        Err(SimError::UnknownFoot { .. })
    ));
    assert!(matches!(
        sim.set_foot_params(0, -0.1, 10.0),
        Err(SimError::InvalidParameter { name: "mu", .. })
    ));
    assert!(matches!(
        sim.set_foot_params(0, 0.5, -1.0),
        Err(SimError::InvalidParameter { name: "f_m", .. })
    ));
    assert!(matches!(
        sim.set_foot_params(7, 0.5, 1.0),
        Err(SimError::FootIndex { .. })
    ));
    // Unknown foot in a scenario file.
    let (model, spec) = magneto_model();
    let mut scene = Scene::slope();
    scene.feet.insert(
        "XX".into(),
        climb_sim::scene::FootParamsSpec {
            mu: 0.5,
            f_m: 1.0,
            magnet_on: true,
        },
    );
    let scene = Scene::try_from_spec(scene).unwrap();
    assert!(matches!(
        Simulator::new(model, spec, scene, SimSettings::default()),
        Err(SimError::UnknownFoot { .. })
    ));
    // Bad settings.
    let (model, spec) = magneto_model();
    let scene = Scene::try_from_spec(Scene::slope()).unwrap();
    assert!(matches!(
        Simulator::new(
            model,
            spec,
            scene,
            SimSettings {
                dt: -1.0,
                ..SimSettings::default()
            }
        ),
        Err(SimError::InvalidParameter { name: "dt", .. })
    ));
    // The simulator still works after rejected input.
    sim.step2(&tau).unwrap();
}

#[test]
fn step_does_not_allocate() {
    let mut sim = slope_sim(noisy());
    let mut pd = sim.pd_hold_here(20.0, 3.0);
    for _ in 0..20 {
        sim.step_with(&mut pd).unwrap();
    }
    let info = allocation_counter::measure(|| {
        for _ in 0..50 {
            sim.step_with(&mut pd).unwrap();
        }
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}

#[test]
fn sensor_noise_has_the_configured_spread() {
    let mut sim = slope_sim(noisy());
    let n = 2000;
    let mut s_q = 0.0;
    for _ in 0..n {
        sim.step1().unwrap();
        let s = sim.sensors();
        s_q += (s.q[10] - sim.q()[10]).powi(2);
        sim.step2(&DVector::zeros(12)).unwrap();
    }
    let std_q = (s_q / n as f64).sqrt();
    println!("joint position noise std {std_q:.2e} (configured 1e-3)");
    assert!((std_q - 1e-3).abs() < 1e-4);
}

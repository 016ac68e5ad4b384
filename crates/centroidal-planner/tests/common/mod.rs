//! Shared helpers of the integration tests: random contact sets and checks on the true
//! trajectory.
#![allow(dead_code, missing_docs, non_snake_case)]

use centroidal_planner::*;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Rotation whose z axis is `n` and whose x axis is yawed by `yaw` about it.
pub fn frame_from_normal(n: &Vector3<f64>, yaw: f64) -> Matrix3<f64> {
    let n = n.normalize();
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let x0 = (helper - n * n.dot(&helper)).normalize();
    let y0 = n.cross(&x0);
    let (s, c) = yaw.sin_cos();
    let x = x0 * c + y0 * s;
    let y = n.cross(&x);
    Matrix3::from_columns(&[x, y, n])
}

/// A random step: `n` feet around the CoM on a wall tilted by a random angle, each foot with
/// its own surface normal (non-coplanar) and parameters.
pub fn random_problem(seed: u64, n: usize) -> StepProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let theta: f64 = rng.random_range(0.0..1.5);
    let n0 = Vector3::new(theta.sin(), 0.0, theta.cos());
    let t1 = Vector3::new(theta.cos(), 0.0, -theta.sin());
    let t2 = n0.cross(&t1);
    let centre = Vector3::new(
        rng.random_range(-0.5..0.5),
        rng.random_range(-0.5..0.5),
        0.3,
    );
    let phase0: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let mut feet = Vec::with_capacity(n);
    for i in 0..n {
        let ang =
            phase0 + std::f64::consts::TAU * (i as f64 + rng.random_range(-0.15..0.15)) / n as f64;
        let rad = rng.random_range(0.15..0.25);
        let off = rng.random_range(-0.03..0.03);
        let p = centre + (t1 * ang.cos() + t2 * ang.sin()) * rad + n0 * off;
        let tilt_axis = Unit::new_normalize(
            t1 * rng.random_range(-1.0..1.0) + t2 * rng.random_range(-1.0..1.0),
        );
        let tilt = rng.random_range(0.0..0.4);
        let ni = Rotation3::from_axis_angle(&tilt_axis, tilt) * n0;
        feet.push(FootContact {
            name: format!("F{i}"),
            p_WC: p,
            R_WC: frame_from_normal(&ni, rng.random_range(0.0..std::f64::consts::TAU)),
            mu: rng.random_range(0.3..0.8),
            f_m: rng.random_range(10.0..70.0),
        });
    }
    let h = rng.random_range(0.06..0.2);
    let com_a =
        centre + n0 * h + (t1 * rng.random_range(-0.02..0.02) + t2 * rng.random_range(-0.02..0.02));
    let swing = rng.random_range(0..n);
    let dp = t1 * rng.random_range(-0.1..0.1) + t2 * rng.random_range(-0.1..0.1);
    let com_b = com_a + dp / n as f64 + n0 * rng.random_range(-0.01..0.01);
    let mut p = StepProblem::new(
        rng.random_range(3.0..8.0),
        feet,
        swing,
        dp,
        com_a,
        com_b,
        PhaseDurations::new(
            rng.random_range(0.1..0.4),
            rng.random_range(0.1..0.4),
            rng.random_range(0.05..0.3),
        ),
    );
    if rng.random_bool(0.3) {
        p.angular_momentum_rate = Vector3::new(
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
        );
    }
    p
}

/// Loads `assets/steps/<name>.json`.
pub fn load_step(name: &str) -> StepProblem {
    let path = format!(
        "{}/../../assets/steps/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    StepProblem::from_json(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Time interval `[start, end)` of `phase` in `plan`.
pub fn phase_interval(plan: &ClimbPlan, phase: Phase) -> (f64, f64) {
    let t0 = plan.piece_start(phase);
    (t0, t0 + plan.piece(phase).duration())
}

/// Smallest pyramid row of every foot over `samples` times strictly inside `phase`, checking
/// on the way that the planned forces reproduce the centroidal dynamics (eq. 5).
/// Returns per-foot minimum (`INFINITY` for feet not in contact) and the worst relative
/// dynamics residual.
pub fn sample_phase(
    plan: &ClimbPlan,
    problem: &StepProblem,
    phase: Phase,
    samples: usize,
) -> (Vec<f64>, f64) {
    let (t0, t1) = phase_interval(plan, phase);
    let mut mins = vec![f64::INFINITY; problem.feet.len()];
    let mut worst_res: f64 = 0.0;
    let m = problem.mass;
    let g = problem.gravity;
    for k in 0..=samples {
        // stay inside the phase (phase_at uses half-open intervals)
        let t = t0 + (t1 - t0) * (k as f64 / samples as f64) * (1.0 - 1e-12);
        assert_eq!(plan.phase_at(t), phase, "t = {t}");
        let (p, _, a) = plan.com(t);
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for &foot in plan.contact_set(phase) {
            let f = plan.contact_force(t, foot).expect("foot in contact");
            let (pc, rc) = plan.contact_pose(phase, foot).expect("pose");
            let mu = problem.feet[foot].mu;
            for u in friction_pyramid(mu) {
                let v = Vector3::from(u).dot(&f);
                mins[foot] = mins[foot].min(v);
            }
            // reaction = contact + magnet (0, 0, -f_m) in C
            let fr = rc * (f + Vector3::new(0.0, 0.0, -problem.feet[foot].f_m));
            force += fr;
            moment += pc.cross(&fr);
        }
        let rhs_f = (a - g) * m;
        let rhs_m = p.cross(&(a - g)) * m + problem.angular_momentum_rate;
        let scale = m * (g.norm() + a.norm()) * (1.0 + p.norm());
        let res = ((force - rhs_f).norm() + (moment - rhs_m).norm()) / scale;
        worst_res = worst_res.max(res);
    }
    (mins, worst_res)
}

/// Checks of a solved plan on its true trajectory: friction pyramid at dense samples of the
/// swing and post-swing phases (and pre-swing when its margins are non-negative), margins
/// consistent with the samples, dynamics residual, end state and knot continuity.
pub fn check_solved_plan(plan: &ClimbPlan, problem: &StepProblem, samples: usize) {
    assert!(plan.status().is_solved());
    let tol = 1e-7 * (1.0 + problem.mass * 10.0);
    for phase in Phase::ALL {
        if !plan.has_phase(phase) {
            continue;
        }
        let (mins, res) = sample_phase(plan, problem, phase, samples);
        assert!(res < 1e-9, "{phase}: dynamics residual {res:e}");
        for &foot in plan.contact_set(phase) {
            let Some(margin) = plan.margin(foot, phase) else {
                continue;
            };
            // the margin is the exact minimum: no sample below it, samples close to it
            assert!(
                mins[foot] >= margin - 1e-9,
                "{phase} foot {foot}: sample {} < margin {margin}",
                mins[foot]
            );
            assert!(
                mins[foot] - margin < 1e-2 + 1e-3 * margin.abs(),
                "{phase} foot {foot}: sample {} vs margin {margin}",
                mins[foot]
            );
            if phase != Phase::PreSwing {
                assert!(
                    mins[foot] >= -tol,
                    "{phase} foot {foot}: D f = {} < 0",
                    mins[foot]
                );
            }
        }
    }
    // end at p_b with zero velocity, zero acceleration jumps are allowed; position and
    // velocity are continuous across the knots
    let (pe, ve, _) = plan.com(plan.end_time());
    assert!((pe - problem.com_goal).norm() < 1e-12, "end position");
    assert!(ve.norm() < 1e-12, "end velocity");
    for (a, b) in [
        (Phase::PreSwing, Phase::Swing),
        (Phase::Swing, Phase::PostSwing),
    ] {
        if !plan.has_phase(a) {
            continue;
        }
        let pa = plan.piece(a);
        let pb = plan.piece(b);
        let (sa, sb) = (pa.state(pa.duration()), pb.state(0.0));
        let (p1, v1, p2, v2) = (sa.position, sa.velocity, sb.position, sb.velocity);
        assert!(
            (p1 - p2).norm() < 1e-12 && (v1 - v2).norm() < 1e-12,
            "knot {a} -> {b}"
        );
    }
}

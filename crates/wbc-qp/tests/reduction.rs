//! The second reduction of the dynamic QP (`docs/wbc.md` section 2: the stance gimbal rows
//! solved for the pad moments, the base rows for the base acceleration) against the unreduced
//! QP over `y = [dqdd; F_r]`, solved by an independent path: clarabel and the dense solver on
//! the unreduced form, assembled from the same tick's data.

mod common;

use climb_core::qp::{ClarabelQpSolver, DenseQpSolver, QpConstraint, QpSolver};
use climb_sim::Scene;
use common::{base_rotation, com_of, sim};
use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wbc_qp::{CoMReference, FootContact, Wbc, WbcInput, WbcSettings};

#[test]
fn reduced_qp_solution_equals_the_unreduced_one() {
    let mut s = sim(Scene::slope());
    let mut hold = s.pd_hold_here(20.0, 3.0);
    for _ in 0..300 {
        s.step_with(&mut hold).unwrap();
    }
    let (q0, v0) = (s.q().clone(), s.v().clone());
    let spec = s.spec().clone();
    let model = s.model().clone();
    let act_q: Vec<usize> = spec
        .actuated
        .iter()
        .map(|&j| model.joints[j].idx_q)
        .collect();
    let posture = DVector::from_iterator(act_q.len(), act_q.iter().map(|&i| q0[i]));
    let com = com_of(&s);
    let base = base_rotation(&q0);
    let nf = spec.feet.len();
    let mut wbc = Wbc::new(model.clone(), spec.clone(), common::settings()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut reduced, mut active_rows, mut cases) = (0, 0, 0);
    let (mut err_dense, mut err_clarabel) = (0.0_f64, 0.0_f64);
    for case in 0..24 {
        // A perturbed state: joints and velocities moved, a random stance set and beliefs (low
        // mu on some cases so that cone rows bind), sometimes a slipping foot.
        let mut q = q0.clone();
        for &iq in &act_q {
            q[iq] += rng.random_range(-0.05..0.05);
        }
        for j in &spec.passive {
            q[model.joints[*j].idx_q] += rng.random_range(-0.1..0.1);
        }
        let mut v = v0.clone();
        for x in v.iter_mut() {
            *x += rng.random_range(-0.2..0.2);
        }
        let swing = (case % 3 != 0).then(|| rng.random_range(0..nf));
        let low_mu = case % 4 == 1;
        let mut contacts: Vec<FootContact> = (0..nf)
            .map(|_| {
                let mu = if low_mu {
                    rng.random_range(0.15..0.3)
                } else {
                    rng.random_range(0.3..0.9)
                };
                FootContact {
                    alpha_s: if rng.random_bool(0.3) {
                        rng.random_range(1.0..3.0)
                    } else {
                        1.0
                    },
                    ..FootContact::stance(mu, rng.random_range(20.0..90.0))
                }
            })
            .collect();
        let mut swing_ref = None;
        if let Some(k) = swing {
            contacts[k].stance = false;
            contacts[k].magnet_on = false;
            contacts[k].blend = 0.0;
            let x_wf = common::foot_pose_of(&wbc, &q, k);
            swing_ref = Some(wbc_qp::SwingReference {
                foot: k,
                pose: x_wf,
                linear_velocity: Vector3::zeros(),
                angular_velocity: Vector3::zeros(),
                linear_acceleration: Vector3::new(0.0, 0.0, 0.5),
                angular_acceleration: Vector3::zeros(),
            });
        } else if case % 5 == 2 {
            // A transition: one pad released (magnet off, low blend).
            contacts[1].magnet_on = false;
            contacts[1].blend = 0.2;
            contacts[1].load_sharing = false;
        }
        let input = WbcInput {
            q: &q,
            v: &v,
            contacts: &contacts,
            com: CoMReference::hold(com),
            base_orientation: base,
            swing: swing_ref,
            posture: Some(&posture),
        };
        let out = wbc.compute(&input).unwrap().clone();
        let nc = out.report.n_contacts;
        let (nz, n_eq, n_in) = out.report.qp_size;
        assert_eq!(n_in, 18 * nc + 24);
        if nz == 30 + 6 * nc {
            assert_eq!(n_eq, 18, "case {case}: unreduced form");
        } else {
            assert_eq!(
                (nz, n_eq),
                (24 + 3 * nc, 12 - 3 * nc),
                "case {case}: reduced form"
            );
            reduced += 1;
        }
        if !out.report.status.is_applied() {
            continue;
        }
        cases += 1;
        let (rp, z) = wbc.last_qp(nc).unwrap();
        let (rp, z) = (rp.clone(), z.clone());
        active_rows += (0..rp.n_in())
            .filter(|&i| rp.residual(QpConstraint::Ineq(i), &z).abs() < 1e-9)
            .count();
        let (p, y) = wbc.last_unreduced_qp().unwrap();
        assert_eq!(p.n(), 30 + 6 * nc);
        let scale = 1.0 + y.amax();
        // The tick's y satisfies the unreduced constraints.
        let (worst, viol) = p.max_violation(y);
        assert!(
            viol < 1e-8 * scale,
            "case {case}: {worst:?} violated by {viol}"
        );
        // Dense solver on the unreduced form.
        let mut yd = DVector::zeros(p.n());
        let od = DenseQpSolver::new(p.n(), p.n_eq(), p.n_in())
            .solve(p, &mut yd)
            .unwrap();
        assert!(od.status.is_solved(), "case {case}: {:?}", od.status);
        let e = (y - &yd).amax();
        assert!(
            e < 1e-6 * scale,
            "case {case}: reduced vs unreduced dense: {e}"
        );
        err_dense = err_dense.max(e / scale);
        // Clarabel on the unreduced form.
        let mut yc = DVector::zeros(p.n());
        let oc = ClarabelQpSolver::new().solve(p, &mut yc).unwrap();
        assert!(
            oc.status.is_solved(),
            "case {case}: clarabel {:?}",
            oc.status
        );
        let e = (y - &yc).amax();
        assert!(e < 1e-5 * scale, "case {case}: reduced vs clarabel: {e}");
        err_clarabel = err_clarabel.max(e / scale);
        let f = p.objective(y);
        assert!(
            (f - oc.objective).abs() < 1e-7 * (1.0 + oc.objective.abs()),
            "case {case}: objective {f} vs clarabel {}",
            oc.objective
        );
        // The reported residual is the unreduced equality residual.
        assert!(out.report.dynamics_residual < 1e-8);
    }
    println!(
        "{reduced} of 24 ticks reduced, {cases} compared, {active_rows} active rows in all; \
         largest relative difference to the unreduced QP: dense {err_dense:.1e}, clarabel \
         {err_clarabel:.1e}"
    );
    assert!(
        reduced >= 20,
        "the reduction should apply away from gimbal lock"
    );
    assert!(cases >= 16);
    assert!(active_rows > 0, "some cases should bind inequality rows");
}

/// Near gimbal lock a stance pad's gimbal axes are ill-conditioned: the tick keeps that pad's
/// gimbal rows as equalities (the unreduced form) and still solves the dynamics exactly.
#[test]
fn gimbal_lock_falls_back_to_the_unreduced_form() {
    let mut s = sim(Scene::slope());
    let mut hold = s.pd_hold_here(20.0, 3.0);
    for _ in 0..300 {
        s.step_with(&mut hold).unwrap();
    }
    let spec = s.spec().clone();
    let model = s.model().clone();
    let nf = spec.feet.len();
    let q0 = s.q().clone();
    let v = DVector::zeros(model.nv);
    let com = com_of(&s);
    let base = base_rotation(&q0);
    let contacts = vec![FootContact::stance(0.5, 70.0); nf];
    let mut fell_back = 0;
    // Turn each passive joint in turn to a right angle: one of each leg's three is the middle
    // gimbal, whose right angle aligns the outer two axes.
    for &j in &spec.passive {
        let mut q = q0.clone();
        q[model.joints[j].idx_q] = 0.02_f64.acos(); // Hadamard ratio about 0.02 < 0.05
        // Without the gimbal spring (at this angle it would pull 7.8 N m, beyond what a pad's
        // wrench cone allows, and the QP would be infeasible).
        let mut wbc = Wbc::new(model.clone(), spec.clone(), WbcSettings::default()).unwrap();
        let input = WbcInput {
            q: &q,
            v: &v,
            contacts: &contacts,
            com: CoMReference::hold(com),
            base_orientation: base,
            swing: None,
            posture: None,
        };
        let out = wbc.compute(&input).unwrap().clone();
        if out.report.qp_size != (54, 18, 96) {
            assert_eq!(out.report.qp_size, (36, 0, 96));
            continue;
        }
        fell_back += 1;
        assert!(out.report.status.is_applied(), "{:?}", out.report.status);
        assert!(out.report.dynamics_residual < 1e-8);
        let (p, y) = wbc.last_unreduced_qp().unwrap();
        let mut yc = DVector::zeros(p.n());
        let oc = ClarabelQpSolver::new().solve(p, &mut yc).unwrap();
        println!(
            "joint {j}: {:?}, clarabel {:?}, |y - y_clarabel| {:.1e}, |y| {:.1e}, {} iterations",
            out.report.status,
            oc.status,
            (y - &yc).amax(),
            y.amax(),
            out.report.qp_iterations
        );
        assert!(oc.status.is_solved());
        assert!((y - &yc).amax() < 1e-5 * (1.0 + y.amax()));
    }
    assert!(fell_back >= nf, "every leg has a gimbal lock: {fell_back}");
}

//! Identities between the algorithms on random states, for Magneto (4 and 6 legs), the
//! pendulum and the branched prismatic tree; finite differences; energy rate; analytic
//! pendulum.

mod common;

use climb_core::spatial::{Force, log3};
use common::{asset, rand_vec, rng, robots};
use magneto_model::*;
use nalgebra::{DVector, Matrix6xX, Vector3, Vector6};

const STATES: usize = 8;

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .all(|(x, y)| (x - y).abs() <= tol * (1.0 + scale))
}

#[test]
fn mass_matrix_symmetric_positive_definite_and_rnea_columns() {
    for (name, model) in robots() {
        let mut data = Data::new(&model);
        let mut r = rng(1);
        for _ in 0..STATES {
            let q = random(&model, &mut r);
            crba(&model, &mut data, &q).unwrap();
            let m = data.M.clone();
            assert!((&m - m.transpose()).amax() < 1e-12, "{name}: M symmetric");
            assert!(
                m.clone().cholesky().is_some(),
                "{name}: M positive definite"
            );
            // CRBA column k = RNEA(q, 0, e_k) without gravity.
            let zero = DVector::zeros(model.nv);
            for k in 0..model.nv {
                let mut e = DVector::zeros(model.nv);
                e[k] = 1.0;
                let t = rnea_no_gravity(&model, &mut data, &q, &zero, &e).unwrap();
                assert!(
                    close(t.as_slice(), m.column(k).as_slice(), 1e-12),
                    "{name}: column {k}"
                );
            }
        }
    }
}

#[test]
fn aba_inverts_rnea_with_and_without_external_forces() {
    for (name, model) in robots() {
        let mut data = Data::new(&model);
        let mut r = rng(2);
        for _ in 0..STATES {
            let q = random(&model, &mut r);
            let v = rand_vec(&mut r, model.nv, 2.0);
            let tau = rand_vec(&mut r, model.nv, 3.0);
            let fext: Vec<Force> = (0..model.njoints())
                .map(|_| {
                    Force::from_vector(&Vector6::from_column_slice(
                        rand_vec(&mut r, 6, 2.0).as_slice(),
                    ))
                })
                .collect();
            for f in [None, Some(fext.as_slice())] {
                let ddq = aba(&model, &mut data, &q, &v, &tau, f).unwrap().clone();
                let t = rnea(&model, &mut data, &q, &v, &ddq, f).unwrap();
                assert!(
                    close(t.as_slice(), tau.as_slice(), 1e-9),
                    "{name}: RNEA(ABA(tau)) = tau"
                );
            }
            // M ddq + nle = tau.
            let ddq = aba(&model, &mut data, &q, &v, &tau, None).unwrap().clone();
            crba(&model, &mut data, &q).unwrap();
            let m = data.M.clone();
            let nle = nonlinear_effects(&model, &mut data, &q, &v)
                .unwrap()
                .clone();
            assert!(
                close((m * &ddq + &nle).as_slice(), tau.as_slice(), 1e-9),
                "{name}: M a + nle"
            );
            // nle = RNEA(q, v, 0), g = RNEA(q, 0, 0).
            let zero = DVector::zeros(model.nv);
            let t = rnea(&model, &mut data, &q, &v, &zero, None)
                .unwrap()
                .clone();
            assert!(close(t.as_slice(), nle.as_slice(), 1e-12));
            let t = rnea(&model, &mut data, &q, &zero, &zero, None)
                .unwrap()
                .clone();
            let g = generalized_gravity(&model, &mut data, &q).unwrap();
            assert!(close(t.as_slice(), g.as_slice(), 1e-12));
        }
    }
}

fn frame_pose(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    f: usize,
) -> (Vector3<f64>, nalgebra::Matrix3<f64>) {
    forward_kinematics(model, data, q).unwrap();
    (data.oMf[f].translation, data.oMf[f].rotation)
}

#[test]
fn jacobians_and_jdot_v_match_finite_differences() {
    let h = 1e-6;
    for (name, model) in robots() {
        let mut data = Data::new(&model);
        let mut jac = Matrix6xX::zeros(model.nv);
        let mut r = rng(3);
        let frames: Vec<usize> = (0..model.frames.len()).step_by(3).collect();
        for _ in 0..3 {
            let q = random(&model, &mut r);
            let v = rand_vec(&mut r, model.nv, 1.0);
            let mut qp = DVector::zeros(model.nq);
            let mut qm = DVector::zeros(model.nq);
            integrate(&model, &q, &(&v * h), &mut qp).unwrap();
            integrate(&model, &q, &(&v * -h), &mut qm).unwrap();
            for &f in &frames {
                let (pp, rp) = frame_pose(&model, &mut data, &qp, f);
                let (pm, rm) = frame_pose(&model, &mut data, &qm, f);
                let lin = (pp - pm) / (2.0 * h);
                let ang = log3(&(rp * rm.transpose())) / (2.0 * h);
                forward_kinematics(&model, &mut data, &q).unwrap();
                let x = data.oMf[f];
                frame_jacobian(
                    &model,
                    &data,
                    f,
                    ReferenceFrame::LocalWorldAligned,
                    &mut jac,
                )
                .unwrap();
                let jv = &jac * &v;
                let fd = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
                assert!(
                    close(jv.as_slice(), &fd, 1e-6),
                    "{name} frame {f}: J_lwa v vs FD"
                );
                // World and local Jacobians are the same twist in other coordinates.
                frame_jacobian(&model, &data, f, ReferenceFrame::World, &mut jac).unwrap();
                let jw = &jac * &v;
                let w = Vector3::new(jw[3], jw[4], jw[5]);
                let v_origin = Vector3::new(jw[0], jw[1], jw[2]) + w.cross(&x.translation);
                assert!((v_origin - lin).amax() < 1e-6 * (1.0 + lin.amax()));
                frame_jacobian(&model, &data, f, ReferenceFrame::Local, &mut jac).unwrap();
                let jl = &jac * &v;
                let wl = x.rotation * Vector3::new(jl[3], jl[4], jl[5]);
                assert!((wl - ang).amax() < 1e-6 * (1.0 + ang.amax()));
                // Jdot v = d/dt (J(q(t)) v) at constant v, for every reference frame.
                for rf in [
                    ReferenceFrame::Local,
                    ReferenceFrame::World,
                    ReferenceFrame::LocalWorldAligned,
                ] {
                    forward_kinematics(&model, &mut data, &qp).unwrap();
                    frame_jacobian(&model, &data, f, rf, &mut jac).unwrap();
                    let jp = &jac * &v;
                    forward_kinematics(&model, &mut data, &qm).unwrap();
                    frame_jacobian(&model, &data, f, rf, &mut jac).unwrap();
                    let jm = &jac * &v;
                    let fd = (jp - jm) / (2.0 * h);
                    let jdv =
                        frame_jacobian_time_variation_times_v(&model, &mut data, &q, &v, f, rf)
                            .unwrap();
                    assert!(
                        close(jdv.to_vector().as_slice(), fd.as_slice(), 1e-5),
                        "{name} frame {f} {rf:?}: Jdot v vs FD"
                    );
                }
            }
            // CoM Jacobian vs FD of the CoM.
            let cp = center_of_mass(&model, &mut data, &qp).unwrap();
            let cm = center_of_mass(&model, &mut data, &qm).unwrap();
            jacobian_center_of_mass(&model, &mut data, &q).unwrap();
            let jv = &data.Jcom * &v;
            let fd = (cp - cm) / (2.0 * h);
            assert!(
                close(jv.as_slice(), fd.as_slice(), 1e-6),
                "{name}: Jcom v vs FD"
            );
            center_of_mass_velocity(&model, &mut data, &q, &v).unwrap();
            assert!(close(data.vcom.as_slice(), jv.as_slice(), 1e-12));
        }
    }
}

#[test]
fn kinetic_energy_rate_equals_power_without_gravity() {
    for (name, mut model) in robots() {
        model.gravity = Vector3::zeros();
        let mut data = Data::new(&model);
        let mut r = rng(4);
        let ke = |data: &mut Data, q: &DVector<f64>, v: &DVector<f64>| {
            crba(&model, data, q).unwrap();
            0.5 * v.dot(&(&data.M * v))
        };
        for _ in 0..STATES {
            let q = random(&model, &mut r);
            let v = rand_vec(&mut r, model.nv, 1.0);
            let tau = rand_vec(&mut r, model.nv, 2.0);
            let a = aba(&model, &mut data, &q, &v, &tau, None).unwrap().clone();
            // The gimbal links are light, so accelerations are large: scale the step.
            let h = 1e-3 / (1.0 + a.amax());
            let mut qp = DVector::zeros(model.nq);
            let mut qm = DVector::zeros(model.nq);
            integrate(&model, &q, &(&v * h + &a * (0.5 * h * h)), &mut qp).unwrap();
            integrate(&model, &q, &(&v * -h + &a * (0.5 * h * h)), &mut qm).unwrap();
            let rate = (ke(&mut data, &qp, &(&v + &a * h)) - ke(&mut data, &qm, &(&v - &a * h)))
                / (2.0 * h);
            let power = v.dot(&tau);
            assert!(
                (rate - power).abs() < 1e-5 * (1.0 + power.abs()),
                "{name}: dKE/dt {rate} vs v.tau {power}"
            );
        }
    }
}

#[test]
fn subtree_coms_compose_the_robot_com() {
    for (name, model) in robots() {
        let mut data = Data::new(&model);
        let mut r = rng(9);
        for _ in 0..STATES {
            let q = random(&model, &mut r);
            let c = center_of_mass(&model, &mut data, &q).unwrap();
            let c0 = subtree_center_of_mass_at_placements(&model, &data, 0).unwrap();
            assert!((c0 - c).amax() < 1e-12, "{name}: root subtree = robot CoM");
            // The root body's own moment plus its children's subtree moments.
            let x0 = data.oMi[0];
            let y0 = &model.inertias[0];
            let mut mc = x0.act_point(&y0.com) * y0.mass;
            for j in (1..model.njoints()).filter(|&j| model.parents[j] == 0) {
                let m: f64 = (j..model.subtree_end[j])
                    .map(|i| model.inertias[i].mass)
                    .sum();
                if m > 0.0 {
                    mc += subtree_center_of_mass_at_placements(&model, &data, j).unwrap() * m;
                }
            }
            assert!(
                (mc / data.mass - c).amax() < 1e-12,
                "{name}: children's subtrees compose the CoM"
            );
        }
    }
    let model = robots().remove(0).1;
    let data = Data::new(&model);
    assert!(matches!(
        subtree_center_of_mass_at_placements(&model, &data, model.njoints()),
        Err(ModelError::UnknownJoint { .. })
    ));
}

#[test]
fn centroidal_momentum_is_sum_of_body_momenta() {
    for (name, model) in robots() {
        let mut data = Data::new(&model);
        let mut r = rng(5);
        for _ in 0..STATES {
            let q = random(&model, &mut r);
            let v = rand_vec(&mut r, model.nv, 1.0);
            // Sum of body momenta, from each body's world-frame twist and world inertia.
            forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
            let mut h = Force::zero();
            for i in 0..model.njoints() {
                let x = data.oMi[i];
                let y = model.inertias[i].transformed(&x);
                h += y.mul_motion(&x.act_motion(&data.v[i]));
            }
            let c = center_of_mass(&model, &mut data, &q).unwrap();
            let h_g = Force::new(h.linear, h.angular - c.cross(&h.linear));
            centroidal_map(&model, &mut data, &q).unwrap();
            let agv = &data.Ag * &v;
            assert!(
                close(agv.as_slice(), h_g.to_vector().as_slice(), 1e-12),
                "{name}: A_G v"
            );
            let hg = centroidal_momentum(&model, &mut data, &q, &v).unwrap();
            assert!(close(
                hg.to_vector().as_slice(),
                h_g.to_vector().as_slice(),
                1e-12
            ));
            // Linear momentum = m vcom.
            center_of_mass_velocity(&model, &mut data, &q, &v).unwrap();
            assert!((h.linear - data.vcom * data.mass).amax() < 1e-12 * (1.0 + h.linear.amax()));
            // Bias dA_G v = d/dt (A_G(q(t)) v) at constant v.
            let eps = 1e-6;
            let mut qp = DVector::zeros(model.nq);
            let mut qm = DVector::zeros(model.nq);
            integrate(&model, &q, &(&v * eps), &mut qp).unwrap();
            integrate(&model, &q, &(&v * -eps), &mut qm).unwrap();
            centroidal_map(&model, &mut data, &qp).unwrap();
            let hp = &data.Ag * &v;
            centroidal_map(&model, &mut data, &qm).unwrap();
            let hm = &data.Ag * &v;
            let fd = (hp - hm) / (2.0 * eps);
            let b = centroidal_map_bias(&model, &mut data, &q, &v).unwrap();
            assert!(
                close(b.to_vector().as_slice(), fd.as_slice(), 1e-5),
                "{name}: dA_G v vs FD"
            );
            // Newton-Euler: with a = ABA(tau = 0), the momentum rate is the gravity wrench.
            let zero = DVector::zeros(model.nv);
            let a = aba(&model, &mut data, &q, &v, &zero, None).unwrap().clone();
            centroidal_map(&model, &mut data, &q).unwrap();
            let rate = &data.Ag * &a + b.to_vector();
            let weight = model.gravity * data.mass;
            assert!(
                (Vector3::new(rate[0], rate[1], rate[2]) - weight).amax()
                    < 1e-9 * (1.0 + weight.amax()),
                "{name}: hdot_lin = m g"
            );
            assert!(
                Vector3::new(rate[3], rate[4], rate[5]).amax() < 1e-9,
                "{name}: hdot_ang = 0 about G"
            );
        }
    }
}

#[test]
fn pendulum_analytic() {
    let model = Model::from_urdf_file(asset("test/pendulum.urdf")).unwrap();
    let mut data = Data::new(&model);
    let (m, l, iyy, g) = (0.5, 0.3, 0.015, 9.81);
    let mut r = rng(6);
    for _ in 0..20 {
        let mut q = neutral(&model);
        let th = rand_vec(&mut r, 1, 3.0)[0];
        q[7] = th;
        let mut v = DVector::zeros(7);
        v[6] = rand_vec(&mut r, 1, 4.0)[0];
        let mut a = DVector::zeros(7);
        a[6] = rand_vec(&mut r, 1, 10.0)[0];
        let tau = rnea(&model, &mut data, &q, &v, &a, None).unwrap();
        let expect = (m * l * l + iyy) * a[6] + m * g * l * th.sin();
        assert!((tau[6] - expect).abs() < 1e-12, "{} vs {expect}", tau[6]);
        crba(&model, &mut data, &q).unwrap();
        assert!((data.M[(6, 6)] - (m * l * l + iyy)).abs() < 1e-14);
        // The tip (fixed frame at 2 l) moves on a circle of radius 2 l.
        forward_kinematics(&model, &mut data, &q).unwrap();
        let p = data.oMf[model.frame_id("tip").unwrap()].translation;
        assert!((p - Vector3::new(-2.0 * l * th.sin(), 0.0, -2.0 * l * th.cos())).amax() < 1e-14);
        assert!(
            (center_of_mass(&model, &mut data, &q).unwrap()
                - Vector3::new(-l * th.sin(), 0.0, -l * th.cos()) * (m / 2.5))
                .amax()
                < 1e-14
        );
    }
}

#[test]
fn integrate_difference_roundtrip_and_random_within_limits() {
    for (name, model) in robots() {
        let mut r = rng(7);
        for _ in 0..STATES {
            let q = random(&model, &mut r);
            for j in &model.joints[1..] {
                let x = q[j.idx_q];
                assert!(
                    x >= model.lower_position_limit[j.idx_q] - 1e-12
                        || model.lower_position_limit[j.idx_q].is_infinite()
                );
                assert!(
                    x <= model.upper_position_limit[j.idx_q] + 1e-12
                        || model.upper_position_limit[j.idx_q].is_infinite()
                );
            }
            let n: f64 = (3..7).map(|k| q[k] * q[k]).sum();
            assert!((n - 1.0).abs() < 1e-12);
            let v = rand_vec(&mut r, model.nv, 1.0);
            let mut q1 = DVector::zeros(model.nq);
            integrate(&model, &q, &v, &mut q1).unwrap();
            let mut d = DVector::zeros(model.nv);
            difference(&model, &q, &q1, &mut d).unwrap();
            assert!(
                close(d.as_slice(), v.as_slice(), 1e-10),
                "{name}: difference(integrate)"
            );
            difference(&model, &q, &q, &mut d).unwrap();
            assert!(d.amax() < 1e-12);
        }
        let q0 = neutral(&model);
        assert_eq!(q0[6], 1.0);
        assert_eq!(q0.len(), model.nq);
    }
}

#[test]
fn nan_and_size_errors_name_the_element() {
    let model = Model::from_urdf_file(asset("magneto.urdf")).unwrap();
    let mut data = Data::new(&model);
    let q = neutral(&model);
    let v = DVector::zeros(model.nv);
    let mut bad_q = q.clone();
    bad_q[12] = f64::NAN;
    let mut bad_v = v.clone();
    bad_v[7] = f64::INFINITY;
    assert_eq!(
        aba(&model, &mut data, &bad_q, &v, &v, None).unwrap_err(),
        ModelError::NonFinite {
            what: "q",
            index: 12
        }
    );
    assert_eq!(
        rnea(&model, &mut data, &q, &bad_v, &v, None).unwrap_err(),
        ModelError::NonFinite {
            what: "v",
            index: 7
        }
    );
    assert!(matches!(
        crba(&model, &mut data, &bad_q),
        Err(ModelError::NonFinite {
            what: "q",
            index: 12
        })
    ));
    assert!(matches!(
        forward_kinematics(&model, &mut data, &bad_q),
        Err(ModelError::NonFinite { .. })
    ));
    assert!(matches!(
        nonlinear_effects(&model, &mut data, &q, &bad_v),
        Err(ModelError::NonFinite { what: "v", .. })
    ));
    assert!(matches!(
        centroidal_map_bias(&model, &mut data, &q, &bad_v),
        Err(ModelError::NonFinite { what: "v", .. })
    ));
    let mut out = DVector::zeros(model.nq);
    assert!(matches!(
        integrate(&model, &q, &bad_v, &mut out),
        Err(ModelError::NonFinite {
            what: "v",
            index: 7
        })
    ));
    let short = DVector::zeros(3);
    assert!(matches!(
        crba(&model, &mut data, &short),
        Err(ModelError::DimensionMismatch {
            what: "q",
            expected: 31,
            got: 3
        })
    ));
    let mut zq = q.clone();
    for k in 3..7 {
        zq[k] = 0.0;
    }
    assert_eq!(
        crba(&model, &mut data, &zq).unwrap_err(),
        ModelError::ZeroQuaternion
    );
    let mut jac = Matrix6xX::zeros(model.nv);
    assert!(matches!(
        frame_jacobian(&model, &data, 10_000, ReferenceFrame::World, &mut jac),
        Err(ModelError::UnknownFrame { .. })
    ));
    let fext = vec![Force::zero(); 3];
    assert!(matches!(
        rnea(&model, &mut data, &q, &v, &v, Some(&fext)),
        Err(ModelError::DimensionMismatch { what: "fext", .. })
    ));
    // A non-normalised quaternion is normalised, not rejected.
    let mut q2 = q.clone();
    q2[6] = 3.0;
    crba(&model, &mut data, &q2).unwrap();
    assert!(data.M.iter().all(|x| x.is_finite()));
}

#[test]
fn set_body_inertia_keeps_algorithms_consistent() {
    let mut model = Model::from_urdf_file(asset("magneto.urdf")).unwrap();
    let mut data = Data::new(&model);
    let mut r = rng(8);
    let q = random(&model, &mut r);
    let mut payload = model.inertias[0];
    payload.mass += 0.5;
    model.set_body_inertia(0, payload).unwrap();
    let mut data2 = Data::new(&model);
    crba(&model, &mut data2, &q).unwrap();
    let zero = DVector::zeros(model.nv);
    for k in [0, 2, 5, 9] {
        let mut e = DVector::zeros(model.nv);
        e[k] = 1.0;
        let t = rnea_no_gravity(&model, &mut data, &q, &zero, &e).unwrap();
        assert!(close(t.as_slice(), data2.M.column(k).as_slice(), 1e-12));
    }
    assert!(model.set_body_inertia(999, payload).is_err());
}

//! Identities of the spatial algebra (`climb_core::spatial`), checked with proptest.

use climb_core::CoreError;
use climb_core::spatial::{
    Force, Inertia, InertiaViolation, Motion, Se3, exp3, exp6, log3, log6, quat_exp,
    quat_from_xyzw, quat_log, quat_to_xyzw, skew,
};
use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(|a| Vector3::new(a[0], a[1], a[2]))
}

fn se3() -> impl Strategy<Value = Se3> {
    (vec3(3.0), vec3(2.0)).prop_map(|(w, t)| Se3::new(exp3(&w), t))
}

fn motion() -> impl Strategy<Value = Motion> {
    (vec3(2.0), vec3(2.0)).prop_map(|(a, b)| Motion::new(a, b))
}

fn force() -> impl Strategy<Value = Force> {
    (vec3(2.0), vec3(2.0)).prop_map(|(a, b)| Force::new(a, b))
}

/// Physically valid inertia: random principal moments satisfying the triangle inequality,
/// random orientation and CoM.
fn inertia() -> impl Strategy<Value = Inertia> {
    (
        0.1..5.0f64,
        vec3(0.5),
        vec3(3.0),
        prop::array::uniform3(0.1..1.0f64),
    )
        .prop_map(|(m, c, w, a)| {
            // Moments of a solid box with half extents a: always satisfy the triangle inequality.
            let d = Matrix3::from_diagonal(&Vector3::new(
                m * (a[1] * a[1] + a[2] * a[2]) / 3.0,
                m * (a[0] * a[0] + a[2] * a[2]) / 3.0,
                m * (a[0] * a[0] + a[1] * a[1]) / 3.0,
            ));
            let r = exp3(&w);
            Inertia::new(m, c, r * d * r.transpose())
        })
}

fn close6(a: &Vector6<f64>, b: &Vector6<f64>, tol: f64) -> bool {
    (a - b).amax() <= tol * (1.0 + a.amax().max(b.amax()))
}

proptest! {
    #[test]
    fn composition_and_inverse(a in se3(), b in se3(), p in vec3(2.0)) {
        let ab = a * b;
        prop_assert!((ab.act_point(&p) - a.act_point(&b.act_point(&p))).amax() < 1e-12);
        let id = a * a.inverse();
        prop_assert!((id.rotation - Matrix3::identity()).amax() < 1e-12);
        prop_assert!(id.translation.amax() < 1e-12);
        let ic = a.inverse_compose(&b);
        let ic2 = a.inverse() * b;
        prop_assert!((ic.rotation - ic2.rotation).amax() < 1e-12);
        prop_assert!((ic.translation - ic2.translation).amax() < 1e-12);
        prop_assert!((a.inv_act_point(&a.act_point(&p)) - p).amax() < 1e-12);
    }

    #[test]
    fn adjoint_of_composition(a in se3(), b in se3(), m in motion(), f in force()) {
        let ab = a * b;
        prop_assert!((ab.action_matrix() - a.action_matrix() * b.action_matrix()).amax() < 1e-11);
        prop_assert!(close6(&ab.act_motion(&m).to_vector(), &a.act_motion(&b.act_motion(&m)).to_vector(), 1e-12));
        prop_assert!(close6(&ab.act_force(&f).to_vector(), &a.act_force(&b.act_force(&f)).to_vector(), 1e-12));
        // Matrices agree with the vector actions.
        prop_assert!(close6(&(a.action_matrix() * m.to_vector()), &a.act_motion(&m).to_vector(), 1e-12));
        prop_assert!(close6(&(a.dual_action_matrix() * f.to_vector()), &a.act_force(&f).to_vector(), 1e-12));
        prop_assert!(close6(&(a.action_matrix_inverse() * m.to_vector()), &a.inv_act_motion(&m).to_vector(), 1e-12));
        // X* = X^-T.
        let xinv_t = a.action_matrix().try_inverse().unwrap().transpose();
        prop_assert!((xinv_t - a.dual_action_matrix()).amax() < 1e-10);
        prop_assert!(close6(&a.inv_act_force(&a.act_force(&f)).to_vector(), &f.to_vector(), 1e-12));
    }

    #[test]
    fn power_is_invariant(a in se3(), m in motion(), f in force()) {
        let p0 = m.dot(&f);
        let p1 = a.act_motion(&m).dot(&a.act_force(&f));
        prop_assert!((p0 - p1).abs() < 1e-11 * (1.0 + p0.abs()));
    }

    #[test]
    fn cross_product_duality(m in motion(), m2 in motion(), f in force(), a in se3()) {
        // <m x m2, f> = -<m2, m x* f>
        let lhs = m.cross_motion(&m2).dot(&f);
        let rhs = -m2.dot(&m.cross_force(&f));
        prop_assert!((lhs - rhs).abs() < 1e-11);
        // m x m = 0, and the cross product commutes with transforms.
        prop_assert!(m.cross_motion(&m).to_vector().amax() < 1e-12);
        let l = a.act_motion(&m.cross_motion(&m2));
        let r = a.act_motion(&m).cross_motion(&a.act_motion(&m2));
        prop_assert!(close6(&l.to_vector(), &r.to_vector(), 1e-11));
        let l = a.act_force(&m.cross_force(&f));
        let r = a.act_motion(&m).cross_force(&a.act_force(&f));
        prop_assert!(close6(&l.to_vector(), &r.to_vector(), 1e-11));
    }

    #[test]
    fn skew_is_cross(a in vec3(3.0), b in vec3(3.0)) {
        prop_assert!((skew(&a) * b - a.cross(&b)).amax() < 1e-13);
        prop_assert!((skew(&a) + skew(&a).transpose()).amax() == 0.0);
    }

    #[test]
    fn inertia_matrix_consistency(i in inertia(), m in motion(), x in se3()) {
        prop_assert!(i.check().is_none());
        prop_assert!(close6(&(i.matrix() * m.to_vector()), &i.mul_motion(&m).to_vector(), 1e-12));
        // Transform: I_A = X*_AB I_B X_AB^-1.
        let ia = i.transformed(&x);
        let expect = x.dual_action_matrix() * i.matrix() * x.action_matrix_inverse();
        prop_assert!((ia.matrix() - expect).amax() < 1e-10);
        let back = ia.inv_transformed(&x);
        prop_assert!((back.matrix() - i.matrix()).amax() < 1e-10);
        // Momentum transforms as a force.
        let h = ia.mul_motion(&x.act_motion(&m));
        prop_assert!(close6(&h.to_vector(), &x.act_force(&i.mul_motion(&m)).to_vector(), 1e-10));
        // Symmetric positive definite 6x6.
        let mm = i.matrix();
        prop_assert!((mm - mm.transpose()).amax() < 1e-12);
        prop_assert!(mm.cholesky().is_some());
        prop_assert!(i.kinetic_energy(&m) >= 0.0);
    }

    #[test]
    fn inertia_shift_and_sum(i in inertia(), j in inertia(), d in vec3(1.0)) {
        // Shifting = transforming by a pure translation to the new origin.
        let s = i.shifted(&d);
        let t = i.transformed(&Se3::from_translation(d).inverse());
        prop_assert!((s.matrix() - t.matrix()).amax() < 1e-11);
        // Parallel axis: I_O = I_c + m (|c|^2 I - c c^T).
        let c = i.com;
        let pa = i.rotational + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * i.mass;
        prop_assert!((i.rotational_at_origin() - pa).amax() < 1e-12);
        // The sum of inertias is the sum of the 6x6 matrices.
        let k = i + j;
        prop_assert!((k.matrix() - (i.matrix() + j.matrix())).amax() < 1e-11);
        prop_assert!(k.check().is_none());
    }

    #[test]
    fn exp_log_roundtrip(w in vec3(3.0), v in vec3(2.0)) {
        prop_assume!(w.norm() < std::f64::consts::PI - 1e-3);
        prop_assert!((log3(&exp3(&w)) - w).amax() < 1e-9);
        prop_assert!((quat_log(&quat_exp(&w)) - w).amax() < 1e-9);
        let r = exp3(&w);
        prop_assert!((quat_exp(&w).to_rotation_matrix().into_inner() - r).amax() < 1e-12);
        prop_assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-12);
        let nu = Motion::new(v, w);
        let back = log6(&exp6(&nu));
        prop_assert!(close6(&back.to_vector(), &nu.to_vector(), 1e-9));
        // exp6 agrees with a fine Euler integration of the body twist.
        let n = 2000;
        let mut x = Se3::identity();
        for _ in 0..n {
            let step = Se3::new(exp3(&(w / n as f64)), v / n as f64);
            x = x * step;
        }
        prop_assert!((x.translation - exp6(&nu).translation).amax() < 5e-3);
    }

    #[test]
    fn quaternion_boundary(xyzw in prop::array::uniform4(-1.0..1.0f64)) {
        let n = xyzw.iter().map(|x| x * x).sum::<f64>().sqrt();
        prop_assume!(n > 1e-3);
        let q = quat_from_xyzw(&xyzw).unwrap();
        let back = quat_to_xyzw(&q);
        for k in 0..4 {
            prop_assert!((back[k] - xyzw[k] / n).abs() < 1e-12);
        }
    }
}

#[test]
fn small_angle_exp_log() {
    let w = Vector3::new(1e-9, -2e-9, 3e-9);
    assert!((log3(&exp3(&w)) - w).amax() < 1e-18);
    assert!((quat_log(&quat_exp(&w)) - w).amax() < 1e-18);
    let nu = Motion::new(Vector3::new(0.1, 0.2, 0.3), w);
    assert!((log6(&exp6(&nu)).to_vector() - nu.to_vector()).amax() < 1e-14);
    // Rotation by pi about z.
    let w = Vector3::new(0.0, 0.0, std::f64::consts::PI);
    assert!((log3(&exp3(&w)).norm() - std::f64::consts::PI).abs() < 1e-9);
}

#[test]
fn quaternion_bad_input() {
    assert!(matches!(
        quat_from_xyzw(&[0.0, f64::NAN, 0.0, 1.0]),
        Err(CoreError::NonFinite { index: 1, .. })
    ));
    assert!(matches!(
        quat_from_xyzw(&[0.0; 4]),
        Err(CoreError::InvalidParameter { .. })
    ));
    // x, y, z, w order: (0, 0, 1, 0) is a rotation by pi about z.
    let q = quat_from_xyzw(&[0.0, 0.0, 1.0, 0.0]).unwrap();
    let p = q * Vector3::new(1.0, 0.0, 0.0);
    assert!((p - Vector3::new(-1.0, 0.0, 0.0)).amax() < 1e-15);
}

#[test]
fn inertia_validity_errors() {
    let c = Vector3::zeros();
    let err = |m: f64, i: Matrix3<f64>| match Inertia::try_new(m, c, i) {
        Err(CoreError::NonPhysicalInertia(v)) => Some(v),
        _ => None,
    };
    let good = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.5));
    assert!(Inertia::try_new(1.0, c, good).is_ok());
    assert!(matches!(
        err(0.0, good),
        Some(InertiaViolation::NonPositiveMass { .. })
    ));
    assert!(matches!(
        err(-1.0, good),
        Some(InertiaViolation::NonPositiveMass { .. })
    ));
    assert!(matches!(
        err(f64::NAN, good),
        Some(InertiaViolation::NonFinite)
    ));
    let indefinite = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    assert!(matches!(
        err(1.0, indefinite),
        Some(InertiaViolation::NotPositiveDefinite { .. })
    ));
    // The reference URDF's rank-one foot inertia (all entries 1e-9) is not positive definite.
    let rank_one = Matrix3::from_element(1e-9);
    assert!(matches!(
        err(1e-6, rank_one),
        Some(InertiaViolation::NotPositiveDefinite { .. })
    ));
    let triangle = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0));
    assert!(matches!(
        err(1.0, triangle),
        Some(InertiaViolation::TriangleInequality { .. })
    ));
    let mut asym = good;
    asym[(0, 1)] = 0.1;
    assert!(matches!(
        err(1.0, asym),
        Some(InertiaViolation::Asymmetric { .. })
    ));
    // The message names the violation.
    let msg = Inertia::try_new(1.0, c, triangle).unwrap_err().to_string();
    assert!(msg.contains("triangle inequality"), "{msg}");
}

#[test]
fn rpy_is_urdf_fixed_axis_order() {
    // URDF: R = Rz(yaw) Ry(pitch) Rx(roll).
    let (r, p, y) = (0.3, -0.7, 1.1);
    let x = Se3::from_rpy_xyz([r, p, y], [1.0, 2.0, 3.0]);
    let rz = exp3(&Vector3::new(0.0, 0.0, y));
    let ry = exp3(&Vector3::new(0.0, p, 0.0));
    let rx = exp3(&Vector3::new(r, 0.0, 0.0));
    assert!((x.rotation - rz * ry * rx).amax() < 1e-15);
    assert_eq!(x.translation, Vector3::new(1.0, 2.0, 3.0));
    assert!(x.orthonormality_error() < 1e-15);
    assert!((x.quaternion().to_rotation_matrix().into_inner() - x.rotation).amax() < 1e-15);
}

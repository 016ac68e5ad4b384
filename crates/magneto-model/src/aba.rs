//! Articulated-body algorithm: forward dynamics.

use crate::data::Data;
use crate::error::ModelError;
use crate::kinematics::placements_pass;
use crate::model::{Model, check_vec};
use crate::rnea::check_external_forces;
use climb_core::spatial::{Force, Motion, Se3};
use nalgebra::{DVector, Matrix3, Matrix6, Vector3, Vector6};

/// `R M R^T` for a symmetric `M` (45 multiplications).
#[inline(always)]
fn rotate_sym(r: &Matrix3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    let a = r * m;
    let mut out = Matrix3::zeros();
    for i in 0..3 {
        for j in i..3 {
            let v = a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)];
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
    out
}

/// `[t]x M`, column by column.
#[inline(always)]
fn skew_mul(t: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        t.cross(&m.column(0).into_owned()),
        t.cross(&m.column(1).into_owned()),
        t.cross(&m.column(2).into_owned()),
    ])
}

/// `X* Ia X^-1` for `X = X_{parent, i}`, i.e. `Xf Ia Xf^T` with `Xf = [[R, 0], [P R, R]]` the
/// force action matrix (`P = [t]x`), for a symmetric `Ia = [[A, B], [B^T, C]]`, blockwise:
/// with `A' = R A R^T`, `B' = R B R^T`, `C' = R C R^T`: top-left `A'`, top-right
/// `B' - A' P = B' + (P A')^T`, bottom-right `C' + P B' + (P B')^T - P A' P`, where
/// `P A' P = -(P (P A')^T)^T`.
#[inline(always)]
fn transform_articulated(x: &Se3, ia: &Matrix6<f64>) -> Matrix6<f64> {
    let r = &x.rotation;
    let t = &x.translation;
    let a: Matrix3<f64> = ia.fixed_view::<3, 3>(0, 0).into_owned();
    let b: Matrix3<f64> = ia.fixed_view::<3, 3>(0, 3).into_owned();
    let c: Matrix3<f64> = ia.fixed_view::<3, 3>(3, 3).into_owned();
    let ra = rotate_sym(r, &a);
    let rb = r * b * r.transpose();
    let rc = rotate_sym(r, &c);
    let pa = skew_mul(t, &ra);
    let b2 = rb + pa.transpose();
    let pb = skew_mul(t, &rb);
    let papa = skew_mul(t, &pa.transpose());
    let c2 = rc + pb + pb.transpose() + papa.transpose();
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&ra);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b2);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&b2.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&c2);
    out
}

#[inline]
fn force_vec(f: &Force) -> Vector6<f64> {
    f.to_vector()
}

/// Forward dynamics (ABA, Featherstone RBDA table 7.1): `ddq = M^-1 (tau - C v - g +
/// sum_i J_i^T fext_i)` into `data.ddq` (base part: spatial acceleration of `B` in `B`).
///
/// `fext` as in [`crate::rnea()`] (per joint body, in `J_i`). Viscous joint damping is not
/// applied (subtract `damping .* v` from `tau` to include it). Fills `data.liMi`, `data.oMi`,
/// `data.v`, `data.c`, `data.Ia`, `data.pa`, `data.U`, `data.Dinv`, `data.u`,
/// `data.a_gf` (accelerations minus gravity) and `data.a`.
///
/// Returns a borrow of `data.ddq` (no copy, no allocation); it does not touch `data.M`, so a
/// mass matrix copied out of [`crate::crba()`] stays valid.
///
/// # Errors
/// Size and finiteness of `q`, `v`, `tau`, `fext`; [`ModelError::SingularInertia`] if a
/// joint drives no mass.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    fext: Option<&[Force]>,
) -> Result<&'d DVector<f64>, ModelError> {
    model.check_q(q)?;
    check_vec("v", v, model.nv)?;
    check_vec("tau", tau, model.nv)?;
    check_external_forces(model, fext)?;
    placements_pass(model, data, q);
    let nj = model.njoints();
    // Pass 1: velocities, bias accelerations, body inertias and bias forces.
    data.v[0] = Motion::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    );
    data.c[0] = Motion::zero();
    for i in 0..nj {
        if i > 0 {
            let p = model.parents[i];
            let vj = model.subspaces[i] * v[model.joints[i].idx_v];
            let vi = data.liMi[i].inv_act_motion(&data.v[p]) + vj;
            data.v[i] = vi;
            data.c[i] = vi.cross_motion(&vj);
        }
        let y = &model.inertias[i];
        data.Ia[i] = model.inertia_matrices[i];
        let mut pa = data.v[i].cross_force(&y.mul_motion(&data.v[i]));
        if let Some(f) = fext {
            pa -= f[i];
        }
        data.pa[i] = force_vec(&pa);
    }
    // Pass 2: articulated inertias, leaf to root.
    for i in (1..nj).rev() {
        let s = model.subspaces[i].to_vector();
        let ia = data.Ia[i];
        let u_vec = ia * s;
        let d = s.dot(&u_vec);
        if !(d > 0.0 && d.is_finite()) {
            return Err(ModelError::SingularInertia {
                joint: model.joints[i].name.clone(),
            });
        }
        let dinv = 1.0 / d;
        let ui = tau[model.joints[i].idx_v] - s.dot(&data.pa[i]);
        data.U[i] = u_vec;
        data.Dinv[i] = dinv;
        data.u[i] = ui;
        let ia_a = ia - u_vec * u_vec.transpose() * dinv;
        let pa_a = data.pa[i] + ia_a * data.c[i].to_vector() + u_vec * (ui * dinv);
        let p = model.parents[i];
        let x = &data.liMi[i];
        let t = transform_articulated(x, &ia_a);
        data.Ia[p] += t;
        let fp = x.act_force(&Force::from_vector(&pa_a));
        data.pa[p] += fp.to_vector();
    }
    // Root: Ia_0 a_gf_0 = tau_0 - pa_0.
    let rhs = tau.fixed_rows::<6>(0).into_owned() - data.pa[0];
    let chol = data.Ia[0]
        .cholesky()
        .ok_or_else(|| ModelError::SingularInertia {
            joint: model.joints[0].name.clone(),
        })?;
    let a0 = chol.solve(&rhs);
    let g = data.oMi[0].inv_act_motion(&model.gravity_motion());
    data.a_gf[0] = Motion::from_vector(&a0);
    data.a[0] = data.a_gf[0] + g;
    let a0v = data.a[0].to_vector();
    data.ddq.fixed_rows_mut::<6>(0).copy_from(&a0v);
    // Pass 3: accelerations, root to leaf.
    for i in 1..nj {
        let p = model.parents[i];
        let mut ai = data.liMi[i].inv_act_motion(&data.a_gf[p]) + data.c[i];
        let qdd = data.Dinv[i] * (data.u[i] - data.U[i].dot(&ai.to_vector()));
        ai += model.subspaces[i] * qdd;
        data.a_gf[i] = ai;
        data.ddq[model.joints[i].idx_v] = qdd;
    }
    // Accelerations without gravity.
    for i in 1..nj {
        let gi = data.oMi[i].inv_act_motion(&model.gravity_motion());
        data.a[i] = data.a_gf[i] + gi;
    }
    Ok(&data.ddq)
}

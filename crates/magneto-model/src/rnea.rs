//! Recursive Newton-Euler inverse dynamics, nonlinear effects and generalized gravity.

use crate::data::Data;
use crate::error::ModelError;
use crate::kinematics::placements_pass;
use crate::model::{Model, check_vec};
use climb_core::spatial::{Force, Motion};
use nalgebra::{DVector, Vector3};

/// Checks an external-force slice (one force per joint body, in its joint frame).
pub(crate) fn check_external_forces(
    model: &Model,
    fext: Option<&[Force]>,
) -> Result<(), ModelError> {
    if let Some(f) = fext {
        if f.len() != model.njoints() {
            return Err(ModelError::DimensionMismatch {
                what: "fext",
                expected: model.njoints(),
                got: f.len(),
            });
        }
        if let Some(index) = f.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "fext",
                index,
            });
        }
    }
    Ok(())
}

/// The RNEA passes over `liMi` (already computed); `v`/`a` `None` mean zero. Writes `out`.
pub(crate) fn rnea_passes(
    model: &Model,
    data: &mut Data,
    v: Option<&DVector<f64>>,
    a: Option<&DVector<f64>>,
    gravity: bool,
    fext: Option<&[Force]>,
    out: &mut DVector<f64>,
) {
    let nj = model.njoints();
    let g = if gravity {
        data.oMi[0].inv_act_motion(&model.gravity_motion())
    } else {
        Motion::zero()
    };
    let seg = |x: Option<&DVector<f64>>| match x {
        Some(x) => Motion::new(
            Vector3::new(x[0], x[1], x[2]),
            Vector3::new(x[3], x[4], x[5]),
        ),
        None => Motion::zero(),
    };
    data.v[0] = seg(v);
    data.a_gf[0] = seg(a) - g;
    let y0 = &model.inertias[0];
    let h0 = y0.mul_motion(&data.v[0]);
    data.f[0] = y0.mul_motion(&data.a_gf[0]) + data.v[0].cross_force(&h0);
    for i in 1..nj {
        let p = model.parents[i];
        let k = model.joints[i].idx_v;
        let s = model.subspaces[i];
        let x = &data.liMi[i];
        let mut ag = x.inv_act_motion(&data.a_gf[p]);
        if let Some(a) = a {
            ag += s * a[k];
        }
        let y = &model.inertias[i];
        if let Some(v) = v {
            let vj = s * v[k];
            let vi = x.inv_act_motion(&data.v[p]) + vj;
            ag += vi.cross_motion(&vj);
            data.v[i] = vi;
            data.f[i] = y.mul_motion(&ag) + vi.cross_force(&y.mul_motion(&vi));
        } else {
            data.v[i] = Motion::zero();
            data.f[i] = y.mul_motion(&ag);
        }
        data.a_gf[i] = ag;
    }
    if let Some(fext) = fext {
        for i in 0..nj {
            data.f[i] -= fext[i];
        }
    }
    for i in (1..nj).rev() {
        let p = model.parents[i];
        out[model.joints[i].idx_v] = model.subspaces[i].dot(&data.f[i]);
        let fp = data.liMi[i].act_force(&data.f[i]);
        data.f[p] += fp;
    }
    let f0 = data.f[0].to_vector();
    out.fixed_rows_mut::<6>(0).copy_from(&f0);
}

/// Inverse dynamics (RNEA, Featherstone RBDA table 5.1): `tau = M(q) a + C(q, v) v + g(q) -
/// sum_i J_i^T fext_i`, written to `data.tau` (and returned by reference).
///
/// `fext`: optional external force on each joint's body (`njoints` entries), expressed in
/// that joint's frame `J_i`. Fills `data.liMi`, `data.oMi`, `data.v`,
/// `data.a_gf` (accelerations minus gravity) and `data.f` (joint forces, in `J_i`).
///
/// # Errors
/// Size and finiteness of `q`, `v`, `a`, `fext` ([`ModelError::DimensionMismatch`],
/// [`ModelError::NonFinite`], [`ModelError::ZeroQuaternion`]).
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
    fext: Option<&[Force]>,
) -> Result<&'d DVector<f64>, ModelError> {
    model.check_q(q)?;
    check_vec("v", v, model.nv)?;
    check_vec("a", a, model.nv)?;
    check_external_forces(model, fext)?;
    placements_pass(model, data, q);
    let mut out = std::mem::replace(&mut data.tau, DVector::zeros(0));
    rnea_passes(model, data, Some(v), Some(a), true, fext, &mut out);
    data.tau = out;
    Ok(&data.tau)
}

/// Nonlinear effects `C(q, v) v + g(q)` (RNEA with zero acceleration), into `data.nle`.
///
/// # Errors
/// As [`rnea()`].
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<&'d DVector<f64>, ModelError> {
    model.check_q(q)?;
    check_vec("v", v, model.nv)?;
    placements_pass(model, data, q);
    let mut out = std::mem::replace(&mut data.nle, DVector::zeros(0));
    rnea_passes(model, data, Some(v), None, true, None, &mut out);
    data.nle = out;
    Ok(&data.nle)
}

/// Generalized gravity `g(q)` (RNEA with zero velocity and acceleration), into `data.g`.
///
/// # Errors
/// As [`rnea()`].
pub fn generalized_gravity<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> Result<&'d DVector<f64>, ModelError> {
    model.check_q(q)?;
    placements_pass(model, data, q);
    let mut out = std::mem::replace(&mut data.g, DVector::zeros(0));
    rnea_passes(model, data, None, None, true, None, &mut out);
    data.g = out;
    Ok(&data.g)
}

/// RNEA without gravity (used by tests and by `C(q, v) v` alone), into `data.tau`.
///
/// # Errors
/// As [`rnea()`].
pub fn rnea_no_gravity<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> Result<&'d DVector<f64>, ModelError> {
    model.check_q(q)?;
    check_vec("v", v, model.nv)?;
    check_vec("a", a, model.nv)?;
    placements_pass(model, data, q);
    let mut out = std::mem::replace(&mut data.tau, DVector::zeros(0));
    rnea_passes(model, data, Some(v), Some(a), false, None, &mut out);
    data.tau = out;
    Ok(&data.tau)
}

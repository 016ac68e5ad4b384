//! Centre of mass and its Jacobian.

use crate::data::Data;
use crate::error::ModelError;
use crate::kinematics::{placements_pass, velocity_pass, world_subspace};
use crate::model::{Model, check_vec};
use nalgebra::{DVector, Vector3};

/// Backward pass accumulating, in `data.oYcrb[i]`, the subtree mass (kg) and the subtree
/// mass-weighted world CoM position `sum m_k p_WCk` (stored in `h`, kg m).
fn subtree_mass_moments(model: &Model, data: &mut Data) {
    for i in 0..model.njoints() {
        let y = &model.inertias_o[i];
        let o = &mut data.oYcrb[i];
        o.m = y.m;
        o.h = data.oMi[i].rotation * y.h + data.oMi[i].translation * y.m;
    }
    for i in (1..model.njoints()).rev() {
        let p = model.parents[i];
        let (m, h) = (data.oYcrb[i].m, data.oYcrb[i].h);
        data.oYcrb[p].m += m;
        data.oYcrb[p].h += h;
    }
}

/// Centre of mass `p_WG` (m), written to `data.com` and returned; runs the position
/// kinematics: `p_WG = sum_i m_i p_WCi / sum_i m_i`.
///
/// # Errors
/// As [`crate::forward_kinematics`].
pub fn center_of_mass(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<Vector3<f64>, ModelError> {
    model.check_q(q)?;
    data.check_mass()?;
    placements_pass(model, data, q);
    let mut mc = Vector3::zeros();
    for i in 0..model.njoints() {
        let y = &model.inertias[i];
        mc += data.oMi[i].act_point(&y.com) * y.mass;
    }
    data.com = mc / data.mass;
    Ok(data.com)
}

/// Centre of mass of the subtree of joint `j` (the bodies of `j..model.subtree_end[j]`; world,
/// m) at the joint placements `data.oMi` computed last (by [`crate::forward_kinematics`] or
/// any other algorithm with a `q` argument): `sum_i m_i p_WCi / sum_i m_i` over the subtree,
/// for example one leg of a legged robot. Joint 0 gives the whole robot's CoM. Allocation-free
/// unless it fails.
///
/// # Errors
/// [`ModelError::UnknownJoint`] (named `#j`) for `j >= model.njoints()`;
/// [`ModelError::ZeroMass`] when the subtree has no mass.
pub fn subtree_center_of_mass_at_placements(
    model: &Model,
    data: &Data,
    j: usize,
) -> Result<Vector3<f64>, ModelError> {
    if j >= model.njoints() {
        return Err(ModelError::UnknownJoint {
            name: format!("#{j}"),
        });
    }
    let (mut m, mut mc) = (0.0, Vector3::zeros());
    for i in j..model.subtree_end[j] {
        let y = &model.inertias[i];
        mc += data.oMi[i].act_point(&y.com) * y.mass;
        m += y.mass;
    }
    if m > 0.0 {
        Ok(mc / m)
    } else {
        Err(ModelError::ZeroMass)
    }
}

/// Centre of mass and its velocity (world axes, m and m/s) into `data.com` and `data.vcom`;
/// runs the velocity kinematics.
///
/// # Errors
/// As [`crate::forward_kinematics_velocity`].
pub fn center_of_mass_velocity(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), ModelError> {
    model.check_q(q)?;
    data.check_mass()?;
    check_vec("v", v, model.nv)?;
    placements_pass(model, data, q);
    velocity_pass(model, data, v);
    center_of_mass_velocity_at_kinematics(model, data)
}

/// [`center_of_mass_velocity`] at the joint placements `data.oMi` and body velocities `data.v`
/// computed last by [`crate::forward_kinematics_velocity`] (or
/// [`crate::forward_kinematics_acceleration`], or [`center_of_mass_velocity`]), without
/// recomputing them: the same `data.com` and `data.vcom` for that `(q, v)`.
///
/// # Errors
/// [`ModelError::ZeroMass`].
pub fn center_of_mass_velocity_at_kinematics(
    model: &Model,
    data: &mut Data,
) -> Result<(), ModelError> {
    data.check_mass()?;
    let mut mc = Vector3::zeros();
    let mut mv = Vector3::zeros();
    for i in 0..model.njoints() {
        let y = &model.inertias[i];
        let x = &data.oMi[i];
        let vi = &data.v[i];
        mc += x.act_point(&y.com) * y.mass;
        mv += x.rotation * (vi.linear + vi.angular.cross(&y.com)) * y.mass;
    }
    data.com = mc / data.mass;
    data.vcom = mv / data.mass;
    Ok(())
}

/// Jacobian of the centre of mass (3 x nv, world axes) into `data.Jcom`, with `data.com`;
/// runs the position kinematics. Column of dof `k` of joint `j` with world twist `(v0, w)`:
/// `(m_sub v0 + w x sum_sub m p) / m_total` over the subtree of `j`.
///
/// # Errors
/// As [`crate::forward_kinematics`].
pub fn jacobian_center_of_mass(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<(), ModelError> {
    model.check_q(q)?;
    data.check_mass()?;
    placements_pass(model, data, q);
    jacobian_center_of_mass_at_placements(model, data)
}

/// [`jacobian_center_of_mass`] at the joint placements `data.oMi` computed last (by
/// [`crate::forward_kinematics`] or any other algorithm with a `q` argument), without
/// recomputing them: the same `data.Jcom` and `data.com` for that `q` (`data.oYcrb` is
/// overwritten with the subtree mass moments).
///
/// # Errors
/// [`ModelError::ZeroMass`].
pub fn jacobian_center_of_mass_at_placements(
    model: &Model,
    data: &mut Data,
) -> Result<(), ModelError> {
    data.check_mass()?;
    subtree_mass_moments(model, data);
    let inv_m = 1.0 / data.mass;
    data.com = data.oYcrb[0].h * inv_m;
    // Free-flyer: linear columns R, angular columns w x (p_WG - p_WB) (m_sub = m_total).
    let x0 = data.oMi[0];
    let r = data.com - x0.translation;
    for k in 0..3 {
        let e = x0.rotation.column(k).into_owned();
        data.Jcom.set_column(k, &e);
        data.Jcom.set_column(3 + k, &e.cross(&r));
    }
    for j in 1..model.njoints() {
        let sw = world_subspace(model, data, j);
        let (v0, w) = (sw.linear, sw.angular);
        let y = &data.oYcrb[j];
        let col = (v0 * y.m + w.cross(&y.h)) * inv_m;
        data.Jcom.set_column(model.joints[j].idx_v, &col);
    }
    Ok(())
}

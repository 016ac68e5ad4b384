//! Centroidal momentum: the centroidal momentum matrix `A_G` (Orin et al. 2013), the momentum
//! `h_G` and the bias `dA_G v`.
//!
//! `h_G` is the spatial momentum of the whole robot about the centre of mass, in world axes
//! (frame `G`), `[linear; angular]`: `h_G = A_G(q) v` and `dh_G/dt = A_G vdot + dA_G v`.

use crate::data::Data;
use crate::error::ModelError;
use crate::kinematics::{acceleration_pass, placements_pass, velocity_pass, world_subspace};
use crate::model::{Model, check_vec};
use climb_core::spatial::{Force, Motion};
use nalgebra::{DVector, Vector3};

/// Shifts a world-frame force/momentum from the world origin to the point `c` (world axes).
#[inline]
fn shift_to(f: &Force, c: &Vector3<f64>) -> Force {
    Force::new(f.linear, f.angular - c.cross(&f.linear))
}

/// Centroidal momentum matrix `A_G` (6 x nv, frame `G`) into `data.Ag`, with `data.com`; runs
/// the position kinematics. Column of dof `k` of joint `j`: the momentum about `G` of the
/// subtree of `j` moving with `j`'s world twist `oMi[j] S_j` (composite inertias in `W`,
/// `data.oYcrb`).
///
/// # Errors
/// As [`crate::forward_kinematics`].
pub fn centroidal_map(model: &Model, data: &mut Data, q: &DVector<f64>) -> Result<(), ModelError> {
    model.check_q(q)?;
    data.check_mass()?;
    placements_pass(model, data, q);
    for i in 0..model.njoints() {
        data.oYcrb[i] = model.inertias_o[i].transformed(&data.oMi[i]);
    }
    for i in (1..model.njoints()).rev() {
        let p = model.parents[i];
        let yi = data.oYcrb[i];
        data.oYcrb[p] += yi;
    }
    let c = data.oYcrb[0].h / data.oYcrb[0].m;
    data.com = c;
    let x0 = data.oMi[0];
    for k in 0..6 {
        let e = x0.rotation.column(k % 3).into_owned();
        let m = if k < 3 {
            Motion::new(e, Vector3::zeros())
        } else {
            Motion::new(x0.translation.cross(&e), e)
        };
        let h = shift_to(&data.oYcrb[0].mul_motion(&m), &c);
        data.Ag.set_column(k, &h.to_vector());
    }
    for j in 1..model.njoints() {
        let m = world_subspace(model, data, j);
        let h = shift_to(&data.oYcrb[j].mul_motion(&m), &c);
        data.Ag.set_column(model.joints[j].idx_v, &h.to_vector());
    }
    Ok(())
}

/// Centroidal momentum `h_G = sum_i X*_{G i} I_i v_i` into `data.hg` (and `data.com`); runs
/// the velocity kinematics. Equal to `A_G v`.
///
/// # Errors
/// As [`crate::forward_kinematics_velocity`].
pub fn centroidal_momentum(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<Force, ModelError> {
    model.check_q(q)?;
    data.check_mass()?;
    check_vec("v", v, model.nv)?;
    placements_pass(model, data, q);
    velocity_pass(model, data, v);
    let mut h = Force::zero();
    let mut mc = Vector3::zeros();
    for i in 0..model.njoints() {
        let y = &model.inertias[i];
        let x = &data.oMi[i];
        h += x.act_force(&y.mul_motion(&data.v[i]));
        mc += x.act_point(&y.com) * y.mass;
    }
    data.com = mc / data.mass;
    data.hg = shift_to(&h, &data.com);
    Ok(data.hg)
}

/// Centroidal bias `dA_G v` (frame `G`; N and N m) into `data.dhg_bias`, with `data.hg` and
/// `data.com`: the rate of change of `h_G` when `vdot = 0`, computed as the sum over bodies of
/// `X*_{G i} (I_i a_i + v_i x* I_i v_i)` with the bias accelerations `a_i` (no gravity).
///
/// # Errors
/// As [`crate::forward_kinematics_velocity`].
pub fn centroidal_map_bias(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<Force, ModelError> {
    model.check_q(q)?;
    data.check_mass()?;
    check_vec("v", v, model.nv)?;
    placements_pass(model, data, q);
    velocity_pass(model, data, v);
    acceleration_pass(model, data, v, None);
    centroidal_map_bias_at_kinematics(model, data)
}

/// [`centroidal_map_bias`] at the joint placements `data.oMi`, body velocities `data.v` and
/// bias accelerations `data.a` computed last by [`crate::forward_kinematics_acceleration`] with
/// a zero acceleration (or by [`centroidal_map_bias`]), without recomputing them: the same
/// `data.dhg_bias`, `data.hg` and `data.com` for that `(q, v)`. With a non-zero acceleration
/// in that call the result includes `A_G vdot`.
///
/// # Errors
/// [`ModelError::ZeroMass`].
pub fn centroidal_map_bias_at_kinematics(
    model: &Model,
    data: &mut Data,
) -> Result<Force, ModelError> {
    data.check_mass()?;
    let mut h = Force::zero();
    let mut dh = Force::zero();
    let mut mc = Vector3::zeros();
    for i in 0..model.njoints() {
        let y = &model.inertias[i];
        let x = &data.oMi[i];
        let vi = &data.v[i];
        let hi = y.mul_motion(vi);
        h += x.act_force(&hi);
        dh += x.act_force(&(y.mul_motion(&data.a[i]) + vi.cross_force(&hi)));
        mc += x.act_point(&y.com) * y.mass;
    }
    data.com = mc / data.mass;
    data.hg = shift_to(&h, &data.com);
    data.dhg_bias = shift_to(&dh, &data.com);
    Ok(data.dhg_bias)
}

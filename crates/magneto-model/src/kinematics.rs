//! Forward kinematics: placements, velocities and accelerations of joints and frames.

use crate::data::Data;
use crate::error::ModelError;
use crate::jacobian::ReferenceFrame;
use crate::model::{AxisKind, JointKind, Model, check_vec};
use climb_core::spatial::{Motion, Se3, skew};
use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};

/// `X_{parent(i), i}(q_i)` for a 1-dof joint: the joint placement times the joint motion
/// (axis-aligned revolute joints rotate two columns of the placement rotation).
#[inline]
pub(crate) fn joint_transform(model: &Model, i: usize, qi: f64) -> Se3 {
    let x = &model.joint_placements[i];
    let r = &x.rotation;
    let rot = |c0: Vector3<f64>, c1: Vector3<f64>, c2: Vector3<f64>| {
        Se3::new(Matrix3::from_columns(&[c0, c1, c2]), x.translation)
    };
    match model.axis_kind[i] {
        AxisKind::RevX => {
            let (s, c) = qi.sin_cos();
            let (a, b) = (r.column(1).into_owned(), r.column(2).into_owned());
            rot(r.column(0).into_owned(), a * c + b * s, b * c - a * s)
        }
        AxisKind::RevY => {
            let (s, c) = qi.sin_cos();
            let (a, b) = (r.column(0).into_owned(), r.column(2).into_owned());
            rot(a * c - b * s, r.column(1).into_owned(), a * s + b * c)
        }
        AxisKind::RevZ => {
            let (s, c) = qi.sin_cos();
            let (a, b) = (r.column(0).into_owned(), r.column(1).into_owned());
            rot(a * c + b * s, b * c - a * s, r.column(2).into_owned())
        }
        _ => match model.joints[i].kind {
            JointKind::Revolute { axis, .. } => {
                let (s, c) = qi.sin_cos();
                let k = skew(&axis);
                let rj = Matrix3::identity() + k * s + k * k * (1.0 - c);
                Se3::new(r * rj, x.translation)
            }
            JointKind::Prismatic { axis } => Se3::new(*r, x.translation + r * (axis * qi)),
            JointKind::FreeFlyer => *x,
        },
    }
}

/// World-frame motion subspace `oMi[j] S_j` of a 1-dof joint `j` (`[linear; angular]` at the
/// world origin), specialised for axis-aligned revolute joints.
#[inline(always)]
pub(crate) fn world_subspace(model: &Model, data: &Data, j: usize) -> Motion {
    let x = &data.oMi[j];
    let k = match model.axis_kind[j] {
        AxisKind::RevX => 0,
        AxisKind::RevY => 1,
        AxisKind::RevZ => 2,
        _ => return x.act_motion(&model.subspaces[j]),
    };
    let w = x.rotation.column(k).into_owned();
    Motion::new(x.translation.cross(&w), w)
}

/// The base pose `X_WB` from `q[0..7]` (`p_WB`, quaternion x, y, z, w, normalised here).
#[inline]
pub(crate) fn base_transform(q: &DVector<f64>) -> Se3 {
    let quat = Quaternion::new(q[6], q[3], q[4], q[5]);
    let r = UnitQuaternion::from_quaternion(quat);
    Se3::new(
        r.to_rotation_matrix().into_inner(),
        Vector3::new(q[0], q[1], q[2]),
    )
}

/// Position pass (no checks): fills `liMi` and `oMi`.
#[inline]
pub(crate) fn placements_pass(model: &Model, data: &mut Data, q: &DVector<f64>) {
    let x0 = base_transform(q);
    data.liMi[0] = x0;
    data.oMi[0] = x0;
    for i in 1..model.njoints() {
        let x = joint_transform(model, i, q[model.joints[i].idx_q]);
        data.liMi[i] = x;
        data.oMi[i] = data.oMi[model.parents[i]] * x;
    }
}

/// Forward kinematics of positions: fills `data.liMi`, `data.oMi` (joint placements in `W`)
/// and `data.oMf` (frame placements in `W`).
///
/// # Errors
/// [`ModelError::DimensionMismatch`] if `q.len() != nq`, [`ModelError::NonFinite`] for NaN/inf
/// in `q`, [`ModelError::ZeroQuaternion`].
pub fn forward_kinematics(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<(), ModelError> {
    model.check_q(q)?;
    placements_pass(model, data, q);
    update_frame_placements(model, data);
    Ok(())
}

/// Recomputes `data.oMf` from `data.oMi` (`X_WF = X_WJ X_JF`).
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (k, f) in model.frames.iter().enumerate() {
        data.oMf[k] = if model.frame_is_joint[k] {
            data.oMi[f.parent]
        } else {
            data.oMi[f.parent] * f.placement
        };
    }
}

/// `X_WF` from the joint placements (does not read `data.oMf`).
#[inline]
pub(crate) fn frame_pose(model: &Model, data: &Data, frame: usize) -> Se3 {
    let f = &model.frames[frame];
    if model.frame_is_joint[frame] {
        data.oMi[f.parent]
    } else {
        data.oMi[f.parent] * f.placement
    }
}

/// Forward kinematics of positions and velocities: as [`forward_kinematics`], plus
/// `data.v[i] = V_W J_i` expressed in `J_i`:
/// `v_i = X_{i, parent} v_parent + S_i qd_i`, `v_0 = v[0..6]` (Featherstone, RBDA 3.5).
///
/// # Errors
/// As [`forward_kinematics`], plus the same checks on `v` (`nv`).
pub fn forward_kinematics_velocity(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), ModelError> {
    model.check_q(q)?;
    check_vec("v", v, model.nv)?;
    placements_pass(model, data, q);
    velocity_pass(model, data, v);
    update_frame_placements(model, data);
    Ok(())
}

#[inline]
pub(crate) fn velocity_pass(model: &Model, data: &mut Data, v: &DVector<f64>) {
    data.v[0] = Motion::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    );
    for i in 1..model.njoints() {
        let p = model.parents[i];
        data.v[i] =
            data.liMi[i].inv_act_motion(&data.v[p]) + model.subspaces[i] * v[model.joints[i].idx_v];
    }
}

/// Forward kinematics of positions, velocities and accelerations: as
/// [`forward_kinematics_velocity`], plus `data.a[i]`, the spatial acceleration of `J_i` in
/// `J_i` (without gravity): `a_i = X_{i, parent} a_parent + S_i qdd_i + v_i x S_i qd_i`,
/// `a_0 = a[0..6]`. With `a = 0` the accelerations are the bias terms `Jdot v`.
///
/// # Errors
/// As [`forward_kinematics_velocity`], plus the same checks on `a` (`nv`).
pub fn forward_kinematics_acceleration(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> Result<(), ModelError> {
    check_vec("a", a, model.nv)?;
    forward_kinematics_velocity(model, data, q, v)?;
    acceleration_pass(model, data, v, Some(a));
    Ok(())
}

#[inline]
pub(crate) fn acceleration_pass(
    model: &Model,
    data: &mut Data,
    v: &DVector<f64>,
    a: Option<&DVector<f64>>,
) {
    data.a[0] = match a {
        Some(a) => Motion::new(
            Vector3::new(a[0], a[1], a[2]),
            Vector3::new(a[3], a[4], a[5]),
        ),
        None => Motion::zero(),
    };
    for i in 1..model.njoints() {
        let p = model.parents[i];
        let k = model.joints[i].idx_v;
        let s = model.subspaces[i];
        let mut ai = data.liMi[i].inv_act_motion(&data.a[p]) + data.v[i].cross_motion(&(s * v[k]));
        if let Some(a) = a {
            ai += s * a[k];
        }
        data.a[i] = ai;
    }
}

/// Placement `X_WF` of frame `frame` (after [`forward_kinematics`]).
///
/// # Panics
/// If `frame` is not a frame index of the model.
#[must_use]
pub fn frame_placement(data: &Data, frame: usize) -> &Se3 {
    &data.oMf[frame]
}

/// Spatial velocity of frame `frame` in `reference` (after [`forward_kinematics_velocity`]): `Local` gives `V_WF` in `F`, `World` in `W` at the world
/// origin, `LocalWorldAligned` the velocity of `F`'s origin and the angular velocity, both in
/// world axes.
///
/// # Panics
/// If `frame` is not a frame index of the model.
#[must_use]
pub fn frame_velocity(
    model: &Model,
    data: &Data,
    frame: usize,
    reference: ReferenceFrame,
) -> Motion {
    let f = &model.frames[frame];
    let v_f = f.placement.inv_act_motion(&data.v[f.parent]);
    let x = &frame_pose(model, data, frame);
    match reference {
        ReferenceFrame::Local => v_f,
        ReferenceFrame::World => x.act_motion(&v_f),
        ReferenceFrame::LocalWorldAligned => {
            Motion::new(x.rotation * v_f.linear, x.rotation * v_f.angular)
        }
    }
}

/// Time derivative of [`frame_velocity`] in `reference`, i.e. `J qdd + Jdot v` for the
/// accelerations passed to [`forward_kinematics_acceleration`] (with `qdd = 0` it is the bias
/// `Jdot v`). `Local`: spatial acceleration of `F` in `F`; `World`: the same in `W`;
/// `LocalWorldAligned`: the classical acceleration of `F`'s origin
/// (`a_lin + w x v_lin`) and the angular acceleration, in world axes.
///
/// # Panics
/// If `frame` is not a frame index of the model.
#[must_use]
pub fn frame_acceleration(
    model: &Model,
    data: &Data,
    frame: usize,
    reference: ReferenceFrame,
) -> Motion {
    let f = &model.frames[frame];
    let a_f = f.placement.inv_act_motion(&data.a[f.parent]);
    let x = &frame_pose(model, data, frame);
    match reference {
        ReferenceFrame::Local => a_f,
        ReferenceFrame::World => x.act_motion(&a_f),
        ReferenceFrame::LocalWorldAligned => {
            let v_f = f.placement.inv_act_motion(&data.v[f.parent]);
            Motion::new(
                x.rotation * (a_f.linear + v_f.angular.cross(&v_f.linear)),
                x.rotation * a_f.angular,
            )
        }
    }
}

/// The classical acceleration of frame `frame`'s origin and its angular acceleration, in
/// world axes (`frame_acceleration` with `LocalWorldAligned`).
#[must_use]
pub fn frame_classical_acceleration(model: &Model, data: &Data, frame: usize) -> Motion {
    frame_acceleration(model, data, frame, ReferenceFrame::LocalWorldAligned)
}

/// The frame acceleration bias `Jdot v` of `frame` in `reference`: runs the kinematics with
/// zero joint accelerations (fills `data.oMi`, `data.oMf`, `data.v`, `data.a`).
///
/// # Errors
/// As [`forward_kinematics_velocity`]; [`ModelError::UnknownFrame`] for a bad frame index.
pub fn frame_jacobian_time_variation_times_v(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    frame: usize,
    reference: ReferenceFrame,
) -> Result<Motion, ModelError> {
    if frame >= model.frames.len() {
        return Err(ModelError::UnknownFrame {
            name: format!("#{frame}"),
        });
    }
    forward_kinematics_velocity(model, data, q, v)?;
    acceleration_pass(model, data, v, None);
    Ok(frame_acceleration(model, data, frame, reference))
}

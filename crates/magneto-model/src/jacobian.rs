//! Joint and frame Jacobians.

use crate::data::Data;
use crate::error::ModelError;
use crate::kinematics::{frame_pose, placements_pass, update_frame_placements, world_subspace};
use crate::model::Model;
use climb_core::spatial::{Motion, Se3};
use nalgebra::{DVector, Matrix6xX, Vector3};

/// In which frame a Jacobian (or a frame velocity/acceleration) is expressed
/// (`docs/conventions.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReferenceFrame {
    /// The frame's own axes and origin: `J v = V_WF` expressed in `F`.
    Local,
    /// World axes at the world origin: `J v = V_WF` expressed in `W` (Pinocchio's `WORLD`).
    World,
    /// Linear velocity of `F`'s origin and angular velocity, both in world axes.
    LocalWorldAligned,
}

/// The world-frame motion (at the world origin) of dof column `k` of joint `j`.
#[inline]
fn world_column(model: &Model, data: &Data, j: usize, k: usize) -> Motion {
    let x = &data.oMi[j];
    if j == 0 {
        // Free-flyer: S = I in the base frame.
        let e = x.rotation.column(k % 3).into_owned();
        if k < 3 {
            Motion::new(e, Vector3::zeros())
        } else {
            Motion::new(x.translation.cross(&e), e)
        }
    } else {
        world_subspace(model, data, j)
    }
}

#[inline]
fn express(m: &Motion, x_wf: &Se3, reference: ReferenceFrame) -> Motion {
    match reference {
        ReferenceFrame::World => *m,
        ReferenceFrame::LocalWorldAligned => {
            Motion::new(m.linear + m.angular.cross(&x_wf.translation), m.angular)
        }
        ReferenceFrame::Local => x_wf.inv_act_motion(m),
    }
}

/// Fills `data.J` with the world-frame Jacobian columns of every joint (6 x nv,
/// `[linear; angular]` at the world origin; column `k` is `oMi[j] S_j`), after running the
/// position kinematics (`data.oMi`, `data.oMf`).
///
/// # Errors
/// As [`crate::forward_kinematics`].
pub fn compute_joint_jacobians(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<(), ModelError> {
    model.check_q(q)?;
    placements_pass(model, data, q);
    update_frame_placements(model, data);
    for k in 0..6 {
        let m = world_column(model, data, 0, k);
        data.J.set_column(k, &m.to_vector());
    }
    for j in 1..model.njoints() {
        let m = world_column(model, data, j, 0);
        data.J.set_column(model.joints[j].idx_v, &m.to_vector());
    }
    Ok(())
}

/// The 6 x nv Jacobian of frame `frame` in `reference`, written into `jac` (only columns of
/// the joints supporting the frame are non-zero). `J v` is the frame's spatial velocity as
/// [`crate::frame_velocity`] defines it for `reference`.
///
/// Uses the joint placements `data.oMi` of the last call that took `q` (any algorithm with a
/// `q` argument computes them): call [`crate::forward_kinematics`] with the current `q` first.
///
/// # Errors
/// [`ModelError::UnknownFrame`] for a bad frame index, [`ModelError::DimensionMismatch`] if
/// `jac` is not 6 x nv.
pub fn frame_jacobian(
    model: &Model,
    data: &Data,
    frame: usize,
    reference: ReferenceFrame,
    jac: &mut Matrix6xX<f64>,
) -> Result<(), ModelError> {
    if frame >= model.frames.len() {
        return Err(ModelError::UnknownFrame {
            name: format!("#{frame}"),
        });
    }
    if jac.ncols() != model.nv {
        return Err(ModelError::DimensionMismatch {
            what: "frame jacobian columns",
            expected: model.nv,
            got: jac.ncols(),
        });
    }
    jac.as_mut_slice().fill(0.0);
    let x_wf = frame_pose(model, data, frame);
    let mut j = model.frames[frame].parent;
    while j != 0 {
        let m = express(&world_column(model, data, j, 0), &x_wf, reference);
        jac.set_column(model.joints[j].idx_v, &m.to_vector());
        j = model.parents[j];
    }
    for k in 0..6 {
        let m = express(&world_column(model, data, 0, k), &x_wf, reference);
        jac.set_column(k, &m.to_vector());
    }
    Ok(())
}

/// Runs the position kinematics for `q`, then [`frame_jacobian`].
///
/// # Errors
/// As [`crate::forward_kinematics`] and [`frame_jacobian`].
pub fn compute_frame_jacobian(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    frame: usize,
    reference: ReferenceFrame,
    jac: &mut Matrix6xX<f64>,
) -> Result<(), ModelError> {
    crate::forward_kinematics(model, data, q)?;
    frame_jacobian(model, data, frame, reference, jac)
}

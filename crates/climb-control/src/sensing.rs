//! What the controller reads, and the one place where sensor readings become the estimator's
//! input.
//!
//! # From sensors to the estimator
//!
//! The robot gives, per foot, the F/T wrench the pad transmits to the leg at the pad centre,
//! expressed in the foot frame `F` (`wrench_F`, force N and torque N m); its `z` force is the
//! net reaction `F_r,z` (contact normal force minus the magnet pull, `docs/conventions.md`).
//! The estimator ([`contact_estimator::FootInput`]) wants the pad centre's velocity and the
//! force, both expressed in the contact frame `C`. [`PadSensing::measure`] computes them from
//! the model and the readings only:
//!
//! ```text
//! v_W = [J_F(q) v]_linear        (LocalWorldAligned Jacobian of the foot frame: pad-centre
//!                                  velocity in world axes, m/s)
//! v_C = R_WC^T v_W
//! f_C = R_WC^T R_WF(q) f_F        (N)
//! ```
//!
//! `R_WC` is the controller's belief of the contact orientation. The climbing controller passes
//! the current foot frame (`R_WC = R_WF`, so `f_C = f_F`): the passive gimbal keeps a seated
//! pad flat on its surface, and the robot has no map of the structure. The simulator's ground truth (`slip_velocity_C`, `contact_wrench_C`,
//! `magnet_pull`) is never read: it is for evaluation only.

use climb_core::spatial::Force;
use contact_estimator::{ContactMode, FootInput};
use magneto_model::{Data, Model, ReferenceFrame, RobotSpec, frame_jacobian};
use nalgebra::{DVector, Matrix3, Matrix6xX, Vector3};

use crate::error::ControlError;

/// One foot's readings for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootReading {
    /// F/T sensor: the wrench the pad transmits to the leg, at the pad centre, expressed in the
    /// foot frame `F`: force (N, its `z` the net reaction) and torque (N m).
    pub wrench_F: Force,
    /// The magnet state the controller commanded for this foot (on = `true`).
    pub magnet_on: bool,
}

/// All readings of one tick: the controller's whole input. Sized for a robot by
/// [`SensorReadings::new`]; fill it in place each tick (no allocation).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorReadings {
    /// Time, s (monotonic; the controller measures phases from it).
    pub time: f64,
    /// Configuration `q = [p_WB; quat_WB (x, y, z, w); joints]` (`nq`), from the base state
    /// estimate and the joint encoders.
    pub q: DVector<f64>,
    /// Velocity `v = [linear; angular velocity of B in B; joint rates]` (`nv`).
    pub v: DVector<f64>,
    /// Per foot, in the robot spec's foot order.
    pub feet: Vec<FootReading>,
}

impl SensorReadings {
    /// Zero readings sized for `model` and `spec` (magnets on, the neutral quaternion).
    #[must_use]
    pub fn new(model: &Model, spec: &RobotSpec) -> Self {
        Self {
            time: 0.0,
            q: magneto_model::neutral(model),
            v: DVector::zeros(model.nv),
            feet: vec![
                FootReading {
                    wrench_F: Force::zero(),
                    magnet_on: true,
                };
                spec.feet.len()
            ],
        }
    }

    /// Checks sizes and finiteness (no allocation).
    ///
    /// # Errors
    /// [`ControlError::DimensionMismatch`] naming `q`, `v` or `feet`;
    /// [`ControlError::NonFinite`] naming the reading and index.
    pub fn validate(&self, model: &Model, n_feet: usize) -> Result<(), ControlError> {
        for (what, len, expected) in [
            ("q", self.q.len(), model.nq),
            ("v", self.v.len(), model.nv),
            ("feet", self.feet.len(), n_feet),
        ] {
            if len != expected {
                return Err(ControlError::DimensionMismatch {
                    what,
                    expected,
                    got: len,
                });
            }
        }
        if !self.time.is_finite() {
            return Err(ControlError::NonFinite {
                what: "time",
                index: 0,
            });
        }
        for (what, x) in [("q", &self.q), ("v", &self.v)] {
            if let Some(index) = x.iter().position(|x| !x.is_finite()) {
                return Err(ControlError::NonFinite { what, index });
            }
        }
        if let Some(index) = self.feet.iter().position(|f| !f.wrench_F.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "feet[k].wrench_F",
                index,
            });
        }
        Ok(())
    }
}

/// A pad's velocity and force in its contact frame (the estimator's measurement).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadMeasurement {
    /// Velocity of the pad centre relative to `W`, expressed in `C`, m/s.
    pub v_C: Vector3<f64>,
    /// Angular velocity of the pad relative to `W`, expressed in `C`, rad/s (its `z`: the
    /// pad's spin about the surface normal).
    pub omega_C: Vector3<f64>,
    /// Force on the pad `[f_x, f_y, f_z]` expressed in `C`, N (`f_z` the net reaction).
    pub f_C: Vector3<f64>,
}

impl PadMeasurement {
    /// The estimator's input for this measurement and contact mode.
    #[must_use]
    pub fn to_estimator_input(&self, mode: ContactMode) -> FootInput {
        FootInput {
            v_C: self.v_C,
            f_C: self.f_C,
            mode,
        }
    }
}

/// The sensor-to-estimator conversion (see the [module docs](self)), with its Jacobian
/// scratch sized once.
#[derive(Debug, Clone)]
pub struct PadSensing {
    jac: Matrix6xX<f64>,
}

impl PadSensing {
    /// Scratch for `model`.
    #[must_use]
    pub fn new(model: &Model) -> Self {
        Self {
            jac: Matrix6xX::zeros(model.nv),
        }
    }

    /// The pad measurement of the foot whose frame is `frame`: `v_C = R_WC^T [J_F v]_lin`,
    /// `omega_C = R_WC^T [J_F v]_ang`,
    /// `f_C = R_WC^T R_WF f_F`. `data` must hold the placements of the current `q`
    /// (`magneto_model::forward_kinematics` or any kinematics call with that `q`).
    /// Allocation-free.
    ///
    /// # Errors
    /// [`ControlError::Model`] for a bad frame index or a `v` of the wrong size.
    #[allow(non_snake_case)]
    pub fn measure(
        &mut self,
        model: &Model,
        data: &Data,
        frame: usize,
        v: &DVector<f64>,
        R_WC: &Matrix3<f64>,
        wrench_F: &Force,
    ) -> Result<PadMeasurement, ControlError> {
        if v.len() != model.nv {
            return Err(ControlError::DimensionMismatch {
                what: "v",
                expected: model.nv,
                got: v.len(),
            });
        }
        frame_jacobian(
            model,
            data,
            frame,
            ReferenceFrame::LocalWorldAligned,
            &mut self.jac,
        )?;
        let mut v_W = Vector3::zeros();
        let mut w_W = Vector3::zeros();
        for (c, vc) in v.iter().enumerate() {
            for r in 0..3 {
                v_W[r] += self.jac[(r, c)] * vc;
                w_W[r] += self.jac[(r + 3, c)] * vc;
            }
        }
        let R_WF = data.oMf[frame].rotation;
        Ok(PadMeasurement {
            v_C: R_WC.tr_mul(&v_W),
            omega_C: R_WC.tr_mul(&w_W),
            f_C: R_WC.tr_mul(&(R_WF * wrench_F.linear)),
        })
    }
}

//! The closed-loop interface: a [`Controller`] runs between `step1` (sensing) and `step2`
//! (integration), and a joint PD hold used by tests and benches.

use nalgebra::DVector;

use crate::error::SimError;
use crate::sensor::Sensors;

/// What a controller commands each tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// Torques of the actuated joints, in the robot spec's actuated order, N m (clamped to the
    /// simulator's torque limit).
    pub tau: DVector<f64>,
    /// Magnet switch per foot (spec foot order).
    pub magnet_on: Vec<bool>,
}

/// A closed-loop controller.
pub trait Controller {
    /// Reads the sensors and writes the command (pre-filled with the previous command).
    ///
    /// # Errors
    /// Any error the controller wants to stop the simulation with.
    fn control(&mut self, sensors: &Sensors, command: &mut Command) -> Result<(), SimError>;
}

/// Joint PD hold of the actuated joints around `q_des`:
/// `tau = kp (q_des - q) - kd qdot` (PAPER-NOTES §1: kp 20 N m/rad, kd 3 N m s/rad).
#[derive(Debug, Clone, PartialEq)]
pub struct JointPdHold {
    /// Indices in `q` of the actuated joints.
    pub q_indices: Vec<usize>,
    /// Indices in `v` of the actuated joints.
    pub v_indices: Vec<usize>,
    /// Desired positions, rad.
    pub q_des: DVector<f64>,
    /// Proportional gain, N m/rad.
    pub kp: f64,
    /// Derivative gain, N m s/rad.
    pub kd: f64,
}

impl Controller for JointPdHold {
    fn control(&mut self, sensors: &Sensors, command: &mut Command) -> Result<(), SimError> {
        for (k, (&iq, &iv)) in self.q_indices.iter().zip(&self.v_indices).enumerate() {
            command.tau[k] = self.kp * (self.q_des[k] - sensors.q[iq]) - self.kd * sensors.v[iv];
        }
        Ok(())
    }
}

//! The adapter from `climb_control` to `climb_sim::Controller`: it copies what the robot's
//! sensors give (`q`, `v`, the per-foot F/T wrench, the magnet states it commanded) into the
//! controller's [`SensorReadings`], and its [`Commands`] into the simulator's command. The
//! simulator's ground truth (`slip_velocity_C`, `contact_wrench_C`, `magnet_pull`, the true
//! contact parameters) never crosses it.

use climb_control::{ClimbController, Commands, ControlError, SensorReadings};
use climb_sim::{Command, Controller, Sensors, SimError};

/// `climb_control::ClimbController` as a `climb_sim::Controller`.
pub struct ClimbAdapter {
    /// The controller.
    pub controller: ClimbController,
    readings: SensorReadings,
    commands: Commands,
    /// The controller's error, when a tick failed (the simulator sees a generic error).
    pub error: Option<ControlError>,
}

impl ClimbAdapter {
    /// Wraps a controller.
    pub fn new(controller: ClimbController) -> Self {
        let readings = SensorReadings::new(controller.model(), controller.spec());
        let commands = Commands::new(controller.spec());
        Self {
            controller,
            readings,
            commands,
            error: None,
        }
    }
}

/// Copies the readings a controller may use from the simulator's sensors; `magnet_on` is the
/// state commanded last tick (allocation-free).
pub fn fill_readings(sensors: &Sensors, magnet_on: &[bool], readings: &mut SensorReadings) {
    readings.time = sensors.time;
    readings.q.copy_from(&sensors.q);
    readings.v.copy_from(&sensors.v);
    for ((r, f), &on) in readings.feet.iter_mut().zip(&sensors.feet).zip(magnet_on) {
        r.wrench_F = f.wrench_F;
        r.magnet_on = on;
    }
}

impl Controller for ClimbAdapter {
    fn control(&mut self, sensors: &Sensors, command: &mut Command) -> Result<(), SimError> {
        fill_readings(sensors, &command.magnet_on, &mut self.readings);
        match self.controller.tick(&self.readings, &mut self.commands) {
            Ok(_) => {
                command.tau.copy_from(&self.commands.tau);
                command.magnet_on.copy_from_slice(&self.commands.magnet_on);
                Ok(())
            }
            Err(e) => {
                self.error = Some(e);
                Err(SimError::InvalidParameter {
                    name: "controller",
                    value: f64::NAN,
                    reason: "the climbing controller rejected its readings",
                })
            }
        }
    }
}

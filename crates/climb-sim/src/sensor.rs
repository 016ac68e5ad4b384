//! What a controller may read: joint and base state, per-foot force/torque sensors, contact
//! state, and (for evaluation only) the true slip velocity.

use climb_core::spatial::{Force, Motion, Se3};
use nalgebra::{DVector, Vector2};

/// Standard deviations of the Gaussian sensor noise (0 = exact). All draws come from the
/// simulator's seeded ChaCha8 generator, so runs are reproducible.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorNoise {
    /// Joint positions, rad (or m).
    pub joint_position: f64,
    /// Joint velocities, rad/s.
    pub joint_velocity: f64,
    /// Base position, m (each axis of `p_WB`).
    pub base_position: f64,
    /// Base orientation, rad (rotation vector applied on the right, in `B`).
    pub base_orientation: f64,
    /// Base twist `V_WB_B`: linear m/s and angular rad/s (each component).
    pub base_twist: f64,
    /// Foot F/T force components, N.
    pub force: f64,
    /// Foot F/T torque components, N m.
    pub torque: f64,
}

/// One foot's readings.
#[derive(Debug, Clone, PartialEq)]
pub struct FootSensor {
    /// F/T sensor: the wrench the pad transmits to the leg, at the pad centre, expressed in the
    /// foot frame `F` (`[force N; torque N m]`, with noise): the sum of the contact forces and the
    /// magnet pull acting on the pad during the last step. Its `z` component is the net reaction
    /// `F_r,z` = contact normal force minus magnet pull (`docs/conventions.md`).
    pub wrench_F: Force,
    /// True total contact wrench (contact forces only, no magnet) at the pad centre, expressed
    /// in the contact frame `C` of the panel under the pad (world axes if no panel), N and N m.
    pub contact_wrench_C: Force,
    /// True magnet pull magnitude applied during the last step, N (along `-z_C`).
    pub magnet_pull: f64,
    /// Binary contact flag: the pad centre is within the contact-flag distance of a panel and
    /// at least one rim point touched it during the last step (before the first step from a
    /// state, after `Simulator::new` or `set_state`: at least one rim point is within the
    /// contact margin of a panel).
    pub in_contact: bool,
    /// Number of rim points with a non-zero normal impulse in the last step (before the first
    /// step: the rim points within the contact margin of a panel).
    pub active_points: usize,
    /// Gap of the pad centre to the panel under it along its normal, m (`inf` if none).
    pub gap: f64,
    /// Panel under the pad (index in the scene), if any.
    pub panel: Option<usize>,
    /// Ground truth, for evaluation only: velocity of the pad centre tangential to the panel,
    /// in `C` (x, y), m/s, at the current state.
    pub slip_velocity_C: Vector2<f64>,
    /// Ground truth, for evaluation only: how fast the pad slides on its panel at its
    /// contact, m/s: the largest speed tangential to the panel among the rim points that
    /// carried a normal impulse in the last step (before the first step: the rim points within
    /// the contact margin), at the current state; 0 when none did. It sees a pad's spin about
    /// its normal (`omega r` at the rim), which `slip_velocity_C` does not, and it is zero for
    /// a pad that rocks or rolls about its touching points, whose centre moves tangentially
    /// (by `r (1 - cos theta)` for a pad that rolls flat from a tilt `theta` on one corner)
    /// without sliding.
    pub sliding_speed: f64,
}

/// All readings of one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    /// Simulation time, s.
    pub time: f64,
    /// Number of completed steps.
    pub step: u64,
    /// Configuration `q` assembled from the (noisy) base pose and joint positions (`nq`).
    pub q: DVector<f64>,
    /// Velocity `v` assembled from the (noisy) base twist and joint velocities (`nv`).
    pub v: DVector<f64>,
    /// Base pose `X_WB` (noisy).
    pub base_pose: Se3,
    /// Base twist `V_WB_B` (spatial velocity of B in W, expressed in B; noisy).
    pub base_twist: Motion,
    /// Per foot, in the robot spec's foot order.
    pub feet: Vec<FootSensor>,
}

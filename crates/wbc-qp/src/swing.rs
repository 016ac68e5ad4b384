//! Swing-foot trajectory: lift, move and set down on the target panel (PAPER-NOTES 4.5).
//!
//! Position: two cubic Hermite pieces (appendix 8.1) of `T_s / 2` each, from the lift-off pad
//! position `p_0` (at rest) through the mid point `1/2 (p_0 + p_g) + h n` with velocity
//! `(p_g - p_0) / T_s`, to the target `p_g` (at rest); `n` is the target panel's normal (the
//! target orientation's `z` axis) and `h` the swing height, as the authors do.
//!
//! Orientation: from the lift-off orientation `R_0` to the target `R_g` along the geodesic,
//! `R(t) = R_0 exp(sigma(t) log(R_0^T R_g))` with the smooth-step `sigma = 3 tau^2 - 2 tau^3`,
//! so the pad's normal ends aligned with the panel's and the angular velocity is zero at both
//! ends. The authors hold the lift-off orientation; with a target equal to it, so does this.
//!
//! Everything is in the world frame `W`: positions m, velocities m/s, angular velocity rad/s
//! (world axes), accelerations m/s^2 and rad/s^2.

use climb_core::spatial::Se3;
use climb_core::spatial::{exp3, log3};
use climb_core::spline::HermitePiece;
use nalgebra::{Matrix3, Vector3};

use crate::error::WbcError;

/// The reference of the swing-foot task at one time (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingReference {
    /// The moving foot (spec index).
    pub foot: usize,
    /// Desired pad pose `X_WF`.
    pub pose: Se3,
    /// Desired linear velocity of the pad centre (m/s, `W`).
    pub linear_velocity: Vector3<f64>,
    /// Desired angular velocity (rad/s, `W` axes).
    pub angular_velocity: Vector3<f64>,
    /// Desired linear acceleration (m/s^2, `W`).
    pub linear_acceleration: Vector3<f64>,
    /// Desired angular acceleration (rad/s^2, `W` axes).
    pub angular_acceleration: Vector3<f64>,
}

/// Swing-foot trajectory of one step (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct SwingTrajectory {
    foot: usize,
    duration: f64,
    lift: HermitePiece<3>,
    lower: HermitePiece<3>,
    r0: Matrix3<f64>,
    /// `log(R_0^T R_g)`, in the lift-off frame's axes.
    rot: Vector3<f64>,
    start: Se3,
    target: Se3,
}

impl SwingTrajectory {
    /// The trajectory of `foot` from `start` to `target` (both `X_WF`) over `duration` s with
    /// swing height `height` m along the target's normal.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] for a non-positive duration or a negative / non-finite
    /// height; [`WbcError::NonFinite`] for non-finite poses.
    pub fn new(
        foot: usize,
        start: Se3,
        target: Se3,
        height: f64,
        duration: f64,
    ) -> Result<Self, WbcError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(WbcError::InvalidParameter {
                name: "swing.duration".into(),
                value: duration,
                reason: "must be finite and > 0 s",
            });
        }
        crate::error::check_at_least("swing.height", height, 0.0, "must be finite and >= 0 m")?;
        for (what, x) in [("swing.start", &start), ("swing.target", &target)] {
            if !x.is_finite() {
                return Err(WbcError::NonFinite { what, index: 0 });
            }
        }
        let p0 = start.translation;
        let pg = target.translation;
        let n = target.rotation.column(2).into_owned();
        let mid = 0.5 * (p0 + pg) + height * n;
        let v_mid = (pg - p0) / duration;
        let half = 0.5 * duration;
        let lift = HermitePiece::new(half, p0, Vector3::zeros(), mid, v_mid)?;
        let lower = HermitePiece::new(half, mid, v_mid, pg, Vector3::zeros())?;
        let r0 = start.rotation;
        let rot = log3(&(r0.transpose() * target.rotation));
        Ok(Self {
            foot,
            duration,
            lift,
            lower,
            r0,
            rot,
            start,
            target,
        })
    }

    /// The moving foot.
    #[must_use]
    pub fn foot(&self) -> usize {
        self.foot
    }

    /// Duration, s.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Lift-off pose.
    #[must_use]
    pub fn start(&self) -> &Se3 {
        &self.start
    }

    /// Target pose.
    #[must_use]
    pub fn target(&self) -> &Se3 {
        &self.target
    }

    /// The reference at time `t` s since lift-off (clamped to `[0, duration]`: at rest at
    /// the ends).
    #[must_use]
    pub fn sample(&self, t: f64) -> SwingReference {
        let t = t.clamp(0.0, self.duration);
        let half = 0.5 * self.duration;
        let s = if t < half {
            self.lift.state(t)
        } else {
            self.lower.state(t - half)
        };
        let tau = t / self.duration;
        let sigma = tau * tau * (3.0 - 2.0 * tau);
        let dsigma = 6.0 * tau * (1.0 - tau) / self.duration;
        let ddsigma = (6.0 - 12.0 * tau) / (self.duration * self.duration);
        let rotation = self.r0 * exp3(&(self.rot * sigma));
        // The rotation axis is fixed in the lift-off frame, so the world angular velocity is
        // R_0 log(R_0^T R_g) dsigma/dt.
        let axis_w = self.r0 * self.rot;
        SwingReference {
            foot: self.foot,
            pose: Se3::new(rotation, s.position),
            linear_velocity: s.velocity,
            angular_velocity: axis_w * dsigma,
            linear_acceleration: s.acceleration,
            angular_acceleration: axis_w * ddsigma,
        }
    }
}

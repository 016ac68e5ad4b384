//! Swing-foot trajectory: lift, move and set down on the target panel (PAPER-NOTES 4.5).
//!
//! Position: two cubic Hermite pieces (appendix 8.1) of `T_s / 2` each, from the lift-off pad
//! position `p_0` (at rest) through the mid point `1/2 (p_0 + p_g) + h n` with velocity
//! `(p_g - p_0) / T_s`, to the target `p_g` (at rest); `n` is the target panel's normal (the
//! target orientation's `z` axis) and `h` the swing height, as the authors do.
//!
//! [`SwingTrajectory::with_landing`] (ours) shapes the set-down instead ([`Landing`]): the
//! tangential motion (a smooth step, zero velocity at both ends, or with
//! [`Landing::minimum_jerk`] the minimum-jerk step, zero acceleration too) is done by
//! `tangential_fraction * T_s`; along the normal the pad rises to `h` at `T_s / 2` and comes
//! down to `approach_height` above the panel, reaching it at `T_a = T_s - approach_height /
//! approach_speed` (which must exceed `T_s / 2`) with the slow `approach_speed`, descends at that
//! constant speed onto the panel at `T_s`, then keeps pressing in at that speed down to
//! `press_depth`. Without an approach height `T_a = T_s`. The approach height is the clearance a
//! tilted pad's rim loses against its centre (`r sin(tilt)` for a pad of rim radius `r`): a
//! pad whose gimbals hang tilted touches with its lowest rim point while its centre is that
//! far from the panel, and it must be slow by then. The authors' pieces cross the panel at about `0.87 T_s` at
//! 0.55 m/s along the normal (h 0.05 m, aimed 0.01 m in, T_s 0.25 s) while still moving 0.1-0.2
//! m/s along it: an early touchdown there lands the pad short of its target and it slides.
//!
//! With [`Landing::rim`] ([`RimFollow`], ours) the set-down follows the pad's lowest rim point
//! instead of its centre: [`SwingTrajectory::sample_following_rim`] raises the reference along
//! the normal by how far the measured pad's lowest rim corner hangs below its centre, blended
//! in from a fraction of the swing to the approach's start, so the rim, not the centre, comes
//! down the approach and meets the panel at the approach speed whatever the pad's tilt.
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

/// The set-down of [`SwingTrajectory::with_landing`] (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    /// Fraction of the swing by which the tangential motion is done, in `(0, 1]`. Default 0.8.
    pub tangential_fraction: f64,
    /// Speed along the normal at which the pad reaches the panel at the end of the swing and
    /// keeps pressing in, m/s (`>= 0`). Default 0.05.
    pub approach_speed: f64,
    /// How far behind the panel the pressing stops, m (`>= 0`; the authors aim 0.01 in).
    /// Default 0.01.
    pub press_depth: f64,
    /// Height above the panel (along its normal, m, `>= 0`) from which the pad centre descends
    /// at the constant `approach_speed`; `approach_height / approach_speed` must be shorter
    /// than half the swing. Default 0 (the slow speed is reached at the panel only).
    pub approach_height: f64,
    /// The tangential motion as the minimum-jerk step `10 x^3 - 15 x^4 + 6 x^5` (ours) instead
    /// of the smooth step `3 x^2 - 2 x^3`: its acceleration is zero at lift-off and where the
    /// tangential motion ends, where the smooth step's jumps by `6 d / T^2` (15 m/s^2 for the
    /// slope's 0.1 m step in 0.2 s). The swing leg carries about a fifth of Magneto's mass, so
    /// those jumps reach the stance pads as force steps (docs/wbc.md section 6). Default
    /// `false`.
    pub minimum_jerk: bool,
    /// The set-down follows the pad's lowest rim point (ours; [`SwingTrajectory::sample_following_rim`]).
    /// Default `None`: the profile is the pad centre's.
    pub rim: Option<RimFollow>,
}

impl Default for Landing {
    fn default() -> Self {
        Self {
            tangential_fraction: 0.8,
            approach_speed: 0.05,
            press_depth: 0.01,
            approach_height: 0.0,
            minimum_jerk: false,
            rim: None,
        }
    }
}

/// A set-down measured from the pad's lowest rim point ([`Landing::rim`], ours).
///
/// A pad hangs tilted on its passive gimbals in the swing, so its lowest rim corner meets the
/// panel while its centre is still `d` away (on the slope 11 mm, above a 10 mm approach
/// height: the pad struck at 0.3-0.4 m/s instead of the approach's 0.2 m/s). With this the
/// reference centre is raised along the panel normal by `w(t) d`, where `d >= 0` is how far
/// the measured pad's lowest corner of the `half_size` rectangle lies below its centre along
/// the target's normal, and `w` the smooth step from `from * T_s` to the approach's start
/// `T_a` (1 from there on). Only the position moves: the reference velocity and acceleration
/// stay the profile's (the correction is feedback on the measured tilt). [`RimFollow::roll_aim`]
/// also moves it along the panel, against the shift of the roll the pad will make at
/// touchdown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RimFollow {
    /// Fraction of the swing from which the correction is blended in, in `[0, 1)`; it must
    /// start before the approach does ([`Landing::validate_for`]).
    pub from: f64,
    /// Half-sizes of the pad's rim rectangle in the foot frame's `x` and `y`, m (`> 0`; the
    /// authors' pad: `[0.02, 0.02]`, the corners the contact wrench cone assumes).
    pub half_size: [f64; 2],
    /// Aim for the roll at touchdown (ours): a pad that touches tilted on its lowest corner
    /// is rolled flat about that corner by its magnet, which carries its centre along the
    /// panel by [`RimFollow::roll_shift`] (on the column 4-6 mm for pads 20-40 deg off). With
    /// `Some(f)` the reference centre is moved by minus that shift, in the panel's plane,
    /// blended in by the smooth step from lift-off to `f * T_s`, so that the centre the roll
    /// seats lands on the target. `f` in `(0, 1]`. Default `None`.
    pub roll_aim: Option<f64>,
}

impl RimFollow {
    /// A rim of `half_size` followed from `from` of the swing, without the roll aim.
    #[must_use]
    pub fn new(from: f64, half_size: [f64; 2]) -> Self {
        Self {
            from,
            half_size,
            roll_aim: None,
        }
    }

    /// The lowest corner of a pad of orientation `pad_rotation` (`R_WF`) along the unit normal
    /// `n`, in the foot frame (m; `z = 0`).
    fn lowest_corner(&self, pad_rotation: &Matrix3<f64>, n: &Vector3<f64>) -> Vector3<f64> {
        // The depth of the corner (sx a, sy b, 0) below the centre is -(sx a x + sy b y) . n
        // with x, y the pad's axes: the deepest corner takes the signs that make both positive.
        let dx = pad_rotation.column(0).dot(n);
        let dy = pad_rotation.column(1).dot(n);
        let sign = |d: f64| if d > 0.0 { -1.0 } else { 1.0 };
        Vector3::new(
            sign(dx) * self.half_size[0],
            sign(dy) * self.half_size[1],
            0.0,
        )
    }

    /// How far the lowest corner of a pad of orientation `pad_rotation` (`R_WF`) lies below
    /// its centre along the unit normal `n`, m (`>= 0`; 0 for a pad flat on its panel).
    #[must_use]
    pub fn drop_below_centre(&self, pad_rotation: &Matrix3<f64>, n: &Vector3<f64>) -> f64 {
        let dx = pad_rotation.column(0).dot(n);
        let dy = pad_rotation.column(1).dot(n);
        self.half_size[0] * dx.abs() + self.half_size[1] * dy.abs()
    }

    /// Where the centre of a pad of orientation `pad_rotation` (`R_WF`) moves when it rolls
    /// flat onto a panel of unit normal `n` about its lowest corner `c` (held, no slip):
    /// `p* - p = (R_s - I)(p - c)`, `R_s` the smallest rotation taking the pad's normal to `n`
    /// and `p - c = -R_WF c_F` (world axes, m; 0 for a flat pad, and for a pad facing away from
    /// the panel, which cannot roll onto it). The seated centres of the column's landed pads
    /// matched `p + roll_shift` to 0.5 mm (docs/wbc.md section 6).
    #[must_use]
    pub fn roll_shift(&self, pad_rotation: &Matrix3<f64>, n: &Vector3<f64>) -> Vector3<f64> {
        let z = pad_rotation.column(2).into_owned();
        if z.dot(n) <= 0.0 {
            return Vector3::zeros();
        }
        let Some(r_s) = nalgebra::Rotation3::rotation_between(&z, n) else {
            return Vector3::zeros();
        };
        let centre_from_corner = -(pad_rotation * self.lowest_corner(pad_rotation, n));
        r_s * centre_from_corner - centre_from_corner
    }
}

impl Landing {
    /// Checks every field.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), WbcError> {
        let f = self.tangential_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(WbcError::InvalidParameter {
                name: "landing.tangential_fraction".into(),
                value: f,
                reason: "must lie in (0, 1]",
            });
        }
        crate::error::check_at_least(
            "landing.approach_speed",
            self.approach_speed,
            0.0,
            "must be finite and >= 0 m/s",
        )?;
        crate::error::check_at_least(
            "landing.press_depth",
            self.press_depth,
            0.0,
            "must be finite and >= 0 m",
        )?;
        crate::error::check_at_least(
            "landing.approach_height",
            self.approach_height,
            0.0,
            "must be finite and >= 0 m",
        )?;
        if let Some(r) = self.rim {
            if !(r.from.is_finite() && (0.0..1.0).contains(&r.from)) {
                return Err(WbcError::InvalidParameter {
                    name: "landing.rim.from".into(),
                    value: r.from,
                    reason: "must lie in [0, 1)",
                });
            }
            if let Some(f) = r.roll_aim
                && !(f.is_finite() && f > 0.0 && f <= 1.0)
            {
                return Err(WbcError::InvalidParameter {
                    name: "landing.rim.roll_aim".into(),
                    value: f,
                    reason: "must lie in (0, 1]",
                });
            }
            for v in r.half_size {
                if !(v.is_finite() && v > 0.0) {
                    return Err(WbcError::InvalidParameter {
                        name: "landing.rim.half_size".into(),
                        value: v,
                        reason: "must be finite and > 0 m",
                    });
                }
            }
        }
        if self.approach_height > 0.0 && self.approach_speed <= 0.0 {
            return Err(WbcError::InvalidParameter {
                name: "landing.approach_speed".into(),
                value: self.approach_speed,
                reason: "must be > 0 m/s with an approach height",
            });
        }
        Ok(())
    }

    /// [`Landing::validate`], and that the constant-speed approach of a swing of
    /// `swing_duration` s takes less than half of it (`approach_height / approach_speed <
    /// swing_duration / 2`).
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] naming the field.
    pub fn validate_for(&self, swing_duration: f64) -> Result<(), WbcError> {
        self.validate()?;
        if self.approach_time() >= 0.5 * swing_duration {
            return Err(WbcError::InvalidParameter {
                name: "landing.approach_height".into(),
                value: self.approach_height,
                reason: "the constant-speed approach must take less than half the swing",
            });
        }
        if let Some(r) = self.rim {
            if r.from * swing_duration >= swing_duration - self.approach_time() {
                return Err(WbcError::InvalidParameter {
                    name: "landing.rim.from".into(),
                    value: r.from,
                    reason: "the rim correction must start before the constant-speed approach",
                });
            }
        }
        Ok(())
    }

    /// Duration of the constant-speed approach, s (0 without an approach height).
    fn approach_time(&self) -> f64 {
        if self.approach_height > 0.0 {
            self.approach_height / self.approach_speed
        } else {
            0.0
        }
    }
}

/// Position profile of a swing.
#[derive(Debug, Clone, PartialEq)]
enum Profile {
    /// The authors' two 3-D Hermite pieces.
    Authors {
        lift: HermitePiece<3>,
        lower: HermitePiece<3>,
    },
    /// [`Landing`]: tangential smooth step plus a normal profile.
    Landing {
        p0: Vector3<f64>,
        /// Tangential displacement (orthogonal to `n`), m.
        delta: Vector3<f64>,
        /// Panel normal (unit).
        n: Vector3<f64>,
        /// End of the tangential motion, s.
        t_tangential: f64,
        /// The apex time `T_s / 2` and the start of the constant-speed approach `T_a`, s.
        t_apex: f64,
        t_approach: f64,
        /// Normal coordinate at `T_a` (`approach_height` above the target), m.
        z_approach: f64,
        /// Normal coordinate (along `n`, from `p0`) over `[0, T_s / 2]` and `[T_s / 2, T_a]`.
        lift: HermitePiece<1>,
        lower: HermitePiece<1>,
        landing: Landing,
    },
}

/// The checks shared by both shapes: a finite positive duration, a finite non-negative height,
/// finite poses.
fn check_inputs(start: &Se3, target: &Se3, height: f64, duration: f64) -> Result<(), WbcError> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(WbcError::InvalidParameter {
            name: "swing.duration".into(),
            value: duration,
            reason: "must be finite and > 0 s",
        });
    }
    crate::error::check_at_least("swing.height", height, 0.0, "must be finite and >= 0 m")?;
    for (what, x) in [("swing.start", start), ("swing.target", target)] {
        if !x.is_finite() {
            return Err(WbcError::NonFinite { what, index: 0 });
        }
    }
    Ok(())
}

/// Swing-foot trajectory of one step (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct SwingTrajectory {
    foot: usize,
    duration: f64,
    profile: Profile,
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
        check_inputs(&start, &target, height, duration)?;
        let p0 = start.translation;
        let pg = target.translation;
        let n = target.rotation.column(2).into_owned();
        let mid = 0.5 * (p0 + pg) + height * n;
        let v_mid = (pg - p0) / duration;
        let half = 0.5 * duration;
        let lift = HermitePiece::new(half, p0, Vector3::zeros(), mid, v_mid)?;
        let lower = HermitePiece::new(half, mid, v_mid, pg, Vector3::zeros())?;
        Ok(Self::from_profile(
            foot,
            start,
            target,
            duration,
            Profile::Authors { lift, lower },
        ))
    }

    /// The trajectory of `foot` from `start` to the pad pose `target` *on* its panel (`X_WF`;
    /// the panel's normal is the target's `z` axis) with the set-down `landing` (see the
    /// module documentation). After `duration` the pad keeps pressing in along the normal at
    /// `approach_speed` until `press_depth` behind the target.
    ///
    /// # Errors
    /// As [`SwingTrajectory::new`], and [`Landing::validate_for`] the duration.
    pub fn with_landing(
        foot: usize,
        start: Se3,
        target: Se3,
        height: f64,
        duration: f64,
        landing: Landing,
    ) -> Result<Self, WbcError> {
        check_inputs(&start, &target, height, duration)?;
        landing.validate_for(duration)?;
        let t_approach = duration - landing.approach_time();
        let p0 = start.translation;
        let n = target.rotation.column(2).into_owned();
        let d = target.translation - p0;
        let z_goal = n.dot(&d);
        let delta = d - n * z_goal;
        let half = 0.5 * duration;
        let down = t_approach - half;
        let apex = (z_goal.max(0.0) + height).max(z_goal + landing.approach_height);
        let lift = HermitePiece::new(
            half,
            [0.0].into(),
            [0.0].into(),
            [apex].into(),
            [0.0].into(),
        )?;
        let lower = HermitePiece::new(
            down,
            [apex].into(),
            [0.0].into(),
            [z_goal + landing.approach_height].into(),
            [-landing.approach_speed].into(),
        )?;
        Ok(Self::from_profile(
            foot,
            start,
            target,
            duration,
            Profile::Landing {
                p0,
                delta,
                n,
                t_tangential: landing.tangential_fraction * duration,
                t_apex: half,
                t_approach,
                z_approach: z_goal + landing.approach_height,
                lift,
                lower,
                landing,
            },
        ))
    }

    fn from_profile(foot: usize, start: Se3, target: Se3, duration: f64, profile: Profile) -> Self {
        let r0 = start.rotation;
        let rot = log3(&(r0.transpose() * target.rotation));
        Self {
            foot,
            duration,
            profile,
            r0,
            rot,
            start,
            target,
        }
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

    /// [`SwingTrajectory::sample`] with the set-down measured from the pad's lowest rim point
    /// ([`RimFollow`]): the position raised along the panel normal by the blend times how far
    /// the lowest rim corner of a pad of the measured orientation `pad_rotation` (`R_WF`, world
    /// axes) lies below its centre. Without [`Landing::rim`] (or for the authors' profile) the
    /// same as [`SwingTrajectory::sample`]. Allocation-free.
    #[must_use]
    pub fn sample_following_rim(&self, t: f64, pad_rotation: &Matrix3<f64>) -> SwingReference {
        let mut r = self.sample(t);
        if let Profile::Landing {
            n,
            t_approach,
            landing: Landing { rim: Some(rim), .. },
            ..
        } = &self.profile
        {
            let t0 = rim.from * self.duration;
            let w = crate::phase::smooth_step((t - t0) / (t_approach - t0));
            if w > 0.0 {
                r.pose.translation += n * (w * rim.drop_below_centre(pad_rotation, n));
            }
            if let Some(f) = rim.roll_aim {
                let w = crate::phase::smooth_step(t / (f * self.duration));
                let d = rim.roll_shift(pad_rotation, n);
                r.pose.translation -= w * (d - n * n.dot(&d));
            }
        }
        r
    }

    /// The reference at time `t` s since lift-off (clamped to `[0, duration]`: at rest at
    /// the ends; with a [`Landing`] the pressing-in continues after `duration`).
    #[must_use]
    pub fn sample(&self, t: f64) -> SwingReference {
        let t_raw = t.max(0.0);
        let t = t.clamp(0.0, self.duration);
        let (position, velocity, acceleration) = match &self.profile {
            Profile::Authors { lift, lower } => {
                let half = 0.5 * self.duration;
                let s = if t < half {
                    lift.state(t)
                } else {
                    lower.state(t - half)
                };
                (s.position, s.velocity, s.acceleration)
            }
            Profile::Landing {
                p0,
                delta,
                n,
                t_tangential,
                t_apex,
                t_approach,
                z_approach,
                lift,
                lower,
                landing,
            } => {
                // Tangential: a step over [0, t_tangential], the smooth step 3x^2 - 2x^3 or the
                // minimum-jerk 10x^3 - 15x^4 + 6x^5, with its derivatives in t.
                let x = (t / t_tangential).min(1.0);
                let (sg, dsg, ddsg) = if x < 1.0 {
                    let (s, ds, dds) = if landing.minimum_jerk {
                        let x2 = x * x;
                        (
                            x2 * x * (10.0 + x * (-15.0 + 6.0 * x)),
                            30.0 * x2 * (1.0 - x) * (1.0 - x),
                            60.0 * x * (1.0 - x) * (1.0 - 2.0 * x),
                        )
                    } else {
                        (x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x), 6.0 - 12.0 * x)
                    };
                    (s, ds / t_tangential, dds / (t_tangential * t_tangential))
                } else {
                    (1.0, 0.0, 0.0)
                };
                let (zp, zv, za) = if t_raw < *t_approach {
                    let z = if t_raw < *t_apex {
                        lift.state(t_raw)
                    } else {
                        lower.state(t_raw - t_apex)
                    };
                    (z.position[0], z.velocity[0], z.acceleration[0])
                } else {
                    // The constant-speed approach from the end of the lower piece, then pressing
                    // in down to the press depth.
                    let z_floor = z_approach - landing.approach_height - landing.press_depth;
                    let zp = z_approach - landing.approach_speed * (t_raw - t_approach);
                    if zp > z_floor {
                        (zp, -landing.approach_speed, 0.0)
                    } else {
                        (z_floor, 0.0, 0.0)
                    }
                };
                (
                    p0 + delta * sg + n * zp,
                    delta * dsg + n * zv,
                    delta * ddsg + n * za,
                )
            }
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
            pose: Se3::new(rotation, position),
            linear_velocity: velocity,
            angular_velocity: axis_w * dsigma,
            linear_acceleration: acceleration,
            angular_acceleration: axis_w * ddsigma,
        }
    }
}

//! The four-phase state machine of one climbing step (section 2.2.4; PAPER-NOTES 4.5).
//!
//! | phase | contacts | moving foot |
//! | --- | --- | --- |
//! | [`StepPhase::FullSupport`] | all | in contact, magnet on |
//! | [`StepPhase::PreSwing`] | all | magnet **off** at the start ([`MagnetRelease`]); blend `1 -> 0` |
//! | [`StepPhase::Swing`] | all but the moving foot | out of the contact set |
//! | [`StepPhase::PostSwing`] | all | magnet on at touchdown; blend `0 -> 1` |
//!
//! The blend is the authors' `1/2 (1 - cos(pi s))` of the phase fraction `s`; it interpolates
//! the moving foot's maximum normal force (250 -> 1 N), normal reaction weight (0.1 -> 0.5) and
//! normal contact-acceleration weight (100 -> 0.001), see [`crate::FootContact::blend`].
//! Durations come from the caller's motion script; the timer only counts, except for two
//! sensor-driven options: [`EarlyTouchdown`] ends the swing when the pad touches,
//! [`RollYield`] (ours) holds the start of the post-swing transition while the landed pad rolls
//! onto its face with its leg yielding, and [`Seating`] (ours) holds the end of the post-swing
//! transition until the landed pad lies on its face.

use climb_core::spatial::Se3;
use nalgebra::Vector3;

use crate::contact::FootContact;
use crate::error::WbcError;
use crate::swing::SwingReference;

/// One phase of a climbing step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StepPhase {
    /// All feet in contact, magnets on (the authors' BALANCE state).
    FullSupport,
    /// Pre-swing transition: the moving foot's magnet is off, its force limit ramps down.
    PreSwing,
    /// The moving foot swings; it is out of the contact set.
    Swing,
    /// Post-swing transition: magnet on, the moving foot's force limit ramps back up.
    PostSwing,
}

impl StepPhase {
    /// The four phases in order.
    pub const ALL: [StepPhase; 4] = [
        StepPhase::FullSupport,
        StepPhase::PreSwing,
        StepPhase::Swing,
        StepPhase::PostSwing,
    ];

    /// Index in [`StepPhase::ALL`].
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name (`full_support`, `pre_swing`, `swing`, `post_swing`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            StepPhase::FullSupport => "full_support",
            StepPhase::PreSwing => "pre_swing",
            StepPhase::Swing => "swing",
            StepPhase::PostSwing => "post_swing",
        }
    }
}

impl std::fmt::Display for StepPhase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Durations of the four phases `[T_f, T_t1, T_s, T_t2]`, s (PAPER-NOTES 2.2: the script's
/// `durations`). The slope's default is `[0.25, 0.05, 0.25, 0.15]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseDurations {
    /// Full support, s (> 0).
    pub full_support: f64,
    /// Pre-swing transition, s (> 0).
    pub pre_swing: f64,
    /// Swing, s (> 0).
    pub swing: f64,
    /// Post-swing transition, s (> 0).
    pub post_swing: f64,
}

impl Default for PhaseDurations {
    fn default() -> Self {
        Self::from_array([0.25, 0.05, 0.25, 0.15])
    }
}

impl PhaseDurations {
    /// From `[T_f, T_t1, T_s, T_t2]` (unchecked; see [`PhaseDurations::validate`]).
    #[must_use]
    pub fn from_array(d: [f64; 4]) -> Self {
        Self {
            full_support: d[0],
            pre_swing: d[1],
            swing: d[2],
            post_swing: d[3],
        }
    }

    /// `[T_f, T_t1, T_s, T_t2]`.
    #[must_use]
    pub fn to_array(&self) -> [f64; 4] {
        [
            self.full_support,
            self.pre_swing,
            self.swing,
            self.post_swing,
        ]
    }

    /// Duration of `phase`, s.
    #[must_use]
    pub fn of(&self, phase: StepPhase) -> f64 {
        self.to_array()[phase.index()]
    }

    /// Sum of the four, s.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.to_array().iter().sum()
    }

    /// # Errors
    /// [`WbcError::InvalidParameter`] unless every duration is finite and > 0.
    pub fn validate(&self) -> Result<(), WbcError> {
        for (phase, d) in StepPhase::ALL.iter().zip(self.to_array()) {
            if !(d.is_finite() && d > 0.0) {
                return Err(WbcError::InvalidParameter {
                    name: format!("durations.{phase}"),
                    value: d,
                    reason: "phase durations must be finite and > 0 s",
                });
            }
        }
        Ok(())
    }
}

/// The authors' blend `1/2 (1 - cos(pi s))` of a phase fraction `s` (clamped to `[0, 1]`).
#[must_use]
pub fn cosine_blend(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    0.5 * (1.0 - (std::f64::consts::PI * s).cos())
}

/// The smooth step `3 s^2 - 2 s^3` of a fraction `s` (clamped to `[0, 1]`): zero slope at both
/// ends, slope at most 1.5 (the blend of the swing's rim follow and roll aim, and of the
/// turned goal's base orientation reference).
#[must_use]
pub fn smooth_step(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// What [`StepTimer::advance`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhaseEvent {
    /// Still in the same phase.
    None,
    /// A new phase started.
    Entered(StepPhase),
    /// The post-swing transition ended: the step is complete.
    StepDone,
}

/// Optional early touchdown: the swing ends when the moving foot's sensed normal force exceeds
/// a threshold after a fraction of the swing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarlyTouchdown {
    /// Fraction of the swing duration before which contact is ignored, in `[0, 1]`.
    pub after_fraction: f64,
    /// Sensed normal force (foot frame `z`, N, pushing the pad away from the surface) that
    /// counts as touchdown.
    pub force_threshold: f64,
}

impl Default for EarlyTouchdown {
    fn default() -> Self {
        Self {
            after_fraction: 0.5,
            force_threshold: 5.0,
        }
    }
}

/// Optional seating wait (ours, `docs/wbc.md` section 3): the step does not end with the
/// post-swing transition's duration while the landed pad is still turning onto its face.
///
/// A pad hangs on its passive gimbals in the swing, so it meets the panel on one rim point,
/// up to 0.5 rad off its face on the slope's bottom feet, and rolls flat under the magnet pull
/// against the gimbals' damping, which takes about 0.2 s on Magneto: longer than the paper's
/// post-swing transitions (0.10-0.15 s). While it rolls its centre moves along the panel at
/// 10-40 mm/s without sliding, which a slip detector cannot tell from a slip. With this
/// option the timer stays at the last instant of the post-swing transition (blend 1, the CoM
/// reference at the plan's end, the moving foot in stance with its magnet on) until the
/// landed pad, which the caller measures ([`StepTimer::advance_with_tilt`]), lies within
/// [`Seating::tilt`] of its target orientation or has stopped turning ([`Seating::rate`]: a pad
/// that rests tilted on a face that is not where the target put it, as on the column's
/// non-coplanar faces, is seated as it lies), or until [`Seating::timeout`] has passed; only
/// then is the step done.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seating {
    /// Largest angle between the landed pad's normal and its target normal that counts as
    /// seated, rad (`> 0`). Default 1 deg.
    pub tilt: f64,
    /// Rate at or below which the pad's normal counts as no longer turning, rad/s (`>= 0`; with
    /// 0 only a pad exactly at rest is seated by its rate). Default 0.05 rad/s (a rolling pad
    /// turns at 1-4 rad/s).
    pub rate: f64,
    /// Longest wait after the transition's nominal end, s (`>= 0`): the step then ends
    /// unseated ([`StepTimer::ended_unseated`]). Default 0.3 s.
    pub timeout: f64,
}

impl Default for Seating {
    fn default() -> Self {
        Self {
            tilt: 1f64.to_radians(),
            rate: 0.05,
            timeout: 0.3,
        }
    }
}

impl Seating {
    /// Checks every field.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] naming `seating.tilt`, `seating.rate` or
    /// `seating.timeout`.
    pub fn validate(&self) -> Result<(), WbcError> {
        if !(self.tilt.is_finite() && self.tilt > 0.0) {
            return Err(WbcError::InvalidParameter {
                name: "seating.tilt".into(),
                value: self.tilt,
                reason: "must be finite and > 0 rad",
            });
        }
        crate::error::check_at_least(
            "seating.rate",
            self.rate,
            0.0,
            "must be finite and >= 0 rad/s",
        )?;
        crate::error::check_at_least(
            "seating.timeout",
            self.timeout,
            0.0,
            "must be finite and >= 0 s",
        )
    }
}

/// The landed pad's roll onto its face with its leg yielding (ours; off unless
/// [`StepTimer::with_roll_yield`]).
///
/// A pad lifted from a tilted stance turns back on its gimbal spring in the swing and meets its
/// panel on one rim corner, up to 45 deg off its face on the hexagonal column, and the magnet's
/// pull at the pad centre rolls it flat. In the post-swing transition the pad is a rigid 6-D
/// contact, so the leg holds the pad where it touched: the pad then turns about its gimbal
/// instead of its corner, the corner's friction pushes the leg along the face (30-45 N sensed),
/// and the stance pads carry that load, which the QP does not know (the column's first step:
/// BR slides at 0.1 m/s). With this option the timer stays at the first instant of the
/// post-swing transition while the landed pad, as the caller measures it
/// ([`StepTimer::advance_with_tilt`]), is not seated by [`RollYield::until`] (tilted by more
/// than its `tilt` and turning faster than its `rate`), for at most its `timeout`
/// ([`StepTimer::is_rolling`]). Meanwhile the foot is out of the contact set with its magnet on
/// ([`StepTimer::write_contacts`]), and the caller gives the controller the pad's sensed wrench
/// as a known load ([`crate::Wbc::set_external_wrench`]) and the swing reference of
/// [`RollYield::reference`]: the pad where it is, its centre yielding along the sensed force.
/// Then the transition runs as without the option.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollYield {
    /// Admittance of the yield: the pad centre's reference velocity per newton of the pad's
    /// sensed force, (m/s)/N (`> 0`). Default 0.002 (the column's best of 0.0005-0.02,
    /// `docs/wbc.md` section 3).
    pub admittance: f64,
    /// When the pad counts as rolled flat, and the longest hold: the [`Seating`] test of the
    /// seating wait (default [`Seating::default`]: within 1 deg or turning at most 0.05 rad/s,
    /// at most 0.3 s).
    pub until: Seating,
}

impl Default for RollYield {
    fn default() -> Self {
        Self {
            admittance: 0.002,
            until: Seating::default(),
        }
    }
}

impl RollYield {
    /// Checks every field.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] naming `roll_yield.admittance`, `roll_yield.tilt`,
    /// `roll_yield.rate` or `roll_yield.timeout`.
    pub fn validate(&self) -> Result<(), WbcError> {
        if !(self.admittance.is_finite() && self.admittance > 0.0) {
            return Err(WbcError::InvalidParameter {
                name: "roll_yield.admittance".into(),
                value: self.admittance,
                reason: "must be finite and > 0 (m/s)/N",
            });
        }
        self.until.validate().map_err(|e| match e {
            WbcError::InvalidParameter {
                name,
                value,
                reason,
            } => WbcError::InvalidParameter {
                name: name.replacen("seating.", "roll_yield.", 1),
                value,
                reason,
            },
            other => other,
        })
    }

    /// The swing reference of `foot` while its pad rolls: the measured pad pose `X_WF`, no
    /// orientation motion, and the pad centre's velocity `admittance R_WF f_F` (world axes,
    /// m/s), where `f_F` is the force part of the pad's sensed wrench (N, foot frame: the
    /// force the panel and the magnet exert on the pad, as `climb_sim`'s F/T sensor). A
    /// non-finite force gives a zero velocity (the pad held where it is).
    #[must_use]
    #[allow(non_snake_case)]
    pub fn reference(&self, foot: usize, X_WF: &Se3, f_F: &Vector3<f64>) -> SwingReference {
        let v = X_WF.rotation * f_F * self.admittance;
        SwingReference {
            foot,
            pose: *X_WF,
            linear_velocity: if v.iter().all(|x| x.is_finite()) {
                v
            } else {
                Vector3::zeros()
            },
            angular_velocity: Vector3::zeros(),
            linear_acceleration: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }
}

/// When the moving foot's magnet switches off ([`StepTimer::with_magnet_release`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MagnetRelease {
    /// At the first tick of the pre-swing transition, as the authors (PAPER-NOTES 4.5).
    /// Default. The pad loses its magnet while it still carries load, so the normal reaction
    /// `F_r,z` that the pad's friction and centre-of-pressure rows then need jumps by up to
    /// `f_m` in one tick; and while the force limit ramps down to
    /// [`crate::WbcSettings::max_normal_force_released`] the pad can no longer carry its
    /// gimbal spring's moment (`|tau| <= 0.02 m F_c,z`), so the last ticks of the transition
    /// have no held solution (`docs/wbc.md` section 3).
    #[default]
    PreSwingStart,
    /// At the first tick of the swing (ours): the magnet stays on (commanded and believed)
    /// through the pre-swing transition, whose ramps then move the net reaction `F_r` off the
    /// pad while the magnet keeps the contact force `F_c,z = F_r,z + f_m` that holds the pad's
    /// moments; the magnet switches off when the pad leaves the contact set.
    SwingStart,
}

/// The phase timer of one step, driven by the loop: [`StepTimer::advance`] each tick,
/// [`StepTimer::write_contacts`] to fill the phase-dependent fields of the controller's contact
/// set.
#[derive(Debug, Clone, PartialEq)]
pub struct StepTimer {
    durations: PhaseDurations,
    moving_foot: usize,
    phase: StepPhase,
    /// Time in the current phase, s.
    t: f64,
    done: bool,
    early_touchdown: Option<EarlyTouchdown>,
    touched_down_early: bool,
    magnet_release: MagnetRelease,
    seating: Option<Seating>,
    roll: Option<RollYield>,
    /// Holding the post-swing start while the landed pad rolls.
    rolling: bool,
    /// The roll's hold is over (or never began) for this step.
    roll_done: bool,
    /// Time held for the roll, s.
    roll_wait: f64,
    /// Waiting for the seating after the post-swing transition's nominal end.
    waiting: bool,
    /// Time waited for the seating, s.
    seating_wait: f64,
    ended_unseated: bool,
}

impl StepTimer {
    /// A step of `moving_foot` (spec foot index) starting in full support.
    ///
    /// # Errors
    /// As [`PhaseDurations::validate`]; [`WbcError::InvalidParameter`] for bad early-touchdown
    /// values.
    pub fn new(
        durations: PhaseDurations,
        moving_foot: usize,
        early_touchdown: Option<EarlyTouchdown>,
    ) -> Result<Self, WbcError> {
        durations.validate()?;
        if let Some(e) = early_touchdown {
            if !(e.after_fraction.is_finite() && (0.0..=1.0).contains(&e.after_fraction)) {
                return Err(WbcError::InvalidParameter {
                    name: "early_touchdown.after_fraction".into(),
                    value: e.after_fraction,
                    reason: "must lie in [0, 1]",
                });
            }
            crate::error::check_at_least(
                "early_touchdown.force_threshold",
                e.force_threshold,
                0.0,
                "must be finite and >= 0 N",
            )?;
        }
        Ok(Self {
            durations,
            moving_foot,
            phase: StepPhase::FullSupport,
            t: 0.0,
            done: false,
            early_touchdown,
            touched_down_early: false,
            magnet_release: MagnetRelease::default(),
            seating: None,
            roll: None,
            rolling: false,
            roll_done: false,
            roll_wait: 0.0,
            waiting: false,
            seating_wait: 0.0,
            ended_unseated: false,
        })
    }

    /// The same timer with a [`Seating`] wait at the end of the post-swing transition.
    ///
    /// # Errors
    /// As [`Seating::validate`].
    pub fn with_seating(mut self, seating: Seating) -> Result<Self, WbcError> {
        seating.validate()?;
        self.seating = Some(seating);
        Ok(self)
    }

    /// The same timer with a [`RollYield`] hold at the start of the post-swing transition.
    ///
    /// # Errors
    /// As [`RollYield::validate`].
    pub fn with_roll_yield(mut self, roll: RollYield) -> Result<Self, WbcError> {
        roll.validate()?;
        self.roll = Some(roll);
        Ok(self)
    }

    /// The roll hold, if any.
    #[must_use]
    pub fn roll_yield(&self) -> Option<RollYield> {
        self.roll
    }

    /// `true` while the timer holds the post-swing start for the landed pad's roll: the foot
    /// is out of the contact set and the caller drives it by [`RollYield::reference`].
    #[must_use]
    pub fn is_rolling(&self) -> bool {
        self.rolling
    }

    /// Time held for the roll so far (or in all, once over), s.
    #[must_use]
    pub fn roll_wait(&self) -> f64 {
        self.roll_wait
    }

    /// The seating wait, if any.
    #[must_use]
    pub fn seating(&self) -> Option<Seating> {
        self.seating
    }

    /// `true` while the timer waits for the landed pad to seat: the post-swing transition's
    /// duration has passed, the step is not done.
    #[must_use]
    pub fn is_seating(&self) -> bool {
        self.waiting
    }

    /// Time waited for the seating so far (or in all, once done), s.
    #[must_use]
    pub fn seating_wait(&self) -> f64 {
        self.seating_wait
    }

    /// `true` if the step ended by the seating timeout with the pad still tilted and turning.
    #[must_use]
    pub fn ended_unseated(&self) -> bool {
        self.ended_unseated
    }

    /// The same timer with the moving foot's magnet switched off at `release` (default
    /// [`MagnetRelease::PreSwingStart`], the authors').
    #[must_use]
    pub fn with_magnet_release(mut self, release: MagnetRelease) -> Self {
        self.magnet_release = release;
        self
    }

    /// When the moving foot's magnet switches off.
    #[must_use]
    pub fn magnet_release(&self) -> MagnetRelease {
        self.magnet_release
    }

    /// The durations.
    #[must_use]
    pub fn durations(&self) -> &PhaseDurations {
        &self.durations
    }

    /// The moving (swing) foot, spec index.
    #[must_use]
    pub fn moving_foot(&self) -> usize {
        self.moving_foot
    }

    /// The current phase.
    #[must_use]
    pub fn phase(&self) -> StepPhase {
        self.phase
    }

    /// Time spent in the current phase, s.
    #[must_use]
    pub fn time_in_phase(&self) -> f64 {
        self.t
    }

    /// Time since the start of the step, s.
    #[must_use]
    pub fn time_in_step(&self) -> f64 {
        let d = self.durations.to_array();
        d[..self.phase.index()].iter().sum::<f64>() + self.t
    }

    /// Fraction of the current phase elapsed, in `[0, 1]`.
    #[must_use]
    pub fn phase_fraction(&self) -> f64 {
        (self.t / self.durations.of(self.phase)).clamp(0.0, 1.0)
    }

    /// `true` once the post-swing transition has ended.
    #[must_use]
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// `true` if the swing was ended by the early-touchdown check.
    #[must_use]
    pub fn touched_down_early(&self) -> bool {
        self.touched_down_early
    }

    /// The moving foot's contact blend: 1 in full support, `1 - cosine_blend(s)` in pre-swing,
    /// 0 in swing, `cosine_blend(s)` in post-swing (1 once done).
    #[must_use]
    pub fn blend(&self) -> f64 {
        if self.done {
            return 1.0;
        }
        let s = self.phase_fraction();
        match self.phase {
            StepPhase::FullSupport => 1.0,
            StepPhase::PreSwing => 1.0 - cosine_blend(s),
            StepPhase::Swing => 0.0,
            StepPhase::PostSwing => cosine_blend(s),
        }
    }

    /// The moving foot's magnet command: off from the start of the pre-swing transition
    /// ([`MagnetRelease::PreSwingStart`], the authors') or of the swing
    /// ([`MagnetRelease::SwingStart`]) to the start of the post-swing transition (touchdown).
    #[must_use]
    pub fn magnet_on(&self) -> bool {
        self.done
            || match self.phase {
                StepPhase::FullSupport | StepPhase::PostSwing => true,
                StepPhase::PreSwing => self.magnet_release == MagnetRelease::SwingStart,
                StepPhase::Swing => false,
            }
    }

    /// Advances by `dt` (s). `sensed_normal_force` is the moving foot's sensed normal force
    /// (N, foot frame `z`), used only by the early-touchdown option during the swing. A
    /// [`Seating`] wait sees the pad as seated: use [`StepTimer::advance_with_tilt`] with it.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] for a non-finite or negative `dt`.
    pub fn advance(&mut self, dt: f64, sensed_normal_force: f64) -> Result<PhaseEvent, WbcError> {
        self.advance_with_tilt(dt, sensed_normal_force, 0.0, 0.0)
    }

    /// [`StepTimer::advance`] with the landed pad's tilt `pad_tilt` (rad, `>= 0`: the angle
    /// between the moving pad's normal and its target normal) and the rate `tilt_rate` at
    /// which its normal turns (rad/s, `>= 0`: the pad's angular velocity orthogonal to its
    /// normal), both from the kinematics of the measured state, which the [`Seating`] wait
    /// reads at the end of the post-swing transition.
    ///
    /// # Errors
    /// [`WbcError::InvalidParameter`] for a non-finite or negative `dt`, `pad_tilt` or
    /// `tilt_rate`.
    pub fn advance_with_tilt(
        &mut self,
        dt: f64,
        sensed_normal_force: f64,
        pad_tilt: f64,
        tilt_rate: f64,
    ) -> Result<PhaseEvent, WbcError> {
        crate::error::check_at_least("dt", dt, 0.0, "time step must be finite and >= 0 s")?;
        crate::error::check_at_least("pad_tilt", pad_tilt, 0.0, "must be finite and >= 0 rad")?;
        crate::error::check_at_least("tilt_rate", tilt_rate, 0.0, "must be finite and >= 0 rad/s")?;
        let unseated = |s: &Seating| pad_tilt > s.tilt && tilt_rate > s.rate;
        if self.done {
            return Ok(PhaseEvent::None);
        }
        if self.waiting
            && let Some(s) = self.seating
        {
            // At the transition's last instant, until the pad seats or the wait times out.
            self.seating_wait += dt;
            if unseated(&s) && self.seating_wait < s.timeout - 0.5 * dt {
                return Ok(PhaseEvent::None);
            }
            self.ended_unseated = unseated(&s);
            self.waiting = false;
            self.done = true;
            return Ok(PhaseEvent::StepDone);
        }
        if self.phase == StepPhase::PostSwing
            && !self.roll_done
            && let Some(r) = self.roll
        {
            // At the transition's first instant while the landed pad rolls.
            if unseated(&r.until) && self.roll_wait < r.until.timeout - 0.5 * dt {
                self.rolling = true;
                self.roll_wait += dt;
                return Ok(PhaseEvent::None);
            }
            self.rolling = false;
            self.roll_done = true;
        }
        self.t += dt;
        if self.phase == StepPhase::Swing
            && let Some(e) = self.early_touchdown
            && self.t >= e.after_fraction * self.durations.swing
            && sensed_normal_force > e.force_threshold
        {
            self.touched_down_early = true;
            self.phase = StepPhase::PostSwing;
            self.t = 0.0;
            return Ok(PhaseEvent::Entered(StepPhase::PostSwing));
        }
        // Half a tick of slack so that accumulated rounding does not add a tick to a phase.
        let end = self.durations.of(self.phase) - 0.5 * dt;
        if self.t < end {
            return Ok(PhaseEvent::None);
        }
        self.t = (self.t - self.durations.of(self.phase)).max(0.0);
        self.phase = match self.phase {
            StepPhase::FullSupport => StepPhase::PreSwing,
            StepPhase::PreSwing => StepPhase::Swing,
            StepPhase::Swing => StepPhase::PostSwing,
            StepPhase::PostSwing
                if self
                    .seating
                    .is_some_and(|s| unseated(&s) && s.timeout > 0.5 * dt) =>
            {
                // The pad is still tilted: wait at the transition's last instant.
                self.waiting = true;
                self.phase = StepPhase::PostSwing;
                self.t = self.durations.post_swing;
                return Ok(PhaseEvent::None);
            }
            StepPhase::PostSwing => {
                self.done = true;
                self.phase = StepPhase::PostSwing;
                self.t = self.durations.post_swing;
                return Ok(PhaseEvent::StepDone);
            }
        };
        Ok(PhaseEvent::Entered(self.phase))
    }

    /// Writes the phase-dependent fields (`stance`, `magnet_on`, `blend`, `load_sharing`) of
    /// every foot: the moving foot per the phase (out of the contact set with its magnet on
    /// while it rolls, [`StepTimer::is_rolling`]), every other foot a firm, load-sharing stance
    /// foot. `mu`, `f_m` and `alpha_s` are left alone.
    ///
    /// # Errors
    /// [`WbcError::UnknownFoot`] if the moving foot is not an index of `contacts`.
    pub fn write_contacts(&self, contacts: &mut [FootContact]) -> Result<(), WbcError> {
        if self.moving_foot >= contacts.len() {
            return Err(WbcError::UnknownFoot {
                name: format!("#{}", self.moving_foot),
            });
        }
        let transition = !self.done && self.phase != StepPhase::FullSupport;
        for (k, c) in contacts.iter_mut().enumerate() {
            if k == self.moving_foot {
                c.stance = !self.rolling && (self.done || self.phase != StepPhase::Swing);
                c.magnet_on = self.magnet_on();
                c.blend = self.blend();
                c.load_sharing = !transition;
            } else {
                c.stance = true;
                c.magnet_on = true;
                c.blend = 1.0;
                c.load_sharing = true;
            }
        }
        Ok(())
    }
}

//! The motion script: which foot swings when, how far and how high, and the phase durations
//! (PAPER-NOTES 4.5 and 6; the authors' `climbset*.yaml`).

use centroidal_planner::PhaseDurations;
use magneto_model::RobotSpec;
use serde::{Deserialize, Serialize};

use crate::error::ControlError;

/// The four phases of one step (section 2.2.4; PAPER-NOTES 4.5), in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepPhase {
    /// Full support (`Tf`): all feet in contact, magnets on; the step is planned on its first
    /// tick.
    FullSupport,
    /// Pre-swing transition (`Tt1`): the moving foot's magnet is off, its force limit and
    /// weights ramp down.
    PreSwing,
    /// Swing (`Ts`): the moving foot is out of the contact set.
    Swing,
    /// Post-swing transition (`Tt2`): magnet on at touchdown, the ramps reversed.
    PostSwing,
}

impl StepPhase {
    /// The four phases in execution order.
    pub const ALL: [StepPhase; 4] = [
        StepPhase::FullSupport,
        StepPhase::PreSwing,
        StepPhase::Swing,
        StepPhase::PostSwing,
    ];

    /// Position in [`StepPhase::ALL`] (the index into [`MotionScript::durations`]).
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// Short name (`full-support`, `pre-swing`, `swing`, `post-swing`), as in the CSV files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            StepPhase::FullSupport => "full-support",
            StepPhase::PreSwing => "pre-swing",
            StepPhase::Swing => "swing",
            StepPhase::PostSwing => "post-swing",
        }
    }

    /// Whether the moving foot is in the contact set (all phases but swing).
    #[must_use]
    pub fn moving_foot_in_contact(self) -> bool {
        self != StepPhase::Swing
    }

    /// Whether the moving foot's magnet is on (off in pre-swing and swing, PAPER-NOTES 4.5).
    #[must_use]
    pub fn moving_foot_magnet_on(self) -> bool {
        matches!(self, StepPhase::FullSupport | StepPhase::PostSwing)
    }
}

impl From<wbc_qp::StepPhase> for StepPhase {
    /// The same phase (`wbc-qp`'s phase timer runs the steps; this type carries the serde and
    /// CSV names).
    fn from(p: wbc_qp::StepPhase) -> Self {
        match p {
            wbc_qp::StepPhase::FullSupport => StepPhase::FullSupport,
            wbc_qp::StepPhase::PreSwing => StepPhase::PreSwing,
            wbc_qp::StepPhase::Swing => StepPhase::Swing,
            wbc_qp::StepPhase::PostSwing => StepPhase::PostSwing,
        }
    }
}

fn default_sequence() -> Vec<String> {
    ["AR", "BL", "BR", "AL"].map(String::from).to_vec()
}

/// The motion script of a climb. Serde form (TOML/JSON keys are the field names); unknown keys
/// are rejected. Validate it against the robot with [`MotionScript::validate`].
///
/// ```
/// use climb_control::MotionScript;
/// let s = MotionScript::slope();
/// assert_eq!(s.sequence, ["AR", "BL", "BR", "AL"]);
/// assert!((s.step_duration() - 0.70).abs() < 1e-12);
/// let d = s.planner_durations(); // T1 = Tf, T2 = Tt1 + Ts, T3 = Tt2 (PAPER-NOTES 2.2)
/// assert!((d.t2 - 0.30).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionScript {
    /// Swing-foot sequence by foot name, repeated cyclically. Default `AR, BL, BR, AL` (the
    /// paper's left-bottom, right-top, left-top, right-bottom; PAPER-NOTES 6).
    #[serde(default = "default_sequence")]
    pub sequence: Vec<String>,
    /// Step vector in the base frame `B`, m. The swing foot moves by the part of
    /// `R_WB step_base` tangent to its contact surface. Default `(-0.1, 0, 0)`: the robot climbs
    /// along `-x_B`.
    pub step_base: [f64; 3],
    /// Height of the swing foot's mid point above the straight line, along the contact normal,
    /// m (`>= 0`). Default 0.05.
    pub swing_height: f64,
    /// Phase durations `[Tf, Tt1, Ts, Tt2]` (full support, pre-swing transition, swing,
    /// post-swing transition), s, each `> 0`. Default `[0.25, 0.05, 0.25, 0.15]`.
    pub durations: [f64; 4],
}

impl Default for MotionScript {
    fn default() -> Self {
        Self::slope()
    }
}

impl MotionScript {
    /// The slope script (`climbset.yaml`, PAPER-NOTES 6): step 0.1 m along `-x_B`, swing height
    /// 0.05 m, durations `[0.25, 0.05, 0.25, 0.15]` s.
    #[must_use]
    pub fn slope() -> Self {
        Self {
            sequence: default_sequence(),
            step_base: [-0.1, 0.0, 0.0],
            swing_height: 0.05,
            durations: [0.25, 0.05, 0.25, 0.15],
        }
    }

    /// The hexagonal-column script (`climbset_normal.yaml`, PAPER-NOTES 6.1): step 0.07 m,
    /// swing height 0.03 m, durations `[0.30, 0.05, 0.25, 0.10]` s.
    #[must_use]
    pub fn hexagonal() -> Self {
        Self {
            sequence: default_sequence(),
            step_base: [-0.07, 0.0, 0.0],
            swing_height: 0.03,
            durations: [0.30, 0.05, 0.25, 0.10],
        }
    }

    /// Duration of one step `Tf + Tt1 + Ts + Tt2`, s.
    #[must_use]
    pub fn step_duration(&self) -> f64 {
        self.durations.iter().sum()
    }

    /// The planner's three durations from the four periods (PAPER-NOTES 2.2):
    /// `T1 = Tf`, `T2 = Tt1 + Ts`, `T3 = Tt2`.
    #[must_use]
    pub fn planner_durations(&self) -> PhaseDurations {
        let [tf, tt1, ts, tt2] = self.durations;
        PhaseDurations::from_state_machine(tf, tt1, ts, tt2)
    }

    /// The phase at time `t` (s since the start of the step) and the time since the start of
    /// that phase, s. Times past the end stay in the post-swing transition.
    #[must_use]
    pub fn phase_at(&self, t: f64) -> (StepPhase, f64) {
        let mut start = 0.0;
        for phase in StepPhase::ALL {
            let d = self.durations[phase.index()];
            if t < start + d || phase == StepPhase::PostSwing {
                return (phase, (t - start).max(0.0));
            }
            start += d;
        }
        (StepPhase::PostSwing, 0.0)
    }

    /// Start of `phase`, s since the start of the step.
    #[must_use]
    pub fn phase_start(&self, phase: StepPhase) -> f64 {
        self.durations[..phase.index()].iter().sum()
    }

    /// Checks every value and resolves the sequence against the robot's feet: returns the
    /// sequence as foot indices of `spec`.
    ///
    /// # Errors
    /// [`ControlError::InvalidSetting`] naming `script.durations[i]`, `script.swing_height`,
    /// `script.step_base[i]` or `script.sequence` (empty);
    /// [`ControlError::UnknownFoot`] naming `script.sequence[i]`.
    pub fn validate(&self, spec: &RobotSpec) -> Result<Vec<usize>, ControlError> {
        for (i, &d) in self.durations.iter().enumerate() {
            if !(d.is_finite() && d > 0.0) {
                return Err(ControlError::invalid(
                    format!("script.durations[{i}]"),
                    d,
                    "every phase duration must be finite and > 0 s",
                ));
            }
        }
        if !(self.swing_height.is_finite() && self.swing_height >= 0.0) {
            return Err(ControlError::invalid(
                "script.swing_height",
                self.swing_height,
                "must be finite and >= 0 m",
            ));
        }
        for (i, &s) in self.step_base.iter().enumerate() {
            if !s.is_finite() {
                return Err(ControlError::invalid(
                    format!("script.step_base[{i}]"),
                    s,
                    "must be finite (m)",
                ));
            }
        }
        if self.sequence.is_empty() {
            return Err(ControlError::invalid(
                "script.sequence",
                f64::NAN,
                "the swing sequence names no foot",
            ));
        }
        self.sequence
            .iter()
            .enumerate()
            .map(|(i, name)| {
                spec.foot(name).map_err(|_| ControlError::UnknownFoot {
                    name: name.clone(),
                    context: format!("script.sequence[{i}]"),
                    known: known_feet(spec),
                })
            })
            .collect()
    }
}

/// The robot's foot names, comma separated (for error messages).
pub(crate) fn known_feet(spec: &RobotSpec) -> String {
    spec.feet
        .iter()
        .map(|f| f.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_partition_the_step() {
        let s = MotionScript::slope();
        let mut t = 0.0;
        let mut seen = Vec::new();
        while t < s.step_duration() {
            let (p, tp) = s.phase_at(t);
            assert!(tp >= 0.0 && tp <= s.durations[p.index()] + 1e-12);
            assert!((s.phase_start(p) + tp - t).abs() < 1e-12);
            if seen.last() != Some(&p) {
                seen.push(p);
            }
            t += 0.001;
        }
        assert_eq!(seen, StepPhase::ALL);
        assert_eq!(s.phase_at(10.0).0, StepPhase::PostSwing);
    }
}

//! `RobotSpec`: which joints are actuated or passive, and which frames are feet/contacts.

use crate::error::ModelError;
use crate::model::Model;

/// A foot: a named contact with its frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Foot {
    /// Foot name (for Magneto `AL`, `AR`, `BL`, `BR`).
    pub name: String,
    /// Frame index of the contact frame (`{name}_foot_link` for Magneto; its z axis is the pad
    /// normal).
    pub frame: usize,
    /// Name of that frame.
    pub frame_name: String,
}

/// Actuated/passive split of the joints and the robot's feet, on top of a [`Model`].
///
/// Nothing here assumes a number of legs: [`RobotSpec::magneto`] finds every
/// `{LEG}_foot_link` frame, so the six-legged variant works unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// Actuated joint indices (model joint ids), in model order.
    pub actuated: Vec<usize>,
    /// Passive 1-dof joint indices (model joint ids), in model order. The free-flyer is
    /// passive too and not listed.
    pub passive: Vec<usize>,
    /// Feet in lexicographic name order (`AL`, `AR`, `BL`, `BR` for Magneto).
    pub feet: Vec<Foot>,
}

impl RobotSpec {
    /// Builds a spec from joint names and `(foot name, frame name)` pairs; every 1-dof joint
    /// not listed as actuated is passive.
    ///
    /// # Errors
    /// [`ModelError::UnknownJoint`], [`ModelError::UnknownFrame`].
    pub fn new(
        model: &Model,
        actuated: &[&str],
        feet: &[(&str, &str)],
    ) -> Result<RobotSpec, ModelError> {
        let mut act = actuated
            .iter()
            .map(|n| model.joint_id(n))
            .collect::<Result<Vec<_>, _>>()?;
        act.sort_unstable();
        act.dedup();
        let passive = (1..model.njoints()).filter(|j| !act.contains(j)).collect();
        let feet = feet
            .iter()
            .map(|(name, frame)| {
                Ok(Foot {
                    name: (*name).to_owned(),
                    frame: model.frame_id(frame)?,
                    frame_name: (*frame).to_owned(),
                })
            })
            .collect::<Result<Vec<_>, ModelError>>()?;
        Ok(RobotSpec {
            actuated: act,
            passive,
            feet,
        })
    }

    /// Magneto's spec: feet are the legs `X` with a `X_foot_link` frame (`AL`, `AR`, `BL`, `BR`
    /// for Magneto, six for the hexapod); actuated joints `X_coxa_joint`, `X_femur_joint`,
    /// `X_tibia_joint` of each leg; everything else (the gimbal `X_foot_joint_1..3`) passive.
    ///
    /// # Errors
    /// [`ModelError::UnknownFrame`] (`"*_foot_link"`) if no foot frame exists,
    /// [`ModelError::UnknownJoint`] if a leg lacks one of its actuated joints.
    pub fn magneto(model: &Model) -> Result<RobotSpec, ModelError> {
        let mut legs: Vec<&str> = model
            .frames
            .iter()
            .filter_map(|f| f.name.strip_suffix("_foot_link"))
            .collect();
        legs.sort_unstable();
        if legs.is_empty() {
            return Err(ModelError::UnknownFrame {
                name: "*_foot_link".into(),
            });
        }
        let mut actuated = Vec::new();
        for leg in &legs {
            for part in ["coxa", "femur", "tibia"] {
                actuated.push(format!("{leg}_{part}_joint"));
            }
        }
        let actuated: Vec<&str> = actuated.iter().map(String::as_str).collect();
        let frames: Vec<String> = legs.iter().map(|l| format!("{l}_foot_link")).collect();
        let feet: Vec<(&str, &str)> = legs
            .iter()
            .zip(frames.iter())
            .map(|(l, f)| (*l, f.as_str()))
            .collect();
        Self::new(model, &actuated, &feet)
    }

    /// Feet from frame names only (`--feet` on the command line): each foot is named after
    /// its frame.
    ///
    /// # Errors
    /// [`ModelError::UnknownFrame`] naming the first missing frame.
    pub fn with_feet_frames(model: &Model, frames: &[&str]) -> Result<RobotSpec, ModelError> {
        let feet: Vec<(&str, &str)> = frames.iter().map(|f| (*f, *f)).collect();
        Self::new(model, &[], &feet)
    }

    /// Velocity indices (in `v`) of the actuated joints.
    #[must_use]
    pub fn actuated_v_indices(&self, model: &Model) -> Vec<usize> {
        self.actuated
            .iter()
            .map(|&j| model.joints[j].idx_v)
            .collect()
    }

    /// Velocity indices of the passive 1-dof joints.
    #[must_use]
    pub fn passive_v_indices(&self, model: &Model) -> Vec<usize> {
        self.passive
            .iter()
            .map(|&j| model.joints[j].idx_v)
            .collect()
    }

    /// For each joint of [`RobotSpec::passive`] (same order), whether a foot frame is attached
    /// to it (Magneto's `*_foot_joint_3`, the pad's yaw about its normal).
    #[must_use]
    pub fn passive_carries_foot(&self, model: &Model) -> Vec<bool> {
        self.passive
            .iter()
            .map(|&j| self.feet.iter().any(|f| model.frames[f.frame].parent == j))
            .collect()
    }

    /// Foot index (into [`RobotSpec::feet`]) by foot name.
    ///
    /// Like every name lookup of the workspace ([`Model::joint_id`], [`Model::frame_id`],
    /// `Simulator::foot_index`, `StepProblem::foot_index`, `ContactEstimator::foot_id`), it
    /// returns a plain `usize` index or an error naming the unknown name.
    ///
    /// # Errors
    /// [`ModelError::UnknownFoot`] naming `name` and the known feet.
    pub fn foot(&self, name: &str) -> Result<usize, ModelError> {
        self.feet
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| ModelError::UnknownFoot {
                name: name.to_owned(),
                known: self
                    .feet
                    .iter()
                    .map(|f| f.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }
}

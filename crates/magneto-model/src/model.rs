//! The constant robot model: kinematic tree, joint data, body inertias and frames.

use crate::composite::InertiaO;
use crate::error::ModelError;
use climb_core::spatial::{Inertia, InertiaViolation, Motion, Se3};
use nalgebra::{DVector, Vector3};
use std::collections::HashMap;

/// Index of the free-flyer root joint (always 0).
pub const ROOT_JOINT: usize = 0;

/// Kind of a joint of the tree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// The floating base: `nq = 7` (`p_WB`, `quat_WB` as x, y, z, w), `nv = 6` (linear and
    /// angular velocity of `B` in `B`).
    FreeFlyer,
    /// Rotation about the unit `axis` (joint frame), angle in rad. `continuous` joints have no
    /// position limits.
    Revolute {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
        /// True for URDF `continuous` joints.
        continuous: bool,
    },
    /// Translation along the unit `axis` (joint frame), in m.
    Prismatic {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
}

/// One joint of the tree and the body it carries.
#[derive(Debug, Clone, PartialEq)]
pub struct JointModel {
    /// URDF joint name (`"root_joint"` for the free-flyer).
    pub name: String,
    /// Joint kind and axis.
    pub kind: JointKind,
    /// Name of the URDF link this joint moves (the body's frame is the joint frame).
    pub link: String,
    /// First index in `q`.
    pub idx_q: usize,
    /// First index in `v`.
    pub idx_v: usize,
    /// Number of configuration coordinates (7 or 1).
    pub nq: usize,
    /// Number of velocity coordinates (6 or 1).
    pub nv: usize,
}

/// Why a loaded model deviates from a literal reading of the URDF.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum LoadWarning {
    /// A link below the negligible-mass threshold has a non-physical inertia; it was kept
    /// exactly as written (and merged into its parent if attached by a fixed joint).
    NegligibleBody {
        /// The link.
        link: String,
        /// Its mass (kg).
        mass: f64,
        /// The condition its inertia violates.
        violation: InertiaViolation,
    },
    /// A link's inertia is not physical and was loaded exactly as written
    /// ([`crate::InertiaPolicy::Warn`], or [`crate::InertiaPolicy::Repair`] when there is no
    /// positive moment to repair from).
    NonPhysicalInertia {
        /// The link.
        link: String,
        /// Its mass (kg).
        mass: f64,
        /// The condition its inertia violates.
        violation: InertiaViolation,
    },
    /// A link's non-physical inertia was replaced by the nearest physical one
    /// ([`crate::InertiaPolicy::Repair`]): same mass, CoM and principal axes, principal
    /// moments raised.
    RepairedInertia {
        /// The link.
        link: String,
        /// The condition the inertia as written violates.
        violation: InertiaViolation,
        /// Principal moments of the rotational inertia about the CoM as written (kg m^2,
        /// ascending).
        principal_moments_before: [f64; 3],
        /// Principal moments after the repair (kg m^2, ascending).
        principal_moments_after: [f64; 3],
    },
    /// Links above the requested root link were dropped (with the joints that attach them).
    DroppedAncestors {
        /// The dropped joints.
        joints: Vec<String>,
    },
}

impl std::fmt::Display for LoadWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NegligibleBody {
                link,
                mass,
                violation,
            } => write!(
                f,
                "link `{link}` ({mass:e} kg) is below the negligible-mass threshold and its \
                 inertia is non-physical ({violation}); kept exactly as written"
            ),
            Self::NonPhysicalInertia {
                link,
                mass,
                violation,
            } => write!(
                f,
                "link `{link}` ({mass} kg) has a non-physical inertia ({violation}); loaded \
                 exactly as written (inertia policy `warn`)"
            ),
            Self::RepairedInertia {
                link,
                violation,
                principal_moments_before: b,
                principal_moments_after: a,
            } => write!(
                f,
                "link `{link}`: non-physical inertia ({violation}) repaired (--inertia repair): \
                 `repair`): principal moments {:e}, {:e}, {:e} -> {:e}, {:e}, {:e} kg m^2",
                b[0], b[1], b[2], a[0], a[1], a[2]
            ),
            Self::DroppedAncestors { joints } => {
                write!(
                    f,
                    "dropped the joints above the root link: {}",
                    joints.join(", ")
                )
            }
        }
    }
}

/// A named frame rigidly attached to a joint's body: every URDF link (including links merged
/// through fixed joints) is a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The link name.
    pub name: String,
    /// The joint (body) it is attached to.
    pub parent: usize,
    /// `X_JF`: the frame's pose in its parent joint frame.
    pub placement: Se3,
}

/// The constant part of a robot model (Pinocchio's `Model`): tree topology, joint placements
/// and axes, body inertias, limits and frames. Built once (see [`Model::from_urdf_file`]);
/// algorithms take it by shared reference together with a [`crate::Data`].
///
/// Joint 0 is always the free-flyer at the URDF root link. Joints are numbered depth-first,
/// children visited in lexicographic joint-name order (`docs/conventions.md`), so
/// `parents[i] < i` for every `i > 0`.
#[derive(Debug, Clone)]
pub struct Model {
    /// Robot name from the URDF.
    pub name: String,
    /// Configuration dimension (`nv + 1`).
    pub nq: usize,
    /// Velocity dimension.
    pub nv: usize,
    /// The joints, index 0 the free-flyer.
    pub joints: Vec<JointModel>,
    /// `parents[i]`: parent joint of joint `i` (`parents[0] = 0`, unused).
    pub parents: Vec<usize>,
    /// `X_{parent(i), i}` at zero joint position: pose of joint `i`'s frame in its parent joint
    /// frame (identity for the free-flyer, whose parent is the world). Read-only in practice:
    /// the topology fields (`joints`, `parents`, `joint_placements`, `subspaces`, `frames`)
    /// have derived caches built by the loader.
    pub joint_placements: Vec<Se3>,
    /// Motion subspace of each 1-dof joint in its own frame (`[linear; angular]`:
    /// `[0; axis]` revolute, `[axis; 0]` prismatic); zero for the free-flyer (its subspace is
    /// the identity).
    pub subspaces: Vec<Motion>,
    /// Body inertia carried by each joint, expressed in the joint frame, fixed children merged.
    /// Change it only through [`Model::set_body_inertia`] (the algorithms use a derived cache).
    pub inertias: Vec<Inertia>,
    /// `subtree_end[i]`: one past the last joint of the subtree rooted at `i` (depth-first).
    pub subtree_end: Vec<usize>,
    /// Frames (one per URDF link).
    pub frames: Vec<Frame>,
    /// Gravity in the world frame (m/s^2), default `(0, 0, -9.81)`.
    pub gravity: Vector3<f64>,
    /// Lower position limit per configuration coordinate (rad or m; `-inf` when none; the
    /// free-flyer entries are `-inf`).
    pub lower_position_limit: DVector<f64>,
    /// Upper position limit per configuration coordinate.
    pub upper_position_limit: DVector<f64>,
    /// Velocity limit per velocity coordinate (rad/s or m/s; `inf` for the free-flyer).
    pub velocity_limit: DVector<f64>,
    /// Effort limit per velocity coordinate (N m or N, from the URDF; `inf` for the free-flyer).
    pub effort_limit: DVector<f64>,
    /// Viscous damping per velocity coordinate (N m s/rad or N s/m, from the URDF
    /// `<dynamics damping>`; 0 for the free-flyer). The algorithms do not apply it: it is
    /// data for the simulator and controller.
    pub damping: DVector<f64>,
    /// Coulomb friction per velocity coordinate (URDF `<dynamics friction>`), not applied.
    pub friction: DVector<f64>,
    /// What the loader accepted leniently.
    pub warnings: Vec<LoadWarning>,
    pub(crate) joint_ids: HashMap<String, usize>,
    pub(crate) frame_ids: HashMap<String, usize>,
    /// Precomputed joint-axis specialisation per joint.
    pub(crate) axis_kind: Vec<AxisKind>,
    /// Whether each frame's placement `X_JF` is the identity (the frame is its joint's frame).
    pub(crate) frame_is_joint: Vec<bool>,
    /// Body inertias in origin form (see `composite.rs`).
    pub(crate) inertias_o: Vec<InertiaO>,
    /// Body inertias as 6x6 matrices (ABA).
    pub(crate) inertia_matrices: Vec<nalgebra::Matrix6<f64>>,
}

/// Joint-axis specialisation used by the kinematics inner loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AxisKind {
    /// The free-flyer.
    Free,
    /// Revolute about `+x`, `+y`, `+z` of the joint frame.
    RevX,
    RevY,
    RevZ,
    /// Revolute about another axis.
    Rev,
    /// Prismatic (any axis).
    Prism,
}

impl Model {
    /// Number of joints including the free-flyer.
    #[must_use]
    pub fn njoints(&self) -> usize {
        self.joints.len()
    }

    /// Replaces the body inertia of joint `joint` (in its joint frame), e.g. to add a payload,
    /// keeping the derived caches consistent.
    ///
    /// # Errors
    /// [`ModelError::UnknownJoint`] for a bad index.
    pub fn set_body_inertia(&mut self, joint: usize, inertia: Inertia) -> Result<(), ModelError> {
        if joint >= self.joints.len() {
            return Err(ModelError::UnknownJoint {
                name: format!("#{joint}"),
            });
        }
        self.inertias[joint] = inertia;
        self.inertias_o[joint] = InertiaO::from_inertia(&inertia);
        self.inertia_matrices[joint] = inertia.matrix();
        Ok(())
    }

    /// Joint index by URDF joint name (`"root_joint"` is the free-flyer).
    ///
    /// # Errors
    /// [`ModelError::UnknownJoint`].
    pub fn joint_id(&self, name: &str) -> Result<usize, ModelError> {
        self.joint_ids
            .get(name)
            .copied()
            .ok_or_else(|| ModelError::UnknownJoint {
                name: name.to_owned(),
            })
    }

    /// Frame index by URDF link name.
    ///
    /// # Errors
    /// [`ModelError::UnknownFrame`].
    pub fn frame_id(&self, name: &str) -> Result<usize, ModelError> {
        self.frame_ids
            .get(name)
            .copied()
            .ok_or_else(|| ModelError::UnknownFrame {
                name: name.to_owned(),
            })
    }

    /// Names of the 1-dof joints in `q`/`v` order (after the free-flyer).
    #[must_use]
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints[1..].iter().map(|j| j.name.as_str()).collect()
    }

    /// Total mass (kg).
    #[must_use]
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.mass).sum()
    }

    /// Gravity as a spatial motion `[g; 0]` in the world frame.
    #[must_use]
    pub fn gravity_motion(&self) -> Motion {
        Motion::new(self.gravity, Vector3::zeros())
    }

    pub(crate) fn check_q(&self, q: &DVector<f64>) -> Result<(), ModelError> {
        check_vec("q", q, self.nq)?;
        let n2: f64 = (3..7).map(|k| q[k] * q[k]).sum();
        if n2 < 1e-20 {
            return Err(ModelError::ZeroQuaternion);
        }
        Ok(())
    }
}

/// Checks the length and finiteness of a vector argument.
pub(crate) fn check_vec(
    what: &'static str,
    x: &DVector<f64>,
    expected: usize,
) -> Result<(), ModelError> {
    if x.len() != expected {
        return Err(ModelError::DimensionMismatch {
            what,
            expected,
            got: x.len(),
        });
    }
    if let Some(index) = x.iter().position(|e| !e.is_finite()) {
        return Err(ModelError::NonFinite { what, index });
    }
    Ok(())
}

//! The error type of `magneto-model`.

use climb_core::spatial::InertiaViolation;
use thiserror::Error;

/// Errors returned by the URDF loader, the robot spec and the algorithms' input checks.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating-system message.
        message: String,
    },
    /// The document is not well-formed URDF XML.
    #[error("malformed URDF: {message}")]
    Parse {
        /// The parser's message.
        message: String,
    },
    /// A joint refers to a link that the document does not define.
    #[error("joint `{joint}` refers to unknown {role} link `{link}`")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link name.
        link: String,
    },
    /// Two links or two joints share a name.
    #[error("duplicate {kind} name `{name}`")]
    DuplicateName {
        /// `"link"` or `"joint"`.
        kind: &'static str,
        /// The repeated name.
        name: String,
    },
    /// The joints do not form a tree: a link has two parents, or links form a cycle.
    #[error("kinematic loop at link `{link}`: {detail}")]
    KinematicLoop {
        /// A link on the loop.
        link: String,
        /// What was found.
        detail: String,
    },
    /// The tree has several root links (disconnected bodies) or none.
    #[error("the URDF must have exactly one root link, found {roots:?}")]
    RootCount {
        /// The root links found.
        roots: Vec<String>,
    },
    /// A link's inertia is not physically realisable. Non-finite entries and negative masses
    /// are always this error; other violations only with [`crate::InertiaPolicy::Reject`] (the
    /// message names the option that loads the file).
    #[error(
        "non-physical inertia of link `{link}`: {violation} (to load it anyway set \
         UrdfOptions::inertia to InertiaPolicy::Warn (as written) or InertiaPolicy::Repair \
         (nearest physical inertia); `slip-bench model --inertia warn|repair`)"
    )]
    NonPhysicalInertia {
        /// The link.
        link: String,
        /// The violated condition.
        violation: InertiaViolation,
    },
    /// The joint type is not supported (floating, planar, spherical, mimic...).
    #[error("joint `{joint}` has unsupported type `{kind}`")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type as written in the URDF.
        kind: String,
    },
    /// A joint axis is zero or not finite, or a joint origin is not finite.
    #[error("joint `{joint}` has an invalid {what}")]
    InvalidJoint {
        /// The joint.
        joint: String,
        /// `"axis"` or `"origin"` or `"limit"`.
        what: &'static str,
    },
    /// The URDF still contains virtual floating-base joints above the real base link.
    #[error(
        "URDF has virtual base joints {joints:?} above link `{base_link}`; load it with \
         UrdfOptions::root_link = Some(\"{base_link}\") (or use assets/magneto.urdf)"
    )]
    VirtualBaseJoints {
        /// The first link with a non-negligible mass.
        base_link: String,
        /// The virtual joints, root first.
        joints: Vec<String>,
    },
    /// No frame (link) has this name.
    #[error("unknown frame `{name}`")]
    UnknownFrame {
        /// The requested name.
        name: String,
    },
    /// No joint has this name.
    #[error("unknown joint `{name}`")]
    UnknownJoint {
        /// The requested name.
        name: String,
    },
    /// No foot of the [`crate::RobotSpec`] has this name.
    #[error("unknown foot `{name}` (feet are {known})")]
    UnknownFoot {
        /// The requested name.
        name: String,
        /// The spec's foot names, comma separated.
        known: String,
    },
    /// A joint addressed by name in a configuration helper ([`crate::Model::set_joint_position`])
    /// has more than one coordinate: the free-flyer `root_joint`, set with
    /// [`crate::Model::set_base_pose`].
    #[error(
        "joint `{joint}` has {nq} configuration coordinates, not one (the free-flyer: use \
         Model::set_base_pose)"
    )]
    MultiDofJoint {
        /// The joint.
        joint: String,
        /// Its number of configuration coordinates.
        nq: usize,
    },
    /// A base pose given to [`crate::Model::set_base_pose`] is not a rigid transform.
    #[error("invalid base pose: {reason}")]
    InvalidBasePose {
        /// What is wrong (non-finite entry, rotation not orthonormal).
        reason: String,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("non-finite value in {what} at index {index}")]
    NonFinite {
        /// Which input (`"q"`, `"v"`, `"tau"`, `"a"`, `"fext"`...).
        what: &'static str,
        /// Index of the first offending entry.
        index: usize,
    },
    /// A vector or matrix has the wrong size.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Actual size.
        got: usize,
    },
    /// An articulated inertia is singular (a joint drives no mass), so ABA cannot solve.
    #[error("singular articulated inertia at joint `{joint}` (the joint moves no mass)")]
    SingularInertia {
        /// The joint.
        joint: String,
    },
    /// The robot has no mass, so its centre of mass is undefined.
    #[error("the model has zero total mass: centre of mass undefined")]
    ZeroMass,
    /// The base quaternion of `q` has (numerically) zero norm.
    #[error("base quaternion in q has zero norm")]
    ZeroQuaternion,
}

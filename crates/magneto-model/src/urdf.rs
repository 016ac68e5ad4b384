//! URDF loading (urdf-rs) into a [`Model`] with a free-flyer root.
//!
//! # What is read, what is ignored
//! Links (inertial only), joints (`revolute`, `continuous`, `prismatic`, `fixed`; origin,
//! axis, limits, dynamics). Visual and collision geometry (including `package://` meshes),
//! materials, `<transmission>`, `<gazebo>` and any other tags are ignored and never need to
//! exist on disk. `mimic` is ignored (the joint is loaded as an independent joint).
//! `floating`, `planar` and `spherical` joints are rejected with
//! [`ModelError::UnsupportedJoint`].
//!
//! # Tree
//! The free-flyer joint `root_joint` is attached at the root link (or at
//! [`UrdfOptions::root_link`]). Joints are numbered depth-first with children visited in
//! lexicographic joint-name order (Pinocchio's order). A fixed joint merges its child link
//! into the parent body exactly: the inertia is transformed and added
//! ([`climb_core::spatial::Inertia`]'s `+`), and the child becomes a frame of the parent body.
//!
//! # Non-physical inertias: the inertia policy
//! A link's spatial inertia is physical when its mass is positive and its rotational inertia
//! about the CoM is symmetric positive definite with principal moments satisfying the triangle
//! inequality `I_a + I_b >= I_c` ([`climb_core::spatial::Inertia::check`]). What the loader
//! does with a link that is not, in this order:
//! 1. A link with no `<inertial>` (mass 0, zero inertia) is a massless frame: always accepted.
//!    Non-finite entries and negative masses are always an error
//!    ([`ModelError::NonPhysicalInertia`]): nothing can load or repair them.
//! 2. *Negligible bodies*: a link lighter than [`UrdfOptions::negligible_mass`] (default
//!    `1e-3` kg; the authors' Magneto URDF has 1e-6 kg foot links with a rank-one inertia and
//!    1e-8 kg virtual base links) is accepted exactly as written and recorded as a
//!    [`LoadWarning::NegligibleBody`]; with [`UrdfOptions::strict`] it is rejected. This is a
//!    numerical tolerance for placeholder bodies, not a way to load a real body (raising the
//!    threshold to 1 kg to load a robot is a misuse: use the policy below).
//! 3. Every other link follows [`UrdfOptions::inertia`] ([`InertiaPolicy`]):
//!    - [`InertiaPolicy::Reject`] (the default): [`ModelError::NonPhysicalInertia`] names the
//!      link, the violated condition and the option that would load it;
//!    - [`InertiaPolicy::Warn`]: load the inertia exactly as written, as Pinocchio does, and
//!      record a [`LoadWarning::NonPhysicalInertia`] (the dynamics are then Pinocchio's;
//!      `tests/anymal_c.rs` checks them against Pinocchio on ANYmal C);
//!    - [`InertiaPolicy::Repair`]: replace it by the nearest physical inertia in the
//!      principal axes, raising moments only (see [`InertiaPolicy::Repair`]), and record a
//!      [`LoadWarning::RepairedInertia`] with the moments before and after. MuJoCo's
//!      `balanceinertia` is the precedent (it sets all three moments to their mean instead).
//!
//! `assets/magneto.urdf` and `assets/magneto-hexa.urdf` load with no warning at all.
//!
//! # Virtual base joints
//! The reference Magneto URDFs model the floating base as six virtual joints (PX, PY, PZ, RZ,
//! RY, RX) through 1e-8 kg links above `base_link`. Adding a free-flyer on top would make the
//! base twelve-dof and the mass matrix singular, so by default such a file is reported with
//! [`ModelError::VirtualBaseJoints`] naming the joints and the base link. Load it with
//! `UrdfOptions { root_link: Some("base_link".into()), .. }` to drop the virtual chain (each
//! dropped joint is listed in a [`LoadWarning::DroppedAncestors`]), or use
//! `assets/magneto.urdf`, which has the same physical data without them.

use crate::composite::InertiaO;
use crate::error::ModelError;
use crate::model::{AxisKind, Frame, JointKind, JointModel, LoadWarning, Model};
use climb_core::spatial::{Inertia, InertiaViolation, Motion, Se3};
use nalgebra::{DVector, Matrix3, Vector3};
use std::collections::HashMap;

/// What the URDF loader does with a non-physical inertia of a non-negligible link (see the
/// [module docs](self)). `slip-bench model --inertia reject|warn|repair` exposes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InertiaPolicy {
    /// Refuse the file: [`ModelError::NonPhysicalInertia`] names the link, the violated
    /// condition and this option. The default.
    #[default]
    Reject,
    /// Load the inertia exactly as written (as Pinocchio does) and record a
    /// [`LoadWarning::NonPhysicalInertia`].
    Warn,
    /// Load the nearest physical inertia and record a [`LoadWarning::RepairedInertia`]. In the
    /// principal axes of the (symmetrised) rotational inertia, with moments
    /// `I_0 <= I_1 <= I_2`: moments below `1e-6 I_2` are raised to `1e-6 I_2` (positive
    /// definite), then, if `I_0 + I_1 < I_2`, the smallest is raised to `I_2 - I_1` (the
    /// triangle inequality, with equality; if `I_0 = I_1`, both are raised to `I_2 / 2`, which
    /// does not depend on the choice of their axes). The axes, the mass and the CoM are kept,
    /// and no moment is lowered. A massless link with a non-zero inertia gets the zero inertia. A link
    /// whose rotational inertia has no positive moment (a point mass or worse) cannot be given
    /// a scale and is loaded as written with a [`LoadWarning::NonPhysicalInertia`].
    Repair,
}

impl std::str::FromStr for InertiaPolicy {
    type Err = String;

    /// `"reject"`, `"warn"` or `"repair"`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "reject" => Ok(Self::Reject),
            "warn" => Ok(Self::Warn),
            "repair" => Ok(Self::Repair),
            other => Err(format!(
                "unknown inertia policy `{other}` (expected reject, warn or repair)"
            )),
        }
    }
}

impl std::fmt::Display for InertiaPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Reject => "reject",
            Self::Warn => "warn",
            Self::Repair => "repair",
        })
    }
}

/// Options of the URDF loader.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfOptions {
    /// Links lighter than this (kg) may carry a non-physical inertia (accepted as written with
    /// a [`LoadWarning::NegligibleBody`]). A tolerance for placeholder bodies, not for real
    /// ones (use [`UrdfOptions::inertia`]). Default `1e-3`.
    pub negligible_mass: f64,
    /// Reject non-physical inertias of negligible bodies too. Default `false`.
    pub strict: bool,
    /// What to do with a non-physical inertia of a non-negligible link. Default
    /// [`InertiaPolicy::Reject`].
    pub inertia: InertiaPolicy,
    /// Attach the free-flyer at this link instead of the URDF root, dropping its ancestors.
    /// Default `None`.
    pub root_link: Option<String>,
    /// Gravity in the world frame (m/s^2). Default `(0, 0, -9.81)`.
    pub gravity: Vector3<f64>,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        Self {
            negligible_mass: 1e-3,
            strict: false,
            inertia: InertiaPolicy::Reject,
            root_link: None,
            gravity: Vector3::new(0.0, 0.0, -9.81),
        }
    }
}

impl Model {
    /// Loads a URDF file with default [`UrdfOptions`].
    ///
    /// # Errors
    /// [`ModelError::Io`] if the file cannot be read, then as [`Model::from_urdf_str`].
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<Model, ModelError> {
        Self::from_urdf_file_with(path, &UrdfOptions::default())
    }

    /// Loads a URDF file with the given options.
    ///
    /// # Errors
    /// As [`Model::from_urdf_file`].
    pub fn from_urdf_file_with(
        path: impl AsRef<std::path::Path>,
        options: &UrdfOptions,
    ) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str_with(&text, options)
    }

    /// Parses a URDF document with default [`UrdfOptions`].
    ///
    /// # Errors
    /// [`ModelError::Parse`] (malformed XML), [`ModelError::UnknownLink`],
    /// [`ModelError::DuplicateName`], [`ModelError::KinematicLoop`], [`ModelError::RootCount`],
    /// [`ModelError::NonPhysicalInertia`], [`ModelError::UnsupportedJoint`],
    /// [`ModelError::InvalidJoint`], [`ModelError::VirtualBaseJoints`].
    pub fn from_urdf_str(text: &str) -> Result<Model, ModelError> {
        Self::from_urdf_str_with(text, &UrdfOptions::default())
    }

    /// Parses a URDF document with the given options.
    ///
    /// # Errors
    /// As [`Model::from_urdf_str`], plus [`ModelError::UnknownFrame`] for an unknown
    /// [`UrdfOptions::root_link`].
    pub fn from_urdf_str_with(text: &str, options: &UrdfOptions) -> Result<Model, ModelError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse {
            message: e.to_string(),
        })?;
        build(&robot, options)
    }
}

fn pose(p: &urdf_rs::Pose) -> Se3 {
    Se3::from_rpy_xyz(p.rpy.0, p.xyz.0)
}

fn pose_finite(p: &urdf_rs::Pose) -> bool {
    p.rpy.0.iter().chain(p.xyz.0.iter()).all(|x| x.is_finite())
}

/// The link's inertia in the link frame (URDF `ixx..izz` are the inertia-matrix entries about
/// the CoM in the inertial-origin axes).
fn link_inertia(l: &urdf_rs::Link) -> Inertia {
    let i = &l.inertial;
    let t = &i.inertia;
    let rot = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let x = pose(&i.origin);
    Inertia::new(
        i.mass.value,
        x.translation,
        x.rotation * rot * x.rotation.transpose(),
    )
}

/// Checks a link's inertia against the options; returns the inertia to load (the input, or
/// its repair).
fn validate_inertia(
    l: &urdf_rs::Link,
    inertia: Inertia,
    options: &UrdfOptions,
    warnings: &mut Vec<LoadWarning>,
) -> Result<Inertia, ModelError> {
    let err = |violation| ModelError::NonPhysicalInertia {
        link: l.name.clone(),
        violation,
    };
    let violation = match inertia.check() {
        None => return Ok(inertia),
        Some(v) => v,
    };
    let m = inertia.mass;
    if matches!(violation, InertiaViolation::NonFinite) || m < 0.0 {
        return Err(err(violation));
    }
    if m == 0.0 && inertia.rotational.amax() == 0.0 {
        // Massless frame.
        return Ok(inertia);
    }
    if m > 0.0 && m < options.negligible_mass && !options.strict {
        warnings.push(LoadWarning::NegligibleBody {
            link: l.name.clone(),
            mass: m,
            violation,
        });
        return Ok(inertia);
    }
    let as_written = |warnings: &mut Vec<LoadWarning>| {
        warnings.push(LoadWarning::NonPhysicalInertia {
            link: l.name.clone(),
            mass: m,
            violation,
        });
        Ok(inertia)
    };
    match options.inertia {
        InertiaPolicy::Reject => Err(err(violation)),
        InertiaPolicy::Warn => as_written(warnings),
        InertiaPolicy::Repair => match repair_inertia(&inertia) {
            Some((repaired, before, after)) => {
                warnings.push(LoadWarning::RepairedInertia {
                    link: l.name.clone(),
                    violation,
                    principal_moments_before: before,
                    principal_moments_after: after,
                });
                Ok(repaired)
            }
            None => as_written(warnings),
        },
    }
}

/// Relative floor of a repaired principal moment (see [`InertiaPolicy::Repair`]).
const REPAIR_FLOOR: f64 = 1e-6;

/// Relative gap under which two principal moments count as equal in a repair.
const TIE: f64 = 1e-9;

/// The nearest physical inertia of [`InertiaPolicy::Repair`], with the principal moments
/// (ascending) before and after; `None` if it has no positive moment to scale from.
fn repair_inertia(inertia: &Inertia) -> Option<(Inertia, [f64; 3], [f64; 3])> {
    if inertia.mass == 0.0 {
        let before = principal_moments(&inertia.rotational);
        return Some((Inertia::zero(), before, [0.0; 3]));
    }
    let sym = (inertia.rotational + inertia.rotational.transpose()) * 0.5;
    let eig = sym.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let before = order.map(|k| eig.eigenvalues[k]);
    let top = before[2];
    if top <= 0.0 {
        return None;
    }
    let floor = REPAIR_FLOOR * top;
    let mut after = before.map(|e| e.max(floor));
    if after[0] + after[1] < after[2] {
        if after[1] - after[0] <= TIE * after[2] {
            // Two equal smallest moments: their axes are any pair in a plane, so raising one
            // of them would depend on an arbitrary basis; raise both to I_2 / 2.
            let m = (after[2] * 0.5).max(after[1]);
            after[0] = m;
            after[1] = m;
        } else {
            after[0] = after[2] - after[1];
        }
    }
    let mut diag = Vector3::zeros();
    for (slot, &k) in order.iter().enumerate() {
        diag[k] = after[slot];
    }
    let v = &eig.eigenvectors;
    let rotational = v * Matrix3::from_diagonal(&diag) * v.transpose();
    // Exactly symmetric.
    let rotational = (rotational + rotational.transpose()) * 0.5;
    let repaired = Inertia::new(inertia.mass, inertia.com, rotational);
    let mut sorted = after;
    sorted.sort_by(f64::total_cmp);
    Some((repaired, before, sorted))
}

fn principal_moments(rotational: &Matrix3<f64>) -> [f64; 3] {
    let sym = (rotational + rotational.transpose()) * 0.5;
    let mut ev: [f64; 3] = sym.symmetric_eigenvalues().into();
    ev.sort_by(f64::total_cmp);
    ev
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    options: &'a UrdfOptions,
    links: HashMap<&'a str, usize>,
    children: Vec<Vec<usize>>,
    joints: Vec<JointModel>,
    parents: Vec<usize>,
    placements: Vec<Se3>,
    subspaces: Vec<Motion>,
    inertias: Vec<Inertia>,
    frames: Vec<Frame>,
    limits: Vec<(f64, f64, f64, f64, f64, f64)>,
    warnings: Vec<LoadWarning>,
    visited: Vec<bool>,
}

fn build(robot: &urdf_rs::Robot, options: &UrdfOptions) -> Result<Model, ModelError> {
    let mut links: HashMap<&str, usize> = HashMap::new();
    for (k, l) in robot.links.iter().enumerate() {
        if links.insert(l.name.as_str(), k).is_some() {
            return Err(ModelError::DuplicateName {
                kind: "link",
                name: l.name.clone(),
            });
        }
    }
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (k, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), k).is_some() {
            return Err(ModelError::DuplicateName {
                kind: "joint",
                name: j.name.clone(),
            });
        }
        let p = *links
            .get(j.parent.link.as_str())
            .ok_or_else(|| ModelError::UnknownLink {
                joint: j.name.clone(),
                role: "parent",
                link: j.parent.link.clone(),
            })?;
        let c = *links
            .get(j.child.link.as_str())
            .ok_or_else(|| ModelError::UnknownLink {
                joint: j.name.clone(),
                role: "child",
                link: j.child.link.clone(),
            })?;
        if let Some(other) = parent_joint[c] {
            return Err(ModelError::KinematicLoop {
                link: j.child.link.clone(),
                detail: format!(
                    "child of both `{}` and `{}`",
                    robot.joints[other].name, j.name
                ),
            });
        }
        if p == c {
            return Err(ModelError::KinematicLoop {
                link: j.child.link.clone(),
                detail: format!("joint `{}` connects the link to itself", j.name),
            });
        }
        parent_joint[c] = Some(k);
        children[p].push(k);
    }
    for ch in &mut children {
        ch.sort_by(|a, b| robot.joints[*a].name.cmp(&robot.joints[*b].name));
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let mut warnings = Vec::new();
    let root = match &options.root_link {
        Some(name) => {
            let r = *links
                .get(name.as_str())
                .ok_or_else(|| ModelError::UnknownFrame { name: name.clone() })?;
            // Check the whole document is still a tree before dropping the ancestors.
            if roots.len() != 1 {
                return root_count_error(robot, &roots, &children);
            }
            r
        }
        None => {
            if roots.len() != 1 {
                return root_count_error(robot, &roots, &children);
            }
            roots[0]
        }
    };
    // Every link must be reachable from the document root (unreachable ones sit on a cycle).
    {
        let mut seen = vec![false; robot.links.len()];
        let mut stack = vec![roots[0]];
        while let Some(l) = stack.pop() {
            seen[l] = true;
            for &j in &children[l] {
                stack.push(links[robot.joints[j].child.link.as_str()]);
            }
        }
        if let Some(l) = seen.iter().position(|s| !s) {
            return Err(ModelError::KinematicLoop {
                link: robot.links[l].name.clone(),
                detail: "the link lies on a cycle of joints".into(),
            });
        }
    }
    if options.root_link.is_none() {
        detect_virtual_base(robot, options, root, &links, &children)?;
    } else if root != roots[0] {
        let mut dropped = Vec::new();
        let mut inside = vec![false; robot.links.len()];
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            inside[l] = true;
            for &j in &children[l] {
                stack.push(links[robot.joints[j].child.link.as_str()]);
            }
        }
        for j in &robot.joints {
            if !inside[links[j.child.link.as_str()]] {
                dropped.push(j.name.clone());
            }
        }
        warnings.push(LoadWarning::DroppedAncestors { joints: dropped });
    }

    let mut b = Builder {
        robot,
        options,
        links,
        children,
        joints: Vec::new(),
        parents: Vec::new(),
        placements: Vec::new(),
        subspaces: Vec::new(),
        inertias: Vec::new(),
        frames: Vec::new(),
        limits: Vec::new(),
        warnings,
        visited: vec![false; robot.links.len()],
    };
    b.joints.push(JointModel {
        name: "root_joint".into(),
        kind: JointKind::FreeFlyer,
        link: robot.links[root].name.clone(),
        idx_q: 0,
        idx_v: 0,
        nq: 7,
        nv: 6,
    });
    b.parents.push(0);
    b.placements.push(Se3::identity());
    b.subspaces.push(Motion::zero());
    b.inertias.push(Inertia::zero());
    b.visit(root, 0, Se3::identity())?;
    b.finish()
}

fn root_count_error(
    robot: &urdf_rs::Robot,
    roots: &[usize],
    children: &[Vec<usize>],
) -> Result<Model, ModelError> {
    if roots.is_empty() {
        // Every link has a parent: the joints form a cycle.
        let l = children.iter().position(|c| !c.is_empty()).unwrap_or(0);
        return Err(ModelError::KinematicLoop {
            link: robot
                .links
                .get(l)
                .map(|l| l.name.clone())
                .unwrap_or_default(),
            detail: "every link has a parent joint, so the joints form a cycle".into(),
        });
    }
    Err(ModelError::RootCount {
        roots: roots.iter().map(|&l| robot.links[l].name.clone()).collect(),
    })
}

fn detect_virtual_base(
    robot: &urdf_rs::Robot,
    options: &UrdfOptions,
    root: usize,
    links: &HashMap<&str, usize>,
    children: &[Vec<usize>],
) -> Result<(), ModelError> {
    let mut link = root;
    let mut moving = Vec::new();
    let mut negligible_child = false;
    while robot.links[link].inertial.mass.value < options.negligible_mass
        && children[link].len() == 1
    {
        let j = &robot.joints[children[link][0]];
        let child = links[j.child.link.as_str()];
        if j.joint_type != urdf_rs::JointType::Fixed {
            moving.push(j.name.clone());
            if robot.links[child].inertial.mass.value < options.negligible_mass {
                negligible_child = true;
            }
        }
        link = child;
    }
    // Only a chain that ends at a real body is a virtual base (a massless toy tree is not).
    if negligible_child && robot.links[link].inertial.mass.value >= options.negligible_mass {
        return Err(ModelError::VirtualBaseJoints {
            base_link: robot.links[link].name.clone(),
            joints: moving,
        });
    }
    Ok(())
}

impl Builder<'_> {
    /// Visits `link`, rigidly attached to joint `body` at `X_JL`.
    fn visit(&mut self, link: usize, body: usize, x_jl: Se3) -> Result<(), ModelError> {
        self.visited[link] = true;
        let l = &self.robot.links[link];
        let inertia = validate_inertia(l, link_inertia(l), self.options, &mut self.warnings)?;
        self.inertias[body] = self.inertias[body] + inertia.transformed(&x_jl);
        self.frames.push(Frame {
            name: l.name.clone(),
            parent: body,
            placement: x_jl,
        });
        let children = self.children[link].clone();
        for jk in children {
            let j = &self.robot.joints[jk];
            let child = self.links[j.child.link.as_str()];
            if !pose_finite(&j.origin) {
                return Err(ModelError::InvalidJoint {
                    joint: j.name.clone(),
                    what: "origin",
                });
            }
            let x_jc = x_jl * pose(&j.origin);
            use urdf_rs::JointType as T;
            let kind = match j.joint_type {
                T::Fixed => {
                    self.visit(child, body, x_jc)?;
                    continue;
                }
                T::Revolute | T::Continuous | T::Prismatic => {
                    let a = Vector3::from(j.axis.xyz.0);
                    let n = a.norm();
                    if !(n.is_finite() && n > 1e-12) {
                        return Err(ModelError::InvalidJoint {
                            joint: j.name.clone(),
                            what: "axis",
                        });
                    }
                    let axis = a / n;
                    match j.joint_type {
                        T::Prismatic => JointKind::Prismatic { axis },
                        _ => JointKind::Revolute {
                            axis,
                            continuous: j.joint_type == T::Continuous,
                        },
                    }
                }
                ref other => {
                    return Err(ModelError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            let id = self.joints.len();
            let (lo, hi) = match kind {
                JointKind::Revolute {
                    continuous: true, ..
                } => (f64::NEG_INFINITY, f64::INFINITY),
                _ => {
                    let lim = &j.limit;
                    if lim.lower == 0.0 && lim.upper == 0.0 && lim.velocity == 0.0 {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else if lim.lower.is_nan() || lim.upper.is_nan() || lim.lower > lim.upper {
                        return Err(ModelError::InvalidJoint {
                            joint: j.name.clone(),
                            what: "limit",
                        });
                    } else {
                        (lim.lower, lim.upper)
                    }
                }
            };
            let (vel, eff) = if j.limit.velocity == 0.0 && j.limit.effort == 0.0 {
                (f64::INFINITY, f64::INFINITY)
            } else {
                (j.limit.velocity, j.limit.effort)
            };
            let (damp, fric) = j
                .dynamics
                .as_ref()
                .map_or((0.0, 0.0), |d| (d.damping, d.friction));
            self.joints.push(JointModel {
                name: j.name.clone(),
                kind,
                link: j.child.link.clone(),
                idx_q: 7 + (id - 1),
                idx_v: 6 + (id - 1),
                nq: 1,
                nv: 1,
            });
            self.parents.push(body);
            self.placements.push(x_jc);
            self.subspaces.push(match kind {
                JointKind::Prismatic { axis } => Motion::new(axis, Vector3::zeros()),
                JointKind::Revolute { axis, .. } => Motion::new(Vector3::zeros(), axis),
                JointKind::FreeFlyer => Motion::zero(),
            });
            self.inertias.push(Inertia::zero());
            self.limits.push((lo, hi, vel, eff, damp, fric));
            self.visit(child, id, Se3::identity())?;
        }
        Ok(())
    }

    fn finish(self) -> Result<Model, ModelError> {
        let nj = self.joints.len();
        let nv = 6 + (nj - 1);
        let nq = nv + 1;
        let mut lower = DVector::from_element(nq, f64::NEG_INFINITY);
        let mut upper = DVector::from_element(nq, f64::INFINITY);
        let mut vel = DVector::from_element(nv, f64::INFINITY);
        let mut eff = DVector::from_element(nv, f64::INFINITY);
        let mut damping = DVector::zeros(nv);
        let mut friction = DVector::zeros(nv);
        for (k, &(lo, hi, v, e, d, f)) in self.limits.iter().enumerate() {
            lower[7 + k] = lo;
            upper[7 + k] = hi;
            vel[6 + k] = v;
            eff[6 + k] = e;
            damping[6 + k] = d;
            friction[6 + k] = f;
        }
        let mut subtree_end: Vec<usize> = (1..=nj).collect();
        for i in (1..nj).rev() {
            let p = self.parents[i];
            subtree_end[p] = subtree_end[p].max(subtree_end[i]);
        }
        let joint_ids = self
            .joints
            .iter()
            .enumerate()
            .map(|(k, j)| (j.name.clone(), k))
            .collect();
        let frame_ids = self
            .frames
            .iter()
            .enumerate()
            .map(|(k, f)| (f.name.clone(), k))
            .collect();
        let axis_kind = self
            .joints
            .iter()
            .map(|j| match j.kind {
                JointKind::FreeFlyer => AxisKind::Free,
                JointKind::Prismatic { .. } => AxisKind::Prism,
                JointKind::Revolute { axis, .. } => {
                    if axis == Vector3::x() {
                        AxisKind::RevX
                    } else if axis == Vector3::y() {
                        AxisKind::RevY
                    } else if axis == Vector3::z() {
                        AxisKind::RevZ
                    } else {
                        AxisKind::Rev
                    }
                }
            })
            .collect();
        let frame_is_joint = self
            .frames
            .iter()
            .map(|f| f.placement == Se3::identity())
            .collect();
        let inertias_o = self.inertias.iter().map(InertiaO::from_inertia).collect();
        let inertia_matrices = self.inertias.iter().map(Inertia::matrix).collect();
        Ok(Model {
            axis_kind,
            frame_is_joint,
            inertias_o,
            inertia_matrices,
            name: self.robot.name.clone(),
            nq,
            nv,
            joints: self.joints,
            parents: self.parents,
            joint_placements: self.placements,
            subspaces: self.subspaces,
            inertias: self.inertias,
            subtree_end,
            frames: self.frames,
            gravity: self.options.gravity,
            lower_position_limit: lower,
            upper_position_limit: upper,
            velocity_limit: vel,
            effort_limit: eff,
            damping,
            friction,
            warnings: self.warnings,
            joint_ids,
            frame_ids,
        })
    }
}

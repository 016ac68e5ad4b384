//! The static geometry of a replay: the robot's drawable bodies (shapes in body frames) and
//! pads, and the structure's panels.
//!
//! A *body* is one joint of the model with the URDF links it carries (fixed children merged):
//! its pose over time is the joint placement `oMi` of forward kinematics, and everything drawn
//! on it is constant in its frame. Magneto's URDF has no visual geometry, so a body without
//! box, cylinder, sphere or capsule visuals is drawn as capsules from its origin to the origins
//! of its child joints and fixed child frames (the links "between joint origins"), and the
//! free-flyer's body as a box spanning its child joints (for Magneto the hip joints:
//! 0.250 x 0.190 x 0.053 m). Pads are disks of the simulator's pad radius in the foot frame's
//! `xy` plane.

// Monogram names (`X_JL`: pose of link L in joint frame J), docs/conventions.md.
#![allow(non_snake_case)]

use std::collections::HashMap;

use climb_sim::Scene;
use magneto_model::nalgebra::Vector3;
use magneto_model::{Model, RobotSpec, Se3};
use serde::Serialize;

/// Radius of the capsules drawn for links without visuals, m.
pub const CAPSULE_RADIUS: f64 = 0.009;
/// Segments shorter than this are not drawn, m.
const MIN_SEGMENT: f64 = 1e-6;
/// Edge of the base box when the base has no child joints to span, m.
const DEFAULT_BASE_BOX: f64 = 0.1;

/// A pose for the page: position (m) and unit quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    /// Position, m.
    pub position: [f64; 3],
    /// Orientation as `[x, y, z, w]`.
    pub quaternion: [f64; 4],
}

impl Pose {
    /// The pose of an [`Se3`].
    #[must_use]
    pub fn of(x: &Se3) -> Self {
        let q = x.quaternion();
        let c = q.coords;
        Self {
            position: [x.translation.x, x.translation.y, x.translation.z],
            quaternion: [c.x, c.y, c.z, c.w],
        }
    }
}

/// One drawn shape, constant in its body's frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Shape {
    /// A capsule between two points of the body frame (a link without visuals), m.
    Capsule {
        /// Start point in the body frame, m.
        from: [f64; 3],
        /// End point in the body frame, m.
        to: [f64; 3],
        /// Radius, m.
        radius: f64,
    },
    /// A box of full side lengths `size` (m), centred at `pose`.
    Box {
        /// Side lengths along the pose's x, y, z, m.
        size: [f64; 3],
        /// Pose in the body frame.
        pose: Pose,
        /// URDF material colour (RGBA in 0..1), if any.
        color: Option<[f64; 4]>,
    },
    /// A cylinder along the pose's z axis (URDF convention).
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Length, m.
        length: f64,
        /// Pose in the body frame.
        pose: Pose,
        /// URDF material colour, if any.
        color: Option<[f64; 4]>,
    },
    /// A sphere.
    Sphere {
        /// Radius, m.
        radius: f64,
        /// Pose in the body frame.
        pose: Pose,
        /// URDF material colour, if any.
        color: Option<[f64; 4]>,
    },
}

/// A body whose pose is tracked over time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Body {
    /// The URDF link of the joint.
    pub name: String,
    /// Model joint index (0 = the free-flyer).
    #[serde(skip)]
    pub joint: usize,
    /// `base` (the free-flyer's body), `link` (a drawn link) or `carrier` (nothing drawn,
    /// only carries a pad).
    pub role: &'static str,
    /// Shapes in the body frame.
    pub shapes: Vec<Shape>,
}

/// A pad: a disk in the `xy` plane of its foot frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pad {
    /// Foot name (`AR`, ...).
    pub foot: String,
    /// Index into [`RobotGeometry::bodies`].
    pub body: usize,
    /// The foot frame in the body frame.
    pub placement: Pose,
    /// Radius, m.
    pub radius: f64,
}

/// A rectangular panel of the structure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PanelGeometry {
    /// Panel name.
    pub name: String,
    /// Centre, `W`, m.
    pub center: [f64; 3],
    /// In-plane axis `x_P`, `W`.
    pub x_axis: [f64; 3],
    /// In-plane axis `y_P = z_P x x_P`, `W`.
    pub y_axis: [f64; 3],
    /// Outward normal `z_P`, `W`.
    pub normal: [f64; 3],
    /// Half side lengths along `x_P`, `y_P`, m.
    pub half_extents: [f64; 2],
    /// The four corners (`climb_sim::Panel::corners`), `W`, m.
    pub corners: [[f64; 3]; 4],
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The panels of `scene`.
#[must_use]
pub fn panels(scene: &Scene) -> Vec<PanelGeometry> {
    scene
        .panels
        .iter()
        .map(|p| PanelGeometry {
            name: p.name.clone(),
            center: arr(&p.p_WP),
            x_axis: arr(&p.R_WP.column(0).into_owned()),
            y_axis: arr(&p.R_WP.column(1).into_owned()),
            normal: arr(&p.normal()),
            half_extents: p.half_extents,
            corners: p.corners().map(|c| arr(&c)),
        })
        .collect()
}

/// The robot's drawable bodies and pads.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotGeometry {
    /// Tracked bodies (the free-flyer's first).
    pub bodies: Vec<Body>,
    /// One pad per foot of the spec.
    pub pads: Vec<Pad>,
}

fn visual_shapes(
    link: &urdf_rs::Link,
    X_JL: &Se3,
    materials: &HashMap<&str, [f64; 4]>,
) -> Vec<Shape> {
    let mut out = Vec::new();
    for v in &link.visual {
        let X_JV = X_JL.compose(&Se3::from_rpy_xyz(v.origin.rpy.0, v.origin.xyz.0));
        let pose = Pose::of(&X_JV);
        let color = v.material.as_ref().and_then(|m| {
            m.color
                .as_ref()
                .map(|c| c.rgba.0)
                .or_else(|| materials.get(m.name.as_str()).copied())
        });
        match &v.geometry {
            urdf_rs::Geometry::Box { size } => out.push(Shape::Box {
                size: size.0,
                pose,
                color,
            }),
            urdf_rs::Geometry::Cylinder { radius, length } => out.push(Shape::Cylinder {
                radius: *radius,
                length: *length,
                pose,
                color,
            }),
            urdf_rs::Geometry::Sphere { radius } => out.push(Shape::Sphere {
                radius: *radius,
                pose,
                color,
            }),
            urdf_rs::Geometry::Capsule { radius, length } => {
                // Along the visual's z axis, centred at its origin.
                let half = X_JV.rotation.column(2) * (0.5 * length);
                out.push(Shape::Capsule {
                    from: arr(&(X_JV.translation - half)),
                    to: arr(&(X_JV.translation + half)),
                    radius: *radius,
                });
            }
            // Meshes are not drawn: the body falls back to capsules if nothing else is left.
            urdf_rs::Geometry::Mesh { .. } => {}
        }
    }
    out
}

impl RobotGeometry {
    /// Builds the geometry of `model` (feet from `spec`). `urdf` is the parsed URDF the
    /// model was loaded from, for its visuals (`None`: capsules and the base box only);
    /// `pad_radius` in m.
    #[must_use]
    pub fn new(
        model: &Model,
        spec: &RobotSpec,
        urdf: Option<&urdf_rs::Robot>,
        pad_radius: f64,
    ) -> Self {
        let nj = model.njoints();
        let joint_links: HashMap<&str, usize> = model
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.link.as_str(), i))
            .collect();
        let materials: HashMap<&str, [f64; 4]> = urdf
            .map(|r| {
                r.materials
                    .iter()
                    .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), c.rgba.0)))
                    .collect()
            })
            .unwrap_or_default();
        let links: HashMap<&str, &urdf_rs::Link> = urdf
            .map(|r| r.links.iter().map(|l| (l.name.as_str(), l)).collect())
            .unwrap_or_default();
        let pad_joints: Vec<usize> = spec
            .feet
            .iter()
            .map(|f| model.frames[f.frame].parent)
            .collect();
        let mut bodies = Vec::new();
        let mut body_of_joint = vec![usize::MAX; nj];
        for i in 0..nj {
            // Visuals of every URDF link this body carries (its own and merged fixed links).
            let mut shapes: Vec<Shape> = model
                .frames
                .iter()
                .filter(|f| f.parent == i)
                .filter_map(|f| links.get(f.name.as_str()).map(|l| (f, l)))
                .flat_map(|(f, l)| visual_shapes(l, &f.placement, &materials))
                .collect();
            if shapes.is_empty() {
                let mut ends: Vec<Vector3<f64>> = (1..nj)
                    .filter(|&j| model.parents[j] == i)
                    .map(|j| model.joint_placements[j].translation)
                    .collect();
                ends.extend(
                    model
                        .frames
                        .iter()
                        .filter(|f| f.parent == i && !joint_links.contains_key(f.name.as_str()))
                        .map(|f| f.placement.translation),
                );
                ends.retain(|p| p.norm() > MIN_SEGMENT);
                if i == 0 {
                    shapes.push(base_box(&ends));
                } else {
                    shapes.extend(ends.iter().map(|p| Shape::Capsule {
                        from: [0.0; 3],
                        to: arr(p),
                        radius: CAPSULE_RADIUS,
                    }));
                }
            }
            let role = if i == 0 {
                "base"
            } else if !shapes.is_empty() {
                "link"
            } else if pad_joints.contains(&i) {
                "carrier"
            } else {
                continue;
            };
            body_of_joint[i] = bodies.len();
            bodies.push(Body {
                name: model.joints[i].link.clone(),
                joint: i,
                role,
                shapes,
            });
        }
        let pads = spec
            .feet
            .iter()
            .map(|f| {
                let frame = &model.frames[f.frame];
                Pad {
                    foot: f.name.clone(),
                    body: body_of_joint[frame.parent],
                    placement: Pose::of(&frame.placement),
                    radius: pad_radius,
                }
            })
            .collect();
        Self { bodies, pads }
    }

    /// Number of drawn links (bodies with the role `link`).
    #[cfg(test)]
    #[must_use]
    pub fn link_count(&self) -> usize {
        self.bodies.iter().filter(|b| b.role == "link").count()
    }
}

/// The base box: spanning the child joints' origins in `x`, `y` and from the base origin to
/// the highest of them in `z`.
fn base_box(ends: &[Vector3<f64>]) -> Shape {
    let mut lo = Vector3::zeros();
    let mut hi = Vector3::zeros();
    for p in ends {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let mut size = hi - lo;
    let mut center = (hi + lo) * 0.5;
    for k in 0..3 {
        if size[k] < 0.01 {
            size[k] = if k == 2 {
                0.3 * DEFAULT_BASE_BOX
            } else {
                DEFAULT_BASE_BOX
            };
            center[k] = if k == 2 { 0.5 * size[k] } else { 0.0 };
        }
    }
    Shape::Box {
        size: arr(&size),
        pose: Pose {
            position: arr(&center),
            quaternion: [0.0, 0.0, 0.0, 1.0],
        },
        color: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn magneto() -> (Model, RobotSpec, urdf_rs::Robot) {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/magneto.urdf");
        let model = Model::from_urdf_file(path).expect("magneto loads");
        let spec = RobotSpec::magneto(&model).expect("magneto spec");
        let urdf = urdf_rs::read_file(path).expect("urdf parses");
        (model, spec, urdf)
    }

    #[test]
    fn magneto_is_a_base_box_sixteen_capsules_and_four_pads() {
        let (model, spec, urdf) = magneto();
        let g = RobotGeometry::new(&model, &spec, Some(&urdf), 0.025);
        // Per leg: coxa -> femur, femur -> tibia, tibia -> gimbal, gimbal -> pad; the two
        // gimbal bodies between coincident joint origins draw nothing.
        assert_eq!(g.link_count(), 16);
        assert_eq!(g.bodies.len(), 17);
        assert_eq!(g.pads.len(), 4);
        let Shape::Box { size, .. } = &g.bodies[0].shapes[0] else {
            panic!("the base is a box");
        };
        assert!((size[0] - 0.2498).abs() < 1e-3 && (size[1] - 0.1904).abs() < 1e-3);
        assert!((size[2] - 0.0527).abs() < 1e-9);
        // Every pad sits at the end of a capsule of its carrier body (the gimbal-to-pad rod).
        for pad in &g.pads {
            let body = &g.bodies[pad.body];
            let ends: Vec<[f64; 3]> = body
                .shapes
                .iter()
                .filter_map(|s| match s {
                    Shape::Capsule { to, .. } => Some(*to),
                    _ => None,
                })
                .collect();
            assert!(
                ends.iter()
                    .any(|e| (0..3).all(|k| (e[k] - pad.placement.position[k]).abs() < 1e-12)),
                "{}: no capsule ends at the pad",
                pad.foot
            );
        }
    }

    #[test]
    fn primitive_visuals_replace_capsules() {
        let urdf_text = r#"<robot name="two">
          <material name="red"><color rgba="1 0 0 1"/></material>
          <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
            <visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.2 0.1 0.05"/></geometry><material name="red"/></visual></link>
          <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
            <visual><geometry><cylinder radius="0.02" length="0.3"/></geometry></visual></link>
          <link name="tip"><inertial><mass value="0.1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
          <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
        </robot>"#;
        let model = Model::from_urdf_str(urdf_text).expect("loads");
        let spec = RobotSpec::with_feet_frames(&model, &["tip"]).expect("spec");
        let urdf = urdf_rs::read_from_string(urdf_text).expect("parses");
        let g = RobotGeometry::new(&model, &spec, Some(&urdf), 0.02);
        assert_eq!(g.bodies.len(), 2);
        assert!(matches!(
            g.bodies[0].shapes[..],
            [Shape::Box {
                color: Some([1.0, 0.0, 0.0, 1.0]),
                ..
            }]
        ));
        assert!(matches!(g.bodies[1].shapes[..], [Shape::Cylinder { .. }]));
        // Without the URDF's visuals the arm is a capsule to the tip frame.
        let g = RobotGeometry::new(&model, &spec, None, 0.02);
        assert!(matches!(
            g.bodies[1].shapes[..],
            [Shape::Capsule { to: [x, _, _], .. }] if (x - 0.3).abs() < 1e-12
        ));
        assert_eq!(g.pads[0].body, 1);
    }
}

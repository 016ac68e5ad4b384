//! Scenes: the environment surfaces, gravity, per-foot contact parameters and an initial state,
//! built in code (flat ground, the paper's 1 rad slope, the hexagonal column, the overhang) or
//! read from a scenario file (JSON, see `assets/scenes/*.json` and `docs/simulator.md`).

use std::collections::BTreeMap;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::panel::Panel;

/// The slope angle of the paper's climbing experiments, rad (PAPER-NOTES §5: normal
/// `(sin 1, 0, cos 1)`).
pub const SLOPE_ANGLE: f64 = 1.0;

/// Offset along the slope normal of the slope plane from the plane through `(0, 0, 0.05)`, m:
/// chosen so that the authors' initial base pose has its pads on the surface.
pub const SLOPE_PLANE_SHIFT: f64 = -0.0748;

/// One panel as written in a scenario file. All vectors in `W`, SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanelSpec {
    /// Name of the panel.
    pub name: String,
    /// Centre of the rectangle `p_WP`, m.
    pub center: [f64; 3],
    /// Outward normal (any non-zero length).
    pub normal: [f64; 3],
    /// In-plane direction of the panel's `x` side (orthogonalised against the normal).
    pub x_axis: [f64; 3],
    /// Half side lengths along `x` and `y`, m.
    pub half_extents: [f64; 2],
}

/// Per-foot contact parameters in a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootParamsSpec {
    /// Friction coefficient `mu >= 0`.
    pub mu: f64,
    /// Magnet pull at contact `f_m >= 0`, N.
    pub f_m: f64,
    /// Whether the magnet starts switched on (default `true`).
    #[serde(default = "default_true")]
    pub magnet_on: bool,
}

fn default_true() -> bool {
    true
}

/// Initial state in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialStateSpec {
    /// Base position `p_WB`, m.
    pub base_position: [f64; 3],
    /// Base orientation as the authors' virtual joints `[RZ, RY, RX]`, rad:
    /// `R_WB = Rz(rz) Ry(ry) Rx(rx)`.
    pub base_zyx: [f64; 3],
    /// Joint positions by URDF joint name, rad; joints not listed start at 0.
    #[serde(default)]
    pub joints: BTreeMap<String, f64>,
    /// Translate the base along the normal of the panel under the feet so that the lowest pad
    /// rim point touches it (default `true`): "place the feet on the panel".
    #[serde(default = "default_true")]
    pub seat_feet: bool,
    /// Then turn each leg's six joints (the base stays) so that every pad lies flat on its
    /// nearest panel, centre on the plane ([`crate::Simulator::seat_pads`]); default `false`.
    /// For structures whose pads rest on different panels, where no base translation seats
    /// them all (the hexagonal column).
    #[serde(default)]
    pub seat_pads: bool,
}

/// A scenario file: everything the simulator needs besides the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Scene name.
    pub name: String,
    /// Gravity in `W`, m/s^2 (default `(0, 0, -9.81)`).
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// The surfaces.
    pub panels: Vec<PanelSpec>,
    /// Contact parameters applied to every foot not listed in `feet`.
    #[serde(default)]
    pub default_foot: Option<FootParamsSpec>,
    /// Contact parameters by foot name.
    #[serde(default)]
    pub feet: BTreeMap<String, FootParamsSpec>,
    /// Initial robot state.
    #[serde(default)]
    pub initial: Option<InitialStateSpec>,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Scene name.
    pub name: String,
    /// Gravity `g_W`, m/s^2.
    pub gravity: Vector3<f64>,
    /// The surfaces (indices are the panel ids of contacts).
    pub panels: Vec<Panel>,
    /// The validated scenario data (foot parameters, initial state) it was built from.
    pub spec: SceneSpec,
}

impl Scene {
    /// Validates a scenario.
    ///
    /// # Errors
    /// [`SimError::Geometry`] naming the panel for a malformed panel or an empty panel list,
    /// [`SimError::NonFinite`] for non-finite gravity or initial values,
    /// [`SimError::InvalidParameter`] for `mu < 0` or `f_m < 0`.
    pub fn try_from_spec(spec: SceneSpec) -> Result<Self, SimError> {
        if let Some(i) = spec.gravity.iter().position(|g| !g.is_finite()) {
            return Err(SimError::NonFinite {
                what: "scene.gravity",
                index: i,
            });
        }
        if spec.panels.is_empty() {
            return Err(SimError::Geometry {
                item: format!("scene {:?}", spec.name),
                reason: "no panels".into(),
            });
        }
        let mut panels = Vec::with_capacity(spec.panels.len());
        for (k, p) in spec.panels.iter().enumerate() {
            let panel = Panel::try_new(
                &p.name,
                Vector3::from(p.center),
                Vector3::from(p.normal),
                Vector3::from(p.x_axis),
                p.half_extents,
            )
            .map_err(|e| match e {
                SimError::Geometry { reason, .. } => SimError::Geometry {
                    item: format!("panel {k} ({:?})", p.name),
                    reason,
                },
                other => other,
            })?;
            panels.push(panel);
        }
        for fp in spec.default_foot.iter().chain(spec.feet.values()) {
            crate::magnet::validate_contact_params(fp.mu, fp.f_m)?;
        }
        if let Some(init) = &spec.initial {
            let vals = init
                .base_position
                .iter()
                .chain(init.base_zyx.iter())
                .chain(init.joints.values());
            if let Some(i) = vals.into_iter().position(|x| !x.is_finite()) {
                return Err(SimError::NonFinite {
                    what: "scene.initial",
                    index: i,
                });
            }
        }
        Ok(Self {
            name: spec.name.clone(),
            gravity: Vector3::from(spec.gravity),
            panels,
            spec,
        })
    }

    /// Parses and validates a scenario from JSON text.
    ///
    /// # Errors
    /// [`SimError::SceneParse`] for invalid JSON or unknown fields, then as
    /// [`Scene::try_from_spec`].
    pub fn from_json_str(text: &str) -> Result<Self, SimError> {
        let spec: SceneSpec = serde_json::from_str(text).map_err(|e| SimError::SceneParse {
            source_name: "<string>".into(),
            reason: e.to_string(),
        })?;
        Self::try_from_spec(spec)
    }

    /// Reads a scenario file (any path type: `&str`, `String`, `&Path`, `PathBuf`).
    ///
    /// # Errors
    /// [`SimError::SceneParse`] naming the path if the file cannot be read or parsed, then as
    /// [`Scene::try_from_spec`].
    pub fn from_json_file(path: impl AsRef<std::path::Path>) -> Result<Self, SimError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| SimError::SceneParse {
            source_name: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_json_str(&text).map_err(|e| match e {
            SimError::SceneParse { reason, .. } => SimError::SceneParse {
                source_name: path.display().to_string(),
                reason,
            },
            other => other,
        })
    }

    /// Serialises the scenario to pretty JSON.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.spec).unwrap_or_default()
    }

    /// A horizontal ground square of half side `half` (m) with its surface at `z = 0`.
    #[must_use]
    pub fn flat_ground(half: f64) -> SceneSpec {
        SceneSpec {
            name: "flat".into(),
            gravity: default_gravity(),
            panels: vec![ground(half, 0.0)],
            default_foot: None,
            feet: BTreeMap::new(),
            initial: None,
        }
    }

    /// The paper's flat slope (PAPER-NOTES §5, `slope.urdf`): a 1 m wide, 1.78 m long panel
    /// pitched by [`SLOPE_ANGLE`] about `y_W`, normal `(sin 1, 0, cos 1)`, its lower edge on the
    /// 2.5 x 2.5 m ground box (surface at `z = 0.05`), plus that ground. Initial state from
    /// `SIMULATION_flat.yaml`: base `[-0.3, 0, 0.55]`, `RY = 1`, legs
    /// `[coxa 0, femur -pi/20, tibia -pi/2, gimbals 0]`, mu 0.5 and f_m 70 N on every foot; the
    /// feet are seated on the slope at start.
    #[must_use]
    pub fn slope() -> SceneSpec {
        let a = SLOPE_ANGLE;
        let n = [a.sin(), 0.0, a.cos()];
        // Up-slope direction (in the xz plane, orthogonal to n, pointing to -x and +z).
        let up = [-a.cos(), 0.0, a.sin()];
        let half_len = 0.89;
        // The slope plane passes through p0 + shift * n, with p0 = (0, 0, 0.05) on the ground
        // top. The base pose of the authors puts the pads SLOPE_PAD_OFFSET below the plane
        // through p0 along n; `shift` places the slope exactly under them (see the test
        // `slope_plane_passes_under_the_initial_pads` in tests/magneto_slope.rs).
        let p0 = [0.0, 0.0, 0.05];
        let shift = SLOPE_PLANE_SHIFT;
        let center = [
            p0[0] + shift * n[0] + half_len * up[0],
            0.0,
            p0[2] + shift * n[2] + half_len * up[2],
        ];
        let mut spec = SceneSpec {
            name: "slope".into(),
            gravity: default_gravity(),
            panels: vec![
                PanelSpec {
                    name: "slope".into(),
                    center,
                    normal: n,
                    x_axis: up,
                    half_extents: [half_len, 0.5],
                },
                ground(1.25, 0.05),
            ],
            default_foot: Some(FootParamsSpec {
                mu: 0.5,
                f_m: 70.0,
                magnet_on: true,
            }),
            feet: BTreeMap::new(),
            initial: Some(magneto_initial(
                [-0.3, 0.0, 0.55],
                [0.0, 1.0, 0.0],
                [
                    0.0,
                    -std::f64::consts::PI / 20.0,
                    -std::f64::consts::FRAC_PI_2,
                    0.0,
                    0.0,
                    0.0,
                ],
            )),
        };
        spec.name = "slope".into();
        spec
    }

    /// The paper's hexagonal column (PAPER-NOTES §5, `hexa_column.urdf`): a hexagonal prism of
    /// across-flats 0.5 m and height 2 m standing on the ground, yawed by -30 deg and offset to
    /// `x = -0.33`, as six vertical panels; the two faces the robot climbs have normals
    /// `(0.866, +-0.5, 0)`. Ground at `z = 0`. Initial state from the authors' config: base
    /// `[0.015, 0, 0.5]`, `RY = 1.5`, legs `[0, -0.5, -pi/2, 0.1, 0.4, 0]` mirrored (AL/BR
    /// negate coxa, g1, g2), mu 0.7, f_m 75 N. The feet are not seated automatically (two
    /// non-coplanar faces): set `initial.seat_pads` to turn the legs until every pad lies flat
    /// on its face.
    #[must_use]
    pub fn hexagonal_column() -> SceneSpec {
        let apothem = 0.25;
        let side = 2.0 * apothem / 3f64.sqrt();
        let yaw = -std::f64::consts::FRAC_PI_6;
        let mut panels = Vec::with_capacity(7);
        for k in 0..6 {
            let a = yaw + k as f64 * std::f64::consts::FRAC_PI_3;
            let n = [a.cos(), a.sin(), 0.0];
            panels.push(PanelSpec {
                name: format!("hexa_face_{k}"),
                center: [-0.33 + apothem * n[0], apothem * n[1], 1.0],
                normal: n,
                x_axis: [-a.sin(), a.cos(), 0.0],
                half_extents: [0.5 * side, 1.0],
            });
        }
        panels.push(ground(1.25, 0.0));
        let mut init = magneto_initial(
            [0.015, 0.0, 0.5],
            [0.0, 1.5, 0.0],
            [0.0, -0.5, -std::f64::consts::FRAC_PI_2, 0.1, 0.4, 0.0],
        );
        init.seat_feet = false;
        SceneSpec {
            name: "hexagonal_column".into(),
            gravity: default_gravity(),
            panels,
            default_foot: Some(FootParamsSpec {
                mu: 0.7,
                f_m: 75.0,
                magnet_on: true,
            }),
            feet: BTreeMap::new(),
            initial: Some(init),
        }
    }

    /// A horizontal ceiling panel (normal `-z_W`) whose surface is at height `z` (m), half side
    /// `half` (m): the overhang of the magnet tests.
    #[must_use]
    pub fn ceiling(half: f64, z: f64) -> SceneSpec {
        SceneSpec {
            name: "ceiling".into(),
            gravity: default_gravity(),
            panels: vec![PanelSpec {
                name: "ceiling".into(),
                center: [0.0, 0.0, z],
                normal: [0.0, 0.0, -1.0],
                x_axis: [1.0, 0.0, 0.0],
                half_extents: [half, half],
            }],
            default_foot: None,
            feet: BTreeMap::new(),
            initial: None,
        }
    }

    /// A square panel of half side `half` (m) through the origin, inclined by `theta` (rad)
    /// about `y_W` (normal `(sin theta, 0, cos theta)`; its `x` axis points up the incline).
    #[must_use]
    pub fn incline(theta: f64, half: f64) -> SceneSpec {
        SceneSpec {
            name: "incline".into(),
            gravity: default_gravity(),
            panels: vec![PanelSpec {
                name: "incline".into(),
                center: [0.0, 0.0, 0.0],
                normal: [theta.sin(), 0.0, theta.cos()],
                x_axis: [-theta.cos(), 0.0, theta.sin()],
                half_extents: [half, half],
            }],
            default_foot: None,
            feet: BTreeMap::new(),
            initial: None,
        }
    }
}

fn ground(half: f64, z: f64) -> PanelSpec {
    PanelSpec {
        name: "ground".into(),
        center: [0.0, 0.0, z],
        normal: [0.0, 0.0, 1.0],
        x_axis: [1.0, 0.0, 0.0],
        half_extents: [half, half],
    }
}

/// Magneto's initial state from the authors' `[coxa, femur, tibia, g1, g2, g3]` leg
/// configuration, mirrored for AL and BR (negated coxa, g1, g2), PAPER-NOTES §5.
fn magneto_initial(p: [f64; 3], zyx: [f64; 3], leg: [f64; 6]) -> InitialStateSpec {
    let names = [
        "coxa_joint",
        "femur_joint",
        "tibia_joint",
        "foot_joint_1",
        "foot_joint_2",
        "foot_joint_3",
    ];
    let mut joints = BTreeMap::new();
    for legname in ["AL", "AR", "BL", "BR"] {
        let mirrored = legname == "AL" || legname == "BR";
        for (k, n) in names.iter().enumerate() {
            let s = if mirrored && matches!(k, 0 | 3 | 4) {
                -1.0
            } else {
                1.0
            };
            // Avoid -0.0 so files read identically.
            let v = if leg[k] == 0.0 { 0.0 } else { s * leg[k] };
            joints.insert(format!("{legname}_{n}"), v);
        }
    }
    InitialStateSpec {
        base_position: p,
        base_zyx: zyx,
        joints,
        seat_feet: true,
        seat_pads: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn builtin_scenes_validate_and_round_trip() {
        for spec in [
            Scene::slope(),
            Scene::hexagonal_column(),
            Scene::flat_ground(1.0),
            Scene::ceiling(1.0, 0.5),
            Scene::incline(0.3, 1.0),
        ] {
            let scene = Scene::try_from_spec(spec.clone()).unwrap();
            let back = Scene::from_json_str(&scene.to_json()).unwrap();
            assert_eq!(back, scene);
        }
    }

    #[test]
    fn slope_and_hexa_normals_match_the_authors() {
        let s = Scene::try_from_spec(Scene::slope()).unwrap();
        let n = s.panels[0].normal();
        assert_relative_eq!(n, Vector3::new(0.8415, 0.0, 0.5403), epsilon = 1e-4);
        let h = Scene::try_from_spec(Scene::hexagonal_column()).unwrap();
        let normals: Vec<_> = h.panels.iter().map(Panel::normal).collect();
        for want in [
            Vector3::new(0.866, 0.5, 0.0),
            Vector3::new(0.866, -0.5, 0.0),
        ] {
            assert!(normals.iter().any(|n| (n - want).norm() < 1e-3));
        }
        // Faces are 0.25 m from the axis and adjacent faces share an edge.
        for k in 0..6 {
            let p = &h.panels[k];
            let axis = Vector3::new(-0.33, 0.0, 1.0);
            assert_relative_eq!(-p.signed_distance(&axis), 0.25, epsilon = 1e-12);
            let q = &h.panels[(k + 1) % 6];
            let shared = p
                .corners()
                .iter()
                .filter(|c| q.corners().iter().any(|d| (*c - d).norm() < 1e-9))
                .count();
            assert_eq!(shared, 2, "faces {k} and {} share an edge", (k + 1) % 6);
        }
    }

    #[test]
    fn malformed_scene_files_are_typed_errors() {
        let bad_json = r#"{"name": "x", "panels": [}"#;
        assert!(matches!(
            Scene::from_json_str(bad_json),
            Err(SimError::SceneParse { .. })
        ));
        let unknown = r#"{"name": "x", "panels": [], "colour": 1}"#;
        assert!(matches!(
            Scene::from_json_str(unknown),
            Err(SimError::SceneParse { .. })
        ));
        let empty = r#"{"name": "x", "panels": []}"#;
        assert!(matches!(
            Scene::from_json_str(empty),
            Err(SimError::Geometry { .. })
        ));
        let degenerate = r#"{"name": "x", "panels": [{"name": "w", "center": [0,0,0],
            "normal": [0,0,1], "x_axis": [0,0,2], "half_extents": [1,1]}]}"#;
        match Scene::from_json_str(degenerate) {
            Err(SimError::Geometry { item, .. }) => assert!(item.contains("\"w\"")),
            other => panic!("expected a geometry error, got {other:?}"),
        }
        let neg_mu = r#"{"name": "x", "panels": [{"name": "w", "center": [0,0,0],
            "normal": [0,0,1], "x_axis": [1,0,0], "half_extents": [1,1]}],
            "default_foot": {"mu": -0.1, "f_m": 1.0}}"#;
        assert!(matches!(
            Scene::from_json_str(neg_mu),
            Err(SimError::InvalidParameter { name: "mu", .. })
        ));
    }
}

//! Rectangular panels: finite, one-sided planar surfaces at any pose.
//!
//! A panel `P` has its origin at the centre of the rectangle, `z_P` along the outward surface
//! normal (pointing out of the surface, into the free space where the robot is), and `x_P`, `y_P`
//! spanning the rectangle `|x| <= half_extents[0]`, `|y| <= half_extents[1]`. The contact frame
//! `C` of a point touching the panel is world-rotated like `P` (`R_WC = R_WP`), so `z_C` is the
//! conventions' contact normal.

use nalgebra::{Matrix3, Vector3};

use crate::error::SimError;

/// A finite rectangular planar surface (one-sided).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Human-readable name (used in error messages and by scenario files).
    pub name: String,
    /// `p_WP`: centre of the rectangle in `W`, m.
    pub p_WP: Vector3<f64>,
    /// `R_WP`: columns are `x_P`, `y_P`, `z_P` (= outward normal) in `W`.
    pub R_WP: Matrix3<f64>,
    /// Half side lengths along `x_P` and `y_P`, m (strictly positive).
    pub half_extents: [f64; 2],
}

/// Result of a point-versus-panel query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanelHit {
    /// Index of the panel in the scene.
    pub panel: usize,
    /// Signed distance of the point along the panel normal, m (negative = behind the surface).
    pub distance: f64,
    /// Outward unit normal `z_C` in `W`.
    pub normal: Vector3<f64>,
}

impl Panel {
    /// Builds a panel from its centre `p_WP` (m), outward normal and an in-plane direction for
    /// `x_P` (both in `W`, any non-zero length; `x_axis` is orthogonalised against the normal) and
    /// its half extents (m).
    ///
    /// # Errors
    /// [`SimError::Geometry`] if any value is non-finite, the normal is (near) zero, `x_axis` is
    /// (near) parallel to the normal, or a half extent is not strictly positive.
    pub fn try_new(
        name: &str,
        p_WP: Vector3<f64>,
        normal: Vector3<f64>,
        x_axis: Vector3<f64>,
        half_extents: [f64; 2],
    ) -> Result<Self, SimError> {
        let bad = |reason: &str| SimError::Geometry {
            item: format!("panel {name:?}"),
            reason: reason.to_string(),
        };
        let all = p_WP
            .iter()
            .chain(normal.iter())
            .chain(x_axis.iter())
            .chain(half_extents.iter());
        if all.into_iter().any(|x| !x.is_finite()) {
            return Err(bad("non-finite value"));
        }
        let nn = normal.norm();
        if nn < 1e-9 {
            return Err(bad("zero normal"));
        }
        let z = normal / nn;
        let x_raw = x_axis - z * z.dot(&x_axis);
        let xn = x_raw.norm();
        if xn < 1e-6 * x_axis.norm().max(1e-300) || xn < 1e-12 {
            return Err(bad("x_axis is parallel to the normal or zero"));
        }
        let x = x_raw / xn;
        let y = z.cross(&x);
        if !(half_extents[0] > 0.0 && half_extents[1] > 0.0) {
            return Err(bad("half extents must be strictly positive"));
        }
        Ok(Self {
            name: name.to_string(),
            p_WP,
            R_WP: Matrix3::from_columns(&[x, y, z]),
            half_extents,
        })
    }

    /// Outward unit normal `z_P` in `W`.
    #[must_use]
    pub fn normal(&self) -> Vector3<f64> {
        self.R_WP.column(2).into_owned()
    }

    /// Signed distance of `p_WQ` (m, in `W`) from the panel's plane along its normal, m.
    #[must_use]
    pub fn signed_distance(&self, p_WQ: &Vector3<f64>) -> f64 {
        self.R_WP.column(2).dot(&(p_WQ - self.p_WP))
    }

    /// Coordinates `(x, y)` of the projection of `p_WQ` on the panel plane, in `P`, m.
    #[must_use]
    pub fn plane_coordinates(&self, p_WQ: &Vector3<f64>) -> [f64; 2] {
        let d = p_WQ - self.p_WP;
        [self.R_WP.column(0).dot(&d), self.R_WP.column(1).dot(&d)]
    }

    /// Whether the projection of `p_WQ` on the plane lies inside the rectangle grown by
    /// `margin` (m) on every side.
    #[must_use]
    pub fn contains_projection(&self, p_WQ: &Vector3<f64>, margin: f64) -> bool {
        let [x, y] = self.plane_coordinates(p_WQ);
        x.abs() <= self.half_extents[0] + margin && y.abs() <= self.half_extents[1] + margin
    }

    /// Euclidean distance (m) from `p_WQ` (in `W`) to the closed rectangle: the plane distance
    /// where the projection lies inside it, else the distance to its nearest edge or corner.
    /// Unlike [`Self::signed_distance`] with [`Self::contains_projection`], a point above the
    /// convex edge between two panels of a structure (a body straddling two faces of a column)
    /// is near both.
    #[must_use]
    pub fn distance(&self, p_WQ: &Vector3<f64>) -> f64 {
        let [x, y] = self.plane_coordinates(p_WQ);
        let dx = x.abs() - self.half_extents[0];
        let dy = y.abs() - self.half_extents[1];
        let dz = self.signed_distance(p_WQ);
        (dx.max(0.0).powi(2) + dy.max(0.0).powi(2) + dz * dz).sqrt()
    }

    /// The four corners in `W` (counter-clockwise about the normal), m.
    #[must_use]
    pub fn corners(&self) -> [Vector3<f64>; 4] {
        let ex = self.R_WP.column(0) * self.half_extents[0];
        let ey = self.R_WP.column(1) * self.half_extents[1];
        [
            self.p_WP + ex + ey,
            self.p_WP - ex + ey,
            self.p_WP - ex - ey,
            self.p_WP + ex - ey,
        ]
    }
}

/// Nearest panel to `p_WQ` among `panels` whose rectangle contains the projection of the point
/// and whose signed distance lies in `[-depth, range]` (m). Ties go to the lower index.
///
/// Runs in `O(panels)` without allocating.
#[must_use]
pub fn nearest_panel(
    panels: &[Panel],
    p_WQ: &Vector3<f64>,
    depth: f64,
    range: f64,
) -> Option<PanelHit> {
    let mut best: Option<PanelHit> = None;
    for (k, panel) in panels.iter().enumerate() {
        let d = panel.signed_distance(p_WQ);
        if d < -depth || d > range || !panel.contains_projection(p_WQ, 0.0) {
            continue;
        }
        if best.is_none_or(|b| d.abs() < b.distance.abs()) {
            best = Some(PanelHit {
                panel: k,
                distance: d,
                normal: panel.normal(),
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn frame_is_orthonormal_and_distance_is_along_normal() {
        let p = Panel::try_new(
            "t",
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(0.0, 0.0, 2.0),
            Vector3::new(1.0, 0.0, 1.0),
            [0.5, 0.25],
        )
        .unwrap();
        assert_relative_eq!(
            p.R_WP.transpose() * p.R_WP,
            Matrix3::identity(),
            epsilon = 1e-14
        );
        assert_relative_eq!(p.R_WP.determinant(), 1.0, epsilon = 1e-14);
        let q = Vector3::new(1.3, 2.1, 3.7);
        assert_relative_eq!(p.signed_distance(&q), 0.7, epsilon = 1e-14);
        assert!(p.contains_projection(&q, 0.0));
        assert!(!p.contains_projection(&Vector3::new(1.6, 2.0, 3.0), 0.0));
        assert!(p.contains_projection(&Vector3::new(1.6, 2.0, 3.0), 0.11));
    }

    #[test]
    fn malformed_panels_are_typed_errors() {
        let c = Vector3::zeros();
        let z = Vector3::z();
        let x = Vector3::x();
        assert!(matches!(
            Panel::try_new("a", c, Vector3::zeros(), x, [1.0, 1.0]),
            Err(SimError::Geometry { .. })
        ));
        assert!(matches!(
            Panel::try_new("b", c, z, z * 3.0, [1.0, 1.0]),
            Err(SimError::Geometry { .. })
        ));
        assert!(matches!(
            Panel::try_new("c", c, z, x, [0.0, 1.0]),
            Err(SimError::Geometry { .. })
        ));
        assert!(matches!(
            Panel::try_new("d", Vector3::new(f64::NAN, 0.0, 0.0), z, x, [1.0, 1.0]),
            Err(SimError::Geometry { .. })
        ));
    }

    #[test]
    fn distance_to_the_rectangle_is_the_plane_edge_or_corner_distance() {
        let p = Panel::try_new(
            "p",
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::z(),
            Vector3::x(),
            [0.5, 0.25],
        )
        .unwrap();
        // Inside the rectangle's prism: the plane distance, on either side.
        assert_relative_eq!(
            p.distance(&Vector3::new(1.2, 2.1, 3.4)),
            0.4,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            p.distance(&Vector3::new(1.2, 2.1, 2.7)),
            0.3,
            epsilon = 1e-12
        );
        // Beyond one edge: Pythagoras with the edge offset.
        assert_relative_eq!(
            p.distance(&Vector3::new(1.8, 2.0, 3.4)),
            0.5,
            epsilon = 1e-12
        );
        // Beyond a corner, in the plane: the distance to the corner.
        let corner = Vector3::new(1.5, 2.25, 3.0);
        let q = corner + Vector3::new(0.3, 0.4, 0.0);
        assert_relative_eq!(p.distance(&q), 0.5, epsilon = 1e-12);
        // Agrees with the corners.
        assert!(p.corners().iter().any(|c| (c - corner).norm() < 1e-12));
    }

    #[test]
    fn nearest_panel_respects_extent_and_range() {
        let a = Panel::try_new(
            "a",
            Vector3::zeros(),
            Vector3::z(),
            Vector3::x(),
            [1.0, 1.0],
        )
        .unwrap();
        let b = Panel::try_new(
            "b",
            Vector3::new(0.0, 0.0, 0.1),
            Vector3::z(),
            Vector3::x(),
            [0.1, 0.1],
        )
        .unwrap();
        let panels = [a, b];
        let hit = nearest_panel(&panels, &Vector3::new(0.0, 0.0, 0.12), 0.05, 0.5).unwrap();
        assert_eq!(hit.panel, 1);
        assert_relative_eq!(hit.distance, 0.02, epsilon = 1e-14);
        let hit = nearest_panel(&panels, &Vector3::new(0.5, 0.0, 0.12), 0.05, 0.5).unwrap();
        assert_eq!(hit.panel, 0);
        assert!(nearest_panel(&panels, &Vector3::new(2.0, 0.0, 0.0), 0.05, 0.5).is_none());
        assert!(nearest_panel(&panels, &Vector3::new(0.5, 0.0, -0.2), 0.05, 0.5).is_none());
    }
}

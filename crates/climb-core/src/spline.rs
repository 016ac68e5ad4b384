//! Cubic Hermite splines (appendix 8.1) and piecewise curves of them (Table 1).
//!
//! A piece of duration `T` from `(p_i, v_i)` to `(p_g, v_g)` is, with `s = t / T`,
//!
//! ```text
//! p(t) = p_i (2s^3 - 3s^2 + 1) + v_i T (s^3 - 2s^2 + s) + p_g (-2s^3 + 3s^2) + v_g T (s^3 - s^2)
//! v(t) = p_i/T (6s^2 - 6s) + v_i (3s^2 - 4s + 1) + p_g/T (-6s^2 + 6s) + v_g (3s^2 - 2s)
//! a(t) = p_i/T^2 (12s - 6) + v_i/T (6s - 4) + p_g/T^2 (-12s + 6) + v_g/T (6s - 2)
//! ```
//!
//! exactly the paper's `p_HS`, `v_HS`, `a_HS`. The planner composes the CoM trajectory of one
//! climbing step from three such pieces (pre-swing, swing, post-swing; section 3.1, Table 1).
//! Values are generic over `SVector<f64, D>`: positions in m, velocities in m/s, accelerations
//! in m/s^2, in whatever frame the knots are given (the planner uses `W`).
//!
//! ```
//! use climb_core::spline::PiecewiseHermite3;
//! use nalgebra::Vector3;
//! // Rest -> 0.1 m along x with 0.2 m/s -> rest at 0.15 m, over 0.25 s + 0.1 s.
//! let p = [Vector3::zeros(), Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.15, 0.0, 0.0)];
//! let v = [Vector3::zeros(), Vector3::new(0.2, 0.0, 0.0), Vector3::zeros()];
//! let curve = PiecewiseHermite3::from_knots(&[0.25, 0.1], &p, &v).unwrap();
//! let s = curve.state(0.25);
//! assert!((s.position - p[1]).norm() < 1e-12 && (s.velocity - v[1]).norm() < 1e-12);
//! assert_eq!(curve.state(1.0).position, p[2]); // clamped after the end
//! ```

// `!(x > 0.0)` is used on purpose: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::CoreError;
use nalgebra::SVector;

/// One cubic Hermite piece (appendix 8.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HermitePiece<const D: usize> {
    duration: f64,
    p_i: SVector<f64, D>,
    v_i: SVector<f64, D>,
    p_g: SVector<f64, D>,
    v_g: SVector<f64, D>,
}

impl<const D: usize> Default for HermitePiece<D> {
    /// A piece at rest at the origin, of duration 1 s (a placeholder for preallocated
    /// storage).
    fn default() -> Self {
        Self {
            duration: 1.0,
            p_i: SVector::zeros(),
            v_i: SVector::zeros(),
            p_g: SVector::zeros(),
            v_g: SVector::zeros(),
        }
    }
}

/// A 3-D Hermite piece (CoM and foot trajectories).
pub type HermitePiece3 = HermitePiece<3>;

/// Position, velocity and acceleration at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HermiteState<const D: usize> {
    /// Position (m).
    pub position: SVector<f64, D>,
    /// Velocity (m/s).
    pub velocity: SVector<f64, D>,
    /// Acceleration (m/s^2).
    pub acceleration: SVector<f64, D>,
}

fn check_finite<const D: usize>(what: &'static str, v: &SVector<f64, D>) -> Result<(), CoreError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(CoreError::NonFinite { what, index }),
        None => Ok(()),
    }
}

impl<const D: usize> HermitePiece<D> {
    /// The piece of duration `duration` (s) from `(p_i, v_i)` to `(p_g, v_g)`.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] (`"duration"`) unless `duration` is finite and `> 0`;
    /// [`CoreError::NonFinite`] naming the knot (`"hermite.p_i"`, ...) with a NaN/inf entry.
    pub fn new(
        duration: f64,
        p_i: SVector<f64, D>,
        v_i: SVector<f64, D>,
        p_g: SVector<f64, D>,
        v_g: SVector<f64, D>,
    ) -> Result<Self, CoreError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(CoreError::InvalidParameter {
                name: "duration",
                value: duration,
                reason: "must be finite and > 0",
            });
        }
        // Fast path (the planner builds three pieces per plan): a sum of finite numbers is
        // finite unless it overflows, and any NaN or infinity makes it non-finite; only then
        // look for the offending entry.
        let sum = p_i.sum() + v_i.sum() + p_g.sum() + v_g.sum();
        if sum.is_finite() {
            return Ok(Self {
                duration,
                p_i,
                v_i,
                p_g,
                v_g,
            });
        }
        check_finite("hermite.p_i", &p_i)?;
        check_finite("hermite.v_i", &v_i)?;
        check_finite("hermite.p_g", &p_g)?;
        check_finite("hermite.v_g", &v_g)?;
        Ok(Self {
            duration,
            p_i,
            v_i,
            p_g,
            v_g,
        })
    }

    /// Duration `T` (s).
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Initial position `p_i`.
    #[must_use]
    pub fn p_i(&self) -> &SVector<f64, D> {
        &self.p_i
    }

    /// Initial velocity `v_i`.
    #[must_use]
    pub fn v_i(&self) -> &SVector<f64, D> {
        &self.v_i
    }

    /// Goal position `p_g`.
    #[must_use]
    pub fn p_g(&self) -> &SVector<f64, D> {
        &self.p_g
    }

    /// Goal velocity `v_g`.
    #[must_use]
    pub fn v_g(&self) -> &SVector<f64, D> {
        &self.v_g
    }

    /// Monomial coefficients `[c_0, c_1, c_2, c_3]` of the position in local time,
    /// `p(t) = c_0 + c_1 t + c_2 t^2 + c_3 t^3` for `t in [0, T]` (units m, m/s, m/s^2,
    /// m/s^3 for a position curve): `c_0 = p_i`, `c_1 = v_i`,
    /// `c_2 = (3 (p_g - p_i) / T - 2 v_i - v_g) / T`, `c_3 = (-2 (p_g - p_i) / T + v_i + v_g) / T^2`.
    /// Products of the trajectory with other polynomials (the planner's exact friction margins
    /// along a piece) are formed from these.
    #[must_use]
    pub fn monomials(&self) -> [SVector<f64, D>; 4] {
        let t = self.duration;
        let dp = self.p_g - self.p_i;
        [
            self.p_i,
            self.v_i,
            (dp * 3.0 / t - self.v_i * 2.0 - self.v_g) / t,
            (-dp * 2.0 / t + self.v_i + self.v_g) / (t * t),
        ]
    }

    /// `p_HS(t)` of appendix 8.1; `t` (s, local to the piece) is clamped to `[0, T]`.
    #[must_use]
    pub fn position(&self, t: f64) -> SVector<f64, D> {
        let tt = self.duration;
        let s = (t / tt).clamp(0.0, 1.0);
        let (s2, s3) = (s * s, s * s * s);
        self.p_i * (2.0 * s3 - 3.0 * s2 + 1.0)
            + self.v_i * (tt * (s3 - 2.0 * s2 + s))
            + self.p_g * (-2.0 * s3 + 3.0 * s2)
            + self.v_g * (tt * (s3 - s2))
    }

    /// `v_HS(t)` of appendix 8.1; `t` clamped to `[0, T]`.
    #[must_use]
    pub fn velocity(&self, t: f64) -> SVector<f64, D> {
        let tt = self.duration;
        let s = (t / tt).clamp(0.0, 1.0);
        let s2 = s * s;
        (self.p_i - self.p_g) * ((6.0 * s2 - 6.0 * s) / tt)
            + self.v_i * (3.0 * s2 - 4.0 * s + 1.0)
            + self.v_g * (3.0 * s2 - 2.0 * s)
    }

    /// `a_HS(t)` of appendix 8.1 (linear in `t`); `t` clamped to `[0, T]`.
    #[must_use]
    pub fn acceleration(&self, t: f64) -> SVector<f64, D> {
        let tt = self.duration;
        let s = (t / tt).clamp(0.0, 1.0);
        (self.p_i - self.p_g) * ((12.0 * s - 6.0) / (tt * tt))
            + self.v_i * ((6.0 * s - 4.0) / tt)
            + self.v_g * ((6.0 * s - 2.0) / tt)
    }

    /// Position, velocity and acceleration at `t` (clamped to `[0, T]`).
    #[must_use]
    pub fn state(&self, t: f64) -> HermiteState<D> {
        HermiteState {
            position: self.position(t),
            velocity: self.velocity(t),
            acceleration: self.acceleration(t),
        }
    }
}

/// A piecewise cubic Hermite curve: pieces played one after the other, each with its own
/// duration (the three CoM phases of Table 1, or a swing foot's two halves).
///
/// Evaluation at a global time `t` (s, from the start of the first piece) finds the piece by
/// binary search (`O(log n)`, allocation-free) and clamps `t` to `[0, total duration]`: before
/// the start it returns the first piece's initial state, after the end the last piece's final
/// state (position, velocity and acceleration as at the end).
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseHermite<const D: usize> {
    pieces: Vec<HermitePiece<D>>,
    /// `starts[k]` = start time of piece `k`; `starts[n]` = total duration.
    starts: Vec<f64>,
}

/// A 3-D piecewise Hermite curve.
pub type PiecewiseHermite3 = PiecewiseHermite<3>;

impl<const D: usize> PiecewiseHermite<D> {
    /// A curve from pieces played in order. Continuity between pieces is not required (a
    /// replanned trajectory may jump); check it with [`PiecewiseHermite::max_discontinuity`].
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] (`"pieces"`) when `pieces` is empty.
    pub fn new(pieces: Vec<HermitePiece<D>>) -> Result<Self, CoreError> {
        if pieces.is_empty() {
            return Err(CoreError::InvalidParameter {
                name: "pieces",
                value: 0.0,
                reason: "a piecewise curve needs at least one piece",
            });
        }
        let mut starts = Vec::with_capacity(pieces.len() + 1);
        let mut t = 0.0;
        starts.push(t);
        for p in &pieces {
            t += p.duration;
            starts.push(t);
        }
        Ok(Self { pieces, starts })
    }

    /// A C1 curve through knots: piece `k` goes from `(positions[k], velocities[k])` to
    /// `(positions[k+1], velocities[k+1])` in `durations[k]`.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] unless `positions` and `velocities` have
    /// `durations.len() + 1` entries; errors of [`HermitePiece::new`]; the error of
    /// [`PiecewiseHermite::new`] for no durations.
    pub fn from_knots(
        durations: &[f64],
        positions: &[SVector<f64, D>],
        velocities: &[SVector<f64, D>],
    ) -> Result<Self, CoreError> {
        for (what, got) in [
            ("knot positions", positions.len()),
            ("knot velocities", velocities.len()),
        ] {
            if got != durations.len() + 1 {
                return Err(CoreError::DimensionMismatch {
                    what,
                    expected: durations.len() + 1,
                    got,
                });
            }
        }
        let pieces = durations
            .iter()
            .enumerate()
            .map(|(k, &d)| {
                HermitePiece::new(
                    d,
                    positions[k],
                    velocities[k],
                    positions[k + 1],
                    velocities[k + 1],
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(pieces)
    }

    /// The pieces, in order.
    #[must_use]
    pub fn pieces(&self) -> &[HermitePiece<D>] {
        &self.pieces
    }

    /// Total duration (s).
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.starts[self.pieces.len()]
    }

    /// Start time (s) of piece `k`.
    ///
    /// # Panics
    /// If `k >= self.pieces().len()` (a caller bug).
    #[must_use]
    pub fn start_of(&self, k: usize) -> f64 {
        assert!(k < self.pieces.len(), "piece index out of range");
        self.starts[k]
    }

    /// The piece active at global time `t` and the local time in it (clamped).
    #[must_use]
    pub fn locate(&self, t: f64) -> (usize, f64) {
        let n = self.pieces.len();
        if !(t > 0.0) {
            return (0, 0.0); // also NaN: the documented clamp to the start
        }
        if t >= self.starts[n] {
            return (n - 1, self.pieces[n - 1].duration);
        }
        // Last k with starts[k] <= t.
        let k = self.starts[..n].partition_point(|&s| s <= t) - 1;
        (k, t - self.starts[k])
    }

    /// Position at global time `t` (clamped).
    #[must_use]
    pub fn position(&self, t: f64) -> SVector<f64, D> {
        let (k, tl) = self.locate(t);
        self.pieces[k].position(tl)
    }

    /// Velocity at global time `t` (clamped).
    #[must_use]
    pub fn velocity(&self, t: f64) -> SVector<f64, D> {
        let (k, tl) = self.locate(t);
        self.pieces[k].velocity(tl)
    }

    /// Acceleration at global time `t` (clamped).
    #[must_use]
    pub fn acceleration(&self, t: f64) -> SVector<f64, D> {
        let (k, tl) = self.locate(t);
        self.pieces[k].acceleration(tl)
    }

    /// Position, velocity and acceleration at global time `t` (clamped).
    #[must_use]
    pub fn state(&self, t: f64) -> HermiteState<D> {
        let (k, tl) = self.locate(t);
        self.pieces[k].state(tl)
    }

    /// Largest jump in position or velocity (max-norm) between consecutive pieces; `0` for a
    /// C1 curve.
    #[must_use]
    pub fn max_discontinuity(&self) -> f64 {
        self.pieces
            .windows(2)
            .map(|w| {
                let dp = (w[0].p_g - w[1].p_i).amax();
                let dv = (w[0].v_g - w[1].v_i).amax();
                dp.max(dv)
            })
            .fold(0.0, f64::max)
    }
}

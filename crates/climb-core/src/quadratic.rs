//! Exact bounds of a quadratic on an interval: the ingredient of Proposition 1.
//!
//! Proposition 1 (section 3.2, proof in appendix 8.3): if `(f(t) B_1 + B_2) x + c >= 0` holds
//! at `f_min` and `f_max` with `f_min <= f(t) <= f_max` on `(0, T)`, it holds for every `t`,
//! because `f(t)` is a convex combination of the two bounds. The planner's phase functions
//! `f_f(t) = (T_3 - t)^2` and `f_s(t) = gamma (T_2 - t)^2 + T_3 (T_3 + 2 T_2 - t)` are
//! quadratics, so their exact bounds over the phase are all it needs ([`Quadratic::bounds`]).

use crate::CoreError;

/// The quadratic `a t^2 + b t + c` (dimensionless coefficients in the caller's units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic {
    /// Coefficient of `t^2`.
    pub a: f64,
    /// Coefficient of `t`.
    pub b: f64,
    /// Constant term.
    pub c: f64,
}

/// Minimum and maximum of a [`Quadratic`] over `[0, T]` with where they are attained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticBounds {
    /// `min_{t in [0, T]} q(t)`.
    pub min: f64,
    /// A time in `[0, T]` where the minimum is attained.
    pub t_min: f64,
    /// `max_{t in [0, T]} q(t)`.
    pub max: f64,
    /// A time in `[0, T]` where the maximum is attained.
    pub t_max: f64,
}

impl Quadratic {
    /// `a t^2 + b t + c`.
    #[must_use]
    pub fn new(a: f64, b: f64, c: f64) -> Self {
        Self { a, b, c }
    }

    /// Value at `t` (Horner form).
    #[must_use]
    pub fn eval(&self, t: f64) -> f64 {
        (self.a * t + self.b) * t + self.c
    }

    /// Derivative `2 a t + b` at `t`.
    #[must_use]
    pub fn derivative(&self, t: f64) -> f64 {
        2.0 * self.a * t + self.b
    }

    /// Exact minimum and maximum over `[0, t_end]`.
    ///
    /// The extrema of a quadratic on a closed interval are among the end points and, when
    /// `a != 0` and it lies strictly inside, the vertex `t* = -b / (2 a)`. Ties resolve to the
    /// earliest candidate in the order `0, t_end, t*`. `t_end = 0` is allowed (a single
    /// point).
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] (`"quadratic"`, index 0/1/2 for `a`/`b`/`c`) for a NaN or
    /// infinite coefficient; [`CoreError::InvalidParameter`] (`"t_end"`) when `t_end` is
    /// negative or not finite.
    pub fn bounds(&self, t_end: f64) -> Result<QuadraticBounds, CoreError> {
        for (index, v) in [self.a, self.b, self.c].into_iter().enumerate() {
            if !v.is_finite() {
                return Err(CoreError::NonFinite {
                    what: "quadratic",
                    index,
                });
            }
        }
        if !(t_end.is_finite() && t_end >= 0.0) {
            return Err(CoreError::InvalidParameter {
                name: "t_end",
                value: t_end,
                reason: "must be finite and >= 0",
            });
        }
        let mut out = QuadraticBounds {
            min: self.c,
            t_min: 0.0,
            max: self.c,
            t_max: 0.0,
        };
        let mut consider = |t: f64| {
            let v = self.eval(t);
            if v < out.min {
                out.min = v;
                out.t_min = t;
            }
            if v > out.max {
                out.max = v;
                out.t_max = t;
            }
        };
        consider(t_end);
        if self.a != 0.0 {
            let t_star = -self.b / (2.0 * self.a);
            if t_star > 0.0 && t_star < t_end {
                consider(t_star);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_cases() {
        // (t - 1)^2 on [0, 3]: min 0 at 1, max 4 at 3.
        let b = Quadratic::new(1.0, -2.0, 1.0).bounds(3.0).unwrap();
        assert_eq!((b.min, b.t_min, b.max, b.t_max), (0.0, 1.0, 4.0, 3.0));
        // -(t - 1)^2 on [0, 0.5]: vertex outside; max at 0.5, min at 0.
        let b = Quadratic::new(-1.0, 2.0, -1.0).bounds(0.5).unwrap();
        assert_eq!((b.min, b.t_min, b.max, b.t_max), (-1.0, 0.0, -0.25, 0.5));
        // Linear.
        let b = Quadratic::new(0.0, -2.0, 1.0).bounds(1.0).unwrap();
        assert_eq!((b.min, b.max), (-1.0, 1.0));
        // The paper's post-swing f_f(t) = (T3 - t)^2 on [0, T3]: [0, T3^2].
        let t3 = 0.25;
        let b = Quadratic::new(1.0, -2.0 * t3, t3 * t3).bounds(t3).unwrap();
        assert_eq!((b.min, b.max), (0.0, t3 * t3));
    }

    #[test]
    fn bad_input_is_rejected() {
        assert!(Quadratic::new(f64::NAN, 0.0, 0.0).bounds(1.0).is_err());
        assert!(Quadratic::new(1.0, 0.0, 0.0).bounds(-1.0).is_err());
        assert!(Quadratic::new(1.0, 0.0, 0.0).bounds(f64::INFINITY).is_err());
    }
}

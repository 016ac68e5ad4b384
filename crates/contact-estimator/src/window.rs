//! Force samples (eq. 16) and the fixed-capacity sliding window of the last `T` samples.

use nalgebra::Vector3;

use crate::EstimatorError;

/// One force measurement reduced to the two scalars of eqs. 16-17.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForceSample {
    /// Tangential force `f_t = sqrt(f_x^2 + f_y^2)` in N (eq. 16), `>= 0`.
    pub f_t: f64,
    /// Net normal reaction `f_z` in N along `+z_C` (contact normal force minus the magnet pull,
    /// `docs/conventions.md`).
    pub f_z: f64,
}

impl ForceSample {
    /// Eq. 16 from the measured force on the foot `f_C = [f_x, f_y, f_z]` (N, expressed in the
    /// contact frame `C`). `hypot` avoids overflow for large components.
    #[must_use]
    pub fn from_force(f_C: &Vector3<f64>) -> Self {
        Self {
            f_t: f_C.x.hypot(f_C.y),
            f_z: f_C.z,
        }
    }
}

/// Sufficient statistics of a window for the linear model `f_t = theta_0 f_z + theta_1`,
/// in centred form (numerically safer than raw sums of squares).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WindowStats {
    /// Number of samples `n`.
    pub n: usize,
    /// Mean normal force, N.
    pub mean_f_z: f64,
    /// Mean tangential force, N.
    pub mean_f_t: f64,
    /// `S_zz = sum (f_z - mean_f_z)^2`, N^2.
    pub s_zz: f64,
    /// `S_zt = sum (f_z - mean_f_z)(f_t - mean_f_t)`, N^2.
    pub s_zt: f64,
}

impl WindowStats {
    /// Statistics of a slice of samples, in one pass with the first sample as shift
    /// (`sum (x - K)`, `sum (x - K)^2`, ... with `K` = first sample: exact for a constant
    /// normal force and free of the cancellation of raw sums; no allocation).
    #[must_use]
    pub fn from_samples(samples: &[ForceSample]) -> Self {
        let Some(first) = samples.first() else {
            return Self::default();
        };
        let n = samples.len();
        let (kz, kt) = (first.f_z, first.f_t);
        let (mut a, mut b, mut c, mut d) = (0.0, 0.0, 0.0, 0.0);
        for s in samples {
            let dz = s.f_z - kz;
            let dt = s.f_t - kt;
            a += dz;
            b += dt;
            c += dz * dz;
            d += dz * dt;
        }
        let inv_n = 1.0 / n as f64;
        Self {
            n,
            mean_f_z: kz + a * inv_n,
            mean_f_t: kt + b * inv_n,
            s_zz: (c - a * a * inv_n).max(0.0),
            s_zt: d - a * b * inv_n,
        }
    }

    /// Population standard deviation of `f_z` over the window, N.
    #[must_use]
    pub fn std_f_z(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.s_zz / self.n as f64).sqrt()
        }
    }
}

/// Sliding window of the last `capacity` force samples (a ring buffer sized once; pushing
/// never allocates). Only finite samples within the magnitude limit are stored.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceWindow {
    buf: Box<[ForceSample]>,
    /// Index where the next sample goes.
    head: usize,
    len: usize,
}

impl ForceWindow {
    /// An empty window holding at most `capacity` samples.
    ///
    /// # Errors
    /// [`EstimatorError::InvalidSetting`] (`window_len`) if `capacity < 2` (a line needs two
    /// points).
    pub fn try_new(capacity: usize) -> Result<Self, EstimatorError> {
        if capacity < 2 {
            return Err(EstimatorError::InvalidSetting {
                name: "window_len",
                value: capacity as f64,
                reason: "the window needs at least 2 samples",
            });
        }
        Ok(Self {
            buf: vec![ForceSample::default(); capacity].into_boxed_slice(),
            head: 0,
            len: 0,
        })
    }

    /// Maximum number of samples `T`.
    #[must_use]
    pub fn capacity(&self) -> usize {
        self.buf.len()
    }

    /// Number of samples currently held.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the window is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether the window holds `capacity` samples.
    #[must_use]
    pub fn is_full(&self) -> bool {
        self.len == self.buf.len()
    }

    /// Forgets every sample.
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Appends a sample, dropping the oldest when full.
    ///
    /// # Errors
    /// [`EstimatorError::NonFinite`] if a component is NaN or infinite; the window is unchanged.
    pub fn push(&mut self, sample: ForceSample) -> Result<(), EstimatorError> {
        for (index, v) in [sample.f_t, sample.f_z].into_iter().enumerate() {
            if !v.is_finite() {
                return Err(EstimatorError::NonFinite {
                    foot: String::new(),
                    what: "force sample",
                    index,
                });
            }
        }
        self.buf[self.head] = sample;
        self.head = (self.head + 1) % self.buf.len();
        self.len = (self.len + 1).min(self.buf.len());
        Ok(())
    }

    /// The stored samples as (up to) two slices, oldest first.
    #[must_use]
    pub fn as_slices(&self) -> (&[ForceSample], &[ForceSample]) {
        let cap = self.buf.len();
        if self.len < cap {
            // Not yet wrapped: samples are buf[0..len] (head == len).
            (&self.buf[..self.len], &[])
        } else {
            (&self.buf[self.head..], &self.buf[..self.head])
        }
    }

    /// Iterates over the samples, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &ForceSample> {
        let (a, b) = self.as_slices();
        a.iter().chain(b.iter())
    }

    /// The stored samples in storage order (not chronological once the window has wrapped).
    /// Enough for everything order-independent, such as least squares.
    #[must_use]
    pub fn samples_unordered(&self) -> &[ForceSample] {
        &self.buf[..self.len]
    }

    /// Centred sufficient statistics of the samples (order does not matter).
    #[must_use]
    pub fn stats(&self) -> WindowStats {
        // The statistics are order-independent, so the raw buffer prefix can be used directly.
        WindowStats::from_samples(&self.buf[..self.len])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(i: usize) -> ForceSample {
        ForceSample {
            f_t: i as f64,
            f_z: 2.0 * i as f64,
        }
    }

    #[test]
    fn ring_buffer_keeps_the_last_samples_in_order() {
        let mut w = ForceWindow::try_new(4).unwrap();
        assert!(w.is_empty() && !w.is_full());
        for i in 0..3 {
            w.push(s(i)).unwrap();
        }
        assert_eq!(
            w.iter().copied().collect::<Vec<_>>(),
            vec![s(0), s(1), s(2)]
        );
        for i in 3..10 {
            w.push(s(i)).unwrap();
            assert_eq!(w.len(), (i + 1).min(4));
        }
        assert!(w.is_full());
        assert_eq!(
            w.iter().copied().collect::<Vec<_>>(),
            vec![s(6), s(7), s(8), s(9)]
        );
        w.clear();
        assert!(w.is_empty() && w.iter().next().is_none());
    }

    #[test]
    fn shifted_statistics_equal_two_pass_statistics() {
        let v: Vec<ForceSample> = (0..15)
            .map(|i| ForceSample {
                f_t: 3.0 + (i as f64 * 1.3).cos(),
                f_z: 1e4 + (i as f64).sin(),
            })
            .collect();
        let st = WindowStats::from_samples(&v);
        let n = v.len() as f64;
        let mz = v.iter().map(|x| x.f_z).sum::<f64>() / n;
        let mt = v.iter().map(|x| x.f_t).sum::<f64>() / n;
        let szz: f64 = v.iter().map(|x| (x.f_z - mz).powi(2)).sum();
        let szt: f64 = v.iter().map(|x| (x.f_z - mz) * (x.f_t - mt)).sum();
        assert!((st.mean_f_z - mz).abs() < 1e-10 && (st.mean_f_t - mt).abs() < 1e-13);
        assert!((st.s_zz - szz).abs() < 1e-9 * szz && (st.s_zt - szt).abs() < 1e-9 * szz);
        // A constant normal force gives exactly zero spread.
        let c: Vec<ForceSample> = (0..15)
            .map(|i| ForceSample {
                f_t: i as f64,
                f_z: 0.1,
            })
            .collect();
        assert_eq!(WindowStats::from_samples(&c).s_zz, 0.0);
        assert_eq!(WindowStats::from_samples(&[]).n, 0);
    }
}

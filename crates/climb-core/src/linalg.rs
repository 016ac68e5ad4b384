//! Small dense kernels shared by the QP solver and the whole-body controller's hot paths.

/// `a . b` over the common length with four partial sums (the serial sum's add latency, not
/// the multiplies, bounds the plain loop). Allocation-free.
///
/// The partial sums are combined as `(s_0 + s_2) + (s_1 + s_3)`: lanes `(0, 1)` and `(2, 3)`
/// then stay two SSE2 vectors throughout (with `(s_0 + s_1) + (s_2 + s_3)` LLVM pairs the
/// lanes as `(0, 2)`, `(1, 3)` and shuffles every loaded pair, about twice the instructions).
#[inline(always)]
#[must_use]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0_f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::dot;

    /// Equals the plain sum on every length around the 4-lane blocks, and uses the common
    /// length of unequal slices.
    #[test]
    fn dot_equals_the_serial_sum() {
        for n in 0..11 {
            let a: Vec<f64> = (0..n).map(|i| 0.5 + i as f64).collect();
            let b: Vec<f64> = (0..n).map(|i| 2.0 - 0.25 * i as f64).collect();
            let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!(
                (dot(&a, &b) - plain).abs() <= 1e-12 * (1.0 + plain.abs()),
                "n = {n}"
            );
        }
        assert_eq!(dot(&[1.0, 2.0, 3.0], &[4.0]), 4.0);
    }
}

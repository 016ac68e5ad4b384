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

/// The run-time AVX2 + FMA token of the vector paths (`None`: plain loops; `()` off x86-64).
#[cfg(target_arch = "x86_64")]
pub type Token = Option<pulp::x86::V3>;
/// The run-time AVX2 + FMA token of the vector paths (`None`: plain loops; `()` off x86-64).
#[cfg(not(target_arch = "x86_64"))]
pub type Token = ();

/// The token of this CPU (detected at run time).
#[inline(always)]
#[must_use]
pub fn token() -> Token {
    #[cfg(target_arch = "x86_64")]
    return pulp::x86::V3::try_new();
    #[cfg(not(target_arch = "x86_64"))]
    ()
}

/// [`dot`] bitwise: with AVX2 in `token` (the caller then runs inside `V3::vectorize`, as
/// through [`vectorized`]) the four partial sums are one 4-lane vector, each lane the same
/// sequence of multiplies and adds, combined in the same order.
#[inline(always)]
#[must_use]
pub fn dot_with(token: Token, a: &[f64], b: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = token {
        use pulp::{Simd, f64x4};
        let n = a.len().min(b.len());
        let (a, b) = (&a[..n], &b[..n]);
        let mut acc = simd.splat_f64s(0.0);
        let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
        let (ra, rb) = (ca.remainder(), cb.remainder());
        for (x, y) in ca.zip(cb) {
            let (x, y) = (f64x4(x[0], x[1], x[2], x[3]), f64x4(y[0], y[1], y[2], y[3]));
            acc = simd.add_f64s(acc, simd.mul_f64s(x, y));
        }
        let mut s = (acc.0 + acc.2) + (acc.1 + acc.3);
        for (x, y) in ra.iter().zip(rb) {
            s += x * y;
        }
        return s;
    }
    let _ = token;
    dot(a, b)
}

/// An operation for [`vectorized`] (`call` should be `#[inline(always)]`, and so should every
/// function it calls that is to be compiled with the extra features).
pub use pulp::NullaryFnOnce;

/// Runs `op` compiled for AVX2 + FMA where the CPU has them (detected at run time; the code
/// inlined into `op.call()` then autovectorises over 4 lanes instead of SSE2's 2), else as
/// is. The compiler never fuses a multiply and an add on its own, so the arithmetic (and
/// every rounding) is the same either way: only the instruction count changes.
#[inline(always)]
pub fn vectorized<Op: NullaryFnOnce>(op: Op) -> Op::Output {
    vectorized_with(token(), op)
}

/// [`vectorized`] with a token from [`token`] (which `op` may then use, e.g. in
/// [`dot_with`]).
#[inline(always)]
pub fn vectorized_with<Op: NullaryFnOnce>(token: Token, op: Op) -> Op::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = token {
        return simd.vectorize(op);
    }
    let _ = token;
    op.call()
}

/// Cholesky factorisation `A = L L^T` in place for a symmetric positive definite `A`
/// (`n x n`, column-major in `a[..n * n]`): the lower triangle (read) is overwritten by `L`;
/// the strict upper triangle is not written (the vector path loads up to 3 of its entries
/// per column into lanes whose results it discards). `scratch` holds at least `n`
/// entries. Returns `false` (the factor then partly written) when a pivot is not positive or
/// not finite. Allocation-free.
///
/// Left-looking: column `j` of `L` is `A[j.., j] - L[j.., ..j] L[j, ..j]^T` over contiguous
/// columns, up to 36 rows held in registers per pass (fused multiply-adds where the CPU has
/// AVX2 and FMA, detected at run time; plain loops otherwise), then scaled by `1 / L[j, j]`.
///
/// # Panics
/// When `a` holds fewer than `n * n` or `scratch` fewer than `n` entries.
#[must_use]
pub fn cholesky_in_place(a: &mut [f64], n: usize, scratch: &mut [f64]) -> bool {
    assert!(
        a.len() >= n * n && scratch.len() >= n,
        "cholesky_in_place: {n} x {n} needs {} entries and a scratch of {n} (got {} and {})",
        n * n,
        a.len(),
        scratch.len()
    );
    let (a, t) = (&mut a[..n * n], &mut scratch[..n]);
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return simd.vectorize(avx::Cholesky { simd, a, n, t });
    }
    cholesky_plain(a, n, t)
}

/// [`cholesky_in_place`] without vector instructions (also its reference in tests).
fn cholesky_plain(a: &mut [f64], n: usize, t: &mut [f64]) -> bool {
    for j in 0..n {
        for i in j..n {
            let mut s = a[j * n + i];
            for p in 0..j {
                s -= a[p * n + i] * a[p * n + j];
            }
            t[i] = s;
        }
        if !finish_column(a, n, j, t) {
            return false;
        }
    }
    true
}

/// Writes column `j` of `L` from `t[j..n]` (the updated column): `false` for a pivot that is
/// not positive or not finite.
#[inline(always)]
fn finish_column(a: &mut [f64], n: usize, j: usize, t: &[f64]) -> bool {
    let d = t[j];
    if !(d > 0.0 && d < f64::INFINITY) {
        return false;
    }
    let ljj = d.sqrt();
    let inv = 1.0 / ljj;
    let (col, t) = (&mut a[j * n + j..(j + 1) * n], &t[j..n]);
    col[0] = ljj;
    for r in 1..col.len().min(t.len()) {
        col[r] = t[r] * inv;
    }
    true
}

/// The AVX2 + FMA kernels (compiled with those features inside `V3::vectorize`: every helper
/// is `#[inline(always)]` into the operation's `call`, itself forced inline there, as a
/// closure of that size is not).
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::finish_column;
    use pulp::x86::V3;
    use pulp::{NullaryFnOnce, Simd, f64x4};

    /// [`super::cholesky_in_place`] as an operation for `V3::vectorize`.
    pub(super) struct Cholesky<'a> {
        pub simd: V3,
        pub a: &'a mut [f64],
        pub n: usize,
        pub t: &'a mut [f64],
    }

    impl NullaryFnOnce for Cholesky<'_> {
        type Output = bool;
        #[inline(always)]
        fn call(self) -> bool {
            cholesky(self.simd, self.a, self.n, self.t)
        }
    }

    #[inline(always)]
    fn load(s: &[f64]) -> f64x4 {
        let s = &s[..4];
        f64x4(s[0], s[1], s[2], s[3])
    }

    #[inline(always)]
    fn store(s: &mut [f64], v: f64x4) {
        let s = &mut s[..4];
        (s[0], s[1], s[2], s[3]) = (v.0, v.1, v.2, v.3);
    }

    /// [`super::cholesky_in_place`]: per column `j`, `t[j..n]` in one pass of `R = ceil((n -
    /// j) / 4)` vectors ending at row `n` (up to 3 lanes above row `j` are discarded; passes of
    /// 32 rows first while more than 36 rows are left). Where that pass would start above row
    /// 0 (the first columns when `n` is not a multiple of 4), the rows above a whole number of
    /// vectors are plain.
    #[inline(always)]
    fn cholesky(simd: V3, a: &mut [f64], n: usize, t: &mut [f64]) -> bool {
        for j in 0..n {
            let mut i = j;
            while n - i > 36 {
                column_pass::<8>(simd, a, n, j, i, t);
                i += 32;
            }
            let vectors = (n - i).div_ceil(4);
            let (start, vectors) = if 4 * vectors <= n {
                (n - 4 * vectors, vectors)
            } else {
                let whole = (n - i) / 4;
                for r in i..n - 4 * whole {
                    let mut s = a[j * n + r];
                    for p in 0..j {
                        s = (-a[p * n + r]).mul_add(a[p * n + j], s);
                    }
                    t[r] = s;
                }
                (n - 4 * whole, whole)
            };
            match vectors {
                0 => {}
                1 => column_pass::<1>(simd, a, n, j, start, t),
                2 => column_pass::<2>(simd, a, n, j, start, t),
                3 => column_pass::<3>(simd, a, n, j, start, t),
                4 => column_pass::<4>(simd, a, n, j, start, t),
                5 => column_pass::<5>(simd, a, n, j, start, t),
                6 => column_pass::<6>(simd, a, n, j, start, t),
                7 => column_pass::<7>(simd, a, n, j, start, t),
                8 => column_pass::<8>(simd, a, n, j, start, t),
                _ => column_pass::<9>(simd, a, n, j, start, t),
            }
            if !finish_column(a, n, j, t) {
                return false;
            }
        }
        true
    }

    /// `t[i0..i0 + 4 R] = A[i0.., j] - L[i0.., ..j] L[j, ..j]^T` (`j < n`, `i0 + 4 R <= n`).
    #[inline(always)]
    fn column_pass<const R: usize>(
        simd: V3,
        a: &[f64],
        n: usize,
        j: usize,
        i0: usize,
        t: &mut [f64],
    ) {
        let rows = i0..i0 + 4 * R;
        let aj = &a[j * n..(j + 1) * n][rows.clone()];
        let mut acc: [f64x4; R] = core::array::from_fn(|r| load(&aj[4 * r..]));
        for col in a[..j * n].chunks_exact(n) {
            let l = simd.splat_f64s(-col[j]);
            let lp = &col[rows.clone()];
            for r in 0..R {
                acc[r] = simd.mul_add_f64s(load(&lp[4 * r..]), l, acc[r]);
            }
        }
        let tt = &mut t[rows];
        for r in 0..R {
            store(&mut tt[4 * r..], acc[r]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{
        NullaryFnOnce, Token, cholesky_in_place, cholesky_plain, dot, dot_with, token,
        vectorized_with,
    };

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

    /// `dot_with` equals `dot` bitwise on every length around the 4-lane blocks.
    #[test]
    fn dot_with_equals_dot_bitwise() {
        struct Dots(Token, Vec<f64>, Vec<f64>);
        impl NullaryFnOnce for Dots {
            type Output = Vec<f64>;
            #[inline(always)]
            fn call(self) -> Vec<f64> {
                (0..self.1.len())
                    .map(|n| dot_with(self.0, &self.1[..n], &self.2))
                    .collect()
            }
        }
        let (a, b) = (fill(23, 11), fill(23, 12));
        let t = token();
        let fast = vectorized_with(t, Dots(t, a.clone(), b.clone()));
        for (n, v) in fast.iter().enumerate() {
            assert_eq!(v.to_bits(), dot(&a[..n], &b).to_bits(), "n = {n}");
        }
    }

    /// A deterministic fill in [-1, 1).
    fn fill(len: usize, seed: u64) -> Vec<f64> {
        let mut x = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (0..len)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
            })
            .collect()
    }

    /// The factor reproduces `A` on sizes around the 4 / 8 / 16-row passes (vector path and
    /// plain one), leaves the strict upper triangle alone and refuses an indefinite or NaN
    /// matrix.
    #[test]
    fn cholesky_factors_spd_matrices() {
        for n in [
            0, 1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 20, 33, 36, 37, 41, 70,
        ] {
            let g = fill(n * n, 7 + n as u64);
            // A = G G^T + n I.
            let mut a = vec![0.0; n * n];
            for j in 0..n {
                for i in 0..n {
                    let mut s = if i == j { n as f64 } else { 0.0 };
                    for p in 0..n {
                        s += g[p * n + i] * g[p * n + j];
                    }
                    a[j * n + i] = s;
                }
            }
            let mut scratch = vec![0.0; n];
            let mut fast = a.clone();
            assert!(cholesky_in_place(&mut fast, n, &mut scratch), "n = {n}");
            let mut plain = a.clone();
            assert!(cholesky_plain(&mut plain, n, &mut scratch), "n = {n}");
            for j in 0..n {
                for i in 0..n {
                    if i < j {
                        assert_eq!(fast[j * n + i], a[j * n + i], "upper ({i}, {j})");
                        continue;
                    }
                    let f = fast[j * n + i];
                    assert!((f - plain[j * n + i]).abs() <= 1e-12 * (1.0 + f.abs()));
                    // (L L^T)[i, j] = sum_p L[i, p] L[j, p].
                    let mut s = 0.0;
                    for p in 0..=j {
                        s += fast[p * n + i] * fast[p * n + j];
                    }
                    assert!(
                        (s - a[j * n + i]).abs() <= 1e-12 * a[j * n + i].abs().max(1.0),
                        "n = {n} ({i}, {j})"
                    );
                }
            }
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut bad, 2, &mut [0.0; 2]));
        let mut nan = vec![f64::NAN; 25];
        assert!(!cholesky_in_place(&mut nan, 5, &mut [0.0; 5]));
    }
}

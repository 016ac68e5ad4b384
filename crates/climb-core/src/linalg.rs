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

/// `C = A B` (or `C += A B` with `add`) for column-major blocks: `A` is `m x k` with column
/// stride `lda`, `B` is `k x n` with stride `ldb`, `C` is `m x n` with stride `ldc` (entry
/// `(i, j)` of `A` is `a[j * lda + i]`). Allocation-free.
///
/// For the small products of the whole-body controller (a few dozen rows and columns), where
/// a general matrix-multiply library's dispatch and packing cost more than the arithmetic:
/// register tiles of 8 x 4 (two 4-lane vectors per column) with fused multiply-adds where the
/// CPU has AVX2 and FMA (detected at run time), plain loops otherwise. Each entry is one
/// multiply-add chain over `p = 0..k` in order (then added to `C`), fused on the AVX2 path
/// throughout, so on one machine the result does not depend on the blocking.
///
/// # Panics
/// When a stride is below the row count or a slice is too short for its block.
pub fn mul_to(
    c: &mut [f64],
    ldc: usize,
    a: &[f64],
    lda: usize,
    b: &[f64],
    ldb: usize,
    (m, n, k): (usize, usize, usize),
    add: bool,
) {
    check_block(c.len(), ldc, m, n, "c");
    check_block(a.len(), lda, m, k, "a");
    check_block(b.len(), ldb, k, n, "b");
    let blocks = Blocks {
        ldc,
        lda,
        ldb,
        m,
        n,
        k,
        add,
        lower: false,
    };
    blocks.run(c, a, b);
}

/// The lower triangle of `C = A B` for a square `C` (`n x n`, `A` `n x k`, `B` `k x n`,
/// layout and strides as in [`mul_to`]): column `j` gets rows `4 floor(j / 4)..n`, so the
/// strict upper triangle of the 4 x 4 diagonal blocks is written too (with the product's
/// entries) and the rest of the upper triangle is left alone. Allocation-free.
///
/// # Panics
/// As [`mul_to`].
pub fn mul_lower_to(
    c: &mut [f64],
    ldc: usize,
    a: &[f64],
    lda: usize,
    b: &[f64],
    ldb: usize,
    (n, k): (usize, usize),
) {
    check_block(c.len(), ldc, n, n, "c");
    check_block(a.len(), lda, n, k, "a");
    check_block(b.len(), ldb, k, n, "b");
    let blocks = Blocks {
        ldc,
        lda,
        ldb,
        m: n,
        n,
        k,
        add: false,
        lower: true,
    };
    blocks.run(c, a, b);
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
/// AVX2 and FMA, as [`mul_to`]), then scaled by `1 / L[j, j]`.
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
        return simd.vectorize(|| avx::cholesky(simd, a, n, t));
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

/// Panics unless a slice of `len` entries holds a `rows x cols` block of column stride `ld`.
#[inline]
fn check_block(len: usize, ld: usize, rows: usize, cols: usize, name: &str) {
    let need = if rows == 0 || cols == 0 {
        0
    } else {
        (cols - 1) * ld + rows
    };
    assert!(
        ld >= rows && len >= need,
        "mul_to: {name} is {rows} x {cols} with stride {ld} but has {len} entries"
    );
}

/// The shape of one product of [`mul_to`] / [`mul_lower_to`].
#[derive(Clone, Copy)]
struct Blocks {
    ldc: usize,
    lda: usize,
    ldb: usize,
    m: usize,
    n: usize,
    k: usize,
    add: bool,
    /// Column `j` only from row `4 floor(j / 4)` ([`mul_lower_to`]).
    lower: bool,
}

impl Blocks {
    fn run(self, c: &mut [f64], a: &[f64], b: &[f64]) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            simd.vectorize(|| avx::mul(simd, self, c, a, b));
            return;
        }
        self.plain(c, a, b);
    }

    /// Entry `(i, j)` as one multiply-add chain over `p` (fused multiply-adds with `FUSED`).
    #[inline(always)]
    fn entry<const FUSED: bool>(&self, a: &[f64], b: &[f64], i: usize, j: usize) -> f64 {
        let bj = &b[j * self.ldb..][..self.k];
        let mut s = 0.0;
        for (p, &bv) in bj.iter().enumerate() {
            let av = a[p * self.lda + i];
            s = if FUSED {
                av.mul_add(bv, s)
            } else {
                s + av * bv
            };
        }
        s
    }

    /// Rows `i0..m` of columns `j0..j0 + cols`, entry by entry.
    #[inline(always)]
    fn plain_rows<const FUSED: bool>(
        &self,
        c: &mut [f64],
        a: &[f64],
        b: &[f64],
        i0: usize,
        j0: usize,
        cols: usize,
    ) {
        for j in j0..j0 + cols {
            for i in i0..self.m {
                let v = self.entry::<FUSED>(a, b, i, j);
                let x = &mut c[j * self.ldc + i];
                *x = if self.add { *x + v } else { v };
            }
        }
    }

    fn plain(&self, c: &mut [f64], a: &[f64], b: &[f64]) {
        let mut j0 = 0;
        while j0 < self.n {
            let cols = (self.n - j0).min(4);
            let i0 = if self.lower { j0 } else { 0 };
            self.plain_rows::<false>(c, a, b, i0, j0, cols);
            j0 += cols;
        }
    }
}

/// The AVX2 + FMA kernels (compiled with those features inside `V3::vectorize`; every helper is
/// inlined into it).
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Blocks, finish_column};
    use pulp::x86::V3;
    use pulp::{Simd, f64x4};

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

    /// [`super::mul_to`] / [`super::mul_lower_to`].
    #[inline(always)]
    pub(super) fn mul(simd: V3, bl: Blocks, c: &mut [f64], a: &[f64], b: &[f64]) {
        let mut j0 = 0;
        while j0 < bl.n {
            let cols = (bl.n - j0).min(4);
            let i0 = if bl.lower { j0 } else { 0 };
            match cols {
                4 => column_block::<4>(simd, bl, c, a, b, i0, j0),
                3 => column_block::<3>(simd, bl, c, a, b, i0, j0),
                2 => column_block::<2>(simd, bl, c, a, b, i0, j0),
                _ => column_block::<1>(simd, bl, c, a, b, i0, j0),
            }
            j0 += cols;
        }
    }

    /// Rows `i0..m` of the `C` columns from `j0`: tiles of 8 and 4 rows, the last 1-3 rows
    /// plain.
    #[inline(always)]
    fn column_block<const C: usize>(
        simd: V3,
        bl: Blocks,
        c: &mut [f64],
        a: &[f64],
        b: &[f64],
        i0: usize,
        j0: usize,
    ) {
        let mut i = i0;
        while bl.m - i >= 8 {
            tile::<2, C>(simd, bl, c, a, b, i, j0);
            i += 8;
        }
        if bl.m - i >= 4 {
            tile::<1, C>(simd, bl, c, a, b, i, j0);
            i += 4;
        }
        if i < bl.m {
            bl.plain_rows::<true>(c, a, b, i, j0, C);
        }
    }

    /// The `4 R x C` tile of `C` at `(i0, j0)`.
    #[inline(always)]
    fn tile<const R: usize, const C: usize>(
        simd: V3,
        bl: Blocks,
        c: &mut [f64],
        a: &[f64],
        b: &[f64],
        i0: usize,
        j0: usize,
    ) {
        let k = bl.k;
        let zero = simd.splat_f64s(0.0);
        let mut acc = [[zero; R]; C];
        let bcols: [&[f64]; C] = core::array::from_fn(|q| &b[(j0 + q) * bl.ldb..][..k]);
        for p in 0..k {
            let ap = &a[p * bl.lda + i0..][..4 * R];
            let av: [f64x4; R] = core::array::from_fn(|r| load(&ap[4 * r..]));
            for q in 0..C {
                let bv = simd.splat_f64s(bcols[q][p]);
                for r in 0..R {
                    acc[q][r] = simd.mul_add_f64s(av[r], bv, acc[q][r]);
                }
            }
        }
        for q in 0..C {
            let cq = &mut c[(j0 + q) * bl.ldc + i0..][..4 * R];
            for r in 0..R {
                let v = if bl.add {
                    simd.add_f64s(load(&cq[4 * r..]), acc[q][r])
                } else {
                    acc[q][r]
                };
                store(&mut cq[4 * r..], v);
            }
        }
    }

    /// [`super::cholesky_in_place`]: per column `j`, `t[j..n]` in one pass of `R = ceil((n -
    /// j) / 4)` vectors ending at row `n` (up to 3 lanes above row `j` are discarded; passes of
    /// 32 rows first while more than 36 rows are left). Where that pass would start above row
    /// 0 (the first columns when `n` is not a multiple of 4), the rows above a whole number of
    /// vectors are plain.
    #[inline(always)]
    pub(super) fn cholesky(simd: V3, a: &mut [f64], n: usize, t: &mut [f64]) -> bool {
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
    use super::{Blocks, cholesky_in_place, cholesky_plain, dot, mul_lower_to, mul_to};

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

    /// `mul_to` (both accumulation modes, strides above the row counts) equals the plain
    /// triple loop on every shape around the 8 x 4 tiles, and leaves the padding alone.
    #[test]
    fn mul_to_equals_the_plain_product() {
        for &(m, n, k) in &[
            (0, 3, 2),
            (3, 0, 2),
            (2, 3, 0),
            (1, 1, 1),
            (3, 5, 2),
            (4, 4, 4),
            (7, 9, 3),
            (8, 4, 6),
            (13, 6, 5),
            (17, 36, 3),
            (18, 37, 18),
            (24, 36, 6),
        ] {
            let (lda, ldb, ldc) = (m + 1, k + 2, m + 3);
            let a = fill(lda * k.max(1), 1);
            let b = fill(ldb * n.max(1), 2);
            for add in [false, true] {
                let c0 = fill(ldc * n.max(1), 3);
                let mut c = c0.clone();
                mul_to(&mut c, ldc, &a, lda, &b, ldb, (m, n, k), add);
                for j in 0..n {
                    for i in 0..ldc {
                        let got = c[j * ldc + i];
                        if i >= m {
                            assert_eq!(got, c0[j * ldc + i], "padding ({i}, {j})");
                            continue;
                        }
                        let mut want = if add { c0[j * ldc + i] } else { 0.0 };
                        for p in 0..k {
                            want += a[p * lda + i] * b[j * ldb + p];
                        }
                        assert!(
                            (got - want).abs() <= 1e-13 * (1.0 + want.abs()),
                            "{m}x{n}x{k} add {add} ({i}, {j}): {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    /// The vector path and the plain one agree, and `mul_lower_to` writes the lower triangle
    /// (plus the diagonal blocks) only.
    #[test]
    fn mul_lower_to_writes_the_lower_triangle() {
        let (n, k) = (11, 7);
        let a = fill(n * k, 4);
        let b = fill(k * n, 5);
        let mut full = vec![0.0; n * n];
        mul_to(&mut full, n, &a, n, &b, k, (n, n, k), false);
        let mut plain = vec![0.0; n * n];
        let blocks = Blocks {
            ldc: n,
            lda: n,
            ldb: k,
            m: n,
            n,
            k,
            add: false,
            lower: false,
        };
        blocks.plain(&mut plain, &a, &b);
        for (x, y) in full.iter().zip(&plain) {
            assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()));
        }
        let mut low = vec![f64::NAN; n * n];
        mul_lower_to(&mut low, n, &a, n, &b, k, (n, k));
        for j in 0..n {
            for i in 0..n {
                let v = low[j * n + i];
                if i >= 4 * (j / 4) {
                    assert_eq!(v, full[j * n + i], "({i}, {j})");
                } else {
                    assert!(v.is_nan(), "upper ({i}, {j}) written");
                }
            }
        }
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

//! Exact minimum of a polynomial of degree <= 4 on an interval (margins over a phase).
//!
//! Hand-written because it is ten lines of root bracketing and must not allocate; the
//! candidates are the interval ends and the real roots of the derivative inside.

/// Minimum of `c[0] + c[1] t + ... + c[4] t^4` over `t in [0, t_end]`.
#[must_use]
pub(crate) fn min_on_interval(c: &[f64; 5], t_end: f64) -> f64 {
    let eval = |t: f64| (((c[4] * t + c[3]) * t + c[2]) * t + c[1]) * t + c[0];
    let mut best = eval(0.0).min(eval(t_end));
    // derivative d(t) = e0 + e1 t + e2 t^2 + e3 t^3
    let e = [c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4]];
    let mut roots = [0.0; 3];
    let n = cubic_roots_in(&e, t_end, &mut roots);
    for &r in &roots[..n] {
        best = best.min(eval(r));
    }
    best
}

/// Real roots of `e0 + e1 t + e2 t^2 + e3 t^3` in `(0, t_end)`; returns how many were written.
fn cubic_roots_in(e: &[f64; 4], t_end: f64, out: &mut [f64; 3]) -> usize {
    let f = |t: f64| ((e[3] * t + e[2]) * t + e[1]) * t + e[0];
    let df = |t: f64| (3.0 * e[3] * t + 2.0 * e[2]) * t + e[1];
    // split points: roots of f' in (0, t_end)
    let mut splits = [0.0, t_end, t_end, t_end];
    let mut ns = 1;
    let (a, b, c) = (3.0 * e[3], 2.0 * e[2], e[1]);
    let mut push = |x: f64, ns: &mut usize| {
        if x > 0.0 && x < t_end {
            splits[*ns] = x;
            *ns += 1;
        }
    };
    if a.abs() > 1e-300 {
        let disc = b * b - 4.0 * a * c;
        if disc > 0.0 {
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            if q != 0.0 {
                push(q / a, &mut ns);
                push(c / q, &mut ns);
            } else {
                push(0.0, &mut ns);
            }
        }
    } else if b.abs() > 1e-300 {
        push(-c / b, &mut ns);
    }
    splits[ns] = t_end;
    ns += 1;
    splits[..ns].sort_by(f64::total_cmp);
    let mut n = 0;
    for w in 0..ns - 1 {
        let (mut lo, mut hi) = (splits[w], splits[w + 1]);
        let (flo, fhi) = (f(lo), f(hi));
        if flo == 0.0 && lo > 0.0 {
            if n < 3 {
                out[n] = lo;
                n += 1;
            }
            continue;
        }
        if flo * fhi >= 0.0 || hi <= lo {
            continue;
        }
        // safeguarded Newton on a bracket with a sign change
        let rising = fhi > 0.0;
        let mut t = 0.5 * (lo + hi);
        for _ in 0..100 {
            let ft = f(t);
            if (ft > 0.0) == rising {
                hi = t;
            } else {
                lo = t;
            }
            let d = df(t);
            let mut next = if d != 0.0 { t - ft / d } else { f64::NAN };
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            if (next - t).abs() <= 1e-15 * t_end.max(1e-300) || hi - lo <= 1e-15 * t_end {
                t = next;
                break;
            }
            t = next;
        }
        if n < 3 {
            out[n] = t;
            n += 1;
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartic_minimum_matches_dense_sampling() {
        let polys = [
            [1.0, -3.0, 0.5, 2.0, -0.7],
            [0.0, 1.0, -4.0, 3.0, 0.0],
            [2.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, -1.0, 1.0, 0.0, 0.0],
            [0.3, 0.2, -5.0, 1.0, 4.0],
        ];
        for c in &polys {
            let t_end = 1.7;
            let m = min_on_interval(c, t_end);
            let mut dense = f64::INFINITY;
            for k in 0..=200_000 {
                let t = t_end * k as f64 / 200_000.0;
                dense = dense.min((((c[4] * t + c[3]) * t + c[2]) * t + c[1]) * t + c[0]);
            }
            assert!(m <= dense + 1e-12, "{c:?}: {m} vs {dense}");
            assert!(dense - m < 1e-8, "{c:?}: {m} vs {dense}");
        }
    }
}

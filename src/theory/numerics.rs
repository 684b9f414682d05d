//! Small numerical tools for the theory module: a bracketing root scan refined by Brent's
//! method, and dense Gaussian elimination for the few-species linear systems.
//!
//! Every routine reports failure as `None`; the callers turn that into an
//! [`Error::NoConvergence`](crate::Error::NoConvergence) that names the equation.

/// Brent's method on a bracket [a, b] with f(a) f(b) < 0, to an absolute tolerance `tol`
/// in the argument. Returns `None` if the function turns non-finite inside the bracket.
pub(crate) fn brent(
    f: &mut dyn FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    tol: f64,
) -> Option<f64> {
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or the secant step when only two points exist.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
        if !fb.is_finite() {
            return None;
        }
    }
    None
}

/// All roots of `f` on [lo, hi] found by scanning a grid of spacing `step` whose nodes are
/// shifted by `offset` (so that a root at a round number is never a node), refining each sign
/// change with [`brent`]. Exact zeros on the grid are accepted. Non-finite values break the
/// scan locally (no root is reported across them).
pub(crate) fn scan_roots(
    f: &mut dyn FnMut(f64) -> f64,
    lo: f64,
    hi: f64,
    step: f64,
    offset: f64,
) -> Vec<f64> {
    let mut roots = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let mut x = lo + offset;
    while x <= hi {
        let fx = f(x);
        if fx.is_finite() {
            if fx == 0.0 {
                roots.push(x);
            } else if let Some((xp, fp)) = prev
                && fp != 0.0
                && fp.signum() != fx.signum()
                && let Some(root) = brent(f, xp, x, fp, fx, 1e-15)
            {
                roots.push(root);
            }
            prev = Some((x, fx));
        } else {
            prev = None;
        }
        x += step;
    }
    roots
}

/// Solves the dense n×n system `a x = b` (row-major `a`) by Gaussian elimination with partial
/// pivoting. Returns `None` for a singular or non-finite system.
pub(crate) fn solve_linear(mut a: Vec<f64>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    if a.len() != n * n {
        return None;
    }
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    for col in 0..n {
        let pivot =
            (col..n).max_by(|&r, &s| a[r * n + col].abs().total_cmp(&a[s * n + col].abs()))?;
        if a[pivot * n + col].abs() <= 1e-300 * scale || !a[pivot * n + col].is_finite() {
            return None;
        }
        if pivot != col {
            for k in 0..n {
                a.swap(col * n + k, pivot * n + k);
            }
            b.swap(col, pivot);
        }
        let diag = a[col * n + col];
        for row in col + 1..n {
            let factor = a[row * n + col] / diag;
            if factor != 0.0 {
                for k in col..n {
                    a[row * n + k] -= factor * a[col * n + k];
                }
                b[row] -= factor * b[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let tail: f64 = (row + 1..n).map(|k| a[row * n + k] * x[k]).sum();
        x[row] = (b[row] - tail) / a[row * n + row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_cubic_root() {
        let mut f = |x: f64| x * x * x - 2.0;
        let root = brent(&mut f, 0.0, 2.0, -2.0, 6.0, 1e-15).unwrap();
        assert!((root - 2f64.cbrt()).abs() < 1e-14);
    }

    #[test]
    fn scan_finds_every_root() {
        let mut f = |x: f64| (x - 1.0) * (x + 2.5) * (x - 3.0);
        let roots = scan_roots(&mut f, -5.0, 5.0, 0.1, 0.0123);
        assert_eq!(roots.len(), 3);
        for (r, e) in roots.iter().zip([-2.5, 1.0, 3.0]) {
            assert!((r - e).abs() < 1e-13);
        }
    }

    #[test]
    fn linear_solve_with_pivoting() {
        // [[0, 2], [3, 1]] x = [4, 5] -> x = [1, 2].
        let x = solve_linear(vec![0.0, 2.0, 3.0, 1.0], vec![4.0, 5.0]).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15);
        assert!(solve_linear(vec![1.0, 2.0, 2.0, 4.0], vec![1.0, 1.0]).is_none());
    }
}

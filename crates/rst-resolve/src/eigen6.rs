//! The extreme eigenvalues of a symmetric 6 x 6 matrix, fast enough to run every control cycle.
//!
//! A Householder reduction to tridiagonal form (Golub and Van Loan, *Matrix Computations*,
//! §8.3; eigenvalues only: no accumulated transform), then Laguerre's method on the
//! characteristic polynomial for the two extreme eigenvalues. Both phases are backward stable:
//! every computed eigenvalue is exact for a matrix within a few ulps of the input (absolute
//! error about `1e-16 * |M|`), the same accuracy as LAPACK's or nalgebra's symmetric eigenvalue
//! routines, on fixed-size stack arrays with no generic-dimension overhead.

use nalgebra::Matrix6;

/// The extreme eigenvalues and the determinant of a symmetric positive semi-definite matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremes {
    /// Smallest eigenvalue.
    pub min: f64,
    /// Largest eigenvalue.
    pub max: f64,
    /// Determinant (the product of all eigenvalues).
    pub det: f64,
}

/// Laguerre iterations allowed per extreme eigenvalue (cubic convergence for a simple root:
/// 3 to 5 are typical; a multiple root converges linearly).
const MAX_LAGUERRE: usize = 60;

/// The smallest and largest eigenvalues and the determinant of the `n x n` principal
/// submatrix of the symmetric `m` on the rows and columns where `active` is true (only the
/// lower triangle is read; `n = 0` gives all zeros and `det = 1`).
///
/// Cheaper than the whole spectrum: the same Householder reduction to a tridiagonal `T`, then
/// Laguerre's method on the characteristic polynomial `det(T - x I)` (evaluated by its
/// three-term recurrence, with first and second derivatives) from the Gershgorin bounds of `T`.
/// For a polynomial with only real roots, Laguerre's iteration started right of all roots
/// decreases monotonically to the largest one, and started left of all roots increases
/// monotonically to the smallest one (Wilkinson, *The Algebraic Eigenvalue Problem*, §7.11;
/// Parlett, *The Symmetric Eigenvalue Problem*), with cubic convergence at a simple root. The
/// matrix is scaled to unit infinity norm first (no overflow), and the iteration stops when the
/// step falls below a few ulps of that norm: the accuracy of the QL route (absolute error about
/// `1e-16 * |M|`). The determinant is the recurrence at `x = 0`.
pub fn extreme_eigenvalues(m: &Matrix6<f64>, active: [bool; 6]) -> Extremes {
    const N: usize = 6;
    let mut idx = [0usize; N];
    let mut n = 0;
    for (k, a) in active.iter().enumerate() {
        if *a {
            idx[n] = k;
            n += 1;
        }
    }
    if n == 0 {
        return Extremes {
            min: 0.0,
            max: 0.0,
            det: 1.0,
        };
    }
    let mut a = [[0.0f64; N]; N];
    let mut scale = 0.0f64;
    for i in 0..n {
        let mut row = 0.0;
        for j in 0..n {
            let (r, c) = if idx[i] >= idx[j] {
                (idx[i], idx[j])
            } else {
                (idx[j], idx[i])
            };
            a[i][j] = m[(r, c)];
            row += a[i][j].abs();
        }
        scale = scale.max(row);
    }
    if scale <= 0.0 || !scale.is_finite() {
        return Extremes {
            min: 0.0,
            max: 0.0,
            det: 0.0,
        };
    }
    let inv = 1.0 / scale;
    for row in a.iter_mut().take(n) {
        for v in row.iter_mut().take(n) {
            *v *= inv;
        }
    }
    let (d, e) = tridiagonalise(&mut a, n);
    let (lo, hi) = gershgorin(&d, &e, n);
    let max = if n == 1 {
        d[0]
    } else {
        laguerre(&d, &e, n, hi, 1.0)
    };
    let min = if n == 1 {
        d[0]
    } else {
        laguerre(&d, &e, n, lo, -1.0)
    };
    let det = characteristic(&d, &e, n, 0.0).0 * scale.powi(n as i32);
    Extremes {
        min: min * scale,
        max: max * scale,
        det,
    }
}

/// Householder reduction of the leading `n x n` block of the symmetric `a` (full storage) to
/// tridiagonal form: the diagonal and the off-diagonal (`e[k]` couples `k` and `k + 1`).
fn tridiagonalise(a: &mut [[f64; 6]; 6], n: usize) -> ([f64; 6], [f64; 6]) {
    let mut e = [0.0f64; 6];
    for k in 0..n.saturating_sub(2) {
        let x0 = a[k + 1][k];
        let mut tail = 0.0;
        for row in a.iter().take(n).skip(k + 2) {
            tail += row[k] * row[k];
        }
        if tail == 0.0 {
            e[k] = x0;
            continue;
        }
        let norm = (x0 * x0 + tail).sqrt();
        let beta = if x0 >= 0.0 { -norm } else { norm };
        let mut v = [0.0f64; 6];
        v[k + 1] = x0 - beta;
        for i in (k + 2)..n {
            v[i] = a[i][k];
        }
        let tau = 2.0 / (v[k + 1] * v[k + 1] + tail);
        let mut p = [0.0f64; 6];
        for i in (k + 1)..n {
            let mut s = 0.0;
            for j in (k + 1)..n {
                s += a[i][j] * v[j];
            }
            p[i] = tau * s;
        }
        let mut vp = 0.0;
        for i in (k + 1)..n {
            vp += v[i] * p[i];
        }
        let half = 0.5 * tau * vp;
        for i in (k + 1)..n {
            p[i] -= half * v[i];
        }
        for i in (k + 1)..n {
            for j in (k + 1)..n {
                a[i][j] -= v[i] * p[j] + p[i] * v[j];
            }
        }
        e[k] = beta;
    }
    if n >= 2 {
        e[n - 2] = a[n - 1][n - 2];
    }
    let mut d = [0.0f64; 6];
    for i in 0..n {
        d[i] = a[i][i];
    }
    (d, e)
}

/// Gershgorin bounds `(lo, hi)` of the spectrum of the tridiagonal `(d, e)`.
fn gershgorin(d: &[f64; 6], e: &[f64; 6], n: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let left = if i > 0 { e[i - 1].abs() } else { 0.0 };
        let right = if i + 1 < n { e[i].abs() } else { 0.0 };
        lo = lo.min(d[i] - left - right);
        hi = hi.max(d[i] + left + right);
    }
    (lo, hi)
}

/// `det(T - x I)` and its first two derivatives in `x`, by the three-term recurrence.
fn characteristic(d: &[f64; 6], e: &[f64; 6], n: usize, x: f64) -> (f64, f64, f64) {
    let (mut p0, mut dp0, mut ddp0) = (1.0f64, 0.0f64, 0.0f64);
    let (mut p1, mut dp1, mut ddp1) = (d[0] - x, -1.0f64, 0.0f64);
    for k in 1..n {
        let a = d[k] - x;
        let b2 = e[k - 1] * e[k - 1];
        let p2 = a * p1 - b2 * p0;
        let dp2 = a * dp1 - p1 - b2 * dp0;
        let ddp2 = a * ddp1 - 2.0 * dp1 - b2 * ddp0;
        (p0, dp0, ddp0) = (p1, dp1, ddp1);
        (p1, dp1, ddp1) = (p2, dp2, ddp2);
    }
    (p1, dp1, ddp1)
}

/// Laguerre's iteration on `det(T - x I)` from `x` outside the spectrum: `side = 1` when `x`
/// starts right of every root (it then decreases to the largest), `-1` when it starts left
/// (it increases to the smallest). Stops when a step is below a few ulps of the unit norm, or
/// when rounding at the root would send it backwards.
fn laguerre(d: &[f64; 6], e: &[f64; 6], n: usize, mut x: f64, side: f64) -> f64 {
    let nf = n as f64;
    for _ in 0..MAX_LAGUERRE {
        let (p, dp, ddp) = characteristic(d, e, n, x);
        if p == 0.0 {
            return x;
        }
        let g = dp / p;
        let h = g * g - ddp / p;
        let disc = ((nf - 1.0) * (nf * h - g * g)).max(0.0).sqrt();
        let denom = if g >= 0.0 { g + disc } else { g - disc };
        if denom == 0.0 || !denom.is_finite() {
            return x;
        }
        let next = x - nf / denom;
        let moved = (next - x) * -side;
        if !next.is_finite() || moved < 0.0 {
            // A step the wrong way can only be rounding at the root.
            return x;
        }
        let converged = (next - x).abs() <= 4.0 * f64::EPSILON;
        x = next;
        if converged {
            break;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(x: &mut u64) -> f64 {
        *x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn check_extremes(m: &Matrix6<f64>, active: [bool; 6]) {
        let idx: Vec<usize> = (0..6).filter(|k| active[*k]).collect();
        let sub = nalgebra::DMatrix::from_fn(idx.len(), idx.len(), |r, c| {
            let (i, j) = (idx[r], idx[c]);
            if i >= j {
                m[(i, j)]
            } else {
                m[(j, i)]
            }
        });
        let got = extreme_eigenvalues(m, active);
        if idx.is_empty() {
            assert_eq!(
                got,
                Extremes {
                    min: 0.0,
                    max: 0.0,
                    det: 1.0
                }
            );
            return;
        }
        let ev = sub.clone().symmetric_eigenvalues();
        let scale = sub.norm().max(f64::MIN_POSITIVE);
        assert!(
            (got.min - ev.min()).abs() <= 1e-14 * scale,
            "min {} vs {} ({active:?})\n{m}",
            got.min,
            ev.min()
        );
        assert!(
            (got.max - ev.max()).abs() <= 1e-14 * scale,
            "max {} vs {} ({active:?})\n{m}",
            got.max,
            ev.max()
        );
        let det: f64 = ev.iter().product();
        assert!(
            (got.det - det).abs() <= 1e-12 * scale.powi(idx.len() as i32),
            "det {} vs {det}",
            got.det
        );
    }

    #[test]
    fn extremes_match_nalgebra_on_gram_matrices_full_and_masked() {
        let mut x = 11u64;
        let masks = [
            [true; 6],
            [true, true, true, false, false, false],
            [false, false, false, true, true, true],
            [true, false, true, false, true, true],
            [false, true, false, false, false, false],
            [false; 6],
        ];
        for _ in 0..2000 {
            let j = nalgebra::Matrix6xX::<f64>::from_fn(7, |_, _| lcg(&mut x));
            let g: Matrix6<f64> = &j * j.transpose();
            for rank in [6usize, 5, 4, 0] {
                let mut h = g;
                if rank < 6 {
                    let svd = g.svd(true, true);
                    let (u, mut s) = (svd.u.unwrap(), svd.singular_values);
                    for k in rank..6 {
                        s[k] = 0.0;
                    }
                    h = u * Matrix6::from_diagonal(&s) * u.transpose();
                }
                for mask in masks {
                    check_extremes(&h, mask);
                }
            }
        }
        for scale in [1e-12, 1e-6, 1e6] {
            check_extremes(&(Matrix6::identity() * scale), [true; 6]);
        }
        check_extremes(&Matrix6::zeros(), [true; 6]);
        check_extremes(
            &Matrix6::from_diagonal(&nalgebra::Vector6::new(3.0, 1.0, 2.0, 2.0, 1e-12, 5.0)),
            [true; 6],
        );
    }
}

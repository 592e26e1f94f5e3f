//! The 6 x 6 solve of the resolvers: a square-root-free `L D L^T` factorisation of the SPD task
//! matrix `J A^-1 J^T`, fused with the forward substitution where the solve needs it.

use nalgebra::{Matrix6, Vector6};
use rst_core::TaskMask;

/// The square-root-free Cholesky factorisation `M = L D L^T` (`L` unit lower triangular, `D`
/// diagonal) of a symmetric positive definite 6 x 6 matrix, on stack arrays. A fixed-size
/// specialisation: nalgebra's generic `Cholesky` costs about twice as much at this size, and
/// the `L L^T` form it replaced put a square root and a division on each of the six pivots of
/// the factorisation's dependency chain, where this form has one division
/// (`docs/performance.md`, `parts/chol6_factor_solve` against `parts/ldl6_factor_solve`).
#[derive(Clone, Copy, Debug)]
pub struct Chol6 {
    /// Unit lower triangle, row-major: `l[i][j]` for `j < i` (the diagonal is 1, not stored).
    l: [[f64; 6]; 6],
    /// `D_jj`.
    d: [f64; 6],
    /// `1 / D_jj`.
    inv_d: [f64; 6],
}

impl Chol6 {
    /// Factor `m` (only its lower triangle is read); `None` unless every pivot `D_jj` is
    /// positive and finite (the matrix is numerically positive definite; these are the squares
    /// of the pivots of `L L^T`).
    pub fn new(m: &Matrix6<f64>) -> Option<Self> {
        let mut none = Vector6::zeros();
        Self::factor_forward(m, &mut none)
    }

    /// Factor `m` as [`Chol6::new`] does and solve `M x = b` in place in the same pass: the
    /// forward substitution `L z = b` only needs the rows already factored, so it runs beside
    /// the factorisation instead of after it (about 40 % less time than `new` then
    /// [`Chol6::solve_mut`]; the same result to rounding). `b` is unchanged on `None`.
    pub fn factor_solve(m: &Matrix6<f64>, b: &mut Vector6<f64>) -> Option<Self> {
        let mut z = *b;
        let c = Self::factor_forward(m, &mut z)?;
        c.finish_solve(&mut z);
        *b = z;
        Some(c)
    }

    /// The factorisation, with `L z = b` solved in place alongside.
    #[inline(always)]
    fn factor_forward(m: &Matrix6<f64>, b: &mut Vector6<f64>) -> Option<Self> {
        let mut l = [[0.0f64; 6]; 6];
        // e[i][k] = l[i][k] * d[k], k < i: saves a multiplication per term below
        let mut e = [[0.0f64; 6]; 6];
        let mut d = [0.0f64; 6];
        let mut inv_d = [0.0f64; 6];
        for j in 0..6 {
            let mut dj = m[(j, j)];
            for k in 0..j {
                dj -= e[j][k] * l[j][k];
            }
            if !(dj > 0.0 && dj.is_finite()) {
                return None;
            }
            let inv = 1.0 / dj;
            d[j] = dj;
            inv_d[j] = inv;
            for i in (j + 1)..6 {
                let mut s = m[(i, j)];
                for k in 0..j {
                    s -= e[i][k] * l[j][k];
                }
                e[i][j] = s;
                l[i][j] = s * inv;
            }
            let mut z = b[j];
            for k in 0..j {
                z -= l[j][k] * b[k];
            }
            b[j] = z;
        }
        Some(Self { l, d, inv_d })
    }

    /// Solve `M x = b` in place: `L z = b`, `z /= D`, `L^T x = z`.
    pub fn solve_mut(&self, b: &mut Vector6<f64>) {
        for i in 1..6 {
            let mut s = b[i];
            for k in 0..i {
                s -= self.l[i][k] * b[k];
            }
            b[i] = s;
        }
        self.finish_solve(b);
    }

    /// `z /= D`, then `L^T x = z`, in place.
    #[inline(always)]
    fn finish_solve(&self, b: &mut Vector6<f64>) {
        for i in 0..6 {
            b[i] *= self.inv_d[i];
        }
        for i in (0..5).rev() {
            let mut s = b[i];
            for k in (i + 1)..6 {
                s -= self.l[k][i] * b[k];
            }
            b[i] = s;
        }
    }

    /// The smallest and largest pivot `D_jj` over the active rows of `mask`. For a symmetric
    /// positive definite `M`, every pivot lies between its extreme eigenvalues (each is the
    /// reciprocal of a diagonal entry of the inverse of a leading block).
    pub fn pivot_range(&self, mask: TaskMask) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for k in 0..6 {
            if mask.is_active(k) {
                lo = lo.min(self.d[k]);
                hi = hi.max(self.d[k]);
            }
        }
        (lo, hi)
    }

    /// `sqrt(det M) = prod sqrt(D_jj)` (root by root, so that the product keeps the range of
    /// the `L L^T` pivots).
    pub fn sqrt_det(&self) -> f64 {
        self.d.iter().map(|v| v.sqrt()).product()
    }
}

//! Thin SVD of a (masked) 6 x n Jacobian without allocation: a Householder QR of `J^T`
//! (n x 6, in a preallocated buffer) reduces the problem to a fixed-size 6 x 6 SVD.
//!
//! `J^T = Q R` with `Q` n x n orthogonal (stored as six Householder reflectors) and `R` 6 x 6
//! upper triangular, so `J = R^T Q^T`; with the SVD `R^T = U S W^T` (nalgebra's fixed-size SVD),
//! `J = U S (Q [W; 0])^T`: the left singular vectors are `U`, the right ones the first six
//! columns of `Q [W; 0]`. The n-dependent work is the QR (about `12 n * 6` flops) and applying
//! `Q` to a vector (`4 n * 6`); everything else is 6 x 6. Inactive task rows are zero rows of
//! `J`: they give exact zero singular values, which [`TaskSvd::active_singular_values`] drops.

use nalgebra::{DVector, Matrix6, Matrix6xX, MatrixXx6, Vector6};
use rst_core::TaskMask;

/// Reusable buffers for the SVD of one arm's task Jacobian.
#[derive(Clone, Debug)]
pub struct TaskSvd {
    /// `J^T` overwritten by the QR: `R` on and above the diagonal of the top 6 x 6 block, the
    /// Householder vectors (without their leading 1) below.
    qr: MatrixXx6<f64>,
    tau: Vector6<f64>,
    u: Matrix6<f64>,
    w: Matrix6<f64>,
    sigma: Vector6<f64>,
    rows: usize,
}

impl TaskSvd {
    /// Buffers for `dof` joints (`dof >= 6`).
    pub fn new(dof: usize) -> Self {
        Self {
            qr: MatrixXx6::zeros(dof),
            tau: Vector6::zeros(),
            u: Matrix6::identity(),
            w: Matrix6::identity(),
            sigma: Vector6::zeros(),
            rows: 6,
        }
    }

    /// Factor the rows of `jac` (6 x dof, linear rows first) selected by `mask`.
    pub fn factor(&mut self, jac: &Matrix6xX<f64>, mask: TaskMask) {
        let n = jac.ncols();
        debug_assert_eq!(n, self.qr.nrows());
        self.rows = mask.count();
        for r in 0..6 {
            let active = mask.is_active(r);
            for c in 0..n {
                self.qr[(c, r)] = if active { jac[(r, c)] } else { 0.0 };
            }
        }
        for k in 0..6 {
            self.tau[k] = householder_column(&mut self.qr, k);
        }
        // R^T: the transpose of the upper triangle of the top block.
        let mut rt = Matrix6::<f64>::zeros();
        for r in 0..6 {
            for c in r..6 {
                rt[(c, r)] = self.qr[(r, c)];
            }
        }
        let svd = rt.svd(true, true);
        self.sigma = svd.singular_values;
        self.u = svd.u.unwrap_or_else(Matrix6::identity);
        self.w = svd
            .v_t
            .map(|v| v.transpose())
            .unwrap_or_else(Matrix6::identity);
    }

    /// The six singular values of the masked Jacobian, in descending order (the inactive rows
    /// contribute zeros at the end).
    pub fn singular_values(&self) -> &Vector6<f64> {
        &self.sigma
    }

    /// The singular values of the active rows only (descending; `mask.count()` of them).
    pub fn active_singular_values(&self) -> &[f64] {
        &self.sigma.as_slice()[..self.rows]
    }

    /// `qd = V diag(g) U^T x_dot`, with `g_i = gain(sigma_i)` (for example `1 / sigma` or
    /// `sigma / (sigma^2 + lambda^2)`), written into `qd` (dof entries).
    pub fn apply(&self, xdot: &Vector6<f64>, gain: impl Fn(f64) -> f64, qd: &mut DVector<f64>) {
        let mut c = self.u.transpose() * xdot;
        for k in 0..6 {
            c[k] *= gain(self.sigma[k]);
        }
        let z = self.w * c;
        qd.fill(0.0);
        for k in 0..6 {
            qd[k] = z[k];
        }
        // qd = Q [z; 0] = H_0 H_1 ... H_5 [z; 0]
        for k in (0..6).rev() {
            let tau = self.tau[k];
            if tau == 0.0 {
                continue;
            }
            let n = qd.len();
            let mut dot = qd[k];
            for i in (k + 1)..n {
                dot += self.qr[(i, k)] * qd[i];
            }
            let s = tau * dot;
            qd[k] -= s;
            for i in (k + 1)..n {
                qd[i] -= s * self.qr[(i, k)];
            }
        }
    }
}

/// Householder reflector for column `k` of `a` below row `k` (LAPACK's `dlarfg` convention:
/// `H = I - tau v v^T`, `v_0 = 1`), applied to the columns right of `k`. Returns `tau`
/// (0 when the column is already zero below the diagonal).
fn householder_column(a: &mut MatrixXx6<f64>, k: usize) -> f64 {
    let n = a.nrows();
    let alpha = a[(k, k)];
    let mut tail = 0.0;
    for i in (k + 1)..n {
        tail += a[(i, k)] * a[(i, k)];
    }
    if tail == 0.0 {
        return 0.0;
    }
    let norm = (alpha * alpha + tail).sqrt();
    let beta = if alpha >= 0.0 { -norm } else { norm };
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    for i in (k + 1)..n {
        a[(i, k)] *= scale;
    }
    a[(k, k)] = beta;
    for j in (k + 1)..6 {
        let mut dot = a[(k, j)];
        for i in (k + 1)..n {
            dot += a[(i, k)] * a[(i, j)];
        }
        let s = tau * dot;
        a[(k, j)] -= s;
        for i in (k + 1)..n {
            let v = a[(i, k)];
            a[(i, j)] -= s * v;
        }
    }
    tau
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A dense 6 x n matrix of pseudo-random entries in [-1, 1) (full rank).
    fn matrix(n: usize, seed: u64) -> Matrix6xX<f64> {
        let mut x = seed;
        Matrix6xX::from_fn(n, |_, _| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
    }

    #[test]
    fn reproduces_the_pseudoinverse_and_the_singular_values() {
        for n in [6, 7, 14] {
            let jac = matrix(n, n as u64);
            let mut s = TaskSvd::new(n);
            s.factor(&jac, TaskMask::FULL);
            let expected = jac.clone().svd(false, false).singular_values;
            for k in 0..6 {
                assert_relative_eq!(s.singular_values()[k], expected[k], max_relative = 1e-12);
            }
            let x = Vector6::new(0.3, -0.1, 0.2, 0.5, 0.0, -0.4);
            let mut qd = DVector::zeros(n);
            s.apply(&x, |sig| 1.0 / sig, &mut qd);
            let pinv = jac.clone().pseudo_inverse(1e-14).unwrap() * x;
            assert_relative_eq!(qd, pinv, max_relative = 1e-10, epsilon = 1e-12);
        }
    }

    #[test]
    fn masked_rows_give_zero_singular_values_and_are_ignored() {
        let n = 7;
        let jac = matrix(n, 99);
        let mut s = TaskSvd::new(n);
        s.factor(&jac, TaskMask::POSITION);
        assert_eq!(s.active_singular_values().len(), 3);
        let lin = jac.fixed_rows::<3>(0).into_owned();
        let expected = lin.clone().svd(false, false).singular_values;
        for k in 0..3 {
            assert_relative_eq!(
                s.active_singular_values()[k],
                expected[k],
                max_relative = 1e-12
            );
        }
        assert!(s.singular_values()[3].abs() < 1e-14);
        let x = Vector6::new(0.3, -0.1, 0.2, 0.5, 0.7, -0.4);
        let mut qd = DVector::zeros(n);
        s.apply(&x, |sig| if sig > 1e-12 { 1.0 / sig } else { 0.0 }, &mut qd);
        let want = lin.pseudo_inverse(1e-14).unwrap() * x.fixed_rows::<3>(0);
        assert_relative_eq!(qd, want, max_relative = 1e-10, epsilon = 1e-12);
    }
}

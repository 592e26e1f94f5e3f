//! The stacked solve of the joint form ([`crate::CooperativeJoint`]): the two-level
//! task-priority solve of the relative and the absolute task in the weighted norm, with its
//! allocation-free kernels (Cholesky factorisation and solve, Jacobi extreme eigenvalues, the
//! bounds of the cheap diagnostics). The equations are in `joint.rs`'s module documentation.

use crate::joint::CONDITION_WARNING;
use nalgebra::{DMatrix, DVector, Matrix6, SymmetricEigen, Vector6};
use rst_core::TaskMask;
use rst_resolve::eigen6::extreme_eigenvalues;
use rst_resolve::solver::Chol6;

/// Eigenvalues of `M_A` at or below this fraction of its largest are directions the relative
/// task leaves no joint motion for (singular values below `1e-6` of the largest: the rounding
/// of the Schur complement `M_A` is about `1e-16` of its largest eigenvalue).
pub(crate) const EIGEN_RTOL: f64 = 1e-12;

/// The dot product of two slices of one length, in index order.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `y += a x` over two slices of one length.
pub(crate) fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

/// The Cholesky factorisation `L L^T = src + shift I` of the symmetric `src` (its lower
/// triangle read), by rows; its transpose `U = L^T` goes to the upper triangle of `u`, so that
/// every inner product runs down contiguous columns. False unless every pivot is positive and
/// finite.
pub(crate) fn cholesky(src: &DMatrix<f64>, shift: f64, u: &mut DMatrix<f64>) -> bool {
    let m = src.nrows();
    let a = src.as_slice();
    let u = u.as_mut_slice();
    for i in 0..m {
        let ci = i * m;
        for j in 0..=i {
            let cj = j * m;
            // L_ij = (A_ij - sum_{k<j} L_ik L_jk) / L_jj, with L_ik = U_ki (column i of U)
            let s = a[cj + i] - dot(&u[ci..ci + j], &u[cj..cj + j]);
            if i == j {
                let d = s + shift;
                if !(d > 0.0 && d.is_finite()) {
                    return false;
                }
                u[ci + i] = d.sqrt();
            } else {
                u[ci + j] = s / u[cj + j];
            }
        }
    }
    true
}

/// Solve `L L^T x = b` in place, `L^T` in the upper triangle of `u` (from [`cholesky`]).
pub(crate) fn cholesky_solve(u: &DMatrix<f64>, b: &mut [f64]) {
    let m = u.nrows();
    let u = u.as_slice();
    for i in 0..m {
        let ci = i * m;
        b[i] = (b[i] - dot(&u[ci..ci + i], &b[..i])) / u[ci + i];
    }
    for i in (0..m).rev() {
        let ci = i * m;
        b[i] /= u[ci + i];
        let (head, tail) = b.split_at_mut(i);
        axpy(-tail[0], &u[ci..ci + i], head);
    }
}

/// The extreme eigenvalues `(min, max)` of the symmetric `a` (overwritten), by cyclic Jacobi
/// rotations to convergence (accurate to rounding, allocation-free).
pub(crate) fn jacobi_extremes(a: &mut DMatrix<f64>) -> (f64, f64) {
    let m = a.nrows();
    for _sweep in 0..64 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for p in 0..m {
            diag += a[(p, p)] * a[(p, p)];
            for q in (p + 1)..m {
                off += a[(p, q)] * a[(p, q)];
            }
        }
        if off <= 1e-32 * diag || off == 0.0 {
            break;
        }
        for p in 0..m {
            for q in (p + 1)..m {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let (app, aqq) = (a[(p, p)], a[(q, q)]);
                let theta = (aqq - app) / (2.0 * apq);
                let t = if theta.abs() > 1e150 {
                    0.5 / theta
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..m {
                    if k != p && k != q {
                        let (akp, akq) = (a[(k, p)], a[(k, q)]);
                        let kp = c * akp - s * akq;
                        let kq = s * akp + c * akq;
                        a[(k, p)] = kp;
                        a[(p, k)] = kp;
                        a[(k, q)] = kq;
                        a[(q, k)] = kq;
                    }
                }
                a[(p, p)] = app - t * apq;
                a[(q, q)] = aqq + t * apq;
                a[(p, q)] = 0.0;
                a[(q, p)] = 0.0;
            }
        }
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for p in 0..m {
        lo = lo.min(a[(p, p)]);
        hi = hi.max(a[(p, p)]);
    }
    (lo, hi)
}

/// An upper bound of the largest eigenvalue of the symmetric `m x m` matrix of entries
/// `at(r, c)`: the smaller of the largest Gershgorin row sum and the Frobenius norm.
pub(crate) fn eigen_upper_bound(m: usize, at: impl Fn(usize, usize) -> f64) -> f64 {
    let mut row_max = 0.0f64;
    let mut frob = 0.0;
    for r in 0..m {
        let mut row = 0.0;
        for c in 0..m {
            let v = at(r, c);
            row += v.abs();
            frob += v * v;
        }
        row_max = row_max.max(row);
    }
    row_max.min(frob.sqrt())
}

/// The shift `s` of the cheap proof for an eigenvalue bound `u`: a matrix `M` with
/// `M - s I` positive definite has its condition number below [`CONDITION_WARNING`] (with a
/// relative and an absolute margin for the rounding of the factorisation, as the resolvers'
/// solver takes them).
pub(crate) fn proof_shift(u: f64) -> f64 {
    u / (CONDITION_WARNING * CONDITION_WARNING) * (1.0 + 1e-8) + 1e-12 * u
}

/// `(sigma_min, sigma_max, condition)` of singular values `sqrt(lo)`, `sqrt(hi)`.
pub(crate) fn singular(lo: f64, hi: f64) -> (f64, f64, f64) {
    let (s_lo, s_hi) = (lo.max(0.0).sqrt(), hi.max(0.0).sqrt());
    let condition = if s_lo > 0.0 {
        s_hi / s_lo
    } else {
        f64::INFINITY
    };
    (s_lo, s_hi, condition)
}

/// What one stacked solve found (see the module doc, "Diagnostics").
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Solved {
    pub(crate) sigma_min: f64,
    pub(crate) condition: f64,
    pub(crate) manipulability: f64,
    /// `M_R` had to be regularised, or the solve gave a non-finite result (then `qd = 0`).
    pub(crate) regularised: bool,
}

/// The stacked task and the buffers of its solve, for `m = 6 (N - 1)` relative rows and `n`
/// joints.
#[derive(Clone, Debug)]
pub(crate) struct Stacked {
    /// `J_R`, `m x n`.
    pub(crate) j_rel: DMatrix<f64>,
    /// `x_R`, `m`.
    pub(crate) x_rel: DVector<f64>,
    /// `J_A`, `6 x n`.
    pub(crate) j_abs: DMatrix<f64>,
    /// `x_A`.
    pub(crate) x_abs: Vector6<f64>,
    /// The diagonal of `W = A^-1`, `n`.
    pub(crate) inv_w: Vec<f64>,
    /// `M_R`, `m x m` (both triangles).
    pub(crate) m_rel: DMatrix<f64>,
    /// Cholesky factor of `M_R` (regularised if need be), `L^T` in the upper triangle.
    pub(crate) l_exact: DMatrix<f64>,
    /// Cholesky factor of `M_R + lambda^2 I`, `L^T` in the upper triangle.
    pub(crate) l_damped: DMatrix<f64>,
    /// Scratch `m x m`: the Jacobi iteration, the shifted factorisation of the cheap proof.
    pub(crate) scratch: DMatrix<f64>,
    /// `C = J_R W J_A^T`, `m x 6`.
    pub(crate) c: DMatrix<f64>,
    /// `Z = M_R^-1 C`, `m x 6`.
    pub(crate) z: DMatrix<f64>,
    /// Level 1's `(M_R + lambda^2 I)^-1 x_R`, then `Z b`, then the relative residual, `m`.
    pub(crate) a: DVector<f64>,
}

impl Stacked {
    pub(crate) fn new(m: usize, n: usize) -> Self {
        Self {
            j_rel: DMatrix::zeros(m, n),
            x_rel: DVector::zeros(m),
            j_abs: DMatrix::zeros(6, n),
            x_abs: Vector6::zeros(),
            inv_w: vec![1.0; n],
            m_rel: DMatrix::zeros(m, m),
            l_exact: DMatrix::zeros(m, m),
            l_damped: DMatrix::zeros(m, m),
            scratch: DMatrix::zeros(m, m),
            c: DMatrix::zeros(m, 6),
            z: DMatrix::zeros(m, 6),
            a: DVector::zeros(m),
        }
    }

    /// Solve the stacked task into `qd` (see the module doc, step 4). `exact`: both levels'
    /// singular values exact whatever the cheap proofs say.
    pub(crate) fn solve(&mut self, lambda: f64, exact: bool, qd: &mut DVector<f64>) -> Solved {
        let m = self.j_rel.nrows();
        let n = self.j_rel.ncols();
        // M_R (lower triangle), C and D = J_A W J_A^T (lower triangle), one pass over the
        // joints (column-major storage: every update runs down a column)
        self.m_rel.fill(0.0);
        self.c.fill(0.0);
        let mut d = Matrix6::<f64>::zeros();
        {
            let j_rel = self.j_rel.as_slice();
            let j_abs = self.j_abs.as_slice();
            let m_rel = self.m_rel.as_mut_slice();
            let c = self.c.as_mut_slice();
            for k in 0..n {
                let w = self.inv_w[k];
                let jr = &j_rel[k * m..(k + 1) * m];
                let ja = &j_abs[k * 6..k * 6 + 6];
                for col in 0..m {
                    let wc = w * jr[col];
                    if wc != 0.0 {
                        axpy(wc, &jr[col..], &mut m_rel[col * m + col..(col + 1) * m]);
                    }
                }
                for t in 0..6 {
                    let wt = w * ja[t];
                    axpy(wt, jr, &mut c[t * m..(t + 1) * m]);
                    for u in 0..=t {
                        d[(t, u)] += wt * ja[u];
                    }
                }
            }
        }
        for r in 0..m {
            for col in 0..r {
                self.m_rel[(col, r)] = self.m_rel[(r, col)];
            }
        }

        // the exact projector's factor, regularised just enough if M_R is singular
        let mut regularised = false;
        if !cholesky(&self.m_rel, 0.0, &mut self.l_exact) {
            regularised = true;
            let scale = (0..m).map(|k| self.m_rel[(k, k)]).fold(0.0, f64::max);
            let mu = 1e-12 * scale.max(1e-300);
            if !cholesky(&self.m_rel, mu, &mut self.l_exact) {
                qd.fill(0.0);
                return Solved {
                    sigma_min: 0.0,
                    condition: f64::INFINITY,
                    manipulability: 0.0,
                    regularised: true,
                };
            }
        }

        // level 1: qd_1 = W J_R^T (M_R + lambda^2 I)^-1 x_R
        self.a.copy_from(&self.x_rel);
        let damped = lambda > 0.0 && cholesky(&self.m_rel, lambda * lambda, &mut self.l_damped);
        let level1 = if damped {
            &self.l_damped
        } else {
            &self.l_exact
        };
        cholesky_solve(level1, self.a.as_mut_slice());
        let j_rel = self.j_rel.as_slice();
        let j_abs = self.j_abs.as_slice();
        for k in 0..n {
            qd[k] = self.inv_w[k] * dot(&j_rel[k * m..(k + 1) * m], self.a.as_slice());
        }

        // Z = M_R^-1 C, M_A = D - C^T Z
        self.z.copy_from(&self.c);
        let z = self.z.as_mut_slice();
        for t in 0..6 {
            cholesky_solve(&self.l_exact, &mut z[t * m..(t + 1) * m]);
        }
        let z = self.z.as_slice();
        let c = self.c.as_slice();
        let mut m_abs = Matrix6::<f64>::zeros();
        for t in 0..6 {
            for u in 0..=t {
                let v = d[(t, u)] - dot(&c[t * m..(t + 1) * m], &z[u * m..(u + 1) * m]);
                m_abs[(t, u)] = v;
                m_abs[(u, t)] = v;
            }
        }

        // level 2: b = (M_A + lambda^2 I)^+ (x_A - J_A qd_1) over the kept eigenvalues
        let mut residual = self.x_abs;
        for k in 0..n {
            axpy(-qd[k], &j_abs[k * 6..k * 6 + 6], residual.as_mut_slice());
        }
        // with damping, (M_A + lambda^2 I)^-1 by Cholesky; without (or should that fail), the
        // pseudoinverse over the eigenvalues kept
        let mut b = residual;
        let lambda2 = lambda * lambda;
        let damped2 = lambda > 0.0 && {
            let mut shifted = m_abs;
            for t in 0..6 {
                shifted[(t, t)] += lambda2;
            }
            Chol6::factor_solve(&shifted, &mut b).is_some()
        };
        let mut level2 = None;
        if !damped2 {
            let eig = SymmetricEigen::new(m_abs);
            let l_max = eig.eigenvalues.max().max(0.0);
            let keep = if lambda > 0.0 {
                0.0
            } else {
                EIGEN_RTOL * l_max
            };
            b = Vector6::zeros();
            let mut det = 1.0;
            for k in 0..6 {
                let l = eig.eigenvalues[k];
                det *= l.max(0.0);
                if l > keep && l > 0.0 {
                    let v = eig.eigenvectors.column(k);
                    b += v * (v.dot(&residual) / (l + lambda2));
                }
            }
            level2 = Some((eig.eigenvalues.min(), l_max, det));
        }
        // qd += W (J_A^T b - J_R^T Z b)
        self.a.fill(0.0);
        for t in 0..6 {
            axpy(b[t], &z[t * m..(t + 1) * m], self.a.as_mut_slice());
        }
        for k in 0..n {
            let s = dot(&j_abs[k * 6..k * 6 + 6], b.as_slice())
                - dot(&j_rel[k * m..(k + 1) * m], self.a.as_slice());
            qd[k] += self.inv_w[k] * s;
        }
        if qd.iter().any(|v| !v.is_finite()) {
            qd.fill(0.0);
            regularised = true;
        }

        // diagnostics: each level's extreme eigenvalues exact, or (cheap) the pivot estimates
        // where a shifted factorisation proves its condition number below the warning
        let (lo2, hi2, det_abs) = match level2 {
            Some(known) => known,
            None => {
                let cheap = if exact {
                    None
                } else {
                    let mut shifted = m_abs;
                    let shift = proof_shift(eigen_upper_bound(6, |r, c| m_abs[(r, c)]));
                    for t in 0..6 {
                        shifted[(t, t)] -= shift;
                    }
                    Chol6::new(&shifted).and_then(|_| Chol6::new(&m_abs))
                };
                match cheap {
                    Some(c) => {
                        let (lo, hi) = c.pivot_range(TaskMask::FULL);
                        (lo, hi, c.sqrt_det() * c.sqrt_det())
                    }
                    None => {
                        let e = extreme_eigenvalues(&m_abs, [true; 6]);
                        (e.min, e.max, e.det)
                    }
                }
            }
        };
        let (s2_min, _, cond2) = singular(lo2, hi2);
        let mut pivots = (f64::INFINITY, 0.0f64);
        let mut det_rel_sqrt = 1.0;
        for j in 0..m {
            let p = self.l_exact[(j, j)];
            det_rel_sqrt *= p;
            pivots = (pivots.0.min(p * p), pivots.1.max(p * p));
        }
        let proved = !exact && {
            let shift = proof_shift(eigen_upper_bound(m, |r, c| self.m_rel[(r, c)]));
            cholesky(&self.m_rel, -shift, &mut self.scratch)
        };
        let (lo1, hi1) = if proved {
            pivots
        } else if m == 6 {
            let e = extreme_eigenvalues(&Matrix6::from_fn(|r, c| self.m_rel[(r, c)]), [true; 6]);
            (e.min, e.max)
        } else {
            self.scratch.copy_from(&self.m_rel);
            jacobi_extremes(&mut self.scratch)
        };
        let (s1_min, _, cond1) = singular(lo1, hi1);
        Solved {
            sigma_min: s1_min.min(s2_min),
            condition: cond1.max(cond2),
            manipulability: det_rel_sqrt * det_abs.max(0.0).sqrt(),
            regularised,
        }
    }

    /// `|S qd - x|` over the stacked rows (overwrites the buffer `a`).
    pub(crate) fn residual(&mut self, qd: &DVector<f64>) -> f64 {
        let (m, n) = self.j_rel.shape();
        let j_rel = self.j_rel.as_slice();
        let j_abs = self.j_abs.as_slice();
        let rel = self.a.as_mut_slice();
        for (r, x) in rel.iter_mut().zip(self.x_rel.iter()) {
            *r = -x;
        }
        let mut abs = -self.x_abs;
        for k in 0..n {
            axpy(qd[k], &j_rel[k * m..(k + 1) * m], rel);
            axpy(qd[k], &j_abs[k * 6..k * 6 + 6], abs.as_mut_slice());
        }
        (dot(rel, rel) + abs.norm_squared()).sqrt()
    }

    /// `|x|` over the stacked rows.
    pub(crate) fn target_norm(&self) -> f64 {
        (self.x_rel.norm_squared() + self.x_abs.norm_squared()).sqrt()
    }

    /// The largest target component, in absolute value.
    pub(crate) fn target_max(&self) -> f64 {
        self.x_rel.amax().max(self.x_abs.amax())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn spd(m: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let b = DMatrix::from_fn(m, m + 3, |_, _| next());
        &b * b.transpose()
    }

    /// The in-place Cholesky factor reproduces the matrix and solves with it; a matrix that is
    /// not positive definite is refused.
    #[test]
    fn cholesky_factors_and_solves() {
        for m in [1, 6, 12] {
            let a = spd(m, m as u64);
            let mut l = DMatrix::zeros(m, m);
            assert!(cholesky(&a, 0.0, &mut l));
            let upper = l.upper_triangle();
            assert_relative_eq!(upper.transpose() * &upper, a, epsilon = 1e-12);
            let x = DVector::from_fn(m, |i, _| i as f64 - 1.5);
            let mut b = &a * &x;
            cholesky_solve(&l, b.as_mut_slice());
            assert_relative_eq!(b, x, epsilon = 1e-8);
            let shift = -a.symmetric_eigenvalues().max() - 1.0;
            assert!(!cholesky(&a, shift, &mut l));
        }
    }

    /// The Jacobi extremes are nalgebra's extreme eigenvalues.
    #[test]
    fn jacobi_finds_the_extreme_eigenvalues() {
        for m in [1, 2, 6, 12, 18] {
            let a = spd(m, 7 + m as u64);
            let e = a.clone().symmetric_eigenvalues();
            let mut s = a.clone();
            let (lo, hi) = jacobi_extremes(&mut s);
            assert_relative_eq!(lo, e.min(), epsilon = 1e-12 * e.max());
            assert_relative_eq!(hi, e.max(), epsilon = 1e-12 * e.max());
        }
    }
}

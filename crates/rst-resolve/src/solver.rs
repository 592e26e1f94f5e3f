//! The weighted least-norm solve of Eq. 8 on a given Jacobian, with adaptive damping and exact
//! singular values. Shared by every formulation that needs `J A^-1 J^T`.

use nalgebra::{DVector, Matrix6, Matrix6xX, Vector6};
use rst_core::{Diagnostics, TaskMask};

pub use crate::chol6::Chol6;

/// The adaptive damping rule (KDL's `ChainIkSolverVel_wdls`): no damping while the smallest
/// singular value `sigma_min` of the weighted Jacobian is at least `threshold`; below it,
/// `lambda = max * sqrt(1 - (sigma_min / threshold)^2)`, so `lambda` grows continuously from 0
/// at the threshold to `max` at a singularity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damping {
    /// Singular value below which damping starts (units of the weighted Jacobian), >= 0.
    pub threshold: f64,
    /// Damping factor at `sigma_min = 0`, >= 0.
    pub max: f64,
}

impl Damping {
    /// No damping at all: the exact law (a singular `J A^-1 J^T` is still regularised just
    /// enough to stay finite, and reported).
    pub const NONE: Damping = Damping {
        threshold: 0.0,
        max: 0.0,
    };

    /// The damping factor `lambda` for a smallest singular value `sigma_min`.
    pub fn lambda(&self, sigma_min: f64) -> f64 {
        if self.threshold > 0.0 && sigma_min < self.threshold {
            let r = sigma_min / self.threshold;
            self.max * (1.0 - r * r).max(0.0).sqrt()
        } else {
            0.0
        }
    }
}

/// What one solve found, over the active task rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    /// Number of active task rows.
    pub rows: usize,
    /// Smallest singular value of the weighted Jacobian `J A^-1/2` (>= 0).
    pub sigma_min: f64,
    /// Largest singular value of the weighted Jacobian.
    pub sigma_max: f64,
    /// `sigma_max / sigma_min` (infinite when `sigma_min` is 0; 1 with no active rows).
    pub condition: f64,
    /// `sqrt(det(J J^T))` of the unweighted Jacobian over the active rows.
    pub manipulability: f64,
    /// Condition number of the unweighted Jacobian `J` over the active rows: how close the
    /// *arm* is to a singularity, whatever the weights (equal to `condition` at unity weights).
    pub arm_condition: f64,
    /// The damping factor `lambda` used (0 = the exact law).
    pub damping: f64,
    /// True when `J A^-1 J^T` was not numerically positive definite and had to be regularised
    /// beyond the damping rule (a singular pose with damping disabled).
    pub regularised: bool,
    /// True when `sigma_min`, `sigma_max`, `condition`, `manipulability` and `arm_condition`
    /// are the exact values. False on the cheap path ([`Diagnostics::Cheap`], proved far from
    /// damping and from the condition warning): `sigma_min` and `sigma_max` are then the square
    /// roots of the smallest and largest active pivots of the `L D L^T` factorisation of
    /// `J A^-1 J^T` (`sigma_min` an upper bound of the true one, `sigma_max` a lower bound),
    /// `condition` their ratio (a lower bound of the true condition number, so also below the
    /// warning), `manipulability` `sqrt(det(J J^T))` from a Cholesky factorisation (equal to the
    /// exact one to rounding), and `arm_condition` an upper bound below the warning.
    pub exact: bool,
}

/// One solve's input: the Jacobian, the weights, the task and how to damp it.
#[derive(Clone, Copy, Debug)]
pub struct SolveInput<'a> {
    /// Jacobian of the POR in `base`, 6 x dof, linear rows first.
    pub jac: &'a Matrix6xX<f64>,
    /// The diagonal of `A^-1`, dof entries, each finite and >= 0 (0 locks a joint: it gets no
    /// motion).
    pub inv_weights: &'a [f64],
    /// True when every inverse weight is 1 (the arm's `J J^T` is then `J A^-1 J^T` itself).
    pub unity: bool,
    /// Commanded twist `[v; omega]` in `base` \[m/s, rad/s\]; inactive rows are ignored.
    pub xdot: &'a Vector6<f64>,
    /// The task rows to meet.
    pub mask: TaskMask,
    /// The damping rule.
    pub damping: Damping,
    /// The arm condition number above which the caller flags `near_singular`, > 1: with
    /// [`Diagnostics::Cheap`], `arm_condition` is exact whenever it is above this (or cannot be
    /// proved below it).
    pub condition_warning: f64,
    /// Whether the reported singular values must be exact ([`Diagnostics::Exact`]) or may be
    /// cheap estimates where no decision depends on them ([`Diagnostics::Cheap`]).
    pub diagnostics: Diagnostics,
}

/// Reusable solver for `qd = A^-1 J^T (J A^-1 J^T + lambda^2 I)^-1 x_dot` on the active rows of
/// a 6-row task, by Cholesky factorisation of the 6 x 6 (or masked smaller) SPD matrix; never
/// an explicit inverse. Allocation-free after construction.
///
/// Inactive task rows are handled inside fixed 6 x 6 storage: their rows and columns of
/// `J A^-1 J^T` are replaced by the identity and their right-hand side by 0, which decouples
/// them exactly.
///
/// Singular values. With [`Diagnostics::Exact`] they come from the extreme eigenvalues of
/// `M = J A^-1 J^T` (the squares of the extreme singular values of `J A^-1/2`), computed every
/// cycle by [`crate::eigen6::extreme_eigenvalues`] (Householder tridiagonalisation + Laguerre's
/// method, exact to rounding). With [`Diagnostics::Cheap`] the solver first tries to prove,
/// from one extra 6 x 6 factorisation, that no decision needs them: with `U` an upper bound of
/// the largest eigenvalue (the smaller of the Gershgorin and Frobenius bounds) and
/// `s = max(threshold^2, U / condition_warning^2)` plus a rounding margin, `M - s I` positive
/// definite (its `L D L^T` pivots all positive) proves `sigma_min > threshold` (no damping) and
/// `condition < condition_warning` (no `near_singular` flag; for non-unity weights the same test
/// runs on the arm's `J J^T`). Then the exact eigenvalues are skipped and the report carries
/// the cheap estimates of [`SolveReport::exact`]; otherwise it is the exact path. Either way
/// `qd`, `damping`, `regularised` and the flag decisions are bit-identical.
#[derive(Clone, Debug)]
pub struct WeightedSolver {
    dof: usize,
}

impl WeightedSolver {
    /// A solver for `dof` joints.
    pub fn new(dof: usize) -> Self {
        Self { dof }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Solve for `qd` [rad/s].
    ///
    /// Panics only if the lengths disagree with `dof` (a construction invariant of callers).
    pub fn solve(&mut self, input: &SolveInput<'_>, qd: &mut DVector<f64>) -> SolveReport {
        let SolveInput {
            jac,
            inv_weights,
            unity,
            xdot,
            mask,
            damping,
            condition_warning,
            diagnostics,
        } = *input;
        debug_assert_eq!(jac.ncols(), self.dof);
        debug_assert_eq!(inv_weights.len(), self.dof);
        debug_assert_eq!(qd.len(), self.dof);
        let rows = mask.count();
        let full = rows == 6;
        if rows == 0 {
            qd.fill(0.0);
            return SolveReport {
                rows,
                sigma_min: 0.0,
                sigma_max: 0.0,
                condition: 1.0,
                manipulability: 0.0,
                arm_condition: 1.0,
                damping: 0.0,
                regularised: false,
                exact: true,
            };
        }

        // M = J A^-1 J^T, lower triangle accumulated column by column, then mirrored.
        let mut m = Matrix6::<f64>::zeros();
        for (i, w) in inv_weights.iter().enumerate() {
            if *w != 0.0 {
                accumulate(&mut m, jac, i, *w);
            }
        }
        mirror_lower(&mut m);
        let mut rhs = *xdot;
        if !full {
            for k in 0..6 {
                if !mask.is_active(k) {
                    rhs[k] = 0.0;
                    for l in 0..6 {
                        m[(k, l)] = 0.0;
                        m[(l, k)] = 0.0;
                    }
                }
            }
        }

        let cheap = if diagnostics == Diagnostics::Cheap {
            cheap_diagnostics(&m, jac, unity, mask, damping, condition_warning)
        } else {
            None
        };
        // Exact: the extreme eigenvalues of M over the active rows (the squared extreme
        // singular values of J A^-1/2), and det(M). Cheap: filled in from the factorisation
        // below.
        let (mut sigma_min, mut sigma_max, mut condition, mut manipulability, arm_condition) =
            match &cheap {
                Some(c) => (
                    0.0,
                    0.0,
                    1.0,
                    c.manipulability.unwrap_or(0.0),
                    c.arm_condition,
                ),
                None => exact_diagnostics(&m, jac, unity, mask),
            };

        if !full {
            for k in 0..6 {
                if !mask.is_active(k) {
                    m[(k, k)] = 1.0;
                }
            }
        }
        let mut lambda = if cheap.is_some() {
            0.0
        } else {
            damping.lambda(sigma_min)
        };
        let mut regularised = false;
        let b = rhs;
        let chol = match factor_solve(m, lambda * lambda, mask, &mut rhs) {
            Some(c) => Some(c),
            None => {
                // Not numerically positive definite (a singular pose with damping off, or every
                // joint locked): regularise just enough to factor, and say so.
                regularised = true;
                let scale = (0..6).map(|k| m[(k, k)]).fold(0.0, f64::max);
                let mu = (lambda * lambda).max(1e-12 * scale.max(1e-300));
                lambda = mu.sqrt();
                factor_solve(m, mu, mask, &mut rhs)
            }
        };
        match chol {
            Some(c) => {
                if let Some(cheap) = &cheap {
                    // Pivot estimates: every active pivot D_jj lies in [lambda_min, lambda_max].
                    let (lo, hi) = c.pivot_range(mask);
                    sigma_min = lo.sqrt();
                    sigma_max = hi.sqrt();
                    condition = if sigma_min > 0.0 {
                        sigma_max / sigma_min
                    } else {
                        f64::INFINITY
                    };
                    if cheap.manipulability.is_none() {
                        manipulability = c.sqrt_det();
                    }
                }
                back_substitute(jac, inv_weights, &rhs, qd);
                if REFINE_STEPS > 0 && lambda == 0.0 {
                    // Corrected semi-normal equations: the residual is taken from J itself, not
                    // from the (squared-condition) M, which brings the accuracy of qd to that of
                    // a QR solve of A^-1/2 J^T.
                    for _ in 0..REFINE_STEPS {
                        let mut r = b;
                        for (i, v) in qd.iter().enumerate() {
                            r -= jac.fixed_view::<6, 1>(0, i) * *v;
                        }
                        if !full {
                            for k in 0..6 {
                                if !mask.is_active(k) {
                                    r[k] = 0.0;
                                }
                            }
                        }
                        c.solve_mut(&mut r);
                        for (i, w) in inv_weights.iter().enumerate() {
                            if *w != 0.0 {
                                qd[i] += *w * jac.fixed_view::<6, 1>(0, i).dot(&r);
                            }
                        }
                    }
                }
            }
            None => qd.fill(0.0),
        }
        if qd.iter().any(|v| !v.is_finite()) {
            qd.fill(0.0);
            regularised = true;
        }
        SolveReport {
            rows,
            sigma_min,
            sigma_max,
            condition,
            manipulability,
            arm_condition,
            damping: lambda,
            regularised,
            exact: cheap.is_none(),
        }
    }
}

/// What the cheap path proved, and the estimates it has before the solve.
#[derive(Clone, Copy, Debug)]
struct Cheap {
    /// An upper bound of the arm's condition number, below the warning.
    arm_condition: f64,
    /// `sqrt(det(J J^T))` when the weights are not unity (from a factorisation of `J J^T`);
    /// `None`: take it from the solve's factorisation of `M = J J^T`.
    manipulability: Option<f64>,
}

/// Relative rounding margin of the cheap proofs (the rounding errors of the exact eigenvalues
/// and of the factorisations are below `1e-14 U`).
const PROOF_MARGIN_REL: f64 = 1e-8;
/// Absolute margin of the cheap proofs, as a fraction of the eigenvalue bound `U`.
const PROOF_MARGIN_ABS: f64 = 1e-12;

/// The cheap path: `Some` when one shifted factorisation proves that the exact singular values
/// would neither damp (`sigma_min >= threshold`) nor flag (`arm condition <= warning`).
fn cheap_diagnostics(
    m: &Matrix6<f64>,
    jac: &Matrix6xX<f64>,
    unity: bool,
    mask: TaskMask,
    damping: Damping,
    condition_warning: f64,
) -> Option<Cheap> {
    if !(condition_warning > 1.0 && condition_warning.is_finite()) {
        return None;
    }
    let floor = if damping.threshold > 0.0 {
        damping.threshold * damping.threshold
    } else {
        0.0
    };
    let w2 = condition_warning * condition_warning;
    if unity {
        let u = eigen_upper_bound(m, mask);
        let s = proof_shift(floor.max(u / w2), u);
        if !positive_definite_above(m, mask, s) {
            return None;
        }
        Some(Cheap {
            arm_condition: (u / s).sqrt(),
            manipulability: None,
        })
    } else {
        let u = eigen_upper_bound(m, mask);
        if floor > 0.0 && !positive_definite_above(m, mask, proof_shift(floor, u)) {
            return None;
        }
        let mut g = gram(jac, mask);
        let ug = eigen_upper_bound(&g, mask);
        let sg = proof_shift(ug / w2, ug);
        if !positive_definite_above(&g, mask, sg) {
            return None;
        }
        for k in 0..6 {
            if !mask.is_active(k) {
                g[(k, k)] = 1.0;
            }
        }
        let manipulability = Chol6::new(&g).map(|c| c.sqrt_det())?;
        Some(Cheap {
            arm_condition: (ug / sg).sqrt(),
            manipulability: Some(manipulability),
        })
    }
}

/// The shift `s` with its rounding margins, for an eigenvalue bound `u`.
fn proof_shift(s: f64, u: f64) -> f64 {
    s * (1.0 + PROOF_MARGIN_REL) + PROOF_MARGIN_ABS * u
}

/// An upper bound of the largest eigenvalue of the symmetric `m` over the active rows (the
/// inactive ones are zero): the smaller of the largest Gershgorin row sum and the Frobenius
/// norm.
fn eigen_upper_bound(m: &Matrix6<f64>, mask: TaskMask) -> f64 {
    let mut row_max = 0.0f64;
    let mut frob = 0.0;
    for k in 0..6 {
        if mask.is_active(k) {
            let mut row = 0.0;
            for l in 0..6 {
                row += m[(k, l)].abs();
                frob += m[(k, l)] * m[(k, l)];
            }
            row_max = row_max.max(row);
        }
    }
    row_max.min(frob.sqrt())
}

/// True when `m - s I` (over the active rows; the inactive ones decoupled by a unit diagonal)
/// factors with positive pivots, which proves every eigenvalue of `m` above `s` up to rounding.
fn positive_definite_above(m: &Matrix6<f64>, mask: TaskMask, s: f64) -> bool {
    let mut shifted = *m;
    for k in 0..6 {
        shifted[(k, k)] = if mask.is_active(k) {
            m[(k, k)] - s
        } else {
            1.0
        };
    }
    Chol6::new(&shifted).is_some()
}

/// The exact singular values of `J A^-1/2` from `M`, `sqrt(det(J J^T))` and the arm's condition
/// number: `(sigma_min, sigma_max, condition, manipulability, arm_condition)`.
fn exact_diagnostics(
    m: &Matrix6<f64>,
    jac: &Matrix6xX<f64>,
    unity: bool,
    mask: TaskMask,
) -> (f64, f64, f64, f64, f64) {
    let ext = crate::eigen6::extreme_eigenvalues(m, mask.0);
    let e_min = ext.min.max(0.0);
    let e_max = ext.max.max(0.0);
    let sigma_min = e_min.sqrt();
    let sigma_max = e_max.sqrt();
    let condition = if sigma_min > 0.0 {
        sigma_max / sigma_min
    } else {
        f64::INFINITY
    };
    let (manipulability, arm_condition) = if unity {
        (ext.det.max(0.0).sqrt(), condition)
    } else {
        let arm = crate::eigen6::extreme_eigenvalues(&gram(jac, mask), mask.0);
        (arm.det.max(0.0).sqrt(), condition_of(&arm))
    };
    (
        sigma_min,
        sigma_max,
        condition,
        manipulability,
        arm_condition,
    )
}

/// Steps of iterative refinement of the undamped solve.
const REFINE_STEPS: usize = 1;

/// `qd = A^-1 J^T y`.
#[inline]
fn back_substitute(
    jac: &Matrix6xX<f64>,
    inv_weights: &[f64],
    y: &Vector6<f64>,
    qd: &mut DVector<f64>,
) {
    for (i, w) in inv_weights.iter().enumerate() {
        qd[i] = if *w != 0.0 {
            *w * jac.fixed_view::<6, 1>(0, i).dot(y)
        } else {
            0.0
        };
    }
}

/// Factor `m + mu I` (`mu` on the active diagonal) and solve `(m + mu I) x = b` in place.
fn factor_solve(
    mut m: Matrix6<f64>,
    mu: f64,
    mask: TaskMask,
    b: &mut Vector6<f64>,
) -> Option<Chol6> {
    if mu > 0.0 {
        for k in 0..6 {
            if mask.is_active(k) {
                m[(k, k)] += mu;
            }
        }
    }
    Chol6::factor_solve(&m, b)
}

/// `m += w c c^T` (lower triangle) for column `i` of `jac`.
#[inline]
fn accumulate(m: &mut Matrix6<f64>, jac: &Matrix6xX<f64>, i: usize, w: f64) {
    let c = jac.fixed_view::<6, 1>(0, i);
    for b in 0..6 {
        let wc = w * c[b];
        for a in b..6 {
            m[(a, b)] += c[a] * wc;
        }
    }
}

/// Copy the lower triangle onto the upper one.
#[inline]
fn mirror_lower(m: &mut Matrix6<f64>) {
    for b in 0..6 {
        for a in (b + 1)..6 {
            m[(b, a)] = m[(a, b)];
        }
    }
}

/// `J J^T` over the active rows of `mask` (the unweighted arm; inactive rows and columns 0),
/// without allocating (`&j * j.transpose()` would build the transpose on the heap).
pub fn gram(jac: &Matrix6xX<f64>, mask: TaskMask) -> Matrix6<f64> {
    let mut g = Matrix6::<f64>::zeros();
    for i in 0..jac.ncols() {
        accumulate(&mut g, jac, i, 1.0);
    }
    mirror_lower(&mut g);
    for k in 0..6 {
        if !mask.is_active(k) {
            for l in 0..6 {
                g[(k, l)] = 0.0;
                g[(l, k)] = 0.0;
            }
        }
    }
    g
}

/// `sqrt(max / min)` of eigenvalues of a Gram matrix: the condition number of the underlying
/// matrix (infinite when singular).
fn condition_of(e: &crate::eigen6::Extremes) -> f64 {
    let (lo, hi) = (e.min.max(0.0).sqrt(), e.max.max(0.0).sqrt());
    if lo > 0.0 {
        hi / lo
    } else {
        f64::INFINITY
    }
}

/// `|J qd - x_dot|` over the active rows of `mask` (Euclidean, mixed SI units).
pub fn task_residual(
    jac: &Matrix6xX<f64>,
    qd: &DVector<f64>,
    xdot: &Vector6<f64>,
    mask: TaskMask,
) -> f64 {
    let mut r = -*xdot;
    for (i, v) in qd.iter().enumerate() {
        r += jac.fixed_view::<6, 1>(0, i) * *v;
    }
    masked_norm(&r, mask)
}

/// Euclidean norm of the active rows of `v`.
pub fn masked_norm(v: &Vector6<f64>, mask: TaskMask) -> f64 {
    (0..6)
        .filter(|k| mask.is_active(*k))
        .map(|k| v[k] * v[k])
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chol6_solves_like_nalgebra_and_rejects_non_positive_definite() {
        let mut x = 5u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        for _ in 0..500 {
            let a = Matrix6::from_fn(|_, _| next());
            let m = a * a.transpose() + Matrix6::identity() * 1e-3;
            let b = Vector6::from_fn(|_, _| next());
            let mut got = b;
            let c = Chol6::new(&m).unwrap();
            c.solve_mut(&mut got);
            let want = nalgebra::Cholesky::new(m).unwrap().solve(&b);
            assert!((got - want).norm() <= 1e-10 * want.norm());
            approx::assert_relative_eq!(c.sqrt_det(), m.determinant().sqrt(), max_relative = 1e-9);
            let mut fused = b;
            Chol6::factor_solve(&m, &mut fused).unwrap();
            assert!((fused - want).norm() <= 1e-10 * want.norm());
            assert_eq!(fused, got, "the fused solve is the same arithmetic");
        }
        let mut singular = Matrix6::identity();
        singular[(3, 3)] = 0.0;
        assert!(Chol6::new(&singular).is_none());
        singular[(3, 3)] = -1.0;
        assert!(Chol6::new(&singular).is_none());
        singular[(3, 3)] = f64::NAN;
        assert!(Chol6::new(&singular).is_none());
    }
}

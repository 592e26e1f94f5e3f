//! The joint form of cooperative control (issue 16): the stacked task of all arms holding one
//! object, resolved together over all their joints by one [`JointCoordinator`], in place of the
//! per-arm form's coordinator ([`Cooperative`](crate::Cooperative)) and its per-arm resolvers.
//!
//! # One cycle
//!
//! 1. The object pose, its command and the bound check exactly as [`Cooperative`](crate::Cooperative)
//!    (the same code): the absolute pose of the sensed POR poses, the object's command source
//!    turning it into the object's twist `V_o = [v_o; w_o]` in `world`, and
//!    [`ModuleError::BoundExceeded`] when the relative grasp error exceeds
//!    [`Params::max_grasp_error_m`] or [`Params::max_grasp_error_rad`] (the same message).
//! 2. Each arm's POR Jacobian in `world`: `J_i = blkdiag(R_i, R_i) J_i^base`, `R_i` the rotation
//!    of its `world_from_base`. Over all `n = sum n_i` joints, arm by arm
//!    ([`CooperativeSpace`]'s column order): `J_R`, the relative Jacobians of arms `i >= 1`
//!    stacked (`6 (N - 1) x n`, rows of arm i's block in grasp 0's frame, arm 0's POR frame;
//!    [`CooperativeSpace::relative_jacobian`]), and `J_A`, the absolute Jacobian (`6 x n`,
//!    `world`; [`CooperativeSpace::absolute_jacobian`]).
//! 3. The targets: `x_R = [K e_1; ...; K e_{N-1}]` with
//!    `e_i = pose_error(G_0^-1 G_i, T_0^-1 T_i)` (the held relative pose against the sensed
//!    one, in grasp 0's frame) and `K = diag(K_p I_3, K_r I_3)`
//!    ([`Params::position_gain_per_s`], [`Params::attitude_gain_per_s`]): the relative error
//!    decays as `exp(-K t)`; `x_A = V_o` alone (the object's command source closes the loop
//!    on the absolute pose, so no further correction is added).
//! 4. Task priority (Siciliano and Slotine 1991), the relative task first, in the norm
//!    `qd^T A qd` (Whitney's weighted norm; `A` diagonal from [`JointParams::weights`],
//!    `W = A^-1`), with the damping factor `lambda` ([`JointParams::damping`]):
//!
//!    ```text
//!    M_R  = J_R W J_R^T                            6(N-1) x 6(N-1), SPD: Cholesky
//!    qd_1 = W J_R^T (M_R + lambda^2 I)^-1 x_R       level 1: the relative task
//!    Q    = W - W J_R^T M_R^-1 J_R W                W times the A-orthogonal projector on null(J_R)
//!    C    = J_R W J_A^T                             6(N-1) x 6
//!    M_A  = J_A Q J_A^T = J_A W J_A^T - C^T M_R^-1 C      6 x 6, positive semi-definite
//!    qd   = qd_1 + Q J_A^T (M_A + lambda^2 I)^+ (x_A - J_A qd_1)   level 2: the absolute task
//!    ```
//!
//!    `Q J_A^T b` is evaluated as `W (J_A^T b - J_R^T (M_R^-1 C) b)`: no `n x n` matrix is
//!    formed. With `lambda > 0`, `(M_A + lambda^2 I)^+` is the inverse, by Cholesky
//!    factorisation. With `lambda = 0` it is the pseudoinverse of `M_A` (symmetric
//!    eigen-decomposition) over its eigenvalues above `1e-12` of the largest (singular values
//!    of the projected, weighted absolute Jacobian above `1e-6` of the largest; the rounding of
//!    the Schur complement is about `1e-16` of the largest eigenvalue): the dropped directions
//!    are absolute twists that no joint motion keeping the relative task can give, so the
//!    absolute task is met as well as it can be (least squares) without disturbing the
//!    relative one, and with bounded rates. (A direction `b` in the null space of `M_A` moves
//!    no joint: `|Q J_A^T b|_A^2 = b^T M_A b`.) The projector is built from the *undamped*
//!    `M_R` (as Chiaverini 1997 keeps it exact: a damped projector lets the second level leak
//!    into the first, by `lambda^2 (M_R + lambda^2 I)^-1 C b`, which grows without bound as the
//!    second level nears a conflict), so `J_R Q = 0` and level 2 never changes `J_R qd`. A
//!    numerically singular `M_R` is regularised just enough to factor
//!    (`M_R + 1e-12 max_k (M_R)_kk I`) and the cycle flagged `residual`.
//!
//!    Properties: with `lambda = 0` and both levels feasible, `qd` meets `J_R qd = x_R` and
//!    `J_A qd = x_A`, and is the solution of least A-norm of the stacked system (the two
//!    levels do not conflict there); for any `lambda`, `qd = W S^T y` for some `y` with
//!    `S = [J_R; J_A]`, so `qd` is A-orthogonal to the null space of `S`: adding any null-space
//!    motion only increases `qd^T A qd`.
//! 5. If a joint exceeds its rate limit, all arms' rates are scaled down together by the one
//!    factor that brings the worst joint to its limit (`rate_limited`; the direction of the
//!    stacked `qd`, hence of the relative and the absolute twist, is kept: the relative task
//!    is scaled, not broken).
//! 6. Per arm: its joint command (`qd_i`, the diagnostics below) and its share of the task, the
//!    POR twist its rates give in its `base`, `J_i^base qd_i`, with the object's status, goal
//!    (its grasp target at the object's goal, in its `base`) and errors, as the per-arm form
//!    writes them.
//!
//! # Why the two forms agree where their tasks coincide
//!
//! `J_R = L_R B` and `J_A = L_A B` with `B = blkdiag(J_i)` and `L` the map from the arms' POR
//! twists to the relative and absolute twists, which is invertible (the relative twists fix
//! every arm's twist against arm 0's, and the absolute one is then arm 0's, moved rigidly).
//! The stacked task `S qd = x` is therefore the per-arm task `J_i qd_i = V_i` with
//! `V = L^-1 x`, and its least-norm solution (block-diagonal `A`) decouples into the arms'
//! own least-norm solutions. With held grasps the per-arm form's twists are `L^-1 x` (the rigid
//! transport of `V_o`, zero relative twist), so with unit weights, no damping and feasible
//! tasks the joint form's rates are the per-arm form's pseudoinverse rates. They differ where
//! the arms cannot both do their share (a singular arm: the joint form lets the other arms take
//! over the absolute motion, keeping the grasp) and in how grasp errors are corrected (here on
//! the relative pose, there on each arm's pose against the estimated object).
//!
//! # Diagnostics
//!
//! Every arm's joint command carries the diagnostics of the stacked solve (the same in every
//! arm, except its weights):
//! - `sigma_min`: the smallest singular value of the two levels' weighted Jacobians,
//!   `J_R W^1/2` (level 1) and the projected `J_A W^1/2 P` (level 2, `P` the orthogonal
//!   projector onto the null space of `J_R W^1/2`); the stacked Jacobian is singular exactly
//!   when one of them is. `condition`: the larger of the two levels' condition numbers. Both
//!   are the square roots of the extreme eigenvalues of `M_R` and `M_A`: exact with
//!   [`Diagnostics::Exact`] (`rst_resolve::eigen6::extreme_eigenvalues` for a 6 x 6 matrix,
//!   cyclic Jacobi rotations for a larger `M_R`; for `M_A` without damping, its
//!   eigen-decomposition). With [`Diagnostics::Cheap`], for a level where one shifted
//!   factorisation (`M - s I`, `s` the largest-eigenvalue bound over
//!   `CONDITION_WARNING^2`) proves its condition number below [`CONDITION_WARNING`], they
//!   are the square roots of the extreme pivots of its `L D L^T` factorisation (`sigma_min`
//!   an upper bound, `sigma_max` and the condition number lower bounds), else exact. The
//!   joint rates and the reason flags are the same either way.
//! - `manipulability`: `sqrt(det(S W S^T))` of the stacked weighted Jacobian
//!   (`= sqrt(det M_R det M_A)`; with unit weights, Yoshikawa's measure of the stacked task).
//! - `residual`: `|S qd - x|` over the stacked rows (relative, then absolute), after the rate
//!   scaling. `rate_scale`, `damping` (`lambda`), `weights` (the arm's diagonal of `A`),
//!   `at_stop` (all false: the joint form does not model the stops).
//! - `reasons`: `damped` (`lambda > 0`), `rate_limited`, `near_singular` (`condition` above
//!   [`CONDITION_WARNING`]), `residual` (the relative residual of the solve, before rate
//!   scaling, above [`RESIDUAL_TOLERANCE`], or `M_R` regularised), `non_finite_input` (a
//!   non-finite target or Jacobian: every arm gets zero rates).
//!
//! # Allocation
//!
//! [`CooperativeJoint::new`] sizes every buffer; a step then allocates nothing (hand-written
//! loops instead of nalgebra's dynamic products, which allocate; an in-place Cholesky
//! factorisation and Jacobi iteration for `M_R`; fixed-size 6 x 6 algebra for `M_A`:
//! `rst_resolve`'s `Chol6` and `eigen6`, nalgebra's `SymmetricEigen`). The
//! relative Jacobians cost `O(N (N - 1) n)`, `M_R` and `C` `O(N^2 n)`, the factorisation
//! `O(N^3)`: dense dynamic storage serves every size up to [`MAX_ARMS`] arms.
//!
//! References: B. Siciliano and J.-J. E. Slotine, "A general framework for managing multiple
//! tasks in highly redundant robotic systems", Proc. ICAR 1991; P. Chiacchio, S. Chiaverini and
//! B. Siciliano, "Direct and inverse kinematics for coordinated motion tasks of a
//! two-manipulator system", ASME J. Dyn. Sys. Meas. Control 118(4), 1996; S. Chiaverini,
//! "Singularity-robust task-priority redundancy resolution for real-time kinematic control of
//! robot manipulators", IEEE Trans. Robotics and Automation 13(3), 1997.

use crate::coordinator::{CoordinatedArm, Grasped, Params};
use crate::space::CooperativeSpace;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Matrix6, Matrix6xX, SymmetricEigen, Vector6};
use rst_core::{
    CommandSource, CoordinatedInputs, CoordinatedJointOutputs, Diagnostics, JointCoordinator,
    Module, ModuleError, Reasons, TaskCommand, TaskMask, Tick, Twist,
};
use rst_kinematics::pose_error;
use rst_resolve::eigen6::extreme_eigenvalues;
use rst_resolve::shared::{non_finite_command, scale_to_rate_limits, MAX_TWIST};
use rst_resolve::solver::Chol6;
use serde::{Deserialize, Serialize};

/// The most arms a [`CooperativeJoint`] coordinates (the per-cycle list of their Jacobians
/// lives on the stack).
pub const MAX_ARMS: usize = 16;

/// Condition number of a level's weighted Jacobian above which the cycle is flagged
/// `near_singular` (dimensionless; the resolvers' default warning).
pub const CONDITION_WARNING: f64 = 100.0;

/// Residual of the stacked solve relative to the stacked target, `|S qd - x| / |x|`, above which
/// the cycle is flagged `residual` (dimensionless). The damping's own residual at the default
/// factor is about `lambda^2 / sigma^2`, below `1e-4` wherever the levels' singular values are
/// above 0.1.
pub const RESIDUAL_TOLERANCE: f64 = 1e-3;

/// Eigenvalues of `M_A` at or below this fraction of its largest are directions the relative
/// task leaves no joint motion for (singular values below `1e-6` of the largest: the rounding
/// of the Schur complement `M_A` is about `1e-16` of its largest eigenvalue).
const EIGEN_RTOL: f64 = 1e-12;

/// The solve of the joint form, beside the per-arm form's [`Params`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct JointParams {
    /// Damped least squares factor `lambda` of both levels, >= 0 (units of the weighted
    /// Jacobians: m/rad on linear rows, 1 on angular rows; 0 = the exact law); default 1e-3.
    pub damping: f64,
    /// Whitney's weights: per arm (in the arms' order), per joint (base to tip), each finite
    /// and > 0, the diagonal of `A` in the minimised norm `qd^T A qd` (dimensionless; only
    /// their ratios matter without damping); default `None`, unity.
    pub weights: Option<Vec<Vec<f64>>>,
}

impl Default for JointParams {
    fn default() -> Self {
        Self {
            damping: 1e-3,
            weights: None,
        }
    }
}

impl JointParams {
    /// Check the values that do not depend on the arms (the number of weights is checked by
    /// [`CooperativeJoint::new`]); the error names the first bad field.
    pub fn validate(&self) -> Result<(), ModuleError> {
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(ModuleError::InvalidParam {
                field: "damping".into(),
                reason: format!(
                    "must be finite and >= 0, got {}",
                    rst_core::fmt::short(self.damping)
                ),
            });
        }
        for (i, arm) in self.weights.iter().flatten().enumerate() {
            for (j, w) in arm.iter().enumerate() {
                if !(w.is_finite() && *w > 0.0) {
                    return Err(ModuleError::InvalidParam {
                        field: format!("weights[{i}][{j}]"),
                        reason: format!("must be finite and > 0, got {}", rst_core::fmt::short(*w)),
                    });
                }
            }
        }
        Ok(())
    }
}

/// The dot product of two slices of one length, in index order.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `y += a x` over two slices of one length.
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

/// The Cholesky factorisation `L L^T = src + shift I` of the symmetric `src` (its lower
/// triangle read), by rows; its transpose `U = L^T` goes to the upper triangle of `u`, so that
/// every inner product runs down contiguous columns. False unless every pivot is positive and
/// finite.
fn cholesky(src: &DMatrix<f64>, shift: f64, u: &mut DMatrix<f64>) -> bool {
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
fn cholesky_solve(u: &DMatrix<f64>, b: &mut [f64]) {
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
fn jacobi_extremes(a: &mut DMatrix<f64>) -> (f64, f64) {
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
fn eigen_upper_bound(m: usize, at: impl Fn(usize, usize) -> f64) -> f64 {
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
fn proof_shift(u: f64) -> f64 {
    u / (CONDITION_WARNING * CONDITION_WARNING) * (1.0 + 1e-8) + 1e-12 * u
}

/// `(sigma_min, sigma_max, condition)` of singular values `sqrt(lo)`, `sqrt(hi)`.
fn singular(lo: f64, hi: f64) -> (f64, f64, f64) {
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
struct Solved {
    sigma_min: f64,
    condition: f64,
    manipulability: f64,
    /// `M_R` had to be regularised, or the solve gave a non-finite result (then `qd = 0`).
    regularised: bool,
}

/// The stacked task and the buffers of its solve, for `m = 6 (N - 1)` relative rows and `n`
/// joints.
#[derive(Clone, Debug)]
struct Stacked {
    /// `J_R`, `m x n`.
    j_rel: DMatrix<f64>,
    /// `x_R`, `m`.
    x_rel: DVector<f64>,
    /// `J_A`, `6 x n`.
    j_abs: DMatrix<f64>,
    /// `x_A`.
    x_abs: Vector6<f64>,
    /// The diagonal of `W = A^-1`, `n`.
    inv_w: Vec<f64>,
    /// `M_R`, `m x m` (both triangles).
    m_rel: DMatrix<f64>,
    /// Cholesky factor of `M_R` (regularised if need be), `L^T` in the upper triangle.
    l_exact: DMatrix<f64>,
    /// Cholesky factor of `M_R + lambda^2 I`, `L^T` in the upper triangle.
    l_damped: DMatrix<f64>,
    /// Scratch `m x m`: the Jacobi iteration, the shifted factorisation of the cheap proof.
    scratch: DMatrix<f64>,
    /// `C = J_R W J_A^T`, `m x 6`.
    c: DMatrix<f64>,
    /// `Z = M_R^-1 C`, `m x 6`.
    z: DMatrix<f64>,
    /// Level 1's `(M_R + lambda^2 I)^-1 x_R`, then `Z b`, then the relative residual, `m`.
    a: DVector<f64>,
}

impl Stacked {
    fn new(m: usize, n: usize) -> Self {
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
    fn solve(&mut self, lambda: f64, exact: bool, qd: &mut DVector<f64>) -> Solved {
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
    fn residual(&mut self, qd: &DVector<f64>) -> f64 {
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
    fn target_norm(&self) -> f64 {
        (self.x_rel.norm_squared() + self.x_abs.norm_squared()).sqrt()
    }

    /// The largest target component, in absolute value.
    fn target_max(&self) -> f64 {
        self.x_rel.amax().max(self.x_abs.amax())
    }
}

/// Arms holding one rigid object, their stacked task resolved over all their joints at once:
/// see the module documentation.
pub struct CooperativeJoint {
    held: Grasped,
    joint: JointParams,
    diagnostics: Diagnostics,
    /// First column of each arm in the stacked Jacobians.
    first: Vec<usize>,
    /// `R_i`, the rotation of each arm's `world_from_base`.
    base_rotation: Vec<Matrix3<f64>>,
    /// The diagonal of `A`, stacked.
    weights: Vec<f64>,
    /// Joint rate limits \[rad/s\], stacked.
    limits: Vec<f64>,
    /// Each arm's POR Jacobian in `world`, this cycle.
    jac_world: Vec<Matrix6xX<f64>>,
    /// Placeholder for the unused entries of the per-cycle list of Jacobians.
    no_jacobian: Matrix6xX<f64>,
    /// One relative Jacobian, `6 x n`.
    j_rel_one: DMatrix<f64>,
    stacked: Stacked,
    /// The stacked joint rates \[rad/s\].
    qd: DVector<f64>,
}

impl std::fmt::Debug for CooperativeJoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CooperativeJoint")
            .field("arms", &self.held.arms)
            .field("params", &self.held.params)
            .field("joint", &self.joint)
            .field("object_source", &self.held.object_source_kind())
            .finish()
    }
}

impl CooperativeJoint {
    /// A joint coordinator of `arms` (at least two, at most [`MAX_ARMS`]) holding one object,
    /// commanded by `object_source` (a command source of no joints whose `base` is `world`),
    /// with the gains and bounds of `params` (as [`Cooperative`](crate::Cooperative)) and the
    /// solve of `joint`. `rate_limits_rad_s[i]` are arm i's joint rate limits \[rad/s\], base to
    /// tip, each > 0 (infinite: none), from its model (`rst_resolve::shared::rate_limits`).
    /// Validates `params`, `joint`, and the lengths of the weights and the limits.
    pub fn new(
        arms: Vec<CoordinatedArm>,
        rate_limits_rad_s: Vec<Vec<f64>>,
        object_source: Box<dyn CommandSource>,
        params: &Params,
        joint: &JointParams,
    ) -> Result<Self, ModuleError> {
        joint.validate()?;
        let invalid = |field: String, reason: String| ModuleError::InvalidParam { field, reason };
        if arms.len() > MAX_ARMS {
            return Err(invalid(
                "arms".into(),
                format!(
                    "the joint form coordinates at most {MAX_ARMS} arms, got {}",
                    arms.len()
                ),
            ));
        }
        let held = Grasped::new(arms, object_source, params)?;
        let arms = &held.arms;
        let lists = [
            ("rate_limits_rad_s", Some(&rate_limits_rad_s)),
            ("weights", joint.weights.as_ref()),
        ];
        for (field, list) in lists {
            let Some(list) = list else { continue };
            if list.len() != arms.len() {
                return Err(invalid(
                    field.into(),
                    format!("one list per arm: {} arms, got {}", arms.len(), list.len()),
                ));
            }
            for (i, (values, arm)) in list.iter().zip(arms).enumerate() {
                if values.len() != arm.dof {
                    return Err(invalid(
                        format!("{field}[{i}]"),
                        format!(
                            "arm `{}` has {} joints, got {} values",
                            arm.id,
                            arm.dof,
                            values.len()
                        ),
                    ));
                }
            }
        }
        for (i, values) in rate_limits_rad_s.iter().enumerate() {
            for (j, v) in values.iter().enumerate() {
                if v.is_nan() || *v <= 0.0 {
                    return Err(invalid(
                        format!("rate_limits_rad_s[{i}][{j}]"),
                        format!("must be > 0, got {}", rst_core::fmt::short(*v)),
                    ));
                }
            }
        }
        let mut first = Vec::with_capacity(arms.len());
        let mut n = 0;
        for arm in arms {
            first.push(n);
            n += arm.dof;
        }
        let weights: Vec<f64> = match &joint.weights {
            Some(w) => w.iter().flatten().copied().collect(),
            None => vec![1.0; n],
        };
        let mut stacked = Stacked::new(6 * (arms.len() - 1), n);
        for (w, a) in stacked.inv_w.iter_mut().zip(&weights) {
            *w = 1.0 / a;
        }
        Ok(Self {
            first,
            base_rotation: arms
                .iter()
                .map(|a| a.world_from_base.rotation.to_rotation_matrix().into_inner())
                .collect(),
            weights,
            limits: rate_limits_rad_s.into_iter().flatten().collect(),
            jac_world: arms.iter().map(|a| Matrix6xX::zeros(a.dof)).collect(),
            no_jacobian: Matrix6xX::zeros(0),
            j_rel_one: DMatrix::zeros(6, n),
            stacked,
            qd: DVector::zeros(n),
            joint: joint.clone(),
            diagnostics: Diagnostics::default(),
            held,
        })
    }

    /// The cooperative task space of the arms.
    pub fn space(&self) -> &CooperativeSpace {
        &self.held.space
    }

    /// The gains and bounds.
    pub fn params(&self) -> &Params {
        &self.held.params
    }

    /// The solve's parameters.
    pub fn joint_params(&self) -> &JointParams {
        &self.joint
    }

    /// The sensed POR poses in `world` of the last step.
    pub fn por_in_world(&self) -> &[Isometry3<f64>] {
        &self.held.por
    }

    /// Fill the stacked Jacobians and targets from the sensed kinematics and the object's
    /// twist; false when one is not finite.
    fn stack(
        &mut self,
        kind: &'static str,
        input: &dyn CoordinatedInputs,
        object: &TaskCommand,
    ) -> Result<bool, ModuleError> {
        let arms = self.held.arms.len();
        for i in 0..arms {
            let jac = &input.kinematics(i).jac_por_in_base;
            let rot = &self.base_rotation[i];
            let out = &mut self.jac_world[i];
            for c in 0..jac.ncols() {
                for r in 0..3 {
                    let (mut v, mut w) = (0.0, 0.0);
                    for k in 0..3 {
                        v += rot[(r, k)] * jac[(k, c)];
                        w += rot[(r, k)] * jac[(k + 3, c)];
                    }
                    out[(r, c)] = v;
                    out[(r + 3, c)] = w;
                }
            }
        }
        let failed = |e: crate::space::SpaceError| ModuleError::Failed {
            kind,
            message: e.to_string(),
        };
        let mut refs = [&self.no_jacobian; MAX_ARMS];
        for (r, j) in refs.iter_mut().zip(&self.jac_world) {
            *r = j;
        }
        let refs = &refs[..arms];
        let stacked = &mut self.stacked;
        self.held
            .space
            .absolute_jacobian(&self.held.por, refs, &mut stacked.j_abs)
            .map_err(failed)?;
        let (kp, kr) = (
            self.held.params.position_gain_per_s,
            self.held.params.attitude_gain_per_s,
        );
        for i in 1..arms {
            self.held
                .space
                .relative_jacobian(&self.held.por, refs, i, &mut self.j_rel_one)
                .map_err(failed)?;
            let row = 6 * (i - 1);
            for c in 0..self.j_rel_one.ncols() {
                for r in 0..6 {
                    stacked.j_rel[(row + r, c)] = self.j_rel_one[(r, c)];
                }
            }
            let space = &self.held.space;
            let e = pose_error(
                &space.held_relative(i),
                &space.relative_pose(&self.held.por, i),
            );
            for r in 0..6 {
                stacked.x_rel[row + r] = e[r] * if r < 3 { kp } else { kr };
            }
        }
        stacked.x_abs = object.twist_por_in_base;
        let finite = stacked.x_abs.iter().all(|v| v.is_finite())
            && stacked.x_rel.iter().all(|v| v.is_finite())
            && stacked.j_abs.iter().all(|v| v.is_finite())
            && stacked.j_rel.iter().all(|v| v.is_finite());
        Ok(finite)
    }
}

impl Module for CooperativeJoint {
    fn kind(&self) -> &'static str {
        "cooperative_joint"
    }

    fn start(&mut self, tick: &Tick) -> Result<(), ModuleError> {
        self.held.start(tick)
    }

    fn stop(&mut self) -> Result<(), ModuleError> {
        self.held.stop()
    }
}

impl JointCoordinator for CooperativeJoint {
    fn arms(&self) -> usize {
        self.held.arms.len()
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.diagnostics = diagnostics;
    }

    fn step(
        &mut self,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
        object: &mut TaskCommand,
        out: &mut dyn CoordinatedJointOutputs,
    ) -> Result<(), ModuleError> {
        let kind = self.kind();
        self.held.sense(kind, input, out.arms())?;
        for (i, arm) in self.held.arms.iter().enumerate() {
            let jc = out.joint_command(i);
            for got in [
                jc.qd.len(),
                jc.diagnostics.weights.len(),
                jc.diagnostics.at_stop.len(),
            ] {
                if got != arm.dof {
                    return Err(ModuleError::DofMismatch {
                        expected: arm.dof,
                        got,
                    });
                }
            }
        }
        self.held.check_bound(kind, tick, input)?;
        self.held.command_object(tick, object)?;

        if !self.stack(kind, input, object)? {
            for i in 0..self.held.arms.len() {
                non_finite_command(out.joint_command(i));
                let cmd = out.command(i);
                cmd.twist_por_in_base = Twist::zeros();
                self.held.share(i, object, cmd);
            }
            return Ok(());
        }
        let largest = self.stacked.target_max();
        if largest > MAX_TWIST {
            let scale = MAX_TWIST / largest;
            self.stacked.x_rel *= scale;
            self.stacked.x_abs *= scale;
        }
        let lambda = self.joint.damping;
        let solved =
            self.stacked
                .solve(lambda, self.diagnostics == Diagnostics::Exact, &mut self.qd);
        let mut reasons = Reasons::NONE;
        let solve_residual = self.stacked.residual(&self.qd);
        if solve_residual > RESIDUAL_TOLERANCE * self.stacked.target_norm() || solved.regularised {
            reasons.insert(Reasons::RESIDUAL);
        }
        if lambda > 0.0 {
            reasons.insert(Reasons::DAMPED);
        }
        if solved.condition > CONDITION_WARNING {
            reasons.insert(Reasons::NEAR_SINGULAR);
        }
        let rate_scale = scale_to_rate_limits(&mut self.qd, &self.limits);
        let residual = if rate_scale < 1.0 {
            reasons.insert(Reasons::RATE_LIMITED);
            self.stacked.residual(&self.qd)
        } else {
            solve_residual
        };

        for (i, arm) in self.held.arms.iter().enumerate() {
            let qd = self.qd.rows(self.first[i], arm.dof);
            let jc = out.joint_command(i);
            jc.qd.copy_from(&qd);
            let d = &mut jc.diagnostics;
            d.reset();
            d.sigma_min = solved.sigma_min;
            d.condition = solved.condition;
            d.manipulability = solved.manipulability;
            d.residual = residual;
            d.rate_scale = rate_scale;
            d.damping = lambda;
            for (w, a) in d
                .weights
                .iter_mut()
                .zip(&self.weights[self.first[i]..self.first[i] + arm.dof])
            {
                *w = *a;
            }
            d.reasons = reasons;
            let jac = &input.kinematics(i).jac_por_in_base;
            let cmd = out.command(i);
            for r in 0..6 {
                let mut s = 0.0;
                for j in 0..arm.dof {
                    s += jac[(r, j)] * qd[j];
                }
                cmd.twist_por_in_base[r] = s;
            }
            self.held.share(i, object, cmd);
        }
        Ok(())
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

    /// Bad joint parameters are refused, naming the field.
    #[test]
    fn joint_params_are_validated() {
        assert!(JointParams::default().validate().is_ok());
        for (p, field) in [
            (
                JointParams {
                    damping: -1.0,
                    ..JointParams::default()
                },
                "damping",
            ),
            (
                JointParams {
                    weights: Some(vec![vec![1.0, 2.0], vec![1.0, 0.0]]),
                    ..JointParams::default()
                },
                "weights[1][1]",
            ),
        ] {
            match p.validate() {
                Err(ModuleError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}

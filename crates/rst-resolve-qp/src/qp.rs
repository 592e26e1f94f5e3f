//! The bounded problem and its solve by clarabel: the largest task scale, then the weighted
//! least-norm rates at that scale, then an exact finish on the active set.
//!
//! This path allocates: clarabel builds its matrices, its KKT system and its factorisation on
//! every solve (its `DefaultSolver` has no way to update the data of a problem in place with a
//! changing constraint matrix). [`crate::Qp`] calls it only when Whitney's solution leaves
//! the bounds.

// index loops over the parallel per-joint arrays (bounds, rows, rates) read clearer
#![allow(clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DVector, Matrix6xX, Vector6};
use rst_core::{Diagnostics, TaskMask};
use rst_kinematics::Joint;
use rst_resolve::solver::{task_residual, SolveInput};
use rst_resolve::{Damping, WeightedSolver};

/// The per-joint rate bounds `lo <= qd <= hi` [rad/s] of one cycle, base to tip; always
/// `lo_i <= 0 <= hi_i` (standing still is always allowed), entries may be infinite.
///
/// `hi_i = min(rate_i, max(0, (high_i - margin - q_i) / dt))` and
/// `lo_i = max(-rate_i, min(0, (low_i + margin - q_i) / dt))`: the model's rate limit, and the
/// rate that would carry the joint to its stop less `margin` in one period `dt` (a joint
/// already within the margin may stay or move out, never further in).
#[allow(clippy::too_many_arguments)] // the bound of each input is documented above
pub fn bounds(
    joints: &[Joint],
    q: &DVector<f64>,
    dt_s: f64,
    margin_rad: f64,
    limit_rates: bool,
    limit_positions: bool,
    lo: &mut [f64],
    hi: &mut [f64],
) {
    let positions = limit_positions && dt_s.is_finite() && dt_s > 0.0;
    for (i, j) in joints.iter().enumerate() {
        let mut l = f64::NEG_INFINITY;
        let mut h = f64::INFINITY;
        if limit_rates && j.rate_limit_rad_s.is_finite() {
            l = -j.rate_limit_rad_s;
            h = j.rate_limit_rad_s;
        }
        if positions {
            if j.high_rad.is_finite() {
                h = h.min(((j.high_rad - margin_rad - q[i]) / dt_s).max(0.0));
            }
            if j.low_rad.is_finite() {
                l = l.max(((j.low_rad + margin_rad - q[i]) / dt_s).min(0.0));
            }
        }
        lo[i] = l;
        hi[i] = h;
    }
}

/// True when every `lo_i <= qd_i <= hi_i` (exactly).
pub fn within(qd: &DVector<f64>, lo: &[f64], hi: &[f64]) -> bool {
    qd.iter()
        .zip(lo.iter().zip(hi))
        .all(|(v, (l, h))| *l <= *v && *v <= *h)
}

/// The bounded problem of one cycle: maximise `alpha in [0, 1]` subject to
/// `J_r qd = alpha x_dot_r` (the rows `r` of `mask`) and `lo <= qd <= hi`; then, at that
/// `alpha`, minimise `qd^T A qd / 2` under the same constraints.
#[derive(Clone, Copy, Debug)]
pub struct BoundedProblem<'a> {
    /// Jacobian of the POR in `base`, 6 x dof, linear rows first.
    pub jac: &'a Matrix6xX<f64>,
    /// The task rows to meet.
    pub mask: TaskMask,
    /// Commanded twist `[v; omega]` in `base` \[m/s, rad/s\] (finite).
    pub xdot: &'a Vector6<f64>,
    /// The diagonal of `A`, dof entries, each finite and > 0.
    pub weights: &'a [f64],
    /// Lower rate bounds [rad/s], each <= 0 (may be -inf).
    pub lo: &'a [f64],
    /// Upper rate bounds [rad/s], each >= 0 (may be +inf).
    pub hi: &'a [f64],
}

/// What [`solve_bounded`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundedSolution {
    /// The task scale reached, in `[0, 1]`: `J_r qd = alpha x_dot_r`.
    pub alpha: f64,
    /// Both solves converged (clarabel's `Solved` or `AlmostSolved`); when false, `qd = 0` and
    /// `alpha = 0`.
    pub solved: bool,
    /// The result was finished exactly on the active set (`J_r qd = alpha x_dot_r` to
    /// rounding, the bounding joints exactly on their bounds); when false it is clarabel's
    /// solution clipped to the bounds.
    pub polished: bool,
}

/// Relative amount by which the second stage backs off the first stage's `alpha`, so that
/// its equality constraints stay strictly feasible; the exact finish recovers it.
pub const ALPHA_BACKOFF: f64 = 1e-6;

/// clarabel's feasibility and gap tolerances (its defaults, stated here for the tests).
pub const SOLVER_TOLERANCE: f64 = 1e-8;

/// Solve `problem` into `qd` [rad/s] (dof entries). Allocates (clarabel's matrices and
/// workspace). Never returns non-finite rates: on a failure `qd = 0`, `alpha = 0`.
pub fn solve_bounded(problem: &BoundedProblem<'_>, qd: &mut DVector<f64>) -> BoundedSolution {
    let failed = |qd: &mut DVector<f64>| {
        qd.fill(0.0);
        BoundedSolution {
            alpha: 0.0,
            solved: false,
            polished: false,
        }
    };
    let n = problem.jac.ncols();
    let rows: Vec<usize> = (0..6).filter(|k| problem.mask.is_active(*k)).collect();
    let v_norm = rows
        .iter()
        .map(|k| problem.xdot[*k].powi(2))
        .sum::<f64>()
        .sqrt();
    if rows.is_empty() || v_norm == 0.0 {
        qd.fill(0.0);
        return BoundedSolution {
            alpha: 1.0,
            solved: true,
            polished: true,
        };
    }
    // Scale the task so that its least-norm rates are at the scale of the bounds (a twist of
    // 1e100 would otherwise ask for a task scale of 1e-100): x_dot' = s x_dot, alpha = s alpha'.
    let mut whitney = DVector::zeros(n);
    let unity = vec![1.0; n];
    let mut solver = WeightedSolver::new(n);
    let base = SolveInput {
        jac: problem.jac,
        inv_weights: &unity,
        unity: true,
        xdot: problem.xdot,
        mask: problem.mask,
        damping: Damping {
            threshold: 0.04,
            max: 0.04,
        },
        condition_warning: 100.0,
        diagnostics: Diagnostics::Cheap,
    };
    solver.solve(&base, &mut whitney);
    let mut excess = 0.0_f64;
    for i in 0..n {
        let size = finite_size(problem.lo[i], problem.hi[i]);
        excess = excess.max(whitney[i].abs() / size);
    }
    let s = if excess.is_finite() && excess > 1.0 {
        1.0 / excess
    } else {
        1.0
    };
    let xdot_s: Vector6<f64> = problem.xdot * s;
    // alpha' <= 1 / s, capped where a bound that far out only hurts the solver's tolerances
    let cap = (1.0 / s).min(1e3);

    // Rows: [equality rows][upper bounds][lower bounds][alpha' <= cap][-alpha' <= 0].
    let m_eq = rows.len();
    let mut hi_row = vec![None; n];
    let mut lo_row = vec![None; n];
    let mut next = m_eq;
    for i in 0..n {
        if problem.hi[i].is_finite() {
            hi_row[i] = Some(next);
            next += 1;
        }
    }
    for i in 0..n {
        if problem.lo[i].is_finite() {
            lo_row[i] = Some(next);
            next += 1;
        }
    }
    let alpha_rows = next;
    let m = next + 2;
    let mut b = vec![0.0; m];
    for i in 0..n {
        if let Some(r) = hi_row[i] {
            b[r] = problem.hi[i];
        }
        if let Some(r) = lo_row[i] {
            b[r] = -problem.lo[i];
        }
    }
    b[alpha_rows] = cap;

    // Stage 1: max alpha' (a linear program with a tiny A-weighted regulariser, which makes
    // the optimum unique where bounds are missing).
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    let push_qd_column = |i: usize, rowval: &mut Vec<usize>, nzval: &mut Vec<f64>| {
        for (r, k) in rows.iter().enumerate() {
            rowval.push(r);
            nzval.push(problem.jac[(*k, i)]);
        }
        if let Some(r) = hi_row[i] {
            rowval.push(r);
            nzval.push(1.0);
        }
        if let Some(r) = lo_row[i] {
            rowval.push(r);
            nzval.push(-1.0);
        }
    };
    for i in 0..n {
        push_qd_column(i, &mut rowval, &mut nzval);
        colptr.push(rowval.len());
    }
    for (r, k) in rows.iter().enumerate() {
        rowval.push(r);
        nzval.push(-xdot_s[*k]);
    }
    rowval.push(alpha_rows);
    nzval.push(1.0);
    rowval.push(alpha_rows + 1);
    nzval.push(-1.0);
    colptr.push(rowval.len());
    let a1 = CscMatrix::new(m, n + 1, colptr, rowval, nzval);
    let reg = 1e-9;
    let p1 = diagonal(
        n + 1,
        |i| if i < n { reg * problem.weights[i] } else { 0.0 },
    );
    let mut c1 = vec![0.0; n + 1];
    c1[n] = -1.0;
    let cones1 = [
        SupportedConeT::ZeroConeT(m_eq),
        SupportedConeT::NonnegativeConeT(m - m_eq),
    ];
    let Some(x1) = run(&p1, &c1, &a1, &b, &cones1) else {
        return failed(qd);
    };
    let alpha1 = x1[n].clamp(0.0, cap);

    // Stage 2: at alpha'_2 = alpha'_1 (1 - backoff), the A-weighted least-norm rates.
    let alpha2 = alpha1 * (1.0 - ALPHA_BACKOFF);
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for i in 0..n {
        push_qd_column(i, &mut rowval, &mut nzval);
        colptr.push(rowval.len());
    }
    let m2 = alpha_rows;
    let a2 = CscMatrix::new(m2, n, colptr, rowval, nzval);
    let mut b2 = b[..m2].to_vec();
    for (r, k) in rows.iter().enumerate() {
        b2[r] = alpha2 * xdot_s[*k];
    }
    let p2 = diagonal(n, |i| problem.weights[i]);
    let c2 = vec![0.0; n];
    let cones2 = [
        SupportedConeT::ZeroConeT(m_eq),
        SupportedConeT::NonnegativeConeT(m2 - m_eq),
    ];
    let Some(x2) = run(&p2, &c2, &a2, &b2, &cones2) else {
        return failed(qd);
    };
    for i in 0..n {
        qd[i] = x2[i];
    }

    // The exact finish: the joints on (or within tolerance of) a bound held there, the task
    // at scale alpha' solved by the others with Whitney's law (locked columns), then alpha'
    // raised as far as the bounds allow along that active set (a ratio test).
    let polished = polish(problem, &xdot_s, alpha2, cap, qd, &mut solver);
    let alpha = match polished {
        Some(a) => a,
        None => {
            for i in 0..n {
                qd[i] = x2[i].clamp(problem.lo[i], problem.hi[i]);
            }
            alpha2
        }
    };
    if !qd.iter().all(|v| v.is_finite()) {
        return failed(qd);
    }
    BoundedSolution {
        alpha: (alpha * s).clamp(0.0, 1.0),
        solved: true,
        polished: polished.is_some(),
    }
}

/// The exact finish of [`solve_bounded`] on `qd` (the second stage's rates at task scale
/// `alpha` of `xdot_s`); returns the raised scale, or `None` (and `qd` unchanged) when the
/// locked solve is singular or its result leaves the bounds.
fn polish(
    problem: &BoundedProblem<'_>,
    xdot_s: &Vector6<f64>,
    alpha: f64,
    cap: f64,
    qd: &mut DVector<f64>,
    solver: &mut WeightedSolver,
) -> Option<f64> {
    let n = qd.len();
    let (lo, hi) = (problem.lo, problem.hi);
    let tol = |b: f64| 1e-6 * (1.0 + b.abs());
    // held[i]: the bound joint i is held at
    let held: Vec<Option<f64>> = (0..n)
        .map(|i| {
            if hi[i].is_finite() && qd[i] >= hi[i] - tol(hi[i]) {
                Some(hi[i])
            } else if lo[i].is_finite() && qd[i] <= lo[i] + tol(lo[i]) {
                Some(lo[i])
            } else {
                None
            }
        })
        .collect();
    let inv_w: Vec<f64> = (0..n)
        .map(|i| {
            if held[i].is_some() {
                0.0
            } else {
                1.0 / problem.weights[i]
            }
        })
        .collect();
    // qd(a) = a u + c: u solves J_F u_F = x_dot, c solves J_F c_F = -J_H b_H, c_H = b_H
    let mut offset = Vector6::zeros();
    for (i, h) in held.iter().enumerate() {
        if let Some(b) = h {
            offset += problem.jac.column(i) * *b;
        }
    }
    let neg_offset = -offset;
    let input = SolveInput {
        jac: problem.jac,
        inv_weights: &inv_w,
        unity: false,
        xdot: xdot_s,
        mask: problem.mask,
        damping: Damping::NONE,
        condition_warning: 100.0,
        diagnostics: Diagnostics::Cheap,
    };
    let mut u = DVector::zeros(n);
    let ru = solver.solve(&input, &mut u);
    let mut c = DVector::zeros(n);
    let rc = solver.solve(
        &SolveInput {
            xdot: &neg_offset,
            ..input
        },
        &mut c,
    );
    if ru.regularised || rc.regularised {
        // fewer free joints than task rows: a vertex
        return vertex(problem, xdot_s, &held, &offset, cap, qd);
    }
    for (i, h) in held.iter().enumerate() {
        if let Some(b) = h {
            u[i] = 0.0;
            c[i] = *b;
        }
    }
    // the locked solve must meet the task (the free joints span it)
    let mut candidate = &u * alpha + &c;
    let target: Vector6<f64> = xdot_s * alpha;
    let scale = 1.0 + target.norm() + offset.norm();
    if task_residual(problem.jac, &candidate, &target, problem.mask) > 1e-9 * scale {
        // The free joints do not span the task: a vertex, where the free rates and alpha
        // together solve `J_F qd_F - alpha x_dot = -J_H b_H` (square when the free joints are
        // one fewer than the task rows).
        return vertex(problem, xdot_s, &held, &offset, cap, qd);
    }
    let slack = |v: f64, l: f64, h: f64| v >= l - tol(l) && v <= h + tol(h);
    if !(0..n).all(|i| slack(candidate[i], lo[i], hi[i])) {
        return None;
    }
    // ratio test: the largest a in [alpha, cap] with lo <= a u + c <= hi
    let mut a_max = cap;
    for i in 0..n {
        if held[i].is_some() {
            continue;
        }
        if u[i] > 0.0 && hi[i].is_finite() {
            a_max = a_max.min((hi[i] - c[i]) / u[i]);
        } else if u[i] < 0.0 && lo[i].is_finite() {
            a_max = a_max.min((lo[i] - c[i]) / u[i]);
        }
    }
    let a = a_max.max(alpha.min(a_max)).max(0.0);
    candidate = &u * a + &c;
    for i in 0..n {
        candidate[i] = candidate[i].clamp(lo[i], hi[i]);
    }
    qd.copy_from(&candidate);
    Some(a)
}

/// The vertex finish of [`polish`]: solve `[J_F, -x_dot] [qd_F; alpha] = -J_H b_H` on the
/// task rows by SVD; accept it when it is exact, within the bounds and near clarabel's `qd`.
fn vertex(
    problem: &BoundedProblem<'_>,
    xdot_s: &Vector6<f64>,
    held: &[Option<f64>],
    offset: &Vector6<f64>,
    cap: f64,
    qd: &mut DVector<f64>,
) -> Option<f64> {
    let n = qd.len();
    let rows: Vec<usize> = (0..6).filter(|k| problem.mask.is_active(*k)).collect();
    let free: Vec<usize> = (0..n).filter(|i| held[*i].is_none()).collect();
    let m = nalgebra::DMatrix::from_fn(rows.len(), free.len() + 1, |r, c| {
        if c < free.len() {
            problem.jac[(rows[r], free[c])]
        } else {
            -xdot_s[rows[r]]
        }
    });
    let rhs = nalgebra::DVector::from_fn(rows.len(), |r, _| -offset[rows[r]]);
    let x = m.svd(true, true).solve(&rhs, 1e-12).ok()?;
    let alpha = x[free.len()];
    if !(alpha.is_finite() && (0.0..=cap * (1.0 + 1e-9)).contains(&alpha)) {
        return None;
    }
    let mut candidate = DVector::zeros(n);
    for (i, h) in held.iter().enumerate() {
        if let Some(b) = h {
            candidate[i] = *b;
        }
    }
    for (c, i) in free.iter().enumerate() {
        candidate[*i] = x[c];
    }
    let target: Vector6<f64> = xdot_s * alpha;
    let scale = 1.0 + target.norm() + offset.norm();
    if task_residual(problem.jac, &candidate, &target, problem.mask) > 1e-9 * scale {
        return None;
    }
    let tol = |b: f64| 1e-6 * (1.0 + b.abs());
    for i in 0..n {
        let (l, h) = (problem.lo[i], problem.hi[i]);
        if !(candidate[i] >= l - tol(l) && candidate[i] <= h + tol(h))
            || (candidate[i] - qd[i]).abs() > 1e-4 * (1.0 + qd[i].abs())
        {
            return None;
        }
        candidate[i] = candidate[i].clamp(l, h);
    }
    qd.copy_from(&candidate);
    Some(alpha.min(cap))
}

/// The width scale of a bound pair (finite, > 0): the larger finite magnitude, 1 if none.
fn finite_size(lo: f64, hi: f64) -> f64 {
    let mut size = 0.0_f64;
    for b in [lo, hi] {
        if b.is_finite() {
            size = size.max(b.abs());
        }
    }
    if size > 0.0 {
        size
    } else if lo.is_finite() && hi.is_finite() {
        // both bounds 0: any motion of this joint exceeds them
        f64::MIN_POSITIVE.sqrt()
    } else {
        1.0
    }
}

fn diagonal(n: usize, value: impl Fn(usize) -> f64) -> CscMatrix<f64> {
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for i in 0..n {
        let v = value(i);
        if v != 0.0 {
            rowval.push(i);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

fn run(
    p: &CscMatrix<f64>,
    c: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Option<Vec<f64>> {
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: SOLVER_TOLERANCE,
        tol_gap_rel: SOLVER_TOLERANCE,
        tol_feas: SOLVER_TOLERANCE,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(p, c, a, b, cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        _ => return None,
    }
    let x = solver.solution.x.clone();
    x.iter().all(|v| v.is_finite()).then_some(x)
}

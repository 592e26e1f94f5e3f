#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

use nalgebra::{DVector, Matrix6, Vector6};
use rst_kinematics::{ArmModel, Kinematics, KinematicsError};
use rst_resolve::solver::Chol6;

/// Why a [`WeightedCycle`] produced no joint rates.
#[derive(Debug)]
pub enum CycleError {
    /// The joint vector was rejected by the kinematics (wrong length, not finite).
    Kinematics(KinematicsError),
    /// `J A^-1 J^T` is not numerically positive definite (a singular pose): the plain law has
    /// no solution. The resolvers damp or regularise here; this reference path reports it.
    NotPositiveDefinite,
    /// `inv_weights` does not have one entry per joint.
    Weights {
        /// Joints of the arm.
        expected: usize,
        /// Entries given.
        got: usize,
    },
}

impl std::fmt::Display for CycleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CycleError::Kinematics(e) => write!(f, "kinematics: {e}"),
            CycleError::NotPositiveDefinite => {
                write!(f, "J A^-1 J^T is not positive definite (singular pose)")
            }
            CycleError::Weights { expected, got } => {
                write!(f, "{got} inverse weights for {expected} joints")
            }
        }
    }
}

impl std::error::Error for CycleError {}

/// The work of the reference figures, with rst's own pieces: forward kinematics and the
/// 6 x n POR Jacobian ([`rst_kinematics::Kinematics::update`]), then Whitney's weighted
/// least-norm solve `qd = A^-1 J^T (J A^-1 J^T)^-1 x_dot` (the paper's Eq. 8) by forming the
/// 6 x 6 `J A^-1 J^T` and factoring it with the resolver's fixed-size Cholesky
/// ([`rst_resolve::solver::Chol6`]). It is the resolver's cycle without what the resolver adds
/// around the solve (weights, exact singular values, damping, refinement, rate scaling, stop
/// checks, diagnostics), and the same work the `k` and Pinocchio figures measure.
///
/// Allocation-free after [`WeightedCycle::new`].
#[derive(Clone, Debug)]
pub struct WeightedCycle {
    kin: Kinematics,
    qd: DVector<f64>,
}

impl WeightedCycle {
    /// Buffers for `arm`.
    pub fn new(arm: &ArmModel) -> Self {
        Self {
            kin: Kinematics::new(arm),
            qd: DVector::zeros(arm.dof()),
        }
    }

    /// FK, Jacobian and joint rates at `q` \[rad\] for the POR twist `xdot` `[v; omega]` in
    /// `base` [m/s, rad/s], with `inv_weights` the diagonal of `A^-1` (each > 0).
    pub fn run(
        &mut self,
        arm: &ArmModel,
        q: &[f64],
        inv_weights: &[f64],
        xdot: &Vector6<f64>,
    ) -> Result<(), CycleError> {
        if inv_weights.len() != arm.dof() {
            return Err(CycleError::Weights {
                expected: arm.dof(),
                got: inv_weights.len(),
            });
        }
        self.kin.update(arm, q).map_err(CycleError::Kinematics)?;
        let jac = self.kin.jacobian();
        // M = J A^-1 J^T, lower triangle (all Chol6 reads).
        let mut m = Matrix6::<f64>::zeros();
        for (col, w) in jac.column_iter().zip(inv_weights) {
            for b in 0..6 {
                let wc = w * col[b];
                for a in b..6 {
                    m[(a, b)] += col[a] * wc;
                }
            }
        }
        let mut y = *xdot;
        Chol6::factor_solve(&m, &mut y).ok_or(CycleError::NotPositiveDefinite)?;
        for ((v, col), w) in self.qd.iter_mut().zip(jac.column_iter()).zip(inv_weights) {
            *v = w * col.dot(&y);
        }
        Ok(())
    }

    /// The kinematics of the last run (POR pose, joint frames, Jacobian).
    pub fn kinematics(&self) -> &Kinematics {
        &self.kin
    }

    /// The joint rates of the last run \[rad/s\].
    pub fn qd(&self) -> &DVector<f64> {
        &self.qd
    }
}

/// The arms of the figures: the K-1607 and the generated R-P-R-P... chains of 7, 14, 30 and
/// 100 joints (`scenarios/arms/`), by name.
pub fn arms() -> Vec<(&'static str, ArmModel)> {
    let mut v = vec![("k1607", rst_testkit::k1607())];
    for (name, n) in [
        ("chain7", 7),
        ("chain14", 14),
        ("chain30", 30),
        ("chain100", 100),
    ] {
        v.push((name, rst_testkit::chain(n)));
    }
    v
}

/// `count` poses of `arm`, uniform within its stops (the resolver benches' sample, seed 7).
pub fn poses(arm: &ArmModel, count: usize) -> Vec<Vec<f64>> {
    rst_testkit::resolver_suite::sample_poses(arm, count, 7)
        .into_iter()
        .map(|q| q.as_slice().to_vec())
        .collect()
}

/// The inverse weights of the figures: `1 / (1 + i / n)` for joint `i` of `n` (not all equal,
/// so the weighting is exercised; the heaviest joint weighs twice the lightest).
pub fn inv_weights(dof: usize) -> Vec<f64> {
    (0..dof)
        .map(|i| 1.0 / (1.0 + i as f64 / dof as f64))
        .collect()
}

/// The commanded POR twist of the figures, `[v; omega]` [m/s, rad/s].
pub fn xdot() -> Vector6<f64> {
    Vector6::new(0.02, -0.01, 0.015, 0.02, 0.01, -0.02)
}

/// Least-squares fit of `t = c n^p` on a log-log scale to `(n, t)` points: `(p, c)`.
/// `None` with fewer than two distinct `n` or a non-positive value.
pub fn fit_power_law(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    if points.iter().any(|(n, t)| !(*n > 0.0 && *t > 0.0)) {
        return None;
    }
    let k = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(sx, sy), (n, t)| (sx + n.ln(), sy + t.ln()));
    let (mx, my) = (sx / k, sy / k);
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (n, t) in points {
        let dx = n.ln() - mx;
        sxx += dx * dx;
        sxy += dx * (t.ln() - my);
    }
    if sxx == 0.0 {
        return None;
    }
    let p = sxy / sxx;
    Some((p, (my - p * mx).exp()))
}

/// Least-squares fit of `t = a + b n` to `(n, t)` points: `(a, b)` (the fixed cost and the
/// cost per joint). `None` with fewer than two distinct `n`.
pub fn fit_linear(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let k = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(sx, sy), (n, t)| (sx + n, sy + t));
    let (mx, my) = (sx / k, sy / k);
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (n, t) in points {
        sxx += (n - mx) * (n - mx);
        sxy += (n - mx) * (t - my);
    }
    if sxx <= 0.0 || sxx.is_nan() {
        return None;
    }
    let b = sxy / sxx;
    Some((my - b * mx, b))
}

/// Resident memory of this process from `/proc/self/status`: `(VmRSS, VmHWM)` in KiB (the
/// current and the peak resident set). `None` where that file does not exist (not Linux).
pub fn resident_memory_kib() -> Option<(u64, u64)> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|rest| {
                rest.trim()
                    .trim_end_matches("kB")
                    .trim()
                    .parse::<u64>()
                    .ok()
            })
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

/// scenarios/dual_arm.ron at 1 kHz instead of its 12.5 Hz (the executive benches and the memory
/// test). The rate is replaced in the text and the file parsed again, so that everything derived
/// from the rate is derived anew. Panics if the file is missing, invalid, or no longer has the
/// `rate_hz: 12.5,` line.
pub fn dual_arm_1khz() -> rst_scenario::Scenario {
    let path = rst_testkit::workspace_root().join("scenarios/dual_arm.ron");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    assert!(
        text.contains("rate_hz: 12.5,"),
        "dual_arm.ron changed its rate line"
    );
    let text = text.replace("rate_hz: 12.5,", "rate_hz: 1000.0,");
    rst_scenario::Scenario::from_str(&path, &text)
        .unwrap_or_else(|e| panic!("parsing {} at 1 kHz: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The reference path meets the task exactly and its rates are the weighted minimum norm:
    /// `J qd = xdot`, and adding any null-space motion raises `qd^T A qd`.
    #[test]
    fn weighted_cycle_meets_the_task_with_the_least_weighted_norm() {
        for (name, arm) in arms() {
            let inv_w = inv_weights(arm.dof());
            let mut cycle = WeightedCycle::new(&arm);
            for q in poses(&arm, 8) {
                cycle.run(&arm, &q, &inv_w, &xdot()).expect("regular pose");
                let jac = cycle.kinematics().jacobian().clone();
                let qd = cycle.qd().clone();
                let r = &jac * &qd - xdot();
                assert!(
                    r.norm() <= 1e-9 * xdot().norm(),
                    "{name}: residual {}",
                    r.norm()
                );
                let norm =
                    |v: &DVector<f64>| v.iter().zip(&inv_w).map(|(x, iw)| x * x / iw).sum::<f64>();
                let svd = rst_kinematics::JacobianSvd::new(&jac, rst_kinematics::RANK_RTOL);
                for k in 0..svd.null_space.ncols() {
                    let dq = svd.null_space.column(k) * 1e-3;
                    let other = &qd + dq;
                    assert!((&jac * &other - xdot()).norm() <= 1e-9);
                    assert!(norm(&other) > norm(&qd), "{name}: not the least norm");
                }
            }
        }
    }

    #[test]
    fn weighted_cycle_reports_bad_input() {
        let arm = rst_testkit::k1607();
        let mut cycle = WeightedCycle::new(&arm);
        let bad = cycle.run(&arm, &[0.0; 7], &[1.0; 6], &xdot());
        assert!(matches!(
            bad,
            Err(CycleError::Weights {
                expected: 7,
                got: 6
            })
        ));
        let nan = cycle.run(&arm, &[f64::NAN; 7], &[1.0; 7], &xdot());
        assert!(matches!(nan, Err(CycleError::Kinematics(_))));
        // every joint locked: J A^-1 J^T = 0
        let q = rst_testkit::k1607_center_q();
        let singular = cycle.run(&arm, &q, &[0.0; 7], &xdot());
        assert!(matches!(singular, Err(CycleError::NotPositiveDefinite)));
    }

    #[test]
    fn fits_recover_their_parameters() {
        let pts: Vec<(f64, f64)> = [7.0, 14.0, 30.0, 100.0]
            .iter()
            .map(|n: &f64| (*n, 3.0 * n.powf(1.25)))
            .collect();
        let (p, c) = fit_power_law(&pts).expect("valid points");
        assert_relative_eq!(p, 1.25, epsilon = 1e-12);
        assert_relative_eq!(c, 3.0, epsilon = 1e-12);
        assert!(fit_power_law(&[(7.0, 1.0), (7.0, 2.0)]).is_none());
        assert!(fit_power_law(&[(7.0, 0.0), (8.0, 2.0)]).is_none());
        let lin: Vec<(f64, f64)> = [7.0, 14.0, 30.0, 100.0]
            .iter()
            .map(|n: &f64| (*n, 200.0 + 25.0 * n))
            .collect();
        let (a, b) = fit_linear(&lin).expect("valid points");
        assert_relative_eq!(a, 200.0, epsilon = 1e-9);
        assert_relative_eq!(b, 25.0, epsilon = 1e-12);
        assert!(fit_linear(&[(7.0, 1.0), (7.0, 2.0)]).is_none());
    }

    #[test]
    fn resident_memory_is_read() {
        let (rss, hwm) = resident_memory_kib().expect("Linux /proc");
        assert!(rss > 0 && hwm >= rss);
    }
}

//! The secondary criteria and their gradients, each allocation-free.

use nalgebra::{Matrix6xX, Vector3};
use rst_core::TaskMask;
use rst_kinematics::Joint;
use rst_resolve::solver::gram;

/// Joints whose range (stop to stop) exceeds this \[rad\] are continuous in effect: they take no
/// part in [`stops_cost`].
pub const CONTINUOUS_RANGE_RAD: f64 = 4.0 * std::f64::consts::PI;

/// `grad += weight * grad H_centers`, `H = 1/2 sum_i ((q_i - c_i) / h_i)^2`.
pub(crate) fn add_centers_gradient(
    weight: f64,
    centers: &[f64],
    half: &[f64],
    q: &[f64],
    grad: &mut [f64],
) {
    for i in 0..q.len() {
        grad[i] += weight * (q[i] - centers[i]) / (half[i] * half[i]);
    }
}

/// The two distances of `q` from joint `j`'s stops, each at least a millionth of its range (a
/// joint at or past a stop keeps a finite, large push back).
fn stop_distances(j: &Joint, q: f64) -> (f64, f64) {
    let eps = 1e-6 * (j.high_rad - j.low_rad);
    ((j.high_rad - q).max(eps), (q - j.low_rad).max(eps))
}

/// The distance-from-stops criterion `H = sum_i (u_i - l_i)^2 / (4 n (u_i - q_i)(q_i - l_i))`
/// over the joints whose range is at most [`CONTINUOUS_RANGE_RAD`] (`n` all joints): 1/n per
/// joint at its centre, unbounded toward a stop.
pub fn stops_cost(joints: &[Joint], q: &[f64]) -> f64 {
    let n = joints.len() as f64;
    joints
        .iter()
        .zip(q)
        .filter(|(j, _)| j.high_rad - j.low_rad <= CONTINUOUS_RANGE_RAD)
        .map(|(j, &qi)| {
            let r = j.high_rad - j.low_rad;
            let (du, dl) = stop_distances(j, qi);
            r * r / (4.0 * n * du * dl)
        })
        .sum()
}

/// The gradient of [`stops_cost`] into `grad` (overwritten):
/// `dH/dq_i = r_i^2 (2 q_i - u_i - l_i) / (4 n (u_i - q_i)^2 (q_i - l_i)^2)`.
pub fn stops_gradient(joints: &[Joint], q: &[f64], grad: &mut [f64]) {
    grad.fill(0.0);
    add_stops_gradient(1.0, joints, q, grad);
}

/// `grad += weight * grad H_stops`.
pub(crate) fn add_stops_gradient(weight: f64, joints: &[Joint], q: &[f64], grad: &mut [f64]) {
    let n = joints.len() as f64;
    for (i, j) in joints.iter().enumerate() {
        let r = j.high_rad - j.low_rad;
        if r > CONTINUOUS_RANGE_RAD {
            continue;
        }
        let (du, dl) = stop_distances(j, q[i]);
        // 2 q - u - l = (q - l) - (u - q)
        grad[i] += weight * r * r * (dl - du) / (4.0 * n * du * du * dl * dl);
    }
}

/// Yoshikawa's manipulability `w = sqrt(det(J J^T))` of a 6 x n Jacobian; 0 where `J J^T` is
/// not positive definite.
pub fn manipulability(jac: &Matrix6xX<f64>) -> f64 {
    let m = gram(jac, TaskMask::FULL);
    match m.cholesky() {
        Some(c) => c.l_dirty().diagonal().iter().product::<f64>(),
        None => 0.0,
    }
}

/// The gradient of [`manipulability`] with respect to the joint angles into `grad`
/// (overwritten), for a chain of revolute joints whose POR Jacobian is `jac`; returns `w`.
/// `scratch` is a 6 x n work matrix. Zero at a singular pose (where `J J^T` has no Cholesky
/// factor).
///
/// `dw/dq_k = w tr((J J^T)^-1 (dJ/dq_k) J^T) = w sum_{r,c} P_rc (dJ/dq_k)_rc` with
/// `P = (J J^T)^-1 J`, and the derivatives of the columns `J_c = [v_c; z_c]` of a revolute
/// chain taken from `J` itself: for `c >= k`, `dJ_c/dq_k = [z_k x v_c; z_k x z_c]`; for
/// `c < k`, `dJ_c/dq_k = [z_c x v_k; 0]` (joint `k` moves the POR and the joints beyond it,
/// not the axes before it).
pub fn manipulability_gradient(
    jac: &Matrix6xX<f64>,
    scratch: &mut Matrix6xX<f64>,
    grad: &mut [f64],
) -> f64 {
    grad.fill(0.0);
    let m = gram(jac, TaskMask::FULL);
    let Some(chol) = m.cholesky() else {
        return 0.0;
    };
    let w: f64 = chol.l_dirty().diagonal().iter().product();
    scratch.copy_from(jac);
    chol.solve_mut(scratch);
    let n = jac.ncols();
    let v = |c: usize| Vector3::new(jac[(0, c)], jac[(1, c)], jac[(2, c)]);
    let z = |c: usize| Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]);
    let pv = |c: usize| Vector3::new(scratch[(0, c)], scratch[(1, c)], scratch[(2, c)]);
    let pw = |c: usize| Vector3::new(scratch[(3, c)], scratch[(4, c)], scratch[(5, c)]);
    for (k, g) in grad.iter_mut().enumerate().take(n) {
        let (zk, vk) = (z(k), v(k));
        let mut sum = 0.0;
        for c in 0..n {
            if c >= k {
                sum += pv(c).dot(&zk.cross(&v(c))) + pw(c).dot(&zk.cross(&z(c)));
            } else {
                sum += pv(c).dot(&z(c).cross(&vk));
            }
        }
        *g = w * sum;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stops_cost_is_one_over_n_per_joint_at_the_centre() {
        let arm = rst_testkit::k1607();
        let mid: Vec<f64> = arm
            .joints()
            .iter()
            .map(|j| 0.5 * (j.low_rad + j.high_rad))
            .collect();
        // joints 2, 4 and 6 of the K-1607 have ranges of 180 deg; the rolls are continuous
        let taking_part = arm
            .joints()
            .iter()
            .filter(|j| j.high_rad - j.low_rad <= CONTINUOUS_RANGE_RAD)
            .count();
        approx::assert_relative_eq!(
            stops_cost(arm.joints(), &mid),
            taking_part as f64 / 7.0,
            max_relative = 1e-12
        );
        let mut g = vec![1.0; 7];
        stops_gradient(arm.joints(), &mid, &mut g);
        assert!(g.iter().all(|v| v.abs() < 1e-12), "{g:?}");
    }
}

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod alloc;
pub mod bench;
mod drive;
pub mod resolver_suite;
pub mod starts;

pub use drive::{pose_jacobian, step_at_rest, ResolverDriver};

use nalgebra::{Matrix6xX, Vector3};
use proptest::prelude::*;
use rst_kinematics::{jacobian, pose::rotation_vector, ArmModel, Kinematics};
use std::path::PathBuf;

/// Path of a shipped model file in `scenarios/arms/` (e.g. `"rrc_k1607.ron"`).
pub fn arm_path(file: &str) -> PathBuf {
    workspace_root().join("scenarios/arms").join(file)
}

/// The workspace root (two levels above this crate).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the workspace root exists")
}

/// The shipped RRC K-1607 model (DH form, the paper's joint convention).
pub fn k1607() -> ArmModel {
    ArmModel::from_ron_file(arm_path("rrc_k1607.ron")).expect("shipped K-1607 model loads")
}

/// The shipped K-1607 in the joint-axis form.
pub fn k1607_axes() -> ArmModel {
    ArmModel::from_ron_file(arm_path("rrc_k1607_axes.ron"))
        .expect("shipped K-1607 axes model loads")
}

/// A generated chain of `n` joints (7, 14, 30 or 100).
pub fn chain(n: usize) -> ArmModel {
    ArmModel::from_ron_file(arm_path(&format!("chain{n}.ron"))).expect("generated chain loads")
}

/// The paper's center pose of the K-1607, Table 1 \[rad\].
pub fn k1607_center_q() -> Vec<f64> {
    [0.0, 45.0, 0.0, -90.0, 0.0, -90.0, 0.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect()
}

/// Central finite-difference Jacobian of the POR, step `h` per joint, linear rows first:
/// linear rows `(p(q+h) - p(q-h)) / 2h`, angular rows `rotvec(R(q+h) R(q-h)^T) / 2h`.
pub fn fd_jacobian(model: &ArmModel, q: &[f64], h: f64) -> Matrix6xX<f64> {
    let n = model.dof();
    let mut jac = Matrix6xX::zeros(n);
    let mut qp = q.to_vec();
    let mut kin = Kinematics::new(model);
    let mut por_at = |qp: &[f64]| {
        kin.update_fk(model, qp).expect("finite q");
        *kin.base_from_por()
    };
    for i in 0..n {
        qp[i] = q[i] + h;
        let plus = por_at(&qp);
        qp[i] = q[i] - h;
        let minus = por_at(&qp);
        qp[i] = q[i];
        let dp: Vector3<f64> = (plus.translation.vector - minus.translation.vector) / (2.0 * h);
        let dr = rotation_vector(&(plus.rotation * minus.rotation.inverse())) / (2.0 * h);
        for k in 0..3 {
            jac[(k, i)] = dp[k];
            jac[(k + 3, i)] = dr[k];
        }
    }
    jac
}

/// Largest absolute difference between the analytic Jacobian and the central FD one (step 1e-6).
pub fn jacobian_fd_error(model: &ArmModel, q: &[f64]) -> f64 {
    let analytic = jacobian(model, q).expect("finite q");
    let fd = fd_jacobian(model, q, 1e-6);
    (analytic - fd).abs().max()
}

/// Assert that the analytic Jacobian matches central finite differences column by column to
/// `tol` (max abs error), with a message naming the worst entry.
pub fn assert_jacobian_matches_fd(model: &ArmModel, q: &[f64], tol: f64) {
    let analytic = jacobian(model, q).expect("finite q");
    let fd = fd_jacobian(model, q, 1e-6);
    let diff = (&analytic - &fd).abs();
    let (mut worst, mut at) = (0.0, (0, 0));
    for c in 0..diff.ncols() {
        for r in 0..6 {
            if diff[(r, c)] > worst {
                worst = diff[(r, c)];
                at = (r, c);
            }
        }
    }
    assert!(
        worst <= tol,
        "Jacobian differs from finite differences by {worst:e} at row {} column {} (q = {q:?}):\nanalytic {}\nfd {}",
        at.0,
        at.1,
        analytic[at],
        fd[at]
    );
}

/// Joint vectors within the model's hardstops (each range clipped to [-2 pi, 2 pi]).
pub fn arb_q(model: &ArmModel) -> impl Strategy<Value = Vec<f64>> {
    let ranges: Vec<_> = model
        .joints()
        .iter()
        .map(|j| {
            let lo = j.low_rad.max(-std::f64::consts::TAU);
            let hi = j.high_rad.min(std::f64::consts::TAU);
            lo..=hi
        })
        .collect();
    ranges
}

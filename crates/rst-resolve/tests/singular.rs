//! Singular and near-singular poses (issue 3, acceptance 3).

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use nalgebra::{DVector, Vector6};
use rst_core::{JointCommand, JointState, Reasons, Resolver, TaskCommand, Tick};
use rst_resolve::{Params, Whitney};
use rst_testkit::k1607;
use rst_testkit::resolver_suite::stress_k1607;

/// 1e5 K-1607 poses, half of them on or near singular families: no panic, no NaN, rates within
/// limits, singular ones flagged.
#[test]
fn hundred_thousand_poses_stay_finite_and_singular_ones_are_flagged() {
    let make = |arm: &rst_kinematics::ArmModel| -> Box<dyn Resolver> {
        Box::new(Whitney::new(arm, &Params::default()).unwrap())
    };
    let flagged = stress_k1607(&make, 100_000);
    // The singular families make up half of the poses: many must be flagged.
    assert!(
        flagged > 20_000,
        "only {flagged} poses flagged near_singular"
    );
}

/// At the all-zero pose (rank 5) the command is finite and bounded by the damping
/// (|qd| <= |x_dot| / (2 lambda_max) in the lost direction), damped and flagged; the achievable
/// part of the twist (in the range of J) is still met closely.
#[test]
fn all_zero_pose_is_damped_and_flagged() {
    let arm = k1607();
    let params = Params {
        limit_rates: false,
        ..Params::default()
    };
    let mut r = Whitney::new(&arm, &params).unwrap();
    let state = JointState::at_rest(DVector::zeros(7));
    let mut out = JointCommand::zeros(7);
    let mut driver = rst_testkit::ResolverDriver::new(&arm);
    for t in [
        Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0),
        Vector6::new(0.0, 0.0, 0.1, 0.0, 0.0, 0.0),
        Vector6::new(0.0, 0.1, 0.0, 0.0, 0.0, 0.2),
    ] {
        let cmd = TaskCommand {
            twist_por_in_base: t,
            ..TaskCommand::default()
        };
        driver
            .step(&mut r, &Tick::new(0, 0.08), &cmd, &state, &mut out)
            .unwrap();
        let d = &out.diagnostics;
        assert!(out.qd.iter().all(|v| v.is_finite()));
        assert!(d.reasons.contains(Reasons::DAMPED) && d.reasons.contains(Reasons::NEAR_SINGULAR));
        assert!(d.sigma_min < 1e-7, "sigma_min {}", d.sigma_min);
        approx::assert_relative_eq!(d.damping, params.max_damping, max_relative = 1e-6);
        // Exactly the damped law: J qd = U diag(sigma^2 / (sigma^2 + lambda^2)) U^T x_dot, so
        // the lost direction gets nothing and the others their damped share.
        let jac = rst_kinematics::jacobian(&arm, &[0.0; 7]).unwrap();
        let svd = jac.clone().svd(true, false);
        let u = svd.u.unwrap();
        let lam2 = d.damping * d.damping;
        let mut expected = Vector6::zeros();
        for (k, s) in svd.singular_values.iter().enumerate() {
            let uk = u.column(k);
            expected += uk * (uk.dot(&t) * s * s / (s * s + lam2));
        }
        let got = &jac * &out.qd;
        assert!(
            (got - expected).norm() <= 1e-9 * t.norm(),
            "damped law missed by {:e}",
            (got - expected).norm()
        );
        // Bounded: the damped gain sigma / (sigma^2 + lambda^2) never exceeds 1 / (2 lambda).
        assert!(out.qd.norm() <= t.norm() / (2.0 * d.damping) * (1.0 + 1e-9));
    }
}

/// Approaching the singular family `q4 = q6 = 0` the damping grows continuously from 0 and
/// the rates stay bounded (no jump at the damping threshold).
#[test]
fn damping_grows_continuously_toward_a_singularity() {
    let arm = k1607();
    let params = Params {
        limit_rates: false,
        ..Params::default()
    };
    let mut r = Whitney::new(&arm, &params).unwrap();
    let t = Vector6::new(0.02, 0.01, -0.01, 0.02, 0.0, 0.01);
    let cmd = TaskCommand {
        twist_por_in_base: t,
        ..TaskCommand::default()
    };
    let mut out = JointCommand::zeros(7);
    let mut prev: Option<(f64, f64, DVector<f64>)> = None;
    let mut saw_threshold = false;
    // q4 = q6 = -x deg for x from 30 down to 0 in small steps
    let steps = 3000;
    let mut driver = rst_testkit::ResolverDriver::new(&arm);
    for s in 0..=steps {
        let x = 30.0 * (1.0 - s as f64 / steps as f64);
        let q: Vec<f64> = [10.0, 50.0, 20.0, -x, 15.0, -x, 5.0]
            .iter()
            .map(|d: &f64| d.to_radians())
            .collect();
        driver
            .step(
                &mut r,
                &Tick::new(0, 0.08),
                &cmd,
                &JointState::at_rest(DVector::from_vec(q)),
                &mut out,
            )
            .unwrap();
        let d = &out.diagnostics;
        if let Some((lam, sig, qd)) = &prev {
            // lambda = max sqrt(1 - r^2) with r = min(sigma_min / threshold, 1) is continuous:
            // |d lambda| <= max sqrt(|d r^2|).
            let r = |s: f64| (s / params.damping_threshold).min(1.0);
            let bound =
                params.max_damping * (r(*sig).powi(2) - r(d.sigma_min).powi(2)).abs().sqrt();
            assert!(
                (d.damping - lam).abs() <= bound * (1.0 + 1e-9) + 1e-15,
                "damping jumped {lam} -> {}",
                d.damping
            );
            assert!(
                (&out.qd - qd).norm() < 0.05 * qd.norm().max(0.1),
                "rates jumped at x = {x}: {} -> {}",
                qd.norm(),
                out.qd.norm()
            );
        }
        if d.damping > 0.0 {
            saw_threshold = true;
        } else {
            assert!(d.sigma_min >= params.damping_threshold);
        }
        prev = Some((d.damping, d.sigma_min, out.qd.clone()));
    }
    assert!(saw_threshold, "never damped on the way to the singularity");
}

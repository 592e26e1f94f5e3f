//! The shared resolver test suite against damped least squares and the pseudoinverse
//! (issue 3, acceptances 3 and 5), and the law's own optimality properties.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use nalgebra::{DMatrix, Vector6};
use proptest::prelude::*;
use rst_core::{JointCommand, Resolver, TaskCommand, TaskMask};
use rst_kinematics::{jacobian, ArmModel};
use rst_resolve_dls::{Dls, Params};
use rst_testkit::resolver_suite::{self as suite, SuiteOptions};
use rst_testkit::{arb_q, k1607};

fn damped(arm: &ArmModel) -> Box<dyn Resolver> {
    Box::new(Dls::new(arm, &Params::default()).unwrap())
}

fn pinv(arm: &ArmModel) -> Box<dyn Resolver> {
    Box::new(
        Dls::new(
            arm,
            &Params {
                damping: 0.0,
                ..Params::default()
            },
        )
        .unwrap(),
    )
}

#[test]
fn suite_damped() {
    suite::run_all(&damped, &SuiteOptions::damped());
}

#[test]
fn suite_pseudoinverse() {
    suite::run_all(&pinv, &SuiteOptions::exact());
}

#[test]
fn hundred_thousand_poses_stay_finite_damped() {
    assert!(suite::stress_k1607(&damped, 100_000) > 20_000);
}

#[test]
fn hundred_thousand_poses_stay_finite_pseudoinverse() {
    assert!(suite::stress_k1607(&pinv, 100_000) > 20_000);
}

fn resolve(params: &Params, q: &[f64], t: Vector6<f64>) -> JointCommand {
    let arm = k1607();
    let mut r = Dls::new(&arm, params).unwrap();
    let cmd = TaskCommand {
        twist_por_in_base: t,
        ..TaskCommand::default()
    };
    rst_testkit::step_at_rest(&mut r, &arm, &cmd, q)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// The damped command solves the normal equations of
    /// `min |J qd - x_dot|^2 + lambda^2 |qd|^2`: `(J^T J + lambda^2 I) qd = J^T x_dot`, at any
    /// pose, singular ones included.
    #[test]
    fn damped_rates_solve_the_regularised_normal_equations(q in arb_q(&k1607()), t in proptest::array::uniform6(-0.05..0.05f64), lambda in 0.01..0.5f64) {
        let t = Vector6::from(t);
        let p = Params { damping: lambda, limit_rates: false, ..Params::default() };
        let out = resolve(&p, &q, t);
        let jac = jacobian(&k1607(), &q).unwrap();
        let lhs = (jac.transpose() * &jac + DMatrix::identity(7, 7) * lambda * lambda) * &out.qd;
        let rhs = jac.transpose() * t;
        prop_assert!((&lhs - &rhs).norm() <= 1e-10 * rhs.norm().max(1e-12), "{:e}", (lhs - rhs).norm());
        prop_assert_eq!(out.diagnostics.damping, lambda);
    }

    /// With `damping = 0` at regular poses the command is `J^+ x_dot` (nalgebra's SVD
    /// pseudoinverse).
    #[test]
    fn zero_damping_is_the_moore_penrose_solution(q in arb_q(&k1607()), t in proptest::array::uniform6(-0.05..0.05f64)) {
        let t = Vector6::from(t);
        let jac = jacobian(&k1607(), &q).unwrap();
        prop_assume!(jac.clone().svd(false, false).singular_values.min() > 0.05 && t.norm() > 1e-3);
        let out = resolve(&Params { damping: 0.0, limit_rates: false, ..Params::default() }, &q, t);
        let want = jac.clone().pseudo_inverse(1e-12).unwrap() * t;
        prop_assert!((&out.qd - &want).norm() <= 1e-9 * want.norm());
    }
}

/// At the all-zero pose (rank 5) the truncated pseudoinverse meets the part of the twist in the
/// range of J and gives nothing along the lost direction; it is flagged.
#[test]
fn truncated_pseudoinverse_at_the_zero_pose() {
    let arm = k1607();
    let jac = jacobian(&arm, &[0.0; 7]).unwrap();
    let svd = jac.clone().svd(true, false);
    let u = svd.u.unwrap();
    // Half in the range of J, half along the lost direction (the last left singular vector).
    let t = u.column(0) * 0.03 + u.column(2) * 0.02 + u.column(5) * 0.03;
    assert!(svd.singular_values[5] < 1e-12);
    let out = resolve(
        &Params {
            damping: 0.0,
            limit_rates: false,
            ..Params::default()
        },
        &[0.0; 7],
        t,
    );
    let mut achievable = Vector6::zeros();
    for (k, s) in svd.singular_values.iter().enumerate() {
        if *s > 1e-9 {
            achievable += u.column(k) * u.column(k).dot(&t);
        }
    }
    assert!((&jac * &out.qd - achievable).norm() < 1e-12);
    approx::assert_relative_eq!(out.diagnostics.residual, 0.03, max_relative = 1e-9);
    assert!(out
        .diagnostics
        .reasons
        .contains(rst_core::Reasons::NEAR_SINGULAR));
    assert!(out
        .diagnostics
        .reasons
        .contains(rst_core::Reasons::RESIDUAL));
    assert!(out.diagnostics.sigma_min < 1e-9);
    let _ = TaskMask::FULL;
}

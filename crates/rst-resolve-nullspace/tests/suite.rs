//! The shared resolver test suite against the null-space resolver (issue 3, acceptances 3 and
//! 5), and the properties of Liegeois' law.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use nalgebra::{DMatrix, DVector, Vector6};
use proptest::prelude::*;
use rst_core::{JointCommand, JointState, Resolver, TaskCommand, TaskMask, Tick};
use rst_kinematics::{jacobian, ArmModel};
use rst_resolve_nullspace::{CenterWeights, Nullspace, Params};
use rst_testkit::resolver_suite::{self as suite, SuiteOptions};
use rst_testkit::{arb_q, k1607};

fn default(arm: &ArmModel) -> Box<dyn Resolver> {
    Box::new(Nullspace::new(arm, &Params::default()).unwrap())
}

#[test]
fn suite_default() {
    suite::run_all(&default, &SuiteOptions::exact());
}

#[test]
fn suite_unity_weights() {
    let make = |arm: &ArmModel| -> Box<dyn Resolver> {
        let p = Params {
            gain_per_s: 0.1,
            weights: CenterWeights::Unity,
            ..Params::default()
        };
        Box::new(Nullspace::new(arm, &p).unwrap())
    };
    suite::run_all(
        &make,
        &SuiteOptions {
            exact_when_regular: true,
            cases: 60,
        },
    );
}

/// A strong pull toward the centers saturates the rate limits in most cycles: the generic
/// promises still hold (rate-scaled commands keep moving along x_dot).
#[test]
fn suite_strong_gain() {
    let make = |arm: &ArmModel| -> Box<dyn Resolver> {
        let p = Params {
            gain_per_s: 2.0,
            weights: CenterWeights::Unity,
            ..Params::default()
        };
        Box::new(Nullspace::new(arm, &p).unwrap())
    };
    suite::run_all(
        &make,
        &SuiteOptions {
            exact_when_regular: false,
            cases: 60,
        },
    );
}

#[test]
fn hundred_thousand_poses_stay_finite() {
    assert!(suite::stress_k1607(&default, 100_000) > 20_000);
}

fn resolve(params: &Params, q: &[f64], t: Vector6<f64>, mask: TaskMask) -> JointCommand {
    let arm = k1607();
    let mut r = Nullspace::new(&arm, params).unwrap();
    let cmd = TaskCommand {
        twist_por_in_base: t,
        mask,
        ..TaskCommand::default()
    };
    rst_testkit::step_at_rest(&mut r, &arm, &cmd, q)
}

fn undamped() -> Params {
    Params {
        damping_threshold: 0.0,
        max_damping: 0.0,
        limit_rates: false,
        ..Params::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// `qd = J^+ x_dot + (I - J^+ J) z` with `z = -k W (q - c)`, against nalgebra's SVD
    /// pseudoinverse, and the added part moves no POR: `J (qd - J^+ x_dot) = 0`.
    #[test]
    fn rates_are_pseudoinverse_plus_projected_gradient(q in arb_q(&k1607()), t in proptest::array::uniform6(-0.05..0.05f64), gain in 0.0..2.0f64) {
        let arm = k1607();
        let t = Vector6::from(t);
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(jac.clone().svd(false, false).singular_values.min() > 0.05);
        let p = Params { gain_per_s: gain, ..undamped() };
        let r = Nullspace::new(&arm, &p).unwrap();
        let mut z = DVector::zeros(7);
        r.gradient_step(&q, &mut z);
        let pinv = jac.clone().pseudo_inverse(1e-12).unwrap();
        let projector = DMatrix::identity(7, 7) - &pinv * &jac;
        let want = &pinv * t + &projector * &z;
        let out = resolve(&p, &q, t, TaskMask::FULL);
        prop_assert!((&out.qd - &want).norm() <= 1e-9 * want.norm().max(1e-6), "{:e}", (&out.qd - &want).norm());
        let homogeneous = &out.qd - &pinv * t;
        prop_assert!((&jac * homogeneous).norm() <= 1e-10 * (1.0 + z.norm()));
    }

    /// With no POR motion commanded the joints move down the centering criterion:
    /// `dH/dt = grad H . qd = -|N z|^2 / k <= 0`.
    #[test]
    fn self_motion_decreases_the_centering_criterion(q in arb_q(&k1607())) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(jac.clone().svd(false, false).singular_values.min() > 0.05);
        let p = undamped();
        let r = Nullspace::new(&arm, &p).unwrap();
        let mut z = DVector::zeros(7);
        r.gradient_step(&q, &mut z);
        let out = resolve(&p, &q, Vector6::zeros(), TaskMask::FULL);
        let grad_h = -&z / p.gain_per_s;
        let dh = grad_h.dot(&out.qd);
        prop_assert!(dh <= 1e-15, "dH/dt = {dh}");
        // z . N z = |N z|^2 (N is an orthogonal projector); qd = z - J^+ J z cancels when z is
        // almost in the range of J^T, so the tolerance is relative to |z|^2.
        approx::assert_relative_eq!(dh, -out.qd.norm_squared() / p.gain_per_s, epsilon = 1e-10 * z.norm_squared() / p.gain_per_s);
        prop_assert!((&jac * &out.qd).norm() < 1e-12);
    }
}

/// Integrating the self-motion (x_dot = 0) for a while brings the joints toward their centers
/// while the POR stays put.
#[test]
fn self_motion_centers_the_arm_without_moving_the_por() {
    let arm = k1607();
    let mut r = Nullspace::new(&arm, &Params::default()).unwrap();
    let q0: Vec<f64> = [60.0, 100.0, -50.0, -30.0, 80.0, -150.0, 40.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let mut state = JointState::at_rest(DVector::from_vec(q0.clone()));
    let mut out = JointCommand::zeros(7);
    let p0 = rst_kinematics::forward_kinematics(&arm, &q0).unwrap();
    let h = |q: &DVector<f64>| {
        let r = Nullspace::new(&arm, &Params::default()).unwrap();
        let mut z = DVector::zeros(7);
        r.gradient_step(q.as_slice(), &mut z);
        -z.dot(&(q - arm.centers())) / 2.0 / Params::default().gain_per_s
    };
    let h0 = h(&state.q);
    let dt = 0.01;
    let mut h_prev = h0;
    let mut qd_first = 0.0;
    let mut driver = rst_testkit::ResolverDriver::new(&arm);
    for k in 0..3000 {
        driver
            .step(
                &mut r,
                &Tick::new(k, dt),
                &TaskCommand::default(),
                &state,
                &mut out,
            )
            .unwrap();
        if k == 0 {
            qd_first = out.qd.norm();
        }
        state.q += &out.qd * dt;
        let hk = h(&state.q);
        assert!(
            hk <= h_prev + 1e-12,
            "criterion rose at step {k}: {h_prev} -> {hk}"
        );
        h_prev = hk;
    }
    // Converged to the constrained minimum on the self-motion manifold: the self-motion died
    // out (one null-space direction cannot center every joint).
    assert!(
        out.qd.norm() < 0.05 * qd_first,
        "self-motion {} after {}",
        out.qd.norm(),
        qd_first
    );
    assert!(h_prev < h0, "criterion {h0} -> {h_prev}");
    let p1 = rst_kinematics::forward_kinematics(&arm, state.q.as_slice()).unwrap();
    let drift = (p1.translation.vector - p0.translation.vector).norm();
    assert!(
        drift < 1e-3,
        "POR drifted {drift} m (first-order integration only)"
    );
}

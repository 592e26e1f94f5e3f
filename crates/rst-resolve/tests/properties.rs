//! Mathematical properties of Whitney's law (issue 3, acceptance 1 and 2), on random
//! non-singular K-1607 poses, random twists and random weights spanning 1 to 1e6.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::assert_relative_eq;
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};
use proptest::prelude::*;
use rst_core::Diagnostics;
use rst_core::{JointCommand, JointState, TaskCommand, TaskMask, Tick};
use rst_kinematics::{jacobian, ArmModel};
use rst_resolve::solver::SolveInput;
use rst_resolve::{Damping, Params, WeightedSolver, Weighting, Whitney};
use rst_testkit::{arb_q, k1607};

/// The exact law: no damping, no rate limits (the properties are of Eq. 8 itself).
fn exact(weights: Weighting) -> Params {
    Params {
        weights,
        damping_threshold: 0.0,
        max_damping: 0.0,
        limit_rates: false,
        ..Params::default()
    }
}

fn resolve(
    arm: &ArmModel,
    params: &Params,
    q: &[f64],
    twist: Vector6<f64>,
    mask: TaskMask,
) -> JointCommand {
    let mut r = Whitney::new(arm, params).unwrap();
    let state = JointState::at_rest(DVector::from_column_slice(q));
    let cmd = TaskCommand {
        twist_por_in_base: twist,
        mask,
        ..TaskCommand::default()
    };
    let mut out = JointCommand::zeros(arm.dof());
    rst_testkit::ResolverDriver::new(arm)
        .step(&mut r, &Tick::new(0, 0.08), &cmd, &state, &mut out)
        .unwrap();
    out
}

/// Smallest singular value of the (unweighted) Jacobian.
fn sigma_min(jac: &Matrix6xX<f64>) -> f64 {
    jac.clone().svd(false, false).singular_values.min()
}

/// A null-space basis of `jac` (columns), from a full SVD.
fn null_space(jac: &Matrix6xX<f64>) -> DMatrix<f64> {
    let n = jac.ncols();
    let full = DMatrix::from_fn(n, n, |r, c| if r < 6 { jac[(r, c)] } else { 0.0 });
    let svd = full.svd(false, true);
    let v_t = svd.v_t.unwrap();
    // Rows of V^T for the zero singular values (n - 6 of them for a rank-6 Jacobian).
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|a, b| svd.singular_values[*b].total_cmp(&svd.singular_values[*a]));
    let cols: Vec<DVector<f64>> = order[6..].iter().map(|r| v_t.row(*r).transpose()).collect();
    DMatrix::from_columns(&cols)
}

fn arb_twist() -> impl Strategy<Value = Vector6<f64>> {
    proptest::array::uniform6(-1.0..1.0f64).prop_map(Vector6::from)
}

/// Weights log-uniform in [1, 1e6].
fn arb_weights(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(0.0..6.0f64, n)
        .prop_map(|e| e.iter().map(|x| 10f64.powf(*x)).collect())
}

const NON_SINGULAR: f64 = 0.05;

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// The constraint is met: `J qd = x_dot` to a relative residual of 1e-9, for any weights in
    /// [1, 1e6] at a non-singular pose.
    #[test]
    fn constraint_is_met_for_any_positive_weights(q in arb_q(&k1607()), t in arb_twist(), w in arb_weights(7)) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(sigma_min(&jac) > NON_SINGULAR && t.norm() > 1e-3);
        let out = resolve(&arm, &exact(Weighting::Constant(w)), &q, t, TaskMask::FULL);
        let rel = (&jac * &out.qd - t).norm() / t.norm();
        prop_assert!(rel <= 1e-9, "relative residual {rel:e}");
        // Conditions may be reported (a joint on a stop, an ill-conditioned weighted Jacobian),
        // but nothing is altered.
        let altered = out
            .diagnostics
            .reasons
            .difference(rst_core::Reasons::AT_STOP | rst_core::Reasons::NEAR_SINGULAR);
        prop_assert!(altered.is_empty(), "reasons {:?}", out.diagnostics.reasons);
    }

    /// Optimality (Eq. 5): `A qd` lies in the range of `J^T`, i.e. `N^T A qd = 0` for a basis `N`
    /// of the null space of `J`.
    #[test]
    fn weighted_rates_lie_in_the_range_of_j_transpose(q in arb_q(&k1607()), t in arb_twist(), w in arb_weights(7)) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(sigma_min(&jac) > NON_SINGULAR && t.norm() > 1e-3);
        let out = resolve(&arm, &exact(Weighting::Constant(w.clone())), &q, t, TaskMask::FULL);
        let a_qd = DVector::from_iterator(7, w.iter().zip(out.qd.iter()).map(|(a, v)| a * v));
        let n = null_space(&jac);
        let off = (n.transpose() * &a_qd).norm() / a_qd.norm();
        prop_assert!(off <= 1e-9, "|N^T A qd| / |A qd| = {off:e}");
    }

    /// `A = I` gives the Moore-Penrose solution `J^+ x_dot`.
    #[test]
    fn unity_weights_give_the_moore_penrose_solution(q in arb_q(&k1607()), t in arb_twist()) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(sigma_min(&jac) > NON_SINGULAR && t.norm() > 1e-3);
        let out = resolve(&arm, &exact(Weighting::Unity), &q, t, TaskMask::FULL);
        let pinv = jac.clone().pseudo_inverse(1e-12).unwrap();
        let expected = pinv * t;
        let rel = (&out.qd - &expected).norm() / expected.norm();
        prop_assert!(rel <= 1e-9, "relative difference to J^+ x_dot {rel:e}");
    }

    /// Only ratios matter (Eq. 8 is invariant under `A -> c A`): the solver itself, given
    /// unnormalised inverse weights `A^-1` and `A^-1 / c` for any `c` in [1e-3, 1e4] (no
    /// resolver in between to normalise them), gives the same `qd` to 1e-12 (relative).
    #[test]
    fn scaling_all_weights_changes_nothing(q in arb_q(&k1607()), t in arb_twist(), w in arb_weights(7), log_c in -3.0..4.0f64) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        prop_assume!(sigma_min(&jac) > NON_SINGULAR && t.norm() > 1e-3);
        let c = 10f64.powf(log_c);
        let inv_w: Vec<f64> = w.iter().map(|v| 1.0 / v).collect();
        let inv_scaled: Vec<f64> = w.iter().map(|v| 1.0 / (v * c)).collect();
        let mut solver = WeightedSolver::new(7);
        let base = SolveInput {
            jac: &jac,
            inv_weights: &inv_w,
            unity: false,
            xdot: &t,
            mask: TaskMask::FULL,
            damping: Damping::NONE,
            condition_warning: 100.0,
            diagnostics: Diagnostics::Exact,
        };
        let (mut a, mut b) = (DVector::zeros(7), DVector::zeros(7));
        let ra = solver.solve(&base, &mut a);
        let rb = solver.solve(&SolveInput { inv_weights: &inv_scaled, ..base }, &mut b);
        prop_assert!(!ra.regularised && !rb.regularised);
        let rel = (&a - &b).norm() / a.norm();
        prop_assert!(rel <= 1e-12, "c = {c}: relative change {rel:e}");
    }

    /// A masked task (position only) is met on its rows with the minimum weighted norm, and the
    /// free rows are left alone.
    #[test]
    fn position_only_mask_meets_the_linear_rows(q in arb_q(&k1607()), t in arb_twist(), w in arb_weights(7)) {
        let arm = k1607();
        let jac = jacobian(&arm, &q).unwrap();
        let lin = jac.fixed_rows::<3>(0).into_owned();
        prop_assume!(lin.clone().svd(false, false).singular_values.min() > NON_SINGULAR && t.fixed_rows::<3>(0).norm() > 1e-3);
        let out = resolve(&arm, &exact(Weighting::Constant(w.clone())), &q, t, TaskMask::POSITION);
        let got = &lin * &out.qd;
        let want = t.fixed_rows::<3>(0).into_owned();
        prop_assert!((got - want).norm() <= 1e-9 * want.norm().max(1e-3));
        // Optimality on the 3-row task: A qd = J_lin^T mu for some mu.
        let a_qd = DVector::from_iterator(7, w.iter().zip(out.qd.iter()).map(|(a, v)| a * v));
        // Project onto the range of J_lin^T (orthonormal basis from its SVD).
        let u = lin.transpose().svd(true, false).u.unwrap();
        let off = (&a_qd - &u * (u.transpose() * &a_qd)).norm() / a_qd.norm();
        prop_assert!(off <= 1e-9, "A qd off the range of J_lin^T by {off:e}");
        prop_assert!(out.diagnostics.reasons.contains(rst_core::Reasons::MASKED));
    }
}

/// Acceptance 2: as `a_k` grows through 1e2, 1e4, 1e6, 1e8, `qd_k` goes to 0 like `1/a_k` and
/// `qd` converges to the solution with joint `k` removed.
#[test]
fn a_heavy_joint_stops_like_one_over_its_weight() {
    let arm = k1607();
    let q: Vec<f64> = [20.0, 60.0, 30.0, -70.0, 40.0, -60.0, 15.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let t = Vector6::new(0.05, -0.03, 0.04, 0.1, -0.05, 0.08);
    let jac = jacobian(&arm, &q).unwrap();
    for k in 0..7 {
        // The task without joint k: the pseudoinverse of J with column k removed.
        let reduced = jac.clone().remove_column(k);
        let without_k = reduced.clone().pseudo_inverse(1e-12).unwrap() * t;
        let s_red = reduced.svd(false, false).singular_values.min();
        assert!(
            s_red > 0.01,
            "joint {k}: J without it has sigma_min {s_red}"
        );
        let mut prev: Option<(f64, f64)> = None;
        let mut seen: Vec<(f64, f64)> = Vec::new();
        for a_k in [1e2, 1e4, 1e6, 1e8] {
            let mut w = vec![1.0; 7];
            w[k] = a_k;
            let out = resolve(&arm, &exact(Weighting::Constant(w)), &q, t, TaskMask::FULL);
            let qd_k = out.qd[k];
            let others = out.qd.clone().remove_row(k);
            let gap = (&others - &without_k).norm();
            if let Some((_, gap_prev)) = prev {
                assert!(
                    gap < gap_prev * 0.05,
                    "joint {k}: gap {gap:e} after {gap_prev:e}"
                );
            }
            seen.push((a_k, qd_k));
            prev = Some((qd_k, gap));
        }
        // A rank-one change of A makes qd_k exactly alpha / (a_k + beta): fit alpha and beta on
        // the first two weights, check the prediction at the others, and that beta is small
        // enough for 1/a_k to hold from 1e6 on (hundredfold weight, hundredfold smaller rate).
        let (a0, v0) = seen[0];
        let (a1, v1) = seen[1];
        let beta = (v1 * a1 - v0 * a0) / (v0 - v1);
        let alpha = v0 * (a0 + beta);
        for (a, v) in &seen[2..] {
            assert_relative_eq!(*v, alpha / (a + beta), max_relative = 1e-6);
        }
        assert!(beta.abs() < 1e3, "joint {k}: beta = {beta}");
        assert_relative_eq!(seen[2].1 / seen[3].1, 100.0, max_relative = 1e-3);
        let (qd_last, gap_last) = prev.unwrap();
        assert!(
            qd_last.abs() < 1e-6,
            "joint {k}: qd_k = {qd_last:e} at a_k = 1e8"
        );
        // The gap closes like 1/a_k too (checked step by step above: >= 20x per 100x).
        assert!(
            gap_last < 1e-5 * without_k.norm(),
            "joint {k}: gap {gap_last:e}"
        );
    }
}

/// The cheap path is taken where it should be: at regular K-1607 poses (weighted
/// `sigma_min` well above the damping threshold, condition well below the warning) the solver
/// in `Diagnostics::Cheap` skips the exact eigenvalues (`exact == false`), and at a singular
/// pose it does not.
#[test]
fn cheap_diagnostics_skip_the_eigenvalues_at_regular_poses_only() {
    let arm = k1607();
    let params = Params::default();
    let poses = rst_testkit::resolver_suite::sample_interior_poses(&arm, 200, 5, 0.05);
    let xdot = Vector6::new(0.02, -0.01, 0.015, 0.02, 0.01, -0.02);
    let inv_w = vec![1.0; 7];
    let mut solver = WeightedSolver::new(7);
    let mut qd = DVector::zeros(7);
    let (mut regular, mut cheap) = (0, 0);
    for q in &poses {
        let jac = jacobian(&arm, q.as_slice()).unwrap();
        let input = SolveInput {
            jac: &jac,
            inv_weights: &inv_w,
            unity: true,
            xdot: &xdot,
            mask: TaskMask::FULL,
            damping: params.damping(),
            condition_warning: params.condition_warning,
            diagnostics: Diagnostics::Exact,
        };
        let exact = solver.solve(&input, &mut qd);
        if exact.sigma_min > 2.0 * params.damping_threshold
            && exact.condition < params.condition_warning / 6.0
        {
            regular += 1;
            let r = solver.solve(
                &SolveInput {
                    diagnostics: Diagnostics::Cheap,
                    ..input
                },
                &mut qd,
            );
            if !r.exact {
                cheap += 1;
            }
        }
    }
    assert!(regular >= 50, "only {regular} regular poses");
    assert_eq!(
        cheap, regular,
        "cheap path taken at {cheap} of {regular} regular poses"
    );
    let jac = jacobian(&arm, &[0.0; 7]).unwrap();
    let input = SolveInput {
        jac: &jac,
        inv_weights: &inv_w,
        unity: true,
        xdot: &xdot,
        mask: TaskMask::FULL,
        damping: params.damping(),
        condition_warning: params.condition_warning,
        diagnostics: Diagnostics::Cheap,
    };
    assert!(
        solver.solve(&input, &mut qd).exact,
        "singular pose took the cheap path"
    );
}

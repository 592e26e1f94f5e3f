//! The law's own promises: no bound active is Whitney's law (bit for bit on the resolver path,
//! to the solver's tolerance through the QP itself); bounds binding keep every rate within its
//! bounds, the task direction, and the largest task scale; an arm at a stop is never commanded
//! further into it.

#![allow(clippy::unwrap_used)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DVector, Matrix6xX, Vector6};
use proptest::prelude::*;
use rst_core::{JointCommand, JointState, Resolver, TaskCommand, TaskMask, Tick};
use rst_kinematics::{jacobian, ArmModel};
use rst_resolve::{Weighting, Whitney};
use rst_resolve_qp::qp::{bounds, solve_bounded, within, SOLVER_TOLERANCE};
use rst_resolve_qp::{BoundedProblem, Params, Qp};
use rst_testkit::{arb_q, k1607, ResolverDriver};

fn step(
    r: &mut dyn Resolver,
    arm: &ArmModel,
    q: &DVector<f64>,
    twist: Vector6<f64>,
    mask: TaskMask,
    dt_s: f64,
) -> JointCommand {
    let cmd = TaskCommand {
        twist_por_in_base: twist,
        mask,
        ..TaskCommand::default()
    };
    let mut out = JointCommand::zeros(arm.dof());
    ResolverDriver::new(arm)
        .step(
            r,
            &Tick::new(0, dt_s),
            &cmd,
            &JointState::at_rest(q.clone()),
            &mut out,
        )
        .unwrap();
    out
}

fn bounds_of(arm: &ArmModel, q: &DVector<f64>, dt_s: f64, p: &Params) -> (Vec<f64>, Vec<f64>) {
    let n = arm.dof();
    let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
    bounds(
        arm.joints(),
        q,
        dt_s,
        p.margin_deg.to_radians(),
        p.limit_rates,
        p.limit_positions,
        &mut lo,
        &mut hi,
    );
    (lo, hi)
}

/// Is there a `qd` with `J_r qd = scale x_dot_r` and `lo <= qd <= hi`? (clarabel, directly)
fn feasible(
    jac: &Matrix6xX<f64>,
    mask: TaskMask,
    xdot: &Vector6<f64>,
    scale: f64,
    lo: &[f64],
    hi: &[f64],
) -> bool {
    let n = jac.ncols();
    let rows: Vec<usize> = (0..6).filter(|k| mask.is_active(*k)).collect();
    let mut dense = vec![vec![0.0; n]; rows.len() + 2 * n];
    let mut b = vec![0.0; rows.len() + 2 * n];
    for (r, k) in rows.iter().enumerate() {
        for i in 0..n {
            dense[r][i] = jac[(*k, i)];
        }
        b[r] = scale * xdot[*k];
    }
    for i in 0..n {
        dense[rows.len() + i][i] = 1.0;
        b[rows.len() + i] = hi[i];
        dense[rows.len() + n + i][i] = -1.0;
        b[rows.len() + n + i] = -lo[i];
    }
    let a = CscMatrix::from(&dense);
    let p = CscMatrix::zeros((n, n));
    let cones = [
        SupportedConeT::ZeroConeT(rows.len()),
        SupportedConeT::NonnegativeConeT(2 * n),
    ];
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut s = DefaultSolver::new(&p, &vec![0.0; n], &a, &b, &cones, settings).unwrap();
    s.solve();
    match s.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => true,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => false,
        other => panic!("feasibility check: {other:?}"),
    }
}

fn regular(jac: &Matrix6xX<f64>) -> bool {
    jac.clone().svd(false, false).singular_values.min() > 0.1
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// With no bound active the command is Whitney's, bit for bit (the same code path, no QP).
    #[test]
    fn no_bound_active_is_whitney_exactly(
        q in arb_q(&k1607()),
        t in proptest::collection::vec(-0.02..0.02f64, 6),
        w in proptest::collection::vec(1.0..10.0f64, 7),
    ) {
        let arm = k1607();
        let q = DVector::from_vec(q);
        let p = Params { weights: Weighting::Constant(w), ..Params::default() };
        let mut qp = Qp::new(&arm, &p).unwrap();
        let mut whitney = Whitney::new(&arm, &p.whitney()).unwrap();
        let t = Vector6::from_column_slice(&t);
        let a = step(&mut qp, &arm, &q, t, TaskMask::FULL, 0.001);
        prop_assume!(qp.last_solution().is_none());
        let b = step(&mut whitney, &arm, &q, t, TaskMask::FULL, 0.001);
        prop_assert_eq!(a.qd, b.qd);
        prop_assert_eq!(a.diagnostics, b.diagnostics);
    }

    /// The QP solve itself, forced with bounds that are inactive at the optimum (each at twice
    /// Whitney's rate, or beyond), equals Whitney's solution to the solver's tolerance.
    #[test]
    fn qp_with_inactive_bounds_equals_whitney(
        q in arb_q(&k1607()),
        t in proptest::collection::vec(-0.5..0.5f64, 6),
        w in proptest::collection::vec(1.0..10.0f64, 7),
        position_only in any::<bool>(),
    ) {
        let arm = k1607();
        let q = DVector::from_vec(q);
        let jac = jacobian(&arm, q.as_slice()).unwrap();
        prop_assume!(regular(&jac));
        let mask = if position_only { TaskMask::POSITION } else { TaskMask::FULL };
        let p = Params { weights: Weighting::Constant(w.clone()), limit_rates: false, limit_positions: false, ..Params::default() };
        let mut whitney = Whitney::new(&arm, &p.whitney()).unwrap();
        let t = Vector6::from_column_slice(&t);
        let qd_w = step(&mut whitney, &arm, &q, t, mask, 0.001);
        let w_max = w.iter().copied().fold(0.0, f64::max);
        let weights: Vec<f64> = w.iter().map(|v| v / w_max).collect();
        let hi: Vec<f64> = qd_w.qd.iter().map(|v| 2.0 * v.abs() + 0.1).collect();
        let lo: Vec<f64> = hi.iter().map(|v| -v).collect();
        let mut qd = DVector::zeros(7);
        let s = solve_bounded(&BoundedProblem { jac: &jac, mask, xdot: &t, weights: &weights, lo: &lo, hi: &hi }, &mut qd);
        prop_assert!(s.solved);
        prop_assert!((s.alpha - 1.0).abs() <= SOLVER_TOLERANCE, "alpha {}", s.alpha);
        let err = (&qd - &qd_w.qd).norm();
        prop_assert!(err <= SOLVER_TOLERANCE * (1.0 + qd_w.qd.norm()), "|qd - qd_W| = {err:e}");
    }

    /// Bounds binding (a twist of 2 to 10 m/s at 1 kHz, or near a stop): every rate within its
    /// bounds, `J qd = alpha x_dot` (direction kept), `alpha < 1`, and `alpha` maximal
    /// (`alpha + 1e-3` infeasible, by clarabel on the feasibility problem).
    #[test]
    fn binding_bounds_are_met_and_the_task_scale_is_maximal(
        q in arb_q(&k1607()),
        t in proptest::collection::vec(-1.0..1.0f64, 6),
        speed in 2.0..10.0f64,
        position_only in any::<bool>(),
    ) {
        let arm = k1607();
        let q = DVector::from_vec(q);
        let jac = jacobian(&arm, q.as_slice()).unwrap();
        prop_assume!(regular(&jac));
        let mask = if position_only { TaskMask::POSITION } else { TaskMask::FULL };
        let t = Vector6::from_column_slice(&t);
        prop_assume!(t.norm() > 0.1);
        let t = t * (speed / t.norm());
        let p = Params::default();
        let mut qp = Qp::new(&arm, &p).unwrap();
        let out = step(&mut qp, &arm, &q, t, mask, 0.001);
        let s = qp.last_solution().expect("a 2 m/s twist binds");
        let (lo, hi) = bounds_of(&arm, &q, 0.001, &p);
        prop_assert!(s.solved && s.polished);
        for i in 0..7 {
            prop_assert!(out.qd[i] >= lo[i] - SOLVER_TOLERANCE && out.qd[i] <= hi[i] + SOLVER_TOLERANCE,
                "joint {i}: {} not in [{}, {}]", out.qd[i], lo[i], hi[i]);
        }
        prop_assert!(s.alpha < 1.0);
        prop_assert_eq!(out.diagnostics.rate_scale, s.alpha.max(f64::EPSILON));
        let scaled = t * s.alpha;
        let res = rst_resolve::solver::task_residual(&jac, &out.qd, &scaled, mask);
        prop_assert!(res <= 1e-9 * (1.0 + scaled.norm()), "|J qd - alpha x_dot| = {res:e}");
        prop_assert!(feasible(&jac, mask, &t, s.alpha * (1.0 - 1e-6), &lo, &hi));
        prop_assert!(!feasible(&jac, mask, &t, s.alpha + 1e-3, &lo, &hi), "alpha {} + 1e-3 is feasible", s.alpha);
    }
}

/// An arm at (or inside the margin of) a stop, commanded straight into it, is never
/// commanded further in, where Whitney's law would drive it in.
#[test]
fn a_joint_at_its_stop_is_never_commanded_further_in() {
    let arm = k1607();
    let p = Params::default();
    let mut whitney_into = 0;
    for k in 0..arm.dof() {
        let j = arm.joints()[k].clone();
        for (stop, into) in [(j.high_rad, 1.0), (j.low_rad, -1.0)] {
            for depth_deg in [0.0_f64, 0.5, 0.99] {
                let mut q = DVector::from_vec(rst_testkit::k1607_center_q());
                q[k] = stop - into * depth_deg.to_radians();
                let jac = jacobian(&arm, q.as_slice()).unwrap();
                let t: Vector6<f64> = jac.column(k) * (0.05 * into);
                let mut qp = Qp::new(&arm, &p).unwrap();
                let mut whitney = Whitney::new(&arm, &p.whitney()).unwrap();
                let w = step(&mut whitney, &arm, &q, t, TaskMask::FULL, 0.001);
                whitney_into += usize::from(w.qd[k] * into > 0.0);
                let out = step(&mut qp, &arm, &q, t, TaskMask::FULL, 0.001);
                assert!(out.qd.iter().all(|v| v.is_finite()));
                assert!(
                    out.qd[k] * into <= 0.0,
                    "joint {k} at {depth_deg} deg from its stop commanded {} into it",
                    out.qd[k]
                );
            }
        }
    }
    assert!(
        whitney_into > 0,
        "the test never drove Whitney's law into a stop"
    );
}

/// Integrated at 1 kHz with a twist that drives a joint toward its stop, the joint stops at
/// the margin (to rounding) and never passes it, while the rates stay within their limits.
#[test]
fn integrated_motion_stops_at_the_margin() {
    let arm = k1607();
    let p = Params::default();
    let mut qp = Qp::new(&arm, &p).unwrap();
    let k = 1;
    let j = arm.joints()[k].clone();
    let mut q = DVector::from_vec(rst_testkit::k1607_center_q());
    q[k] = j.high_rad - 5f64.to_radians();
    let dt = 0.001;
    let mut driver = ResolverDriver::new(&arm);
    let mut out = JointCommand::zeros(7);
    let mut hit = false;
    for tick in 0..3000 {
        let jac = jacobian(&arm, q.as_slice()).unwrap();
        let t: Vector6<f64> = jac.column(k) * 0.5;
        let cmd = TaskCommand {
            twist_por_in_base: t,
            ..TaskCommand::default()
        };
        driver
            .step(
                &mut qp,
                &Tick::new(tick, dt),
                &cmd,
                &JointState::at_rest(q.clone()),
                &mut out,
            )
            .unwrap();
        let (lo, hi) = bounds_of(&arm, &q, dt, &p);
        assert!(
            within(&out.qd, &lo, &hi),
            "tick {tick}: {:?} outside the bounds",
            out.qd
        );
        q += &out.qd * dt;
        assert!(
            q[k] <= j.high_rad - p.margin_deg.to_radians() + 1e-12,
            "tick {tick}: q{k} = {} past the margin",
            q[k]
        );
        hit |= qp.last_solution().is_some();
    }
    assert!(hit, "the bounds never bound");
    assert!(
        q[k] > j.high_rad - 1.01f64.to_radians(),
        "q{k} = {} stopped short of the margin",
        q[k]
    );
}

//! The test suite every redundancy-resolution formulation runs (issue 3, acceptance 5).
//!
//! Each step runs as the executive runs it ([`crate::ResolverDriver`]): the kinematics stage of
//! the sensed state, then the resolver on its output.
//!
//! A formulation crate calls these checks from its own tests with a factory that builds its
//! resolver for an arm, for example
//!
//! ```ignore
//! use rst_testkit::resolver_suite::{self as suite, SuiteOptions};
//! fn make(arm: &rst_kinematics::ArmModel) -> Box<dyn rst_core::Resolver> {
//!     Box::new(my_crate::Mine::new(arm, &my_crate::Params::default()).unwrap())
//! }
//! #[test]
//! fn suite_constraint_met() { suite::constraint_met(&make, &SuiteOptions::exact()) }
//! ```
//!
//! Each check runs on the K-1607 and the 7- and 14-joint generated chains, at poses drawn
//! deterministically ([`sample_poses`]), and panics with a message naming the arm, the pose and
//! the property on failure. The checks are:
//!
//! - [`constraint_met`]: `J qd = x_dot` where achievable (exact resolvers at regular poses;
//!   any resolver whenever it reports no alteration), the reported residual is the true one,
//!   and a damped command still makes progress along `x_dot`;
//! - [`finite_everywhere`]: finite rates and diagnostics at random, singular and near-singular
//!   poses, also with huge twists, and the singular ones flagged;
//! - [`rate_limits_respected`]: `|qd_i| <= limit_i`, the scale reported, the direction kept;
//! - [`diagnostics_filled`]: every diagnostic overwritten each cycle and equal to an
//!   independent computation (singular values of `J A^-1/2`, condition, manipulability);
//! - [`stops_reported`]: a joint at a hardstop and commanded into it is reported;
//! - [`mask_respected`]: a position-only task meets its rows and is flagged `masked`;
//! - [`non_finite_input`], [`dof_mismatch_is_an_error`], [`deterministic`];
//! - [`cheap_matches_exact`]: [`Diagnostics::Cheap`] and [`Diagnostics::Exact`] give the same
//!   command bit for bit, and the cheap estimates keep their documented bounds;
//! - [`allocation_free`]: no allocation in a step (the caller's test binary must install
//!   [`crate::alloc::CountingAllocator`] as its global allocator).

mod poses;
mod stress;

pub use poses::{sample_interior_poses, sample_poses, sample_twists, singular_poses};
pub use stress::{allocation_free, stress_k1607};

use crate::{chain, k1607, ResolverDriver};
use nalgebra::{DVector, Matrix6xX, Vector6};
use rst_core::{
    Diagnostics, JointCommand, JointState, ModuleError, Reasons, Resolver, TaskCommand, TaskMask,
    Tick,
};
use rst_kinematics::{jacobian, ArmModel};

/// Builds a resolver of the formulation under test for an arm.
pub type Factory<'a> = &'a dyn Fn(&ArmModel) -> Box<dyn Resolver>;

/// What the formulation promises.
#[derive(Clone, Copy, Debug)]
pub struct SuiteOptions {
    /// At regular poses (smallest singular value of `J` above 0.1) and small twists, the
    /// command meets the task exactly (relative residual <= 1e-9): true for undamped laws
    /// such as Whitney's or a pseudoinverse, false for constant damping.
    pub exact_when_regular: bool,
    /// Random poses per arm and check.
    pub cases: usize,
}

impl SuiteOptions {
    /// An exact law, 200 poses per arm.
    pub fn exact() -> Self {
        Self {
            exact_when_regular: true,
            cases: 200,
        }
    }

    /// A damped law (meets the task only approximately), 200 poses per arm.
    pub fn damped() -> Self {
        Self {
            exact_when_regular: false,
            cases: 200,
        }
    }
}

/// The arms every check runs on.
pub fn suite_arms() -> Vec<ArmModel> {
    vec![k1607(), chain(7), chain(14)]
}

/// Smallest and largest singular values of `jac` over the rows of `mask`, with the columns
/// scaled by `1 / sqrt(weights)` (the weighted Jacobian `J A^-1/2`).
pub fn weighted_singular_values(
    jac: &Matrix6xX<f64>,
    weights: &[f64],
    mask: TaskMask,
) -> (f64, f64) {
    let rows: Vec<usize> = (0..6).filter(|r| mask.is_active(*r)).collect();
    let m = nalgebra::DMatrix::from_fn(rows.len(), jac.ncols(), |r, c| {
        jac[(rows[r], c)] / weights[c].sqrt()
    });
    let s = m.svd(false, false).singular_values;
    (s.min(), s.max())
}

/// `|J qd - x_dot|` over the active rows.
pub fn residual(
    jac: &Matrix6xX<f64>,
    qd: &DVector<f64>,
    xdot: &Vector6<f64>,
    mask: TaskMask,
) -> f64 {
    let r = jac * qd - xdot;
    (0..6)
        .filter(|k| mask.is_active(*k))
        .map(|k| r[k] * r[k])
        .sum::<f64>()
        .sqrt()
}

fn step(
    r: &mut dyn Resolver,
    arm: &ArmModel,
    q: &DVector<f64>,
    twist: Vector6<f64>,
    mask: TaskMask,
) -> JointCommand {
    let state = JointState::at_rest(q.clone());
    let cmd = TaskCommand {
        twist_por_in_base: twist,
        mask,
        ..TaskCommand::default()
    };
    let mut out = JointCommand::zeros(arm.dof());
    ResolverDriver::new(arm)
        .step(r, &Tick::new(0, 0.08), &cmd, &state, &mut out)
        .unwrap_or_else(|e| panic!("{}: step failed at q = {q:?}: {e}", arm.name()));
    out
}

pub(crate) fn sigma_min(jac: &Matrix6xX<f64>) -> f64 {
    jac.clone().svd(false, false).singular_values.min()
}

/// Reasons that mean "the command deliberately differs from the exact solution".
const ALTERED: Reasons = Reasons::DAMPED
    .union(Reasons::RATE_LIMITED)
    .union(Reasons::RESIDUAL)
    .union(Reasons::NON_FINITE_INPUT)
    .union(Reasons::JOINT_LOCKED);

fn altered(r: Reasons) -> bool {
    r.intersects(ALTERED)
}

/// `J qd = x_dot` where achievable; the reported residual is the true one; a damped command
/// still makes progress along the commanded twist.
pub fn constraint_met(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let mut r = make(&arm);
        let poses = sample_interior_poses(&arm, opts.cases, 11, 0.02);
        let twists = sample_twists(opts.cases, 12, 0.05);
        let mut exact_cases = 0;
        for (q, t) in poses.iter().zip(&twists) {
            let jac = jacobian(&arm, q.as_slice()).expect("finite q");
            let out = step(r.as_mut(), &arm, q, *t, TaskMask::FULL);
            let res = residual(&jac, &out.qd, t, TaskMask::FULL);
            let d = &out.diagnostics;
            assert!(
                (d.residual - res).abs() <= 1e-9 * (1.0 + t.norm()),
                "{}: reported residual {} but |J qd - x_dot| = {res} at q = {q:?}",
                arm.name(),
                d.residual
            );
            let regular = sigma_min(&jac) > 0.1;
            if !altered(d.reasons) || (opts.exact_when_regular && regular) {
                if d.rate_scale < 1.0 {
                    continue;
                }
                exact_cases += 1;
                assert!(
                    res <= 1e-9 * t.norm(),
                    "{}: relative residual {:e} (reasons {:?}) at q = {q:?}",
                    arm.name(),
                    res / t.norm(),
                    d.reasons.names().collect::<Vec<_>>()
                );
            } else {
                // Damped: never worse than doing nothing, and moving along x_dot.
                assert!(
                    res < t.norm(),
                    "{}: residual {res} not below |x_dot| = {}",
                    arm.name(),
                    t.norm()
                );
                assert!(
                    (&jac * &out.qd).dot(t) > 0.0,
                    "{}: J qd points away from x_dot",
                    arm.name()
                );
            }
        }
        if opts.exact_when_regular {
            assert!(
                exact_cases * 2 >= opts.cases,
                "{}: only {exact_cases} of {} cases were exact",
                arm.name(),
                opts.cases
            );
        }
    }
}

pub(crate) fn assert_finite_command(arm: &ArmModel, q: &DVector<f64>, out: &JointCommand) {
    let d = &out.diagnostics;
    let ok = out.qd.iter().all(|v| v.is_finite())
        && d.sigma_min.is_finite()
        && d.sigma_min >= 0.0
        && !d.condition.is_nan()
        && d.condition >= 1.0
        && d.manipulability.is_finite()
        && d.manipulability >= 0.0
        && d.residual.is_finite()
        && d.residual >= 0.0
        && d.rate_scale > 0.0
        && d.rate_scale <= 1.0
        && d.damping.is_finite()
        && d.damping >= 0.0
        && d.weights.iter().all(|w| w.is_finite() && *w > 0.0);
    assert!(
        ok,
        "{}: non-finite or out-of-range output at q = {q:?}: {out:?}",
        arm.name()
    );
}

/// Finite rates and diagnostics everywhere, within the rate limits; singular poses flagged.
pub fn finite_everywhere(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let mut r = make(&arm);
        let limits: Vec<f64> = arm.joints().iter().map(|j| j.rate_limit_rad_s).collect();
        let mut poses = sample_poses(&arm, opts.cases, 21);
        let singular = singular_poses(&arm, opts.cases / 4 + 1, 22);
        poses.extend(singular.iter().cloned());
        let twists = sample_twists(poses.len(), 23, 1.0);
        for (k, (q, t)) in poses.iter().zip(&twists).enumerate() {
            let t = if k % 3 == 0 { t * 1e3 } else { *t };
            for mask in [TaskMask::FULL, TaskMask::POSITION] {
                let out = step(r.as_mut(), &arm, q, t, mask);
                assert_finite_command(&arm, q, &out);
                for (v, lim) in out.qd.iter().zip(&limits) {
                    assert!(
                        v.abs() <= lim * (1.0 + 1e-12),
                        "{}: rate {v} above {lim}",
                        arm.name()
                    );
                }
            }
        }
        // The exactly singular ones are flagged (damped or near-singular).
        for q in singular.iter().step_by(2) {
            let jac = jacobian(&arm, q.as_slice()).expect("finite");
            if sigma_min(&jac) > 1e-9 {
                continue;
            }
            let out = step(
                r.as_mut(),
                &arm,
                q,
                Vector6::new(0.01, 0.0, 0.0, 0.0, 0.01, 0.0),
                TaskMask::FULL,
            );
            let flags = out.diagnostics.reasons;
            assert!(
                flags.contains(Reasons::NEAR_SINGULAR) || flags.contains(Reasons::DAMPED),
                "{}: singular pose {q:?} not flagged ({:?})",
                arm.name(),
                flags.names().collect::<Vec<_>>()
            );
            // Singular relative to its own scale (weights may scale J A^-1/2 up by 1e4).
            assert!(
                out.diagnostics.condition > 1e6,
                "{}: condition {} (sigma_min {}) at a singular pose",
                arm.name(),
                out.diagnostics.condition,
                out.diagnostics.sigma_min
            );
        }
    }
}

/// Huge twists: every `|qd_i| <= limit_i`, the scale and `rate_limited` reported, the
/// Cartesian direction kept (exact laws: `J qd = s x_dot`). Also far beyond any arm (the same
/// twists scaled to a largest component of 1e190 and of 1e308, where the squares of a solve
/// overflow): the rates are finite, the fastest joint is at its limit, and at regular poses
/// `J qd` points where it points for the 10 m/s twist, to a cosine of 1 - 1e-9 (and, for exact
/// laws, along `x_dot`).
pub fn rate_limits_respected(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let mut r = make(&arm);
        let limits: Vec<f64> = arm.joints().iter().map(|j| j.rate_limit_rad_s).collect();
        let poses = sample_interior_poses(&arm, opts.cases, 31, 0.02);
        let twists = sample_twists(opts.cases, 32, 10.0);
        for (q, t) in poses.iter().zip(&twists) {
            let jac = jacobian(&arm, q.as_slice()).expect("finite");
            let out = step(r.as_mut(), &arm, q, *t, TaskMask::FULL);
            let d = &out.diagnostics;
            let mut tight = false;
            for (v, lim) in out.qd.iter().zip(&limits) {
                assert!(
                    v.abs() <= lim * (1.0 + 1e-12),
                    "{}: |qd| {v} above limit {lim}",
                    arm.name()
                );
                tight |= v.abs() >= lim * (1.0 - 1e-9);
            }
            assert!(
                d.rate_scale > 0.0 && d.rate_scale < 1.0,
                "{}: rate_scale {} for a 10 m/s twist",
                arm.name(),
                d.rate_scale
            );
            assert!(
                d.reasons.contains(Reasons::RATE_LIMITED),
                "{}: not flagged rate_limited",
                arm.name()
            );
            assert!(tight, "{}: scaled but no joint at its limit", arm.name());
            if opts.exact_when_regular && sigma_min(&jac) > 0.1 {
                let scaled = t * d.rate_scale;
                let res = residual(&jac, &out.qd, &scaled, TaskMask::FULL);
                assert!(
                    res <= 1e-9 * scaled.norm(),
                    "{}: direction not kept: |J qd - s x_dot| = {res:e}",
                    arm.name()
                );
            }
            let plain: Vector6<f64> = &jac * &out.qd;
            for huge in [1e190, 1e308] {
                let big = t * (huge / t.amax());
                let out = step(r.as_mut(), &arm, q, big, TaskMask::FULL);
                let mut fastest = 0.0_f64;
                for (v, lim) in out.qd.iter().zip(&limits) {
                    assert!(
                        v.is_finite() && v.abs() <= lim * (1.0 + 1e-12),
                        "{}: qd {v} (limit {lim}) for a twist of {huge:e}",
                        arm.name()
                    );
                    fastest = fastest.max(v.abs() / lim);
                }
                assert!(
                    fastest >= 1.0 - 1e-9,
                    "{}: the fastest joint at {fastest} of its limit for a twist of {huge:e}",
                    arm.name()
                );
                if sigma_min(&jac) > 0.1 {
                    let v: Vector6<f64> = &jac * &out.qd;
                    let cos = |a: &Vector6<f64>, b: &Vector6<f64>| a.dot(b) / (a.norm() * b.norm());
                    assert!(
                        cos(&v, &plain) >= 1.0 - 1e-9,
                        "{}: J qd for a twist of {huge:e} is not J qd for 10 m/s (cos {})",
                        arm.name(),
                        cos(&v, &plain)
                    );
                    if opts.exact_when_regular {
                        assert!(
                            cos(&v, t) >= 1.0 - 1e-9,
                            "{}: J qd leaves the direction of x_dot for a twist of {huge:e}",
                            arm.name()
                        );
                    }
                }
            }
        }
    }
}

/// Every diagnostic is overwritten each cycle and agrees with an independent computation.
pub fn diagnostics_filled(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let n = arm.dof();
        let mut r = make(&arm);
        r.set_diagnostics(Diagnostics::Exact);
        let mut driver = ResolverDriver::new(&arm);
        let poses = sample_interior_poses(&arm, opts.cases.min(100), 41, 0.05);
        let twists = sample_twists(poses.len(), 42, 0.02);
        for (q, t) in poses.iter().zip(&twists) {
            let jac = jacobian(&arm, q.as_slice()).expect("finite");
            if sigma_min(&jac) < 0.1 {
                continue;
            }
            let state = JointState::at_rest(q.clone());
            let cmd = TaskCommand {
                twist_por_in_base: *t,
                ..TaskCommand::default()
            };
            let mut out = JointCommand::zeros(n);
            // Garbage from a previous cycle that must not survive.
            let d = &mut out.diagnostics;
            d.sigma_min = -1.0;
            d.condition = -1.0;
            d.manipulability = -1.0;
            d.residual = -1.0;
            d.rate_scale = -1.0;
            d.damping = -1.0;
            d.weights.fill(-1.0);
            d.at_stop.fill(true);
            d.reasons = Reasons::from_bits_retain(u32::MAX);
            out.qd.fill(f64::NAN);
            driver
                .step(r.as_mut(), &Tick::new(0, 0.08), &cmd, &state, &mut out)
                .expect("step");
            let d = &out.diagnostics;
            assert_finite_command(&arm, q, &out);
            assert!(
                d.at_stop.iter().all(|b| !b),
                "{}: at_stop not reset",
                arm.name()
            );
            let known = Reasons::ALL.iter().fold(0, |a, (r, _)| a | r.bits());
            assert_eq!(
                d.reasons.bits() & !known,
                0,
                "{}: unknown reason bits {:#x}",
                arm.name(),
                d.reasons.bits()
            );
            assert_eq!(
                d.rate_scale < 1.0,
                d.reasons.contains(Reasons::RATE_LIMITED),
                "{}: rate_scale {} and the rate_limited flag disagree",
                arm.name(),
                d.rate_scale
            );
            let (s_min, s_max) =
                weighted_singular_values(&jac, d.weights.as_slice(), TaskMask::FULL);
            assert!(
                (d.sigma_min - s_min).abs() <= 1e-9 * s_max,
                "{}: sigma_min {} but J A^-1/2 has {s_min}",
                arm.name(),
                d.sigma_min
            );
            assert!(
                (d.condition - s_max / s_min).abs() <= 1e-7 * s_max / s_min,
                "{}: condition {} but J A^-1/2 has {}",
                arm.name(),
                d.condition,
                s_max / s_min
            );
            let manip = (&jac * jac.transpose()).determinant().max(0.0).sqrt();
            assert!(
                (d.manipulability - manip).abs() <= 1e-9 * manip.max(1e-12),
                "{}: manipulability {} but sqrt(det(J J^T)) = {manip}",
                arm.name(),
                d.manipulability
            );
        }
    }
}

/// A joint at a hardstop and commanded into it is reported, and no other.
pub fn stops_reported(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let n = arm.dof();
        let mut r = make(&arm);
        let poses = sample_interior_poses(&arm, n.min(opts.cases), 51, 0.05);
        for (k, base) in poses.iter().enumerate() {
            let j = &arm.joints()[k];
            for (stop, into_sign) in [(j.high_rad, 1.0), (j.low_rad, -1.0)] {
                let mut q = base.clone();
                q[k] = stop;
                let jac = jacobian(&arm, q.as_slice()).expect("finite");
                let mut flagged_once = false;
                for sign in [1.0, -1.0] {
                    // The twist of joint k alone at 1000 rad/s: dominated by joint k's own motion.
                    let t: Vector6<f64> = jac.column(k) * (1e3 * sign);
                    let out = step(r.as_mut(), &arm, &q, t, TaskMask::FULL);
                    let d = &out.diagnostics;
                    for i in 0..n {
                        if i != k {
                            assert!(
                                !d.at_stop[i],
                                "{}: joint {i} reported at a stop",
                                arm.name()
                            );
                        }
                    }
                    if out.qd[k] * into_sign > 0.0 {
                        assert!(
                            d.at_stop[k],
                            "{}: joint {k} driven into its stop, not reported",
                            arm.name()
                        );
                    }
                    if d.at_stop[k] {
                        flagged_once = true;
                        assert!(d.reasons.contains(Reasons::AT_STOP));
                    } else {
                        assert!(!d.reasons.contains(Reasons::AT_STOP));
                    }
                }
                assert!(
                    flagged_once,
                    "{}: joint {k} at its stop never reported for +/- twists",
                    arm.name()
                );
            }
        }
    }
}

/// A position-only task meets its three rows (exact laws) and is flagged `masked`.
pub fn mask_respected(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let mut r = make(&arm);
        let poses = sample_interior_poses(&arm, opts.cases, 61, 0.02);
        let twists = sample_twists(opts.cases, 62, 0.05);
        for (q, t) in poses.iter().zip(&twists) {
            let out = step(r.as_mut(), &arm, q, *t, TaskMask::POSITION);
            let d = &out.diagnostics;
            assert!(
                d.reasons.contains(Reasons::MASKED),
                "{}: not flagged masked",
                arm.name()
            );
            let jac = jacobian(&arm, q.as_slice()).expect("finite");
            let res = residual(&jac, &out.qd, t, TaskMask::POSITION);
            assert!(
                (d.residual - res).abs() <= 1e-9 * (1.0 + t.norm()),
                "{}: masked residual {} vs {res}",
                arm.name(),
                d.residual
            );
            let lin = jac.fixed_rows::<3>(0).into_owned();
            let lin_regular = lin.svd(false, false).singular_values.min() > 0.1;
            if (opts.exact_when_regular && lin_regular || !altered(d.reasons))
                && d.rate_scale == 1.0
            {
                let v = t.fixed_rows::<3>(0).norm();
                assert!(
                    res <= 1e-9 * v,
                    "{}: position rows missed by {res:e}",
                    arm.name()
                );
            }
        }
    }
}

/// A NaN or infinite twist or joint angle gives a zero command flagged `non_finite_input`.
pub fn non_finite_input(make: Factory, _opts: &SuiteOptions) {
    for arm in suite_arms() {
        let mut r = make(&arm);
        let q = arm.centers();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut t = Vector6::new(0.01, 0.0, 0.0, 0.0, 0.0, 0.0);
            t[2] = bad;
            let out = step(r.as_mut(), &arm, &q, t, TaskMask::FULL);
            assert!(
                out.qd.iter().all(|v| *v == 0.0),
                "{}: non-zero command for a {bad} twist",
                arm.name()
            );
            assert!(out.diagnostics.reasons.contains(Reasons::NON_FINITE_INPUT));
            assert_finite_command(&arm, &q, &out);
            let mut qb = q.clone();
            qb[1] = bad;
            let out = step(
                r.as_mut(),
                &arm,
                &qb,
                Vector6::new(0.01, 0.0, 0.0, 0.0, 0.0, 0.0),
                TaskMask::FULL,
            );
            assert!(
                out.qd.iter().all(|v| *v == 0.0),
                "{}: non-zero command for a {bad} angle",
                arm.name()
            );
            assert!(out.diagnostics.reasons.contains(Reasons::NON_FINITE_INPUT));
        }
    }
}

/// A state or output with the wrong number of joints is a `DofMismatch` error.
pub fn dof_mismatch_is_an_error(make: Factory, _opts: &SuiteOptions) {
    let arm = k1607();
    let mut r = make(&arm);
    let cmd = TaskCommand::default();
    let mut out = JointCommand::zeros(7);
    let wrong = JointState::zeros(6);
    let kin7 = rst_core::PoseJacobian::zeros(7);
    let tick = Tick::new(0, 0.08);
    let input = |sensed, kinematics| rst_core::ResolverInput {
        command: &cmd,
        sensed,
        kinematics,
    };
    match r.step(&tick, &input(&wrong, &kin7), &mut out) {
        Err(ModuleError::DofMismatch {
            expected: 7,
            got: 6,
        }) => {}
        other => panic!("expected a dof mismatch for a 6-joint state, got {other:?}"),
    }
    let mut short = JointCommand::zeros(8);
    let seven = JointState::zeros(7);
    match r.step(&tick, &input(&seven, &kin7), &mut short) {
        Err(ModuleError::DofMismatch {
            expected: 7,
            got: 8,
        }) => {}
        other => panic!("expected a dof mismatch for an 8-joint output, got {other:?}"),
    }
    let kin6 = rst_core::PoseJacobian::zeros(6);
    match r.step(&tick, &input(&seven, &kin6), &mut out) {
        Err(ModuleError::DofMismatch {
            expected: 7,
            got: 6,
        }) => {}
        other => panic!("expected a dof mismatch for a 6-joint Jacobian, got {other:?}"),
    }
}

/// Two resolvers from the same factory give bit-identical commands over the same inputs.
pub fn deterministic(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let (mut a, mut b) = (make(&arm), make(&arm));
        let poses = sample_poses(&arm, opts.cases.min(50), 71);
        let twists = sample_twists(poses.len(), 72, 0.5);
        for (q, t) in poses.iter().zip(&twists) {
            let x = step(a.as_mut(), &arm, q, *t, TaskMask::FULL);
            let y = step(b.as_mut(), &arm, q, *t, TaskMask::FULL);
            let bits = |c: &JointCommand| c.qd.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&x), bits(&y), "{}: not deterministic", arm.name());
            assert_eq!(x.diagnostics.reasons, y.diagnostics.reasons);
        }
    }
}

/// With [`Diagnostics::Cheap`] (the default) a resolver gives the same command as with
/// [`Diagnostics::Exact`], bit for bit: joint rates, damping, rate scale, residual, weights,
/// joints at a stop and reasons, at random, singular and near-singular poses, for every task
/// mask class. The cheap `sigma_min` is at least the exact one and the cheap `condition` at
/// most the exact one (to rounding); the cheap manipulability equals the exact one to 1e-9.
pub fn cheap_matches_exact(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let mut cheap = make(&arm);
        cheap.set_diagnostics(Diagnostics::Cheap);
        let mut exact = make(&arm);
        exact.set_diagnostics(Diagnostics::Exact);
        let mut poses = sample_poses(&arm, opts.cases, 91);
        poses.extend(singular_poses(&arm, opts.cases / 4 + 1, 92));
        let twists = sample_twists(poses.len(), 93, 0.5);
        let bits = |v: &DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (k, (q, t)) in poses.iter().zip(&twists).enumerate() {
            let t = if k % 5 == 0 { t * 100.0 } else { *t };
            for mask in [TaskMask::FULL, TaskMask::POSITION, TaskMask::ORIENTATION] {
                let a = step(cheap.as_mut(), &arm, q, t, mask);
                let b = step(exact.as_mut(), &arm, q, t, mask);
                let (da, db) = (&a.diagnostics, &b.diagnostics);
                let at = || format!("{} at q = {q:?}, mask {mask:?}", arm.name());
                assert_eq!(bits(&a.qd), bits(&b.qd), "{}: joint rates differ", at());
                assert_eq!(da.damping.to_bits(), db.damping.to_bits(), "{}", at());
                assert_eq!(da.rate_scale.to_bits(), db.rate_scale.to_bits(), "{}", at());
                assert_eq!(da.residual.to_bits(), db.residual.to_bits(), "{}", at());
                assert_eq!(bits(&da.weights), bits(&db.weights), "{}", at());
                assert_eq!(da.at_stop, db.at_stop, "{}", at());
                assert_eq!(da.reasons, db.reasons, "{}: reasons differ", at());
                let tol = 1e-9;
                assert!(
                    da.sigma_min >= db.sigma_min * (1.0 - tol),
                    "{}: cheap sigma_min {} below the exact {}",
                    at(),
                    da.sigma_min,
                    db.sigma_min
                );
                assert!(
                    da.condition <= db.condition * (1.0 + tol),
                    "{}: cheap condition {} above the exact {}",
                    at(),
                    da.condition,
                    db.condition
                );
                assert!(
                    (da.manipulability - db.manipulability).abs()
                        <= tol * db.manipulability.max(1e-12),
                    "{}: manipulability {} vs {}",
                    at(),
                    da.manipulability,
                    db.manipulability
                );
            }
        }
    }
}

/// Every check above, in order.
pub fn run_all(make: Factory, opts: &SuiteOptions) {
    constraint_met(make, opts);
    finite_everywhere(make, opts);
    rate_limits_respected(make, opts);
    diagnostics_filled(make, opts);
    stops_reported(make, opts);
    mask_respected(make, opts);
    non_finite_input(make, opts);
    dof_mismatch_is_an_error(make, opts);
    deterministic(make, opts);
    cheap_matches_exact(make, opts);
}

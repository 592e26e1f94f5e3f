//! The test suite every redundancy-resolution formulation runs (issue 3, acceptance 5).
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
//! - [`allocation_free`]: no allocation in a step (the caller's test binary must install
//!   [`crate::alloc::CountingAllocator`] as its global allocator).

use crate::{arb_q, chain, k1607};
use nalgebra::{DVector, Matrix6xX, Vector6};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rst_core::{
    JointCommand, JointState, ModuleError, Reasons, Resolver, TaskCommand, TaskMask, Tick,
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

/// `count` joint vectors within the hardstops of `arm` (ranges clipped to +/- 2 pi), drawn
/// deterministically from `seed`.
pub fn sample_poses(arm: &ArmModel, count: usize, seed: u64) -> Vec<DVector<f64>> {
    let mut runner = runner(seed);
    let strategy = arb_q(arm);
    (0..count)
        .map(|_| {
            DVector::from_vec(
                strategy
                    .new_tree(&mut runner)
                    .expect("uniform ranges always sample")
                    .current(),
            )
        })
        .collect()
}

/// `count` joint vectors at least `margin` (a fraction of each range) away from every stop.
pub fn sample_interior_poses(
    arm: &ArmModel,
    count: usize,
    seed: u64,
    margin: f64,
) -> Vec<DVector<f64>> {
    let mut out = sample_poses(arm, count, seed);
    for q in &mut out {
        for (i, j) in arm.joints().iter().enumerate() {
            let lo = j.low_rad.max(-std::f64::consts::TAU);
            let hi = j.high_rad.min(std::f64::consts::TAU);
            let m = margin * (hi - lo);
            // map [lo, hi] affinely onto [lo + m, hi - m]
            q[i] = lo + m + (q[i] - lo) * (hi - lo - 2.0 * m) / (hi - lo);
        }
    }
    out
}

/// Random twists with components uniform in `[-scale, scale]` (m/s, rad/s).
pub fn sample_twists(count: usize, seed: u64, scale: f64) -> Vec<Vector6<f64>> {
    let mut runner = runner(seed);
    let s = proptest::array::uniform6(-scale..=scale);
    (0..count)
        .map(|_| {
            Vector6::from(
                s.new_tree(&mut runner)
                    .expect("uniform ranges always sample")
                    .current(),
            )
        })
        .collect()
}

fn runner(seed: u64) -> TestRunner {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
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
    r.step(&Tick::new(0, 0.08), &cmd, &state, &mut out)
        .unwrap_or_else(|e| panic!("{}: step failed at q = {q:?}: {e}", arm.name()));
    out
}

fn sigma_min(jac: &Matrix6xX<f64>) -> f64 {
    jac.clone().svd(false, false).singular_values.min()
}

/// Reasons that mean "the command deliberately differs from the exact solution".
const ALTERED: Reasons = Reasons(
    Reasons::DAMPED.0
        | Reasons::RATE_LIMITED.0
        | Reasons::RESIDUAL.0
        | Reasons::NON_FINITE_INPUT.0
        | Reasons::JOINT_LOCKED.0,
);

fn altered(r: Reasons) -> bool {
    r.0 & ALTERED.0 != 0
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

/// Poses where the arm is singular or nearly so: the all-zero pose, and for the K-1607 the
/// family `q4 = q6 = 0` (roll axes 3, 5 and 7 collinear, rank 5) at random other joints, each
/// also perturbed by 1e-9 to 1e-3 rad.
pub fn singular_poses(arm: &ArmModel, count: usize, seed: u64) -> Vec<DVector<f64>> {
    let n = arm.dof();
    let mut out = vec![DVector::zeros(n)];
    let random = sample_poses(arm, count, seed);
    let perturb = sample_poses(arm, count, seed + 1);
    for (k, q) in random.into_iter().enumerate() {
        let mut s = q.clone();
        if arm.name().starts_with("rrc_k1607") {
            s[3] = 0.0;
            s[5] = 0.0;
        } else {
            s.fill(0.0);
            s[0] = q[0];
        }
        let eps = 10f64.powi(-3 - (k % 7) as i32);
        let mut near = s.clone();
        for i in 0..n {
            let j = &arm.joints()[i];
            let dir = if perturb[k][i] > 0.5 * (j.low_rad + j.high_rad) {
                1.0
            } else {
                -1.0
            };
            near[i] = (s[i] + dir * eps).clamp(j.low_rad, j.high_rad);
        }
        out.push(s);
        out.push(near);
    }
    out
}

fn assert_finite_command(arm: &ArmModel, q: &DVector<f64>, out: &JointCommand) {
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
/// Cartesian direction kept (exact laws: `J qd = s x_dot`).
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
        }
    }
}

/// Every diagnostic is overwritten each cycle and agrees with an independent computation.
pub fn diagnostics_filled(make: Factory, opts: &SuiteOptions) {
    for arm in suite_arms() {
        let n = arm.dof();
        let mut r = make(&arm);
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
            d.reasons = Reasons(u32::MAX);
            out.qd.fill(f64::NAN);
            r.step(&Tick::new(0, 0.08), &cmd, &state, &mut out)
                .expect("step");
            let d = &out.diagnostics;
            assert_finite_command(&arm, q, &out);
            assert!(
                d.at_stop.iter().all(|b| !b),
                "{}: at_stop not reset",
                arm.name()
            );
            let known = Reasons::ALL.iter().fold(0, |a, (r, _)| a | r.0);
            assert_eq!(
                d.reasons.0 & !known,
                0,
                "{}: unknown reason bits {:#x}",
                arm.name(),
                d.reasons.0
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
    match r.step(&Tick::new(0, 0.08), &cmd, &wrong, &mut out) {
        Err(ModuleError::DofMismatch {
            expected: 7,
            got: 6,
        }) => {}
        other => panic!("expected a dof mismatch for a 6-joint state, got {other:?}"),
    }
    let mut short = JointCommand::zeros(8);
    match r.step(&Tick::new(0, 0.08), &cmd, &JointState::zeros(7), &mut short) {
        Err(ModuleError::DofMismatch {
            expected: 7,
            got: 8,
        }) => {}
        other => panic!("expected a dof mismatch for an 8-joint output, got {other:?}"),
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

/// After construction, a step allocates nothing: regular, singular, masked, rate-limited, at a
/// stop and non-finite inputs. The test binary must install
/// [`crate::alloc::CountingAllocator`] as its `#[global_allocator]` (checked).
pub fn allocation_free(make: Factory, _opts: &SuiteOptions) {
    let ((), probe) = crate::alloc::count_allocations(|| drop(std::hint::black_box(Box::new(1u8))));
    assert_eq!(
        probe, 1,
        "install rst_testkit::alloc::CountingAllocator as the global allocator of this test binary"
    );
    for arm in suite_arms() {
        let n = arm.dof();
        let mut r = make(&arm);
        let mut states: Vec<JointState> = sample_poses(&arm, 20, 81)
            .into_iter()
            .map(JointState::at_rest)
            .collect();
        states.extend(
            singular_poses(&arm, 5, 82)
                .into_iter()
                .map(JointState::at_rest),
        );
        let mut at_stop = JointState::at_rest(arm.centers());
        at_stop.q[1] = arm.joints()[1].high_rad;
        states.push(at_stop);
        let mut nan = JointState::at_rest(arm.centers());
        nan.q[0] = f64::NAN;
        states.push(nan);
        let twists = sample_twists(4, 83, 1.0);
        let mut cmds: Vec<TaskCommand> = Vec::new();
        for (k, t) in twists.iter().enumerate() {
            for mask in [TaskMask::FULL, TaskMask::POSITION, TaskMask::ORIENTATION] {
                cmds.push(TaskCommand {
                    twist_por_in_base: if k == 0 { t * 100.0 } else { *t },
                    mask,
                    ..TaskCommand::default()
                });
            }
        }
        let mut out = JointCommand::zeros(n);
        let tick = Tick::new(0, 0.08);
        r.start(&tick).expect("start");
        let (result, count) = crate::alloc::count_allocations(|| {
            for s in &states {
                for c in &cmds {
                    r.step(&tick, c, s, &mut out)?;
                }
            }
            Ok::<(), ModuleError>(())
        });
        result.expect("steps succeed");
        assert_eq!(
            count,
            0,
            "{}: {count} allocations in {} steps",
            arm.name(),
            states.len() * cmds.len()
        );
    }
}

/// Stress: `count` K-1607 poses, a quarter random, a quarter on the singular family
/// `q4 = q6 = 0`, a quarter within 1e-12 to 1e-3 rad of it, and a quarter near the all-zero pose
/// or the `|q3| = 90 deg` family, with twists up to 10 m/s and every task mask class. No panic,
/// no error, no NaN or infinite rate or diagnostic, rates within limits; poses whose Jacobian
/// is singular (`sigma_min < 1e-9`, every 100th pose checked by an independent SVD) are
/// flagged `near_singular` with a reported condition number above 1e6. Returns the number of poses flagged `near_singular`.
pub fn stress_k1607(make: Factory, count: usize) -> usize {
    let arm = k1607();
    let mut r = make(&arm);
    let limits: Vec<f64> = arm.joints().iter().map(|j| j.rate_limit_rad_s).collect();
    let chunk = 1000.min(count.max(1));
    let mut flagged = 0;
    let mut state = JointState::zeros(7);
    let mut out = JointCommand::zeros(7);
    let tick = Tick::new(0, 0.08);
    let mut done = 0;
    let mut seed = 1000;
    while done < count {
        let base = sample_poses(&arm, chunk, seed);
        let other = sample_poses(&arm, chunk, seed + 1);
        let twists = sample_twists(chunk, seed + 2, 1.0);
        seed += 3;
        for k in 0..chunk.min(count - done) {
            let mut q = base[k].clone();
            let eps = 10f64.powi(-3 - (k % 10) as i32);
            match done % 4 {
                0 => {}
                1 => {
                    q[3] = 0.0;
                    q[5] = 0.0;
                }
                2 => {
                    q[3] = -eps * (0.5 + 0.5 * (other[k][0].sin()).abs());
                    q[5] = -eps * (0.5 + 0.5 * (other[k][2].cos()).abs());
                }
                _ => {
                    if k % 2 == 0 {
                        for (i, qi) in q.iter_mut().enumerate() {
                            *qi = eps * other[k][i].sin();
                        }
                    } else {
                        q[2] = std::f64::consts::FRAC_PI_2
                            * if other[k][0] > 0.0 { 1.0 } else { -1.0 };
                        q[1] = std::f64::consts::FRAC_PI_2 + eps * other[k][1].sin();
                        q[3] = -std::f64::consts::FRAC_PI_2 + eps * other[k][3].sin();
                        q[5] = -std::f64::consts::FRAC_PI_2 + eps * other[k][5].sin();
                    }
                }
            }
            for (i, j) in arm.joints().iter().enumerate() {
                q[i] = q[i].clamp(j.low_rad, j.high_rad);
            }
            let twist = twists[k] * 10f64.powi((k % 3) as i32 - 1);
            let mask = match k % 5 {
                3 => TaskMask::POSITION,
                4 => TaskMask::ORIENTATION,
                _ => TaskMask::FULL,
            };
            state.q.copy_from(&q);
            let cmd = TaskCommand {
                twist_por_in_base: twist,
                mask,
                ..TaskCommand::default()
            };
            r.step(&tick, &cmd, &state, &mut out)
                .unwrap_or_else(|e| panic!("step failed at q = {q:?}: {e}"));
            assert_finite_command(&arm, &q, &out);
            for (v, lim) in out.qd.iter().zip(&limits) {
                assert!(
                    v.abs() <= lim * (1.0 + 1e-12),
                    "rate {v} above {lim} at q = {q:?}"
                );
            }
            let d = &out.diagnostics;
            if d.reasons.contains(Reasons::NEAR_SINGULAR) {
                flagged += 1;
            }
            if done % 100 == 1 && mask == TaskMask::FULL {
                let jac = jacobian(&arm, q.as_slice()).expect("finite");
                if sigma_min(&jac) < 1e-9 {
                    assert!(
                        d.reasons.contains(Reasons::NEAR_SINGULAR) && d.condition > 1e6,
                        "singular pose {q:?} not flagged: {:?}, condition {}",
                        d.reasons.names().collect::<Vec<_>>(),
                        d.condition
                    );
                }
            }
            done += 1;
        }
    }
    flagged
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
}

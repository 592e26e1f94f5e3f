//! The joint form of cooperative control (`CooperativeJoint`, issue 16): the stacked task of a
//! K-1607 and a Franka Panda holding one object, resolved over their 14 joints at once.
//!
//! (a) on feasible tasks the stacked rates meet the relative and the absolute task;
//! (b) they are of least A-norm: any null-space motion of the stacked Jacobian adds to it;
//! (c) with unit weights, no damping and held grasps they are the per-arm form's rates (the
//!     `Cooperative` twists through each arm's pseudoinverse);
//! (d) with arm 0 at a singular pose the absolute task is infeasible, and the relative task is
//!     still met while the absolute one is met as well as it can be;
//! (e) a grasp beyond its bound stops with the per-arm form's message;
//! and the rate scaling, the diagnostics and the parameter checks.
//!
//! Tolerances: the Jacobian entries are of order 1 (m/rad, rad/rad) and the targets of order
//! 0.1 (m/s, rad/s); the solve factors `J W J^T` (condition number squared, up to ~1e4 at the
//! poses kept here), so its rounding is ~1e-16 * 1e4 * 0.1 ~ 1e-13, and `1e-9` leaves four
//! orders of magnitude while a wrong term (a task left out, the wrong level first, a damped
//! projector) is of order 1e-3 or more.

use nalgebra::{DMatrix, DVector, Isometry3, Vector3};
use proptest::prelude::*;
use rst_coordinate::testing::{assert_bound_exceeded, ObjectSource, Outs, TwoArms};
use rst_coordinate::{
    space::CooperativeSpace, Cooperative, CooperativeJoint, JointParams, Params, CONDITION_WARNING,
};
use rst_core::{
    CommandStatus, Coordinator, Diagnostics, JointCoordinator, JointFlags, Module, ModuleError,
    PoseJacobian, Reasons, TaskCommand, Tick, Twist,
};
use rst_kinematics::{pose_error, ArmModel};
use rst_testkit::{arb_q, arm_path, k1607};
use std::ops::{Deref, DerefMut};
use std::sync::OnceLock;

/// Agreement of the solve with the tasks it meets exactly (see the module doc).
const TOL: f64 = 1e-9;

fn models() -> &'static [ArmModel; 2] {
    static M: OnceLock<[ArmModel; 2]> = OnceLock::new();
    M.get_or_init(|| {
        [
            k1607(),
            ArmModel::from_ron_file(arm_path("franka_panda.ron")).expect("shipped Panda loads"),
        ]
    })
}

/// A K-1607 (arm 0) and a Panda (arm 1) holding an object, the joint form built on them, and
/// the stacked task it solves.
struct Rig(TwoArms);

impl Deref for Rig {
    type Target = TwoArms;
    fn deref(&self) -> &TwoArms {
        &self.0
    }
}

impl DerefMut for Rig {
    fn deref_mut(&mut self) -> &mut TwoArms {
        &mut self.0
    }
}

impl Rig {
    /// The arms at `q`, holding the object with grasps such that arm 1 is `offset` off its
    /// grasp (`T_1 = T_o G_1 offset`).
    fn new(q: [&[f64]; 2], offset: Isometry3<f64>) -> Self {
        let bases = [
            Isometry3::new(Vector3::new(0.0, 0.55, 0.0), Vector3::new(0.0, 0.0, -0.5)),
            Isometry3::new(Vector3::new(0.1, -0.5, 0.05), Vector3::new(0.05, 0.0, 0.6)),
        ];
        let [k1607, panda] = models();
        Self(TwoArms::holding(
            ["k1607", "panda"],
            [k1607, panda],
            bases,
            q,
            offset,
        ))
    }

    fn joint(&self, twist: Twist, params: &Params, joint: &JointParams) -> CooperativeJoint {
        let limits = self
            .dofs()
            .iter()
            .map(|&n| vec![f64::INFINITY; n])
            .collect();
        self.joint_with_limits(twist, params, joint, limits)
    }

    fn joint_with_limits(
        &self,
        twist: Twist,
        params: &Params,
        joint: &JointParams,
        limits: Vec<Vec<f64>>,
    ) -> CooperativeJoint {
        CooperativeJoint::new(
            self.arms(),
            limits,
            Box::new(ObjectSource::constant(twist)),
            params,
            joint,
        )
        .expect("a valid joint coordinator")
    }

    fn step_joint(&self, c: &mut CooperativeJoint) -> Result<(TaskCommand, Outs), ModuleError> {
        let mut object = TaskCommand::default();
        let mut out = Outs::new(&self.dofs());
        c.step(&Tick::new(2, 0.01), &self.inputs, &mut object, &mut out)?;
        Ok((object, out))
    }

    /// The stacked task, computed here from the space: `(J_R, x_R, J_A)`.
    fn task(&self, params: &Params) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>) {
        let mut space =
            CooperativeSpace::new(self.grasps.to_vec(), &self.dofs()).expect("valid grasps");
        let jw = [self.jac_world(0), self.jac_world(1)];
        let refs = [&jw[0], &jw[1]];
        let por = self.por();
        let mut j_rel = space.jacobian_zeros();
        space
            .relative_jacobian(&por, &refs, 1, &mut j_rel)
            .expect("shapes match");
        let mut j_abs = space.jacobian_zeros();
        space
            .absolute_jacobian(&por, &refs, &mut j_abs)
            .expect("shapes match");
        let e = pose_error(&space.held_relative(1), &space.relative_pose(&por, 1));
        let x_rel = DVector::from_fn(6, |r, _| {
            e[r] * if r < 3 {
                params.position_gain_per_s
            } else {
                params.attitude_gain_per_s
            }
        });
        (j_rel, x_rel, j_abs)
    }
}

/// Smallest singular value of an arm's Jacobian.
fn sigma_min(kin: &PoseJacobian) -> f64 {
    kin.jac_por_in_base
        .clone()
        .svd(false, false)
        .singular_values
        .min()
}

/// An orthonormal basis of the null space of `s` (its right singular vectors of singular
/// value below `1e-9` of the largest, from the SVD of `s` padded with zero rows to a square),
/// as columns.
fn null_space(s: &DMatrix<f64>) -> DMatrix<f64> {
    let n = s.ncols();
    let mut square = DMatrix::zeros(n, n);
    square.rows_mut(0, s.nrows()).copy_from(s);
    let svd = square.svd(false, true);
    let v_t = svd.v_t.expect("asked for");
    let top = svd.singular_values.max();
    let cols: Vec<_> = (0..n)
        .filter(|&k| svd.singular_values[k] <= 1e-9 * top)
        .map(|k| v_t.row(k).transpose())
        .collect();
    DMatrix::from_columns(&cols)
}

fn stack(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut s = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols());
    s.rows_mut(0, a.nrows()).copy_from(a);
    s.rows_mut(a.nrows(), b.nrows()).copy_from(b);
    s
}

fn exact() -> JointParams {
    JointParams {
        damping: 0.0,
        weights: None,
    }
}

fn loose() -> Params {
    Params {
        max_grasp_error_m: 0.5,
        max_grasp_error_rad: 1.0,
        ..Params::default()
    }
}

fn arb_offset() -> impl Strategy<Value = Isometry3<f64>> {
    (
        prop::array::uniform3(-0.004..0.004f64),
        prop::array::uniform3(-0.02..0.02f64),
    )
        .prop_map(|(p, r)| Isometry3::new(Vector3::from(p), Vector3::from(r)))
}

fn arb_twist() -> impl Strategy<Value = Twist> {
    prop::array::uniform6(-0.1..0.1f64).prop_map(Twist::from)
}

fn arb_qs() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (arb_q(&models()[0]), arb_q(&models()[1]))
}

/// Both arms well away from their singular poses (the feasible cases).
fn feasible(r: &Rig) -> bool {
    r.inputs.kinematics.iter().all(|k| sigma_min(k) > 0.05)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// (a) On feasible tasks (both arms away from singular poses, damping 0), the stacked joint
    /// rates meet the relative task `J_R qd = x_R` and the absolute task `J_A qd = V_o`.
    #[test]
    fn feasible_tasks_are_met_by_the_stacked_rates(
        (q0, q1) in arb_qs(),
        offset in arb_offset(),
        twist in arb_twist(),
    ) {
        let r = Rig::new([&q0, &q1], offset);
        prop_assume!(feasible(&r));
        let params = loose();
        let mut c = r.joint(twist, &params, &exact());
        let (object, out) = r.step_joint(&mut c).unwrap();
        prop_assert_eq!(object.twist_por_in_base, twist);
        let qd = out.qd();
        let (j_rel, x_rel, j_abs) = r.task(&params);
        let rel = (&j_rel * &qd - &x_rel).amax();
        let abs = (&j_abs * &qd - DVector::from_column_slice(twist.as_slice())).amax();
        prop_assert!(rel < TOL, "relative task missed by {rel:e}");
        prop_assert!(abs < TOL, "absolute task missed by {abs:e}");
        prop_assert!(x_rel.norm() > 1e-5, "the relative target is not trivial");
        let d = &out.joints[0].diagnostics;
        prop_assert_eq!(d.rate_scale, 1.0);
        prop_assert!(!d.reasons.contains(Reasons::RESIDUAL), "{:?}", d.reasons);
        prop_assert!(d.residual < TOL);
        // each arm's share is the twist its rates give, in its base
        for i in 0..2 {
            let qd_i = &out.joints[i].qd;
            let share = &r.inputs.kinematics[i].jac_por_in_base * qd_i;
            prop_assert!((out.commands[i].twist_por_in_base - share).amax() < 1e-15);
        }
    }

    /// (b) Minimality: adding any motion of the stacked Jacobian's null space to the rates
    /// increases their A-weighted norm `qd^T A qd` (random weights; with and without damping:
    /// the rates are `W S^T y`, A-orthogonal to that null space, either way).
    #[test]
    fn null_space_motion_increases_the_weighted_norm(
        (q0, q1) in arb_qs(),
        offset in arb_offset(),
        twist in arb_twist(),
        weights in prop::collection::vec(0.2..5.0f64, 14),
        coefficients in prop::array::uniform2(-1.0..1.0f64),
        damped in any::<bool>(),
    ) {
        let r = Rig::new([&q0, &q1], offset);
        prop_assume!(feasible(&r));
        prop_assume!(coefficients[0].abs() + coefficients[1].abs() > 1e-3);
        let params = loose();
        let joint = JointParams {
            damping: if damped { 1e-3 } else { 0.0 },
            weights: Some(vec![weights[..7].to_vec(), weights[7..].to_vec()]),
        };
        let mut c = r.joint(twist, &params, &joint);
        let (_, out) = r.step_joint(&mut c).unwrap();
        let qd = out.qd();
        let (j_rel, _, j_abs) = r.task(&params);
        let null = null_space(&stack(&j_rel, &j_abs));
        prop_assert_eq!(null.ncols(), 2);
        let a = DVector::from_vec(weights.clone());
        let norm = |v: &DVector<f64>| v.component_mul(v).dot(&a);
        for scale in [1e-4, 1.0, 1e3] {
            let z = &null * DVector::from_column_slice(&coefficients) * scale;
            let cross = qd.component_mul(&z).dot(&a);
            prop_assert!(
                cross.abs() <= 1e-9 * norm(&qd).sqrt() * norm(&z).sqrt(),
                "qd is not A-orthogonal to the null space: {cross:e}"
            );
            prop_assert!(norm(&(&qd + &z)) > norm(&qd));
        }
    }

    /// (c) Invariance: with unit weights, no damping and held grasps, the joint form's rates
    /// are the per-arm form's (the `Cooperative` twists resolved by each arm's pseudoinverse):
    /// the map from the arms' POR twists to the relative and absolute twists is invertible, so
    /// the stacked least-norm problem decouples into the arms' own.
    #[test]
    fn with_unit_weights_the_joint_form_equals_the_per_arm_form(
        (q0, q1) in arb_qs(),
        twist in arb_twist(),
    ) {
        let r = Rig::new([&q0, &q1], Isometry3::identity());
        prop_assume!(feasible(&r));
        let params = Params::default();
        let mut joint = r.joint(twist, &params, &exact());
        let (_, out) = r.step_joint(&mut joint).unwrap();

        let mut per_arm =
            Cooperative::new(r.arms(), Box::new(ObjectSource::constant(twist)), &params).unwrap();
        let mut object = TaskCommand::default();
        let mut commands = Outs::new(&r.dofs());
        per_arm
            .step(&Tick::new(2, 0.01), &r.inputs, &mut object, &mut commands)
            .unwrap();
        for i in 0..2 {
            let jac = &r.inputs.kinematics[i].jac_por_in_base;
            let pinv = jac.clone().pseudo_inverse(1e-12).unwrap();
            let twist_i = &commands.commands[i].twist_por_in_base;
            let qd = &pinv * twist_i;
            let diff = (&out.joints[i].qd - &qd).amax();
            prop_assert!(diff < TOL, "arm {i}: the forms differ by {diff:e}");
            let share = (out.commands[i].twist_por_in_base - twist_i).amax();
            prop_assert!(share < TOL, "arm {i}: the shares differ by {share:e}");
            prop_assert_eq!(out.commands[i].status, commands.commands[i].status);
            prop_assert_eq!(out.commands[i].goal_in_base, commands.commands[i].goal_in_base);
        }
    }
}

/// A singular pose of the K-1607: elbow and wrist straight (joints 4 and 6 at 0), where its POR
/// cannot move along the arm (the smallest singular value is 0 to rounding).
const K1607_SINGULAR: [f64; 7] = [0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0];
const PANDA_Q: [f64; 7] = [0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5];

/// (d) Priority: with arm 0 at a singular pose, no joint motion keeping the grasp gives every
/// object twist. The relative task is still met (to 1e-6, damping 0), and the absolute one as
/// well as it can be: its twist is the projection of `V_o` on what the joints can give while
/// holding the grasp. One level for both tasks (the stacked least squares `S^+ x`) would break
/// the grasp instead.
#[test]
fn an_infeasible_absolute_task_keeps_the_relative_one() {
    let offset = Isometry3::new(
        Vector3::new(0.003, -0.002, 0.001),
        Vector3::new(0.01, 0.0, -0.01),
    );
    let r = Rig::new([&K1607_SINGULAR, &PANDA_Q], offset);
    assert!(sigma_min(&r.inputs.kinematics[0]) < 1e-12);
    assert!(sigma_min(&r.inputs.kinematics[1]) > 0.05);
    let twist = Twist::new(0.05, -0.03, 0.02, 0.1, 0.05, -0.08);
    let params = loose();
    let (j_rel, x_rel, j_abs) = r.task(&params);
    let x_abs = DVector::from_column_slice(twist.as_slice());

    // the best absolute twist that keeps the relative task: over qd = J_R^+ x_R + N z
    let best = {
        let qd1 = j_rel.clone().pseudo_inverse(1e-12).unwrap() * &x_rel;
        let null = null_space(&j_rel);
        let projected = &j_abs * &null;
        let z = projected.clone().pseudo_inverse(1e-8).unwrap() * (&x_abs - &j_abs * &qd1);
        &j_abs * (qd1 + &null * z)
    };
    assert!(
        (&best - &x_abs).norm() > 1e-3,
        "the absolute task is infeasible here"
    );
    // one level for both would not keep the grasp
    let s = stack(&j_rel, &j_abs);
    let x = DVector::from_iterator(12, x_rel.iter().chain(x_abs.iter()).copied());
    let one_level = s.clone().pseudo_inverse(1e-12).unwrap() * &x;
    assert!((&j_rel * &one_level - &x_rel).amax() > 1e-4);

    let mut c = r.joint(twist, &params, &exact());
    let (_, out) = r.step_joint(&mut c).unwrap();
    let qd = out.qd();
    let rel = (&j_rel * &qd - &x_rel).amax();
    assert!(rel < 1e-6, "relative task missed by {rel:e}");
    let abs = (&j_abs * &qd - &best).amax();
    assert!(abs < 1e-6, "absolute task {abs:e} from the best it can be");
    assert!(qd.amax() < 10.0, "bounded rates: {}", qd.amax());
    let d = &out.joints[0].diagnostics;
    assert!(
        d.reasons.contains(Reasons::NEAR_SINGULAR),
        "{:?}",
        d.reasons
    );
    assert!(d.reasons.contains(Reasons::RESIDUAL), "{:?}", d.reasons);
    assert!(d.sigma_min < 1e-6, "{}", d.sigma_min);

    // with the default damping the relative task is met as well, the absolute one near its best
    let mut c = r.joint(twist, &params, &JointParams::default());
    let (_, out) = r.step_joint(&mut c).unwrap();
    let qd = out.qd();
    let rel = (&j_rel * &qd - &x_rel).amax();
    assert!(rel < 1e-6, "damped: relative task missed by {rel:e}");
    let abs = (&j_abs * &qd - &best).amax();
    assert!(abs < 1e-4, "damped: absolute task {abs:e} from its best");
}

/// (e) A grasp beyond its bound stops the joint form with the per-arm form's message.
#[test]
fn a_grasp_beyond_its_bound_returns_bound_exceeded() {
    let q0 = [0.1, 0.6, -0.2, -1.2, 0.3, -0.8, 0.2];
    let params = Params {
        max_grasp_error_m: 0.01,
        ..Params::default()
    };
    let r = Rig::new([&q0, &PANDA_Q], Isometry3::translation(0.0, 0.02, 0.0));
    let mut inputs = r;
    inputs.inputs.states[1].flags[3] = JointFlags::AT_HIGH_STOP;
    let mut c = inputs.joint(Twist::zeros(), &params, &JointParams::default());
    assert_bound_exceeded(
        inputs.step_joint(&mut c).map(|_| ()),
        "cooperative_joint",
        &[
            "grasp of arm `panda` relative to arm `k1607` cannot be held",
            "relative grasp position error 20.000 mm exceeds its bound 10 mm",
            "joint 4 at its stop",
            "smallest singular value",
        ],
    );
    // the per-arm form says the same
    let mut per_arm = Cooperative::new(
        inputs.arms(),
        Box::new(ObjectSource::constant(Twist::zeros())),
        &params,
    )
    .unwrap();
    let mut object = TaskCommand::default();
    let mut out = Outs::new(&inputs.dofs());
    let e = per_arm
        .step(&Tick::new(2, 0.01), &inputs.inputs, &mut object, &mut out)
        .unwrap_err();
    let joint_message = match inputs.step_joint(&mut c) {
        Err(ModuleError::BoundExceeded { message, .. }) => message,
        other => panic!("{:?}", other.map(|_| ())),
    };
    assert_eq!(e.to_string(), format!("cooperative: {joint_message}"));
    // within the bound it steps
    let r = Rig::new([&q0, &PANDA_Q], Isometry3::translation(0.0, 0.005, 0.0));
    let mut c = r.joint(Twist::zeros(), &params, &JointParams::default());
    assert!(r.step_joint(&mut c).is_ok());
}

/// A joint beyond its rate limit scales every arm's rates by one factor: the relative and the
/// absolute twist keep their direction (the relative task is scaled, not broken).
#[test]
fn rate_limits_scale_all_arms_together() {
    let q0 = [0.1, 0.6, -0.2, -1.2, 0.3, -0.8, 0.2];
    let r = Rig::new(
        [&q0, &PANDA_Q],
        Isometry3::translation(0.004, -0.003, 0.002),
    );
    let twist = Twist::new(0.2, -0.1, 0.1, 0.3, 0.2, -0.2);
    let params = loose();
    let mut free = r.joint(twist, &params, &exact());
    let (_, unscaled) = r.step_joint(&mut free).unwrap();
    let limit = 0.5 * unscaled.qd().amax();
    let limits = vec![vec![limit; 7], vec![limit; 7]];
    let mut c = r.joint_with_limits(twist, &params, &exact(), limits);
    let (_, out) = r.step_joint(&mut c).unwrap();
    let scale = out.joints[0].diagnostics.rate_scale;
    assert!((scale - 0.5).abs() < 1e-12, "{scale}");
    assert!(out.qd().amax() <= limit);
    assert!((out.qd() - unscaled.qd() * scale).amax() < 1e-15);
    for j in &out.joints {
        assert_eq!(j.diagnostics.rate_scale, scale);
        assert!(j.diagnostics.reasons.contains(Reasons::RATE_LIMITED));
    }
    let (j_rel, x_rel, _) = r.task(&params);
    assert!((&j_rel * out.qd() - &x_rel * scale).amax() < TOL);
    assert!(out.joints[0].diagnostics.residual > 1e-3);
}

/// The diagnostics: with `Exact` the level singular values are those of an SVD; `Cheap` gives
/// bit-identical rates and reasons; weights are each arm's; damping is reported and flagged.
#[test]
fn diagnostics_are_exact_on_request_and_never_change_the_rates() {
    let q0 = [0.1, 0.6, -0.2, -1.2, 0.3, -0.8, 0.2];
    let r = Rig::new([&q0, &PANDA_Q], Isometry3::translation(0.002, 0.0, 0.001));
    let twist = Twist::new(0.02, -0.01, 0.03, 0.05, 0.0, -0.04);
    let params = loose();
    let weights = vec![
        vec![1.0, 2.0, 1.0, 3.0, 1.0, 1.0, 0.5],
        vec![1.0, 1.0, 4.0, 1.0, 1.0, 2.0, 1.0],
    ];
    let joint = JointParams {
        damping: 1e-3,
        weights: Some(weights.clone()),
    };
    let mut cheap = r.joint(twist, &params, &joint);
    let mut exact = r.joint(twist, &params, &joint);
    exact.set_diagnostics(Diagnostics::Exact);
    let (_, a) = r.step_joint(&mut cheap).unwrap();
    let (_, b) = r.step_joint(&mut exact).unwrap();
    for ((a, b), w) in a.joints.iter().zip(&b.joints).zip(&weights) {
        assert_eq!(a.qd, b.qd);
        assert_eq!(a.diagnostics.reasons, b.diagnostics.reasons);
        assert_eq!(a.diagnostics.weights.as_slice(), w.as_slice());
        assert_eq!(b.diagnostics.damping, 1e-3);
        assert!(b.diagnostics.reasons.contains(Reasons::DAMPED));
    }
    // the levels' weighted Jacobians J_R W^1/2 and J_A W^1/2 P
    let (j_rel, _, j_abs) = r.task(&params);
    let w_sqrt = DVector::from_iterator(14, weights.iter().flatten().map(|a| 1.0 / a.sqrt()));
    let scale = |j: &DMatrix<f64>| {
        let mut j = j.clone();
        for (k, mut col) in j.column_iter_mut().enumerate() {
            col *= w_sqrt[k];
        }
        j
    };
    let (rel_w, abs_w) = (scale(&j_rel), scale(&j_abs));
    let null = null_space(&rel_w);
    let projected = &abs_w * &null * null.transpose();
    let s1 = rel_w.svd(false, false).singular_values;
    let s2 = projected.svd(false, false).singular_values;
    let sigma = s1.min().min(s2.min());
    let condition = (s1.max() / s1.min()).max(s2.max() / s2.min());
    let d = &b.joints[1].diagnostics;
    assert!(
        (d.sigma_min - sigma).abs() < 1e-9 * sigma,
        "{} vs {sigma}",
        d.sigma_min
    );
    assert!(
        (d.condition - condition).abs() < 1e-9 * condition,
        "{} vs {condition}",
        d.condition
    );
    let manipulability: f64 = s1.iter().chain(s2.iter()).product();
    assert!((d.manipulability - manipulability).abs() < 1e-9 * manipulability);
    assert_eq!(
        d.reasons.contains(Reasons::NEAR_SINGULAR),
        condition > CONDITION_WARNING
    );
    // the cheap level-1 estimates bound the exact ones
    let c = &a.joints[1].diagnostics;
    assert!(condition < CONDITION_WARNING, "the cheap path applies here");
    assert_ne!(c.sigma_min, d.sigma_min, "the cheap path ran");
    assert!(c.sigma_min >= d.sigma_min * (1.0 - 1e-12));
    assert!(c.condition <= d.condition * (1.0 + 1e-12));
    assert!((c.manipulability - d.manipulability).abs() < 1e-9 * d.manipulability);
}

/// A non-finite object twist gives every arm zero rates, flagged, and its share the object's
/// status.
#[test]
fn a_non_finite_target_gives_zero_rates() {
    let q0 = [0.1, 0.6, -0.2, -1.2, 0.3, -0.8, 0.2];
    let r = Rig::new([&q0, &PANDA_Q], Isometry3::identity());
    let twist = Twist::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut c = r.joint(twist, &loose(), &JointParams::default());
    let (_, out) = r.step_joint(&mut c).unwrap();
    for i in 0..2 {
        assert!(out.joints[i].qd.iter().all(|v| *v == 0.0));
        assert!(out.joints[i]
            .diagnostics
            .reasons
            .contains(Reasons::NON_FINITE_INPUT));
        assert_eq!(out.commands[i].twist_por_in_base, Twist::zeros());
        assert_eq!(out.commands[i].status, CommandStatus::Cruise);
    }
}

/// Wrong weights, limits and arm counts are refused naming the field; wrong output sizes are a
/// dof mismatch.
#[test]
fn bad_construction_and_wrong_sizes_are_refused() {
    let q0 = [0.1, 0.6, -0.2, -1.2, 0.3, -0.8, 0.2];
    let r = Rig::new([&q0, &PANDA_Q], Isometry3::identity());
    let build = |limits: Vec<Vec<f64>>, joint: &JointParams| {
        CooperativeJoint::new(
            r.arms(),
            limits,
            Box::new(ObjectSource::constant(Twist::zeros())),
            &Params::default(),
            joint,
        )
    };
    let field = |e: Result<CooperativeJoint, ModuleError>| match e {
        Err(ModuleError::InvalidParam { field, .. }) => field,
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted"),
    };
    let limits = || vec![vec![1.0; 7], vec![1.0; 7]];
    assert_eq!(
        field(build(vec![vec![1.0; 7]], &JointParams::default())),
        "rate_limits_rad_s"
    );
    assert_eq!(
        field(build(
            vec![vec![1.0; 7], vec![1.0; 6]],
            &JointParams::default()
        )),
        "rate_limits_rad_s[1]"
    );
    let mut zero = limits();
    zero[0][2] = 0.0;
    assert_eq!(
        field(build(zero, &JointParams::default())),
        "rate_limits_rad_s[0][2]"
    );
    let short = JointParams {
        weights: Some(vec![vec![1.0; 7], vec![1.0; 8]]),
        ..JointParams::default()
    };
    assert_eq!(field(build(limits(), &short)), "weights[1]");
    let negative = JointParams {
        damping: f64::NAN,
        ..JointParams::default()
    };
    assert_eq!(field(build(limits(), &negative)), "damping");
    let one = CooperativeJoint::new(
        r.arms()[..1].to_vec(),
        vec![vec![1.0; 7]],
        Box::new(ObjectSource::constant(Twist::zeros())),
        &Params::default(),
        &JointParams::default(),
    );
    assert_eq!(field(one), "arms");

    let mut c = build(limits(), &JointParams::default()).unwrap();
    assert_eq!(c.arms(), 2);
    let mut object = TaskCommand::default();
    let mut out = Outs::new(&[7, 6]);
    let e = c
        .step(&Tick::new(0, 0.01), &r.inputs, &mut object, &mut out)
        .unwrap_err();
    assert!(
        matches!(
            e,
            ModuleError::DofMismatch {
                expected: 7,
                got: 6
            }
        ),
        "{e:?}"
    );
    // the gains are checked against the period at start
    let fast = Params {
        position_gain_per_s: 200.0,
        ..Params::default()
    };
    let mut c = CooperativeJoint::new(
        r.arms(),
        limits(),
        Box::new(ObjectSource::constant(Twist::zeros())),
        &fast,
        &JointParams::default(),
    )
    .unwrap();
    assert!(c.start(&Tick::new(0, 0.01)).is_err());
    assert!(c.start(&Tick::new(0, 0.001)).is_ok());
}

//! The cooperative task space (`rst_coordinate::space`) against central finite differences of
//! its own poses, on two and three different arms (K-1607, Franka Panda, KUKA iiwa 14) at random
//! joint angles, base poses and grasps.
//!
//! Finite differences (STYLE §8): step `h = 1e-6` per joint; linear rows
//! `(p(q+h) - p(q-h)) / 2h`, angular rows `rotvec(R(q+h) R(q-h)^T) / 2h`. The entries are at
//! most ~2 (m/rad and rad/rad). Truncation error is `h^2 |f'''| / 6 ~ 1e-12`; rounding is
//! `eps |pose| / h ~ 2.2e-16 * 3 / 1e-6 ~ 1e-9` (positions up to ~3 m, plus the kinematics'
//! own rounding). The tolerance `FD_TOL = 1e-7` (absolute, i.e. ~1e-7 relative to entries of
//! order 1) leaves two orders of magnitude over that while a missing term (the `w_0 x d` of the
//! relative Jacobian, the exact-versus-mean angular rows of the absolute one) is of order
//! 0.1..1. Where the object estimates are near half a turn apart the absolute orientation is not
//! differentiable (the principal log jumps), so the random cases keep their relative angles
//! below `MAX_ESTIMATE_ANGLE_RAD`; `pi` itself is tested for finiteness.

use nalgebra::{DMatrix, Isometry3, Matrix6xX, Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rst_coordinate::space::{
    pair_absolute_jacobian, pair_absolute_pose, pair_relative_jacobian, pair_relative_pose,
    CooperativeSpace, SpaceError,
};
use rst_coordinate::testing::jac_in_world;
use rst_kinematics::{forward_kinematics, jacobian, rotation_vector, ArmModel};
use rst_testkit::{arb_q, arm_path, k1607};
use std::f64::consts::PI;
use std::fmt;
use std::sync::OnceLock;

/// Finite-difference step per joint \[rad\].
const H: f64 = 1e-6;
/// Max abs difference between an analytic Jacobian and its central FD (see the module doc).
const FD_TOL: f64 = 1e-7;
/// Agreement of two exact evaluations of the same quantity (different operation order).
const SAME_TOL: f64 = 1e-12;
/// Largest angle between object estimates in the random FD cases \[rad\] (pi - 0.14).
const MAX_ESTIMATE_ANGLE_RAD: f64 = 3.0;

fn k1607_model() -> &'static ArmModel {
    static M: OnceLock<ArmModel> = OnceLock::new();
    M.get_or_init(k1607)
}

fn panda_model() -> &'static ArmModel {
    static M: OnceLock<ArmModel> = OnceLock::new();
    M.get_or_init(|| {
        ArmModel::from_ron_file(arm_path("franka_panda.ron")).expect("shipped Panda loads")
    })
}

fn iiwa_model() -> &'static ArmModel {
    static M: OnceLock<ArmModel> = OnceLock::new();
    M.get_or_init(|| {
        ArmModel::from_ron_file(arm_path("kuka_iiwa14.ron")).expect("shipped iiwa loads")
    })
}

/// Arms placed in `world`.
struct Rig {
    models: Vec<&'static ArmModel>,
    world_from_base: Vec<Isometry3<f64>>,
}

impl Rig {
    fn dofs(&self) -> Vec<usize> {
        self.models.iter().map(|m| m.dof()).collect()
    }

    /// `f(model, q_i, world_from_base)` of every arm i, `q_i` its joints out of the stacked `q`.
    fn each<T>(&self, q: &[f64], f: impl Fn(&ArmModel, &[f64], &Isometry3<f64>) -> T) -> Vec<T> {
        let mut at = 0;
        self.models
            .iter()
            .zip(&self.world_from_base)
            .map(|(m, b)| {
                let qi = &q[at..at + m.dof()];
                at += m.dof();
                f(m, qi, b)
            })
            .collect()
    }

    /// `world_from_por` of every arm at the stacked `q`.
    fn por(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        self.each(q, |m, qi, b| {
            b * forward_kinematics(m, qi).expect("q within range")
        })
    }

    /// Every arm's POR Jacobian rotated into `world`.
    fn jac_world(&self, q: &[f64]) -> Vec<Matrix6xX<f64>> {
        self.each(q, |m, qi, b| {
            jac_in_world(b, &jacobian(m, qi).expect("q within range"))
        })
    }
}

/// The models by name and the bases (a failing case's inputs).
impl fmt::Debug for Rig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = self.models.iter().map(|m| m.name()).collect();
        f.debug_struct("Rig")
            .field("models", &names)
            .field("world_from_base", &self.world_from_base)
            .finish()
    }
}

/// Central FD Jacobian (6 x q.len()) of a pose function of the stacked joints.
fn fd(q: &[f64], mut pose: impl FnMut(&[f64]) -> Isometry3<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(6, q.len());
    let mut qp = q.to_vec();
    for k in 0..q.len() {
        qp[k] = q[k] + H;
        let plus = pose(&qp);
        qp[k] = q[k] - H;
        let minus = pose(&qp);
        qp[k] = q[k];
        let dp = (plus.translation.vector - minus.translation.vector) / (2.0 * H);
        let dr = rotation_vector(&(plus.rotation * minus.rotation.inverse())) / (2.0 * H);
        for r in 0..3 {
            out[(r, k)] = dp[r];
            out[(r + 3, k)] = dr[r];
        }
    }
    out
}

/// Largest absolute entry difference and where it is.
fn worst(a: &DMatrix<f64>, b: &DMatrix<f64>) -> (f64, (usize, usize)) {
    assert_eq!(a.shape(), b.shape());
    let mut w = (0.0, (0, 0));
    for c in 0..a.ncols() {
        for r in 0..a.nrows() {
            let d = (a[(r, c)] - b[(r, c)]).abs();
            if d > w.0 || d.is_nan() {
                w = (d, (r, c));
            }
        }
    }
    w
}

fn assert_matches_fd(what: &str, analytic: &DMatrix<f64>, fd: &DMatrix<f64>) {
    let (err, at) = worst(analytic, fd);
    assert!(
        err <= FD_TOL,
        "{what}: differs from finite differences by {err:e} at {at:?}: analytic {}, fd {}",
        analytic[at],
        fd[at]
    );
}

/// Pose difference: position distance \[m\] plus rotation angle \[rad\].
fn pose_distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    (a.translation.vector - b.translation.vector).norm() + a.rotation.angle_to(&b.rotation)
}

/// Largest angle between arm 0's object estimate and another's.
fn max_estimate_angle(space: &CooperativeSpace, por: &[Isometry3<f64>]) -> f64 {
    let e0 = space.object_estimate(0, &por[0]);
    (1..por.len())
        .map(|i| {
            e0.rotation
                .angle_to(&space.object_estimate(i, &por[i]).rotation)
        })
        .fold(0.0, f64::max)
}

/// Isometries with translation in `[-m, m]^3` \[m\] and rotation vector in `[-r, r]^3` \[rad\].
fn arb_isometry(m: f64, r: f64) -> impl Strategy<Value = Isometry3<f64>> {
    (prop::array::uniform3(-m..=m), prop::array::uniform3(-r..=r))
        .prop_map(|(t, w)| Isometry3::new(Vector3::from(t), Vector3::from(w)))
}

/// K-1607 and Panda joints, stacked.
fn arb_q2() -> impl Strategy<Value = Vec<f64>> {
    (arb_q(k1607_model()), arb_q(panda_model())).prop_map(|(a, b)| [a, b].concat())
}

/// K-1607, Panda and iiwa joints, stacked.
fn arb_q3() -> impl Strategy<Value = Vec<f64>> {
    (
        arb_q(k1607_model()),
        arb_q(panda_model()),
        arb_q(iiwa_model()),
    )
        .prop_map(|(a, b, c)| [a, b, c].concat())
}

/// A K-1607 and a Panda on bases as [`arb_isometry`]`(1.0, pi)`, and their stacked joints.
fn arb_rig2() -> impl Strategy<Value = (Rig, Vec<f64>)> {
    (arb_q2(), arb_isometry(1.0, PI), arb_isometry(1.0, PI))
        .prop_map(|(q, b0, b1)| (rig2(b0, b1), q))
}

fn rig2(b0: Isometry3<f64>, b1: Isometry3<f64>) -> Rig {
    Rig {
        models: vec![k1607_model(), panda_model()],
        world_from_base: vec![b0, b1],
    }
}

/// A K-1607, a Panda and an iiwa on bases as [`arb_isometry`]`(1.0, pi)`, and their stacked
/// joints.
fn arb_rig3() -> impl Strategy<Value = (Rig, Vec<f64>)> {
    (arb_q3(), prop::array::uniform3(arb_isometry(1.0, PI))).prop_map(|(q, b)| (rig3(b), q))
}

fn rig3(bases: [Isometry3<f64>; 3]) -> Rig {
    Rig {
        models: vec![k1607_model(), panda_model(), iiwa_model()],
        world_from_base: bases.to_vec(),
    }
}

/// The space's absolute Jacobian at `q` matches its FD (`what` names the check).
fn assert_absolute_matches_fd(what: &str, rig: &Rig, space: &mut CooperativeSpace, q: &[f64]) {
    let por = rig.por(q);
    let jac = rig.jac_world(q);
    let refs: Vec<&Matrix6xX<f64>> = jac.iter().collect();
    let mut out = space.jacobian_zeros();
    space
        .absolute_jacobian(&por, &refs, &mut out)
        .expect("shapes match");
    let numeric = fd(q, |qp| space.absolute_pose(&rig.por(qp)));
    assert_matches_fd(what, &out, &numeric);
}

/// The space's relative Jacobian of arm i at `q` matches its FD (`what` names the check);
/// returns the FD.
fn assert_relative_matches_fd(
    what: &str,
    rig: &Rig,
    space: &CooperativeSpace,
    q: &[f64],
    i: usize,
) -> DMatrix<f64> {
    let por = rig.por(q);
    let jac = rig.jac_world(q);
    let refs: Vec<&Matrix6xX<f64>> = jac.iter().collect();
    let mut out = space.jacobian_zeros();
    space
        .relative_jacobian(&por, &refs, i, &mut out)
        .expect("shapes match");
    let numeric = fd(q, |qp| space.relative_pose(&rig.por(qp), i));
    assert_matches_fd(what, &out, &numeric);
    numeric
}

/// A pair Jacobian function, as [`pair_absolute_jacobian`].
type PairJacobian = fn(
    &Isometry3<f64>,
    &Matrix6xX<f64>,
    &Isometry3<f64>,
    &Matrix6xX<f64>,
    &mut DMatrix<f64>,
) -> Result<(), SpaceError>;

/// The pair Jacobian `jacobian` of the rig's PORs at `q` matches the FD of the pair pose `pose`
/// (`what` names the check); returns the FD.
fn assert_pair_matches_fd(
    what: &str,
    rig: &Rig,
    q: &[f64],
    jacobian: PairJacobian,
    pose: fn(&Isometry3<f64>, &Isometry3<f64>) -> Isometry3<f64>,
) -> DMatrix<f64> {
    let (por, jac) = (rig.por(q), rig.jac_world(q));
    let mut out = DMatrix::zeros(6, q.len());
    jacobian(&por[0], &jac[0], &por[1], &jac[1], &mut out).expect("shapes match");
    let numeric = fd(q, |qp| {
        let p = rig.por(qp);
        pose(&p[0], &p[1])
    });
    assert_matches_fd(what, &out, &numeric);
    numeric
}

/// The naive relative Jacobian `blkdiag(R_0^T, R_0^T) [-J_0, J_1]` (no `w_0 x d` term).
fn naive_relative_jacobian(por: &[Isometry3<f64>], jac: &[Matrix6xX<f64>]) -> DMatrix<f64> {
    let r0t = por[0].rotation.inverse().to_rotation_matrix().into_inner();
    let n0 = jac[0].ncols();
    let mut out = DMatrix::zeros(6, n0 + jac[1].ncols());
    for (arm, sign, first) in [(0, -1.0, 0), (1, 1.0, n0)] {
        for c in 0..jac[arm].ncols() {
            let v = r0t * jac[arm].fixed_view::<3, 1>(0, c) * sign;
            let w = r0t * jac[arm].fixed_view::<3, 1>(3, c) * sign;
            for r in 0..3 {
                out[(r, first + c)] = v[r];
                out[(r + 3, first + c)] = w[r];
            }
        }
    }
    out
}

/// Object-estimate Jacobian of arm i: `[Jv - [R_i g']x Jw ; Jw]` (twist of `p_o^i`).
fn estimate_jacobian(
    space: &CooperativeSpace,
    i: usize,
    por_i: &Isometry3<f64>,
    jac: &Matrix6xX<f64>,
) -> Matrix6xX<f64> {
    let lever = space.object_estimate(i, por_i).translation.vector - por_i.translation.vector;
    let mut out = jac.clone();
    for c in 0..jac.ncols() {
        let w: Vector3<f64> = jac.fixed_view::<3, 1>(3, c).into_owned();
        let v: Vector3<f64> = jac.fixed_view::<3, 1>(0, c) + w.cross(&lever);
        out.fixed_view_mut::<3, 1>(0, c).copy_from(&v);
    }
    out
}

/// The two-arm `space` against the pair functions, to `SAME_TOL`: its absolute pose and
/// Jacobian are theirs of the poses `est` (in `world`, Jacobians `est_jac`), its relative pose
/// and Jacobian theirs of the PORs `por` (Jacobians `jac` in `world`).
fn prop_assert_pair_functions(
    space: &mut CooperativeSpace,
    por: &[Isometry3<f64>],
    jac: &[Matrix6xX<f64>],
    est: [&Isometry3<f64>; 2],
    est_jac: [&Matrix6xX<f64>; 2],
) -> Result<(), TestCaseError> {
    let refs: Vec<&Matrix6xX<f64>> = jac.iter().collect();
    let (mut ours, mut pair) = (space.jacobian_zeros(), space.jacobian_zeros());
    let d = pose_distance(
        &space.absolute_pose(por),
        &pair_absolute_pose(est[0], est[1]),
    );
    prop_assert!(d < SAME_TOL, "absolute poses differ by {d:e}");
    space
        .absolute_jacobian(por, &refs, &mut ours)
        .expect("shapes match");
    pair_absolute_jacobian(est[0], est_jac[0], est[1], est_jac[1], &mut pair)
        .expect("shapes match");
    let (err, _) = worst(&ours, &pair);
    prop_assert!(err < SAME_TOL, "absolute Jacobians differ by {err:e}");

    let d = pose_distance(
        &space.relative_pose(por, 1),
        &pair_relative_pose(&por[0], &por[1]),
    );
    prop_assert!(d < SAME_TOL, "relative poses differ by {d:e}");
    space
        .relative_jacobian(por, &refs, 1, &mut ours)
        .expect("shapes match");
    pair_relative_jacobian(&por[0], &jac[0], &por[1], &jac[1], &mut pair).expect("shapes match");
    let (err, _) = worst(&ours, &pair);
    prop_assert!(err < SAME_TOL, "relative Jacobians differ by {err:e}");
    Ok(())
}

proptest! {
    /// With random grasps, the N-arm absolute Jacobian of two different arms is the derivative
    /// of the absolute pose (estimates less than `MAX_ESTIMATE_ANGLE_RAD` apart).
    #[test]
    fn absolute_jacobian_matches_finite_difference_with_random_grasps(
        (rig, q) in arb_rig2(),
        g0 in arb_isometry(0.3, PI), g1 in arb_isometry(0.3, PI),
    ) {
        let mut space = CooperativeSpace::new(vec![g0, g1], &rig.dofs()).unwrap();
        prop_assume!(max_estimate_angle(&space, &rig.por(&q)) < MAX_ESTIMATE_ANGLE_RAD);
        assert_absolute_matches_fd("absolute", &rig, &mut space, &q);
    }

    /// With random grasps, the N-arm relative Jacobian of two different arms is the derivative
    /// of the relative pose.
    #[test]
    fn relative_jacobian_matches_finite_difference_with_random_grasps(
        (rig, q) in arb_rig2(),
        g0 in arb_isometry(0.3, PI), g1 in arb_isometry(0.3, PI),
    ) {
        let space = CooperativeSpace::new(vec![g0, g1], &rig.dofs()).unwrap();
        assert_relative_matches_fd("relative", &rig, &space, &q, 1);
    }

    /// With identity grasps, the pair functions' and the space's absolute and relative Jacobians
    /// are the derivatives of the pair poses (POR orientations less than
    /// `MAX_ESTIMATE_ANGLE_RAD` apart).
    #[test]
    fn pair_jacobians_match_finite_difference_with_identity_grasps(
        (rig, q) in arb_rig2(),
    ) {
        let por = rig.por(&q);
        prop_assume!(por[0].rotation.angle_to(&por[1].rotation) < MAX_ESTIMATE_ANGLE_RAD);
        assert_pair_matches_fd(
            "pair absolute", &rig, &q, pair_absolute_jacobian, pair_absolute_pose,
        );
        assert_pair_matches_fd(
            "pair relative", &rig, &q, pair_relative_jacobian, pair_relative_pose,
        );

        let mut space =
            CooperativeSpace::new(vec![Isometry3::identity(); 2], &rig.dofs()).unwrap();
        assert_absolute_matches_fd("absolute, identity grasps", &rig, &mut space, &q);
        assert_relative_matches_fd("relative, identity grasps", &rig, &space, &q, 1);
    }

    /// The naive relative Jacobian `blkdiag(R_0^T, R_0^T) [-J_0, J_1]` is not the derivative of
    /// the relative pose whenever the PORs are apart: it misses `-R_0^T (w_0 x (p_1 - p_0))`,
    /// at least `|p_1 - p_0| / sqrt(2)` in one of two consecutive (perpendicular) K-1607
    /// columns, while the exact one passes the same check.
    #[test]
    fn naive_relative_jacobian_fails_the_finite_difference_check(
        (rig, q) in arb_rig2(),
    ) {
        let por = rig.por(&q);
        let apart_m = (por[1].translation.vector - por[0].translation.vector).norm();
        prop_assume!(apart_m > 0.2);
        let space = CooperativeSpace::new(vec![Isometry3::identity(); 2], &rig.dofs()).unwrap();
        let numeric = assert_relative_matches_fd("exact relative", &rig, &space, &q, 1);
        let naive = naive_relative_jacobian(&por, &rig.jac_world(&q));
        let (err, _) = worst(&naive, &numeric);
        prop_assert!(
            err > 0.5 * apart_m,
            "naive relative Jacobian error {err:e} with the PORs {apart_m} m apart"
        );
    }

    /// For N = 2 and identity grasps the N-arm space equals the pair functions: poses and
    /// Jacobians, to rounding.
    #[test]
    fn two_arm_space_with_identity_grasps_equals_the_pair_functions(
        (rig, q) in arb_rig2(),
    ) {
        let (por, jac) = (rig.por(&q), rig.jac_world(&q));
        let mut space =
            CooperativeSpace::new(vec![Isometry3::identity(); 2], &rig.dofs()).unwrap();
        prop_assert_pair_functions(
            &mut space, &por, &jac, [&por[0], &por[1]], [&jac[0], &jac[1]],
        )?;
    }

    /// With general grasps, the N = 2 absolute pose and Jacobian are the pair functions applied
    /// to the object estimates (and their Jacobians `[Jv - [R_i g']x Jw ; Jw]`); the relative
    /// pose and Jacobian do not involve the grasps and are the pair functions of the PORs.
    #[test]
    fn two_arm_space_with_grasps_equals_the_pair_functions_on_object_estimates(
        (rig, q) in arb_rig2(),
        g0 in arb_isometry(0.3, PI), g1 in arb_isometry(0.3, PI),
    ) {
        let (por, jac) = (rig.por(&q), rig.jac_world(&q));
        let mut space = CooperativeSpace::new(vec![g0, g1], &rig.dofs()).unwrap();
        let est = [space.object_estimate(0, &por[0]), space.object_estimate(1, &por[1])];
        let est_jac = [
            estimate_jacobian(&space, 0, &por[0], &jac[0]),
            estimate_jacobian(&space, 1, &por[1], &jac[1]),
        ];
        prop_assert_pair_functions(
            &mut space, &por, &jac, [&est[0], &est[1]], [&est_jac[0], &est_jac[1]],
        )?;
    }

    /// Three different arms with random grasps: the absolute Jacobian and both relative
    /// Jacobians are the derivatives of their poses.
    #[test]
    fn three_arm_jacobians_match_finite_difference(
        (rig, q) in arb_rig3(),
        grasps in prop::array::uniform3(arb_isometry(0.3, PI)),
    ) {
        let mut space = CooperativeSpace::new(grasps.to_vec(), &rig.dofs()).unwrap();
        prop_assume!(max_estimate_angle(&space, &rig.por(&q)) < MAX_ESTIMATE_ANGLE_RAD);
        assert_absolute_matches_fd("three-arm absolute", &rig, &mut space, &q);
        for i in 1..3 {
            assert_relative_matches_fd("three-arm relative", &rig, &space, &q, i);
        }
    }

    /// Permuting arms 1..N-1 (with their grasps) leaves the absolute pose unchanged.
    #[test]
    fn absolute_pose_is_invariant_under_permuting_arms_after_the_first(
        (rig, q) in arb_rig3(),
        grasps in prop::array::uniform3(arb_isometry(0.3, PI)),
    ) {
        let por = rig.por(&q);
        let dofs = rig.dofs();
        let space = CooperativeSpace::new(grasps.to_vec(), &dofs).unwrap();
        let swapped = CooperativeSpace::new(
            vec![grasps[0], grasps[2], grasps[1]],
            &[dofs[0], dofs[2], dofs[1]],
        )
        .unwrap();
        let d = pose_distance(
            &space.absolute_pose(&por),
            &swapped.absolute_pose(&[por[0], por[2], por[1]]),
        );
        prop_assert!(d < SAME_TOL, "permuted absolute pose differs by {d:e}");
    }

    /// When every arm holds the object exactly (`T_i = T_o G_i`), the absolute pose is the
    /// object pose and each relative pose is `held_relative(i)`.
    #[test]
    fn holding_the_object_gives_its_pose_and_the_held_relative_poses(
        object in arb_isometry(1.0, PI),
        grasps in prop::array::uniform3(arb_isometry(0.5, PI)),
    ) {
        let space = CooperativeSpace::new(grasps.to_vec(), &[7, 7, 7]).unwrap();
        let por: Vec<_> = (0..3).map(|i| space.grasp_target(&object, i)).collect();
        let d = pose_distance(&space.absolute_pose(&por), &object);
        prop_assert!(d < SAME_TOL, "absolute pose is {d:e} from the object");
        for (i, p) in por.iter().enumerate() {
            let d = pose_distance(&space.object_estimate(i, p), &object);
            prop_assert!(d < SAME_TOL, "arm {i} object estimate is {d:e} off");
            let d = pose_distance(&space.relative_pose(&por, i), &space.held_relative(i));
            prop_assert!(d < SAME_TOL, "arm {i} relative pose is {d:e} from held");
        }
    }
}

/// The paper's averaged angular rows (`w_a = (w_1 + w_2) / 2`) are only first order in the
/// relative angle: at two PORs 2 rad apart they miss the FD derivative by far more than the
/// tolerance, which the exact rows meet (so the exact form is what the FD test checks).
#[test]
fn averaged_angular_velocity_is_not_the_derivative_at_large_relative_angle() {
    let rig = rig2(
        Isometry3::identity(),
        Isometry3::new(Vector3::new(0.0, 1.2, 0.0), Vector3::new(0.0, 0.0, 2.0)),
    );
    let q: Vec<f64> = [
        rst_testkit::k1607_center_q(),
        panda_model().centers().as_slice().to_vec(),
    ]
    .concat();
    let por = rig.por(&q);
    let angle = por[0].rotation.angle_to(&por[1].rotation);
    assert!(angle > 1.0 && angle < 3.0, "relative angle {angle}");
    let numeric = assert_pair_matches_fd(
        "exact absolute",
        &rig,
        &q,
        pair_absolute_jacobian,
        pair_absolute_pose,
    );
    let jac = rig.jac_world(&q);
    let mut averaged = DMatrix::zeros(6, q.len());
    let n0 = jac[0].ncols();
    for (arm, first) in [(0, 0), (1, n0)] {
        for c in 0..jac[arm].ncols() {
            for r in 0..6 {
                averaged[(r, first + c)] = 0.5 * jac[arm][(r, c)];
            }
        }
    }
    let (err, _) = worst(&averaged, &numeric);
    assert!(err > 1e-2, "averaged Jacobian error only {err:e}");
}

/// Object estimates exactly and nearly half a turn apart: poses and Jacobians stay finite.
#[test]
fn estimates_half_a_turn_apart_give_finite_poses_and_jacobians() {
    let axis = Vector3::new(0.3, -0.4, 0.866).normalize();
    let exact_half_turn =
        UnitQuaternion::new_normalize(Quaternion::new(0.0, axis.x, axis.y, axis.z));
    let jac = [
        Matrix6xX::from_fn(7, |r, c| ((r * 7 + c) as f64 * 0.37).sin()),
        Matrix6xX::from_fn(7, |r, c| ((r * 5 + c) as f64 * 0.91).cos()),
        Matrix6xX::from_fn(7, |r, c| ((r * 3 + c) as f64 * 0.53).sin()),
    ];
    let refs: Vec<&Matrix6xX<f64>> = jac.iter().collect();
    let t0 = Isometry3::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.4, -0.2, 0.1));
    for turn in [
        exact_half_turn,
        UnitQuaternion::from_scaled_axis(axis * PI),
        UnitQuaternion::from_scaled_axis(axis * (PI - 1e-12)),
        UnitQuaternion::from_scaled_axis(axis * (PI + 1e-12)),
    ] {
        let t1 = Isometry3::from_parts(Vector3::new(0.5, -0.1, 0.2).into(), t0.rotation * turn);
        let t2 = Isometry3::from_parts(Vector3::new(-0.5, 0.1, 0.0).into(), t1.rotation);
        let mut out = DMatrix::zeros(6, 14);
        let finite = |m: &DMatrix<f64>| m.iter().all(|x| x.is_finite());
        let finite_pose = |p: &Isometry3<f64>| {
            p.translation.vector.iter().all(|x| x.is_finite())
                && p.rotation.coords.iter().all(|x| x.is_finite())
        };
        assert!(finite_pose(&pair_absolute_pose(&t0, &t1)));
        pair_absolute_jacobian(&t0, &jac[0], &t1, &jac[1], &mut out).unwrap();
        assert!(finite(&out), "pair absolute Jacobian: {out}");
        let mut space = CooperativeSpace::new(vec![Isometry3::identity(); 3], &[7, 7, 7]).unwrap();
        let por = [t0, t1, t2];
        assert!(finite_pose(&space.absolute_pose(&por)));
        let mut out = space.jacobian_zeros();
        space.absolute_jacobian(&por, &refs, &mut out).unwrap();
        assert!(finite(&out), "absolute Jacobian: {out}");
        for i in 1..3 {
            space.relative_jacobian(&por, &refs, i, &mut out).unwrap();
            assert!(finite(&out), "relative Jacobian: {out}");
        }
    }
}

/// The Jacobian methods reject wrong shapes, and a relative Jacobian of arm 0 or of a missing
/// arm; a one-arm space's absolute pose is its object estimate.
#[test]
fn jacobian_methods_check_their_arguments() {
    let g = Isometry3::new(Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.0, 0.5, 0.0));
    let mut space = CooperativeSpace::new(vec![Isometry3::identity(), g], &[7, 6]).unwrap();
    let por = [Isometry3::identity(); 2];
    let (j7, j6) = (Matrix6xX::zeros(7), Matrix6xX::zeros(6));
    let mut out = space.jacobian_zeros();
    assert_eq!(out.shape(), (6, 13));
    assert_eq!(
        space.absolute_jacobian(&por, &[&j7, &j7], &mut out),
        Err(SpaceError::DofMismatch {
            arm: 1,
            expected: 6,
            got: 7
        })
    );
    assert_eq!(
        space.absolute_jacobian(&por[..1], &[&j7, &j6], &mut out),
        Err(SpaceError::ArmCount {
            expected: 2,
            got: 1
        })
    );
    let mut wrong = DMatrix::zeros(6, 14);
    assert_eq!(
        space.absolute_jacobian(&por, &[&j7, &j6], &mut wrong),
        Err(SpaceError::OutputShape {
            expected: (6, 13),
            got: (6, 14)
        })
    );
    for i in [0, 2] {
        assert_eq!(
            space.relative_jacobian(&por, &[&j7, &j6], i, &mut out),
            Err(SpaceError::NotRelative { arm: i, arms: 2 })
        );
    }
    assert!(space
        .relative_jacobian(&por, &[&j7, &j6], 1, &mut out)
        .is_ok());

    let one = CooperativeSpace::new(vec![g], &[7]).unwrap();
    let t = Isometry3::new(Vector3::new(0.3, 0.2, 0.1), Vector3::new(1.0, 2.0, 0.5));
    let d = pose_distance(&one.absolute_pose(&[t]), &(t * g.inverse()));
    assert!(d < SAME_TOL);
}

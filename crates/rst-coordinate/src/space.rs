//! The cooperative task space of arms holding one object: the absolute pose (where the arms
//! hold the object) and the relative poses (how the arms are placed against each other), with
//! their exact Jacobians. After Chiacchio, Chiaverini and Siciliano (1996), "Direct and inverse
//! kinematics for coordinated motion tasks of a two-manipulator system", ASME J. Dyn. Sys.
//! Meas. Control 118(4), generalised to N arms and arbitrary grasps.
//!
//! # Conventions
//!
//! - Every pose is in `world`: `T_i = world_from_por` of arm i, `p_i` its position \[m\],
//!   `R_i` its rotation. Arm 0 is the reference arm (relative poses are seen from it).
//! - A twist is `[v; w]`, linear first \[m/s, rad/s\]: `v` the velocity of the named point,
//!   `w` the angular velocity, both in `world` unless stated.
//! - An arm's Jacobian here is its 6 x n_i POR Jacobian **already expressed in `world`** (the
//!   caller rotates both row blocks of `jac_por_in_base` by `R_world_from_base`; the reference
//!   point stays the POR): rows 0..3 the POR's linear velocity, rows 3..6 its angular velocity.
//! - Grasp i is `G_i = object_from_grasp[i]`: holding the object means `T_i = T_o G_i`, with
//!   `T_o = world_from_object`. Write `G_i^-1 = (R_g', g')` (rotation, translation).
//! - `[a]x` is the cross-product matrix (`[a]x b = a x b`); `exp` and `log` map rotation vectors
//!   to rotations and back (`log` principal, angle in [0, pi], from
//!   [`rst_kinematics::rotation_vector`]); `t = |phi|`.
//! - The Jacobians' columns are the arms' joints arm by arm, in the order the arms are given
//!   (6 x sum n_i).
//!
//! # Object estimates
//!
//! Each arm's own estimate of the object pose is `T_o^i = T_i G_i^-1`:
//! `p_o^i = p_i + R_i g'`, `R_o^i = R_i R_g'`. The object is rigidly attached to the POR, so its
//! twist about `p_o^i` is `v = v_i + w_i x (R_i g')`, `w = w_i`.
//!
//! # Absolute pose and its Jacobian
//!
//! `p_a = (1/N) sum_i p_o^i`; `R_a = R_o^0 exp(psi)` with `psi = (1/N) sum_i phi_i` and
//! `phi_i = log((R_o^0)^T R_o^i)` (so `phi_0 = 0`): the mean of the estimates' rotations taken
//! in the tangent space at arm 0's. For N = 2 and identity grasps this is Chiacchio's absolute
//! frame: the midpoint, and `R_1` turned half way to `R_2` about the axis of `R_1^T R_2`.
//!
//! Velocity, exact:
//! - `v_a = (1/N) sum_i (v_i + w_i x (R_i g'_i))`, which is linear in each arm's twist.
//! - With `E_i = (R_o^0)^T R_o^i = exp(phi_i)`:
//!   `dE_i/dt = (R_o^0)^T [w_i - w_0]x R_o^i = E_i [(R_o^i)^T (w_i - w_0)]x`. The right
//!   Jacobian `J_r` of SO(3) (`exp(phi + d) ~= exp(phi) exp(J_r(phi) d)`) turns the body rate
//!   into the rate of the rotation vector:
//!   `phidot_i = J_r(phi_i)^-1 (R_o^i)^T (w_i - w_0)`, and `psidot = (1/N) sum_{i>=1} phidot_i`.
//! - `dR_a/dt = [w_0]x R_a + R_a [J_r(psi) psidot]x`, so
//!   `w_a = w_0 + R_a J_r(psi) psidot`.
//!
//! As matrices, with `M_i = (1/N) R_a J_r(psi) J_r(phi_i)^-1 (R_o^i)^T` for `i >= 1` and
//! `M_0 = I - sum_{i>=1} M_i`, the columns of arm i are
//! `[(1/N)(Jv_i - [R_i g'_i]x Jw_i) ; M_i Jw_i]`. At coincident estimates (`phi_i = 0`) every
//! `M_i = I / N`, i.e. `w_a = mean(w_i)`: the paper's `J_a = [J_1 J_2] / 2`, whose angular half
//! is therefore only the first-order (small relative angle) form of the exact one used here.
//!
//! `J_r(phi) = I - (1 - cos t)/t^2 [phi]x + (t - sin t)/t^3 [phi]x^2` and
//! `J_r(phi)^-1 = I + 1/2 [phi]x + (1/t^2 - (1 + cos t)/(2 t sin t)) [phi]x^2`, the last
//! coefficient evaluated as `(1 - (t/2) cot(t/2)) / t^2` (finite up to and including `t = pi`;
//! singular only at `t = 2 pi`, which a principal `log` never reaches), with Taylor series
//! below `t = 0.1` ([`right_jacobian`], [`right_jacobian_inverse`]).
//!
//! **Estimates half a turn apart.** When two object estimates differ by an angle of pi, `log`
//! is not unique: the absolute orientation takes the principal `log` (whichever axis sign
//! [`rst_kinematics::rotation_vector`] returns) and jumps as the angle crosses pi, so there it
//! has no derivative. Every formula above stays finite at `t = pi` (`J_r(phi_i)^-1` has the
//! coefficient `1/pi^2` there), so the Jacobian returned is the one-sided derivative, finite,
//! never NaN; it is exact for every angle below pi. Holding one rigid object, estimates that far
//! apart mean a grasp model that is badly wrong.
//!
//! # Relative pose and its Jacobian
//!
//! The relative pose of arm i (`i >= 1`) seen from arm 0's POR (its grasp frame when holding) is
//! `T_r^i = T_0^-1 T_i`: `p_r = R_0^T (p_i - p_0)`, `R_r = R_0^T R_i`. Holding the object,
//! `T_r^i = (T_o G_0)^-1 T_o G_i = G_0^-1 G_i` ([`CooperativeSpace::held_relative`]): it does
//! not depend on the grasps otherwise.
//!
//! Differentiating, with `d = p_i - p_0`:
//! `dp_r/dt = R_0^T (v_i - v_0) - R_0^T [w_0]x d`, and
//! `dR_r/dt = R_0^T [w_i - w_0]x R_i = [R_0^T (w_i - w_0)]x R_r`, so the relative twist, in arm
//! 0's POR frame, is `v_r = R_0^T (v_i - v_0 - w_0 x d)`, `w_r = R_0^T (w_i - w_0)`. Its
//! columns: arm 0 `blkdiag(R_0^T, R_0^T) [-Jv_0 + [d]x Jw_0 ; -Jw_0]`, arm i
//! `blkdiag(R_0^T, R_0^T) [Jv_i ; Jw_i]`, zero for the other arms. The `w_0 x d` term is what
//! the frame-0 expression adds to the paper's `v_r = v_2 - v_1` (which is in `world`): the naive
//! `[-J_0, J_i]` misses it whenever arm 0 turns with the arms apart.
//!
//! # Allocation
//!
//! [`CooperativeSpace::new`] allocates every buffer; the pose and Jacobian methods then allocate
//! nothing (fixed-size 3 x 3 algebra, and loops writing into the caller's `out`).

use nalgebra::{DMatrix, Isometry3, Matrix3, Matrix6xX, Translation3, UnitQuaternion, Vector3};
use rst_kinematics::rotation_vector;
use std::fmt;

/// Below this angle \[rad\] the `J_r` coefficients come from their Taylor series (the first
/// omitted terms are below 1e-19 there; above it the closed forms lose at most ~1e-13 relative
/// to cancellation).
const SERIES_BELOW_RAD: f64 = 0.1;

/// What can be wrong with a cooperative task space or with the arguments of its Jacobians.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SpaceError {
    /// No arms: the space needs at least one grasp.
    NoArms,
    /// A list with one entry per arm has the wrong length (grasps against dofs at
    /// construction; POR poses or Jacobians in a call).
    ArmCount {
        /// Arms of the space.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// An arm's Jacobian has the wrong number of columns.
    DofMismatch {
        /// Arm index (0 = the reference arm).
        arm: usize,
        /// Joints of that arm in the space.
        expected: usize,
        /// Columns given.
        got: usize,
    },
    /// The output matrix is not 6 x (total joints).
    OutputShape {
        /// Rows and columns it must have.
        expected: (usize, usize),
        /// Rows and columns it has.
        got: (usize, usize),
    },
    /// A relative Jacobian was asked for arm 0 (the reference) or an arm the space lacks.
    NotRelative {
        /// The arm asked for.
        arm: usize,
        /// Arms of the space.
        arms: usize,
    },
    /// A grasp transform is not finite.
    NonFiniteGrasp {
        /// Arm index.
        arm: usize,
    },
}

impl fmt::Display for SpaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoArms => write!(f, "a cooperative task space needs at least one arm"),
            Self::ArmCount { expected, got } => {
                write!(
                    f,
                    "arm count mismatch: the space has {expected} arms, got {got} entries"
                )
            }
            Self::DofMismatch { arm, expected, got } => write!(
                f,
                "dof mismatch: arm {arm} has {expected} joints, its jacobian has {got} columns"
            ),
            Self::OutputShape { expected, got } => write!(
                f,
                "output jacobian must be {} x {}, got {} x {}",
                expected.0, expected.1, got.0, got.1
            ),
            Self::NotRelative { arm, arms } => write!(
                f,
                "no relative pose for arm {arm}: arms 1..{arms} are relative to arm 0"
            ),
            Self::NonFiniteGrasp { arm } => write!(f, "grasp of arm {arm} is not finite"),
        }
    }
}

impl std::error::Error for SpaceError {}

/// `[a]x`: the cross-product matrix, `[a]x b = a x b`.
fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The rotation matrix of a unit quaternion.
fn matrix(r: &UnitQuaternion<f64>) -> Matrix3<f64> {
    r.to_rotation_matrix().into_inner()
}

/// Right Jacobian of SO(3) at the rotation vector `phi` \[rad\]:
/// `exp(phi + d) ~= exp(phi) exp(J_r(phi) d)` for small `d`;
/// `J_r(phi) = I - (1 - cos t)/t^2 [phi]x + (t - sin t)/t^3 [phi]x^2`, `t = |phi|`
/// (series below `t = 0.1`). Defined and invertible for `t < 2 pi`.
pub fn right_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t = phi.norm();
    let (a, b) = if t < SERIES_BELOW_RAD {
        let t2 = t * t;
        (
            0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0))),
            1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0))),
        )
    } else {
        let (s, c) = t.sin_cos();
        ((1.0 - c) / (t * t), (t - s) / (t * t * t))
    };
    let k = skew(phi);
    Matrix3::identity() - k * a + k * k * b
}

/// Inverse of [`right_jacobian`]:
/// `J_r(phi)^-1 = I + 1/2 [phi]x + (1/t^2 - (1 + cos t)/(2 t sin t)) [phi]x^2`, `t = |phi|`,
/// the last coefficient as `(1 - (t/2) cot(t/2)) / t^2` (series below `t = 0.1`). Finite for
/// `t < 2 pi`, including `t = pi` (coefficient `1/pi^2`); singular at `t = 2 pi`.
pub fn right_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t = phi.norm();
    let c2 = if t < SERIES_BELOW_RAD {
        let t2 = t * t;
        1.0 / 12.0
            + t2 * (1.0 / 720.0
                + t2 * (1.0 / 30_240.0 + t2 * (1.0 / 1_209_600.0 + t2 / 47_900_160.0)))
    } else {
        let (s, c) = (0.5 * t).sin_cos();
        (1.0 - 0.5 * t * c / s) / (t * t)
    };
    let k = skew(phi);
    Matrix3::identity() + k * 0.5 + k * k * c2
}

/// Column c of `jac` (6 x n) into column `first + c` of `out`, mapped: `[v; w] = f(jv, jw)`,
/// `jv` and `jw` the column's linear and angular rows.
fn map_columns(
    jac: &Matrix6xX<f64>,
    first: usize,
    out: &mut DMatrix<f64>,
    f: impl Fn(Vector3<f64>, Vector3<f64>) -> (Vector3<f64>, Vector3<f64>),
) {
    for c in 0..jac.ncols() {
        let j = jac.column(c);
        let (v, w) = f(
            Vector3::new(j[0], j[1], j[2]),
            Vector3::new(j[3], j[4], j[5]),
        );
        for k in 0..3 {
            out[(k, first + c)] = v[k];
            out[(k + 3, first + c)] = w[k];
        }
    }
}

/// The columns of the relative Jacobian of an arm at POR `t` (Jacobian `jac` in `world`) seen
/// from the reference arm at `t_ref` (`jac_ref`): the reference arm's into `out` from column
/// `first[0]`, `[R_ref^T (d x Jw - Jv); -R_ref^T Jw]`, the other arm's from column `first[1]`,
/// `[R_ref^T Jv; R_ref^T Jw]`, with `d = p - p_ref`. The other columns are left as they are.
fn relative_columns(
    t_ref: &Isometry3<f64>,
    jac_ref: &Matrix6xX<f64>,
    t: &Isometry3<f64>,
    jac: &Matrix6xX<f64>,
    first: [usize; 2],
    out: &mut DMatrix<f64>,
) {
    let r_ref_t = matrix(&t_ref.rotation.inverse());
    let d = t.translation.vector - t_ref.translation.vector;
    map_columns(jac_ref, first[0], out, |jv, jw| {
        (r_ref_t * (d.cross(&jw) - jv), -(r_ref_t * jw))
    });
    map_columns(jac, first[1], out, |jv, jw| (r_ref_t * jv, r_ref_t * jw));
}

fn check_out(out: &DMatrix<f64>, cols: usize) -> Result<(), SpaceError> {
    if out.shape() == (6, cols) {
        Ok(())
    } else {
        Err(SpaceError::OutputShape {
            expected: (6, cols),
            got: out.shape(),
        })
    }
}

/// Chiacchio's absolute pose of two arms (identity grasps): the midpoint
/// `p_a = (p_1 + p_2) / 2` and `R_a = R_1 exp(phi / 2)`, `phi = log(R_1^T R_2)` (`R_1` turned
/// half way to `R_2` about their relative axis), in `world` \[m\]. Jumps where the relative
/// angle crosses pi (see the module doc).
pub fn pair_absolute_pose(t1: &Isometry3<f64>, t2: &Isometry3<f64>) -> Isometry3<f64> {
    let phi = rotation_vector(&(t1.rotation.inverse() * t2.rotation));
    Isometry3::from_parts(
        Translation3::from(0.5 * (t1.translation.vector + t2.translation.vector)),
        t1.rotation * UnitQuaternion::from_scaled_axis(0.5 * phi),
    )
}

/// Relative pose of arm 2 seen from arm 1's POR: `T_1^-1 T_2`, i.e.
/// `p_r = R_1^T (p_2 - p_1)` \[m\] and `R_r = R_1^T R_2`, both in arm 1's POR frame.
pub fn pair_relative_pose(t1: &Isometry3<f64>, t2: &Isometry3<f64>) -> Isometry3<f64> {
    t1.inverse() * t2
}

/// Exact Jacobian of [`pair_absolute_pose`], 6 x (n_1 + n_2), arm 1's columns first; `j1`, `j2`
/// are the arms' POR Jacobians in `world` (6 x n_i, linear rows first). Maps the stacked `qd`
/// \[rad/s\] to the absolute twist `[v_a; w_a]` in `world`:
/// `v_a = (v_1 + v_2) / 2`,
/// `w_a = w_1 + R_a J_r(phi/2) (1/2) J_r(phi)^-1 R_2^T (w_2 - w_1)`, `phi = log(R_1^T R_2)`.
/// (The paper's `w_a = (w_1 + w_2) / 2` is this at `phi = 0`.)
///
/// Errors: `out` not 6 x (n_1 + n_2).
pub fn pair_absolute_jacobian(
    t1: &Isometry3<f64>,
    j1: &Matrix6xX<f64>,
    t2: &Isometry3<f64>,
    j2: &Matrix6xX<f64>,
    out: &mut DMatrix<f64>,
) -> Result<(), SpaceError> {
    let (n1, n2) = (j1.ncols(), j2.ncols());
    check_out(out, n1 + n2)?;
    let phi = rotation_vector(&(t1.rotation.inverse() * t2.rotation));
    let half = 0.5 * phi;
    let ra = t1.rotation * UnitQuaternion::from_scaled_axis(half);
    let m2 = matrix(&ra)
        * right_jacobian(&half)
        * right_jacobian_inverse(&phi)
        * matrix(&t2.rotation.inverse())
        * 0.5;
    let m1 = Matrix3::identity() - m2;
    map_columns(j1, 0, out, |jv, jw| (0.5 * jv, m1 * jw));
    map_columns(j2, n1, out, |jv, jw| (0.5 * jv, m2 * jw));
    Ok(())
}

/// Jacobian of [`pair_relative_pose`], 6 x (n_1 + n_2), arm 1's columns first; `j1`, `j2` the
/// POR Jacobians in `world`. Maps the stacked `qd` \[rad/s\] to the relative twist in arm 1's
/// POR frame: `v_r = R_1^T (v_2 - v_1 - w_1 x (p_2 - p_1))`, `w_r = R_1^T (w_2 - w_1)`.
///
/// Errors: `out` not 6 x (n_1 + n_2).
pub fn pair_relative_jacobian(
    t1: &Isometry3<f64>,
    j1: &Matrix6xX<f64>,
    t2: &Isometry3<f64>,
    j2: &Matrix6xX<f64>,
    out: &mut DMatrix<f64>,
) -> Result<(), SpaceError> {
    let (n1, n2) = (j1.ncols(), j2.ncols());
    check_out(out, n1 + n2)?;
    relative_columns(t1, j1, t2, j2, [0, n1], out);
    Ok(())
}

/// The cooperative task space of N >= 1 arms holding one object with known grasps: absolute
/// pose, relative poses and their exact Jacobians (see the module doc for the formulas). Build
/// once; the pose and Jacobian methods allocate nothing.
#[derive(Clone, Debug)]
pub struct CooperativeSpace {
    /// `G_i = object_from_grasp[i]`: pose of arm i's grasp (its POR when holding) in the
    /// object frame \[m\].
    object_from_grasp: Vec<Isometry3<f64>>,
    /// `G_i^-1`.
    grasp_from_object: Vec<Isometry3<f64>>,
    dofs: Vec<usize>,
    /// First column of each arm in the stacked Jacobians.
    first_col: Vec<usize>,
    total_dof: usize,
    /// Scratch: `R_i g'_i` in `world` (the object estimate's offset from the POR).
    lever: Vec<Vector3<f64>>,
    /// Scratch: `phi_i = log((R_o^0)^T R_o^i)`.
    phi: Vec<Vector3<f64>>,
    /// Scratch: the angular blocks `M_i`.
    mix: Vec<Matrix3<f64>>,
}

impl CooperativeSpace {
    /// A space of `object_from_grasp.len()` arms; `object_from_grasp[i]` is `G_i`, the pose of
    /// arm i's grasp frame (its POR when holding) in the object frame \[m\], and `dofs[i]` its
    /// joint count. Arm 0 is the reference of the relative poses.
    ///
    /// Errors: no arms, `dofs.len()` differs from the number of grasps, a non-finite grasp.
    pub fn new(object_from_grasp: Vec<Isometry3<f64>>, dofs: &[usize]) -> Result<Self, SpaceError> {
        let arms = object_from_grasp.len();
        if arms == 0 {
            return Err(SpaceError::NoArms);
        }
        if dofs.len() != arms {
            return Err(SpaceError::ArmCount {
                expected: arms,
                got: dofs.len(),
            });
        }
        for (arm, g) in object_from_grasp.iter().enumerate() {
            let finite = g.translation.vector.iter().all(|x| x.is_finite())
                && g.rotation.coords.iter().all(|x| x.is_finite());
            if !finite {
                return Err(SpaceError::NonFiniteGrasp { arm });
            }
        }
        let mut first_col = Vec::with_capacity(arms);
        let mut total_dof = 0;
        for n in dofs {
            first_col.push(total_dof);
            total_dof += n;
        }
        Ok(Self {
            grasp_from_object: object_from_grasp.iter().map(Isometry3::inverse).collect(),
            object_from_grasp,
            dofs: dofs.to_vec(),
            first_col,
            total_dof,
            lever: vec![Vector3::zeros(); arms],
            phi: vec![Vector3::zeros(); arms],
            mix: vec![Matrix3::zeros(); arms],
        })
    }

    /// Number of arms N.
    pub fn arms(&self) -> usize {
        self.dofs.len()
    }

    /// Joints of each arm, in the order of the Jacobians' column blocks.
    pub fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    /// Total joints, the Jacobians' column count.
    pub fn total_dof(&self) -> usize {
        self.total_dof
    }

    /// The grasps `G_i = object_from_grasp[i]` \[m\].
    pub fn object_from_grasp(&self) -> &[Isometry3<f64>] {
        &self.object_from_grasp
    }

    /// A zero 6 x (total joints) matrix, the shape the Jacobian methods write (allocates: build
    /// it once).
    pub fn jacobian_zeros(&self) -> DMatrix<f64> {
        DMatrix::zeros(6, self.total_dof)
    }

    /// Arm i's estimate of the object pose in `world`, `T_o^i = T_i G_i^-1`, from its POR pose
    /// `por_i = world_from_por` \[m\].
    ///
    /// Panics if `i >= self.arms()`.
    pub fn object_estimate(&self, i: usize, por_i: &Isometry3<f64>) -> Isometry3<f64> {
        por_i * self.grasp_from_object[i]
    }

    /// The absolute pose in `world` \[m\]: the mean position of the object estimates and
    /// `R_o^0 exp(mean_i log((R_o^0)^T R_o^i))`. `por[i]` is arm i's `world_from_por`.
    /// Holding the object exactly (`T_i = T_o G_i`), it is `T_o`. Unchanged (to rounding) by
    /// permuting arms 1..N-1; arm 0 is the tangent point of the mean.
    ///
    /// Panics if `por.len() != self.arms()`.
    pub fn absolute_pose(&self, por: &[Isometry3<f64>]) -> Isometry3<f64> {
        assert_eq!(por.len(), self.arms(), "one POR pose per arm");
        let n = self.arms() as f64;
        let est0 = self.object_estimate(0, &por[0]);
        let inv0 = est0.rotation.inverse();
        let mut p_sum = est0.translation.vector;
        let mut phi_sum = Vector3::zeros();
        for (t, g) in por.iter().zip(&self.grasp_from_object).skip(1) {
            let est = t * g;
            p_sum += est.translation.vector;
            phi_sum += rotation_vector(&(inv0 * est.rotation));
        }
        Isometry3::from_parts(
            Translation3::from(p_sum / n),
            est0.rotation * UnitQuaternion::from_scaled_axis(phi_sum / n),
        )
    }

    /// Relative pose of arm i seen from arm 0's POR, `T_0^-1 T_i` (position \[m\] and rotation in
    /// arm 0's POR frame); the identity for `i = 0`.
    ///
    /// Panics if `por.len() != self.arms()` or `i >= self.arms()`.
    pub fn relative_pose(&self, por: &[Isometry3<f64>], i: usize) -> Isometry3<f64> {
        assert_eq!(por.len(), self.arms(), "one POR pose per arm");
        por[0].inverse() * por[i]
    }

    /// The relative pose of arm i while every arm holds the object: `G_0^-1 G_i` \[m\].
    ///
    /// Panics if `i >= self.arms()`.
    pub fn held_relative(&self, i: usize) -> Isometry3<f64> {
        self.grasp_from_object[0] * self.object_from_grasp[i]
    }

    /// Where arm i's POR must be for the object to be at `object = world_from_object`:
    /// `T_o G_i` \[m\].
    ///
    /// Panics if `i >= self.arms()`.
    pub fn grasp_target(&self, object: &Isometry3<f64>, i: usize) -> Isometry3<f64> {
        object * self.object_from_grasp[i]
    }

    fn check_inputs(
        &self,
        por: &[Isometry3<f64>],
        jac_world: &[&Matrix6xX<f64>],
        out: &DMatrix<f64>,
    ) -> Result<(), SpaceError> {
        for got in [por.len(), jac_world.len()] {
            if got != self.arms() {
                return Err(SpaceError::ArmCount {
                    expected: self.arms(),
                    got,
                });
            }
        }
        for (arm, (jac, &expected)) in jac_world.iter().zip(&self.dofs).enumerate() {
            if jac.ncols() != expected {
                return Err(SpaceError::DofMismatch {
                    arm,
                    expected,
                    got: jac.ncols(),
                });
            }
        }
        check_out(out, self.total_dof)
    }

    /// Exact Jacobian of [`Self::absolute_pose`] into `out` (6 x total joints, arm by arm):
    /// maps the stacked `qd` \[rad/s\] to the absolute twist `[v_a; w_a]` in `world` (`v_a` of
    /// the point `p_a`). `por[i]` is arm i's `world_from_por`, `jac_world[i]` its 6 x n_i POR
    /// Jacobian in `world`, linear rows first.
    ///
    /// Errors: wrong number of poses or Jacobians, a Jacobian of the wrong width, `out` not
    /// 6 x [`Self::total_dof`]. Allocates nothing.
    pub fn absolute_jacobian(
        &mut self,
        por: &[Isometry3<f64>],
        jac_world: &[&Matrix6xX<f64>],
        out: &mut DMatrix<f64>,
    ) -> Result<(), SpaceError> {
        self.check_inputs(por, jac_world, out)?;
        let n = self.arms() as f64;
        let rot0 = por[0].rotation * self.grasp_from_object[0].rotation;
        let inv0 = rot0.inverse();
        let mut psi = Vector3::zeros();
        for (i, (t, g)) in por.iter().zip(&self.grasp_from_object).enumerate() {
            self.lever[i] = t.rotation * g.translation.vector;
            self.phi[i] = if i == 0 {
                Vector3::zeros()
            } else {
                rotation_vector(&(inv0 * t.rotation * g.rotation))
            };
            psi += self.phi[i];
        }
        psi /= n;
        let ra = rot0 * UnitQuaternion::from_scaled_axis(psi);
        let a = matrix(&ra) * right_jacobian(&psi) / n;
        let mut m0 = Matrix3::identity();
        let others = por
            .iter()
            .zip(&self.grasp_from_object)
            .zip(&self.phi)
            .zip(&mut self.mix)
            .skip(1);
        for (((t, g), phi), mix) in others {
            // (R_o^i)^T
            let est_rot_t = matrix(&(t.rotation * g.rotation).inverse());
            *mix = a * right_jacobian_inverse(phi) * est_rot_t;
            m0 -= *mix;
        }
        self.mix[0] = m0;
        for (i, jac) in jac_world.iter().enumerate() {
            let (lever, mix) = (self.lever[i], self.mix[i]);
            map_columns(jac, self.first_col[i], out, |jv, jw| {
                ((jv + jw.cross(&lever)) / n, mix * jw)
            });
        }
        Ok(())
    }

    /// Jacobian of [`Self::relative_pose`] of arm i (`1 <= i < N`) into `out` (6 x total joints,
    /// arm by arm, zero outside arms 0 and i): maps the stacked `qd` \[rad/s\] to the relative
    /// twist in arm 0's POR frame, `v_r = R_0^T (v_i - v_0 - w_0 x (p_i - p_0))`,
    /// `w_r = R_0^T (w_i - w_0)`. Arguments as for [`Self::absolute_jacobian`].
    ///
    /// Errors: as [`Self::absolute_jacobian`], and `i = 0` or `i >= N`
    /// ([`SpaceError::NotRelative`]). Allocates nothing.
    pub fn relative_jacobian(
        &self,
        por: &[Isometry3<f64>],
        jac_world: &[&Matrix6xX<f64>],
        i: usize,
        out: &mut DMatrix<f64>,
    ) -> Result<(), SpaceError> {
        self.check_inputs(por, jac_world, out)?;
        if i == 0 || i >= self.arms() {
            return Err(SpaceError::NotRelative {
                arm: i,
                arms: self.arms(),
            });
        }
        out.fill(0.0);
        relative_columns(
            &por[0],
            jac_world[0],
            &por[i],
            jac_world[i],
            [self.first_col[0], self.first_col[i]],
            out,
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// `J_r` is the derivative in the sense `exp(phi + d) ~= exp(phi) exp(J_r d)`, on both sides
    /// of the series threshold and near pi, and `right_jacobian_inverse` is its inverse.
    #[test]
    fn right_jacobian_is_the_exp_derivative_and_inverts() {
        let axis = Vector3::new(0.3, -0.8, 0.5).normalize();
        for t in [
            0.0,
            1e-9,
            1e-3,
            0.0999,
            0.1,
            0.1001,
            0.7,
            2.0,
            3.0,
            std::f64::consts::PI,
        ] {
            let phi = axis * t;
            let jr = right_jacobian(&phi);
            let jri = right_jacobian_inverse(&phi);
            assert_relative_eq!(jr * jri, Matrix3::identity(), epsilon = 1e-13);
            let h = 1e-6;
            let base = UnitQuaternion::from_scaled_axis(phi);
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = h;
                let plus = UnitQuaternion::from_scaled_axis(phi + e);
                let minus = UnitQuaternion::from_scaled_axis(phi - e);
                // body-frame difference: log(exp(phi)^T exp(phi +- h e_k)) ~= +- J_r h e_k
                let fd = (rotation_vector(&(base.inverse() * plus))
                    - rotation_vector(&(base.inverse() * minus)))
                    / (2.0 * h);
                assert_relative_eq!(fd, jr.column(k).into_owned(), epsilon = 1e-8);
            }
        }
    }

    /// The series and the closed forms agree at the threshold.
    #[test]
    fn series_match_closed_forms_at_the_threshold() {
        let phi = Vector3::new(0.0, 0.0, SERIES_BELOW_RAD);
        let below = Vector3::new(0.0, 0.0, SERIES_BELOW_RAD * (1.0 - 1e-12));
        assert_relative_eq!(
            right_jacobian(&phi),
            right_jacobian(&below),
            epsilon = 1e-13
        );
        assert_relative_eq!(
            right_jacobian_inverse(&phi),
            right_jacobian_inverse(&below),
            epsilon = 1e-13
        );
    }

    /// Construction rejects an empty space, mismatched lengths and non-finite grasps.
    #[test]
    fn new_checks_its_arguments() {
        assert_eq!(
            CooperativeSpace::new(vec![], &[]).unwrap_err(),
            SpaceError::NoArms
        );
        assert_eq!(
            CooperativeSpace::new(vec![Isometry3::identity(); 2], &[7]).unwrap_err(),
            SpaceError::ArmCount {
                expected: 2,
                got: 1
            }
        );
        let bad = Isometry3::translation(f64::NAN, 0.0, 0.0);
        assert_eq!(
            CooperativeSpace::new(vec![Isometry3::identity(), bad], &[7, 7]).unwrap_err(),
            SpaceError::NonFiniteGrasp { arm: 1 }
        );
        let one = CooperativeSpace::new(vec![Isometry3::identity()], &[6]).unwrap();
        assert_eq!((one.arms(), one.total_dof()), (1, 6));
    }
}

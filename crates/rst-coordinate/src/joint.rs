//! The joint form of cooperative control (issue 16): the stacked task of all arms holding one
//! object, resolved together over all their joints by one [`JointCoordinator`], in place of the
//! per-arm form's coordinator ([`Cooperative`](crate::Cooperative)) and its per-arm resolvers.
//!
//! # One cycle
//!
//! 1. The object pose, its command and the bound check exactly as [`Cooperative`](crate::Cooperative)
//!    (the same code): the absolute pose of the sensed POR poses, the object's command source
//!    turning it into the object's twist `V_o = [v_o; w_o]` in `world`, and
//!    [`ModuleError::BoundExceeded`] when the relative grasp error exceeds
//!    [`Params::max_grasp_error_m`] or [`Params::max_grasp_error_rad`] (the same message).
//! 2. Each arm's POR Jacobian in `world`: `J_i = blkdiag(R_i, R_i) J_i^base`, `R_i` the rotation
//!    of its `world_from_base`. Over all `n = sum n_i` joints, arm by arm
//!    ([`CooperativeSpace`]'s column order): `J_R`, the relative Jacobians of arms `i >= 1`
//!    stacked (`6 (N - 1) x n`, rows of arm i's block in grasp 0's frame, arm 0's POR frame;
//!    [`CooperativeSpace::relative_jacobian`]), and `J_A`, the absolute Jacobian (`6 x n`,
//!    `world`; [`CooperativeSpace::absolute_jacobian`]).
//! 3. The targets: `x_R = [K e_1; ...; K e_{N-1}]` with
//!    `e_i = pose_error(G_0^-1 G_i, T_0^-1 T_i)` (the held relative pose against the sensed
//!    one, in grasp 0's frame) and `K = diag(K_p I_3, K_r I_3)`
//!    ([`Params::position_gain_per_s`], [`Params::attitude_gain_per_s`]): the relative error
//!    decays as `exp(-K t)`; `x_A = V_o` alone (the object's command source closes the loop
//!    on the absolute pose, so no further correction is added).
//! 4. Task priority (Siciliano and Slotine 1991), the relative task first, in the norm
//!    `qd^T A qd` (Whitney's weighted norm; `A` diagonal from [`JointParams::weights`],
//!    `W = A^-1`), with the damping factor `lambda` ([`JointParams::damping`]):
//!
//!    ```text
//!    M_R  = J_R W J_R^T                            6(N-1) x 6(N-1), SPD: Cholesky
//!    qd_1 = W J_R^T (M_R + lambda^2 I)^-1 x_R       level 1: the relative task
//!    Q    = W - W J_R^T M_R^-1 J_R W                W times the A-orthogonal projector on null(J_R)
//!    C    = J_R W J_A^T                             6(N-1) x 6
//!    M_A  = J_A Q J_A^T = J_A W J_A^T - C^T M_R^-1 C      6 x 6, positive semi-definite
//!    qd   = qd_1 + Q J_A^T (M_A + lambda^2 I)^+ (x_A - J_A qd_1)   level 2: the absolute task
//!    ```
//!
//!    `Q J_A^T b` is evaluated as `W (J_A^T b - J_R^T (M_R^-1 C) b)`: no `n x n` matrix is
//!    formed. With `lambda > 0`, `(M_A + lambda^2 I)^+` is the inverse, by Cholesky
//!    factorisation. With `lambda = 0` it is the pseudoinverse of `M_A` (symmetric
//!    eigen-decomposition) over its eigenvalues above `1e-12` of the largest (singular values
//!    of the projected, weighted absolute Jacobian above `1e-6` of the largest; the rounding of
//!    the Schur complement is about `1e-16` of the largest eigenvalue): the dropped directions
//!    are absolute twists that no joint motion keeping the relative task can give, so the
//!    absolute task is met as well as it can be (least squares) without disturbing the
//!    relative one, and with bounded rates. (A direction `b` in the null space of `M_A` moves
//!    no joint: `|Q J_A^T b|_A^2 = b^T M_A b`.) The projector is built from the *undamped*
//!    `M_R` (as Chiaverini 1997 keeps it exact: a damped projector lets the second level leak
//!    into the first, by `lambda^2 (M_R + lambda^2 I)^-1 C b`, which grows without bound as the
//!    second level nears a conflict), so `J_R Q = 0` and level 2 never changes `J_R qd`. A
//!    numerically singular `M_R` is regularised just enough to factor
//!    (`M_R + 1e-12 max_k (M_R)_kk I`) and the cycle flagged `residual`.
//!
//!    Properties: with `lambda = 0` and both levels feasible, `qd` meets `J_R qd = x_R` and
//!    `J_A qd = x_A`, and is the solution of least A-norm of the stacked system (the two
//!    levels do not conflict there); for any `lambda`, `qd = W S^T y` for some `y` with
//!    `S = [J_R; J_A]`, so `qd` is A-orthogonal to the null space of `S`: adding any null-space
//!    motion only increases `qd^T A qd`.
//! 5. If a joint exceeds its rate limit, all arms' rates are scaled down together by the one
//!    factor that brings the worst joint to its limit (`rate_limited`; the direction of the
//!    stacked `qd`, hence of the relative and the absolute twist, is kept: the relative task
//!    is scaled, not broken).
//! 6. Per arm: its joint command (`qd_i`, the diagnostics below) and its share of the task, the
//!    POR twist its rates give in its `base`, `J_i^base qd_i`, with the object's status, goal
//!    (its grasp target at the object's goal, in its `base`) and errors, as the per-arm form
//!    writes them.
//!
//! # Why the two forms agree where their tasks coincide
//!
//! `J_R = L_R B` and `J_A = L_A B` with `B = blkdiag(J_i)` and `L` the map from the arms' POR
//! twists to the relative and absolute twists, which is invertible (the relative twists fix
//! every arm's twist against arm 0's, and the absolute one is then arm 0's, moved rigidly).
//! The stacked task `S qd = x` is therefore the per-arm task `J_i qd_i = V_i` with
//! `V = L^-1 x`, and its least-norm solution (block-diagonal `A`) decouples into the arms'
//! own least-norm solutions. With held grasps the per-arm form's twists are `L^-1 x` (the rigid
//! transport of `V_o`, zero relative twist), so with unit weights, no damping and feasible
//! tasks the joint form's rates are the per-arm form's pseudoinverse rates. They differ where
//! the arms cannot both do their share (a singular arm: the joint form lets the other arms take
//! over the absolute motion, keeping the grasp) and in how grasp errors are corrected (here on
//! the relative pose, there on each arm's pose against the estimated object).
//!
//! # Diagnostics
//!
//! Every arm's joint command carries the diagnostics of the stacked solve (the same in every
//! arm, except its weights):
//! - `sigma_min`: the smallest singular value of the two levels' weighted Jacobians,
//!   `J_R W^1/2` (level 1) and the projected `J_A W^1/2 P` (level 2, `P` the orthogonal
//!   projector onto the null space of `J_R W^1/2`); the stacked Jacobian is singular exactly
//!   when one of them is. `condition`: the larger of the two levels' condition numbers. Both
//!   are the square roots of the extreme eigenvalues of `M_R` and `M_A`: exact with
//!   [`Diagnostics::Exact`] (`rst_resolve::eigen6::extreme_eigenvalues` for a 6 x 6 matrix,
//!   cyclic Jacobi rotations for a larger `M_R`; for `M_A` without damping, its
//!   eigen-decomposition). With [`Diagnostics::Cheap`], for a level where one shifted
//!   factorisation (`M - s I`, `s` the largest-eigenvalue bound over
//!   `CONDITION_WARNING^2`) proves its condition number below [`CONDITION_WARNING`], they
//!   are the square roots of the extreme pivots of its `L D L^T` factorisation (`sigma_min`
//!   an upper bound, `sigma_max` and the condition number lower bounds), else exact. The
//!   joint rates and the reason flags are the same either way.
//! - `manipulability`: `sqrt(det(S W S^T))` of the stacked weighted Jacobian
//!   (`= sqrt(det M_R det M_A)`; with unit weights, Yoshikawa's measure of the stacked task).
//! - `residual`: `|S qd - x|` over the stacked rows (relative, then absolute), after the rate
//!   scaling. `rate_scale`, `damping` (`lambda`), `weights` (the arm's diagonal of `A`),
//!   `at_stop` (all false: the joint form does not model the stops).
//! - `reasons`: `damped` (`lambda > 0`), `rate_limited`, `near_singular` (`condition` above
//!   [`CONDITION_WARNING`]), `residual` (the relative residual of the solve, before rate
//!   scaling, above [`RESIDUAL_TOLERANCE`], or `M_R` regularised), `non_finite_input` (a
//!   non-finite target or Jacobian: every arm gets zero rates).
//!
//! # Allocation
//!
//! [`CooperativeJoint::new`] sizes every buffer; a step then allocates nothing (hand-written
//! loops instead of nalgebra's dynamic products, which allocate; an in-place Cholesky
//! factorisation and Jacobi iteration for `M_R`; fixed-size 6 x 6 algebra for `M_A`:
//! `rst_resolve`'s `Chol6` and `eigen6`, nalgebra's `SymmetricEigen`). The
//! relative Jacobians cost `O(N (N - 1) n)`, `M_R` and `C` `O(N^2 n)`, the factorisation
//! `O(N^3)`: dense dynamic storage serves every size up to [`MAX_ARMS`] arms.
//!
//! References: B. Siciliano and J.-J. E. Slotine, "A general framework for managing multiple
//! tasks in highly redundant robotic systems", Proc. ICAR 1991; P. Chiacchio, S. Chiaverini and
//! B. Siciliano, "Direct and inverse kinematics for coordinated motion tasks of a
//! two-manipulator system", ASME J. Dyn. Sys. Meas. Control 118(4), 1996; S. Chiaverini,
//! "Singularity-robust task-priority redundancy resolution for real-time kinematic control of
//! robot manipulators", IEEE Trans. Robotics and Automation 13(3), 1997.

use crate::coordinator::{CoordinatedArm, Grasped, Params};
use crate::space::CooperativeSpace;
use crate::stacked::Stacked;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Matrix6xX};
use rst_core::{
    CommandSource, CoordinatedInputs, CoordinatedJointOutputs, Diagnostics, JointCoordinator,
    Module, ModuleError, Reasons, TaskCommand, Tick, Twist,
};
use rst_kinematics::pose_error;
use rst_resolve::shared::{non_finite_command, scale_to_rate_limits, MAX_TWIST};
use serde::{Deserialize, Serialize};

/// The most arms a [`CooperativeJoint`] coordinates (the per-cycle list of their Jacobians
/// lives on the stack).
pub const MAX_ARMS: usize = 16;

/// Condition number of a level's weighted Jacobian above which the cycle is flagged
/// `near_singular` (dimensionless; the resolvers' default warning).
pub const CONDITION_WARNING: f64 = 100.0;

/// Residual of the stacked solve relative to the stacked target, `|S qd - x| / |x|`, above which
/// the cycle is flagged `residual` (dimensionless). The damping's own residual at the default
/// factor is about `lambda^2 / sigma^2`, below `1e-4` wherever the levels' singular values are
/// above 0.1.
pub const RESIDUAL_TOLERANCE: f64 = 1e-3;

/// The solve of the joint form, beside the per-arm form's [`Params`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct JointParams {
    /// Damped least squares factor `lambda` of both levels, >= 0 (units of the weighted
    /// Jacobians: m/rad on linear rows, 1 on angular rows; 0 = the exact law); default 1e-3.
    pub damping: f64,
    /// Whitney's weights: per arm (in the arms' order), per joint (base to tip), each finite
    /// and > 0, the diagonal of `A` in the minimised norm `qd^T A qd` (dimensionless; only
    /// their ratios matter without damping); default `None`, unity.
    pub weights: Option<Vec<Vec<f64>>>,
}

impl Default for JointParams {
    fn default() -> Self {
        Self {
            damping: 1e-3,
            weights: None,
        }
    }
}

impl JointParams {
    /// Check the values that do not depend on the arms (the number of weights is checked by
    /// [`CooperativeJoint::new`]); the error names the first bad field.
    pub fn validate(&self) -> Result<(), ModuleError> {
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(ModuleError::InvalidParam {
                field: "damping".into(),
                reason: format!(
                    "must be finite and >= 0, got {}",
                    rst_core::fmt::short(self.damping)
                ),
            });
        }
        for (i, arm) in self.weights.iter().flatten().enumerate() {
            for (j, w) in arm.iter().enumerate() {
                if !(w.is_finite() && *w > 0.0) {
                    return Err(ModuleError::InvalidParam {
                        field: format!("weights[{i}][{j}]"),
                        reason: format!("must be finite and > 0, got {}", rst_core::fmt::short(*w)),
                    });
                }
            }
        }
        Ok(())
    }
}

/// Arms holding one rigid object, their stacked task resolved over all their joints at once:
/// see the module documentation.
pub struct CooperativeJoint {
    held: Grasped,
    joint: JointParams,
    diagnostics: Diagnostics,
    /// First column of each arm in the stacked Jacobians.
    first: Vec<usize>,
    /// `R_i`, the rotation of each arm's `world_from_base`.
    base_rotation: Vec<Matrix3<f64>>,
    /// The diagonal of `A`, stacked.
    weights: Vec<f64>,
    /// Joint rate limits \[rad/s\], stacked.
    limits: Vec<f64>,
    /// Each arm's POR Jacobian in `world`, this cycle.
    jac_world: Vec<Matrix6xX<f64>>,
    /// Placeholder for the unused entries of the per-cycle list of Jacobians.
    no_jacobian: Matrix6xX<f64>,
    /// One relative Jacobian, `6 x n`.
    j_rel_one: DMatrix<f64>,
    stacked: Stacked,
    /// The stacked joint rates \[rad/s\].
    qd: DVector<f64>,
}

impl std::fmt::Debug for CooperativeJoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CooperativeJoint")
            .field("arms", &self.held.arms)
            .field("params", &self.held.params)
            .field("joint", &self.joint)
            .field("object_source", &self.held.object_source_kind())
            .finish()
    }
}

impl CooperativeJoint {
    /// A joint coordinator of `arms` (at least two, at most [`MAX_ARMS`]) holding one object,
    /// commanded by `object_source` (a command source of no joints whose `base` is `world`),
    /// with the gains and bounds of `params` (as [`Cooperative`](crate::Cooperative)) and the
    /// solve of `joint`. `rate_limits_rad_s[i]` are arm i's joint rate limits \[rad/s\], base to
    /// tip, each > 0 (infinite: none), from its model (`rst_resolve::shared::rate_limits`).
    /// Validates `params`, `joint`, and the lengths of the weights and the limits.
    pub fn new(
        arms: Vec<CoordinatedArm>,
        rate_limits_rad_s: Vec<Vec<f64>>,
        object_source: Box<dyn CommandSource>,
        params: &Params,
        joint: &JointParams,
    ) -> Result<Self, ModuleError> {
        joint.validate()?;
        let invalid = |field: String, reason: String| ModuleError::InvalidParam { field, reason };
        if arms.len() > MAX_ARMS {
            return Err(invalid(
                "arms".into(),
                format!(
                    "the joint form coordinates at most {MAX_ARMS} arms, got {}",
                    arms.len()
                ),
            ));
        }
        let held = Grasped::new(arms, object_source, params)?;
        let arms = &held.arms;
        let lists = [
            ("rate_limits_rad_s", Some(&rate_limits_rad_s)),
            ("weights", joint.weights.as_ref()),
        ];
        for (field, list) in lists {
            let Some(list) = list else { continue };
            if list.len() != arms.len() {
                return Err(invalid(
                    field.into(),
                    format!("one list per arm: {} arms, got {}", arms.len(), list.len()),
                ));
            }
            for (i, (values, arm)) in list.iter().zip(arms).enumerate() {
                if values.len() != arm.dof {
                    return Err(invalid(
                        format!("{field}[{i}]"),
                        format!(
                            "arm `{}` has {} joints, got {} values",
                            arm.id,
                            arm.dof,
                            values.len()
                        ),
                    ));
                }
            }
        }
        for (i, values) in rate_limits_rad_s.iter().enumerate() {
            for (j, v) in values.iter().enumerate() {
                if v.is_nan() || *v <= 0.0 {
                    return Err(invalid(
                        format!("rate_limits_rad_s[{i}][{j}]"),
                        format!("must be > 0, got {}", rst_core::fmt::short(*v)),
                    ));
                }
            }
        }
        let mut first = Vec::with_capacity(arms.len());
        let mut n = 0;
        for arm in arms {
            first.push(n);
            n += arm.dof;
        }
        let weights: Vec<f64> = match &joint.weights {
            Some(w) => w.iter().flatten().copied().collect(),
            None => vec![1.0; n],
        };
        let mut stacked = Stacked::new(6 * (arms.len() - 1), n);
        for (w, a) in stacked.inv_w.iter_mut().zip(&weights) {
            *w = 1.0 / a;
        }
        Ok(Self {
            first,
            base_rotation: arms
                .iter()
                .map(|a| a.world_from_base.rotation.to_rotation_matrix().into_inner())
                .collect(),
            weights,
            limits: rate_limits_rad_s.into_iter().flatten().collect(),
            jac_world: arms.iter().map(|a| Matrix6xX::zeros(a.dof)).collect(),
            no_jacobian: Matrix6xX::zeros(0),
            j_rel_one: DMatrix::zeros(6, n),
            stacked,
            qd: DVector::zeros(n),
            joint: joint.clone(),
            diagnostics: Diagnostics::default(),
            held,
        })
    }

    /// The cooperative task space of the arms.
    pub fn space(&self) -> &CooperativeSpace {
        &self.held.space
    }

    /// The gains and bounds.
    pub fn params(&self) -> &Params {
        &self.held.params
    }

    /// The solve's parameters.
    pub fn joint_params(&self) -> &JointParams {
        &self.joint
    }

    /// The sensed POR poses in `world` of the last step.
    pub fn por_in_world(&self) -> &[Isometry3<f64>] {
        &self.held.por
    }

    /// Fill the stacked Jacobians and targets from the sensed kinematics and the object's
    /// twist; false when one is not finite.
    fn stack(
        &mut self,
        kind: &'static str,
        input: &dyn CoordinatedInputs,
        object: &TaskCommand,
    ) -> Result<bool, ModuleError> {
        let arms = self.held.arms.len();
        for i in 0..arms {
            let jac = &input.kinematics(i).jac_por_in_base;
            let rot = &self.base_rotation[i];
            let out = &mut self.jac_world[i];
            for c in 0..jac.ncols() {
                for r in 0..3 {
                    let (mut v, mut w) = (0.0, 0.0);
                    for k in 0..3 {
                        v += rot[(r, k)] * jac[(k, c)];
                        w += rot[(r, k)] * jac[(k + 3, c)];
                    }
                    out[(r, c)] = v;
                    out[(r + 3, c)] = w;
                }
            }
        }
        let failed = |e: crate::space::SpaceError| ModuleError::Failed {
            kind,
            message: e.to_string(),
        };
        let mut refs = [&self.no_jacobian; MAX_ARMS];
        for (r, j) in refs.iter_mut().zip(&self.jac_world) {
            *r = j;
        }
        let refs = &refs[..arms];
        let stacked = &mut self.stacked;
        self.held
            .space
            .absolute_jacobian(&self.held.por, refs, &mut stacked.j_abs)
            .map_err(failed)?;
        let (kp, kr) = (
            self.held.params.position_gain_per_s,
            self.held.params.attitude_gain_per_s,
        );
        for i in 1..arms {
            self.held
                .space
                .relative_jacobian(&self.held.por, refs, i, &mut self.j_rel_one)
                .map_err(failed)?;
            let row = 6 * (i - 1);
            for c in 0..self.j_rel_one.ncols() {
                for r in 0..6 {
                    stacked.j_rel[(row + r, c)] = self.j_rel_one[(r, c)];
                }
            }
            let space = &self.held.space;
            let e = pose_error(
                &space.held_relative(i),
                &space.relative_pose(&self.held.por, i),
            );
            for r in 0..6 {
                stacked.x_rel[row + r] = e[r] * if r < 3 { kp } else { kr };
            }
        }
        stacked.x_abs = object.twist_por_in_base;
        let finite = stacked.x_abs.iter().all(|v| v.is_finite())
            && stacked.x_rel.iter().all(|v| v.is_finite())
            && stacked.j_abs.iter().all(|v| v.is_finite())
            && stacked.j_rel.iter().all(|v| v.is_finite());
        Ok(finite)
    }
}

impl Module for CooperativeJoint {
    fn kind(&self) -> &'static str {
        "cooperative_joint"
    }

    fn start(&mut self, tick: &Tick) -> Result<(), ModuleError> {
        self.held.start(tick)
    }

    fn stop(&mut self) -> Result<(), ModuleError> {
        self.held.stop()
    }
}

impl JointCoordinator for CooperativeJoint {
    fn arms(&self) -> usize {
        self.held.arms.len()
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.diagnostics = diagnostics;
    }

    fn step(
        &mut self,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
        object: &mut TaskCommand,
        out: &mut dyn CoordinatedJointOutputs,
    ) -> Result<(), ModuleError> {
        let kind = self.kind();
        self.held.sense(kind, input, out.arms())?;
        for (i, arm) in self.held.arms.iter().enumerate() {
            let jc = out.joint_command(i);
            for got in [
                jc.qd.len(),
                jc.diagnostics.weights.len(),
                jc.diagnostics.at_stop.len(),
            ] {
                if got != arm.dof {
                    return Err(ModuleError::DofMismatch {
                        expected: arm.dof,
                        got,
                    });
                }
            }
        }
        self.held.check_bound(kind, tick, input)?;
        self.held.command_object(tick, object)?;

        if !self.stack(kind, input, object)? {
            for i in 0..self.held.arms.len() {
                non_finite_command(out.joint_command(i));
                let cmd = out.command(i);
                cmd.twist_por_in_base = Twist::zeros();
                self.held.share(i, object, cmd);
            }
            return Ok(());
        }
        let largest = self.stacked.target_max();
        if largest > MAX_TWIST {
            let scale = MAX_TWIST / largest;
            self.stacked.x_rel *= scale;
            self.stacked.x_abs *= scale;
        }
        let lambda = self.joint.damping;
        let solved =
            self.stacked
                .solve(lambda, self.diagnostics == Diagnostics::Exact, &mut self.qd);
        let mut reasons = Reasons::NONE;
        let solve_residual = self.stacked.residual(&self.qd);
        if solve_residual > RESIDUAL_TOLERANCE * self.stacked.target_norm() || solved.regularised {
            reasons.insert(Reasons::RESIDUAL);
        }
        if lambda > 0.0 {
            reasons.insert(Reasons::DAMPED);
        }
        if solved.condition > CONDITION_WARNING {
            reasons.insert(Reasons::NEAR_SINGULAR);
        }
        let rate_scale = scale_to_rate_limits(&mut self.qd, &self.limits);
        let residual = if rate_scale < 1.0 {
            reasons.insert(Reasons::RATE_LIMITED);
            self.stacked.residual(&self.qd)
        } else {
            solve_residual
        };

        for (i, arm) in self.held.arms.iter().enumerate() {
            let qd = self.qd.rows(self.first[i], arm.dof);
            let jc = out.joint_command(i);
            jc.qd.copy_from(&qd);
            let d = &mut jc.diagnostics;
            d.reset();
            d.sigma_min = solved.sigma_min;
            d.condition = solved.condition;
            d.manipulability = solved.manipulability;
            d.residual = residual;
            d.rate_scale = rate_scale;
            d.damping = lambda;
            for (w, a) in d
                .weights
                .iter_mut()
                .zip(&self.weights[self.first[i]..self.first[i] + arm.dof])
            {
                *w = *a;
            }
            d.reasons = reasons;
            let jac = &input.kinematics(i).jac_por_in_base;
            let cmd = out.command(i);
            for r in 0..6 {
                let mut s = 0.0;
                for j in 0..arm.dof {
                    s += jac[(r, j)] * qd[j];
                }
                cmd.twist_por_in_base[r] = s;
            }
            self.held.share(i, object, cmd);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bad joint parameters are refused, naming the field.
    #[test]
    fn joint_params_are_validated() {
        assert!(JointParams::default().validate().is_ok());
        for (p, field) in [
            (
                JointParams {
                    damping: -1.0,
                    ..JointParams::default()
                },
                "damping",
            ),
            (
                JointParams {
                    weights: Some(vec![vec![1.0, 2.0], vec![1.0, 0.0]]),
                    ..JointParams::default()
                },
                "weights[1][1]",
            ),
        ] {
            match p.validate() {
                Err(ModuleError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}

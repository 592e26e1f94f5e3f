//! The cooperative coordinator: arms holding one rigid object, the loop closed between them.
//!
//! Each cycle, from every arm's sensed POR pose (the kinematics of its sensed state, moved to
//! `world` by the arm's base pose):
//!
//! 1. the object pose is the absolute pose of the cooperative task space
//!    ([`CooperativeSpace::absolute_pose`]: the mean of what each grasp says of the object);
//! 2. the object's command source (any task-space command of `rst-command`, built for an "arm"
//!    of no joints whose `base` is `world`) turns that pose into the object's twist `V_o`
//!    (`v_o` of the object origin, `w_o`, in `world`): the goal-oriented law of Eqs. 9 and 10
//!    applied to the object, with its profile, capture and stall detection;
//! 3. the held grasps bound the relative error: for every arm `i >= 1`, the pose of its grasp
//!    seen from arm 0's against the held one ([`CooperativeSpace::held_relative`]); beyond
//!    [`Params::max_grasp_error_m`] or [`Params::max_grasp_error_rad`] the step returns
//!    [`ModuleError::BoundExceeded`], naming the arm, the bound and what limits each arm;
//! 4. arm `i`'s POR twist is the object's twist carried rigidly to the grasp target
//!    `T_o G_i` (`v = v_o + w_o x (p_i* - p_o)`, `w = w_o`) plus a correction of its own grasp
//!    error `e_i = pose_error(T_o G_i, T_i)` with the gains `K_p`, `K_r` \[1/s\]: the relative
//!    error decays as `exp(-K t)` however the resolvers and plants of the arms differ, where the
//!    open-loop run (every arm given the same twist) lets it drift.
//!
//! Each arm's command is written in its `base`; its status, goal (the arm's grasp target at
//! the object's goal) and remaining errors are the object's, so the run ends when the object
//! arrives. The object's own command goes to `object` (its twist in `world`).

use crate::space::CooperativeSpace;
use nalgebra::{Isometry3, Vector3};
use rst_core::{
    CommandSource, CoordinatedInputs, CoordinatedOutputs, Coordinator, JointFlags, JointState,
    Module, ModuleError, PoseJacobian, TaskCommand, TaskMask, Tick, Twist,
};
use rst_kinematics::pose_error;
use serde::{Deserialize, Serialize};

/// The gains and bounds of the coordinator, SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Params {
    /// Gain of the grasp position correction \[1/s\], >= 0 (0: open loop between the arms).
    pub position_gain_per_s: f64,
    /// Gain of the grasp attitude correction \[1/s\], >= 0.
    pub attitude_gain_per_s: f64,
    /// Largest relative grasp position error before the run stops \[m\], > 0.
    pub max_grasp_error_m: f64,
    /// Largest relative grasp attitude error before the run stops \[rad\], > 0.
    pub max_grasp_error_rad: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            position_gain_per_s: 2.0,
            attitude_gain_per_s: 2.0,
            max_grasp_error_m: 0.02,
            max_grasp_error_rad: 5f64.to_radians(),
        }
    }
}

/// The highest gain the coordinator takes, as a fraction of the control rate: a correction of
/// `K dt` per cycle beyond 1 overshoots the error it corrects.
pub const MAX_GAIN_TIMES_PERIOD: f64 = 1.0;

impl Params {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ModuleError> {
        let bad = |field: &str, reason: String| ModuleError::InvalidParam {
            field: field.into(),
            reason,
        };
        for (field, v) in [
            ("position_gain_per_s", self.position_gain_per_s),
            ("attitude_gain_per_s", self.attitude_gain_per_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(
                    field,
                    format!(
                        "must be a finite gain >= 0, got {}",
                        rst_core::fmt::short(v)
                    ),
                ));
            }
        }
        for (field, v) in [
            ("max_grasp_error_m", self.max_grasp_error_m),
            ("max_grasp_error_rad", self.max_grasp_error_rad),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(
                    field,
                    format!(
                        "must be a finite bound > 0, got {}",
                        rst_core::fmt::short(v)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Check the gains against the control period `dt_s` \[s\]: at most
    /// [`MAX_GAIN_TIMES_PERIOD`] `/ dt_s`.
    pub fn validate_rate(&self, dt_s: f64) -> Result<(), ModuleError> {
        for (field, k) in [
            ("position_gain_per_s", self.position_gain_per_s),
            ("attitude_gain_per_s", self.attitude_gain_per_s),
        ] {
            if k * dt_s > MAX_GAIN_TIMES_PERIOD {
                return Err(ModuleError::InvalidParam {
                    field: field.into(),
                    reason: format!(
                        "a gain of {} /s corrects {} times the error per cycle of {} s: it \
                         must be at most {} /s at this rate, got {}",
                        rst_core::fmt::short(k),
                        rst_core::fmt::short(k * dt_s),
                        rst_core::fmt::short(dt_s),
                        rst_core::fmt::short(MAX_GAIN_TIMES_PERIOD / dt_s),
                        rst_core::fmt::short(k)
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The condition number of an arm's POR Jacobian above which a violated bound's message calls
/// the arm near a singularity: the resolvers' default `near_singular` threshold
/// (`rst_resolve::Params::condition_warning`).
pub const NEAR_SINGULAR_CONDITION: f64 = 100.0;

/// A length in millimetres for a message, to the micrometre.
fn mm(m: f64) -> String {
    format!("{:.3}", m * 1e3)
}

/// An angle in degrees for a message.
fn deg(rad: f64) -> String {
    format!("{:.3}", rad.to_degrees())
}

/// One coordinated arm as the coordinator sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordinatedArm {
    /// Arm id (for messages).
    pub id: String,
    /// Number of joints.
    pub dof: usize,
    /// Pose of the arm's base in `world`.
    pub world_from_base: Isometry3<f64>,
    /// The grasp: the arm's POR in the object frame while holding (`T_i = T_o G_i`).
    pub object_from_grasp: Isometry3<f64>,
}

/// The relative grasp error of a set of POR poses (`world`): the largest, over arms `i >= 1`,
/// of the pose of grasp `i` seen from grasp 0 against the held one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GraspError {
    /// Largest position error \[m\].
    pub position_m: f64,
    /// Largest attitude error \[rad\].
    pub attitude_rad: f64,
    /// The arm of the largest position error (0 for a single arm).
    pub worst_position_arm: usize,
    /// The arm of the largest attitude error (0 for a single arm).
    pub worst_attitude_arm: usize,
}

/// The relative grasp error of `por` (every arm's POR pose in `world`) in `space`.
pub fn grasp_error(space: &CooperativeSpace, por: &[Isometry3<f64>]) -> GraspError {
    let mut e = GraspError::default();
    for i in 1..por.len() {
        let d = pose_error(&space.held_relative(i), &space.relative_pose(por, i));
        let (p, a) = (d.fixed_rows::<3>(0).norm(), d.fixed_rows::<3>(3).norm());
        if p > e.position_m {
            e.position_m = p;
            e.worst_position_arm = i;
        }
        if a > e.attitude_rad {
            e.attitude_rad = a;
            e.worst_attitude_arm = i;
        }
    }
    e
}

/// What both forms of cooperative control share ([`Cooperative`], and
/// [`CooperativeJoint`](crate::CooperativeJoint)): the arms, their task space, the gains and
/// bounds, the object's command source, and each cycle's sensed POR poses. Each cycle:
/// [`sense`](Self::sense) (counts, dofs, the POR poses in `world`),
/// [`check_bound`](Self::check_bound) (the relative grasp error against its bounds),
/// [`command_object`](Self::command_object) (the object pose and its command), then per arm
/// [`share`](Self::share) (the object's status, goal and errors in the arm's command).
pub(crate) struct Grasped {
    pub(crate) arms: Vec<CoordinatedArm>,
    pub(crate) space: CooperativeSpace,
    pub(crate) params: Params,
    object_source: Box<dyn CommandSource>,
    /// The sensed POR pose of every arm in `world`, this cycle.
    pub(crate) por: Vec<Isometry3<f64>>,
    /// The object as an "arm" of no joints for its command source: its pose in `world`.
    object_state: JointState,
    object_kinematics: PoseJacobian,
}

impl Grasped {
    /// The shared part of `arms` (at least two) holding one object, commanded by
    /// `object_source`. Validates `params`.
    pub(crate) fn new(
        arms: Vec<CoordinatedArm>,
        object_source: Box<dyn CommandSource>,
        params: &Params,
    ) -> Result<Self, ModuleError> {
        params.validate()?;
        if arms.len() < 2 {
            return Err(ModuleError::InvalidParam {
                field: "arms".into(),
                reason: format!(
                    "a cooperative task needs at least two arms, got {}",
                    arms.len()
                ),
            });
        }
        let dofs: Vec<usize> = arms.iter().map(|a| a.dof).collect();
        let space =
            CooperativeSpace::new(arms.iter().map(|a| a.object_from_grasp).collect(), &dofs)
                .map_err(|e| ModuleError::InvalidParam {
                    field: "grasps".into(),
                    reason: e.to_string(),
                })?;
        Ok(Self {
            por: vec![Isometry3::identity(); arms.len()],
            arms,
            space,
            params: *params,
            object_source,
            object_state: JointState::zeros(0),
            object_kinematics: PoseJacobian::zeros(0),
        })
    }

    /// The object source's kind (for `Debug`).
    pub(crate) fn object_source_kind(&self) -> &'static str {
        self.object_source.kind()
    }

    /// Check the gains against the period and start the object source.
    pub(crate) fn start(&mut self, tick: &Tick) -> Result<(), ModuleError> {
        self.params.validate_rate(tick.dt_s)?;
        self.object_source.start(tick)
    }

    /// Stop the object source.
    pub(crate) fn stop(&mut self) -> Result<(), ModuleError> {
        self.object_source.stop()
    }

    /// Check that `input` and the outputs (`outputs` arms) have the arms it was built for and
    /// every arm's kinematics its dof, and take every arm's sensed POR pose to `world`.
    pub(crate) fn sense(
        &mut self,
        kind: &'static str,
        input: &dyn CoordinatedInputs,
        outputs: usize,
    ) -> Result<(), ModuleError> {
        let n = self.arms.len();
        for got in [input.arms(), outputs] {
            if got != n {
                return Err(ModuleError::Failed {
                    kind,
                    message: format!("built for {n} arms, given {got}"),
                });
            }
        }
        for (i, arm) in self.arms.iter().enumerate() {
            let k = input.kinematics(i);
            if k.dof() != arm.dof {
                return Err(ModuleError::DofMismatch {
                    expected: arm.dof,
                    got: k.dof(),
                });
            }
            self.por[i] = arm.world_from_base * k.base_from_por;
        }
        Ok(())
    }

    /// The relative grasp error of the sensed poses against the bounds:
    /// [`ModuleError::BoundExceeded`] (of module `kind`) beyond either, or when not finite.
    pub(crate) fn check_bound(
        &self,
        kind: &'static str,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
    ) -> Result<(), ModuleError> {
        let e = grasp_error(&self.space, &self.por);
        if e.position_m > self.params.max_grasp_error_m
            || e.attitude_rad > self.params.max_grasp_error_rad
            || !(e.position_m.is_finite() && e.attitude_rad.is_finite())
        {
            return Err(self.bound_exceeded(kind, tick, input, &e));
        }
        Ok(())
    }

    /// The object pose (the absolute pose of the sensed POR poses) and its command of `tick`,
    /// written to `object` by the object's command source. Returns the pose.
    pub(crate) fn command_object(
        &mut self,
        tick: &Tick,
        object: &mut TaskCommand,
    ) -> Result<Isometry3<f64>, ModuleError> {
        let object_pose = self.space.absolute_pose(&self.por);
        self.object_kinematics.base_from_por = object_pose;
        self.object_source
            .step(tick, &self.object_state, &self.object_kinematics, object)?;
        Ok(object_pose)
    }

    /// Everything of arm `i`'s command but its twist: the full mask, and the object's status,
    /// goal (the arm's grasp target at the object's goal, in its `base`) and remaining errors.
    pub(crate) fn share(&self, i: usize, object: &TaskCommand, cmd: &mut TaskCommand) {
        let arm = &self.arms[i];
        cmd.mask = TaskMask::FULL;
        cmd.status = object.status;
        cmd.goal_in_base = object
            .goal_in_base
            .map(|g| arm.world_from_base.inverse() * self.space.grasp_target(&g, i));
        cmd.position_error_m = object.position_error_m;
        cmd.angle_error_rad = object.angle_error_rad;
        cmd.goal_index = object.goal_index;
    }

    /// What limits arm `i` now, for the message of a violated bound: its joints at a stop or
    /// rate limited, and the smallest singular value of its Jacobian. Runs once, at the end.
    fn limits_of(&self, input: &dyn CoordinatedInputs, i: usize) -> String {
        let state = input.state(i);
        let mut parts = Vec::new();
        for (j, f) in state.flags.iter().enumerate() {
            let q = state
                .sensed
                .q
                .get(j)
                .copied()
                .unwrap_or(f64::NAN)
                .to_degrees();
            if f.intersects(JointFlags::AT_LOW_STOP | JointFlags::AT_HIGH_STOP) {
                parts.push(format!("joint {} at its stop ({q:.2} deg)", j + 1));
            } else if f.contains(JointFlags::RATE_LIMITED) {
                parts.push(format!("joint {} rate limited", j + 1));
            }
        }
        let sv = input
            .kinematics(i)
            .jac_por_in_base
            .clone()
            .svd(false, false)
            .singular_values;
        let (lo, hi) = sv.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
            (lo.min(*s), hi.max(*s))
        });
        let condition = hi / lo;
        if condition > NEAR_SINGULAR_CONDITION {
            parts.push(format!(
                "near a singularity: condition number {condition:.0}, smallest singular value \
                 {lo:.4}"
            ));
        } else {
            parts.push(format!(
                "condition number {condition:.1}, smallest singular value {lo:.4}"
            ));
        }
        let target = self
            .space
            .grasp_target(&self.space.absolute_pose(&self.por), i);
        let own = pose_error(&target, &self.por[i]);
        format!(
            "arm `{}` is {} mm, {} deg from its grasp ({})",
            self.arms[i].id,
            mm(own.fixed_rows::<3>(0).norm()),
            deg(own.fixed_rows::<3>(3).norm()),
            parts.join(", ")
        )
    }

    fn bound_exceeded(
        &self,
        kind: &'static str,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
        e: &GraspError,
    ) -> ModuleError {
        let p = &self.params;
        let (what, arm) = if e.position_m > p.max_grasp_error_m {
            (
                format!(
                    "relative grasp position error {} mm exceeds its bound {} mm",
                    mm(e.position_m),
                    rst_core::fmt::short(p.max_grasp_error_m * 1e3)
                ),
                e.worst_position_arm,
            )
        } else {
            (
                format!(
                    "relative grasp attitude error {} deg exceeds its bound {} deg",
                    deg(e.attitude_rad),
                    rst_core::fmt::short(p.max_grasp_error_rad.to_degrees())
                ),
                e.worst_attitude_arm,
            )
        };
        ModuleError::BoundExceeded {
            kind,
            message: format!(
                "at t = {} s the grasp of arm `{}` relative to arm `{}` cannot be held: {what}; \
                 {}; {}",
                rst_core::fmt::short(tick.t_s),
                self.arms[arm].id,
                self.arms[0].id,
                self.limits_of(input, arm),
                self.limits_of(input, 0),
            ),
        }
    }
}

/// Arms holding one rigid object: see the module documentation.
pub struct Cooperative {
    held: Grasped,
}

impl std::fmt::Debug for Cooperative {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cooperative")
            .field("arms", &self.held.arms)
            .field("params", &self.held.params)
            .field("object_source", &self.held.object_source_kind())
            .finish()
    }
}

impl Cooperative {
    /// A coordinator of `arms` (at least two) holding one object, commanded by
    /// `object_source` (a command source of no joints whose `base` is `world`). Validates
    /// `params`.
    pub fn new(
        arms: Vec<CoordinatedArm>,
        object_source: Box<dyn CommandSource>,
        params: &Params,
    ) -> Result<Self, ModuleError> {
        Ok(Self {
            held: Grasped::new(arms, object_source, params)?,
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

    /// The sensed POR poses in `world` of the last step.
    pub fn por_in_world(&self) -> &[Isometry3<f64>] {
        &self.held.por
    }
}

impl Module for Cooperative {
    fn kind(&self) -> &'static str {
        "cooperative"
    }

    fn start(&mut self, tick: &Tick) -> Result<(), ModuleError> {
        self.held.start(tick)
    }

    fn stop(&mut self) -> Result<(), ModuleError> {
        self.held.stop()
    }
}

impl Coordinator for Cooperative {
    fn arms(&self) -> usize {
        self.held.arms.len()
    }

    fn step(
        &mut self,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
        object: &mut TaskCommand,
        out: &mut dyn CoordinatedOutputs,
    ) -> Result<(), ModuleError> {
        let kind = self.kind();
        let held = &mut self.held;
        held.sense(kind, input, out.arms())?;
        held.check_bound(kind, tick, input)?;
        let object_pose = held.command_object(tick, object)?;
        let v_o = Vector3::new(
            object.twist_por_in_base[0],
            object.twist_por_in_base[1],
            object.twist_por_in_base[2],
        );
        let w_o = Vector3::new(
            object.twist_por_in_base[3],
            object.twist_por_in_base[4],
            object.twist_por_in_base[5],
        );
        let p_o = object_pose.translation.vector;
        let (kp, kr) = (
            held.params.position_gain_per_s,
            held.params.attitude_gain_per_s,
        );
        for (i, arm) in held.arms.iter().enumerate() {
            let target = held.space.grasp_target(&object_pose, i);
            let lever = target.translation.vector - p_o;
            let e_i = pose_error(&target, &held.por[i]);
            let v = v_o + w_o.cross(&lever) + e_i.fixed_rows::<3>(0) * kp;
            let w = w_o + e_i.fixed_rows::<3>(3) * kr;
            let base_from_world = arm.world_from_base.rotation.inverse();
            let (v, w) = (base_from_world * v, base_from_world * w);
            let cmd = out.command(i);
            cmd.twist_por_in_base = Twist::new(v.x, v.y, v.z, w.x, w.y, w.z);
            held.share(i, object, cmd);
        }
        Ok(())
    }
}

//! The goal-oriented source (the paper's Eqs. 9 and 10) for one goal or a list of waypoints.

use crate::law::{rotational_command, translational_command};
use crate::profile::{next_speed, Limits, Phase};
use crate::spec::{in_range, invalid, positive, PoseSpec};
use nalgebra::{Isometry3, Vector3};
use rst_core::limits;
use rst_core::{
    CommandSource, CommandStatus, JointState, Module, ModuleError, PoseJacobian, TaskCommand,
    TaskMask, Tick, Twist,
};
use rst_kinematics::{pose_error, ArmModel, KinematicsError};
use serde::{Deserialize, Serialize};

/// Time comparisons (stall time) allow this much rounding of `tick.t_s` \[s\].
const TIME_EPS_S: f64 = 1e-9;

/// Parameters of the goal-oriented source: one POR goal in the arm's `base` frame. SI units.
/// Defaults are assumptions (the paper gives no values for its Figure 6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Goal pose of the POR in the arm's `base` frame.
    pub goal_in_base: PoseSpec,
    /// `V_lim` of Eq. 10: cruise speed of the POR \[m/s\], > 0. Default 0.1.
    #[serde(default = "default_v_lim")]
    pub v_lim_m_s: f64,
    /// `Omega_lim` of Eq. 9: cruise angular rate of the POR \[rad/s\], > 0. Default 0.1.
    #[serde(default = "default_omega_lim")]
    pub omega_lim_rad_s: f64,
    /// Linear acceleration and deceleration limit \[m/s^2\], > 0. Default 0.1.
    #[serde(default = "default_accel")]
    pub accel_m_s2: f64,
    /// Angular acceleration and deceleration limit \[rad/s^2\], > 0. Default 0.1.
    #[serde(default = "default_angular_accel")]
    pub angular_accel_rad_s2: f64,
    /// Capture tolerance on the sensed POR position error \[m\], > 0. Default 1e-3.
    #[serde(default = "default_position_tol")]
    pub position_tol_m: f64,
    /// Capture tolerance on the sensed POR attitude error \[rad\], > 0. Default 2e-3.
    #[serde(default = "default_angle_tol")]
    pub angle_tol_rad: f64,
    /// No progress toward the goal for this long ends the run as `Stalled` \[s\], > 0. Default 2.
    /// Progress means the error, in units of the tolerances, fell by at least one unit.
    #[serde(default = "default_stall_time")]
    pub stall_time_s: f64,
    /// When true, translation and rotation share one profile so that both finish together and
    /// progress in proportion (a straight line in pose space). Default false: each has its own
    /// profile and limits, as Eqs. 9 and 10 are written.
    #[serde(default)]
    pub synchronize: bool,
    /// Largest fraction of the remaining (sensed) distance one cycle may cover, in (0, 1].
    /// Default 1: the last cycle of an ideal arm ends on the goal. Below 1 the final approach is
    /// geometric, which is more robust with sensor delay.
    #[serde(default = "default_approach_fraction")]
    pub approach_fraction: f64,
}

/// Parameters of the waypoint source: goals in sequence, each approached as a goal of
/// [`Params`] (accelerate, cruise, decelerate, capture), with the same limits and tolerances.
/// The goal index advances when a goal is captured; `Arrived` after the last.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointParams {
    /// Goal poses of the POR in `base`, in order; at least one.
    pub goals: Vec<PoseSpec>,
    /// See [`Params::v_lim_m_s`] \[m/s\]. Default 0.1.
    #[serde(default = "default_v_lim")]
    pub v_lim_m_s: f64,
    /// See [`Params::omega_lim_rad_s`] \[rad/s\]. Default 0.1.
    #[serde(default = "default_omega_lim")]
    pub omega_lim_rad_s: f64,
    /// See [`Params::accel_m_s2`] \[m/s^2\]. Default 0.1.
    #[serde(default = "default_accel")]
    pub accel_m_s2: f64,
    /// See [`Params::angular_accel_rad_s2`] \[rad/s^2\]. Default 0.1.
    #[serde(default = "default_angular_accel")]
    pub angular_accel_rad_s2: f64,
    /// See [`Params::position_tol_m`] \[m\]. Default 1e-3.
    #[serde(default = "default_position_tol")]
    pub position_tol_m: f64,
    /// See [`Params::angle_tol_rad`] \[rad\]. Default 2e-3.
    #[serde(default = "default_angle_tol")]
    pub angle_tol_rad: f64,
    /// See [`Params::stall_time_s`] \[s\]; counted per waypoint. Default 2.
    #[serde(default = "default_stall_time")]
    pub stall_time_s: f64,
    /// See [`Params::synchronize`]. Default false.
    #[serde(default)]
    pub synchronize: bool,
    /// See [`Params::approach_fraction`]. Default 1.
    #[serde(default = "default_approach_fraction")]
    pub approach_fraction: f64,
}

fn default_v_lim() -> f64 {
    0.1
}
fn default_omega_lim() -> f64 {
    0.1
}
fn default_accel() -> f64 {
    0.1
}
fn default_angular_accel() -> f64 {
    0.1
}
fn default_position_tol() -> f64 {
    1e-3
}
fn default_angle_tol() -> f64 {
    2e-3
}
fn default_stall_time() -> f64 {
    2.0
}
fn default_approach_fraction() -> f64 {
    1.0
}

/// The motion limits and tolerances of a goal source, SI, checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Cruise speed \[m/s\].
    pub v_lim_m_s: f64,
    /// Cruise angular rate \[rad/s\].
    pub omega_lim_rad_s: f64,
    /// Linear acceleration limit \[m/s^2\].
    pub accel_m_s2: f64,
    /// Angular acceleration limit \[rad/s^2\].
    pub angular_accel_rad_s2: f64,
    /// Position capture tolerance \[m\].
    pub position_tol_m: f64,
    /// Attitude capture tolerance \[rad\].
    pub angle_tol_rad: f64,
    /// Stall time \[s\].
    pub stall_time_s: f64,
    /// One shared profile for translation and rotation.
    pub synchronize: bool,
    /// Largest fraction of the remaining distance per cycle.
    pub approach_fraction: f64,
}

impl Motion {
    fn validate(&self) -> Result<(), ModuleError> {
        positive("v_lim_m_s", self.v_lim_m_s)?;
        positive("omega_lim_rad_s", self.omega_lim_rad_s)?;
        positive("accel_m_s2", self.accel_m_s2)?;
        positive("angular_accel_rad_s2", self.angular_accel_rad_s2)?;
        in_range("v_lim_m_s", limits::speed_m_s(self.v_lim_m_s))?;
        in_range(
            "omega_lim_rad_s",
            limits::angular_speed_rad_s(self.omega_lim_rad_s),
        )?;
        in_range("accel_m_s2", limits::accel_m_s2(self.accel_m_s2))?;
        in_range(
            "angular_accel_rad_s2",
            limits::angular_accel_rad_s2(self.angular_accel_rad_s2),
        )?;
        in_range("position_tol_m", limits::length_m(self.position_tol_m))?;
        positive("position_tol_m", self.position_tol_m)?;
        positive("angle_tol_rad", self.angle_tol_rad)?;
        positive("stall_time_s", self.stall_time_s)?;
        let f = self.approach_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(invalid(
                "approach_fraction",
                format!("must be in (0, 1], got {}", rst_core::fmt::short(f)),
            ));
        }
        Ok(())
    }
}

impl Params {
    /// A goal with the default limits and tolerances.
    pub fn to_goal(goal_in_base: PoseSpec) -> Self {
        Self {
            goal_in_base,
            v_lim_m_s: default_v_lim(),
            omega_lim_rad_s: default_omega_lim(),
            accel_m_s2: default_accel(),
            angular_accel_rad_s2: default_angular_accel(),
            position_tol_m: default_position_tol(),
            angle_tol_rad: default_angle_tol(),
            stall_time_s: default_stall_time(),
            synchronize: false,
            approach_fraction: default_approach_fraction(),
        }
    }

    /// The limits and tolerances.
    pub fn motion(&self) -> Motion {
        Motion {
            v_lim_m_s: self.v_lim_m_s,
            omega_lim_rad_s: self.omega_lim_rad_s,
            accel_m_s2: self.accel_m_s2,
            angular_accel_rad_s2: self.angular_accel_rad_s2,
            position_tol_m: self.position_tol_m,
            angle_tol_rad: self.angle_tol_rad,
            stall_time_s: self.stall_time_s,
            synchronize: self.synchronize,
            approach_fraction: self.approach_fraction,
        }
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ModuleError> {
        self.goal_in_base.validate("goal_in_base")?;
        self.motion().validate()
    }
}

impl WaypointParams {
    /// The limits and tolerances.
    pub fn motion(&self) -> Motion {
        Motion {
            v_lim_m_s: self.v_lim_m_s,
            omega_lim_rad_s: self.omega_lim_rad_s,
            accel_m_s2: self.accel_m_s2,
            angular_accel_rad_s2: self.angular_accel_rad_s2,
            position_tol_m: self.position_tol_m,
            angle_tol_rad: self.angle_tol_rad,
            stall_time_s: self.stall_time_s,
            synchronize: self.synchronize,
            approach_fraction: self.approach_fraction,
        }
    }

    /// Check every field; the error names the first bad one (`goals[2].xyz_m[0]`).
    pub fn validate(&self) -> Result<(), ModuleError> {
        if self.goals.is_empty() {
            return Err(invalid("goals", "at least one goal is needed"));
        }
        for (i, g) in self.goals.iter().enumerate() {
            g.validate(&format!("goals[{i}]"))?;
        }
        self.motion().validate()
    }
}

/// Profile state of the current goal.
#[derive(Clone, Copy, Debug, Default)]
struct GoalState {
    /// False until the first step with this goal.
    started: bool,
    /// Scale lengths of the synchronized profile: initial errors, at least the tolerances.
    scale_m: f64,
    scale_rad: f64,
    /// Previous commanded speeds \[m/s\], \[rad/s\], and normalised progress rate \[1/s\].
    speed_prev: f64,
    rate_prev: f64,
    progress_rate_prev: f64,
    /// Stall reference: error in tolerance units and the time it was reached.
    error_ref: f64,
    t_ref_s: f64,
}

/// Goal-oriented command source: each cycle, from the sensed POR pose, the paper's Eq. 10
/// `V_c = unit(R_f - R_o) v` and Eq. 9 `Omega_c = u^T [T_o] omega` (see [`crate::law`]), with
/// speeds `v`, `omega` from the accel / cruise / decel profile of [`crate::profile`]; goal
/// capture, stall detection, and a list of goals for waypoints. The sensed POR pose is the
/// step's `kinematics.base_from_por` (computed once per cycle by the arm's kinematics stage);
/// the source runs no forward kinematics of its own. Allocation-free after construction.
#[derive(Clone, Debug)]
pub struct GoalOriented {
    kind: &'static str,
    /// Joints of the arm the source was built for.
    dof: usize,
    goals: Vec<Isometry3<f64>>,
    motion: Motion,
    index: usize,
    state: GoalState,
    terminal: Option<CommandStatus>,
}

impl GoalOriented {
    /// A single-goal source for `model` (goal in its `base` frame). Validates `params`.
    pub fn new(model: &ArmModel, params: &Params) -> Result<Self, ModuleError> {
        Self::for_dof(model.dof(), params)
    }

    /// A single-goal source for `dof` joints (0 for an object: a coordinator's command of the
    /// object pose, `base` being `world`). Validates `params`.
    pub fn for_dof(dof: usize, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        Ok(Self::build(
            "goal",
            dof,
            vec![params.goal_in_base.to_isometry()],
            params.motion(),
        ))
    }

    /// A waypoint source for `model`. Validates `params`.
    pub fn waypoints(model: &ArmModel, params: &WaypointParams) -> Result<Self, ModuleError> {
        Self::waypoints_for_dof(model.dof(), params)
    }

    /// A waypoint source for `dof` joints (0 for an object). Validates `params`.
    pub fn waypoints_for_dof(dof: usize, params: &WaypointParams) -> Result<Self, ModuleError> {
        params.validate()?;
        Ok(Self::build(
            "waypoints",
            dof,
            params.goals.iter().map(PoseSpec::to_isometry).collect(),
            params.motion(),
        ))
    }

    fn build(kind: &'static str, dof: usize, goals: Vec<Isometry3<f64>>, motion: Motion) -> Self {
        Self {
            kind,
            dof,
            goals,
            motion,
            index: 0,
            state: GoalState::default(),
            terminal: None,
        }
    }

    /// The limits and tolerances in use.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// The goals in `base`, in order.
    pub fn goals(&self) -> &[Isometry3<f64>] {
        &self.goals
    }

    /// Index of the current goal.
    pub fn goal_index(&self) -> usize {
        self.index
    }

    /// Back to the first goal, at rest, not started.
    pub fn reset(&mut self) {
        self.index = 0;
        self.state = GoalState::default();
        self.terminal = None;
    }

    /// Position and rotation-vector error, goal minus sensed, in `base` \[m\], \[rad\].
    fn sensed_error(&self, base_from_por: &Isometry3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let e = pose_error(&self.goals[self.index], base_from_por);
        (
            Vector3::new(e[0], e[1], e[2]),
            Vector3::new(e[3], e[4], e[5]),
        )
    }

    /// The sizes of the step's inputs and the finiteness of the sensed angles, with the errors
    /// forward kinematics of `sensed.q` gave before the pose became an input.
    fn check_inputs(
        &self,
        sensed: &JointState,
        kinematics: &PoseJacobian,
    ) -> Result<(), ModuleError> {
        for got in [sensed.q.len(), sensed.qd.len(), kinematics.dof()] {
            if got != self.dof {
                return Err(ModuleError::DofMismatch {
                    expected: self.dof,
                    got,
                });
            }
        }
        if let Some(joint) = sensed.q.iter().position(|v| !v.is_finite()) {
            let e = KinematicsError::NonFinite {
                joint,
                value: sensed.q[joint],
            };
            return Err(ModuleError::Failed {
                kind: self.kind,
                message: format!("sensed joint state: {e}"),
            });
        }
        Ok(())
    }

    fn start_goal(&mut self, t_s: f64, d: f64, theta: f64) {
        let m = &self.motion;
        self.state = GoalState {
            started: true,
            scale_m: d.max(m.position_tol_m),
            scale_rad: theta.max(m.angle_tol_rad),
            speed_prev: 0.0,
            rate_prev: 0.0,
            progress_rate_prev: 0.0,
            error_ref: self.error_units(d, theta),
            t_ref_s: t_s,
        };
    }

    fn error_units(&self, d: f64, theta: f64) -> f64 {
        (d / self.motion.position_tol_m).max(theta / self.motion.angle_tol_rad)
    }

    fn captured(&self, d: f64, theta: f64) -> bool {
        d <= self.motion.position_tol_m && theta <= self.motion.angle_tol_rad
    }

    /// Speeds \[m/s\], \[rad/s\] and status of this cycle for errors `d`, `theta`.
    fn profile(&mut self, d: f64, theta: f64, dt_s: f64) -> (f64, f64, CommandStatus) {
        let m = self.motion;
        let s = &mut self.state;
        if m.synchronize {
            let sigma = (d / s.scale_m).max(theta / s.scale_rad);
            let limits = Limits {
                speed: (m.v_lim_m_s / s.scale_m).min(m.omega_lim_rad_s / s.scale_rad),
                accel: (m.accel_m_s2 / s.scale_m).min(m.angular_accel_rad_s2 / s.scale_rad),
                approach_fraction: m.approach_fraction,
            };
            let (rate, phase) = next_speed(s.progress_rate_prev, sigma, dt_s, &limits);
            s.progress_rate_prev = rate;
            let (v, w) = if sigma > 0.0 {
                (rate * d / sigma, rate * theta / sigma)
            } else {
                (0.0, 0.0)
            };
            s.speed_prev = v;
            s.rate_prev = w;
            (v, w, status_of(phase))
        } else {
            let lin = Limits {
                speed: m.v_lim_m_s,
                accel: m.accel_m_s2,
                approach_fraction: m.approach_fraction,
            };
            let ang = Limits {
                speed: m.omega_lim_rad_s,
                accel: m.angular_accel_rad_s2,
                approach_fraction: m.approach_fraction,
            };
            let (v, pv) = next_speed(s.speed_prev, d, dt_s, &lin);
            let (w, pw) = next_speed(s.rate_prev, theta, dt_s, &ang);
            s.speed_prev = v;
            s.rate_prev = w;
            let active = [
                (d > m.position_tol_m).then_some(pv),
                (theta > m.angle_tol_rad).then_some(pw),
            ];
            let phases = active.iter().flatten();
            let status = if phases.clone().any(|p| *p == Phase::Accelerating) {
                CommandStatus::Accelerating
            } else if phases.clone().any(|p| *p == Phase::Cruise) {
                CommandStatus::Cruise
            } else {
                CommandStatus::Decelerating
            };
            (v, w, status)
        }
    }

    fn write_stopped(&self, out: &mut TaskCommand, status: CommandStatus, d: f64, theta: f64) {
        out.twist_por_in_base = Twist::zeros();
        out.mask = TaskMask::FULL;
        out.status = status;
        out.goal_in_base = Some(self.goals[self.index]);
        out.position_error_m = d;
        out.angle_error_rad = theta;
        out.goal_index = self.index as u32;
    }
}

fn status_of(phase: Phase) -> CommandStatus {
    match phase {
        Phase::Accelerating => CommandStatus::Accelerating,
        Phase::Cruise => CommandStatus::Cruise,
        Phase::Decelerating => CommandStatus::Decelerating,
    }
}

impl Module for GoalOriented {
    fn kind(&self) -> &'static str {
        self.kind
    }

    fn start(&mut self, _tick: &Tick) -> Result<(), ModuleError> {
        self.reset();
        Ok(())
    }
}

impl CommandSource for GoalOriented {
    fn step(
        &mut self,
        tick: &Tick,
        sensed: &JointState,
        kinematics: &PoseJacobian,
        out: &mut TaskCommand,
    ) -> Result<(), ModuleError> {
        if !(tick.dt_s.is_finite() && tick.dt_s > 0.0) {
            return Err(ModuleError::Failed {
                kind: self.kind,
                message: format!("tick {}: period must be > 0, got {}", tick.index, tick.dt_s),
            });
        }
        self.check_inputs(sensed, kinematics)?;
        let base_from_por = &kinematics.base_from_por;
        let (mut dp, mut dr) = self.sensed_error(base_from_por);
        let (mut d, mut theta) = (dp.norm(), dr.norm());
        if let Some(status) = self.terminal {
            self.write_stopped(out, status, d, theta);
            return Ok(());
        }
        if !self.state.started {
            self.start_goal(tick.t_s, d, theta);
        }
        // Capture: advance through every goal already within tolerance.
        while self.captured(d, theta) {
            if self.index + 1 == self.goals.len() {
                self.terminal = Some(CommandStatus::Arrived);
                self.write_stopped(out, CommandStatus::Arrived, d, theta);
                return Ok(());
            }
            self.index += 1;
            (dp, dr) = self.sensed_error(base_from_por);
            (d, theta) = (dp.norm(), dr.norm());
            self.start_goal(tick.t_s, d, theta);
        }
        // Stall: progress is a drop of one tolerance unit below the reference.
        let units = self.error_units(d, theta);
        if units <= self.state.error_ref - 1.0 {
            self.state.error_ref = units;
            self.state.t_ref_s = tick.t_s;
        }
        if tick.t_s - self.state.t_ref_s >= self.motion.stall_time_s - TIME_EPS_S {
            self.terminal = Some(CommandStatus::Stalled);
            self.write_stopped(out, CommandStatus::Stalled, d, theta);
            return Ok(());
        }
        let (v, w, status) = self.profile(d, theta, tick.dt_s);
        let lin = translational_command(&dp, v);
        let ang = rotational_command(&dr, w);
        out.twist_por_in_base = Twist::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
        out.mask = TaskMask::FULL;
        out.status = status;
        out.goal_in_base = Some(self.goals[self.index]);
        out.position_error_m = d;
        out.angle_error_rad = theta;
        out.goal_index = self.index as u32;
        Ok(())
    }
}

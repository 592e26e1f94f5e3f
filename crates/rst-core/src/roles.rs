//! The role traits. A module is a plain struct that implements [`Module`] and one role; it owns
//! its state, reads time only from [`Tick`], and never touches threads, channels, clocks, files or
//! random generators it was not given. The executive (`rst-exec`) wires roles together.
//!
//! Steps write into caller-owned outputs (`out: &mut T`) instead of returning a new message: the
//! messages hold joint vectors sized by the arm, and writing in place is what lets a control cycle
//! run without allocating after start (STYLE §5). The output's buffers are sized by the caller
//! from the arm's dof; a step never resizes them.
//!
//! Timing of one cycle `k` (see `docs/architecture.md`): the kinematics stage, the command
//! source and the resolver read the sensed state *at* tick `k` (the plant's output of tick
//! `k - 1`, or the initial state at tick 0); the plant integrates the joint command of tick `k` over `[t_k, t_k + dt]` and
//! outputs the state at `t_{k+1}`.

use crate::{JointCommand, JointState, PlantOutput, PoseJacobian, TaskCommand, Tick};

/// An error a module returns from a step. Expected operating conditions (singular, saturated,
/// at a stop) are not errors: they go into the output's diagnostics.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModuleError {
    /// The input did not have the number of joints the module was built for.
    #[error("dof mismatch: module built for {expected} joints, input has {got}")]
    DofMismatch {
        /// Joints the module was built for.
        expected: usize,
        /// Joints in the input.
        got: usize,
    },
    /// A parameter is out of range (checked at construction).
    #[error("invalid parameter `{field}`: {reason}")]
    InvalidParam {
        /// The parameter's field name, as in the RON file.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The module cannot go on (for example a file it streams from ended or is unreadable).
    #[error("{kind} module failed: {message}")]
    Failed {
        /// The module kind.
        kind: &'static str,
        /// What happened.
        message: String,
    },
    /// A coordinated task can no longer be held: a bound the coordination checks every cycle
    /// was exceeded (for example the grasp of one arm drifted from the object beyond its
    /// tolerance). The message says which arm and which limit. Stops the run (`rst-sim` exits
    /// with code 9).
    #[error("{kind}: {message}")]
    BoundExceeded {
        /// The module kind.
        kind: &'static str,
        /// Which arm, which bound, by how much, and what limits that arm.
        message: String,
    },
    /// A module-specific error.
    #[error(transparent)]
    Other(#[from] Box<dyn std::error::Error + Send + Sync + 'static>),
}

/// Lifecycle shared by all roles; hooks default to no-ops.
pub trait Module: Send {
    /// Stable kind name for logs and MCAP topics, e.g. `"whitney"`.
    fn kind(&self) -> &'static str;
    /// Called once before tick `tick` (normally 0).
    fn start(&mut self, _tick: &Tick) -> Result<(), ModuleError> {
        Ok(())
    }
    /// Called once at the end of a run, also after a failure of another module.
    fn stop(&mut self) -> Result<(), ModuleError> {
        Ok(())
    }
}

/// Kinematics of the sensed state: sensed joint state -> POR pose and Jacobian in `base`, with
/// the controller's model of the arm. One per arm; its output feeds the command source and the
/// resolver of that arm (and any coordinator), so forward kinematics of the sensed state runs
/// once per arm per cycle.
pub trait StateKinematics: Module {
    /// Compute the POR pose and Jacobian at `sensed.q`.
    fn step(
        &mut self,
        tick: &Tick,
        sensed: &JointState,
        out: &mut PoseJacobian,
    ) -> Result<(), ModuleError>;
}

/// Command generation: sensed joint state and its kinematics -> POR twist command in `base`.
pub trait CommandSource: Module {
    /// Compute the task command of `tick` from the sensed joint state at `tick` and its
    /// kinematics (`kinematics.base_from_por` is the sensed POR pose).
    fn step(
        &mut self,
        tick: &Tick,
        sensed: &JointState,
        kinematics: &PoseJacobian,
        out: &mut TaskCommand,
    ) -> Result<(), ModuleError>;
}

/// What a resolver reads in one cycle.
#[derive(Clone, Copy, Debug)]
pub struct ResolverInput<'a> {
    /// The task command of the cycle.
    pub command: &'a TaskCommand,
    /// The sensed joint state at the cycle's tick.
    pub sensed: &'a JointState,
    /// POR pose and Jacobian at `sensed.q`, with the controller's model of the arm.
    pub kinematics: &'a PoseJacobian,
}

/// Which of a resolver's per-cycle diagnostics must be exact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Diagnostics {
    /// Only what the resolver's own decisions need is exact (damping, reason flags); the
    /// reported smallest singular value and condition number may be a cheap bound or estimate,
    /// documented by each resolver. Its joint rates are the same either way.
    #[default]
    Cheap,
    /// Exact extreme singular values every cycle (a recorder or another consumer reads them).
    Exact,
}

/// Redundancy resolution: task command + sensed joint state -> joint-rate command.
pub trait Resolver: Module {
    /// Resolve `input.command` at the sensed state into joint rates and diagnostics.
    fn step(
        &mut self,
        tick: &Tick,
        input: &ResolverInput<'_>,
        out: &mut JointCommand,
    ) -> Result<(), ModuleError>;

    /// Which diagnostics must be exact (set before `start`; default [`Diagnostics::Cheap`]).
    /// A resolver without a cheaper path ignores it.
    fn set_diagnostics(&mut self, _diagnostics: Diagnostics) {}
}

/// The arm (simulated or real): joint-rate command -> joint state at the end of the period.
pub trait Plant: Module {
    /// The state at tick 0 (before any command), actual and sensed.
    fn initial(&mut self, out: &mut PlantOutput) -> Result<(), ModuleError>;
    /// Apply `cmd` over `[tick.t_s, tick.t_s + tick.dt_s]`; write the state at the end.
    fn step(
        &mut self,
        tick: &Tick,
        cmd: &JointCommand,
        out: &mut PlantOutput,
    ) -> Result<(), ModuleError>;
}

/// What a [`Coordinator`] reads of the arms it coordinates in one cycle, in the order it was
/// built for: each arm's state at the cycle's tick and the kinematics of its sensed state.
pub trait CoordinatedInputs {
    /// Number of arms.
    fn arms(&self) -> usize;
    /// Arm `arm`'s state at the tick (the plant's output of the previous tick).
    fn state(&self, arm: usize) -> &PlantOutput;
    /// POR pose and Jacobian of arm `arm`'s sensed state, in its `base`.
    fn kinematics(&self, arm: usize) -> &PoseJacobian;
}

/// Where a [`Coordinator`] writes each arm's task command.
pub trait CoordinatedOutputs {
    /// Number of arms.
    fn arms(&self) -> usize;
    /// Arm `arm`'s task command of the tick (its POR twist in its `base`).
    fn command(&mut self, arm: usize) -> &mut TaskCommand;
}

/// Coordination of several arms: every arm's state and kinematics -> every arm's task command,
/// in place of their command sources (for example arms holding one object). It also writes
/// the command of what it coordinates (the object's twist, status and errors) to `object`.
pub trait Coordinator: Module {
    /// Number of arms it was built for.
    fn arms(&self) -> usize;
    /// Compute every arm's task command of `tick`.
    fn step(
        &mut self,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
        object: &mut TaskCommand,
        out: &mut dyn CoordinatedOutputs,
    ) -> Result<(), ModuleError>;
}

/// Where a [`JointCoordinator`] writes each arm's commands: its joint command (what its plant
/// executes) and its task command (the arm's share of the coordinated task, for the recorder
/// and the stop rule).
pub trait CoordinatedJointOutputs {
    /// Number of arms.
    fn arms(&self) -> usize;
    /// Arm `arm`'s share of the tick's task: the POR twist in its `base` that its joint rates
    /// give, `J_i qd_i` (m/s, rad/s, linear first), with the coordinated task's status, goal
    /// (the arm's grasp target at the object's goal, in its `base`) and remaining errors, as a
    /// [`Coordinator`] writes them.
    fn command(&mut self, arm: usize) -> &mut TaskCommand;
    /// Arm `arm`'s joint command of the tick: its joint rates \[rad/s\] (sized by its dof) and
    /// the diagnostics of the solve that gave them.
    fn joint_command(&mut self, arm: usize) -> &mut JointCommand;
}

/// Coordination and redundancy resolution of several arms at once: every arm's state and
/// kinematics -> every arm's joint command, in place of their command sources and resolvers
/// (for example the stacked task of arms holding one object, resolved over all their joints
/// together, which the per-arm [`Resolver`] cannot express). It also writes the command of
/// what it coordinates (the object's twist, status and errors) to `object`, and each arm's
/// share of the task (the twist its joint rates give) beside its joint command.
pub trait JointCoordinator: Module {
    /// Number of arms it was built for.
    fn arms(&self) -> usize;

    /// Which diagnostics must be exact (set before `start`; default [`Diagnostics::Cheap`]),
    /// as for a [`Resolver`]. A coordinator without a cheaper path ignores it.
    fn set_diagnostics(&mut self, _diagnostics: Diagnostics) {}

    /// Compute every arm's joint command and task share of `tick`, and the object's command.
    fn step(
        &mut self,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
        object: &mut TaskCommand,
        out: &mut dyn CoordinatedJointOutputs,
    ) -> Result<(), ModuleError>;
}

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod fmt;
pub mod limits;
pub mod messages;
pub mod roles;
pub mod source;

pub use messages::{
    ArmCycle, CommandStatus, JointCommand, JointFlags, JointState, Message, PlantOutput,
    PoseJacobian, Reasons, ResolverDiagnostics, TaskCommand, TaskMask,
};
pub use roles::{
    CommandSource, CoordinatedInputs, CoordinatedJointOutputs, CoordinatedOutputs, Coordinator,
    Diagnostics, JointCoordinator, Module, ModuleError, Plant, Resolver, ResolverInput,
    StateKinematics,
};

use nalgebra::{DVector, Vector6};

/// Joint-space vector ordered base to tip (index 0 = joint 1), sized by `ArmModel::dof()`.
/// Units depend on use: rad for `q`, rad/s for `qd`.
pub type JointVec = DVector<f64>;

/// A twist, **linear first**: `[v; omega]`, m/s and rad/s. See `docs/conventions.md`.
pub type Twist = Vector6<f64>;

/// The only clock a module may read. `t_s = index as f64 * dt_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// Cycle number, authoritative; starts at 0.
    pub index: u64,
    /// Simulation time of this cycle \[s\].
    pub t_s: f64,
    /// Control period \[s\].
    pub dt_s: f64,
}

impl Tick {
    /// The tick with `index` at a period of `dt_s` seconds.
    pub fn new(index: u64, dt_s: f64) -> Self {
        Self {
            index,
            t_s: index as f64 * dt_s,
            dt_s,
        }
    }

    /// The following tick.
    pub fn next(&self) -> Self {
        Self::new(self.index + 1, self.dt_s)
    }
}

/// A payload stamped with the tick it belongs to; what executive stages exchange.
#[derive(Clone, Debug, PartialEq)]
pub struct Stamped<T> {
    /// Tick index of the payload.
    pub tick: u64,
    /// The message.
    pub payload: T,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_time_is_index_times_period() {
        let t = Tick::new(25, 0.08);
        approx::assert_relative_eq!(t.t_s, 2.0, epsilon = 1e-12);
        assert_eq!(t.next().index, 26);
        approx::assert_relative_eq!(t.next().t_s, 2.08, epsilon = 1e-12);
    }
}

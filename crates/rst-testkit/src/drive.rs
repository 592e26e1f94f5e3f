//! Running a resolver as the executive runs it: the kinematics stage of the sensed state, then
//! the resolver on the stage's output.

use nalgebra::DVector;
use rst_core::{
    JointCommand, JointState, ModuleError, PoseJacobian, Resolver, ResolverInput, StateKinematics,
    TaskCommand, Tick,
};
use rst_kinematics::{ArmModel, KinematicsStage};

/// A kinematics stage and its output buffer for one arm: [`ResolverDriver::step`] computes the
/// POR pose and Jacobian of the sensed state ([`KinematicsStage`]) and steps a resolver on
/// them. Allocation-free after construction.
#[derive(Clone, Debug)]
pub struct ResolverDriver {
    stage: KinematicsStage,
    kinematics: PoseJacobian,
}

impl ResolverDriver {
    /// A driver for `arm` (the controller's model).
    pub fn new(arm: &ArmModel) -> Self {
        Self {
            stage: KinematicsStage::new(arm),
            kinematics: PoseJacobian::zeros(arm.dof()),
        }
    }

    /// The kinematics of the last step's sensed state.
    pub fn kinematics(&self) -> &PoseJacobian {
        &self.kinematics
    }

    /// Compute the kinematics of `sensed`, then step `resolver` on them. A sensed state with a
    /// non-finite angle gets a NaN Jacobian (the stage cannot compute one; the resolver must
    /// answer with its non-finite-input command). A state of the wrong size goes to the
    /// resolver as it is, with the kinematics of the last step, so that the resolver's own
    /// size checks are what the caller sees.
    pub fn step(
        &mut self,
        resolver: &mut dyn Resolver,
        tick: &Tick,
        command: &TaskCommand,
        sensed: &JointState,
        out: &mut JointCommand,
    ) -> Result<(), ModuleError> {
        if sensed.dof() == self.kinematics.dof() {
            if sensed.q.iter().all(|v| v.is_finite()) {
                self.stage.step(tick, sensed, &mut self.kinematics)?;
            } else {
                self.kinematics.jac_por_in_base.fill(f64::NAN);
            }
        }
        let input = ResolverInput {
            command,
            sensed,
            kinematics: &self.kinematics,
        };
        resolver.step(tick, &input, out)
    }
}

/// One step of `resolver` for `arm` at rest at `q` \[rad\] (tick 0 of a 0.08 s period), through a
/// fresh [`ResolverDriver`]: the single-cycle check of many resolver tests. Panics if the step
/// fails (wrong sizes).
pub fn step_at_rest(
    resolver: &mut dyn Resolver,
    arm: &ArmModel,
    command: &TaskCommand,
    q: &[f64],
) -> JointCommand {
    let mut out = JointCommand::zeros(arm.dof());
    ResolverDriver::new(arm)
        .step(
            resolver,
            &Tick::new(0, 0.08),
            command,
            &JointState::at_rest(DVector::from_column_slice(q)),
            &mut out,
        )
        .expect("a step of the arm's size");
    out
}

/// The POR pose and Jacobian of `q` with `arm` (the kinematics stage's output), for a test or
/// bench that builds a resolver's input by hand.
pub fn pose_jacobian(arm: &ArmModel, q: &DVector<f64>) -> PoseJacobian {
    let mut out = PoseJacobian::zeros(arm.dof());
    KinematicsStage::new(arm)
        .step(
            &Tick::new(0, 1.0),
            &JointState::at_rest(q.clone()),
            &mut out,
        )
        .expect("a finite q of the arm's size");
    out
}

//! The kinematics stage of an arm: the POR pose and Jacobian of the sensed state, computed once
//! per cycle for every module of the arm that needs them.

use crate::{ArmModel, Kinematics};
use rst_core::{JointState, Module, ModuleError, PoseJacobian, StateKinematics, Tick};

/// Forward kinematics and the POR Jacobian ([`Kinematics::update`]) of the sensed state with
/// the controller's model of the arm, as a graph stage ([`StateKinematics`]).
#[derive(Clone, Debug)]
pub struct KinematicsStage {
    model: ArmModel,
    kin: Kinematics,
}

impl KinematicsStage {
    /// A stage for `model` (the controller's model, which may differ from the simulated arm).
    pub fn new(model: &ArmModel) -> Self {
        Self {
            model: model.clone(),
            kin: Kinematics::new(model),
        }
    }

    /// The controller's model of the arm.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }
}

impl Module for KinematicsStage {
    fn kind(&self) -> &'static str {
        "kinematics"
    }
}

impl StateKinematics for KinematicsStage {
    fn step(
        &mut self,
        _tick: &Tick,
        sensed: &JointState,
        out: &mut PoseJacobian,
    ) -> Result<(), ModuleError> {
        let n = self.model.dof();
        if sensed.dof() != n || out.dof() != n {
            return Err(ModuleError::DofMismatch {
                expected: n,
                got: if sensed.dof() != n {
                    sensed.dof()
                } else {
                    out.dof()
                },
            });
        }
        self.kin
            .update(&self.model, sensed.q.as_slice())
            .map_err(|e| ModuleError::Other(Box::new(e)))?;
        out.base_from_por = *self.kin.base_from_por();
        out.jac_por_in_base.copy_from(self.kin.jacobian());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rst_core::JointVec;

    fn model() -> ArmModel {
        ArmModel::from_ron_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/arms/rrc_k1607.ron"
        ))
        .expect("the K-1607 model loads")
    }

    #[test]
    fn stage_output_is_the_kinematics_of_the_sensed_state_bit_for_bit() {
        let model = model();
        let q = JointVec::from_fn(model.dof(), |i, _| 0.3 * i as f64 - 0.7);
        let mut stage = KinematicsStage::new(&model);
        let mut out = PoseJacobian::zeros(model.dof());
        stage
            .step(
                &Tick::new(0, 0.08),
                &JointState::at_rest(q.clone()),
                &mut out,
            )
            .expect("a finite state of the right size");
        let mut kin = Kinematics::new(&model);
        kin.update(&model, q.as_slice()).expect("finite q");
        assert_eq!(out.base_from_por, *kin.base_from_por());
        assert_eq!(out.jac_por_in_base, *kin.jacobian());
    }

    #[test]
    fn stage_refuses_a_state_of_another_size() {
        let model = model();
        let mut stage = KinematicsStage::new(&model);
        let mut out = PoseJacobian::zeros(model.dof());
        let r = stage.step(
            &Tick::new(0, 0.08),
            &JointState::zeros(model.dof() + 1),
            &mut out,
        );
        assert!(matches!(r, Err(ModuleError::DofMismatch { .. })), "{r:?}");
    }
}

//! The fixtures of this crate's tests and bench (feature `testing`, which its dev-dependency on
//! itself enables): the object's command source, coordinator inputs and outputs held in
//! vectors, two arms holding an object, and POR Jacobians taken to `world`. Test code: it
//! panics where a test should fail.

use crate::CoordinatedArm;
use nalgebra::{DVector, Isometry3, Matrix6xX};
use rst_core::{
    CommandSource, CommandStatus, CoordinatedInputs, CoordinatedJointOutputs, CoordinatedOutputs,
    JointCommand, JointState, Module, ModuleError, PlantOutput, PoseJacobian, TaskCommand, Tick,
    Twist,
};
use rst_kinematics::ArmModel;
use std::fmt;

/// The object's command source: a source of no joints (it asserts that it is given an empty
/// state and a 6 x 0 Jacobian, as the coordinators give it) commanding the twist
/// `twist + sin(3 t_s) swing` in `world`, status `Cruise`, the goal where the object is, and
/// remaining errors for the coordinators to pass on (`position_error_m` 0.25, `goal_index` 3).
#[derive(Clone, Copy, Debug)]
pub struct ObjectSource {
    /// The twist's constant part, `[v; w]` in `world` \[m/s, rad/s\].
    pub twist: Twist,
    /// The amplitude of its part that swings as `sin(3 t_s)`, `[v; w]` in `world`
    /// \[m/s, rad/s\].
    pub swing: Twist,
}

impl ObjectSource {
    /// A source commanding `twist` (in `world`) at every tick.
    pub fn constant(twist: Twist) -> Self {
        Self {
            twist,
            swing: Twist::zeros(),
        }
    }
}

impl Module for ObjectSource {
    fn kind(&self) -> &'static str {
        "constant"
    }
}

impl CommandSource for ObjectSource {
    fn step(
        &mut self,
        tick: &Tick,
        sensed: &JointState,
        kinematics: &PoseJacobian,
        out: &mut TaskCommand,
    ) -> Result<(), ModuleError> {
        assert_eq!(sensed.q.len(), 0);
        assert_eq!(kinematics.dof(), 0);
        out.twist_por_in_base = self.twist + self.swing * (tick.t_s * 3.0).sin();
        out.status = CommandStatus::Cruise;
        out.goal_in_base = Some(kinematics.base_from_por);
        out.position_error_m = 0.25;
        out.goal_index = 3;
        Ok(())
    }
}

/// A coordinator's inputs: arm i's plant output `states[i]` and kinematics `kinematics[i]` (POR
/// pose and Jacobian in its `base`).
#[derive(Clone, Debug)]
pub struct Arms {
    /// Every arm's plant output.
    pub states: Vec<PlantOutput>,
    /// Every arm's POR pose and Jacobian in its `base`.
    pub kinematics: Vec<PoseJacobian>,
}

impl Arms {
    /// Arm i (model `models[i]`) at rest at `q[i]` \[rad\], with its kinematics there.
    pub fn at_rest(models: &[&ArmModel], q: &[DVector<f64>]) -> Self {
        Self {
            states: q.iter().map(PlantOutput::at_rest).collect(),
            kinematics: models
                .iter()
                .zip(q)
                .map(|(m, q)| rst_testkit::pose_jacobian(m, q))
                .collect(),
        }
    }

    /// Arms of the given kinematics, at rest at zero joints (the coordinators read an arm's
    /// kinematics and its flags, not its joint angles).
    pub fn with_kinematics(kinematics: Vec<PoseJacobian>) -> Self {
        Self {
            states: kinematics
                .iter()
                .map(|k| PlantOutput::at_rest(&DVector::zeros(k.dof())))
                .collect(),
            kinematics,
        }
    }
}

impl CoordinatedInputs for Arms {
    fn arms(&self) -> usize {
        self.states.len()
    }
    fn state(&self, arm: usize) -> &PlantOutput {
        &self.states[arm]
    }
    fn kinematics(&self, arm: usize) -> &PoseJacobian {
        &self.kinematics[arm]
    }
}

/// The outputs of both coordinator forms: every arm's task command, and the joint form's joint
/// commands.
#[derive(Clone, Debug)]
pub struct Outs {
    /// Every arm's task command (its POR twist in its `base`).
    pub commands: Vec<TaskCommand>,
    /// Every arm's joint command (the joint form's).
    pub joints: Vec<JointCommand>,
}

impl Outs {
    /// Default task commands and zero joint commands of arms of `dofs` joints.
    pub fn new(dofs: &[usize]) -> Self {
        Self {
            commands: vec![TaskCommand::default(); dofs.len()],
            joints: dofs.iter().map(|&n| JointCommand::zeros(n)).collect(),
        }
    }

    /// The joint rates of all arms, stacked arm by arm \[rad/s\].
    pub fn qd(&self) -> DVector<f64> {
        let all: Vec<f64> = self
            .joints
            .iter()
            .flat_map(|j| j.qd.iter().copied())
            .collect();
        DVector::from_vec(all)
    }
}

impl CoordinatedOutputs for Outs {
    fn arms(&self) -> usize {
        self.commands.len()
    }
    fn command(&mut self, arm: usize) -> &mut TaskCommand {
        &mut self.commands[arm]
    }
}

impl CoordinatedJointOutputs for Outs {
    fn arms(&self) -> usize {
        self.commands.len()
    }
    fn command(&mut self, arm: usize) -> &mut TaskCommand {
        &mut self.commands[arm]
    }
    fn joint_command(&mut self, arm: usize) -> &mut JointCommand {
        &mut self.joints[arm]
    }
}

/// Two arms at rest holding one object: arm i named `ids[i]`, its base at `bases[i]` in `world`,
/// grasp `grasps[i]` (`object_from_grasp`), inputs `inputs`.
#[derive(Clone, Debug)]
pub struct TwoArms {
    /// The arms' ids.
    pub ids: [&'static str; 2],
    /// `world_from_base` of each arm \[m\].
    pub bases: [Isometry3<f64>; 2],
    /// `object_from_grasp` of each arm \[m\].
    pub grasps: [Isometry3<f64>; 2],
    /// The arms' states and kinematics.
    pub inputs: Arms,
}

impl TwoArms {
    /// Arms of `models` at rest at `q` \[rad\] on `bases`, holding an object at the midpoint of
    /// their PORs with arm 0's POR orientation: arm 0 exactly, arm 1 `offset` off its grasp
    /// (its POR `T_1 = T_o G_1 offset`).
    pub fn holding(
        ids: [&'static str; 2],
        models: [&ArmModel; 2],
        bases: [Isometry3<f64>; 2],
        q: [&[f64]; 2],
        offset: Isometry3<f64>,
    ) -> Self {
        let inputs = Arms::at_rest(&models, &q.map(DVector::from_column_slice));
        let por = [0, 1].map(|i| bases[i] * inputs.kinematics[i].base_from_por);
        let object = Isometry3::from_parts(
            ((por[0].translation.vector + por[1].translation.vector) / 2.0).into(),
            por[0].rotation,
        );
        let grasps = [
            object.inverse() * por[0],
            object.inverse() * por[1] * offset.inverse(),
        ];
        Self {
            ids,
            bases,
            grasps,
            inputs,
        }
    }

    /// Each arm's joint count.
    pub fn dofs(&self) -> [usize; 2] {
        [0, 1].map(|i| self.inputs.kinematics[i].dof())
    }

    /// The arms as a coordinator is built for them.
    pub fn arms(&self) -> Vec<CoordinatedArm> {
        (0..2)
            .map(|i| CoordinatedArm {
                id: self.ids[i].into(),
                dof: self.dofs()[i],
                world_from_base: self.bases[i],
                object_from_grasp: self.grasps[i],
            })
            .collect()
    }

    /// Each arm's POR pose in `world` (`world_from_por`).
    pub fn por(&self) -> [Isometry3<f64>; 2] {
        [0, 1].map(|i| self.bases[i] * self.inputs.kinematics[i].base_from_por)
    }

    /// Arm i's POR Jacobian in `world` (6 x dof, linear rows first).
    pub fn jac_world(&self, i: usize) -> Matrix6xX<f64> {
        jac_in_world(&self.bases[i], &self.inputs.kinematics[i].jac_por_in_base)
    }
}

/// A POR Jacobian in `base` (6 x n, linear rows first) expressed in `world`, into `out` (6 x n):
/// both row blocks rotated by the rotation of `world_from_base`, the reference point still the
/// POR (what the cooperative space takes). Allocates nothing.
pub fn jac_in_world_into(
    world_from_base: &Isometry3<f64>,
    jac_in_base: &Matrix6xX<f64>,
    out: &mut Matrix6xX<f64>,
) {
    assert_eq!(out.ncols(), jac_in_base.ncols(), "one column per joint");
    let r = world_from_base.rotation.to_rotation_matrix().into_inner();
    for c in 0..jac_in_base.ncols() {
        let v = r * jac_in_base.fixed_view::<3, 1>(0, c);
        let w = r * jac_in_base.fixed_view::<3, 1>(3, c);
        out.fixed_view_mut::<3, 1>(0, c).copy_from(&v);
        out.fixed_view_mut::<3, 1>(3, c).copy_from(&w);
    }
}

/// [`jac_in_world_into`] into a new matrix.
pub fn jac_in_world(
    world_from_base: &Isometry3<f64>,
    jac_in_base: &Matrix6xX<f64>,
) -> Matrix6xX<f64> {
    let mut out = Matrix6xX::zeros(jac_in_base.ncols());
    jac_in_world_into(world_from_base, jac_in_base, &mut out);
    out
}

/// Asserts that `result` is a [`ModuleError::BoundExceeded`] of module `kind` whose message
/// contains each of `parts`.
pub fn assert_bound_exceeded<T: fmt::Debug>(
    result: Result<T, ModuleError>,
    kind: &str,
    parts: &[&str],
) {
    match result {
        Err(ModuleError::BoundExceeded { kind: got, message }) => {
            assert_eq!(got, kind);
            for part in parts {
                assert!(message.contains(part), "`{part}` not in: {message}");
            }
        }
        other => panic!("expected a bound error, got {other:?}"),
    }
}

//! Several arms resolved together by one joint coordinator: the [`JointCoordinator`] role of
//! `rst-core` as a node, and the graph it forms with the arms' kinematics and plants.
//!
//! ```text
//! [<id>/plant] --state (feedback)--> [<id>/kinematics], [coordinator]
//! [<id>/kinematics] --kinematics--> [coordinator]
//! [coordinator] --<id>_joint_command--> [<id>/plant]
//! [coordinator] --<id>_command--> the sink (arm `<id>`'s tap)
//! [coordinator] --object_command--> the sink (task tap `object`)
//! ```
//!
//! Per arm, the kinematics and plant nodes are wired as in the per-arm graph
//! ([`ArmModules::add_to`](crate::ArmModules::add_to)); one node `coordinator` takes the place
//! of every arm's command source and resolver: it reads every arm's state at tick `k` (the
//! plant's output of tick `k - 1`, over a feedback edge) and the kinematics of that state (same
//! tick), and writes every arm's joint command of tick `k` (to its plant), every arm's share of
//! the task (its task command, which the arm's tap records and the stop rule reads) and the
//! object's command. Unlike the cooperative graph ([`CooperativeModules`](crate::CooperativeModules)),
//! no per-arm resolver runs: the stacked task of all arms is solved over all their joints at
//! once.

use crate::arm::{forward_lifecycle, JOINT_COMMAND};
use crate::check;
use crate::coordinated::{
    arm_inputs, check_arm_index, check_coordinator_arms, ArmInputs, CoordinatorNode, OBJECT_COMMAND,
};
use crate::graph::GraphBuilder;
use crate::node::{buffer, AnyMsg, BadOutput, Inputs, Node, Outputs, PortDecl, Ports};
use crate::wiring::{self, Control};
use crate::ExecError;
use rst_core::{
    CoordinatedJointOutputs, Diagnostics, JointCommand, JointCoordinator, ModuleError, Plant,
    StateKinematics, TaskCommand, Tick,
};

/// [`JointCoordinator`] as a node, for arms given as `(id, dof)` in the coordinator's arm order.
///
/// Ports: inputs `<id>_state` (`PlantOutput`) and `<id>_kinematics` (`PoseJacobian`) of every
/// arm, in arm order (as [`CoordinatorNode`]); outputs `<id>_command` (`TaskCommand`, the arm's
/// share of the task) and `<id>_joint_command` (`JointCommand`, sized by the arm's dof) of
/// every arm, in arm order, then [`OBJECT_COMMAND`] (`TaskCommand`, declared optional). The
/// coordinator reads and writes them through
/// [`CoordinatedInputs`](rst_core::CoordinatedInputs) and [`CoordinatedJointOutputs`] by arm
/// index, without allocating. Every task command it writes is checked like a command source's
/// (finite twist, errors and goal), every joint command like a resolver's (`qd` and the
/// weights sized by the arm's dof and finite, `at_stop` sized by dof). [`Node::set_diagnostics`] is passed on to the coordinator.
pub struct JointCoordinatorNode {
    module: Box<dyn JointCoordinator>,
    arms: Vec<(String, usize)>,
}

impl JointCoordinatorNode {
    /// The node of `module` for `arms` (`(id, dof)`, in the coordinator's arm order). Refused
    /// with [`ExecError::Config`] when the coordinator was built for another number of arms.
    pub fn new(
        module: Box<dyn JointCoordinator>,
        arms: Vec<(String, usize)>,
    ) -> Result<Self, ExecError> {
        check_coordinator_arms(module.kind(), module.arms(), &arms)?;
        Ok(Self { module, arms })
    }

    /// The arms, `(id, dof)` in the coordinator's order.
    pub fn arms(&self) -> &[(String, usize)] {
        &self.arms
    }

    /// Name of the output of arm `id`'s joint command: `<id>_joint_command`.
    pub fn joint_command_port(id: &str) -> String {
        format!("{id}_{JOINT_COMMAND}")
    }
}

impl std::fmt::Debug for JointCoordinatorNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JointCoordinatorNode")
            .field("kind", &self.module.kind())
            .field("arms", &self.arms)
            .finish()
    }
}

/// The node's arm outputs: arm `a`'s task command is output `2 a`, its joint command output
/// `2 a + 1`.
struct ArmOutputs<'a> {
    outputs: Outputs<'a>,
    arms: usize,
}

impl CoordinatedJointOutputs for ArmOutputs<'_> {
    fn arms(&self) -> usize {
        self.arms
    }

    fn command(&mut self, arm: usize) -> &mut TaskCommand {
        check_arm_index(arm, self.arms);
        self.outputs.get_mut::<TaskCommand>(2 * arm)
    }

    fn joint_command(&mut self, arm: usize) -> &mut JointCommand {
        check_arm_index(arm, self.arms);
        self.outputs.get_mut::<JointCommand>(2 * arm + 1)
    }
}

impl Node for JointCoordinatorNode {
    forward_lifecycle!();

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.module.set_diagnostics(diagnostics);
    }

    fn ports(&self) -> Ports {
        let inputs = arm_inputs(&self.arms);
        let mut outputs = Vec::with_capacity(2 * self.arms.len() + 1);
        for (id, _) in &self.arms {
            outputs.push(PortDecl::new::<TaskCommand>(CoordinatorNode::command_port(
                id,
            )));
            outputs.push(PortDecl::new::<JointCommand>(Self::joint_command_port(id)));
        }
        outputs.push(PortDecl::new::<TaskCommand>(OBJECT_COMMAND).optional());
        Ports { inputs, outputs }
    }

    fn make_output(&self, port: usize) -> Box<dyn AnyMsg> {
        match self.arms.get(port / 2) {
            Some((_, dof)) if port % 2 == 1 => buffer(JointCommand::zeros(*dof)),
            _ => buffer(TaskCommand::default()),
        }
    }

    fn step(
        &mut self,
        tick: &Tick,
        i: &Inputs<'_>,
        o: &mut Outputs<'_>,
    ) -> Result<(), ModuleError> {
        let arms = self.arms.len();
        let input = ArmInputs { inputs: i, arms };
        let (commands, mut object) = o.split_at_mut(2 * arms);
        let mut out = ArmOutputs {
            outputs: commands,
            arms,
        };
        self.module
            .step(tick, &input, object.get_mut::<TaskCommand>(0), &mut out)
    }

    fn check(&self, o: &Outputs<'_>) -> Result<(), BadOutput> {
        for (a, (_, dof)) in self.arms.iter().enumerate() {
            check::task_command(o.get(2 * a)).map_err(BadOutput)?;
            check::joint_command(o.get(2 * a + 1), *dof).map_err(BadOutput)?;
        }
        check::task_command(o.get(2 * self.arms.len())).map_err(BadOutput)
    }
}

/// The modules of one arm of a joint-coordinated run: as [`ArmModules`](crate::ArmModules)
/// without the command source and the resolver (the joint coordinator commands and resolves
/// the arm).
pub struct JointCoordinatedArm {
    /// Arm id: unique in a run, non-empty, without `/`, not [`OBJECT_TAP`](crate::OBJECT_TAP).
    pub id: String,
    /// Number of joints; every joint vector the modules output must have this length.
    pub dof: usize,
    /// Kinematics of the sensed state with the controller's model: sensed state -> POR pose
    /// and Jacobian (read by the coordinator).
    pub kinematics: Box<dyn StateKinematics>,
    /// Plant: the coordinator's joint command -> joint state at the end of the period.
    pub plant: Box<dyn Plant>,
}

impl JointCoordinatedArm {
    /// Bundle the modules of arm `id`.
    pub fn new(
        id: impl Into<String>,
        dof: usize,
        kinematics: Box<dyn StateKinematics>,
        plant: Box<dyn Plant>,
    ) -> Self {
        Self {
            id: id.into(),
            dof,
            kinematics,
            plant,
        }
    }
}

impl std::fmt::Debug for JointCoordinatedArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JointCoordinatedArm")
            .field("id", &self.id)
            .field("dof", &self.dof)
            .field("kinds", &[self.plant.kind()])
            .finish()
    }
}

/// A joint-coordinated run: one joint coordinator commanding and resolving every arm, in the
/// arms' order.
pub struct JointCooperativeModules {
    /// The coordinator; its [`JointCoordinator::arms`] must be `arms.len()`.
    pub coordinator: Box<dyn JointCoordinator>,
    /// The arms, in the coordinator's arm order.
    pub arms: Vec<JointCoordinatedArm>,
}

impl JointCooperativeModules {
    /// Bundle a joint coordinator and its arms.
    pub fn new(coordinator: Box<dyn JointCoordinator>, arms: Vec<JointCoordinatedArm>) -> Self {
        Self { coordinator, arms }
    }

    /// Add the joint-coordinated graph to `graph`: per arm its kinematics and plant nodes
    /// (`<id>/kinematics`, `<id>/plant`) with the edges of the per-arm graph between them and
    /// its [`ArmTap`](crate::ArmTap) (its command is the coordinator's `<id>_command`, its joint
    /// command the coordinator's `<id>_joint_command`; kinds: coordinator, coordinator, plant);
    /// then the node `coordinator` (role [`Role::Coordinator`](crate::Role::Coordinator)), fed
    /// every arm's state over a feedback edge and its kinematics in the same tick, writing each
    /// arm's joint command to its plant; and the task tap [`OBJECT_TAP`](crate::OBJECT_TAP) on
    /// its [`OBJECT_COMMAND`]. Run it with [`Executive::from_graph`](crate::Executive::from_graph).
    ///
    /// Checks the arms as [`CooperativeModules::add_to`](crate::CooperativeModules::add_to)
    /// does (at least one; ids unique, non-empty, without `/`, not
    /// [`OBJECT_TAP`](crate::OBJECT_TAP); dof > 0), and that the coordinator was built for this
    /// number of arms ([`ExecError::Config`]).
    pub fn add_to(self, graph: &mut GraphBuilder) -> Result<(), ExecError> {
        let JointCooperativeModules { coordinator, arms } = self;
        let node = JointCoordinatorNode::new(
            coordinator,
            wiring::coordinated_arms(arms.iter().map(|a| (a.id.clone(), a.dof)))?,
        )?;
        let coordinator = node.kind();
        for arm in arms {
            let JointCoordinatedArm {
                id,
                dof,
                kinematics,
                plant,
            } = arm;
            let control = Control::JointCoordinated { coordinator };
            wiring::add_arm(graph, id, dof, kinematics, control, plant);
        }
        wiring::add_coordinator(graph, Box::new(node));
        Ok(())
    }
}

impl std::fmt::Debug for JointCooperativeModules {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JointCooperativeModules")
            .field("coordinator", &self.coordinator.kind())
            .field("arms", &self.arms)
            .finish()
    }
}

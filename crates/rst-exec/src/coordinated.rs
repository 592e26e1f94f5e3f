//! Several arms commanded by one coordinator: the [`Coordinator`] role of `rst-core` as a node,
//! and the cooperative graph it forms with the arms' kinematics, resolvers and plants.
//!
//! ```text
//! [<id>/plant] --state (feedback)--> [<id>/kinematics], [<id>/resolver], [coordinator]
//! [<id>/kinematics] --kinematics--> [<id>/resolver], [coordinator]
//! [coordinator] --<id>_command--> [<id>/resolver] --joint_command--> [<id>/plant]
//! [coordinator] --object_command--> the sink (task tap `object`)
//! ```
//!
//! Per arm, the kinematics, resolver and plant nodes are wired as in the per-arm graph
//! ([`ArmModules::add_to`](crate::ArmModules::add_to)); one node `coordinator` takes the place
//! of every arm's command source: it reads every arm's state at tick `k` (the plant's output of
//! tick `k - 1`, over a feedback edge) and the kinematics of that state (same tick), and writes
//! every arm's task command of tick `k` and the object's.

use crate::arm::{forward_lifecycle, KINEMATICS, STATE};
use crate::check;
use crate::graph::GraphBuilder;
use crate::node::{buffer, AnyMsg, BadOutput, Inputs, Node, Outputs, PortDecl, Ports};
use crate::wiring::{self, Control};
use crate::ExecError;
use rst_core::{
    CoordinatedInputs, CoordinatedOutputs, Coordinator, ModuleError, Plant, PlantOutput,
    PoseJacobian, Resolver, StateKinematics, TaskCommand, Tick,
};

/// The coordinator's output of the object's task command (`TaskCommand`, optional).
pub const OBJECT_COMMAND: &str = "object_command";

/// Id of the task tap on the coordinator's [`OBJECT_COMMAND`] in the cooperative graph (an arm
/// of a cooperative run may not have this id).
pub const OBJECT_TAP: &str = "object";

/// [`Coordinator`] as a node, for arms given as `(id, dof)` in the coordinator's arm order.
///
/// Ports: inputs `<id>_state` (`PlantOutput`) and `<id>_kinematics` (`PoseJacobian`) of every
/// arm, in arm order; outputs `<id>_command` (`TaskCommand`) of every arm, then
/// [`OBJECT_COMMAND`] (`TaskCommand`, declared optional). The coordinator reads and writes them
/// through [`CoordinatedInputs`] and [`CoordinatedOutputs`] by arm index, without allocating.
/// Every task command it writes is checked like a command source's (finite twist, errors and
/// goal).
pub struct CoordinatorNode {
    module: Box<dyn Coordinator>,
    arms: Vec<(String, usize)>,
}

impl CoordinatorNode {
    /// The node of `module` for `arms` (`(id, dof)`, in the coordinator's arm order). Refused
    /// with [`ExecError::Config`] when the coordinator was built for another number of arms.
    pub fn new(
        module: Box<dyn Coordinator>,
        arms: Vec<(String, usize)>,
    ) -> Result<Self, ExecError> {
        check_coordinator_arms(module.kind(), module.arms(), &arms)?;
        Ok(Self { module, arms })
    }

    /// The arms, `(id, dof)` in the coordinator's order.
    pub fn arms(&self) -> &[(String, usize)] {
        &self.arms
    }

    /// Name of the input of arm `id`'s state: `<id>_state`.
    pub fn state_port(id: &str) -> String {
        format!("{id}_{STATE}")
    }

    /// Name of the input of arm `id`'s kinematics: `<id>_kinematics`.
    pub fn kinematics_port(id: &str) -> String {
        format!("{id}_{KINEMATICS}")
    }

    /// Name of the output of arm `id`'s task command: `<id>_command`.
    pub fn command_port(id: &str) -> String {
        format!("{id}_command")
    }
}

impl std::fmt::Debug for CoordinatorNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CoordinatorNode")
            .field("kind", &self.module.kind())
            .field("arms", &self.arms)
            .finish()
    }
}

/// The inputs of a coordinator node by arm: arm `a`'s state is input `2 a`, its kinematics
/// input `2 a + 1` (see [`arm_inputs`]).
pub(crate) struct ArmInputs<'i, 'a> {
    pub(crate) inputs: &'i Inputs<'a>,
    pub(crate) arms: usize,
}

impl CoordinatedInputs for ArmInputs<'_, '_> {
    fn arms(&self) -> usize {
        self.arms
    }

    fn state(&self, arm: usize) -> &PlantOutput {
        check_arm_index(arm, self.arms);
        self.inputs.get::<PlantOutput>(2 * arm)
    }

    fn kinematics(&self, arm: usize) -> &PoseJacobian {
        check_arm_index(arm, self.arms);
        self.inputs.get::<PoseJacobian>(2 * arm + 1)
    }
}

/// Panic unless `arm` is an index of `arms` arms (a coordinator's bug, not a run's condition).
pub(crate) fn check_arm_index(arm: usize, arms: usize) {
    assert!(arm < arms, "arm index {arm} out of range: {arms} arms");
}

/// The inputs of a coordinator node for `arms` (`(id, dof)`): `<id>_state` (`PlantOutput`) and
/// `<id>_kinematics` (`PoseJacobian`) of every arm, in arm order.
pub(crate) fn arm_inputs(arms: &[(String, usize)]) -> Vec<PortDecl> {
    let mut inputs = Vec::with_capacity(2 * arms.len());
    for (id, _) in arms {
        inputs.push(PortDecl::new::<PlantOutput>(CoordinatorNode::state_port(
            id,
        )));
        inputs.push(PortDecl::new::<PoseJacobian>(
            CoordinatorNode::kinematics_port(id),
        ));
    }
    inputs
}

/// Refuse a coordinator of kind `kind` built for `built_for` arms for the `arms` (`(id, dof)`)
/// of a run with another number of arms ([`ExecError::Config`] of field `coordinator`).
pub(crate) fn check_coordinator_arms(
    kind: &str,
    built_for: usize,
    arms: &[(String, usize)],
) -> Result<(), ExecError> {
    if built_for == arms.len() {
        return Ok(());
    }
    let ids = arms
        .iter()
        .map(|(id, _)| format!("`{id}`"))
        .collect::<Vec<_>>()
        .join(", ");
    Err(ExecError::Config {
        field: "coordinator".into(),
        reason: format!(
            "the `{kind}` coordinator is built for {built_for} arms, but the run has {} ({})",
            arms.len(),
            if ids.is_empty() { "none" } else { &ids }
        ),
    })
}

/// The node's arm commands: arm `a`'s is output `a`.
struct ArmOutputs<'a> {
    outputs: Outputs<'a>,
    arms: usize,
}

impl CoordinatedOutputs for ArmOutputs<'_> {
    fn arms(&self) -> usize {
        self.arms
    }

    fn command(&mut self, arm: usize) -> &mut TaskCommand {
        check_arm_index(arm, self.arms);
        self.outputs.get_mut::<TaskCommand>(arm)
    }
}

impl Node for CoordinatorNode {
    forward_lifecycle!();

    fn ports(&self) -> Ports {
        let inputs = arm_inputs(&self.arms);
        let mut outputs: Vec<PortDecl> = self
            .arms
            .iter()
            .map(|(id, _)| PortDecl::new::<TaskCommand>(Self::command_port(id)))
            .collect();
        outputs.push(PortDecl::new::<TaskCommand>(OBJECT_COMMAND).optional());
        Ports { inputs, outputs }
    }

    fn make_output(&self, _port: usize) -> Box<dyn AnyMsg> {
        buffer(TaskCommand::default())
    }

    fn step(
        &mut self,
        tick: &Tick,
        i: &Inputs<'_>,
        o: &mut Outputs<'_>,
    ) -> Result<(), ModuleError> {
        let arms = self.arms.len();
        let input = ArmInputs { inputs: i, arms };
        let (commands, mut object) = o.split_at_mut(arms);
        let mut out = ArmOutputs {
            outputs: commands,
            arms,
        };
        self.module
            .step(tick, &input, object.get_mut::<TaskCommand>(0), &mut out)
    }

    fn check(&self, o: &Outputs<'_>) -> Result<(), BadOutput> {
        for port in 0..=self.arms.len() {
            check::task_command(o.get(port)).map_err(BadOutput)?;
        }
        Ok(())
    }
}

/// The modules of one arm of a cooperative run: as [`ArmModules`](crate::ArmModules) without
/// the command source (the coordinator commands the arm).
pub struct CoordinatedArm {
    /// Arm id: unique in a run, non-empty, without `/`, not [`OBJECT_TAP`].
    pub id: String,
    /// Number of joints; every joint vector the modules output must have this length.
    pub dof: usize,
    /// Kinematics of the sensed state with the controller's model: sensed state -> POR pose
    /// and Jacobian (read by the resolver and the coordinator).
    pub kinematics: Box<dyn StateKinematics>,
    /// Resolver: the coordinator's task command + sensed joint state and its kinematics ->
    /// joint command.
    pub resolver: Box<dyn Resolver>,
    /// Plant: joint command -> joint state at the end of the period.
    pub plant: Box<dyn Plant>,
}

impl CoordinatedArm {
    /// Bundle the modules of arm `id`.
    pub fn new(
        id: impl Into<String>,
        dof: usize,
        kinematics: Box<dyn StateKinematics>,
        resolver: Box<dyn Resolver>,
        plant: Box<dyn Plant>,
    ) -> Self {
        Self {
            id: id.into(),
            dof,
            kinematics,
            resolver,
            plant,
        }
    }
}

impl std::fmt::Debug for CoordinatedArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CoordinatedArm")
            .field("id", &self.id)
            .field("dof", &self.dof)
            .field("kinds", &[self.resolver.kind(), self.plant.kind()])
            .finish()
    }
}

/// A cooperative run: one coordinator for every arm, in the arms' order.
pub struct CooperativeModules {
    /// The coordinator; its [`Coordinator::arms`] must be `arms.len()`.
    pub coordinator: Box<dyn Coordinator>,
    /// The arms, in the coordinator's arm order.
    pub arms: Vec<CoordinatedArm>,
}

impl CooperativeModules {
    /// Bundle a coordinator and its arms.
    pub fn new(coordinator: Box<dyn Coordinator>, arms: Vec<CoordinatedArm>) -> Self {
        Self { coordinator, arms }
    }

    /// Add the cooperative graph to `graph`: per arm its kinematics, resolver and plant nodes
    /// (`<id>/kinematics`, `<id>/resolver`, `<id>/plant`) with the edges of the per-arm graph
    /// and its [`ArmTap`](crate::ArmTap) (its command is the coordinator's `<id>_command`;
    /// kinds: coordinator, resolver, plant); then the node `coordinator` (role
    /// [`Role::Coordinator`](crate::Role::Coordinator)), fed every arm's state over a feedback
    /// edge and its kinematics in the same tick, writing each arm's task command to its
    /// resolver; and the task tap [`OBJECT_TAP`] on its [`OBJECT_COMMAND`].
    ///
    /// Checks the arms as [`Executive::new`](crate::Executive::new) does (at least one; ids
    /// unique, non-empty, without `/`; dof > 0), that no arm is named [`OBJECT_TAP`], and that
    /// the coordinator was built for this number of arms ([`ExecError::Config`]).
    pub fn add_to(self, graph: &mut GraphBuilder) -> Result<(), ExecError> {
        let CooperativeModules { coordinator, arms } = self;
        let node = CoordinatorNode::new(
            coordinator,
            wiring::coordinated_arms(arms.iter().map(|a| (a.id.clone(), a.dof)))?,
        )?;
        let coordinator = node.kind();
        for arm in arms {
            let CoordinatedArm {
                id,
                dof,
                kinematics,
                resolver,
                plant,
            } = arm;
            let control = Control::Coordinated {
                coordinator,
                resolver,
            };
            wiring::add_arm(graph, id, dof, kinematics, control, plant);
        }
        wiring::add_coordinator(graph, Box::new(node));
        Ok(())
    }
}

impl std::fmt::Debug for CooperativeModules {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CooperativeModules")
            .field("coordinator", &self.coordinator.kind())
            .field("arms", &self.arms)
            .finish()
    }
}

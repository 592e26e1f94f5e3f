//! The modules of one arm and the graph they form: the role traits of `rst-core` as nodes.
//!
//! ```text
//! [plant] --state (feedback)--> [kinematics] --kinematics--> [command] --task_command--> [resolver]
//!    ^   \------state (feedback)-------------------------------^  \-------state, kinematics--^
//!    +---------------------------------- joint_command ----------------------------------------+
//! ```
//!
//! The plant's `state` output feeds the kinematics, command and resolver nodes over feedback
//! edges (they read the state at tick `k`, the plant's output of tick `k - 1`, or its
//! `initial()` at tick 0); everything else is read in the same tick.

use crate::check;
use crate::graph::GraphBuilder;
use crate::node::{buffer, AnyMsg, BadOutput, Inputs, Node, Outputs, PortDecl, Ports};
use crate::wiring::{self, Control};
use rst_core::{
    CommandSource, Diagnostics, JointCommand, JointVec, ModuleError, Plant, PlantOutput,
    PoseJacobian, Resolver, ResolverInput, StateKinematics, TaskCommand, Tick,
};

/// The modules of one arm: the kinematics of its sensed state, a command source, a resolver
/// and a plant, built for `dof` joints.
pub struct ArmModules {
    /// Arm id: unique in a run, non-empty, without `/` (it prefixes module ids and topics).
    pub id: String,
    /// Number of joints; every joint vector the modules output must have this length.
    pub dof: usize,
    /// Kinematics of the sensed state with the controller's model: sensed state -> POR pose
    /// and Jacobian.
    pub kinematics: Box<dyn StateKinematics>,
    /// Command source: sensed joint state and its kinematics -> task command.
    pub source: Box<dyn CommandSource>,
    /// Resolver: task command + sensed joint state and its kinematics -> joint command.
    pub resolver: Box<dyn Resolver>,
    /// Plant: joint command -> joint state at the end of the period.
    pub plant: Box<dyn Plant>,
}

impl ArmModules {
    /// Bundle the modules of arm `id`.
    pub fn new(
        id: impl Into<String>,
        dof: usize,
        kinematics: Box<dyn StateKinematics>,
        source: Box<dyn CommandSource>,
        resolver: Box<dyn Resolver>,
        plant: Box<dyn Plant>,
    ) -> Self {
        Self {
            id: id.into(),
            dof,
            kinematics,
            source,
            resolver,
            plant,
        }
    }

    /// Kinds of the command source, resolver and plant, in [`Role::ALL`](crate::Role::ALL) order.
    pub fn kinds(&self) -> [&'static str; 3] {
        [self.source.kind(), self.resolver.kind(), self.plant.kind()]
    }

    /// Add this arm's four nodes, their edges and its tap to `graph`.
    pub fn add_to(self, graph: &mut GraphBuilder) {
        let ArmModules {
            id,
            dof,
            kinematics,
            source,
            resolver,
            plant,
        } = self;
        wiring::add_arm(
            graph,
            id,
            dof,
            kinematics,
            Control::Own { source, resolver },
            plant,
        );
    }
}

impl std::fmt::Debug for ArmModules {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArmModules")
            .field("id", &self.id)
            .field("dof", &self.dof)
            .field("kinds", &self.kinds())
            .finish()
    }
}

/// Port names of the per-arm graph.
pub const STATE: &str = "state";
/// The kinematics of the sensed state (`PoseJacobian`).
pub const KINEMATICS: &str = "kinematics";
/// A task command (`TaskCommand`).
pub const TASK_COMMAND: &str = "task_command";
/// A joint command (`JointCommand`).
pub const JOINT_COMMAND: &str = "joint_command";

/// The node's `kind`, `start` and `stop` are its module's.
macro_rules! forward_lifecycle {
    () => {
        fn kind(&self) -> &'static str {
            self.module.kind()
        }

        fn start(&mut self, tick: &Tick) -> Result<(), ModuleError> {
            self.module.start(tick)
        }

        fn stop(&mut self) -> Result<(), ModuleError> {
            self.module.stop()
        }
    };
}
pub(crate) use forward_lifecycle;

fn bad(b: check::Bad) -> BadOutput {
    BadOutput(b)
}

/// [`StateKinematics`] as a node: `state` -> `kinematics`.
pub struct KinematicsNode {
    /// The module.
    pub module: Box<dyn StateKinematics>,
    /// Joints of the arm.
    pub dof: usize,
}

impl Node for KinematicsNode {
    forward_lifecycle!();

    fn ports(&self) -> Ports {
        Ports {
            inputs: vec![PortDecl::new::<PlantOutput>(STATE)],
            outputs: vec![PortDecl::new::<PoseJacobian>(KINEMATICS)],
        }
    }

    fn make_output(&self, _port: usize) -> Box<dyn AnyMsg> {
        buffer(PoseJacobian::zeros(self.dof))
    }

    fn step(
        &mut self,
        tick: &Tick,
        i: &Inputs<'_>,
        o: &mut Outputs<'_>,
    ) -> Result<(), ModuleError> {
        let state = i.get::<PlantOutput>(0);
        self.module.step(tick, &state.sensed, o.get_mut(0))
    }

    fn check(&self, o: &Outputs<'_>) -> Result<(), BadOutput> {
        check::pose_jacobian(o.get(0), self.dof).map_err(bad)
    }
}

/// [`CommandSource`] as a node: `state`, `kinematics` -> `task_command`.
pub struct CommandNode {
    /// The module.
    pub module: Box<dyn CommandSource>,
}

impl Node for CommandNode {
    forward_lifecycle!();

    fn ports(&self) -> Ports {
        Ports {
            inputs: vec![
                PortDecl::new::<PlantOutput>(STATE),
                PortDecl::new::<PoseJacobian>(KINEMATICS),
            ],
            outputs: vec![PortDecl::new::<TaskCommand>(TASK_COMMAND)],
        }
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
        let state = i.get::<PlantOutput>(0);
        let kin = i.get::<PoseJacobian>(1);
        self.module.step(tick, &state.sensed, kin, o.get_mut(0))
    }

    fn check(&self, o: &Outputs<'_>) -> Result<(), BadOutput> {
        check::task_command(o.get(0)).map_err(bad)
    }
}

/// [`Resolver`] as a node: `task_command`, `state`, `kinematics` -> `joint_command`.
pub struct ResolverNode {
    /// The module.
    pub module: Box<dyn Resolver>,
    /// Joints of the arm.
    pub dof: usize,
}

impl Node for ResolverNode {
    forward_lifecycle!();

    fn ports(&self) -> Ports {
        Ports {
            inputs: vec![
                PortDecl::new::<TaskCommand>(TASK_COMMAND),
                PortDecl::new::<PlantOutput>(STATE),
                PortDecl::new::<PoseJacobian>(KINEMATICS),
            ],
            outputs: vec![PortDecl::new::<JointCommand>(JOINT_COMMAND)],
        }
    }

    fn make_output(&self, _port: usize) -> Box<dyn AnyMsg> {
        buffer(JointCommand::zeros(self.dof))
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.module.set_diagnostics(diagnostics);
    }

    fn step(
        &mut self,
        tick: &Tick,
        i: &Inputs<'_>,
        o: &mut Outputs<'_>,
    ) -> Result<(), ModuleError> {
        let input = ResolverInput {
            command: i.get::<TaskCommand>(0),
            sensed: &i.get::<PlantOutput>(1).sensed,
            kinematics: i.get::<PoseJacobian>(2),
        };
        self.module.step(tick, &input, o.get_mut(0))
    }

    fn check(&self, o: &Outputs<'_>) -> Result<(), BadOutput> {
        check::joint_command(o.get(0), self.dof).map_err(bad)
    }
}

/// [`Plant`] as a node: `joint_command` -> `state` (with the plant's initial state).
pub struct PlantNode {
    /// The module.
    pub module: Box<dyn Plant>,
    /// Joints of the arm.
    pub dof: usize,
}

impl Node for PlantNode {
    forward_lifecycle!();

    fn ports(&self) -> Ports {
        Ports {
            inputs: vec![PortDecl::new::<JointCommand>(JOINT_COMMAND)],
            outputs: vec![PortDecl::new::<PlantOutput>(STATE).with_initial()],
        }
    }

    fn make_output(&self, _port: usize) -> Box<dyn AnyMsg> {
        buffer(PlantOutput::at_rest(&JointVec::zeros(self.dof)))
    }

    fn initial(&mut self, o: &mut Outputs<'_>) -> Result<(), ModuleError> {
        self.module.initial(o.get_mut(0))
    }

    fn step(
        &mut self,
        tick: &Tick,
        i: &Inputs<'_>,
        o: &mut Outputs<'_>,
    ) -> Result<(), ModuleError> {
        self.module.step(tick, i.get(0), o.get_mut(0))
    }

    fn check(&self, o: &Outputs<'_>) -> Result<(), BadOutput> {
        check::plant_output(o.get(0), self.dof).map_err(bad)
    }
}

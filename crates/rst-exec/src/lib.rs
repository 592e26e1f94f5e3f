#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod arm;
mod check;
mod config;
mod coordinated;
mod driver;
mod edge;
mod error;
mod executive;
pub mod graph;
mod joint_coordinated;
pub mod node;
mod pacer;
mod report;
mod single;
mod sink;
mod threaded;
mod wiring;

pub use arm::{
    ArmModules, CommandNode, KinematicsNode, PlantNode, ResolverNode, JOINT_COMMAND, KINEMATICS,
    STATE, TASK_COMMAND,
};
pub use config::{ExecConfig, OverrunPolicy, Pacing, Threads, MAX_RATE_HZ, MIN_RATE_HZ};
pub use coordinated::{
    CooperativeModules, CoordinatedArm, CoordinatorNode, OBJECT_COMMAND, OBJECT_TAP,
};
pub use error::{ExecError, SinkError, SinkPhase};
pub use executive::{Executive, RunOutcome};
pub use graph::{ArmTap, Graph, GraphBuilder, GraphError, NodeInfo, PortRef, TaskTap};
pub use joint_coordinated::{JointCooperativeModules, JointCoordinatedArm, JointCoordinatorNode};
pub use node::{AnyMsg, BadOutput, Inputs, MsgType, Node, Outputs, PortDecl, Ports};
pub use report::{
    ArmReport, DurationStats, EndReason, ModuleTiming, Role, RunReport, StageAllocations,
    TimingReport,
};
pub use sink::{ArmInfo, CaptureSink, CycleSink, NullSink, RunInfo};

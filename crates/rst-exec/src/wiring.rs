//! The wiring the three graphs share: one arm's nodes, edges and tap
//! ([`ArmModules::add_to`](crate::ArmModules::add_to),
//! [`CooperativeModules::add_to`](crate::CooperativeModules::add_to),
//! [`JointCooperativeModules::add_to`](crate::JointCooperativeModules::add_to)), and the check
//! of a cooperative run's arms and its coordinator node with the object's task tap.
//!
//! The order of the `node`, `feedback` and `edge` calls here is part of each graph: the nodes'
//! order (and so the single-threaded driver's order within a tick and the ranking of one tick's
//! failures) follows the order they are added in, and an output's consumers are served in the
//! order of their edges.

use crate::arm::{
    CommandNode, KinematicsNode, PlantNode, ResolverNode, JOINT_COMMAND, KINEMATICS, STATE,
    TASK_COMMAND,
};
use crate::coordinated::{CoordinatorNode, OBJECT_COMMAND, OBJECT_TAP};
use crate::executive::check_arms;
use crate::graph::{ArmTap, GraphBuilder, NodeInfo, PortRef, TaskTap};
use crate::joint_coordinated::JointCoordinatorNode;
use crate::node::Node;
use crate::report::Role;
use crate::ExecError;
use rst_core::{CommandSource, Plant, Resolver, StateKinematics};

/// Who commands and who resolves an arm.
pub(crate) enum Control {
    /// Its own command source (`<id>/command`) and resolver (`<id>/resolver`): the per-arm
    /// graph.
    Own {
        source: Box<dyn CommandSource>,
        resolver: Box<dyn Resolver>,
    },
    /// The coordinator of kind `coordinator` (its `<id>_command`), and the arm's own resolver:
    /// the cooperative graph.
    Coordinated {
        coordinator: &'static str,
        resolver: Box<dyn Resolver>,
    },
    /// The joint coordinator of kind `coordinator` (its `<id>_command` and
    /// `<id>_joint_command`): the joint-coordinated graph.
    JointCoordinated { coordinator: &'static str },
}

/// Add arm `id`'s nodes, edges and [`ArmTap`] to `graph`.
///
/// Nodes, in this order: `<id>/kinematics`, `<id>/command` (own source only), `<id>/resolver`
/// (own resolver only), `<id>/plant`. The plant's state feeds back to the kinematics node, then
/// to the command and resolver nodes and to the coordinator's `<id>_state` (where they are);
/// the kinematics go (same tick) to the command and resolver nodes and to the coordinator's
/// `<id>_kinematics`. The task command (the source's, or the coordinator's `<id>_command`)
/// goes to the resolver, and the joint command (the resolver's, or the joint coordinator's
/// `<id>_joint_command`) to the plant. The tap records the state, that task command and that
/// joint command; its kinds are the source's (or the coordinator's), the resolver's (or the
/// coordinator's) and the plant's.
pub(crate) fn add_arm(
    graph: &mut GraphBuilder,
    id: String,
    dof: usize,
    kinematics: Box<dyn StateKinematics>,
    control: Control,
    plant: Box<dyn Plant>,
) {
    let (kinds, source, resolver) = match control {
        Control::Own { source, resolver } => (
            [source.kind(), resolver.kind(), plant.kind()],
            Some(source),
            Some(resolver),
        ),
        Control::Coordinated {
            coordinator,
            resolver,
        } => (
            [coordinator, resolver.kind(), plant.kind()],
            None,
            Some(resolver),
        ),
        Control::JointCoordinated { coordinator } => {
            ([coordinator, coordinator, plant.kind()], None, None)
        }
    };
    let coordinated = source.is_none();
    let resolved = resolver.is_some();
    let node = |role| NodeInfo::of_arm(&id, role);
    let port = |role: Role, name: &str| PortRef::new(format!("{id}/{role}"), name);
    let at_coordinator = |name: String| PortRef::new(Role::Coordinator.as_str(), name);

    // the nodes that read the arm's state and kinematics besides its kinematics node
    let mut readers = Vec::with_capacity(2);
    graph.node(
        node(Role::Kinematics),
        Box::new(KinematicsNode {
            module: kinematics,
            dof,
        }),
    );
    if let Some(module) = source {
        graph.node(node(Role::Command), Box::new(CommandNode { module }));
        readers.push(Role::Command);
    }
    if let Some(module) = resolver {
        graph.node(node(Role::Resolver), Box::new(ResolverNode { module, dof }));
        readers.push(Role::Resolver);
    }
    graph.node(
        node(Role::Plant),
        Box::new(PlantNode { module: plant, dof }),
    );

    // the inputs of the state (feedback) and of the kinematics (same tick), in edge order
    let mut state_inputs = vec![port(Role::Kinematics, STATE)];
    let mut kinematics_inputs = Vec::with_capacity(3);
    for role in readers {
        state_inputs.push(port(role, STATE));
        kinematics_inputs.push(port(role, KINEMATICS));
    }
    let command = if coordinated {
        state_inputs.push(at_coordinator(CoordinatorNode::state_port(&id)));
        kinematics_inputs.push(at_coordinator(CoordinatorNode::kinematics_port(&id)));
        at_coordinator(CoordinatorNode::command_port(&id))
    } else {
        port(Role::Command, TASK_COMMAND)
    };
    let state = port(Role::Plant, STATE);
    for input in state_inputs {
        graph.feedback(state.clone(), input);
    }
    for input in kinematics_inputs {
        graph.edge(port(Role::Kinematics, KINEMATICS), input);
    }
    let joint_command = if resolved {
        graph.edge(command.clone(), port(Role::Resolver, TASK_COMMAND));
        port(Role::Resolver, JOINT_COMMAND)
    } else {
        at_coordinator(JointCoordinatorNode::joint_command_port(&id))
    };
    graph
        .edge(joint_command.clone(), port(Role::Plant, JOINT_COMMAND))
        .arm(ArmTap {
            id,
            dof,
            kinds,
            state,
            command,
            joint_command,
        });
}

/// The arms of a cooperative run, `(id, dof)` in order, checked as
/// [`Executive::new`](crate::Executive::new) checks a run's arms (at least one; ids unique,
/// non-empty, without `/`; dof > 0) and that no arm is named [`OBJECT_TAP`]; returned as the
/// coordinator node's arm list.
pub(crate) fn coordinated_arms(
    arms: impl Iterator<Item = (String, usize)>,
) -> Result<Vec<(String, usize)>, ExecError> {
    let arms: Vec<(String, usize)> = arms.collect();
    let list: Vec<(&str, usize)> = arms.iter().map(|(id, dof)| (id.as_str(), *dof)).collect();
    check_arms(&list)?;
    if let Some(i) = arms.iter().position(|(id, _)| id == OBJECT_TAP) {
        return Err(ExecError::Config {
            field: format!("arms[{i}].id"),
            reason: format!(
                "`{OBJECT_TAP}` names the coordinated object's task command in a cooperative \
                 run, not an arm"
            ),
        });
    }
    Ok(arms)
}

/// Add the coordinator node `node` (id `coordinator`, no arm, role [`Role::Coordinator`]) and
/// the task tap [`OBJECT_TAP`] on its [`OBJECT_COMMAND`] to `graph`.
pub(crate) fn add_coordinator(graph: &mut GraphBuilder, node: Box<dyn Node>) {
    let id = Role::Coordinator.as_str();
    graph
        .node(
            NodeInfo {
                id: id.into(),
                arm: String::new(),
                role: Role::Coordinator,
            },
            node,
        )
        .task_tap(TaskTap::new(OBJECT_TAP, PortRef::new(id, OBJECT_COMMAND)));
}

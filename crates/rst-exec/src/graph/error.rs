//! The errors of [`GraphBuilder::build`](super::GraphBuilder::build): every violation a graph is
//! refused for before tick 0, naming its nodes and ports.

/// A graph that is not valid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum GraphError {
    /// Two nodes have the same id.
    #[error("two nodes are named `{id}`")]
    DuplicateNode {
        /// The id.
        id: String,
    },
    /// An edge or tap names a node that does not exist.
    #[error("{place} names node `{node}`, which does not exist (nodes: {known})")]
    UnknownNode {
        /// The edge or tap.
        place: String,
        /// The node id named.
        node: String,
        /// The node ids of the graph.
        known: String,
    },
    /// An edge or tap names a port the node does not declare.
    #[error("{place} names {direction} `{port}` of `{node}`, which it does not have ({direction}s: {known})")]
    UnknownPort {
        /// The edge or tap.
        place: String,
        /// `"input"` or `"output"`.
        direction: &'static str,
        /// The node id.
        node: String,
        /// The port named.
        port: String,
        /// The ports the node declares in that direction.
        known: String,
    },
    /// The two ends of an edge carry different message types.
    #[error("edge {from} -> {to}: output type {from_type} does not match input type {to_type}")]
    TypeMismatch {
        /// The output, `node.port`.
        from: String,
        /// Its message type.
        from_type: &'static str,
        /// The input, `node.port`.
        to: String,
        /// Its message type.
        to_type: &'static str,
    },
    /// An input has two producers.
    #[error("input {input} has two producers: {first} and {second}")]
    TwoProducers {
        /// The input, `node.port`.
        input: String,
        /// The first producer connected, `node.port`.
        first: String,
        /// The second.
        second: String,
    },
    /// An input has no producer.
    #[error("input {input} ({ty}) is not connected")]
    UnconnectedInput {
        /// The input, `node.port`.
        input: String,
        /// Its message type.
        ty: &'static str,
    },
    /// A loop of edges none of which is delayed: no order of the nodes can compute it.
    #[error("the cycle {} has no delayed (feedback) edge", cycle.join(" -> "))]
    CycleWithoutDelay {
        /// The nodes of the cycle, the first repeated at the end.
        cycle: Vec<String>,
    },
    /// A delayed edge from an output that gives no initial value for tick 0.
    #[error("delayed edge {from} -> {to}: output {from} has no initial value for tick 0")]
    NoInitialValue {
        /// The output, `node.port`.
        from: String,
        /// The input, `node.port`.
        to: String,
    },
    /// An output nobody reads that is not declared optional.
    #[error("output {output} ({ty}) has no consumer and is not declared optional")]
    OrphanOutput {
        /// The output, `node.port`.
        output: String,
        /// Its message type.
        ty: &'static str,
    },
    /// An arm tap of the wrong type or without the initial value it needs.
    #[error("arm `{arm}`: its {tap} tap {port} must be {expected}")]
    BadTap {
        /// The arm id.
        arm: String,
        /// `"state"`, `"command"` or `"joint_command"`.
        tap: &'static str,
        /// The port, `node.port`.
        port: String,
        /// What it must be.
        expected: &'static str,
    },
    /// An arm id that is empty, repeated or contains `/`, or an arm without joints.
    #[error("arm `{arm}`: {reason}")]
    BadArm {
        /// The arm id.
        arm: String,
        /// What is wrong.
        reason: String,
    },
    /// A task tap on an output that is not a `TaskCommand`.
    #[error("task tap `{tap}`: {port} must be {expected}")]
    BadTaskTap {
        /// The task tap's id.
        tap: String,
        /// The port, `node.port`.
        port: String,
        /// What it must be.
        expected: &'static str,
    },
    /// A task tap id that is empty, contains `/`, is repeated or is an arm's id.
    #[error("task tap `{tap}`: {reason}")]
    BadTaskTapId {
        /// The task tap's id.
        tap: String,
        /// What is wrong.
        reason: String,
    },
}

//! The graph a run executes: nodes with typed ports, edges between them, the arms whose
//! cycles the sink records and the further task commands it records with them (task taps).
//! [`GraphBuilder::build`] checks it before tick 0: every input connected exactly once, the
//! types of both ends equal, every loop crossing a delayed (feedback) edge whose producer gives
//! an initial value, no output left without a consumer unless it is declared optional or
//! tapped. A violation is a [`GraphError`] naming the nodes and ports.

use crate::node::{Node, Ports, Source};
use crate::report::Role;
use rst_core::{JointCommand, PlantOutput, TaskCommand};
use std::fmt;

/// What the executive knows of a node besides its ports.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodeInfo {
    /// Unique id, `"<arm>/<role>"` for the modules of an arm (e.g. `"arm1/resolver"`).
    pub id: String,
    /// The arm the node belongs to (empty for a node of several arms).
    pub arm: String,
    /// The node's role.
    pub role: Role,
}

impl NodeInfo {
    /// The node of role `role` of arm `arm`, with id `"<arm>/<role>"`.
    pub fn of_arm(arm: &str, role: Role) -> Self {
        Self {
            id: format!("{arm}/{role}"),
            arm: arm.to_owned(),
            role,
        }
    }
}

/// An output or input port: node id and port name.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PortRef {
    /// Node id.
    pub node: String,
    /// Port name.
    pub port: String,
}

impl PortRef {
    /// Port `port` of node `node`.
    pub fn new(node: impl Into<String>, port: impl Into<String>) -> Self {
        Self {
            node: node.into(),
            port: port.into(),
        }
    }
}

impl fmt::Display for PortRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.node, self.port)
    }
}

/// The ports of one arm that the sink records each cycle ([`rst_core::ArmCycle`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArmTap {
    /// Arm id: unique in a run, non-empty, without `/`.
    pub id: String,
    /// Number of joints.
    pub dof: usize,
    /// Kinds of the arm's command source (or of the coordinator that commands it), resolver and
    /// plant (in [`Role::ALL`] order).
    pub kinds: [&'static str; 3],
    /// A `PlantOutput` output with an initial value: the cycle of tick `k` records its value
    /// of tick `k - 1` (the state at `k`), or its initial value at tick 0.
    pub state: PortRef,
    /// A `TaskCommand` output: the cycle records its value of tick `k`. Its status drives the
    /// stop rule (every arm terminal).
    pub command: PortRef,
    /// A `JointCommand` output: the cycle records its value of tick `k`.
    pub joint_command: PortRef,
}

/// A further `TaskCommand` output the sink records every cycle besides the arms' taps (for
/// example the object command of a coordinator): the cycle of tick `k` gets its value of tick
/// `k`, in [`CycleSink::cycle_with_tasks`](crate::CycleSink::cycle_with_tasks).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TaskTap {
    /// Id of the tap: unique among the task taps, distinct from every arm id, non-empty,
    /// without `/` (a recorder may name topics after it, `/<id>/...`).
    pub id: String,
    /// A `TaskCommand` output.
    pub port: PortRef,
}

impl TaskTap {
    /// Task tap `id` on output `port`.
    pub fn new(id: impl Into<String>, port: PortRef) -> Self {
        Self {
            id: id.into(),
            port,
        }
    }
}

mod error;
pub use error::GraphError;

struct EdgeSpec {
    from: PortRef,
    to: PortRef,
    delayed: bool,
}

/// Builds a [`Graph`]: add nodes, connect their ports, name the arms' taps and any task taps,
/// then [`build`](Self::build), which checks everything.
#[derive(Default)]
pub struct GraphBuilder {
    nodes: Vec<(NodeInfo, Box<dyn Node>)>,
    edges: Vec<EdgeSpec>,
    arms: Vec<ArmTap>,
    tasks: Vec<TaskTap>,
}

impl fmt::Debug for GraphBuilder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GraphBuilder")
            .field(
                "nodes",
                &self.nodes.iter().map(|n| &n.0.id).collect::<Vec<_>>(),
            )
            .field("edges", &self.edges.len())
            .field("arms", &self.arms)
            .field("tasks", &self.tasks)
            .finish()
    }
}

impl GraphBuilder {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a node. Nodes keep the order they are added in wherever the graph allows (the
    /// single-threaded driver's order within a tick, and the order failures of one tick are
    /// ranked in).
    pub fn node(&mut self, info: NodeInfo, node: Box<dyn Node>) -> &mut Self {
        self.nodes.push((info, node));
        self
    }

    /// Connect output `from` to input `to`: the input reads the output's value of the same
    /// tick.
    pub fn edge(&mut self, from: PortRef, to: PortRef) -> &mut Self {
        self.edges.push(EdgeSpec {
            from,
            to,
            delayed: false,
        });
        self
    }

    /// A feedback edge: input `to` reads the output's value of the previous tick, and at tick
    /// 0 its initial value.
    pub fn feedback(&mut self, from: PortRef, to: PortRef) -> &mut Self {
        self.edges.push(EdgeSpec {
            from,
            to,
            delayed: true,
        });
        self
    }

    /// Record an arm's cycle from these ports.
    pub fn arm(&mut self, tap: ArmTap) -> &mut Self {
        self.arms.push(tap);
        self
    }

    /// Record a further task command every cycle (see [`TaskTap`]); the sink gets the task
    /// taps in the order they were added. A tapped output counts as consumed.
    pub fn task_tap(&mut self, tap: TaskTap) -> &mut Self {
        self.tasks.push(tap);
        self
    }

    /// Check the graph and order its nodes.
    pub fn build(self) -> Result<Graph, GraphError> {
        build(self)
    }
}

/// An output port of a checked graph and who reads it.
pub(crate) struct OutPort {
    /// Consumers: (node index, input index, delayed).
    pub(crate) consumers: Vec<(usize, usize, bool)>,
    /// The value of the previous tick is needed (a delayed consumer or a state tap).
    pub(crate) keeps_previous: bool,
}

/// A node of a checked graph.
pub(crate) struct GraphNode {
    pub(crate) info: NodeInfo,
    pub(crate) node: Box<dyn Node>,
    pub(crate) ports: Ports,
    /// Declaration index: ranks the node's failures among those of one tick.
    pub(crate) rank: u64,
    /// Where each input reads from (indices into the ordered nodes).
    pub(crate) inputs: Vec<Source>,
    pub(crate) outputs: Vec<OutPort>,
}

/// An arm of a checked graph: its taps as (node index, output index).
pub(crate) struct GraphArm {
    pub(crate) tap: ArmTap,
    pub(crate) state: (usize, usize),
    pub(crate) command: (usize, usize),
    pub(crate) joint_command: (usize, usize),
}

/// A task tap of a checked graph: the tapped output as (node index, output index).
pub(crate) struct GraphTask {
    pub(crate) tap: TaskTap,
    pub(crate) port: (usize, usize),
}

/// A checked graph, its nodes in an order that computes every non-delayed edge's producer
/// before its consumer.
pub struct Graph {
    pub(crate) nodes: Vec<GraphNode>,
    pub(crate) arms: Vec<GraphArm>,
    pub(crate) tasks: Vec<GraphTask>,
}

impl fmt::Debug for Graph {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Graph")
            .field("nodes", &self.node_ids())
            .field(
                "arms",
                &self.arms.iter().map(|a| &a.tap.id).collect::<Vec<_>>(),
            )
            .field(
                "tasks",
                &self.tasks.iter().map(|t| &t.tap.id).collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl Graph {
    /// Node ids in execution order.
    pub fn node_ids(&self) -> Vec<&str> {
        self.nodes.iter().map(|n| n.info.id.as_str()).collect()
    }

    /// The arms' taps, in the order the sink gets their cycles.
    pub fn arms(&self) -> impl Iterator<Item = &ArmTap> {
        self.arms.iter().map(|a| &a.tap)
    }

    /// The task taps, in the order the sink gets their task commands.
    pub fn tasks(&self) -> impl Iterator<Item = &TaskTap> {
        self.tasks.iter().map(|t| &t.tap)
    }
}

fn names(ports: &[crate::node::PortDecl]) -> String {
    if ports.is_empty() {
        return "none".into();
    }
    ports
        .iter()
        .map(|p| p.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Per node, per input: its producer (node, output, delayed, the output's name).
type Producers = Vec<Vec<Option<(usize, usize, bool, PortRef)>>>;

fn build(b: GraphBuilder) -> Result<Graph, GraphError> {
    let GraphBuilder {
        nodes,
        edges,
        arms,
        tasks,
    } = b;
    let ports: Vec<Ports> = nodes.iter().map(|(_, n)| n.ports()).collect();
    for (i, (info, _)) in nodes.iter().enumerate() {
        if nodes[..i].iter().any(|(o, _)| o.id == info.id) {
            return Err(GraphError::DuplicateNode {
                id: info.id.clone(),
            });
        }
    }
    let known = || {
        nodes
            .iter()
            .map(|(i, _)| i.id.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let find_node = |place: &dyn Fn() -> String, id: &str| {
        nodes
            .iter()
            .position(|(i, _)| i.id == id)
            .ok_or_else(|| GraphError::UnknownNode {
                place: place(),
                node: id.to_owned(),
                known: known(),
            })
    };
    let find_port = |place: &dyn Fn() -> String, r: &PortRef, output: bool| {
        let n = find_node(place, &r.node)?;
        let list = if output {
            &ports[n].outputs
        } else {
            &ports[n].inputs
        };
        let p =
            list.iter()
                .position(|p| p.name == r.port)
                .ok_or_else(|| GraphError::UnknownPort {
                    place: place(),
                    direction: if output { "output" } else { "input" },
                    node: r.node.clone(),
                    port: r.port.clone(),
                    known: names(list),
                })?;
        Ok::<_, GraphError>((n, p))
    };

    // inputs[n][p]: (producer node, output, delayed, the edge's output ref)
    let mut producers: Producers = ports.iter().map(|p| vec![None; p.inputs.len()]).collect();
    let mut consumers: Vec<Vec<Vec<(usize, usize, bool)>>> = ports
        .iter()
        .map(|p| vec![Vec::new(); p.outputs.len()])
        .collect();
    for e in &edges {
        let place = || format!("edge {} -> {}", e.from, e.to);
        let (fnode, fport) = find_port(&place, &e.from, true)?;
        let (tnode, tport) = find_port(&place, &e.to, false)?;
        let (out, inp) = (&ports[fnode].outputs[fport], &ports[tnode].inputs[tport]);
        if out.ty != inp.ty {
            return Err(GraphError::TypeMismatch {
                from: e.from.to_string(),
                from_type: out.ty.name(),
                to: e.to.to_string(),
                to_type: inp.ty.name(),
            });
        }
        if e.delayed && !out.initial {
            return Err(GraphError::NoInitialValue {
                from: e.from.to_string(),
                to: e.to.to_string(),
            });
        }
        let slot = &mut producers[tnode][tport];
        if let Some((_, _, _, first)) = slot {
            return Err(GraphError::TwoProducers {
                input: e.to.to_string(),
                first: first.to_string(),
                second: e.from.to_string(),
            });
        }
        *slot = Some((fnode, fport, e.delayed, e.from.clone()));
        consumers[fnode][fport].push((tnode, tport, e.delayed));
    }
    for (n, list) in producers.iter().enumerate() {
        for (p, prod) in list.iter().enumerate() {
            if prod.is_none() {
                return Err(GraphError::UnconnectedInput {
                    input: PortRef::new(&nodes[n].0.id, &ports[n].inputs[p].name).to_string(),
                    ty: ports[n].inputs[p].ty.name(),
                });
            }
        }
    }

    // arms and their taps
    let mut tapped: Vec<Vec<bool>> = ports.iter().map(|p| vec![false; p.outputs.len()]).collect();
    let mut keeps: Vec<Vec<bool>> = consumers
        .iter()
        .map(|c| c.iter().map(|l| l.iter().any(|e| e.2)).collect())
        .collect();
    let mut graph_arms = Vec::with_capacity(arms.len());
    for (i, tap) in arms.into_iter().enumerate() {
        let bad_arm = |reason: String| GraphError::BadArm {
            arm: tap.id.clone(),
            reason,
        };
        if tap.id.is_empty() || tap.id.contains('/') {
            return Err(bad_arm(
                "an arm id must be non-empty and must not contain `/`".into(),
            ));
        }
        if graph_arms
            .iter()
            .take(i)
            .any(|a: &GraphArm| a.tap.id == tap.id)
        {
            return Err(bad_arm("two arms have this id".into()));
        }
        if tap.dof == 0 {
            return Err(bad_arm("an arm needs at least one joint".into()));
        }
        let mut resolve = |name: &'static str,
                           r: &PortRef,
                           ty: crate::node::MsgType,
                           expected: &'static str,
                           initial: bool| {
            let place = || format!("arm `{}`'s {name} tap", tap.id);
            let (n, p) = find_port(&place, r, true)?;
            let decl = &ports[n].outputs[p];
            if decl.ty != ty || (initial && !decl.initial) {
                return Err(GraphError::BadTap {
                    arm: tap.id.clone(),
                    tap: name,
                    port: r.to_string(),
                    expected,
                });
            }
            tapped[n][p] = true;
            if initial {
                keeps[n][p] = true;
            }
            Ok((n, p))
        };
        use crate::node::MsgType;
        let state = resolve(
            "state",
            &tap.state,
            MsgType::of::<PlantOutput>(),
            "a PlantOutput output with an initial value",
            true,
        )?;
        let command = resolve(
            "command",
            &tap.command,
            MsgType::of::<TaskCommand>(),
            "a TaskCommand output",
            false,
        )?;
        let joint_command = resolve(
            "joint_command",
            &tap.joint_command,
            MsgType::of::<JointCommand>(),
            "a JointCommand output",
            false,
        )?;
        graph_arms.push(GraphArm {
            tap,
            state,
            command,
            joint_command,
        });
    }
    let mut graph_tasks: Vec<GraphTask> = Vec::with_capacity(tasks.len());
    for tap in tasks {
        let bad_id = |reason: &str| GraphError::BadTaskTapId {
            tap: tap.id.clone(),
            reason: reason.into(),
        };
        if tap.id.is_empty() || tap.id.contains('/') {
            return Err(bad_id(
                "a task tap id must be non-empty and must not contain `/`",
            ));
        }
        if graph_tasks.iter().any(|t| t.tap.id == tap.id) {
            return Err(bad_id("two task taps have this id"));
        }
        if graph_arms.iter().any(|a| a.tap.id == tap.id) {
            return Err(bad_id("an arm has this id"));
        }
        let place = || format!("task tap `{}`", tap.id);
        let (n, p) = find_port(&place, &tap.port, true)?;
        if ports[n].outputs[p].ty != crate::node::MsgType::of::<TaskCommand>() {
            return Err(GraphError::BadTaskTap {
                tap: tap.id.clone(),
                port: tap.port.to_string(),
                expected: "a TaskCommand output",
            });
        }
        tapped[n][p] = true;
        graph_tasks.push(GraphTask { tap, port: (n, p) });
    }
    for (n, list) in consumers.iter().enumerate() {
        for (p, c) in list.iter().enumerate() {
            let decl = &ports[n].outputs[p];
            if c.is_empty() && !tapped[n][p] && !decl.optional {
                return Err(GraphError::OrphanOutput {
                    output: PortRef::new(&nodes[n].0.id, &decl.name).to_string(),
                    ty: decl.ty.name(),
                });
            }
        }
    }

    let order = topological_order(&nodes, &producers)?;
    // position of each declared node in the execution order
    let mut at = vec![0usize; nodes.len()];
    for (pos, &n) in order.iter().enumerate() {
        at[n] = pos;
    }
    let mut slots: Vec<Option<(NodeInfo, Box<dyn Node>)>> = nodes.into_iter().map(Some).collect();
    let mut ordered = Vec::with_capacity(order.len());
    for &n in &order {
        let (info, node) = slots[n].take().expect("each node is ordered once");
        let inputs = producers[n]
            .iter()
            .map(|prod| {
                let (pn, pp, delayed, _) = prod.as_ref().expect("every input is connected");
                if *delayed {
                    Source::Delayed {
                        node: at[*pn],
                        port: *pp,
                    }
                } else {
                    Source::Current {
                        node: at[*pn],
                        port: *pp,
                    }
                }
            })
            .collect();
        let outputs = consumers[n]
            .iter()
            .zip(&keeps[n])
            .map(|(c, &keeps_previous)| OutPort {
                consumers: c.iter().map(|&(cn, cp, d)| (at[cn], cp, d)).collect(),
                keeps_previous,
            })
            .collect();
        ordered.push(GraphNode {
            info,
            node,
            ports: ports[n].clone(),
            rank: n as u64,
            inputs,
            outputs,
        });
    }
    for arm in &mut graph_arms {
        for t in [&mut arm.state, &mut arm.command, &mut arm.joint_command] {
            t.0 = at[t.0];
        }
    }
    for task in &mut graph_tasks {
        task.port.0 = at[task.port.0];
    }
    Ok(Graph {
        nodes: ordered,
        arms: graph_arms,
        tasks: graph_tasks,
    })
}

/// Kahn's algorithm over the non-delayed edges, taking the earliest declared ready node each
/// time (so the order is the declaration order wherever the edges allow).
fn topological_order(
    nodes: &[(NodeInfo, Box<dyn Node>)],
    producers: &Producers,
) -> Result<Vec<usize>, GraphError> {
    let n = nodes.len();
    // preds[i]: nodes whose this-tick output node i reads
    let preds: Vec<Vec<usize>> = producers
        .iter()
        .map(|list| {
            let mut p: Vec<usize> = list
                .iter()
                .flatten()
                .filter(|(_, _, delayed, _)| !delayed)
                .map(|(pn, _, _, _)| *pn)
                .collect();
            p.sort_unstable();
            p.dedup();
            p
        })
        .collect();
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let next = (0..n).find(|&i| !done[i] && preds[i].iter().all(|&p| done[p]));
        match next {
            Some(i) => {
                done[i] = true;
                order.push(i);
            }
            None => return Err(cycle_error(nodes, &preds, &done)),
        }
    }
    Ok(order)
}

/// Name one cycle among the nodes left unordered (each has an unordered predecessor).
fn cycle_error(
    nodes: &[(NodeInfo, Box<dyn Node>)],
    preds: &[Vec<usize>],
    done: &[bool],
) -> GraphError {
    let start = (0..nodes.len()).find(|&i| !done[i]).unwrap_or(0);
    // walk predecessors until a node repeats
    let mut path = vec![start];
    let mut cur = start;
    while let Some(&p) = preds[cur].iter().find(|&&p| !done[p]) {
        if let Some(pos) = path.iter().position(|&x| x == p) {
            let mut cycle: Vec<usize> = path[pos..].to_vec();
            cycle.reverse(); // producers first
            cycle.push(cycle[0]);
            return GraphError::CycleWithoutDelay {
                cycle: cycle.iter().map(|&i| nodes[i].0.id.clone()).collect(),
            };
        }
        path.push(p);
        cur = p;
    }
    GraphError::CycleWithoutDelay {
        cycle: path.iter().map(|&i| nodes[i].0.id.clone()).collect(),
    }
}

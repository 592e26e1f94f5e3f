//! The graph of nodes (issue 12, acceptance 2): every violation is refused before tick 0 with an
//! error naming the nodes and ports (a snapshot each), and a graph whose node reads two arms'
//! states (a coordinator commanding both arms) runs deterministically in both drivers.

use crate::common;

use common::*;
use rst_core::{Message, ModuleError, PlantOutput, PoseJacobian, TaskCommand, Tick};
use rst_exec::{
    AnyMsg, ArmModules, ArmTap, CaptureSink, ExecConfig, ExecError, Executive, GraphBuilder,
    GraphError, Inputs, Node, NodeInfo, Outputs, PlantNode, PortDecl, PortRef, Ports, ResolverNode,
    Role, Threads,
};

/// A test message that no role uses.
#[derive(Clone, Debug, PartialEq)]
struct Scalar(f64);

impl Message for Scalar {
    fn copy_from_msg(&mut self, other: &Self) {
        self.0 = other.0;
    }
}

/// A node with the given ports that writes nothing (for the validation tests).
struct Stub(Ports);

impl Node for Stub {
    fn kind(&self) -> &'static str {
        "stub"
    }
    fn ports(&self) -> Ports {
        self.0.clone()
    }
    fn make_output(&self, _port: usize) -> Box<dyn AnyMsg> {
        Box::new(Scalar(0.0))
    }
    fn step(&mut self, _: &Tick, _: &Inputs<'_>, _: &mut Outputs<'_>) -> Result<(), ModuleError> {
        Ok(())
    }
}

fn stub(inputs: Vec<PortDecl>, outputs: Vec<PortDecl>) -> Box<dyn Node> {
    Box::new(Stub(Ports { inputs, outputs }))
}

fn info(id: &str) -> NodeInfo {
    NodeInfo {
        id: id.into(),
        arm: String::new(),
        role: Role::Node,
    }
}

fn p(node: &str, port: &str) -> PortRef {
    PortRef::new(node, port)
}

fn build_error(g: GraphBuilder) -> GraphError {
    match g.build() {
        Err(e) => e,
        Ok(g) => panic!("expected a graph error, got a valid graph {g:?}"),
    }
}

#[test]
fn an_unconnected_input_is_refused_with_its_node_and_port() {
    let mut g = GraphBuilder::new();
    g.node(info("a"), stub(vec![], vec![PortDecl::new::<Scalar>("x")]))
        .node(
            info("b"),
            stub(
                vec![
                    PortDecl::new::<Scalar>("x"),
                    PortDecl::new::<PlantOutput>("state"),
                ],
                vec![PortDecl::new::<Scalar>("y").optional()],
            ),
        )
        .edge(p("a", "x"), p("b", "x"));
    let e = build_error(g);
    assert!(matches!(e, GraphError::UnconnectedInput { .. }), "{e:?}");
    insta::assert_snapshot!(e.to_string());
}

#[test]
fn a_type_mismatch_is_refused_with_both_types() {
    let mut g = GraphBuilder::new();
    g.node(info("a"), stub(vec![], vec![PortDecl::new::<Scalar>("x")]))
        .node(
            info("b"),
            stub(
                vec![PortDecl::new::<TaskCommand>("command")],
                vec![PortDecl::new::<Scalar>("y").optional()],
            ),
        )
        .edge(p("a", "x"), p("b", "command"));
    let e = build_error(g);
    assert!(matches!(e, GraphError::TypeMismatch { .. }), "{e:?}");
    insta::assert_snapshot!(e.to_string());
}

#[test]
fn a_cycle_without_a_delayed_edge_is_refused_with_its_nodes() {
    let io = || {
        stub(
            vec![PortDecl::new::<Scalar>("in")],
            vec![PortDecl::new::<Scalar>("out").with_initial()],
        )
    };
    let mut g = GraphBuilder::new();
    g.node(info("a"), io())
        .node(info("b"), io())
        .node(info("c"), io())
        .edge(p("a", "out"), p("b", "in"))
        .edge(p("b", "out"), p("c", "in"))
        .edge(p("c", "out"), p("a", "in"));
    let e = build_error(g);
    match &e {
        GraphError::CycleWithoutDelay { cycle } => {
            assert_eq!(cycle.len(), 4, "{cycle:?}");
            assert_eq!(cycle.first(), cycle.last());
        }
        other => panic!("{other:?}"),
    }
    insta::assert_snapshot!(e.to_string());

    // the same loop with one delayed edge is valid, and ordered a, b, c
    let mut g = GraphBuilder::new();
    g.node(info("a"), io())
        .node(info("b"), io())
        .node(info("c"), io())
        .edge(p("a", "out"), p("b", "in"))
        .edge(p("b", "out"), p("c", "in"))
        .feedback(p("c", "out"), p("a", "in"));
    let g = g.build().expect("a loop through a feedback edge is valid");
    assert_eq!(g.node_ids(), ["a", "b", "c"]);
}

#[test]
fn two_producers_for_one_input_are_refused() {
    let mut g = GraphBuilder::new();
    g.node(info("a"), stub(vec![], vec![PortDecl::new::<Scalar>("x")]))
        .node(info("b"), stub(vec![], vec![PortDecl::new::<Scalar>("x")]))
        .node(
            info("c"),
            stub(
                vec![PortDecl::new::<Scalar>("in")],
                vec![PortDecl::new::<Scalar>("y").optional()],
            ),
        )
        .edge(p("a", "x"), p("c", "in"))
        .edge(p("b", "x"), p("c", "in"));
    let e = build_error(g);
    assert!(matches!(e, GraphError::TwoProducers { .. }), "{e:?}");
    insta::assert_snapshot!(e.to_string());
}

#[test]
fn orphan_outputs_unknown_ports_and_feedback_without_initial_value_are_refused() {
    // an output nobody reads, not declared optional
    let mut g = GraphBuilder::new();
    g.node(info("a"), stub(vec![], vec![PortDecl::new::<Scalar>("x")]));
    let e = build_error(g);
    assert!(matches!(e, GraphError::OrphanOutput { .. }), "{e:?}");
    assert_eq!(
        e.to_string(),
        "output a.x (Scalar) has no consumer and is not declared optional"
    );

    // a port the node does not have: the message lists the ones it has
    let mut g = GraphBuilder::new();
    g.node(info("a"), stub(vec![], vec![PortDecl::new::<Scalar>("x")]))
        .node(info("b"), stub(vec![PortDecl::new::<Scalar>("in")], vec![]))
        .edge(p("a", "x"), p("b", "input"));
    let e = build_error(g);
    assert_eq!(
        e.to_string(),
        "edge a.x -> b.input names input `input` of `b`, which it does not have (inputs: in)"
    );

    // a feedback edge from an output without an initial value
    let mut g = GraphBuilder::new();
    g.node(info("a"), stub(vec![], vec![PortDecl::new::<Scalar>("x")]))
        .node(info("b"), stub(vec![PortDecl::new::<Scalar>("in")], vec![]))
        .feedback(p("a", "x"), p("b", "in"));
    let e = build_error(g);
    assert!(matches!(e, GraphError::NoInitialValue { .. }), "{e:?}");

    // the executive reports a graph error as such
    let mut g = GraphBuilder::new();
    g.node(info("a"), stub(vec![], vec![PortDecl::new::<Scalar>("x")]));
    match Executive::from_graph(ExecConfig::new(10.0, 3), g) {
        Err(ExecError::Graph(e)) => assert!(matches!(*e, GraphError::OrphanOutput { .. })),
        other => panic!("{other:?}"),
    }
}

/// Reads both arms' states and kinematics; commands each arm toward the other's POR (a pull
/// that depends on both arms every tick) and writes both task commands.
struct Coordinator {
    gain: f64,
}

impl Node for Coordinator {
    fn kind(&self) -> &'static str {
        "test_coordinator"
    }

    fn ports(&self) -> Ports {
        Ports {
            inputs: vec![
                PortDecl::new::<PlantOutput>("left_state"),
                PortDecl::new::<PoseJacobian>("left_kinematics"),
                PortDecl::new::<PlantOutput>("right_state"),
                PortDecl::new::<PoseJacobian>("right_kinematics"),
            ],
            outputs: vec![
                PortDecl::new::<TaskCommand>("left_command"),
                PortDecl::new::<TaskCommand>("right_command"),
            ],
        }
    }

    fn make_output(&self, _port: usize) -> Box<dyn AnyMsg> {
        Box::new(TaskCommand::default())
    }

    fn step(
        &mut self,
        tick: &Tick,
        i: &Inputs<'_>,
        o: &mut Outputs<'_>,
    ) -> Result<(), ModuleError> {
        let left = i.get::<PoseJacobian>(1).base_from_por.translation.vector;
        let right = i.get::<PoseJacobian>(3).base_from_por.translation.vector;
        let lq = i.get::<PlantOutput>(0).sensed.q.sum();
        let rq = i.get::<PlantOutput>(2).sensed.q.sum();
        for (port, d, q) in [(0, right - left, rq), (1, left - right, lq)] {
            let out = o.get_mut::<TaskCommand>(port);
            for r in 0..3 {
                out.twist_por_in_base[r] = self.gain * d[r] + 1e-3 * (tick.t_s + q).sin();
            }
            out.status = rst_core::CommandStatus::Cruise;
        }
        Ok(())
    }
}

/// Two mock arms (kinematics, resolver, plant each) and one coordinator in place of their
/// command sources.
fn coordinated_graph() -> GraphBuilder {
    let mut g = GraphBuilder::new();
    let arms = [("left", 7usize, 1.0), ("right", 5, -2.0)];
    for (id, dof, offset) in arms {
        let ArmModules {
            kinematics,
            resolver,
            plant,
            ..
        } = mock_arm(id, dof, offset, ArmSpec::default());
        g.node(
            NodeInfo::of_arm(id, Role::Kinematics),
            Box::new(rst_exec::KinematicsNode {
                module: kinematics,
                dof,
            }),
        )
        .node(
            NodeInfo::of_arm(id, Role::Resolver),
            Box::new(ResolverNode {
                module: resolver,
                dof,
            }),
        )
        .node(
            NodeInfo::of_arm(id, Role::Plant),
            Box::new(PlantNode { module: plant, dof }),
        );
    }
    g.node(info("coordinator"), Box::new(Coordinator { gain: 0.3 }));
    for (id, dof, _) in arms {
        let node = |role: Role| format!("{id}/{role}");
        let state = p(&node(Role::Plant), "state");
        for role in [Role::Kinematics, Role::Resolver] {
            g.feedback(state.clone(), p(&node(role), "state"));
        }
        g.feedback(state.clone(), p("coordinator", &format!("{id}_state")))
            .edge(
                p(&node(Role::Kinematics), "kinematics"),
                p(&node(Role::Resolver), "kinematics"),
            )
            .edge(
                p(&node(Role::Kinematics), "kinematics"),
                p("coordinator", &format!("{id}_kinematics")),
            )
            .edge(
                p("coordinator", &format!("{id}_command")),
                p(&node(Role::Resolver), "task_command"),
            )
            .edge(
                p(&node(Role::Resolver), "joint_command"),
                p(&node(Role::Plant), "joint_command"),
            )
            .arm(ArmTap {
                id: id.into(),
                dof,
                kinds: ["test_coordinator", "mock_resolver", "mock_plant"],
                state,
                command: p("coordinator", &format!("{id}_command")),
                joint_command: p(&node(Role::Resolver), "joint_command"),
            });
    }
    g
}

fn run_coordinated(threads: Threads) -> (Vec<u8>, Vec<String>) {
    let mut config = ExecConfig::new(100.0, 40);
    config.threads = threads;
    let exec = Executive::from_graph(config, coordinated_graph()).expect("a valid graph");
    let order = exec
        .graph()
        .node_ids()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut sink = CaptureSink::new();
    let report = exec.run(&mut sink).expect("the run completes");
    assert_eq!(report.ticks_run, 40);
    (cycle_bytes(&sink), order)
}

/// Every recorded value of every cycle, as the bytes of its f64s.
fn cycle_bytes(sink: &CaptureSink) -> Vec<u8> {
    let mut out = Vec::new();
    let mut put = |v: &[f64]| {
        for x in v {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    };
    for (tick, arms) in &sink.cycles {
        put(&[tick.t_s]);
        for a in arms {
            put(a.sensed.q.as_slice());
            put(a.actual.qd.as_slice());
            put(a.command.twist_por_in_base.as_slice());
            put(a.joint_command.qd.as_slice());
            put(&[a.joint_command.diagnostics.sigma_min]);
        }
    }
    out
}

#[test]
fn a_node_reading_two_arms_runs_deterministically_in_both_drivers() {
    let (single, order) = run_coordinated(Threads::Single);
    // the coordinator runs after both kinematics nodes and before both resolvers
    let at = |id: &str| order.iter().position(|o| o == id).expect("ordered");
    assert!(at("coordinator") > at("left/kinematics"));
    assert!(at("coordinator") > at("right/kinematics"));
    assert!(at("coordinator") < at("left/resolver"));
    assert!(at("coordinator") < at("right/resolver"));
    for threads in BOTH {
        for _ in 0..3 {
            let (bytes, _) = run_coordinated(threads);
            assert!(
                bytes == single,
                "{threads:?} differs from the single-threaded run"
            );
        }
    }
    // and the coordination is real: each arm's command depends on the other arm
    let mut moved = CaptureSink::new();
    let exec = Executive::from_graph(ExecConfig::new(100.0, 40), coordinated_graph()).unwrap();
    exec.run(&mut moved).unwrap();
    let first = &moved.cycles[1].1;
    assert!(first[0].command.twist_por_in_base.norm() > 1e-6);
    assert_ne!(
        first[0].command.twist_por_in_base, first[1].command.twist_por_in_base,
        "the two arms get different commands"
    );
}

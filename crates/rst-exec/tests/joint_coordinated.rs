//! The joint-coordinated graph (`JointCooperativeModules`, run with `Executive::from_graph`):
//! one joint coordinator (`rst_core::JointCoordinator`) commands and resolves every arm, in
//! place of their command sources and resolvers, and each plant executes its joint command. It
//! runs bit-identically in both drivers, the sink gets each arm's share and joint command and
//! the object command (task tap `object`), the sink's diagnostics reach the coordinator, a
//! `ModuleError::BoundExceeded` stops the run in both drivers and stays that variant, a bad
//! joint command stops it naming the coordinator, wrong coordinators and arms are refused, and
//! a cycle allocates nothing (the counting allocator of `alloc.rs` is this binary's).
#![allow(clippy::unwrap_used)] // test helpers outside #[test] fns

use crate::common;

use common::*;
use rst_core::{
    CommandStatus, CoordinatedInputs, CoordinatedJointOutputs, Diagnostics, JointCoordinator,
    JointVec, Module, ModuleError, TaskCommand, Tick,
};
use rst_exec::{
    ArmModules, CaptureSink, CycleSink, ExecConfig, ExecError, Executive, GraphBuilder,
    JointCooperativeModules, JointCoordinatedArm, JointCoordinatorNode, NullSink, PortRef, Role,
    RunReport, Threads, OBJECT_COMMAND, OBJECT_TAP,
};
use std::sync::{Arc, Mutex};

/// Test joint coordinator: each arm's joint rates pull its POR toward the next arm's
/// (`gain * (p_next - p_self)` on joint `j`'s axis `j % 3`, plus terms of time and the arm's own
/// sensed state); each arm's share is a twist made of its rates; the object command is the mean
/// of the shares, `goal_index` the tick. Can return `ModuleError::BoundExceeded` or a bad joint
/// command at a tick; records the diagnostics it was asked for.
struct JointPull {
    arms: usize,
    gain: f64,
    bound_at: Option<u64>,
    fault: Option<(u64, Fault)>,
    calls: Arc<Calls>,
    diagnostics: Arc<Mutex<Vec<Diagnostics>>>,
}

impl JointPull {
    fn new(arms: usize) -> Self {
        Self {
            arms,
            gain: 0.3,
            bound_at: None,
            fault: None,
            calls: Arc::default(),
            diagnostics: Arc::default(),
        }
    }
}

counted_module!(JointPull, "test_joint");

impl JointCoordinator for JointPull {
    fn arms(&self) -> usize {
        self.arms
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.diagnostics.lock().unwrap().push(diagnostics);
    }

    fn step(
        &mut self,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
        object: &mut TaskCommand,
        out: &mut dyn CoordinatedJointOutputs,
    ) -> Result<(), ModuleError> {
        coordinator_step(self.kind(), &self.calls, self.bound_at, tick)?;
        let n = input.arms();
        assert_eq!(n, out.arms());
        object.twist_por_in_base.fill(0.0);
        for a in 0..n {
            let (own, next) = own_and_next_por(input, a);
            let q = &input.state(a).sensed.q;
            let jc = out.joint_command(a);
            jc.diagnostics.reset();
            for j in 0..q.len() {
                jc.qd[j] = self.gain * (next[j % 3] - own[j % 3]) + 1e-3 * (tick.t_s + q[j]).sin()
                    - 0.1 * q[j];
                jc.diagnostics.weights[j] = 1.0 + 0.1 * j as f64;
            }
            jc.diagnostics.sigma_min = 0.5 + 0.1 * q.norm();
            jc.diagnostics.condition = 2.0 + q[0].abs();
            let mut share = [0.0; 6];
            for (j, v) in jc.qd.iter().enumerate() {
                share[j % 6] += *v;
            }
            match self.fault.filter(|(t, _)| *t == tick.index) {
                Some((_, Fault::NaN)) if a == 1 => jc.qd[0] = f64::NAN,
                Some((_, Fault::WrongDof)) if a == 1 => jc.qd = JointVec::zeros(q.len() + 1),
                _ => {}
            }
            let cmd = out.command(a);
            for (r, s) in share.iter().enumerate() {
                cmd.twist_por_in_base[r] = *s;
            }
            cmd.status = CommandStatus::Cruise;
            object.twist_por_in_base += cmd.twist_por_in_base;
        }
        object.twist_por_in_base /= n as f64;
        object.status = CommandStatus::Cruise;
        object.goal_index = tick.index as u32;
        Ok(())
    }
}

/// Mock arm `id` of [`mock_arm`] without its command source and resolver.
fn joint_arm(id: &str, dof: usize, offset: f64, spec: ArmSpec) -> JointCoordinatedArm {
    let ArmModules {
        id,
        dof,
        kinematics,
        plant,
        ..
    } = mock_arm(id, dof, offset, spec);
    JointCoordinatedArm::new(id, dof, kinematics, plant)
}

/// Arms `left` (7 joints) and `right` (5 joints) commanded by `coordinator`.
fn modules(coordinator: JointPull, sleep: Option<u64>) -> JointCooperativeModules {
    let spec = |seed: u64| ArmSpec {
        plant: Behaviour {
            sleep_seed: sleep.map(|x| x * 10 + seed),
            ..Behaviour::default()
        },
        ..ArmSpec::default()
    };
    JointCooperativeModules::new(
        Box::new(coordinator),
        vec![
            joint_arm("left", 7, 1.0, spec(0)),
            joint_arm("right", 5, -2.0, spec(5)),
        ],
    )
}

fn executive(config: ExecConfig, modules: JointCooperativeModules) -> Executive {
    let mut graph = GraphBuilder::new();
    modules.add_to(&mut graph).unwrap();
    Executive::from_graph(config, graph).unwrap()
}

fn run(threads: Threads, sleep: Option<u64>) -> CaptureSink {
    let exec = executive(config(threads, 40), modules(JointPull::new(2), sleep));
    run_captured(exec, 40)
}

#[test]
fn a_joint_coordinated_graph_runs_bit_identically_in_both_drivers() {
    let single = assert_bit_identical_in_both_drivers(run);
    // each arm's joint command depends on the other arm's POR, and its plant executes it
    let dt = 0.01;
    for k in 0..39 {
        for a in 0..2 {
            let (now, next) = (&single.cycles[k].1[a], &single.cycles[k + 1].1[a]);
            let qd = &now.joint_command.qd;
            assert!(qd.norm() > 1e-6);
            for j in 0..qd.len() {
                assert_eq!(
                    next.actual.q[j],
                    now.actual.q[j] + qd[j] * dt,
                    "{k} {a} {j}"
                );
            }
            // the tap records the coordinator's share with it
            assert!((now.command.twist_por_in_base.sum() - qd.sum()).abs() < 1e-12);
            assert_eq!(now.command.status, CommandStatus::Cruise);
        }
        let object = &single.tasks[k][0];
        assert_eq!(object.goal_index, k as u32);
    }
    assert_ne!(
        single.cycles[1].1[0].joint_command.qd[0],
        single.cycles[1].1[1].joint_command.qd[0]
    );
}

#[test]
fn the_joint_coordinated_graph_has_its_nodes_taps_and_report() {
    let exec = executive(config(Threads::Single, 5), modules(JointPull::new(2), None));
    assert_eq!(
        exec.graph().node_ids(),
        [
            "left/kinematics",
            "right/kinematics",
            "coordinator",
            "left/plant",
            "right/plant",
        ]
    );
    let info = exec.info();
    assert_eq!(info.tasks, [OBJECT_TAP]);
    let tap = exec.graph().tasks().next().unwrap();
    assert_eq!(tap.port, PortRef::new("coordinator", OBJECT_COMMAND));
    let arm = exec.graph().arms().nth(1).unwrap();
    assert_eq!(arm.command, PortRef::new("coordinator", "right_command"));
    assert_eq!(
        arm.joint_command,
        PortRef::new("coordinator", "right_joint_command")
    );
    assert_eq!(arm.state, PortRef::new("right/plant", "state"));
    assert_eq!(arm.kinds, ["test_joint", "test_joint", "mock_plant"]);
    assert_eq!(
        (info.arms[0].command_kind, info.arms[0].resolver_kind),
        ("test_joint", "test_joint")
    );

    let report = exec.run(&mut CaptureSink::new()).unwrap();
    assert_eq!(
        report.arms[1].kinds,
        ["test_joint", "test_joint", "mock_plant"]
    );
    assert_coordinator_timing(&report, "test_joint", 5);
    assert!(!report
        .timing
        .modules
        .iter()
        .any(|m| m.role == Role::Resolver));

    // the node's ports
    let node = JointCoordinatorNode::new(
        Box::new(JointPull::new(2)),
        vec![("a".into(), 3), ("b".into(), 2)],
    )
    .unwrap();
    let ports = rst_exec::Node::ports(&node);
    let names: Vec<_> = ports.inputs.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        ["a_state", "a_kinematics", "b_state", "b_kinematics"]
    );
    let outputs: Vec<_> = ports
        .outputs
        .iter()
        .map(|p| (p.name.as_str(), p.ty.name(), p.optional))
        .collect();
    assert_eq!(
        outputs,
        [
            ("a_command", "TaskCommand", false),
            ("a_joint_command", "JointCommand", false),
            ("b_command", "TaskCommand", false),
            ("b_joint_command", "JointCommand", false),
            (OBJECT_COMMAND, "TaskCommand", true),
        ]
    );
    assert_eq!(node.arms()[1], ("b".to_string(), 2));
}

#[test]
fn the_sinks_diagnostics_reach_the_joint_coordinator() {
    for threads in BOTH {
        for (records, expected) in [(true, Diagnostics::Exact), (false, Diagnostics::Cheap)] {
            let coordinator = JointPull::new(2);
            let seen = coordinator.diagnostics.clone();
            let exec = executive(config(threads, 3), modules(coordinator, None));
            if records {
                exec.run(&mut CaptureSink::new()).unwrap();
            } else {
                exec.run(&mut NullSink).unwrap();
            }
            assert_eq!(*seen.lock().unwrap(), [expected], "{threads:?}");
        }
    }
}

#[test]
fn a_bound_exceeded_stops_the_joint_coordinated_run_in_both_drivers() {
    for threads in BOTH {
        for sleep in [None, Some(3)] {
            let mut coordinator = JointPull::new(2);
            coordinator.bound_at = Some(5);
            let calls = coordinator.calls.clone();
            let exec = executive(config(threads, 20), modules(coordinator, sleep));
            let mut sink = CaptureSink::new();
            let outcome = exec.execute(&mut sink);
            assert_stopped_by_bound_at_tick_5(&outcome, &sink, &calls, "test_joint", threads);
        }
    }
}

#[test]
fn a_bad_joint_command_stops_the_run_naming_the_coordinator() {
    for threads in BOTH {
        let mut coordinator = JointPull::new(2);
        coordinator.fault = Some((4, Fault::NaN));
        let exec = executive(config(threads, 20), modules(coordinator, None));
        match exec.run(&mut CaptureSink::new()).unwrap_err() {
            ExecError::NonFinite { id, tick, field } => {
                assert_eq!((id.as_str(), tick, field), ("coordinator", 4, "qd"));
            }
            other => panic!("{threads:?}: {other:?}"),
        }
        let mut coordinator = JointPull::new(2);
        coordinator.fault = Some((2, Fault::WrongDof));
        let exec = executive(config(threads, 20), modules(coordinator, None));
        match exec.run(&mut CaptureSink::new()).unwrap_err() {
            ExecError::Shape {
                id,
                tick,
                field,
                expected,
                got,
            } => {
                assert_eq!(
                    (id.as_str(), tick, field, expected, got),
                    ("coordinator", 2, "qd", 5, 6)
                );
            }
            other => panic!("{threads:?}: {other:?}"),
        }
    }
}

#[test]
fn joint_coordinated_arms_and_coordinators_are_checked() {
    let config_error = |modules: JointCooperativeModules| {
        let mut g = GraphBuilder::new();
        match modules.add_to(&mut g) {
            Err(ExecError::Config { field, reason }) => (field, reason),
            other => panic!("{other:?}"),
        }
    };
    let (field, reason) = config_error(JointCooperativeModules::new(
        Box::new(JointPull::new(3)),
        vec![
            joint_arm("a", 3, 1.0, ArmSpec::default()),
            joint_arm("b", 3, 1.0, ArmSpec::default()),
        ],
    ));
    assert_eq!(field, "coordinator");
    assert_eq!(
        reason,
        "the `test_joint` coordinator is built for 3 arms, but the run has 2 (`a`, `b`)"
    );
    assert_cooperative_arms_checked(|coordinator_arms, arms| {
        config_error(JointCooperativeModules::new(
            Box::new(JointPull::new(coordinator_arms)),
            arms.iter()
                .map(|&(id, dof)| joint_arm(id, dof, 1.0, ArmSpec::default()))
                .collect(),
        ))
    });
    let e = JointCoordinatorNode::new(Box::new(JointPull::new(1)), vec![]).unwrap_err();
    assert!(e.to_string().contains("(none)"), "{e}");
}

/// Three arms (7, 7 and 30 joints), the coordinator and the sink: allocation-free per cycle.
fn run_allocation_probe(
    config: ExecConfig,
    sleep: Option<u64>,
    sink: &mut dyn CycleSink,
) -> RunReport {
    let spec = |s: u64| ArmSpec {
        plant: Behaviour {
            sleep_seed: sleep.map(|x| x * 100 + s),
            ..Behaviour::default()
        },
        ..ArmSpec::default()
    };
    let arms = PROBE_ARMS
        .into_iter()
        .enumerate()
        .map(|(i, (id, dof))| joint_arm(id, dof, 1.0, spec(i as u64)))
        .collect();
    executive(
        with_alloc_probe(config),
        JointCooperativeModules::new(Box::new(JointPull::new(3)), arms),
    )
    .run(sink)
    .unwrap()
}

#[test]
fn joint_coordinated_graph_allocates_nothing_per_cycle_in_both_drivers() {
    // driver + 3 arms x 2 nodes + the coordinator + sink
    assert_cooperative_graph_allocates_nothing(run_allocation_probe, 9);
}

//! The cooperative graph (`Executive::cooperative`): one coordinator (`rst_core::Coordinator`)
//! commands every arm in place of their command sources. It runs bit-identically in both
//! drivers, the sink gets the coordinator's object command (task tap `object`) with every
//! cycle, a `ModuleError::BoundExceeded` of the coordinator stops the run in both drivers and
//! stays that variant in the `ExecError`, and wrong coordinators and task taps are refused.
#![allow(clippy::unwrap_used)] // test helpers outside #[test] fns

use crate::common;

use common::*;
use rst_core::{CommandStatus, TaskCommand};
use rst_exec::{
    CaptureSink, CooperativeModules, CoordinatorNode, ExecError, Executive, GraphBuilder,
    GraphError, PortRef, Role, TaskTap, Threads, OBJECT_COMMAND, OBJECT_TAP,
};
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};

/// Arms `left` (7 joints) and `right` (5 joints) commanded by `coordinator`.
fn cooperative(coordinator: PullCoordinator, sleep: Option<u64>) -> CooperativeModules {
    let spec = |seed: u64| {
        let b = |s: u64| Behaviour {
            sleep_seed: sleep.map(|x| x * 10 + seed + s),
            ..Behaviour::default()
        };
        ArmSpec {
            resolver: b(0),
            plant: b(1),
            ..ArmSpec::default()
        }
    };
    CooperativeModules::new(
        Box::new(coordinator),
        vec![
            coordinated_arm("left", 7, 1.0, spec(0)),
            coordinated_arm("right", 5, -2.0, spec(5)),
        ],
    )
}

fn run(threads: Threads, sleep: Option<u64>) -> CaptureSink {
    let exec = Executive::cooperative(
        config(threads, 40),
        cooperative(PullCoordinator::new(2), sleep),
    )
    .unwrap();
    run_captured(exec, 40)
}

#[test]
fn a_cooperative_graph_runs_bit_identically_in_both_drivers() {
    let single = assert_bit_identical_in_both_drivers(run);
    // each arm's command depends on the other arm's POR
    let first = &single.cycles[1].1;
    assert!(first[0].command.twist_por_in_base.norm() > 1e-6);
    assert_ne!(
        first[0].command.twist_por_in_base,
        first[1].command.twist_por_in_base
    );
    assert!(first
        .iter()
        .all(|c| c.command.status == CommandStatus::Cruise));
}

#[test]
fn the_cooperative_graph_has_its_nodes_taps_and_report() {
    let exec = Executive::cooperative(
        config(Threads::Single, 5),
        cooperative(PullCoordinator::new(2), None),
    )
    .unwrap();
    assert_eq!(
        exec.graph().node_ids(),
        [
            "left/kinematics",
            "right/kinematics",
            "coordinator",
            "left/resolver",
            "left/plant",
            "right/resolver",
            "right/plant",
        ]
    );
    let info = exec.info();
    assert_eq!(info.tasks, [OBJECT_TAP]);
    let tap = exec.graph().tasks().next().unwrap();
    assert_eq!(tap.port, PortRef::new("coordinator", OBJECT_COMMAND));
    let arm = exec.graph().arms().next().unwrap();
    assert_eq!(arm.command, PortRef::new("coordinator", "left_command"));
    assert_eq!(arm.kinds, ["test_pull", "mock_resolver", "mock_plant"]);
    assert_eq!(info.arms[1].command_kind, "test_pull");

    let report = exec.run(&mut CaptureSink::new()).unwrap();
    assert_eq!(
        report.arms[0].kinds,
        ["test_pull", "mock_resolver", "mock_plant"]
    );
    assert_coordinator_timing(&report, "test_pull", 5);
    let text = report.timing.to_string();
    assert!(
        text.lines().any(|l| l.starts_with("coordinator ")),
        "{text}"
    );
    assert!(!text.contains("/coordinator"), "{text}");
}

#[test]
fn the_sink_gets_the_object_command_of_every_cycle() {
    for threads in BOTH {
        let log = Arc::new(Mutex::new(Vec::new()));
        let mut coordinator = PullCoordinator::new(2);
        coordinator.log = Some(log.clone());
        let exec =
            Executive::cooperative(config(threads, 30), cooperative(coordinator, None)).unwrap();
        let mut sink = CaptureSink::new();
        exec.run(&mut sink).unwrap();
        assert_eq!(sink.info.as_ref().unwrap().tasks, [OBJECT_TAP]);
        assert_eq!(sink.tasks.len(), sink.cycles.len());
        let log = log.lock().unwrap();
        assert_eq!(log.len(), 30);
        for (k, ((tick, arms), tasks)) in sink.cycles.iter().zip(&sink.tasks).enumerate() {
            assert_eq!(tick.index, k as u64);
            assert_eq!(tasks.len(), 1, "{threads:?} cycle {k}");
            let object = &tasks[0];
            // the coordinator's value of the same tick
            assert_eq!(log[k].0, k as u64);
            assert_eq!(object, &log[k].1, "{threads:?} cycle {k}");
            assert_eq!(object.goal_index, k as u32);
            // the mean of the arms' commands of that tick, as the coordinator computes it
            let mean =
                (arms[0].command.twist_por_in_base + arms[1].command.twist_por_in_base) / 2.0;
            assert_eq!(object.twist_por_in_base, mean, "{threads:?} cycle {k}");
        }
    }
}

#[test]
fn the_per_arm_graph_has_no_task_taps() {
    for threads in BOTH {
        let exec = Executive::new(
            config(threads, 4),
            vec![mock_arm("a", 3, 1.0, ArmSpec::default())],
        )
        .unwrap();
        assert!(exec.info().tasks.is_empty());
        let mut sink = CaptureSink::new();
        exec.run(&mut sink).unwrap();
        assert_eq!(sink.tasks, vec![Vec::<TaskCommand>::new(); 4]);
    }
}

#[test]
fn a_bound_exceeded_stops_the_run_in_both_drivers_as_that_error() {
    for threads in BOTH {
        for sleep in [None, Some(3)] {
            let mut coordinator = PullCoordinator::new(2);
            coordinator.bound_at = Some(5);
            let calls = coordinator.calls.clone();
            let exec = Executive::cooperative(config(threads, 20), cooperative(coordinator, sleep))
                .unwrap();
            let mut sink = CaptureSink::new();
            let outcome = exec.execute(&mut sink);
            let error =
                assert_stopped_by_bound_at_tick_5(&outcome, &sink, &calls, "test_pull", threads);
            assert_eq!(
                error.to_string(),
                "coordinator failed at tick 5: test_pull: arm 1 drifted beyond the grasp \
                 tolerance at tick 5"
            );
            assert_eq!(sink.report.as_ref(), Some(&outcome.report));
        }
    }
    // other errors are not module errors
    let e = ExecError::Cancelled { tick: 3 };
    assert!(e.module_error().is_none());
}

#[test]
fn a_coordinator_built_for_another_number_of_arms_is_refused() {
    let e = Executive::cooperative(
        config(Threads::Single, 5),
        cooperative(PullCoordinator::new(3), None),
    )
    .unwrap_err();
    assert!(
        matches!(&e, ExecError::Config { field, .. } if field == "coordinator"),
        "{e:?}"
    );
    insta::assert_snapshot!(e.to_string());

    // the node alone checks it too
    let e = CoordinatorNode::new(
        Box::new(PullCoordinator::new(1)),
        vec![("a".into(), 3), ("b".into(), 3)],
    )
    .unwrap_err();
    assert!(matches!(e, ExecError::Config { .. }), "{e:?}");
}

#[test]
fn cooperative_arms_are_checked_like_the_per_arm_graph() {
    assert_cooperative_arms_checked(|coordinator_arms, arms| {
        let modules = CooperativeModules::new(
            Box::new(PullCoordinator::new(coordinator_arms)),
            arms.iter()
                .map(|&(id, dof)| coordinated_arm(id, dof, 1.0, ArmSpec::default()))
                .collect(),
        );
        match Executive::cooperative(config(Threads::Single, 5), modules) {
            Err(ExecError::Config { field, reason }) => (field, reason),
            other => panic!("{other:?}"),
        }
    });
}

/// The cooperative graph plus `tap`, built.
fn with_task_tap(tap: TaskTap) -> GraphError {
    let mut g = GraphBuilder::new();
    cooperative(PullCoordinator::new(2), None)
        .add_to(&mut g)
        .unwrap();
    g.task_tap(tap);
    match g.build() {
        Err(e) => e,
        Ok(g) => panic!("expected a graph error, got {g:?}"),
    }
}

#[test]
fn bad_task_taps_are_refused() {
    let e = with_task_tap(TaskTap::new("extra", PortRef::new("coordinator", "nope")));
    assert!(matches!(e, GraphError::UnknownPort { .. }), "{e:?}");
    insta::assert_snapshot!("task_tap_unknown_port", e.to_string());

    let e = with_task_tap(TaskTap::new(
        "extra",
        PortRef::new("nobody", OBJECT_COMMAND),
    ));
    assert!(matches!(e, GraphError::UnknownNode { .. }), "{e:?}");

    let e = with_task_tap(TaskTap::new("extra", PortRef::new("left/plant", "state")));
    assert!(matches!(e, GraphError::BadTaskTap { .. }), "{e:?}");
    insta::assert_snapshot!("task_tap_wrong_type", e.to_string());

    let e = with_task_tap(TaskTap::new(
        OBJECT_TAP,
        PortRef::new("coordinator", "left_command"),
    ));
    assert!(matches!(e, GraphError::BadTaskTapId { .. }), "{e:?}");
    insta::assert_snapshot!("task_tap_duplicate_id", e.to_string());

    let e = with_task_tap(TaskTap::new(
        "right",
        PortRef::new("coordinator", "left_command"),
    ));
    assert_eq!(e.to_string(), "task tap `right`: an arm has this id");

    let e = with_task_tap(TaskTap::new(
        "a/b",
        PortRef::new("coordinator", "left_command"),
    ));
    assert!(matches!(e, GraphError::BadTaskTapId { .. }), "{e:?}");

    // a second tap of an output already tapped is fine: the sink gets both
    let mut g = GraphBuilder::new();
    cooperative(PullCoordinator::new(2), None)
        .add_to(&mut g)
        .unwrap();
    g.task_tap(TaskTap::new(
        "left_again",
        PortRef::new("coordinator", "left_command"),
    ));
    let exec = Executive::from_graph(config(Threads::PerStage, 6), g).unwrap();
    assert_eq!(exec.info().tasks, ["object", "left_again"]);
    let mut sink = CaptureSink::new();
    exec.run(&mut sink).unwrap();
    for ((_, arms), tasks) in sink.cycles.iter().zip(&sink.tasks) {
        assert_eq!(tasks[1], arms[0].command);
    }
}

/// The coordinator's ports, and its object command an optional output: a hand-made graph that
/// does not tap it is valid and runs.
#[test]
fn the_object_command_may_go_untapped() {
    let mut c = PullCoordinator::new(1);
    let calls = c.calls.clone();
    c.gain = 0.5;
    let coordinator = CoordinatorNode::new(Box::new(c), vec![("solo".into(), 4)]).unwrap();
    let ports = rst_exec::Node::ports(&coordinator);
    let names: Vec<_> = ports.inputs.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["solo_state", "solo_kinematics"]);
    let outputs: Vec<_> = ports
        .outputs
        .iter()
        .map(|p| (p.name.as_str(), p.optional))
        .collect();
    assert_eq!(outputs, [("solo_command", false), (OBJECT_COMMAND, true)]);

    let rst_exec::ArmModules {
        kinematics,
        resolver,
        plant,
        ..
    } = mock_arm("solo", 4, 1.0, ArmSpec::default());
    let p = PortRef::new;
    let info = |id: &str, role| rst_exec::NodeInfo {
        id: id.into(),
        arm: String::new(),
        role,
    };
    let mut g = GraphBuilder::new();
    g.node(
        info("kin", Role::Kinematics),
        Box::new(rst_exec::KinematicsNode {
            module: kinematics,
            dof: 4,
        }),
    )
    .node(
        info("res", Role::Resolver),
        Box::new(rst_exec::ResolverNode {
            module: resolver,
            dof: 4,
        }),
    )
    .node(
        info("plant", Role::Plant),
        Box::new(rst_exec::PlantNode {
            module: plant,
            dof: 4,
        }),
    )
    .node(info("coord", Role::Coordinator), Box::new(coordinator))
    .feedback(p("plant", "state"), p("kin", "state"))
    .feedback(p("plant", "state"), p("res", "state"))
    .feedback(p("plant", "state"), p("coord", "solo_state"))
    .edge(p("kin", "kinematics"), p("res", "kinematics"))
    .edge(p("kin", "kinematics"), p("coord", "solo_kinematics"))
    .edge(p("coord", "solo_command"), p("res", "task_command"))
    .edge(p("res", "joint_command"), p("plant", "joint_command"))
    .arm(rst_exec::ArmTap {
        id: "solo".into(),
        dof: 4,
        kinds: ["test_pull", "mock_resolver", "mock_plant"],
        state: p("plant", "state"),
        command: p("coord", "solo_command"),
        joint_command: p("res", "joint_command"),
    });
    let exec = Executive::from_graph(config(Threads::PerStage, 3), g).unwrap();
    assert!(exec.info().tasks.is_empty());
    let mut sink = CaptureSink::new();
    exec.run(&mut sink).unwrap();
    assert_eq!(calls.steps.load(Ordering::SeqCst), 3);
    assert!(sink.tasks.iter().all(Vec::is_empty));
}

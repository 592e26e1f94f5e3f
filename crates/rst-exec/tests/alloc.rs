//! The control cycle allocates nothing after start: every stage thread (and the driver) counts
//! its allocations between the end of its first tick and the end of its last one, with the
//! counting allocator of rst-testkit (per-thread counts), in both drivers, with and without a
//! recording sink, with random sleeps in the modules (so that every channel side blocks at
//! unpredictable moments), and in real-time pacing; and the same for the cooperative graph (a
//! coordinator of three arms, whose object command the sink gets as a task tap).
#![allow(clippy::unwrap_used)] // test helpers outside #[test] fns

use crate::common;

use common::*;
use rst_exec::{
    ArmModules, CooperativeModules, CycleSink, ExecConfig, Executive, NullSink, OverrunPolicy,
    Pacing, RunReport, Threads,
};

#[global_allocator]
static ALLOC: rst_testkit::alloc::CountingAllocator = rst_testkit::alloc::CountingAllocator;

fn arms(sleep: Option<u64>) -> Vec<ArmModules> {
    let b = |s: u64| Behaviour {
        sleep_seed: sleep.map(|x| x * 100 + s),
        ..Behaviour::default()
    };
    PROBE_ARMS
        .into_iter()
        .enumerate()
        .map(|(i, (id, dof))| {
            let i = i as u64 * 3;
            mock_arm(
                id,
                dof,
                1.0,
                ArmSpec {
                    source: b(i),
                    resolver: b(i + 1),
                    plant: b(i + 2),
                    ..ArmSpec::default()
                },
            )
        })
        .collect()
}

fn run(config: ExecConfig, sleep: Option<u64>, sink: &mut dyn CycleSink) -> RunReport {
    Executive::new(with_alloc_probe(config), arms(sleep))
        .unwrap()
        .run(sink)
        .unwrap()
}

#[test]
fn per_stage_driver_allocates_nothing_per_cycle() {
    for (sleep, ticks) in [(None, 400), (Some(1), 150), (Some(2), 150)] {
        let mut sink = HashSink::new();
        let report = run(ExecConfig::new(1000.0, ticks), sleep, &mut sink);
        assert_eq!(sink.cycles, ticks);
        // driver + 3 arms x 4 nodes (kinematics and three modules) + sink
        assert_no_allocations(&report, 14, ticks);
        let report = run(ExecConfig::new(1000.0, ticks), sleep, &mut NullSink);
        assert_no_allocations(&report, 13, ticks);
    }
}

#[test]
fn single_driver_allocates_nothing_per_cycle() {
    let mut config = ExecConfig::new(1000.0, 500);
    config.threads = Threads::Single;
    let mut sink = HashSink::new();
    let report = run(config.clone(), None, &mut sink);
    assert_no_allocations(&report, 1, 500);
    let report = run(config, None, &mut NullSink);
    assert_no_allocations(&report, 1, 500);
}

#[test]
fn realtime_pacing_allocates_nothing_per_cycle() {
    for threads in [Threads::PerStage, Threads::Single] {
        for policy in [OverrunPolicy::Skip, OverrunPolicy::Warn] {
            let mut config = ExecConfig::new(2000.0, 60);
            config.threads = threads;
            config.pacing = Pacing::Realtime { policy };
            let mut sink = HashSink::new();
            let report = run(config, Some(3), &mut sink);
            let stages = if threads == Threads::Single { 1 } else { 14 };
            assert_no_allocations(&report, stages, 60);
        }
    }
}

/// Three arms (7, 7 and 30 joints) commanded by one coordinator.
fn cooperative(sleep: Option<u64>) -> CooperativeModules {
    let b = |s: u64| Behaviour {
        sleep_seed: sleep.map(|x| x * 100 + s),
        ..Behaviour::default()
    };
    let arms = PROBE_ARMS
        .into_iter()
        .enumerate()
        .map(|(i, (id, dof))| {
            let i = i as u64 * 2;
            coordinated_arm(
                id,
                dof,
                1.0,
                ArmSpec {
                    resolver: b(i),
                    plant: b(i + 1),
                    ..ArmSpec::default()
                },
            )
        })
        .collect();
    CooperativeModules::new(Box::new(PullCoordinator::new(3)), arms)
}

fn run_cooperative(config: ExecConfig, sleep: Option<u64>, sink: &mut dyn CycleSink) -> RunReport {
    Executive::cooperative(with_alloc_probe(config), cooperative(sleep))
        .unwrap()
        .run(sink)
        .unwrap()
}

#[test]
fn cooperative_graph_allocates_nothing_per_cycle_in_both_drivers() {
    // driver + 3 arms x 3 nodes + the coordinator + sink
    assert_cooperative_graph_allocates_nothing(run_cooperative, 12);
}

/// The probe itself works: a module that allocates every step is caught.
#[test]
fn allocation_probe_sees_allocations() {
    let log: Log = Default::default();
    let spec = ArmSpec {
        resolver: Behaviour {
            log: Some(log),
            ..Behaviour::default()
        },
        ..ArmSpec::default()
    };
    for threads in [Threads::PerStage, Threads::Single] {
        let mut config = ExecConfig::new(100.0, 20);
        config.threads = threads;
        config.alloc_probe = Some(rst_testkit::alloc::allocations);
        let report = Executive::new(config, vec![mock_arm("a", 7, 1.0, spec.clone())])
            .unwrap()
            .run(&mut NullSink)
            .unwrap();
        let id = if threads == Threads::Single {
            "driver"
        } else {
            "a/resolver"
        };
        let s = report.allocations.iter().find(|s| s.stage == id).unwrap();
        assert!(s.allocations >= 19, "{s:?}");
    }
}

//! What one cycle of the real pipeline costs in kinematics and allocations (issue 12,
//! acceptance 3): the dual-arm scenario's modules (kinematics stage, goal-oriented source,
//! Whitney, the simulated arm) and `rst-sim`'s run sink, through the executive.
//!
//! - Forward kinematics runs twice per arm per cycle: the sensed state's once (the kinematics
//!   stage, for the command source and the resolver) and the actual state's once (the
//!   recorder's `/tf`, whose pose the run summary reuses; without a recorder the summary
//!   computes it itself, for the inter-arm error). Counted with rst-kinematics' per-thread FK
//!   counter on the single-threaded driver, where every node and the sink run on the test's
//!   thread; the difference of two run lengths removes the passes of start-up and finish.
//! - After the first tick, no stage allocates (the counting allocator), in both drivers.

// Test code (clippy's allow-unwrap-in-tests covers only #[test] functions).
#![allow(clippy::unwrap_used)]

use rst_core::Diagnostics;
use rst_exec::{ExecConfig, Executive, RunReport, Threads};
use rst_kinematics::fk_calls_on_this_thread;
use rst_record::testing::Discard;
use rst_record::McapRecorder;
use rst_scenario::Scenario;
use rst_sim::run::{self, RunSink, WriteSeek};
use rst_testkit::alloc::CountingAllocator;

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

/// `scenarios/dual_arm_cooperative.ron`: the same arms holding one object.
fn cooperative() -> Scenario {
    Scenario::load(rst_testkit::workspace_root().join("scenarios/dual_arm_cooperative.ron"))
        .unwrap()
}

/// `scenarios/dual_arm.ron` with its first `arms` arms.
fn scenario(arms: usize) -> Scenario {
    let path = rst_testkit::workspace_root().join("scenarios/dual_arm.ron");
    let mut s = Scenario::load(&path).unwrap();
    s.arms.truncate(arms);
    s.file.arms.truncate(arms);
    s
}

/// One run of `ticks` ticks (no early stop): its report and the FK passes it made on this
/// thread.
fn run(s: &Scenario, ticks: u64, record: bool, threads: Threads, probe: bool) -> (RunReport, u64) {
    let diagnostics = if record {
        Diagnostics::Exact
    } else {
        Diagnostics::Cheap
    };
    let graph = run::build_graph(s, diagnostics, None).unwrap();
    let mut config = ExecConfig::new(1.0 / s.dt_s, ticks);
    config.threads = threads;
    if probe {
        config.alloc_probe = Some(rst_testkit::alloc::allocations);
    }
    let exec = Executive::from_graph(config, graph).unwrap();
    let recorder = record.then(|| {
        let out: Box<dyn WriteSeek> = Box::new(Discard::new());
        McapRecorder::new(out, &run::recorder_setup(s), &run::recorder_options(s)).unwrap()
    });
    let mut sink = RunSink::new(s, recorder, None);
    let before = fk_calls_on_this_thread();
    let report = exec.run(&mut sink).unwrap();
    let passes = fk_calls_on_this_thread() - before;
    assert_eq!(report.ticks_run, ticks);
    (report, passes)
}

/// FK passes per cycle: the difference of a 60-tick and a 20-tick run over 40 ticks.
fn passes_per_cycle(arms: usize, record: bool) -> f64 {
    passes_per_cycle_of(&scenario(arms), record)
}

fn passes_per_cycle_of(s: &Scenario, record: bool) -> f64 {
    let s = s.clone();
    let (_, long) = run(&s, 60, record, Threads::Single, false);
    let (_, short) = run(&s, 20, record, Threads::Single, false);
    (long - short) as f64 / 40.0
}

#[test]
fn forward_kinematics_runs_twice_per_arm_per_cycle() {
    // recording: the sensed state in the kinematics stage, the actual state in the recorder
    assert_eq!(passes_per_cycle(2, true), 4.0);
    assert_eq!(passes_per_cycle(1, true), 2.0);
    // without a recorder: the summary's inter-arm error needs the actual poses of two arms
    assert_eq!(passes_per_cycle(2, false), 4.0);
    // and a single arm without a recorder needs only the sensed state's
    assert_eq!(passes_per_cycle(1, false), 1.0);
    // two arms holding an object: the coordinator reads the kinematics stages' poses (no FK of
    // its own); the recorder adds the sensed poses (for the sensed object pose and grasp error)
    assert_eq!(passes_per_cycle_of(&cooperative(), false), 4.0);
    assert_eq!(passes_per_cycle_of(&cooperative(), true), 6.0);
}

#[test]
fn the_cycle_allocates_nothing_after_start_in_both_drivers() {
    // Run 5, and the same arms holding one object (the coordinator's cycle); the recorder's
    // own cycle is tested in rst-record (its chunk buffers grow until the first chunk closes)
    for s in [scenario(2), cooperative()] {
        allocates_nothing(&s, false);
    }
}

fn allocates_nothing(s: &Scenario, record: bool) {
    let s = s.clone();
    for threads in [Threads::Single, Threads::PerStage] {
        let (report, _) = run(&s, 150, record, threads, true);
        assert!(
            !report.allocations.is_empty(),
            "{threads:?}: nothing measured"
        );
        for a in &report.allocations {
            assert!(a.ticks_measured >= 149, "{threads:?}: {a:?}");
            assert_eq!(a.allocations, 0, "{threads:?}: stage {} allocated", a.stage);
        }
    }
}

//! Failure handling: a module error, a panic, a non-finite output, a wrong-sized output, a
//! failing or panicking sink, cancellation, failing start and stop. Every case must stop every
//! stage (a deadlock would hang the test), call the sink's `finish` exactly once with a report
//! that says what happened, stop every started module, and return the right error.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test helpers outside #[test] fns

use crate::common;

use common::*;
use rst_exec::{
    ArmModules, CaptureSink, EndReason, ExecError, Executive, NullSink, RunReport, SinkPhase,
    Threads,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

const BOTH: [Threads; 2] = [Threads::PerStage, Threads::Single];

/// Two arms `a` and `b`; `b`'s modules get the given behaviours. Returns the arms and every
/// module's counters.
fn arms_with_b(b: ArmSpec, sleep: Option<u64>) -> (Vec<ArmModules>, Vec<Arc<Calls>>) {
    let mut a = ArmSpec::default();
    let mut b = b;
    if let Some(seed) = sleep {
        a.source.sleep_seed = Some(seed);
        a.plant.sleep_seed = Some(seed + 1);
        b.resolver.sleep_seed = Some(seed + 2);
        b.plant.sleep_seed = Some(seed + 3);
    }
    let calls = [&a, &b]
        .iter()
        .flat_map(|s| {
            [
                s.source.calls.clone(),
                s.resolver.calls.clone(),
                s.plant.calls.clone(),
            ]
        })
        .collect();
    (
        vec![mock_arm("a", 7, 1.0, a), mock_arm("b", 5, -1.0, b)],
        calls,
    )
}

struct Failed {
    error: ExecError,
    report: RunReport,
    sink_cycles: u64,
    calls: Vec<Arc<Calls>>,
}

/// Run arms `a` and `b` with a failing sink (that never fails unless told) and expect an error.
fn run_failing(threads: Threads, b: ArmSpec, sink: FailingSink, sleep: Option<u64>) -> Failed {
    let (arms, calls) = arms_with_b(b, sleep);
    let mut sink = sink;
    let finished = sink.finished.clone();
    let last_report = sink.last_report.clone();
    let outcome = Executive::new(config(threads, 40), arms)
        .unwrap()
        .execute(&mut sink);
    let error = outcome.error.expect("the run must fail");
    assert_eq!(finished.load(Ordering::SeqCst), 1, "finish called once");
    let finish_report = last_report.lock().unwrap().clone().unwrap();
    assert_eq!(
        finish_report.deterministic_part(),
        outcome.report.deterministic_part()
    );
    for c in &calls {
        let (starts, stops, _) = c.get();
        assert_eq!(starts, stops, "every started module is stopped");
    }
    Failed {
        error,
        report: outcome.report,
        sink_cycles: sink.cycles,
        calls,
    }
}

fn spec_with(role: usize, fault: Fault, tick: u64) -> ArmSpec {
    let mut s = ArmSpec::default();
    let b = Behaviour {
        fault: Some((tick, fault)),
        ..Default::default()
    };
    match role {
        0 => s.source = b,
        1 => s.resolver = b,
        _ => s.plant = b,
    }
    s
}

const IDS: [&str; 3] = ["b/command", "b/resolver", "b/plant"];

/// Checks common to a module failure at tick `k`: ticks `0..k` complete and recorded, the
/// report says failed, no final state.
fn assert_stopped_at(f: &Failed, k: u64) {
    assert_eq!(f.report.ticks_run, k);
    assert_eq!(
        f.sink_cycles, k,
        "every complete cycle was recorded: {:?}",
        f.error
    );
    assert!(
        matches!(&f.report.end, EndReason::Failed { message } if message == &f.error.to_string()),
        "{:?}",
        f.report.end
    );
    assert!(f.report.arms.iter().all(|a| a.final_state.is_none()));
}

#[test]
fn module_error_stops_the_run_with_its_id_and_tick() {
    for threads in BOTH {
        for role in 0..3 {
            let f = run_failing(
                threads,
                spec_with(role, Fault::Error, 7),
                FailingSink::new(None),
                None,
            );
            match &f.error {
                ExecError::Module { id, tick, source } => {
                    assert_eq!((id.as_str(), *tick), (IDS[role], 7), "{threads:?}");
                    assert!(source.to_string().contains("injected failure at tick 7"));
                }
                e => panic!("{threads:?} role {role}: wrong error {e:?}"),
            }
            assert_stopped_at(&f, 7);
            // the failing module stepped 8 times (ticks 0..=7); later modules of arm b ran 7
            for later in role + 1..3 {
                assert_eq!(f.calls[3 + later].get().2, 7);
            }
        }
    }
}

#[test]
fn module_panic_is_caught_and_reported() {
    for threads in BOTH {
        for role in 0..3 {
            let f = run_failing(
                threads,
                spec_with(role, Fault::Panic, 3),
                FailingSink::new(None),
                None,
            );
            match &f.error {
                ExecError::Panic { id, tick, message } => {
                    assert_eq!((id.as_str(), *tick), (IDS[role], 3));
                    assert!(message.contains("injected panic"), "{message}");
                }
                e => panic!("wrong error {e:?}"),
            }
            assert_stopped_at(&f, 3);
        }
    }
}

#[test]
fn non_finite_output_names_module_tick_and_field() {
    let fields = ["twist_por_in_base", "qd", "sensed.q"];
    for threads in BOTH {
        for role in 0..3 {
            let f = run_failing(
                threads,
                spec_with(role, Fault::NaN, 11),
                FailingSink::new(None),
                None,
            );
            match &f.error {
                ExecError::NonFinite { id, tick, field } => {
                    assert_eq!((id.as_str(), *tick, *field), (IDS[role], 11, fields[role]));
                }
                e => panic!("wrong error {e:?}"),
            }
            assert_stopped_at(&f, 11);
        }
    }
}

#[test]
fn wrong_sized_output_is_a_shape_error() {
    for threads in BOTH {
        for (role, field, got) in [(1, "qd", 6), (2, "actual.qd", 7)] {
            let f = run_failing(
                threads,
                spec_with(role, Fault::WrongDof, 2),
                FailingSink::new(None),
                None,
            );
            match &f.error {
                ExecError::Shape {
                    id,
                    tick,
                    field: fd,
                    expected,
                    got: g,
                } => {
                    assert_eq!((id.as_str(), *tick, *fd), (IDS[role], 2, field));
                    assert_eq!((*expected, *g), (5, got));
                }
                e => panic!("wrong error {e:?}"),
            }
            assert_stopped_at(&f, 2);
        }
    }
}

#[test]
fn failing_sink_stops_the_run_and_is_still_finished() {
    for threads in BOTH {
        let f = run_failing(threads, ArmSpec::default(), FailingSink::new(Some(5)), None);
        match &f.error {
            ExecError::Sink {
                phase: SinkPhase::Cycle,
                tick: 5,
                source,
            } => assert!(source.to_string().contains("disk full")),
            e => panic!("wrong error {e:?}"),
        }
        assert_stopped_at(&f, 5);
    }
}

#[test]
fn panicking_sink_is_caught() {
    for threads in BOTH {
        let mut sink = FailingSink::new(Some(4));
        sink.panic = true;
        let f = run_failing(threads, ArmSpec::default(), sink, None);
        assert!(
            matches!(&f.error, ExecError::Panic { id, tick: 4, .. } if id == "sink"),
            "{:?}",
            f.error
        );
        assert_stopped_at(&f, 4);
    }
}

#[test]
fn sink_finish_failure_is_reported_after_a_good_run() {
    for threads in BOTH {
        let mut sink = FailingSink::new(None);
        sink.fail_finish = true;
        let f = run_failing(threads, ArmSpec::default(), sink, None);
        assert!(
            matches!(
                &f.error,
                ExecError::Sink {
                    phase: SinkPhase::Finish,
                    tick: 40,
                    ..
                }
            ),
            "{:?}",
            f.error
        );
        // the run itself completed: the report given to finish said so
        assert_eq!(f.report.ticks_run, 40);
        assert_eq!(f.report.end, EndReason::TicksDone);
        assert_eq!(f.sink_cycles, 40);
    }
}

/// A flag set before the run: nothing runs; a flag set during the run (by the sink after ten
/// cycles): the run stops before a later tick, every tick that ran is recorded, and the report
/// has the final states.
#[test]
fn cancel_flag_stops_the_run_cleanly() {
    for threads in BOTH {
        let flag = Arc::new(AtomicBool::new(true));
        let (arms, calls) = arms_with_b(ArmSpec::default(), None);
        let mut sink = CaptureSink::new();
        let outcome = Executive::new(config(threads, 40), arms)
            .unwrap()
            .with_cancel_flag(flag)
            .execute(&mut sink);
        assert!(matches!(
            outcome.error,
            Some(ExecError::Cancelled { tick: 0 })
        ));
        assert_eq!(outcome.report.end, EndReason::Cancelled);
        assert_eq!(sink.finish_calls, 1);
        assert!(sink.cycles.is_empty());
        for c in &calls {
            assert_eq!(c.get(), (1, 1, 0));
        }

        let (arms, calls) = arms_with_b(ArmSpec::default(), None);
        let exec = Executive::new(config(threads, 400), arms).unwrap();
        let mut sink = CancellingSink {
            after: 10,
            flag: exec.cancel_flag(),
            cycles: 0,
            finished: 0,
            report: None,
        };
        let outcome = exec.execute(&mut sink);
        let Some(ExecError::Cancelled { tick }) = outcome.error else {
            panic!("{threads:?}: {:?}", outcome.error);
        };
        match threads {
            Threads::Single => assert_eq!(tick, 10),
            // the sink runs behind the modules by up to two ticks
            _ => assert!((10..=13).contains(&tick), "cancelled at {tick}"),
        }
        assert_eq!(outcome.report.ticks_run, tick);
        assert_eq!(sink.cycles, tick, "every tick that ran was recorded");
        assert_eq!(sink.finished, 1);
        assert_eq!(sink.report.unwrap().end, EndReason::Cancelled);
        assert!(outcome.report.arms.iter().all(|a| a.final_state.is_some()));
        for c in &calls {
            let (starts, stops, steps) = c.get();
            assert_eq!((starts, stops, steps), (1, 1, tick));
        }
    }
}

/// A module whose `start` fails: nothing steps, the modules started so far (including the
/// failing one) are stopped, the sink is finished.
#[test]
fn failing_start_aborts_before_tick_zero() {
    for threads in BOTH {
        let mut b = ArmSpec::default();
        b.resolver.start_fails = true;
        let f = run_failing(threads, b, FailingSink::new(None), None);
        assert!(
            matches!(&f.error, ExecError::Module { id, tick: 0, .. } if id == "b/resolver"),
            "{:?}",
            f.error
        );
        assert_eq!(f.report.ticks_run, 0);
        assert_eq!(f.sink_cycles, 0);
        let started: Vec<u64> = f.calls.iter().map(|c| c.get().0).collect();
        assert_eq!(started, vec![1, 1, 1, 1, 1, 0]);
        assert!(f.calls.iter().all(|c| c.get().2 == 0));
    }
}

/// A failing `stop` after a good run is reported, with the ticks run; the other modules are
/// stopped anyway.
#[test]
fn failing_stop_is_reported() {
    for threads in BOTH {
        let mut b = ArmSpec::default();
        b.source.stop_fails = true;
        let (arms, calls) = arms_with_b(b, None);
        let err = Executive::new(config(threads, 12), arms)
            .unwrap()
            .run(&mut NullSink)
            .unwrap_err();
        assert!(
            matches!(&err, ExecError::Module { id, tick: 12, .. } if id == "b/command"),
            "{err:?}"
        );
        assert!(calls.iter().all(|c| c.get().1 == 1));
    }
}

/// Several modules failing in the same tick: the error reported is the first in arm order,
/// then role order, whatever the thread timing (random sleeps), and the recorded cycles are the
/// same every time.
#[test]
fn simultaneous_failures_are_reported_deterministically() {
    let run = |threads: Threads, seed: Option<u64>| {
        let mut arms = Vec::new();
        let mut a = ArmSpec::default();
        a.plant.fault = Some((6, Fault::Error));
        let mut b = ArmSpec::default();
        b.source.fault = Some((6, Fault::Panic));
        let mut c = ArmSpec::default();
        c.resolver.fault = Some((6, Fault::NaN));
        for (i, (id, mut s)) in [("a", a), ("b", b), ("c", c)].into_iter().enumerate() {
            if let Some(seed) = seed {
                s.source.sleep_seed = Some(seed * 10 + i as u64);
                s.resolver.sleep_seed = Some(seed * 10 + i as u64 + 3);
            }
            arms.push(mock_arm(id, 4, 1.0, s));
        }
        let mut c = config(threads, 40);
        c.threads = threads;
        let mut sink = CaptureSink::new();
        let outcome = Executive::new(c, arms).unwrap().execute(&mut sink);
        (
            outcome.error.unwrap(),
            cycle_bits(&sink.cycles),
            outcome.report,
        )
    };
    let (e0, bits0, r0) = run(Threads::Single, None);
    assert!(
        matches!(&e0, ExecError::Module { id, tick: 6, .. } if id == "a/plant"),
        "{e0:?}"
    );
    assert_eq!(r0.ticks_run, 6);
    for seed in [None, Some(1), Some(2), Some(3)] {
        let (e, bits, r) = run(Threads::PerStage, seed);
        assert_eq!(e.to_string(), e0.to_string(), "seed {seed:?}");
        assert!(bits == bits0);
        assert_eq!(r.deterministic_part(), r0.deterministic_part());
    }
}

/// A failure with random sleeps in the modules still records exactly the cycles before it.
#[test]
fn failure_under_random_timing_records_the_same_prefix() {
    for seed in [5u64, 6] {
        let f = run_failing(
            Threads::PerStage,
            spec_with(1, Fault::Error, 9),
            FailingSink::new(None),
            Some(seed),
        );
        assert!(matches!(f.error, ExecError::Module { tick: 9, .. }));
        assert_stopped_at(&f, 9);
    }
}

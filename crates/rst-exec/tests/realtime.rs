//! Real-time pacing: cycles never start before their deadline, timing is reported, overrun
//! policies act as documented, and pacing never changes a computed value. No assertion on a
//! measured duration beyond what the schedule guarantees (lower bounds) and counts.
#![allow(clippy::unwrap_used)] // test helpers outside #[test] fns

mod common;

use common::*;
use rst_exec::{
    ArmModules, CaptureSink, EndReason, ExecConfig, ExecError, Executive, OverrunPolicy, Pacing,
    Threads,
};
use std::time::Duration;

const BOTH: [Threads; 2] = [Threads::PerStage, Threads::Single];

fn arms(slow_tick: Option<(u64, Duration)>) -> Vec<ArmModules> {
    let mut a = ArmSpec::default();
    a.plant.sleep_at = slow_tick;
    vec![
        mock_arm("a", 7, 1.0, a),
        mock_arm("b", 7, -1.0, ArmSpec::default()),
    ]
}

fn config(threads: Threads, rate_hz: f64, ticks: u64, pacing: Pacing) -> ExecConfig {
    let mut c = ExecConfig::new(rate_hz, ticks);
    c.threads = threads;
    c.pacing = pacing;
    c
}

fn reference(rate_hz: f64, ticks: u64) -> Vec<u64> {
    let mut sink = CaptureSink::new();
    Executive::new(
        config(Threads::Single, rate_hz, ticks, Pacing::AsFastAsPossible),
        arms(None),
    )
    .unwrap()
    .run(&mut sink)
    .unwrap();
    cycle_bits(&sink.cycles)
}

/// At a high rate, a real-time run reports one cycle time and one start-jitter sample per
/// tick and per-module times, takes at least `(ticks - 1)` periods of wall time (no cycle
/// starts before its deadline), and computes exactly what an unpaced run computes.
#[test]
fn realtime_run_reports_timing_and_keeps_results() {
    let ticks = 40;
    for threads in BOTH {
        let mut sink = CaptureSink::new();
        let pacing = Pacing::Realtime {
            policy: OverrunPolicy::Warn,
        };
        let report = Executive::new(config(threads, 1000.0, ticks, pacing), arms(None))
            .unwrap()
            .run(&mut sink)
            .unwrap();
        let t = &report.timing;
        assert_eq!(report.ticks_run, ticks);
        assert_eq!(t.cycle.count, ticks);
        assert_eq!(t.start_jitter.unwrap().count, ticks);
        // cycle 0 defines the schedule (its release is t0): its start jitter is exactly zero
        let jitter = t.start_jitter.unwrap();
        assert_eq!(jitter.min_s, 0.0);
        // two arms of four nodes (the kinematics stage and three modules)
        assert_eq!(t.modules.len(), 8);
        assert!(t.modules.iter().all(|m| m.step.count == ticks));
        assert!(t.wall_s >= (ticks - 1) as f64 * 1e-3, "wall {}", t.wall_s);
        // a cycle overruns when its start jitter plus its execution exceed one period: overruns
        // are only counted when some cycle can have done so
        let period_s = 1e-3;
        assert!(
            t.overruns == 0 || jitter.max_s + t.cycle.max_s > period_s,
            "{} overruns with start jitter <= {} s and cycles <= {} s",
            t.overruns,
            jitter.max_s,
            t.cycle.max_s
        );
        assert_eq!(t.skipped_periods, 0);
        assert!(
            cycle_bits(&sink.cycles) == reference(1000.0, ticks),
            "{threads:?}"
        );
    }
}

/// A cycle that takes three periods: `Warn` counts the overrun and catches up (no skipped
/// period), `Skip` drops at least two deadlines; both leave every value as in an unpaced run.
#[test]
fn overrun_policies_count_and_never_change_results() {
    let ticks = 12;
    let slow = Some((3, Duration::from_millis(30)));
    for threads in BOTH {
        for policy in [OverrunPolicy::Warn, OverrunPolicy::Skip] {
            let mut sink = CaptureSink::new();
            let pacing = Pacing::Realtime { policy };
            let report = Executive::new(config(threads, 100.0, ticks, pacing), arms(slow))
                .unwrap()
                .run(&mut sink)
                .unwrap();
            let t = &report.timing;
            assert!(t.overruns >= 1, "{threads:?} {policy:?}");
            assert!(t.cycle.max_s >= 0.030);
            match policy {
                OverrunPolicy::Warn => assert_eq!(t.skipped_periods, 0),
                _ => assert!(t.skipped_periods >= 2, "{}", t.skipped_periods),
            }
            assert_eq!(report.end, EndReason::TicksDone);
            assert!(cycle_bits(&sink.cycles) == reference(100.0, ticks));
        }
    }
}

/// `Abort` ends the run with `Overrun` at the late cycle (or an earlier one, should the
/// machine be that slow); the late cycle itself is complete and recorded, and `finish` is
/// called.
#[test]
fn abort_policy_stops_at_the_late_cycle() {
    for threads in BOTH {
        let mut sink = CaptureSink::new();
        let pacing = Pacing::Realtime {
            policy: OverrunPolicy::Abort,
        };
        let slow = Some((3, Duration::from_millis(30)));
        let outcome = Executive::new(config(threads, 100.0, 12, pacing), arms(slow))
            .unwrap()
            .execute(&mut sink);
        let Some(ExecError::Overrun {
            tick,
            exec_s,
            period_s,
        }) = outcome.error
        else {
            panic!("{threads:?}: {:?}", outcome.error);
        };
        assert!(tick <= 3);
        assert!(exec_s > period_s);
        assert_eq!(outcome.report.end, EndReason::Overrun);
        assert_eq!(outcome.report.ticks_run, tick + 1);
        assert_eq!(sink.cycles.len() as u64, tick + 1);
        assert_eq!(sink.finish_calls, 1);
        assert_eq!(outcome.report.timing.overruns, 1);
    }
}

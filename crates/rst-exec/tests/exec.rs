//! Behaviour of the executive with mock modules: feedback timing, multi-arm lockstep, stop
//! conditions, lifecycle, determinism (repeated runs, random sleeps, both drivers).
#![allow(clippy::unwrap_used)] // test helpers outside #[test] fns

use crate::common;

use common::*;
use rst_core::{CommandStatus, Tick};
use rst_exec::{
    CaptureSink, EndReason, ExecConfig, ExecError, Executive, NullSink, Role, RunReport, Threads,
};
use std::sync::{Arc, Mutex};

const BOTH: [Threads; 2] = [Threads::PerStage, Threads::Single];

fn config(threads: Threads, ticks: u64) -> ExecConfig {
    let mut c = ExecConfig::new(50.0, ticks);
    c.threads = threads;
    c
}

fn capture(config: ExecConfig, arms: Vec<rst_exec::ArmModules>) -> (CaptureSink, RunReport) {
    let mut sink = CaptureSink::new();
    let report = Executive::new(config, arms)
        .unwrap()
        .run(&mut sink)
        .unwrap();
    (sink, report)
}

fn three_arms(sleep: Option<u64>) -> Vec<rst_exec::ArmModules> {
    let b = |salt: u64| Behaviour {
        sleep_seed: sleep.map(|s| s ^ salt),
        ..Behaviour::default()
    };
    [("left", 7, 1.0), ("right", 3, -2.0), ("third", 10, 0.5)]
        .iter()
        .enumerate()
        .map(|(i, (id, dof, off))| {
            let i = i as u64 * 3;
            mock_arm(
                id,
                *dof,
                *off,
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

/// The command source and the resolver at tick k see the plant output of tick k - 1 (the step
/// of tick k - 1 outputs the state at k); at tick 0 they see the plant's `initial()`. The
/// recorder's cycle k holds that same state.
#[test]
fn feedback_edges_carry_the_previous_ticks_plant_output() {
    for threads in BOTH {
        let logs: [Log; 3] = Default::default();
        let spec = ArmSpec {
            source: Behaviour {
                log: Some(logs[0].clone()),
                ..Default::default()
            },
            resolver: Behaviour {
                log: Some(logs[1].clone()),
                ..Default::default()
            },
            plant: Behaviour {
                out_log: Some(logs[2].clone()),
                ..Default::default()
            },
            ..Default::default()
        };
        let ticks = 20;
        let (sink, report) = capture(config(threads, ticks), vec![mock_arm("a", 7, 1.0, spec)]);
        let outputs = logs[2].lock().unwrap().clone();
        // initial (tag 0) then one output per step (tags 1..=ticks)
        assert_eq!(outputs.len() as u64, ticks + 1);
        for (i, (tag, _)) in outputs.iter().enumerate() {
            assert_eq!(*tag, i as u64);
        }
        for log in &logs[..2] {
            let seen = log.lock().unwrap().clone();
            assert_eq!(seen.len() as u64, ticks, "{threads:?}");
            for (k, q) in &seen {
                let expected = &outputs[*k as usize].1;
                assert_eq!(bits(q), bits(expected), "{threads:?} tick {k}");
            }
        }
        assert_eq!(sink.cycles.len() as u64, ticks);
        for (tick, arms) in &sink.cycles {
            let expected = &outputs[tick.index as usize].1;
            assert_eq!(bits(arms[0].sensed.q.as_slice()), bits(expected));
        }
        // the report's final state is the output of the last step (state at tick `ticks`)
        let last = report.arms[0].final_state.as_ref().unwrap();
        assert_eq!(
            bits(last.sensed.q.as_slice()),
            bits(&outputs[ticks as usize].1)
        );
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Cycles are handed to the sink in order with consecutive ticks and `t = k dt`.
#[test]
fn cycles_are_consecutive_ticks_with_sim_time() {
    for threads in BOTH {
        let (sink, report) = capture(config(threads, 13), three_arms(None));
        assert_eq!(report.ticks_run, 13);
        assert_eq!(report.end, EndReason::TicksDone);
        assert_eq!(sink.cycles.len(), 13);
        for (k, (tick, arms)) in sink.cycles.iter().enumerate() {
            assert_eq!(*tick, Tick::new(k as u64, 0.02));
            assert_eq!(arms.len(), 3);
            assert_eq!(arms[2].sensed.q.len(), 10);
        }
        let info = sink.info.unwrap();
        assert_eq!(info.arms.len(), 3);
        assert_eq!(info.arms[1].id, "right");
        assert_eq!(info.arms[1].dof, 3);
        assert_eq!(info.arms[1].resolver_kind, "mock_resolver");
        assert_eq!(sink.finish_calls, 1);
    }
}

/// Three arms run together give each arm exactly what it gives when run alone: arms only
/// interact through the lockstep, never through data.
#[test]
fn three_arms_together_match_each_arm_alone() {
    for threads in BOTH {
        let (together, _) = capture(config(threads, 30), three_arms(None));
        for a in 0..3 {
            let arm = three_arms(None).into_iter().nth(a).unwrap();
            let (alone, _) = capture(config(threads, 30), vec![arm]);
            let picked: Vec<_> = together
                .cycles
                .iter()
                .map(|(t, arms)| (*t, vec![arms[a].clone()]))
                .collect();
            assert!(cycle_bits(&picked) == cycle_bits(&alone.cycles), "arm {a}");
        }
    }
}

/// The thread-per-stage driver and the single-threaded driver produce bit-identical cycles
/// and the same deterministic report.
#[test]
fn both_drivers_give_bit_identical_cycles() {
    let (a, ra) = capture(config(Threads::PerStage, 60), three_arms(None));
    let (b, rb) = capture(config(Threads::Single, 60), three_arms(None));
    assert_eq!(a.cycles.len(), 60);
    assert!(cycle_bits(&a.cycles) == cycle_bits(&b.cycles));
    assert_eq!(ra.deterministic_part(), rb.deterministic_part());
}

/// The same scenario run twice gives bit-identical cycles, also when every module sleeps at
/// random (seeded differently in each run): results never depend on thread timing.
#[test]
fn repeated_runs_are_bit_identical_even_with_random_sleeps() {
    let (reference, r0) = capture(config(Threads::PerStage, 40), three_arms(None));
    let reference_bits = cycle_bits(&reference.cycles);
    for seed in [1u64, 2, 3] {
        let (run, r) = capture(config(Threads::PerStage, 40), three_arms(Some(seed)));
        assert!(cycle_bits(&run.cycles) == reference_bits, "seed {seed}");
        assert_eq!(r.deterministic_part(), r0.deterministic_part());
    }
    let (single, _) = capture(config(Threads::Single, 40), three_arms(Some(9)));
    assert!(cycle_bits(&single.cycles) == reference_bits);
}

/// With `stop_when_all_terminal`, the run ends after the first tick at which every arm has
/// arrived or stalled, and the report says which did what.
#[test]
fn run_stops_when_every_arm_is_terminal() {
    for threads in BOTH {
        let arms = vec![
            mock_arm(
                "a",
                7,
                1.0,
                ArmSpec {
                    terminal_at: Some(5),
                    ..Default::default()
                },
            ),
            mock_arm(
                "b",
                7,
                1.0,
                ArmSpec {
                    terminal_at: Some(9),
                    stall: true,
                    ..Default::default()
                },
            ),
        ];
        let mut c = config(threads, 100);
        c.stop_when_all_terminal = true;
        let (sink, report) = capture(c, arms);
        assert_eq!(report.end, EndReason::AllTerminal, "{threads:?}");
        assert_eq!(report.ticks_run, 10);
        assert_eq!(sink.cycles.len(), 10);
        assert_eq!(report.arms[0].status, CommandStatus::Arrived);
        assert_eq!(report.arms[0].first_terminal_tick, Some(5));
        assert_eq!(report.arms[1].status, CommandStatus::Stalled);
        assert_eq!(report.arms[1].first_terminal_tick, Some(9));
        assert_eq!(report.arrived(), vec!["a"]);
        assert_eq!(report.stalled(), vec!["b"]);
        assert!(report.end.is_success());
        approx_eq(report.sim_time_s(), 0.2);
    }
}

fn approx_eq(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
}

/// Without the stop condition a terminal arm keeps running to `max_ticks`; with it, a run
/// where one arm never arrives also runs to `max_ticks`.
#[test]
fn max_ticks_bounds_the_run() {
    for threads in BOTH {
        for stop in [false, true] {
            let arms = vec![
                mock_arm(
                    "a",
                    4,
                    1.0,
                    ArmSpec {
                        terminal_at: Some(2),
                        ..Default::default()
                    },
                ),
                mock_arm("b", 4, 1.0, ArmSpec::default()),
            ];
            let mut c = config(threads, 25);
            c.stop_when_all_terminal = stop;
            let (sink, report) = capture(c, arms);
            assert_eq!(report.ticks_run, 25);
            assert_eq!(sink.cycles.len(), 25);
            assert_eq!(report.end, EndReason::TicksDone);
            assert_eq!(report.arms[1].status, CommandStatus::Cruise);
            assert_eq!(report.arms[1].first_terminal_tick, None);
        }
    }
}

/// Every module is started once before tick 0, stepped once per tick and stopped once at the
/// end, in both drivers and with or without a recording sink.
#[test]
fn modules_are_started_stepped_and_stopped_once() {
    for threads in BOTH {
        for record in [false, true] {
            let spec = ArmSpec::default();
            let calls = [
                spec.source.calls.clone(),
                spec.resolver.calls.clone(),
                spec.plant.calls.clone(),
            ];
            let exec =
                Executive::new(config(threads, 17), vec![mock_arm("a", 7, 1.0, spec)]).unwrap();
            let report = if record {
                exec.run(&mut CaptureSink::new()).unwrap()
            } else {
                exec.run(&mut NullSink).unwrap()
            };
            assert_eq!(report.ticks_run, 17);
            for c in &calls {
                assert_eq!(c.get(), (1, 1, 17), "{threads:?} record {record}");
            }
            assert_eq!(report.timing.sink.is_some(), record);
        }
    }
}

/// A null sink still gets `finish`, and the report still tracks statuses.
#[test]
fn null_sink_run_reports_statuses() {
    for threads in BOTH {
        let arms = vec![mock_arm(
            "a",
            7,
            1.0,
            ArmSpec {
                terminal_at: Some(3),
                ..Default::default()
            },
        )];
        let mut c = config(threads, 50);
        c.stop_when_all_terminal = true;
        let report = Executive::new(c, arms).unwrap().run(&mut NullSink).unwrap();
        assert_eq!(report.ticks_run, 4);
        assert_eq!(report.arms[0].status, CommandStatus::Arrived);
        assert!(report.timing.sink.is_none());
    }
}

/// Timing covers every module of every arm, with one sample per tick; the table names them.
#[test]
fn timing_report_covers_every_module() {
    for threads in BOTH {
        let (_, report) = capture(config(threads, 9), three_arms(None));
        let t = &report.timing;
        // four nodes per arm: the kinematics stage, then the three modules
        assert_eq!(t.modules.len(), 12);
        for (i, m) in t.modules.iter().enumerate() {
            let expected = match i % 4 {
                0 => Role::Kinematics,
                r => Role::ALL[r - 1],
            };
            assert_eq!(m.role, expected);
            assert_eq!(m.step.count, 9);
            assert!(m.step.min_s <= m.step.mean_s && m.step.mean_s <= m.step.max_s);
            assert!(m.step.p99_s <= m.step.max_s);
        }
        assert_eq!(t.modules[4].arm, "right");
        assert_eq!(t.cycle.count, 9);
        assert_eq!(t.sink.unwrap().count, 9);
        assert!(t.wall_s > 0.0 && t.cycles_per_s > 0.0);
        assert_eq!(t.overruns, 0);
        assert!(t.start_jitter.is_none());
        let text = report.to_string();
        for needle in [
            "right/resolver",
            "third/plant",
            "mock_source",
            "cycle",
            "9 ticks",
        ] {
            assert!(text.contains(needle), "{needle} missing in\n{text}");
        }
    }
}

/// Invalid arm lists are rejected with the offending field.
#[test]
fn invalid_arms_are_config_errors() {
    let field =
        |arms: Vec<rst_exec::ArmModules>| match Executive::new(config(Threads::Single, 5), arms) {
            Err(ExecError::Config { field, .. }) => field,
            other => panic!("expected a config error, got {other:?}"),
        };
    assert_eq!(field(vec![]), "arms");
    assert_eq!(
        field(vec![
            mock_arm("x", 7, 1.0, ArmSpec::default()),
            mock_arm("x", 7, 1.0, ArmSpec::default())
        ]),
        "arms[1].id"
    );
    assert_eq!(
        field(vec![mock_arm("a/b", 7, 1.0, ArmSpec::default())]),
        "arms[0].id"
    );
    assert_eq!(
        field(vec![mock_arm("", 7, 1.0, ArmSpec::default())]),
        "arms[0].id"
    );
    assert_eq!(
        field(vec![mock_arm("z", 0, 1.0, ArmSpec::default())]),
        "arms[0].dof"
    );
}

/// The executive never reads module logs; this only checks that the log plumbing of the mocks
/// sees one entry per step, so the feedback test above is meaningful.
#[test]
fn mock_logs_record_every_step() {
    let log: Log = Arc::new(Mutex::new(Vec::new()));
    let spec = ArmSpec {
        resolver: Behaviour {
            log: Some(log.clone()),
            ..Default::default()
        },
        ..Default::default()
    };
    capture(
        config(Threads::Single, 6),
        vec![mock_arm("a", 2, 1.0, spec)],
    );
    let ticks: Vec<u64> = log.lock().unwrap().iter().map(|(k, _)| *k).collect();
    assert_eq!(ticks, vec![0, 1, 2, 3, 4, 5]);
}

/// With a timing stride, module calls and cycles are timed on every n-th tick only; the
/// results do not change.
#[test]
fn timing_stride_samples_ticks_without_changing_results() {
    for threads in BOTH {
        let mut c = config(threads, 21);
        c.timing_stride_ticks = 4;
        let (sampled, report) = capture(c, three_arms(None));
        let (full, _) = capture(config(threads, 21), three_arms(None));
        assert!(cycle_bits(&sampled.cycles) == cycle_bits(&full.cycles));
        // ticks 0, 4, 8, 12, 16, 20
        assert!(report.timing.modules.iter().all(|m| m.step.count == 6));
        assert_eq!(report.timing.cycle.count, 6);
        assert!(report.timing.wall_s > 0.0);
        assert!((report.timing.cycles_per_s * report.timing.wall_s - 21.0).abs() < 1e-6);
    }
    let mut c = config(Threads::Single, 5);
    c.timing_stride_ticks = 0;
    assert!(matches!(
        Executive::new(c, three_arms(None)),
        Err(ExecError::Config { field, .. }) if field == "timing_stride_ticks"
    ));
}

/// The progress counter ends at the number of ticks run.
#[test]
fn progress_counter_counts_completed_ticks() {
    for threads in BOTH {
        let counter = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let report = Executive::new(config(threads, 33), three_arms(None))
            .unwrap()
            .with_progress_counter(counter.clone())
            .run(&mut NullSink)
            .unwrap();
        assert_eq!(report.ticks_run, 33);
        assert_eq!(counter.load(std::sync::atomic::Ordering::Relaxed), 33);
    }
}

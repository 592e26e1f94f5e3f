//! Throughput of the whole run pipeline of `rst-sim` with the real modules: the executive over
//! the dual-arm scenario (scenarios/dual_arm.ron: two K-1607 arms, goal-oriented commands,
//! Whitney's resolver, the simulated arm) and over its first arm alone, at 1 kHz instead of
//! the scenario's 12.5 Hz, for a fixed number of ticks (no early stop).
//!
//! Variants, all `Threads::Single` unless named `per_stage`:
//! - `record`: the sink of `rst-sim` (summary statistics and the MCAP recorder, chunked and
//!   zstd-compressed as in a real run) writing into a counting sink that discards the bytes;
//! - `norecord`: the sink of `rst-sim --no-record` (statistics only);
//! - `nosink`: no sink at all (the executive and the modules alone).
//!
//! Criterion's "thrpt" is cycles (ticks) per second; at 1 kHz, cycles/s / 1000 is the factor
//! over real time. The time measured is one `Executive::execute` (module start, the tick loop,
//! stop, the sink's finish, i.e. closing the MCAP file); building the modules and the
//! recorder (which writes the header and metadata) is outside it. Before the benchmarks the
//! MCAP bytes per cycle are printed: the whole file over the ticks, and the marginal bytes of
//! a cycle (the difference of two run lengths).
//!
//! Run: `cargo bench -p rst-sim --bench exec` (add `-- --quick` or `--measurement-time 2` for
//! a short run).

// Bench code: failures are bugs of the bench setup.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rst_core::Diagnostics;
use rst_exec::{ExecConfig, Executive, NullSink, Threads};
use rst_record::testing::Discard;
use rst_record::McapRecorder;
use rst_scenario::Scenario;
use rst_sim::run::{self, RunSink, WriteSeek};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Control rate of the benchmark \[Hz\].
const RATE_HZ: f64 = 1000.0;
/// Ticks per run: 2 s of sim time at 1 kHz.
const TICKS: u64 = 2000;

/// scenarios/dual_arm.ron at 1 kHz, with its first `arms` arms.
fn scenario(arms: usize) -> Scenario {
    let path = rst_testkit::workspace_root().join("scenarios/dual_arm.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("rate_hz: 12.5,"),
        "dual_arm.ron changed its rate line"
    );
    let text = text.replace("rate_hz: 12.5,", "rate_hz: 1000.0,");
    let mut s = Scenario::from_str(&path, &text).unwrap();
    assert_eq!(s.dt_s, 1e-3);
    s.arms.truncate(arms);
    s.file.arms.truncate(arms);
    s
}

#[derive(Clone, Copy, PartialEq)]
enum Sink {
    Record,
    NoRecord,
    None,
}

/// One run of `ticks` ticks: the seconds `execute` took and the MCAP bytes written.
fn run_once(s: &Scenario, sink: Sink, threads: Threads, ticks: u64) -> (f64, u64) {
    // as `rst-sim` does: exact resolver diagnostics only when they are recorded
    let diagnostics = if sink == Sink::Record {
        Diagnostics::Exact
    } else {
        Diagnostics::Cheap
    };
    let arms = run::build_arms_with(s, diagnostics, None).unwrap();
    let mut config = ExecConfig::new(RATE_HZ, ticks);
    config.threads = threads;
    let exec = Executive::new(config, arms).unwrap();
    let discard = Discard::new();
    let written = discard.counter();
    let elapsed = match sink {
        Sink::None => {
            let t = Instant::now();
            exec.run(&mut NullSink).unwrap();
            t.elapsed()
        }
        Sink::Record | Sink::NoRecord => {
            let recorder = (sink == Sink::Record).then(|| {
                let out: Box<dyn WriteSeek> = Box::new(discard);
                McapRecorder::new(out, &run::recorder_setup(s), &run::recorder_options(s)).unwrap()
            });
            let mut rs = RunSink::new(s, recorder, Some(PathBuf::from("bench.mcap")));
            let t = Instant::now();
            exec.run(&mut rs).unwrap();
            let e = t.elapsed();
            assert_eq!(rs.summary.as_ref().unwrap().ticks, ticks);
            if sink == Sink::Record {
                assert_eq!(rs.record_report.as_ref().unwrap().ticks, ticks);
            }
            e
        }
    };
    (elapsed.as_secs_f64(), written.load(Ordering::Relaxed))
}

fn print_bytes_per_cycle(name: &str, s: &Scenario) {
    let (_, full) = run_once(s, Sink::Record, Threads::Single, TICKS);
    let (_, half) = run_once(s, Sink::Record, Threads::Single, TICKS / 2);
    println!(
        "{name}: MCAP {full} bytes for {TICKS} cycles: {:.0} bytes/cycle (file over cycles), \
         {:.0} bytes/cycle marginal",
        full as f64 / TICKS as f64,
        (full - half) as f64 / (TICKS - TICKS / 2) as f64
    );
}

fn bench_exec(c: &mut Criterion) {
    let scenarios = [
        ("single_arm_1khz", scenario(1)),
        ("dual_arm_1khz", scenario(2)),
    ];
    for (name, s) in &scenarios {
        print_bytes_per_cycle(name, s);
    }
    let mut group = c.benchmark_group("exec");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(3));
    group.warm_up_time(Duration::from_secs(1));
    group.throughput(Throughput::Elements(TICKS));
    for (name, s) in &scenarios {
        for (variant, sink, threads) in [
            ("record", Sink::Record, Threads::Single),
            ("norecord", Sink::NoRecord, Threads::Single),
            ("nosink", Sink::None, Threads::Single),
            ("record_per_stage", Sink::Record, Threads::PerStage),
        ] {
            group.bench_function(BenchmarkId::new(*name, variant), |b| {
                b.iter_custom(|iters| {
                    let secs: f64 = (0..iters)
                        .map(|_| run_once(s, sink, threads, TICKS).0)
                        .sum();
                    Duration::from_secs_f64(secs)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_exec);
criterion_main!(benches);

//! The executive over the real dual-arm scenario (scenarios/dual_arm.ron at 1 kHz: two K-1607
//! arms, goal-oriented commands, Whitney's resolver, the simulated arm) with the run sink of
//! `rst-sim` (summary statistics, and the MCAP recorder writing into a sink that discards the
//! bytes), single-threaded, for each recorder encoding and compression; the same pipeline as `rst-sim`'s bench
//! `exec/dual_arm_1khz/record` (which records with `rst-sim`'s options: JSON and zstd), here
//! with the options swapped.
//!
//! Ids `exec_options/dual_arm_1khz/<variant>`: `record_<encoding>_<compression>`, `norecord`
//! (statistics only) and `nosink`. The time of one iteration is one run of 2000 cycles (2 s of
//! sim time); criterion's throughput is cycles per second, so throughput / 1000 is the factor
//! over real time. Run: `cargo bench -p rst-bench --bench exec_options`.

// Bench code: failures are bugs of the bench setup.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rst_exec::{ExecConfig, Executive, NullSink, Threads};
use rst_record::testing::Discard;
use rst_record::{Compression, Encoding, McapRecorder, RecorderOptions};
use rst_scenario::Scenario;
use rst_sim::run::{self, RunSink, WriteSeek};
use std::time::{Duration, Instant};

const RATE_HZ: f64 = 1000.0;
const TICKS: u64 = 2000;

/// One run: seconds in `Executive::run`.
fn run_once(s: &Scenario, options: Option<&RecorderOptions>, sink: bool) -> f64 {
    let arms = run::build_arms(s).unwrap();
    let mut config = ExecConfig::new(RATE_HZ, TICKS);
    config.threads = Threads::Single;
    let exec = Executive::new(config, arms).unwrap();
    if !sink {
        let t = Instant::now();
        exec.run(&mut NullSink).unwrap();
        return t.elapsed().as_secs_f64();
    }
    let recorder = options.map(|o| {
        let out: Box<dyn WriteSeek> = Box::new(Discard::new());
        McapRecorder::new(out, &run::recorder_setup(s), o).unwrap()
    });
    let mut rs = RunSink::new(s, recorder, None);
    let t = Instant::now();
    exec.run(&mut rs).unwrap();
    let e = t.elapsed().as_secs_f64();
    assert_eq!(rs.summary.as_ref().unwrap().ticks, TICKS);
    e
}

fn bench(c: &mut Criterion) {
    let s = rst_bench::dual_arm_1khz();
    let base = run::recorder_options(&s);
    let mut variants: Vec<(String, Option<RecorderOptions>, bool)> = Vec::new();
    for (e, encoding) in [("json", Encoding::Json), ("protobuf", Encoding::Protobuf)] {
        for (z, compression) in [
            ("zstd", Compression::Zstd),
            ("lz4", Compression::Lz4),
            ("none", Compression::None),
        ] {
            let o = RecorderOptions {
                encoding,
                compression,
                ..base.clone()
            };
            variants.push((format!("record_{e}_{z}"), Some(o), true));
        }
    }
    variants.push(("norecord".into(), None, true));
    variants.push(("nosink".into(), None, false));

    let mut group = c.benchmark_group("exec_options");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(3));
    group.warm_up_time(Duration::from_secs(1));
    group.throughput(Throughput::Elements(TICKS));
    for (name, options, sink) in &variants {
        group.bench_function(BenchmarkId::new("dual_arm_1khz", name), |b| {
            b.iter_custom(|iters| {
                let secs: f64 = (0..iters)
                    .map(|_| run_once(&s, options.as_ref(), *sink))
                    .sum();
                Duration::from_secs_f64(secs)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! What recording a cycle costs with each encoding and compression of `rst-record`: one
//! `McapRecorder::record` call of two K-1607 arms at 1 kHz in sine motion (every topic, the
//! cycle's events and `/scene` when due), into a sink that discards the bytes. Before timing,
//! prints the MCAP bytes per cycle of 10 s of each variant.
//!
//! Ids `record/<encoding>_<compression>/dual_arm_1khz` for encoding `protobuf` (the default) or
//! `json`, compression `zstd` (the default), `lz4` or `none`. Run:
//! `cargo bench -p rst-bench --bench record`.

// Bench code: failures are bugs of the bench setup.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rst_core::{ArmCycle, Tick};
use rst_record::testing::{Discard, SineMotion};
use rst_record::{Compression, Encoding, McapRecorder, PlacedArm, RecorderOptions, RecorderSetup};
use std::hint::black_box;

const RATE_HZ: f64 = 1000.0;

fn setup() -> RecorderSetup {
    let model = rst_testkit::k1607();
    let arms = (0..2)
        .map(|i| PlacedArm {
            id: format!("arm{}", i + 1),
            model: model.clone(),
            world_from_base: nalgebra::Isometry3::translation(0.0, -0.3 * i as f64, 0.0),
        })
        .collect();
    RecorderSetup::new("bench", RATE_HZ, arms)
}

fn motion(s: &RecorderSetup) -> SineMotion {
    SineMotion::for_setup(s, &rst_testkit::k1607_center_q(), 0.3, 20.0)
}

fn variants() -> Vec<(String, RecorderOptions)> {
    let mut v = Vec::new();
    for (e, encoding) in [("protobuf", Encoding::Protobuf), ("json", Encoding::Json)] {
        for (c, compression) in [
            ("zstd", Compression::Zstd),
            ("lz4", Compression::Lz4),
            ("none", Compression::None),
        ] {
            v.push((
                format!("{e}_{c}"),
                RecorderOptions {
                    encoding,
                    compression,
                    ..RecorderOptions::default()
                },
            ));
        }
    }
    v
}

fn bench(c: &mut Criterion) {
    let s = setup();
    // the cycles of 10 s, filled once (the motion's own cost stays out of the timing)
    let ticks = 10_000u64;
    let mut m = motion(&s);
    let mut cycles: Vec<Vec<ArmCycle>> = Vec::with_capacity(ticks as usize);
    let mut c0 = vec![ArmCycle::zeros(7), ArmCycle::zeros(7)];
    for k in 0..ticks {
        m.fill(&Tick::new(k, 1.0 / RATE_HZ), &mut c0);
        cycles.push(c0.clone());
    }
    for (name, options) in variants() {
        let mut rec = McapRecorder::new(Discard::new(), &s, &options).unwrap();
        for (k, cy) in cycles.iter().enumerate() {
            rec.record(&Tick::new(k as u64, 1.0 / RATE_HZ), cy).unwrap();
        }
        let done = rec.finish(&serde_json::json!({})).unwrap();
        println!(
            "record/{name}: {:.0} MCAP bytes per cycle (two arms, 1 kHz, 10 s)",
            done.writer.written() as f64 / ticks as f64
        );
    }
    let mut group = c.benchmark_group("record");
    for (name, options) in variants() {
        let mut rec = McapRecorder::new(Discard::new(), &s, &options).unwrap();
        let mut k = 0u64;
        group.bench_function(BenchmarkId::new(name, "dual_arm_1khz"), |b| {
            b.iter(|| {
                let cy = &cycles[(k % ticks) as usize];
                rec.record(&Tick::new(k, 1.0 / RATE_HZ), black_box(cy))
                    .unwrap();
                k += 1;
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Recording throughput: one `record` call (all topics of one cycle) for one and two K-1607
//! arms at 1 kHz, into memory. Also prints the MCAP bytes per cycle of a 10 s recording.

use criterion::{criterion_group, criterion_main, Criterion};
use rst_core::{ArmCycle, Tick};
use rst_record::testing::Discard;
use rst_record::{McapRecorder, PlacedArm, RecorderOptions, RecorderSetup};
use std::hint::black_box;
use std::io::Cursor;

const RATE_HZ: f64 = 1000.0;

fn setup(arms: usize) -> RecorderSetup {
    let model = rst_testkit::k1607();
    let arms = (0..arms)
        .map(|i| PlacedArm {
            id: format!("arm{i}"),
            model: model.clone(),
            world_from_base: nalgebra::Isometry3::translation(0.0, 0.8 * i as f64, 0.0),
        })
        .collect();
    RecorderSetup::new("bench", RATE_HZ, arms)
}

/// A smooth joint-space motion around the K-1607 center pose at tick `k`.
fn fill(cycles: &mut [ArmCycle], k: u64) {
    let t = k as f64 / RATE_HZ;
    let center = rst_testkit::k1607_center_q();
    for (a, c) in cycles.iter_mut().enumerate() {
        for (j, q0) in center.iter().enumerate() {
            let w = 0.5 + 0.1 * j as f64;
            let phase = 0.7 * j as f64 + a as f64;
            c.actual.q[j] = q0 + 0.3 * (w * t + phase).sin();
            c.actual.qd[j] = 0.3 * w * (w * t + phase).cos();
            c.sensed.q[j] = c.actual.q[j] + 1e-4;
            c.sensed.qd[j] = c.actual.qd[j];
            c.joint_command.qd[j] = c.actual.qd[j];
        }
        c.command.twist_por_in_base[0] = 0.05 * (t).sin();
        c.joint_command.diagnostics.sigma_min = 0.3 + 0.01 * t.sin();
        c.joint_command.diagnostics.condition = 5.0 + t.cos();
    }
}

fn bytes_per_cycle(arms: usize, seconds: f64) -> f64 {
    let s = setup(arms);
    let mut rec = McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default())
        .expect("valid setup");
    let mut cycles = vec![ArmCycle::zeros(7); arms];
    let n = (seconds * RATE_HZ) as u64;
    for k in 0..n {
        fill(&mut cycles, k);
        rec.record(&Tick::new(k, 1.0 / RATE_HZ), &cycles)
            .expect("valid cycle");
    }
    let done = rec
        .finish(&serde_json::json!({}))
        .expect("in-memory finish");
    done.writer.into_inner().len() as f64 / n as f64
}

fn bench(c: &mut Criterion) {
    for arms in [1usize, 2] {
        println!(
            "rst-record: {arms} arm(s) at 1 kHz, 10 s: {:.0} MCAP bytes per cycle",
            bytes_per_cycle(arms, 10.0)
        );
        let s = setup(arms);
        let mut rec = McapRecorder::new(Discard::new(), &s, &RecorderOptions::default())
            .expect("valid setup");
        let mut cycles = vec![ArmCycle::zeros(7); arms];
        let mut k = 0u64;
        c.bench_function(&format!("record_cycle_{arms}_arm_1khz"), |b| {
            b.iter(|| {
                fill(&mut cycles, k);
                rec.record(&Tick::new(k, 1.0 / RATE_HZ), black_box(&cycles))
                    .expect("valid cycle");
                k += 1;
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

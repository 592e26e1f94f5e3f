//! Executive throughput with lightweight mock modules: cycles per second of the tick loop for
//! one and two 7-joint arms, both thread mappings, with a null sink and with a light recording
//! sink. Criterion's "thrpt" is cycles (ticks) per second. The time measured is the tick loop
//! only (the report's `timing.wall_s`), without thread spawning and channel warm-up.
//! `single_stride64` times module calls every 64th tick only (`timing_stride_ticks`).
//!
//! Run: `cargo bench -p rst-exec --bench exec`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rst_core::{
    ArmCycle, CommandSource, CommandStatus, JointCommand, JointState, JointVec, Module,
    ModuleError, Plant, PlantOutput, PoseJacobian, Resolver, ResolverInput, StateKinematics,
    TaskCommand, Tick,
};
use rst_exec::{
    ArmModules, CycleSink, ExecConfig, Executive, NullSink, RunReport, SinkError, Threads,
};
use std::hint::black_box;
use std::time::Duration;

struct Kin;
impl Module for Kin {
    fn kind(&self) -> &'static str {
        "bench_kinematics"
    }
}
impl StateKinematics for Kin {
    fn step(
        &mut self,
        _t: &Tick,
        s: &JointState,
        out: &mut PoseJacobian,
    ) -> Result<(), ModuleError> {
        out.base_from_por.translation.vector.x = s.q[0];
        Ok(())
    }
}

struct Source;
impl Module for Source {
    fn kind(&self) -> &'static str {
        "bench_source"
    }
}
impl CommandSource for Source {
    fn step(
        &mut self,
        t: &Tick,
        _s: &JointState,
        k: &PoseJacobian,
        out: &mut TaskCommand,
    ) -> Result<(), ModuleError> {
        out.twist_por_in_base
            .fill(0.01 * t.t_s - 1e-3 * k.base_from_por.translation.vector.x);
        out.status = CommandStatus::Cruise;
        Ok(())
    }
}

struct Rate;
impl Module for Rate {
    fn kind(&self) -> &'static str {
        "bench_resolver"
    }
}
impl Resolver for Rate {
    fn step(
        &mut self,
        _t: &Tick,
        input: &ResolverInput<'_>,
        out: &mut JointCommand,
    ) -> Result<(), ModuleError> {
        let (c, s) = (input.command, input.sensed);
        for i in 0..s.q.len() {
            out.qd[i] = c.twist_por_in_base[i % 6] - 0.1 * s.q[i];
        }
        Ok(())
    }
}

struct Integrator(JointVec);
impl Module for Integrator {
    fn kind(&self) -> &'static str {
        "bench_plant"
    }
}
impl Plant for Integrator {
    fn initial(&mut self, out: &mut PlantOutput) -> Result<(), ModuleError> {
        out.actual.q.copy_from(&self.0);
        out.sensed.q.copy_from(&self.0);
        Ok(())
    }
    fn step(
        &mut self,
        t: &Tick,
        c: &JointCommand,
        out: &mut PlantOutput,
    ) -> Result<(), ModuleError> {
        out.actual.q.axpy(t.dt_s, &c.qd, 1.0);
        out.actual.qd.copy_from(&c.qd);
        out.sensed.copy_from(&out.actual);
        Ok(())
    }
}

/// A light recorder: sums a few values of every cycle (stands in for a sink that copies).
#[derive(Default)]
struct SumSink(f64);
impl CycleSink for SumSink {
    fn cycle(&mut self, _tick: &Tick, arms: &[ArmCycle]) -> Result<(), SinkError> {
        for a in arms {
            self.0 += a.sensed.q.sum() + a.joint_command.qd.sum();
        }
        Ok(())
    }
    fn finish(&mut self, _report: &RunReport) -> Result<(), SinkError> {
        Ok(())
    }
}

fn arms(n: usize) -> Vec<ArmModules> {
    (0..n)
        .map(|i| {
            ArmModules::new(
                format!("arm{i}"),
                7,
                Box::new(Kin),
                Box::new(Source),
                Box::new(Rate),
                Box::new(Integrator(JointVec::from_element(7, 0.1 * i as f64))),
            )
        })
        .collect()
}

fn run(n_arms: usize, threads: Threads, stride: u32, record: bool, ticks: u64) -> f64 {
    let mut config = ExecConfig::new(1000.0, ticks);
    config.threads = threads;
    config.timing_stride_ticks = stride;
    let exec = Executive::new(config, arms(n_arms)).expect("valid bench configuration");
    let report = if record {
        let mut sink = SumSink::default();
        let r = exec.run(&mut sink);
        black_box(sink.0);
        r
    } else {
        exec.run(&mut NullSink)
    }
    .expect("bench run succeeds");
    report.timing.wall_s
}

fn bench_exec(c: &mut Criterion) {
    let mut group = c.benchmark_group("exec");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(4));
    group.warm_up_time(Duration::from_secs(1));
    for (name, n_arms) in [("one_arm", 1), ("two_arms", 2)] {
        for (threads, tname, stride, ticks) in [
            (Threads::PerStage, "per_stage", 1, 20_000u64),
            (Threads::Single, "single", 1, 200_000),
            (Threads::Single, "single_stride64", 64, 200_000),
        ] {
            for record in [false, true] {
                let id = format!("{tname}/{}", if record { "record" } else { "norecord" });
                group.throughput(Throughput::Elements(ticks));
                group.bench_function(BenchmarkId::new(name, id), |b| {
                    b.iter_custom(|iters| {
                        let secs: f64 = (0..iters)
                            .map(|_| run(n_arms, threads, stride, record, ticks))
                            .sum();
                        Duration::from_secs_f64(secs)
                    })
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench_exec);
criterion_main!(benches);

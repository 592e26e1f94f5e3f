//! `resolve/task_priority/<arm>`: one control cycle of the task-priority resolver (default
//! stack: position, orientation, joint centring), FK + Jacobian + the levels + diagnostics, on
//! the K-1607 and the generated chains.

use criterion::{criterion_group, criterion_main, Criterion};
use rst_resolve_priority::{Params, TaskPriority};
use rst_testkit::bench::bench_resolver_cycle;

fn priority(c: &mut Criterion) {
    bench_resolver_cycle(c, "task_priority", &|arm| {
        Box::new(TaskPriority::new(arm, &Params::default()).expect("default params"))
    });
}

criterion_group!(benches, priority);
criterion_main!(benches);

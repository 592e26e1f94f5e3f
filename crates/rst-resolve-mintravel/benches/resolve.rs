//! `resolve/mintravel/<arm>`: one control cycle of the minimum-travel resolver (default
//! parameters: a unity solve and 4 reweighted ones), FK + Jacobian + solves + diagnostics, on
//! the K-1607 and the generated chains.

use criterion::{criterion_group, criterion_main, Criterion};
use rst_resolve_mintravel::{MinTravel, Params};
use rst_testkit::bench::bench_resolver_cycle;

fn priority(c: &mut Criterion) {
    bench_resolver_cycle(c, "mintravel", &|arm| {
        Box::new(MinTravel::new(arm, &Params::default()).expect("default params"))
    });
}

criterion_group!(benches, priority);
criterion_main!(benches);

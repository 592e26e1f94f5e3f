//! `resolve/gradient_<criterion>/<arm>`: one control cycle of the gradient-projection resolver
//! with each criterion, FK + Jacobian + gradient + projection + diagnostics, on the K-1607 and
//! the generated chains.

use criterion::{criterion_group, criterion_main, Criterion};
use rst_resolve_gradient::{Criterion as H, GradientProjection, Params, Term};
use rst_testkit::bench::bench_resolver_cycle;

fn gradient(c: &mut Criterion) {
    for (name, criterion) in [
        ("gradient_centers", H::Centers),
        ("gradient_stops", H::Stops),
        ("gradient_manipulability", H::Manipulability),
    ] {
        bench_resolver_cycle(c, name, &move |arm| {
            let params = Params {
                criteria: vec![Term {
                    criterion,
                    weight: 1.0,
                }],
                ..Params::default()
            };
            Box::new(GradientProjection::new(arm, &params).expect("valid params"))
        });
    }
}

criterion_group!(benches, gradient);
criterion_main!(benches);

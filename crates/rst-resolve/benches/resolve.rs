//! `resolve/whitney/<arm>`: one control cycle of one arm with the unity-weighted Whitney
//! resolver, the kinematics stage's FK + Jacobian, then weights + solve + diagnostics (cheap
//! mode), on the K-1607 and the generated chains.
//! Also `resolve_parts/*`: the pieces of a K-1607 cycle, to show where the time goes.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix6, Vector6};
use rst_core::Diagnostics;
use rst_kinematics::Kinematics;
use rst_resolve::solver::SolveInput;
use rst_resolve::{Damping, Params, WeightedSolver, Whitney};
use rst_testkit::bench::bench_resolver_cycle;
use rst_testkit::resolver_suite::sample_poses;
use std::hint::black_box;

fn whitney(c: &mut Criterion) {
    bench_resolver_cycle(c, "whitney", &|arm| {
        Box::new(Whitney::new(arm, &Params::default()).expect("default params"))
    });
}

/// The pieces of one K-1607 cycle: kinematics alone, the solve alone (cheap diagnostics), and
/// the eigenvalues alone (the exact diagnostics).
fn parts(c: &mut Criterion) {
    let arm = rst_testkit::k1607();
    let poses = sample_poses(&arm, 64, 7);
    let mut kin = Kinematics::new(&arm);
    let mut group = c.benchmark_group("resolve_parts");
    let mut k = 0;
    group.bench_function("kinematics/k1607", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            kin.update(&arm, black_box(poses[k].as_slice()))
                .expect("finite");
            black_box(kin.jacobian()[(0, 0)])
        })
    });
    let jacs: Vec<_> = poses
        .iter()
        .map(|q| rst_kinematics::jacobian(&arm, q.as_slice()).expect("finite"))
        .collect();
    let mut solver = WeightedSolver::new(7);
    let inv_w = vec![1.0; 7];
    let mut qd = nalgebra::DVector::zeros(7);
    let xdot = Vector6::new(0.02, -0.01, 0.015, 0.02, 0.01, -0.02);
    let damping = Params::default().damping();
    group.bench_function("solve/k1607", |b| {
        b.iter(|| {
            k = (k + 1) % jacs.len();
            let input = SolveInput {
                jac: black_box(&jacs[k]),
                inv_weights: &inv_w,
                unity: true,
                xdot: &xdot,
                mask: rst_core::TaskMask::FULL,
                damping,
                condition_warning: 100.0,
                diagnostics: Diagnostics::Cheap,
            };
            black_box(solver.solve(&input, &mut qd).sigma_min)
        })
    });
    let grams: Vec<Matrix6<f64>> = jacs.iter().map(|j| j * j.transpose()).collect();
    group.bench_function("eigenvalues_nalgebra/k1607", |b| {
        b.iter(|| {
            k = (k + 1) % grams.len();
            black_box(black_box(&grams[k]).symmetric_eigenvalues()[0])
        })
    });
    group.bench_function("eigen_extremes/k1607", |b| {
        b.iter(|| {
            k = (k + 1) % grams.len();
            black_box(rst_resolve::eigen6::extreme_eigenvalues(black_box(&grams[k]), [true; 6]).min)
        })
    });
    group.bench_function("cholesky_chol6/k1607", |b| {
        b.iter(|| {
            k = (k + 1) % grams.len();
            let c = rst_resolve::solver::Chol6::new(black_box(&grams[k])).expect("spd");
            let mut x = xdot;
            c.solve_mut(&mut x);
            black_box(x[0])
        })
    });
    group.bench_function("cholesky_nalgebra/k1607", |b| {
        b.iter(|| {
            k = (k + 1) % grams.len();
            let c = nalgebra::Cholesky::new(*black_box(&grams[k])).expect("spd");
            black_box(c.solve(&xdot)[0])
        })
    });
    let _ = Damping::NONE;
    group.finish();
}

/// Where the time of a 100-joint cycle goes: kinematics alone vs the solve alone (the only
/// n-dependent solver work is forming the 6 x 6 `J A^-1 J^T` and two passes over `J`).
fn parts_chain100(c: &mut Criterion) {
    let arm = rst_testkit::chain(100);
    let poses = sample_poses(&arm, 16, 9);
    let mut kin = Kinematics::new(&arm);
    let mut group = c.benchmark_group("resolve_parts");
    let mut k = 0;
    group.bench_function("kinematics/chain100", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            kin.update(&arm, black_box(poses[k].as_slice()))
                .expect("finite");
            black_box(kin.jacobian()[(0, 0)])
        })
    });
    let jacs: Vec<_> = poses
        .iter()
        .map(|q| rst_kinematics::jacobian(&arm, q.as_slice()).expect("finite"))
        .collect();
    let mut solver = WeightedSolver::new(100);
    let inv_w = vec![1.0; 100];
    let mut qd = nalgebra::DVector::zeros(100);
    let xdot = Vector6::new(0.02, -0.01, 0.015, 0.02, 0.01, -0.02);
    let damping = Params::default().damping();
    group.bench_function("solve/chain100", |b| {
        b.iter(|| {
            k = (k + 1) % jacs.len();
            let input = SolveInput {
                jac: black_box(&jacs[k]),
                inv_weights: &inv_w,
                unity: true,
                xdot: &xdot,
                mask: rst_core::TaskMask::FULL,
                damping,
                condition_warning: 100.0,
                diagnostics: Diagnostics::Cheap,
            };
            black_box(solver.solve(&input, &mut qd).sigma_min)
        })
    });
    group.finish();
}

criterion_group!(benches, whitney, parts, parts_chain100);
criterion_main!(benches);

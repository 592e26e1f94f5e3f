//! Where the time of one [`rst_bench::WeightedCycle`] goes, piece by piece, on the K-1607 and
//! the 100-joint chain: FK alone, FK + Jacobian, forming `J A^-1 J^T`, the 6 x 6 Cholesky
//! factor-and-solve of the resolver (`Chol6::factor_solve`, square-root-free `L D L^T` with the
//! forward substitution fused in; `chol6_new_then_solve` without the fusion) beside the `L L^T`
//! Cholesky it replaced (`llt6_factor_solve`, checked against it), and `qd = A^-1 J^T y`.
//!
//! Ids `parts/<piece>/<arm>`. Run: `cargo bench -p rst-bench --bench parts`.

// Bench code: failures are bugs of the bench setup.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DVector, Matrix6, Matrix6xX, Vector6};
use rst_kinematics::Kinematics;
use rst_resolve::solver::Chol6;
use std::hint::black_box;

/// `J A^-1 J^T`, lower triangle, as `WeightedCycle` forms it.
fn gram(jac: &Matrix6xX<f64>, inv_w: &[f64]) -> Matrix6<f64> {
    let mut m = Matrix6::<f64>::zeros();
    for (col, w) in jac.column_iter().zip(inv_w) {
        for b in 0..6 {
            let wc = w * col[b];
            for a in b..6 {
                m[(a, b)] += col[a] * wc;
            }
        }
    }
    m
}

/// The resolver's former 6 x 6 solve, kept here as the reference its replacement is measured
/// against: Cholesky `M = L L^T` (a square root and a division on each pivot), then the
/// forward and the backward substitution. `None` unless every pivot is positive and finite.
fn llt6_solve(m: &Matrix6<f64>, b: &Vector6<f64>) -> Option<Vector6<f64>> {
    let mut l = [[0.0f64; 6]; 6];
    let mut inv_diag = [0.0f64; 6];
    for j in 0..6 {
        let d = m[(j, j)] - l[j][..j].iter().map(|v| v * v).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let ljj = d.sqrt();
        let inv = 1.0 / ljj;
        l[j][j] = ljj;
        inv_diag[j] = inv;
        for i in (j + 1)..6 {
            let dot: f64 = l[i][..j].iter().zip(&l[j][..j]).map(|(a, b)| a * b).sum();
            l[i][j] = (m[(i, j)] - dot) * inv;
        }
    }
    let mut x = *b;
    for i in 0..6 {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i][k] * x[k];
        }
        x[i] = s * inv_diag[i];
    }
    for i in (0..6).rev() {
        let mut s = x[i];
        for k in (i + 1)..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s * inv_diag[i];
    }
    Some(x)
}

fn parts(c: &mut Criterion) {
    let mut group = c.benchmark_group("parts");
    for (name, arm) in rst_bench::arms()
        .into_iter()
        .filter(|(n, _)| matches!(*n, "k1607" | "chain100"))
    {
        let poses = rst_bench::poses(&arm, 64);
        let inv_w = rst_bench::inv_weights(arm.dof());
        let xdot = rst_bench::xdot();
        let mut kin = Kinematics::new(&arm);
        let mut k = 0;
        group.bench_function(BenchmarkId::new("fk", name), |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                kin.update_fk(&arm, black_box(&poses[k])).expect("finite");
                black_box(kin.base_from_por().translation.vector.x)
            })
        });
        group.bench_function(BenchmarkId::new("fk_jac", name), |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                kin.update(&arm, black_box(&poses[k])).expect("finite");
                black_box(kin.jacobian()[(0, 0)])
            })
        });
        let jacs: Vec<Matrix6xX<f64>> = poses
            .iter()
            .map(|q| rst_kinematics::jacobian(&arm, q).expect("finite"))
            .collect();
        group.bench_function(BenchmarkId::new("gram", name), |b| {
            b.iter(|| {
                k = (k + 1) % jacs.len();
                black_box(gram(black_box(&jacs[k]), &inv_w)[(5, 5)])
            })
        });
        let grams: Vec<Matrix6<f64>> = jacs.iter().map(|j| gram(j, &inv_w)).collect();
        let spd: Vec<Matrix6<f64>> = grams
            .iter()
            .filter(|m| Chol6::new(m).is_some())
            .copied()
            .collect();
        group.bench_function(BenchmarkId::new("chol6_factor_solve", name), |b| {
            b.iter(|| {
                k = (k + 1) % spd.len();
                let mut y = xdot;
                Chol6::factor_solve(black_box(&spd[k]), &mut y).expect("spd");
                black_box(y[0])
            })
        });
        group.bench_function(BenchmarkId::new("chol6_new_then_solve", name), |b| {
            b.iter(|| {
                k = (k + 1) % spd.len();
                let c = Chol6::new(black_box(&spd[k])).expect("spd");
                let mut y = xdot;
                c.solve_mut(&mut y);
                black_box(y[0])
            })
        });
        for m in &spd {
            // both backward stable: residuals at rounding level (the solutions themselves
            // differ by up to cond(M) * eps on the near-singular samples)
            let full = m.symmetric_part() + m.symmetric_part().transpose()
                - Matrix6::from_diagonal(&m.diagonal());
            let mut got = xdot;
            Chol6::factor_solve(m, &mut got).expect("spd");
            let reference = llt6_solve(m, &xdot).expect("spd");
            for x in [got, reference] {
                let r = (full * x - xdot).norm();
                assert!(r <= 1e-13 * full.norm() * x.norm(), "residual {r:e}");
            }
        }
        group.bench_function(BenchmarkId::new("llt6_factor_solve", name), |b| {
            b.iter(|| {
                k = (k + 1) % spd.len();
                black_box(llt6_solve(black_box(&spd[k]), &xdot).expect("spd")[0])
            })
        });
        let ys: Vec<Vector6<f64>> = spd
            .iter()
            .map(|m| {
                let mut y = xdot;
                Chol6::new(m).expect("spd").solve_mut(&mut y);
                y
            })
            .collect();
        let mut qd = DVector::zeros(arm.dof());
        group.bench_function(BenchmarkId::new("back_substitute", name), |b| {
            b.iter(|| {
                k = (k + 1) % ys.len().min(jacs.len());
                let jac = black_box(&jacs[k]);
                for ((v, col), w) in qd.iter_mut().zip(jac.column_iter()).zip(&inv_w) {
                    *v = w * col.dot(&ys[k]);
                }
                black_box(qd[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, parts);
criterion_main!(benches);

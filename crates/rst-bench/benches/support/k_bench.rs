//! The `k` crate's side of the `compare_k` bench (built only by `crates/rst-bench/compare-k`,
//! cfg `rst_compare_k`): the agreement check before timing and the `compare_k/k/<arm>` timing.

use super::k_side::{differences, k_cycle, KArm};
use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, BenchmarkId};
use rst_bench::WeightedCycle;
use rst_kinematics::ArmModel;
use std::hint::black_box;

/// Check that rst and `k` give the same POR pose, Jacobian and joint rates at every pose
/// (asserted), print the worst differences, and return `k`'s chain of `arm`.
pub fn agree(
    ours: &mut WeightedCycle,
    name: &str,
    arm: &ArmModel,
    poses: &[Vec<f64>],
    inv_w: &[f64],
    xdot: &nalgebra::Vector6<f64>,
) -> KArm {
    let karm = KArm::new(arm);
    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for q in poses {
        let d = differences(ours, &karm, arm, q, inv_w, xdot)
            .expect("a regular pose solves on both sides");
        worst = (
            worst.0.max(d.0),
            worst.1.max(d.1),
            worst.2.max(d.2),
            worst.3.max(d.3),
        );
    }
    println!(
        "{name}: rst and k agree over {} poses: POR position {:.1e} m, rotation {:.1e}, \
         Jacobian {:.1e}, joint rates {:.1e} (relative)",
        poses.len(),
        worst.0,
        worst.1,
        worst.2,
        worst.3
    );
    assert!(
        worst.0 <= 1e-12 && worst.1 <= 1e-12 && worst.2 <= 1e-12,
        "{name}: {worst:?}"
    );
    assert!(
        worst.3 <= 1e-9,
        "{name}: joint rates differ by {:e}",
        worst.3
    );
    karm
}

/// Time `compare_k/k/<name>`: `k`'s FK, Jacobian and weighted solve over `poses`.
pub fn bench(
    group: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    karm: &KArm,
    poses: &[Vec<f64>],
    inv_w: &[f64],
    xdot: &nalgebra::Vector6<f64>,
    k: &mut usize,
) {
    let k_inv_w = k::nalgebra::DVector::from_column_slice(inv_w);
    let k_xdot = k::nalgebra::Vector6::from_column_slice(xdot.as_slice());
    group.bench_function(BenchmarkId::new("k", name), |b| {
        b.iter(|| {
            *k = (*k + 1) % poses.len();
            let (_, qd) =
                k_cycle(karm, black_box(&poses[*k]), &k_inv_w, &k_xdot).expect("regular pose");
            black_box(qd[0])
        })
    });
}

//! Deterministic samples of joint vectors and twists for the resolver suite.

use crate::arb_q;
use nalgebra::{DVector, Vector6};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rst_kinematics::ArmModel;

/// `count` joint vectors within the hardstops of `arm` (ranges clipped to +/- 2 pi), drawn
/// deterministically from `seed`.
pub fn sample_poses(arm: &ArmModel, count: usize, seed: u64) -> Vec<DVector<f64>> {
    let mut runner = runner(seed);
    let strategy = arb_q(arm);
    (0..count)
        .map(|_| {
            DVector::from_vec(
                strategy
                    .new_tree(&mut runner)
                    .expect("uniform ranges always sample")
                    .current(),
            )
        })
        .collect()
}

/// `count` joint vectors at least `margin` (a fraction of each range) away from every stop.
pub fn sample_interior_poses(
    arm: &ArmModel,
    count: usize,
    seed: u64,
    margin: f64,
) -> Vec<DVector<f64>> {
    let mut out = sample_poses(arm, count, seed);
    for q in &mut out {
        for (i, j) in arm.joints().iter().enumerate() {
            let lo = j.low_rad.max(-std::f64::consts::TAU);
            let hi = j.high_rad.min(std::f64::consts::TAU);
            let m = margin * (hi - lo);
            // map [lo, hi] affinely onto [lo + m, hi - m]
            q[i] = lo + m + (q[i] - lo) * (hi - lo - 2.0 * m) / (hi - lo);
        }
    }
    out
}

/// Random twists with components uniform in `[-scale, scale]` (m/s, rad/s).
pub fn sample_twists(count: usize, seed: u64, scale: f64) -> Vec<Vector6<f64>> {
    let mut runner = runner(seed);
    let s = proptest::array::uniform6(-scale..=scale);
    (0..count)
        .map(|_| {
            Vector6::from(
                s.new_tree(&mut runner)
                    .expect("uniform ranges always sample")
                    .current(),
            )
        })
        .collect()
}

pub(crate) fn runner(seed: u64) -> TestRunner {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
}

/// Poses where the arm is singular or nearly so: the all-zero pose, and for the K-1607 the
/// family `q4 = q6 = 0` (roll axes 3, 5 and 7 collinear, rank 5) at random other joints, each
/// also perturbed by 1e-9 to 1e-3 rad.
pub fn singular_poses(arm: &ArmModel, count: usize, seed: u64) -> Vec<DVector<f64>> {
    let n = arm.dof();
    let mut out = vec![DVector::zeros(n)];
    let random = sample_poses(arm, count, seed);
    let perturb = sample_poses(arm, count, seed + 1);
    for (k, q) in random.into_iter().enumerate() {
        let mut s = q.clone();
        if arm.name().starts_with("rrc_k1607") {
            s[3] = 0.0;
            s[5] = 0.0;
        } else {
            s.fill(0.0);
            s[0] = q[0];
        }
        let eps = 10f64.powi(-3 - (k % 7) as i32);
        let mut near = s.clone();
        for i in 0..n {
            let j = &arm.joints()[i];
            let dir = if perturb[k][i] > 0.5 * (j.low_rad + j.high_rad) {
                1.0
            } else {
                -1.0
            };
            near[i] = (s[i] + dir * eps).clamp(j.low_rad, j.high_rad);
        }
        out.push(s);
        out.push(near);
    }
    out
}

//! rst's FK, Jacobian and weighted least-norm solve agree with the `k` crate's on every arm of
//! the figures (the comparison bench asserts the same before timing), and the check can fail.

#[path = "../benches/support/k_side.rs"]
#[allow(dead_code)]
mod k_side;

use k_side::{differences, KArm};
use rst_bench::{arms, inv_weights, poses, xdot, WeightedCycle};

#[test]
fn rst_and_k_give_the_same_pose_jacobian_and_rates() {
    for (name, arm) in arms() {
        let karm = KArm::new(&arm);
        let mut ours = WeightedCycle::new(&arm);
        let inv_w = inv_weights(arm.dof());
        let mut solved = 0;
        for q in poses(&arm, 32) {
            let Some((dp, dr, dj, dq)) = differences(&mut ours, &karm, &arm, &q, &inv_w, &xdot())
            else {
                continue;
            };
            solved += 1;
            assert!(
                dp <= 1e-12,
                "{name}: POR position differs by {dp:e} m at {q:?}"
            );
            assert!(
                dr <= 1e-12,
                "{name}: POR rotation differs by {dr:e} at {q:?}"
            );
            assert!(dj <= 1e-12, "{name}: Jacobian differs by {dj:e} at {q:?}");
            // near-singular samples amplify rounding: relative to the largest rate
            assert!(dq <= 1e-6, "{name}: joint rates differ by {dq:e} at {q:?}");
        }
        assert!(solved >= 24, "{name}: only {solved} of 32 poses solved");
    }
}

/// A `k` chain built from a different arm (another POR offset) is told apart.
#[test]
fn a_different_chain_is_seen() {
    let arm = rst_testkit::k1607();
    let other = arm.with_por_offset(arm.por_offset_m() + nalgebra::Vector3::new(0.0, 0.0, 1e-6));
    let karm = KArm::new(&other);
    let mut ours = WeightedCycle::new(&arm);
    let q = rst_testkit::k1607_center_q();
    let (dp, _, dj, _) = differences(&mut ours, &karm, &arm, &q, &inv_weights(7), &xdot())
        .expect("center pose is regular");
    assert!(dp > 5e-7, "a 1 um POR shift is not seen: {dp:e}");
    assert!(
        dj > 5e-7,
        "a 1 um POR shift is not seen in the Jacobian: {dj:e}"
    );
}

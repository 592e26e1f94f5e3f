//! The claim specs: which runs the report makes ([`specs`]: the paper's Runs 1 to 5 and the
//! variants its claims need) and the paper's numbers and the thresholds the claims are checked
//! against.

use crate::jobs::{Edit, RunSpec};
use rst_resolve::Weighting;
use rst_scenario::PlantConfig;
use std::path::Path;

/// The paper's Runs 1 to 5: run name and scenario file (relative to the repository root).
pub const PAPER_RUNS: [(&str, &str); 5] = [
    ("run1", "scenarios/run1_unity.ron"),
    ("run2", "scenarios/run2_joint6.ron"),
    ("run3", "scenarios/run3_joints2_6.ron"),
    ("run4", "scenarios/run4_dynamic.ron"),
    ("run5", "scenarios/dual_arm.ron"),
];

/// Order in which joints (1-based) get the weight 100 in the "more joints weighted" series:
/// Run 2's joint 6, Run 3's joint 2, then the third pitch joint, then the rolls base to tip.
pub const WEIGHT_ORDER: [usize; 7] = [6, 2, 4, 1, 3, 5, 7];

/// Joint-6 weight ratios of the sweep: `10^(k/4)`, k = 0..=16 (1 to 1e4, 17 values).
pub fn sweep_ratios() -> Vec<f64> {
    (0..=16).map(|k| 10f64.powf(k as f64 / 4.0)).collect()
}

/// The rotation added to Run 1's maneuver for claim h \[deg\] (roll, pitch, yaw about world).
pub const CLAIM_H_ROTATION_DEG: (f64, f64, f64) = (12.0, -8.0, 16.0);

/// Threshold of the PERFORM row's "0": a joint's travel in Run 4 within this fraction of its
/// travel in Run 1.
pub const PERFORM_THRESHOLD: f64 = 0.10;

/// A path distance below the command's capture tolerance is "no appreciable change" \[m\].
pub const SAME_PATH_TOLERANCE_M: f64 = 1e-3;

/// Joint histories that differ by less than this are "the same run" \[rad\].
pub const SAME_RUN_TOLERANCE_RAD: f64 = 1e-9;

/// The paper's Table 1 rows (percent deviation at 15 s, PERFORM).
pub const PAPER_DEVIATION_PCT: [f64; 7] = [16.0, 66.0, 19.0, 2.0, 28.0, 49.0, 1.0];
/// The paper's Table 1 PERFORM row.
pub const PAPER_PERFORM: [&str; 7] = ["0", "+", "+", "+", "-", "+", "-"];

/// The paper's Run 5 maxima: one third of an inch \[m\] and half a degree \[rad\].
pub const PAPER_RUN5_MAX: (f64, f64) = (0.0254 / 3.0, 0.5 * std::f64::consts::PI / 180.0);

fn constant(w: &[f64]) -> Edit {
    Edit::Weights(Weighting::Constant(w.to_vec()))
}

/// Every run of the report. `extended` adds the weight-ratio sweep, the "more joints
/// weighted" series, the rotation variant of claim h and the ideal-plant Run 5; without it,
/// the runs of claims a to d, Table 1 and Run 5.
pub fn specs(root: &Path, extended: bool) -> Vec<RunSpec> {
    let file = |rel: &str| root.join(rel);
    let mut s: Vec<RunSpec> = PAPER_RUNS
        .iter()
        .map(|(n, f)| RunSpec::file(n, file(f)))
        .collect();
    s.push(RunSpec::variant(
        "b_unity_1e4",
        file(PAPER_RUNS[0].1),
        vec![constant(&[1e4; 7])],
    ));
    s.push(RunSpec::variant(
        "b_run2_1e5_1e3",
        file(PAPER_RUNS[1].1),
        vec![constant(&[1e3, 1e3, 1e3, 1e3, 1e3, 1e5, 1e3])],
    ));
    if extended {
        for (k, r) in sweep_ratios().into_iter().enumerate() {
            let mut w = [1.0; 7];
            w[5] = r;
            s.push(RunSpec::variant(
                &format!("e_sweep_{k:02}"),
                file(PAPER_RUNS[1].1),
                vec![constant(&w)],
            ));
        }
        for k in 3..=WEIGHT_ORDER.len() {
            let mut w = [1.0; 7];
            for j in &WEIGHT_ORDER[..k] {
                w[j - 1] = 100.0;
            }
            s.push(RunSpec::variant(
                &format!("d_weighted_{k}"),
                file(PAPER_RUNS[0].1),
                vec![constant(&w)],
            ));
        }
        s.push(RunSpec::variant(
            "h_rotation",
            file(PAPER_RUNS[0].1),
            vec![Edit::Rotation(CLAIM_H_ROTATION_DEG)],
        ));
        s.push(RunSpec::variant(
            "g_ideal_plant",
            file(PAPER_RUNS[4].1),
            vec![Edit::Plant(PlantConfig::Ideal)],
        ));
    }
    s
}

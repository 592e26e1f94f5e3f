//! The paper's Run 4 dynamic weighting against hand-computed weights (issue 3, acceptance 4).
//!
//! K-1607 joints (deg, center / low / high): j1 0/-360/360, j2 45/-45/135, j3 0/-360/360,
//! j4 -90/-180/0, j5 0/-360/360, j6 -90/-180/0, j7 0/-1080/1080. Percentage deviation
//! `p = |q - c| / |stop on that side - c|`; `w = 1 + (R - 1) (p - p_min) / (p_max - p_min)`.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use rst_core::TaskCommand;
use rst_resolve::weighting::{percent_deviation, run4_weights};
use rst_resolve::{Params, Weighting, Whitney};
use rst_testkit::k1607;
use serde::Serialize;

fn rad(deg: [f64; 7]) -> Vec<f64> {
    deg.iter().map(|d| d.to_radians()).collect()
}

/// The cases: pose [deg], max ratio, hand-computed weights.
fn cases() -> Vec<(&'static str, [f64; 7], f64, [f64; 7])> {
    vec![
        (
            // The paper's Table 1 "% deviation @ 15 s" (16, 66, 19, 2, 28, 49, 1) as a pose:
            // j1 = 0.16 * 360, j2 = 45 + 0.66 * 90, j3 = -0.19 * 360, j4 = -90 + 0.02 * 90,
            // j5 = 0.28 * 360, j6 = -90 - 0.49 * 90, j7 = 0.01 * 1080.
            // p_min = 0.01 (j7), p_max = 0.66 (j2), span 0.65:
            // w1 = 1 + 99 * 0.15 / 0.65 = 23.846153846..., w3 = 1 + 99 * 0.18 / 0.65 = 28.415384615...,
            // w4 = 1 + 99 * 0.01 / 0.65 = 2.523076923..., w5 = 1 + 99 * 0.27 / 0.65 = 42.123076923...,
            // w6 = 1 + 99 * 0.48 / 0.65 = 74.107692307...
            "table1_at_15s",
            [57.6, 104.4, -68.4, -88.2, 100.8, -134.1, 10.8],
            100.0,
            [
                1.0 + 99.0 * 15.0 / 65.0,
                100.0,
                1.0 + 99.0 * 18.0 / 65.0,
                1.0 + 99.0 * 1.0 / 65.0,
                1.0 + 99.0 * 27.0 / 65.0,
                1.0 + 99.0 * 48.0 / 65.0,
                1.0,
            ],
        ),
        (
            // Every joint exactly at its center: all p = 0, a tie everywhere: all weights 1.
            "center_pose",
            [0.0, 45.0, 0.0, -90.0, 0.0, -90.0, 0.0],
            100.0,
            [1.0; 7],
        ),
        (
            // Ties at both ends: j1, j3 at center (p = 0 -> 1); j2 on its low stop and j6 on its
            // low stop (p = 1 -> 100); j4 = -45 (45/90 = 0.5), j5 = -180 (180/360 = 0.5) -> 50.5;
            // j7 = 270 (270/1080 = 0.25) -> 1 + 99 * 0.25 = 25.75.
            "ties_at_both_ends",
            [0.0, -45.0, 0.0, -45.0, -180.0, -180.0, 270.0],
            100.0,
            [1.0, 100.0, 1.0, 50.5, 50.5, 100.0, 25.75],
        ),
        (
            // R = 10; j2, j4 exactly at center (p = 0); j6 = -45 (0.5) and j7 = 540 (0.5) tie at
            // the top; j1 = 36 and j3 = -36 (0.1) -> 1 + 9 * 0.1 / 0.5 = 2.8; j5 = 72 (0.2) -> 4.6.
            "ratio_10_joint_at_center",
            [36.0, 45.0, -36.0, -90.0, 72.0, -45.0, 540.0],
            10.0,
            [2.8, 1.0, 2.8, 1.0, 4.6, 10.0, 10.0],
        ),
        (
            // Every joint half way to a stop: all p = 0.5, a tie: all weights 1.
            "all_equal_deviation",
            [180.0, 90.0, -180.0, -45.0, 180.0, -135.0, 540.0],
            100.0,
            [1.0; 7],
        ),
    ]
}

#[test]
fn run4_weights_match_hand_computed_values() {
    let arm = k1607();
    for (name, deg, ratio, expected) in cases() {
        let mut w = [0.0; 7];
        run4_weights(arm.joints(), &rad(deg), ratio, &mut w);
        for i in 0..7 {
            approx::assert_relative_eq!(w[i], expected[i], max_relative = 1e-12);
        }
        // The extremes are exact, not merely close.
        let p: Vec<f64> = (0..7)
            .map(|i| percent_deviation(&arm.joints()[i], rad(deg)[i]))
            .collect();
        let p_min = p.iter().copied().fold(f64::INFINITY, f64::min);
        let p_max = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for i in 0..7 {
            if p[i] == p_min {
                assert_eq!(w[i], 1.0, "{name}: joint {} at p_min", i + 1);
            } else if p[i] == p_max {
                assert_eq!(w[i], ratio, "{name}: joint {} at p_max", i + 1);
            }
        }
        println!("{name}: {w:?}");
    }
}

/// The resolver reports the same weights, normalised to a largest weight of 1 (divided by the
/// max ratio, or by 1 when all are tied).
#[test]
fn whitney_dynamic_reports_the_run4_weights() {
    let arm = k1607();
    for (name, deg, ratio, expected) in cases() {
        let p = Params {
            weights: Weighting::Dynamic { max_ratio: ratio },
            ..Params::default()
        };
        let mut r = Whitney::new(&arm, &p).unwrap();
        let out = rst_testkit::step_at_rest(&mut r, &arm, &TaskCommand::default(), &rad(deg));
        let top = expected.iter().copied().fold(0.0, f64::max);
        for i in 0..7 {
            approx::assert_relative_eq!(
                out.diagnostics.weights[i],
                expected[i] / top,
                max_relative = 1e-12
            );
        }
        assert!(!name.is_empty());
    }
}

#[derive(Serialize)]
struct Row {
    case: &'static str,
    q_deg: [f64; 7],
    max_ratio: f64,
    weights: Vec<f64>,
}

/// Snapshot of the weights (rounded to 1e-9) for review; the values above are the hand-checked
/// truth, this file shows them together.
#[test]
fn run4_weights_snapshot() {
    let arm = k1607();
    let rows: Vec<Row> = cases()
        .into_iter()
        .map(|(case, q_deg, max_ratio, _)| {
            let mut w = [0.0; 7];
            run4_weights(arm.joints(), &rad(q_deg), max_ratio, &mut w);
            Row {
                case,
                q_deg,
                max_ratio,
                weights: w.iter().map(|v| (v * 1e9).round() / 1e9).collect(),
            }
        })
        .collect();
    insta::assert_ron_snapshot!("run4_weights", rows);
}

//! The paper's claims a to d, measured on our own runs (Runs 1 to 5 and the two runs of claim
//! b, built once for this test binary and read back from their MCAP recordings), and insta
//! snapshots of Table 1 and of every run's summary metrics.
//!
//! The verdicts asserted here are the ones `docs/reproduction.md` states. Where our runs
//! disagree with the paper (claim d's joint 6), the test pins our finding, so that a change of
//! the maneuver that changes the verdict also makes this test fail until the document is
//! updated.

use rst_report::claims::{self, Results};
use rst_report::evidence::Evidence;
use rst_report::specs;
use rst_scenario::{ResolverConfig, ScenarioFile};
use std::sync::OnceLock;

fn evidence() -> &'static (Evidence, Results) {
    static CELL: OnceLock<(Evidence, Results)> = OnceLock::new();
    CELL.get_or_init(|| {
        let root = rst_report::repo_root();
        let work = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("rst-report-claims");
        let specs = specs::specs(&root, false);
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let ev = Evidence::collect(&specs, &work, threads).expect("the runs of claims a to d");
        let results = claims::analyse(&ev).expect("the analysis");
        (ev, results)
    })
}

fn results() -> &'static Results {
    &evidence().1
}

/// Round to `d` decimals, for snapshots that do not flicker in the last bits.
fn round(x: f64, d: i32) -> f64 {
    let s = 10f64.powi(d);
    (x * s).round() / s
}

fn rounded(v: &[f64], d: i32) -> Vec<f64> {
    v.iter().map(|x| round(*x, d)).collect()
}

#[test]
fn claim_a_por_paths_of_runs_2_to_4_agree_with_run_1_within_a_millimetre() {
    let a = &results().a;
    assert_eq!(a.runs.len(), 3);
    for c in &a.runs {
        assert!(c.geometric_mm < 1.0, "{c:?}");
        assert!(c.equal_time_mm < 1.0, "{c:?}");
        assert!(c.attitude_deg < 0.1, "{c:?}");
    }
    assert!(a.holds);
    // the path itself is the commanded 0.6 m move
    assert!((a.path_mm - 601.0).abs() < 2.0, "{}", a.path_mm);
}

#[test]
fn claim_b_only_the_ratios_of_a_matter() {
    let b = &results().b;
    for v in [
        b.unity_vs_1e4_joint_deg,
        b.unity_vs_1e4_rate_deg_s,
        b.unity_vs_1e4_por_mm,
        b.run2_vs_scaled_joint_deg,
        b.run2_vs_scaled_rate_deg_s,
        b.run2_vs_scaled_por_mm,
    ] {
        assert!(v < 1e-9, "{b:?}");
    }
    assert!(b.holds);
}

#[test]
fn claim_c_run2_limits_joint_6_and_most_other_joints_move_more() {
    let c = &results().c;
    assert!(c.ratio[5] < 0.1, "joint 6 travel ratio {}", c.ratio[5]);
    assert!(c.weighted_limited);
    assert!(c.most_others_increased, "{c:?}");
    assert!(c.increased.len() >= 4, "{:?}", c.increased);
    // and the histories differ considerably from Run 1's
    assert!(c.rms_from_run1_deg > 2.0, "{}", c.rms_from_run1_deg);
}

#[test]
fn claim_d_weighting_joints_2_and_6_moves_back_toward_run1() {
    let d = &results().d;
    let c = &results().c;
    assert!(d.run3_closer_than_run2);
    assert!(
        d.run3.rms_from_run1_deg < 0.25 * c.rms_from_run1_deg,
        "Run 3 {} deg, Run 2 {} deg from Run 1",
        d.run3.rms_from_run1_deg,
        c.rms_from_run1_deg
    );
    // joint 2 moves less than in Run 1 ...
    assert!(d.run3.ratio[1] < 1.0, "{:?}", d.run3.ratio);
}

#[test]
fn claim_d_on_this_maneuver_run3_does_not_limit_joint_6() {
    // Our finding, against the paper: with both pitch joints weighted, the single self-motion
    // direction cannot slow both; joint 6 ends up moving slightly more than in Run 1.
    let d = &results().d;
    assert!(d.run3.ratio[5] > 1.0, "{:?}", d.run3.ratio);
    assert!(!d.run3.weighted_limited);
}

#[test]
fn run1_is_run5s_arm1_bit_for_bit() {
    assert_eq!(results().g.run1_vs_run5_arm1_deg, 0.0);
}

#[test]
fn run5_inter_arm_errors_are_below_the_papers() {
    let g = &results().g;
    assert!(g.max_position_mm > 0.0 && g.max_position_mm < g.paper_position_mm);
    assert!(g.max_attitude_deg > 0.0 && g.max_attitude_deg < g.paper_attitude_deg);
}

#[test]
fn travel_from_the_recordings_matches_the_run_summaries() {
    let (ev, _) = evidence();
    for name in ["run1", "run2", "run3", "run4", "run5"] {
        let from_mcap = rst_report::metrics::travel(&ev.arm(name).unwrap().q);
        let summary = &ev.runs[name].summary.arms[0].joint_travel_rad;
        assert_eq!(from_mcap.len(), summary.len());
        for (a, b) in from_mcap.iter().zip(summary) {
            approx::assert_relative_eq!(*a, *b, epsilon = 1e-12);
        }
    }
}

#[test]
fn runs_share_dual_arm_setup_except_the_weighting() {
    let root = rst_report::repo_root();
    let load = |rel: &str| -> ScenarioFile {
        let text = std::fs::read_to_string(root.join(rel)).unwrap();
        rst_core::source::from_ron_str(rel, &text).unwrap()
    };
    let run5 = load(specs::PAPER_RUNS[4].1);
    let reference = &run5.arms[0];
    for (name, rel) in &specs::PAPER_RUNS[..4] {
        let f = load(rel);
        assert_eq!(f.rate_hz, run5.rate_hz, "{name}");
        assert_eq!(f.seed, run5.seed, "{name}");
        assert_eq!(f.arms.len(), 1, "{name}");
        let mut arm = f.arms[0].clone();
        match (&mut arm.resolver, &reference.resolver) {
            (Some(ResolverConfig::Whitney(p)), Some(ResolverConfig::Whitney(q))) => {
                p.weights = q.weights.clone();
            }
            _ => panic!("{name}: both must use the Whitney resolver"),
        }
        assert_eq!(
            &arm, reference,
            "{name} differs from dual_arm's arm1 beyond the weights"
        );
    }
}

#[test]
fn table1_snapshot() {
    let f = &results().f;
    let summary = serde_json::json!({
        "center_deg": rounded(&f.center_deg, 3),
        "low_deg": rounded(&f.low_deg, 3),
        "high_deg": rounded(&f.high_deg, 3),
        "deviation_pct_15s": rounded(&f.deviation_pct_15s, 1),
        "travel_run1_deg": rounded(&f.travel_run1_deg, 2),
        "travel_run4_deg": rounded(&f.travel_run4_deg, 2),
        "ratio": rounded(&f.ratio, 3),
        "perform": f.perform,
        "threshold_pct": f.threshold_pct,
        "expected": f.expected,
        "agree_with_paper": f.agree_with_paper,
        "agree_with_rule": f.agree_with_rule,
    });
    insta::assert_json_snapshot!("table1", summary);
}

#[test]
fn run_metrics_snapshot() {
    let runs: serde_json::Map<String, serde_json::Value> = results()
        .runs
        .iter()
        .map(|(name, m)| {
            (
                name.clone(),
                serde_json::json!({
                    "cycles": m.cycles,
                    "arrival_s": m.arrival_s.map(|t| round(t, 3)),
                    "final_position_error_mm": m.final_position_error_mm.map(|e| round(e, 3)),
                    "travel_deg": rounded(&m.travel_deg, 2),
                    "max_rate_deg_s": rounded(&m.max_rate_deg_s, 2),
                    "por_path_mm": round(m.por_path_m * 1e3, 1),
                    "rate_scaled_cycles": m.rate_scaled_cycles,
                    "stop_hits": m.stop_hits,
                }),
            )
        })
        .collect();
    insta::assert_json_snapshot!("run_metrics", runs);
}

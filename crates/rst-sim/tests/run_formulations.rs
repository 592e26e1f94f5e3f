//! Changing only the resolver, or only its weighting, changes the run (issue 5, acceptance
//! 5): one maneuver (arm1 of scenarios/dual_arm.ron, tests/fixtures/scenarios/arm1.ron) run
//! with Whitney's law under two weightings, damped least squares and the null-space
//! formulation. Every formulation resolves the same commanded POR twist exactly (the arm is
//! 7-DOF, the task 6-D, the pose far from singular), so the POR paths agree; they spend the
//! redundancy differently, so the joint paths differ.
//!
//! The runs use the ideal plant (joint rates as commanded, exact sensing), so that the POR
//! path is the commanded one up to integration: the only POR difference between formulations
//! is second order in the step (`J` changes along a step, by how much depends on the joint
//! path) plus what damping leaves out, both corrected every cycle by the goal-oriented
//! command, which closes the loop on the POR pose.

// Test code (clippy's allow-unwrap-in-tests covers only #[test] functions).
#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Vector3};
use rst_exec::{CaptureSink, ExecConfig, Executive, Threads};
use rst_kinematics::Kinematics;
use rst_scenario::Scenario;

const FIXTURE: &str = "tests/fixtures/scenarios/arm1.ron";
/// The fixture's resolver line, the only line the variants change.
const RESOLVER_LINE: &str = "            resolver: Whitney(weights: Unity),\n";
/// Ticks run by every variant: past the arrival (tick 209 at 12.5 Hz), no early stop, so all
/// paths have the same length.
const TICKS: u64 = 230;

/// The POR pose in `world` and the joint angles of every cycle of one run.
struct Path {
    por: Vec<Isometry3<f64>>,
    q: Vec<Vec<f64>>,
    arrived_at: Option<u64>,
}

/// Run the fixture with its resolver line replaced by `resolver` (RON).
fn run(resolver: &str) -> Path {
    run_at(resolver, 1)
}

/// [`run`] at `factor` times the fixture's rate (and `factor` times the ticks).
fn run_at(resolver: &str, factor: u32) -> Path {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let text = std::fs::read_to_string(&file).unwrap();
    assert_eq!(text.matches(RESOLVER_LINE).count(), 1, "fixture changed");
    let variant = text.replace(
        RESOLVER_LINE,
        &format!("            resolver: {resolver},\n"),
    );
    // the texts differ in the resolver line only
    let differing: Vec<(&str, &str)> = text
        .lines()
        .zip(variant.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert!(differing.len() <= 1, "{differing:?}");
    let rate_line = "    rate_hz: 12.5,\n";
    assert_eq!(variant.matches(rate_line).count(), 1, "fixture changed");
    let variant = variant.replace(
        rate_line,
        &format!("    rate_hz: {:.1},\n", 12.5 * f64::from(factor)),
    );
    let scenario = Scenario::from_str(&file, &variant).unwrap();
    let arms = rst_sim::run::build_arms(&scenario).unwrap();
    let ticks = TICKS * u64::from(factor);
    let mut config = ExecConfig::new(1.0 / scenario.dt_s, ticks);
    config.threads = Threads::Single;
    let mut sink = CaptureSink::new();
    let report = Executive::new(config, arms)
        .unwrap()
        .run(&mut sink)
        .unwrap();
    assert_eq!(report.ticks_run, ticks);
    let arm = &scenario.arms[0];
    let mut kin = Kinematics::new(&arm.arm.model);
    let mut path = Path {
        por: Vec::new(),
        q: Vec::new(),
        arrived_at: None,
    };
    for (tick, cycles) in &sink.cycles {
        let c = &cycles[0];
        let q = c.actual.q.as_slice();
        kin.update_fk(&arm.arm.model, q).unwrap();
        path.por.push(arm.arm.world_from_base * kin.base_from_por());
        path.q.push(q.to_vec());
        if path.arrived_at.is_none() && c.command.status == rst_core::CommandStatus::Arrived {
            path.arrived_at = Some(tick.index);
        }
    }
    path
}

/// Largest POR position [m] and attitude [rad] difference between two runs over all cycles.
fn por_difference(a: &Path, b: &Path) -> (f64, f64) {
    a.por
        .iter()
        .zip(&b.por)
        .fold((0.0, 0.0), |(dp, da), (x, y)| {
            let p = (x.translation.vector - y.translation.vector).norm();
            let r = (x.rotation * y.rotation.inverse()).angle();
            (f64::max(dp, p), f64::max(da, r))
        })
}

/// Largest joint angle difference [rad] between two runs over all cycles and joints.
fn joint_difference(a: &Path, b: &Path) -> f64 {
    a.q.iter()
        .zip(&b.q)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(u, v)| (u - v).abs()))
        .fold(0.0, f64::max)
}

/// The POR's travel over the run [m] (scale of the maneuver).
fn por_travel(a: &Path) -> f64 {
    let start: Vector3<f64> = a.por[0].translation.vector;
    a.por
        .iter()
        .map(|p| (p.translation.vector - start).norm())
        .fold(0.0, f64::max)
}

/// Total travel of joint `j` over the run [rad].
fn joint_travel(a: &Path, j: usize) -> f64 {
    a.q.windows(2).map(|w| (w[1][j] - w[0][j]).abs()).sum()
}

/// Tolerance of "the POR paths agree" for formulations that resolve the commanded twist
/// exactly: 1 mm and 0.01 deg, the largest difference over all cycles. The cause of any
/// difference is second order in the step: within one 80 ms period the POR moves along
/// `J(q) dq` plus a curvature term of order |dq|^2 times the arm's reach (about 6 um per cycle
/// here), which depends on the joint path; the goal-oriented command corrects it every cycle.
/// Measured: 0.38 mm at most (Whitney weighted vs null space), 0.0002 deg. The joint paths of
/// these formulations differ by 3.6 to 24 deg, i.e. by tens of millimetres at the links.
const POR_TOL_M: f64 = 1e-3;
/// See [`POR_TOL_M`].
const ATT_TOL_RAD: f64 = 0.01 * std::f64::consts::PI / 180.0;

/// Check that every pair of `runs` has POR paths within tolerance and joint paths at least
/// `min_joint_rad` apart somewhere.
fn assert_same_por_different_joints(runs: &[(&str, &Path)], min_joint_rad: f64) {
    for (name, p) in runs {
        assert!(p.arrived_at.is_some(), "{name} did not arrive");
    }
    for (i, (na, a)) in runs.iter().enumerate() {
        for (nb, b) in &runs[i + 1..] {
            let (dp, da) = por_difference(a, b);
            let dq = joint_difference(a, b);
            println!(
                "{na} vs {nb}: POR {:.4} mm, {:.5} deg apart; joints {:.3} deg apart",
                dp * 1e3,
                da.to_degrees(),
                dq.to_degrees()
            );
            assert!(dp < POR_TOL_M, "{na} vs {nb}: POR paths {dp} m apart");
            assert!(da < ATT_TOL_RAD, "{na} vs {nb}: attitudes {da} rad apart");
            assert!(
                dq > min_joint_rad,
                "{na} vs {nb}: joint paths only {dq} rad apart"
            );
        }
    }
}

/// Whitney's law with the paper's Run 2 weights (joint 6 weighted 100).
const WHITNEY_JOINT6: &str = "Whitney(weights: Constant([1.0, 1.0, 1.0, 1.0, 1.0, 100.0, 1.0]))";

#[test]
fn the_formulations_agree_on_the_por_path_and_differ_in_the_joints() {
    let whitney = run(WHITNEY_JOINT6);
    let dls = run("Dls(damping: 0.0)");
    let nullspace = run("Nullspace()");
    let stops = run("GradientProjection(criteria: [(criterion: Stops, weight: 1.0)])");
    let priority = run("TaskPriority()");
    let min_travel = run("MinTravel()");
    // the maneuver: 0.40 m along y and -0.45 m along z of world
    let travel = por_travel(&whitney);
    assert!((travel - 0.602).abs() < 0.01, "POR travel {travel} m");
    // measured 3.6 deg (pseudoinverse vs null-space motion) and more
    assert_same_por_different_joints(
        &[
            ("whitney_joint6", &whitney),
            ("dls", &dls),
            ("nullspace", &nullspace),
            ("gradient_projection_stops", &stops),
            ("task_priority", &priority),
            ("mintravel", &min_travel),
        ],
        1f64.to_radians(),
    );
}

#[test]
fn changing_only_the_weighting_changes_the_joints_not_the_por_path() {
    let unity = run("Whitney(weights: Unity)");
    let joint6 = run(WHITNEY_JOINT6);
    let dynamic = run("Whitney(weights: Dynamic())");
    // measured: dynamic vs unity 0.48 deg, the others 20 deg
    assert_same_por_different_joints(
        &[
            ("unity", &unity),
            ("joint6", &joint6),
            ("dynamic", &dynamic),
        ],
        0.1f64.to_radians(),
    );
    // the weight is a cost on joint 6's rate: it nearly stops moving (measured 0.5 deg of
    // travel against 19.7 deg with unit weights)
    let (w, u) = (joint_travel(&joint6, 5), joint_travel(&unity, 5));
    assert!(
        w < 0.1 * u,
        "joint 6 travel {w} rad weighted, {u} rad unweighted"
    );
}

#[test]
fn the_por_difference_is_an_integration_effect_that_shrinks_with_the_step() {
    // per cycle the curvature term is O(dt^2), over a fixed maneuver O(dt) in total: four
    // times the rate, about a quarter of the difference (the joint paths stay apart)
    let coarse = por_difference(&run(WHITNEY_JOINT6), &run("Nullspace()")).0;
    let fine_a = run_at(WHITNEY_JOINT6, 4);
    let fine_b = run_at("Nullspace()", 4);
    let fine = por_difference(&fine_a, &fine_b).0;
    println!(
        "POR difference {:.4} mm at 12.5 Hz, {:.4} mm at 50 Hz",
        coarse * 1e3,
        fine * 1e3
    );
    assert!(
        fine < 0.5 * coarse,
        "{fine} m at 50 Hz, {coarse} m at 12.5 Hz"
    );
    assert!(joint_difference(&fine_a, &fine_b) > 1f64.to_radians());
}

#[test]
fn undamped_least_squares_is_whitneys_law_with_unit_weights() {
    // both are the minimum-norm solution J^+ v: two crates, one answer
    let unity = run("Whitney(weights: Unity)");
    let dls = run("Dls(damping: 0.0)");
    let dq = joint_difference(&unity, &dls);
    assert!(dq < 1e-9, "joint paths {dq} rad apart");
}

#[test]
fn damping_changes_the_joint_path_and_still_reaches_the_goal() {
    let undamped = run("Dls(damping: 0.0)");
    let damped = run("Dls(damping: 0.05)");
    assert!(damped.arrived_at.is_some() && undamped.arrived_at.is_some());
    // damping withholds part of the rate along the weakest singular direction (a fraction
    // lambda^2 / (sigma^2 + lambda^2), 2% at sigma_min = 0.36), which the closed-loop command
    // makes up later: the joint path changes (measured 0.16 deg) and the POR lags on the way
    // (measured 3.3 mm), yet both end within the 1 mm capture tolerance of the same goal
    let dq = joint_difference(&undamped, &damped);
    assert!(dq > 0.01f64.to_radians(), "joint paths {dq} rad apart");
    let end = (damped.por.last().unwrap().translation.vector
        - undamped.por.last().unwrap().translation.vector)
        .norm();
    assert!(end < 2e-3, "final PORs {end} m apart");
}

/// Run 1's maneuver from 16 start poses around its own (each joint within +-20 deg of Run 1's,
/// inside the stops): minimum travel moves the joints less in total than Whitney's law with unit
/// weights, and both arrive.
#[test]
fn minimum_travel_moves_the_joints_less_than_whitney_unity_over_run1() {
    let root = rst_testkit::workspace_root();
    let path = root.join("scenarios/run1_unity.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let q0 = "q0_deg: [78.0, 63.0, 59.0, -117.0, 99.0, -64.0, 123.0]";
    assert!(text.contains(q0));
    let arm = rst_testkit::k1607();
    let base = [78.0, 63.0, 59.0, -117.0, 99.0, -64.0, 123.0];
    let travel = |resolver: &str, start: &[f64]| -> (f64, String) {
        let q = start
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(", ");
        let t = text.replace(q0, &format!("q0_deg: [{q}]")).replace(
            "resolver: Whitney(weights: Unity)",
            &format!("resolver: {resolver}"),
        );
        let s = rst_scenario::Scenario::from_str(&path, &t).unwrap();
        let options = rst_sim::run::RunOptions {
            output: rst_sim::run::Output::None,
            ..Default::default()
        };
        let r = rst_sim::run::run(s, &options).unwrap();
        let a = &r.summary.arms[0];
        (a.joint_travel_rad.iter().sum(), a.status.clone())
    };
    let (mut whitney, mut min_travel, mut fewer) = (0.0, 0.0, 0);
    // a fixed pseudo-random sequence: reproducible starts
    let starts = rst_testkit::starts::starts_around(&arm, &base, 20.0, 0.1, 16, 17);
    for (k, start) in starts.iter().enumerate() {
        let (w, ws) = travel("Whitney(weights: Unity)", start);
        let (m, ms) = travel("MinTravel()", start);
        assert_eq!(
            (ws.as_str(), ms.as_str()),
            ("arrived", "arrived"),
            "{start:?}"
        );
        whitney += w;
        min_travel += m;
        fewer += usize::from(m < w);
        println!(
            "start {}: travel {:.2} deg (Whitney unity) vs {:.2} deg (minimum travel)",
            k + 1,
            w.to_degrees(),
            m.to_degrees()
        );
    }
    println!(
        "total joint travel over 16 starts: Whitney unity {:.1} deg, minimum travel {:.1} deg; less in {fewer} of 16",
        whitney.to_degrees(),
        min_travel.to_degrees()
    );
    assert!(
        min_travel < whitney,
        "{min_travel} rad against {whitney} rad"
    );
    assert!(fewer >= 12, "less travel from only {fewer} of 16 starts");
}

/// Issue 17: `scenarios/hard_limits_qp.ron` (the Panda moved down past what its joints allow
/// along Whitney's path): Whitney's law with the same weighting drives a joint into its hardstop
/// and does not arrive; `Qp` keeps every joint inside its stops, scales the task where a bound
/// binds, and arrives. Needs the cargo feature `qp` (on in `--all-features`).
#[cfg(feature = "qp")]
#[test]
fn qp_arrives_where_whitney_runs_into_a_stop() {
    let path = rst_testkit::workspace_root().join("scenarios/hard_limits_qp.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let summary = |text: &str| {
        let s = Scenario::from_str(&path, text).unwrap();
        let options = rst_sim::run::RunOptions {
            output: rst_sim::run::Output::None,
            ..Default::default()
        };
        let r = rst_sim::run::run(s, &options).unwrap();
        assert!(r.error.is_none(), "{:?}", r.error);
        r.summary.arms[0].clone()
    };
    let qp = summary(&text);
    let whitney_text = text.replace(
        "resolver: Qp(weights: Dynamic(), margin_deg: 1.0)",
        "resolver: Whitney(weights: Dynamic())",
    );
    assert_ne!(whitney_text, text);
    let whitney = summary(&whitney_text);
    assert!(whitney.hit_stop.iter().sum::<u64>() >= 1, "{whitney:?}");
    assert_ne!(whitney.status, "arrived", "{whitney:?}");
    assert_eq!(qp.hit_stop.iter().sum::<u64>(), 0, "{qp:?}");
    assert_eq!(qp.at_stop_cycles, 0, "{qp:?}");
    assert_eq!(qp.status, "arrived", "{qp:?}");
    assert!(qp.final_position_error_m.unwrap() <= 1e-3, "{qp:?}");
}

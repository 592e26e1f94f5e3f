//! Cooperative arms (issue 16): the loop closed between the arms keeps their relative grasp
//! error at least ten times below the open-loop Run 5's on the same plant while the object
//! arrives (acceptance 2); three arms and a K-1607 + Panda pair run to arrival (acceptance 3); a
//! grasp that cannot be held stops the run with a reported condition, exit code 9 and a valid
//! MCAP file (acceptances 4 and 5).

// Test code (clippy's allow-unwrap-in-tests covers only #[test] functions).
#![allow(clippy::unwrap_used)]

use crate::run_support;

use rst_scenario::Scenario;
use rst_sim::run::{self, Output, RunOptions, RunSummary};
use run_support::*;

/// The plants of acceptance 2, as scenario text replacing `plant: Simulated()`.
const IDEAL: &str = "plant: Ideal";
const LAG_ONLY: &str = "plant: Simulated(noise_deg: 0.0, quantize: false)";

fn root_file(name: &str) -> String {
    std::fs::read_to_string(rst_testkit::workspace_root().join("scenarios").join(name)).unwrap()
}

/// Run the text of a scenario (placed in `scenarios/`, so its model paths resolve) without
/// recording; its summary.
fn summary_of(text: &str) -> RunSummary {
    let path = rst_testkit::workspace_root().join("scenarios/cooperative_test.ron");
    let s = Scenario::from_str(&path, text).unwrap();
    let options = RunOptions {
        output: Output::None,
        ..RunOptions::default()
    };
    let r = run::run(s, &options).unwrap();
    assert!(r.error.is_none(), "{:?}", r.error);
    r.summary
}

/// `name` with both arms' `plant: Simulated()` replaced by `plant`.
fn with_plant(name: &str, plant: &str) -> String {
    let text = root_file(name);
    assert_eq!(text.matches("plant: Simulated()").count(), 2, "{name}");
    text.replace("plant: Simulated()", plant)
}

/// (position m, attitude rad): the open-loop Run 5's largest inter-arm error (its PORs
/// coincide at the start, so that is its relative grasp error) and the cooperative run's
/// largest relative grasp error, on `plant`; and the cooperative run's summary.
fn open_and_closed(closed: &str, plant: &str) -> ((f64, f64), (f64, f64), RunSummary) {
    let open = summary_of(&with_plant("dual_arm.ron", plant));
    let closed = summary_of(&with_plant(closed, plant));
    let o = open.coordination.as_ref().unwrap();
    let g = closed
        .coordination
        .as_ref()
        .unwrap()
        .grasps
        .clone()
        .expect("a cooperative run reports its grasps");
    (
        (o.max_position_m, o.max_attitude_rad),
        (g.max_position_m, g.max_attitude_rad),
        closed,
    )
}

/// The object arrived within the command's tolerances (1 mm, 0.1 deg in the scenario).
fn assert_object_arrived(s: &RunSummary) {
    let o = s.object.as_ref().expect("an object summary");
    assert_eq!(o.status, "arrived", "{o:?}");
    assert!(o.final_position_error_m.unwrap() <= 1e-3, "{o:?}");
    assert!(
        o.final_angle_error_rad.unwrap() <= 0.1f64.to_radians(),
        "{o:?}"
    );
    for a in &s.arms {
        assert_eq!(a.status, "arrived", "{a:?}");
    }
}

/// Rounding noise of an attitude: far below anything a plant produces (the open loop on the
/// ideal plant has an attitude error of this order, 1e-8 rad).
const ROUNDING_RAD: f64 = 1e-7;

/// The cooperative scenarios: the per-arm form and the joint form.
const COOPERATIVE: [&str; 2] = ["dual_arm_cooperative.ron", "dual_arm_cooperative_joint.ron"];

#[test]
fn on_the_ideal_and_the_lag_only_plant_the_closed_loop_is_ten_times_tighter() {
    for (plant, name) in [IDEAL, LAG_ONLY]
        .into_iter()
        .flat_map(|p| COOPERATIVE.map(|c| (p, c)))
    {
        let (open, closed, summary) = open_and_closed(name, plant);
        eprintln!(
            "{name}, {plant}: open loop {:.3e} m {:.3e} rad, closed loop {:.3e} m {:.3e} rad",
            open.0, open.1, closed.0, closed.1
        );
        assert!(
            closed.0 * 10.0 <= open.0,
            "{plant}: position {} m closed against {} m open",
            closed.0,
            open.0
        );
        // an attitude the open loop keeps at rounding level cannot be bettered ten times
        if open.1 > ROUNDING_RAD {
            assert!(
                closed.1 * 10.0 <= open.1,
                "{plant}: attitude {} rad closed against {} rad open",
                closed.1,
                open.1
            );
        } else {
            assert!(
                closed.1 <= ROUNDING_RAD,
                "{plant}: attitude {} rad",
                closed.1
            );
        }
        assert_object_arrived(&summary);
    }
}

#[test]
fn three_arms_and_a_k1607_panda_pair_hold_their_object_to_arrival() {
    for name in ["three_arm_cooperative.ron", "k1607_panda_cooperative.ron"] {
        let s = summary_of(&root_file(name));
        assert_object_arrived(&s);
        let g = s.coordination.as_ref().unwrap().grasps.clone().unwrap();
        eprintln!(
            "{name}: grasp error {:.3e} m {:.3e} rad",
            g.max_position_m, g.max_attitude_rad
        );
        // far inside the default bounds (20 mm, 5 deg) the run checks every cycle
        assert!(g.max_position_m < 2e-3, "{name}: {g:?}");
        assert!(g.max_attitude_rad < 0.5f64.to_radians(), "{name}: {g:?}");
    }
}

#[test]
fn a_goal_out_of_reach_stops_with_the_arm_its_limit_exit_code_9_and_a_valid_file() {
    let d = tempdir();
    let far = edit(
        &root_file("dual_arm_cooperative.ron"),
        &[(
            "goal: (xyz_m: (0.0, 0.40, -0.45), frame: World, relative: true),",
            "goal: (xyz_m: (0.0, 2.0, -0.45), frame: World, relative: true),",
        )],
    );
    let file = write(
        d.path(),
        "far.ron",
        &far.replace(
            "\"arms/",
            &format!(
                "\"{}/scenarios/arms/",
                rst_testkit::workspace_root().display()
            ),
        ),
    );
    let out = d.path().join("far.mcap");
    let run = rst_sim(&[arg(&file), "-o", arg(&out), "--quiet"]);
    assert_eq!(run.code, Some(9), "stderr:\n{}", run.stderr);
    let line = error_line(&run.stderr);
    for part in [
        "cannot be held",
        "exceeds its bound",
        "from its grasp",
        "smallest singular value",
    ] {
        assert!(line.contains(part), "`{part}` not in: {line}");
    }
    // the file is closed with its summary and holds every cycle up to the stop
    let bytes = std::fs::read(&out).unwrap();
    let msgs = messages(&bytes);
    let summary = run_summary(&bytes).expect("a summary");
    let ticks = summary["ticks"].as_u64().unwrap();
    assert!(ticks > 10, "{summary}");
    assert_eq!(cycles_of(&msgs, "arm1"), ticks);
}

//! Closed-loop acceptance tests of issue 4: the goal-oriented source, Whitney's law
//! (rst-resolve, unity weights) and the simulated K-1607 (rst-arm-sim), wired by a small loop
//! in `common` at the paper's 12.5 Hz.

// Test helpers outside `#[test]` functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::*;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rst_arm_sim::{ArmSim, Params as SimParams};
use rst_command::{GoalOriented, GoalParams, PoseSpec, WaypointParams};
use rst_core::CommandStatus;
use rst_kinematics::forward_kinematics;

const DT: f64 = 0.08;

fn start_pose() -> Isometry3<f64> {
    forward_kinematics(&rst_testkit::k1607(), &start_q()).unwrap()
}

/// The start pose moved by `dp` [m] in `base` and rotated by the rotation vector `rot` [rad]
/// (in `base`).
fn goal_from_start(dp: Vector3<f64>, rot: Vector3<f64>) -> Isometry3<f64> {
    let s = start_pose();
    Isometry3::from_parts(
        (s.translation.vector + dp).into(),
        UnitQuaternion::from_scaled_axis(rot) * s.rotation,
    )
}

fn params(goal: &Isometry3<f64>) -> GoalParams {
    GoalParams::to_goal(PoseSpec::from_isometry(goal))
}

/// Acceptance 1: ideal arm, Whitney's law. A 0.3 m straight-line move (no rotation) with
/// V_lim = 0.1 m/s and a = 0.1 m/s^2: the POR stays within 1 mm of the line (measured: about
/// 1e-6 m), and the speed profile has an acceleration of V/a = 1 s, a cruise of D/V - V/a = 2 s
/// and a deceleration of V/a = 1 s, each within one cycle (0.08 s), measured both from the
/// actual POR speed and from the source's status.
#[test]
fn ideal_straight_line_has_accel_cruise_decel_phases_within_one_cycle() {
    let arm = rst_testkit::k1607();
    let goal = goal_from_start(Vector3::new(0.2, -0.2, -0.1), Vector3::zeros());
    let mut p = params(&goal);
    // Below the last deceleration step (a dt * dt = 0.64 mm), so the profile runs to its end.
    p.position_tol_m = 1e-4;
    p.angle_tol_rad = 1e-4;
    let (v, a, dist) = (p.v_lim_m_s, p.accel_m_s2, 0.3);
    let mut source = GoalOriented::new(&arm, &p).unwrap();
    let mut resolver = whitney(&arm);
    let mut plant = ArmSim::ideal(&arm, &start_q()).unwrap();
    let trace = run(&arm, &mut source, &mut resolver, &mut plant, DT, 500);
    assert_eq!(final_status(&trace), CommandStatus::Arrived);
    assert!(trace.iter().all(|c| c.flags.iter().all(|f| !f.at_stop())));

    let dev = worst_path_deviation(&trace, &goal);
    println!("ideal straight line: worst deviation {dev:.3e} m");
    assert!(dev < 1e-3, "path deviates {dev} m from the line");

    // Speed of the actual POR over each cycle.
    let speeds: Vec<f64> = trace
        .windows(2)
        .map(|w| {
            (w[1].actual_por.translation.vector - w[0].actual_por.translation.vector).norm() / DT
        })
        .collect();
    // Cruise is at V; the last acceleration cycle is at 12 a dt = 0.96 V, so 2 % separates
    // them (the actual POR speed differs from the commanded one by the second-order motion of
    // the arm within a cycle, up to about 0.5 % here).
    let at_cruise = |s: &f64| *s >= v * (1.0 - 2e-2);
    let first = speeds.iter().position(at_cruise).unwrap();
    let last = speeds.iter().rposition(at_cruise).unwrap();
    let moving_end = speeds.iter().rposition(|s| *s > 1e-9).unwrap() + 1;
    let t_acc = first as f64 * DT;
    let t_cruise = (last + 1 - first) as f64 * DT;
    let t_dec = (moving_end - (last + 1)) as f64 * DT;
    println!("measured phases: accel {t_acc:.3} s, cruise {t_cruise:.3} s, decel {t_dec:.3} s");
    let (p_acc, p_cruise) = (v / a, dist / v - v / a);
    assert!(
        (t_acc - p_acc).abs() <= DT + 1e-9,
        "accel {t_acc} vs {p_acc}"
    );
    assert!(
        (t_cruise - p_cruise).abs() <= DT + 1e-9,
        "cruise {t_cruise} vs {p_cruise}"
    );
    assert!(
        (t_dec - p_acc).abs() <= DT + 1e-9,
        "decel {t_dec} vs {p_acc}"
    );
    // The commanded speed never exceeds V_lim and changes by at most a dt per cycle (the
    // final cycle, covering the remainder, and the stop at capture by at most 1.125 a dt).
    let commanded: Vec<f64> = trace
        .iter()
        .map(|c| c.cmd.twist_por_in_base.fixed_rows::<3>(0).norm())
        .collect();
    assert!(commanded.iter().all(|s| *s <= v * (1.0 + 1e-12)));
    for w in commanded.windows(2) {
        assert!(
            (w[1] - w[0]).abs() <= 1.125 * a * DT * (1.0 + 1e-9),
            "commanded speed step {} -> {}",
            w[0],
            w[1]
        );
    }

    // The statuses tell the same phases.
    let count = |s: CommandStatus| trace.iter().filter(|c| c.cmd.status == s).count() as f64 * DT;
    let (s_acc, s_cruise, s_dec) = (
        count(CommandStatus::Accelerating),
        count(CommandStatus::Cruise),
        count(CommandStatus::Decelerating),
    );
    println!("status phases: accel {s_acc:.3} s, cruise {s_cruise:.3} s, decel {s_dec:.3} s");
    assert!((s_acc - p_acc).abs() <= DT + 1e-9);
    assert!((s_cruise - p_cruise).abs() <= DT + 1e-9);
    assert!((s_dec - p_acc).abs() <= DT + 1e-9);
    // In order: accelerate, cruise, decelerate, arrive.
    let order: Vec<CommandStatus> = trace.iter().map(|c| c.cmd.status).collect();
    let mut phases = order.clone();
    phases.dedup();
    assert_eq!(
        phases,
        vec![
            CommandStatus::Accelerating,
            CommandStatus::Cruise,
            CommandStatus::Decelerating,
            CommandStatus::Arrived
        ]
    );
    // It ends on the goal, without overshoot: the progress along the line never passes D.
    let start = trace[0].actual_por.translation.vector;
    let u = (goal.translation.vector - start).normalize();
    for c in &trace {
        let along = (c.actual_por.translation.vector - start).dot(&u);
        assert!(along <= dist + 1e-6, "overshoot: {along} > {dist}");
    }
    let last_c = trace.last().unwrap();
    assert!((last_c.actual_por.translation.vector - goal.translation.vector).norm() <= 1e-4);
}

/// Acceptance 1, with rotation: a 0.3 m move and a 0.25 rad turn. The POR path is straight
/// within 1 mm with or without synchronization; synchronized, both finish together and progress
/// in proportion, and the attitude stays within 1e-3 rad of the geodesic from the start to the
/// goal attitude (the part of the remaining rotation vector off the initial axis).
#[test]
fn ideal_translation_and_rotation_stay_linear_and_synchronized_ones_finish_together() {
    let arm = rst_testkit::k1607();
    let rot = Vector3::new(0.1, 0.2, -0.1).normalize() * 0.25;
    let goal = goal_from_start(Vector3::new(0.2, -0.2, -0.1), rot);
    for sync in [false, true] {
        let mut p = params(&goal);
        p.synchronize = sync;
        let mut source = GoalOriented::new(&arm, &p).unwrap();
        let mut resolver = whitney(&arm);
        let mut plant = ArmSim::ideal(&arm, &start_q()).unwrap();
        let trace = run(&arm, &mut source, &mut resolver, &mut plant, DT, 500);
        assert_eq!(final_status(&trace), CommandStatus::Arrived, "sync {sync}");
        let dev = worst_path_deviation(&trace, &goal);
        let axis0 = rot.normalize();
        let mut worst_axis = 0.0f64;
        let mut worst_ratio = 0.0f64;
        for c in &trace {
            let e = rst_kinematics::pose_error(&goal, &c.actual_por);
            let er = Vector3::new(e[3], e[4], e[5]);
            worst_axis = worst_axis.max(er.cross(&axis0).norm());
            let d = Vector3::new(e[0], e[1], e[2]).norm();
            worst_ratio = worst_ratio.max((d / 0.3 - er.norm() / 0.25).abs());
        }
        let t = trace.last().unwrap().tick.t_s;
        println!(
            "sync {sync}: deviation {dev:.3e} m, attitude off the geodesic {worst_axis:.3e} rad, \
             progress mismatch {worst_ratio:.3e}, arrival {t:.2} s"
        );
        assert!(dev < 1e-3);
        assert!(
            worst_axis < 1e-3,
            "attitude left the geodesic: {worst_axis}"
        );
        // When each component first came within its tolerance.
        let done = |f: &dyn Fn(&Cycle) -> bool| trace.iter().find(|c| f(c)).unwrap().tick.t_s;
        let t_pos = done(&|c| c.cmd.position_error_m <= p.position_tol_m);
        let t_rot = done(&|c| c.cmd.angle_error_rad <= p.angle_tol_rad);
        println!("  position captured at {t_pos:.2} s, attitude at {t_rot:.2} s");
        if sync {
            // Both progress in proportion and finish together (within one cycle).
            assert!(worst_ratio < 1e-3, "progress mismatch {worst_ratio}");
            assert!((t_pos - t_rot).abs() <= DT + 1e-9);
        } else {
            // Independent profiles: the rotation (0.25 rad at 0.1 rad/s, 3.5 s) finishes
            // well before the translation (0.3 m at 0.1 m/s, 4 s), and runs ahead midway.
            assert!(t_rot < t_pos - 3.0 * DT);
            assert!(worst_ratio > 0.05);
        }
    }
}

/// Acceptance 2: with the model's motor lag (30 ms), rate and acceleration limits, sensor noise
/// (0.005 deg) and quantization (1e-4 rad), plus a one-cycle transport delay and 2 % dropouts,
/// the POR still arrives within tolerance for 100 seeds. Reports the worst path deviation and
/// the arrival times.
#[test]
fn imperfect_arm_arrives_for_100_seeds() {
    let arm = rst_testkit::k1607();
    let rot = Vector3::new(-0.2, 0.1, 0.3).normalize() * 0.15;
    let goal = goal_from_start(Vector3::new(0.1, 0.1, -0.05), rot);
    let p = params(&goal);
    let sim = SimParams {
        delay_cycles: 1,
        dropout_probability: 0.02,
        ..SimParams::default()
    };
    let mut worst_dev = (0.0f64, 0u64);
    let mut arrival = Vec::new();
    let mut worst_final_actual = 0.0f64;
    for seed in 0..100u64 {
        let mut source = GoalOriented::new(&arm, &p).unwrap();
        let mut resolver = whitney(&arm);
        let mut plant = ArmSim::new(&arm, &sim, &start_q(), seed, 0).unwrap();
        let trace = run(&arm, &mut source, &mut resolver, &mut plant, DT, 1000);
        let last = trace.last().unwrap();
        assert_eq!(
            last.cmd.status,
            CommandStatus::Arrived,
            "seed {seed} (arm seed {}) ended {:?} at {} s with errors {} m, {} rad",
            plant.seed(),
            last.cmd.status,
            last.tick.t_s,
            last.cmd.position_error_m,
            last.cmd.angle_error_rad
        );
        assert!(last.cmd.position_error_m <= p.position_tol_m);
        assert!(last.cmd.angle_error_rad <= p.angle_tol_rad);
        let dev = worst_path_deviation(&trace, &goal);
        if dev > worst_dev.0 {
            worst_dev = (dev, seed);
        }
        let e = rst_kinematics::pose_error(&goal, &last.actual_por);
        worst_final_actual = worst_final_actual.max(Vector3::new(e[0], e[1], e[2]).norm());
        arrival.push(last.tick.t_s);
    }
    let min = arrival.iter().copied().fold(f64::INFINITY, f64::min);
    let max = arrival.iter().copied().fold(0.0, f64::max);
    let mean = arrival.iter().sum::<f64>() / arrival.len() as f64;
    let ideal = rst_command::profile::trapezoid_duration(0.15, 0.1, 0.1);
    println!(
        "100 seeds: all arrived; worst path deviation {:.3e} m (seed {}); arrival min {min:.2} s, \
         mean {mean:.2} s, max {max:.2} s (ideal translation profile {ideal:.2} s); worst actual \
         final position error {worst_final_actual:.3e} m",
        worst_dev.0, worst_dev.1
    );
    // The corruption is small next to the move: the path stays within a few millimetres.
    assert!(worst_dev.0 < 5e-3, "worst deviation {} m", worst_dev.0);
}

/// Acceptance 5: a goal outside the arm's reach (about 1.54 m) ends with `Stalled` within the
/// stall time after progress stops, and the twist is zero from then on; never a hang.
#[test]
fn unreachable_goal_ends_stalled_within_the_stall_time() {
    let arm = rst_testkit::k1607();
    let goal = Isometry3::from_parts(Vector3::new(2.5, 0.5, 0.8).into(), start_pose().rotation);
    let p = params(&goal);
    let mut source = GoalOriented::new(&arm, &p).unwrap();
    let mut resolver = whitney(&arm);
    let mut plant = ArmSim::new(&arm, &SimParams::default(), &start_q(), 3, 0).unwrap();
    let trace = run(&arm, &mut source, &mut resolver, &mut plant, DT, 5000);
    let last = trace.last().unwrap();
    assert_eq!(last.cmd.status, CommandStatus::Stalled);
    assert_eq!(last.cmd.twist_por_in_base, rst_core::Twist::zeros());
    // Progress (in tolerance units) stopped at some time; the stall came within stall_time.
    let units = |c: &Cycle| {
        (c.cmd.position_error_m / p.position_tol_m).max(c.cmd.angle_error_rad / p.angle_tol_rad)
    };
    let e_min = trace.iter().map(units).fold(f64::INFINITY, f64::min);
    let t_settled = trace
        .iter()
        .find(|c| units(c) <= e_min + 1.0)
        .unwrap()
        .tick
        .t_s;
    let t_stall = last.tick.t_s;
    println!(
        "unreachable goal: error settled at {:.3} m by {t_settled:.2} s, stalled at {t_stall:.2} s",
        last.cmd.position_error_m
    );
    assert!(t_stall <= t_settled + p.stall_time_s + DT + 1e-9);
    assert!(t_stall >= p.stall_time_s);
    assert!(last.cmd.position_error_m > 0.5, "the goal is out of reach");
}

/// Same seed, same trajectory bit for bit (actual and sensed); a different seed, different
/// sensed values (acceptance 4, closed loop).
#[test]
fn closed_loop_is_bit_identical_for_a_seed() {
    let arm = rst_testkit::k1607();
    let goal = goal_from_start(Vector3::new(0.05, 0.05, 0.0), Vector3::new(0.0, 0.0, 0.05));
    let p = params(&goal);
    let sim = SimParams {
        delay_cycles: 1,
        dropout_probability: 0.05,
        rate_noise_rad_s: 1e-3,
        ..SimParams::default()
    };
    let go = |seed: u64| {
        let mut source = GoalOriented::new(&arm, &p).unwrap();
        let mut resolver = whitney(&arm);
        let mut plant = ArmSim::new(&arm, &sim, &start_q(), seed, 0).unwrap();
        run(&arm, &mut source, &mut resolver, &mut plant, DT, 400)
    };
    let bits = |t: &[Cycle]| -> Vec<u64> {
        t.iter()
            .flat_map(|c| {
                c.actual_q
                    .iter()
                    .chain(c.sensed_q.iter())
                    .map(|v| v.to_bits())
            })
            .collect()
    };
    let (a, b, c) = (go(11), go(11), go(12));
    assert_eq!(bits(&a), bits(&b));
    let sensed_a: Vec<u64> = a[1..5]
        .iter()
        .flat_map(|c| c.sensed_q.iter().map(|v| v.to_bits()))
        .collect();
    let sensed_c: Vec<u64> = c[1..5]
        .iter()
        .flat_map(|c| c.sensed_q.iter().map(|v| v.to_bits()))
        .collect();
    assert_ne!(sensed_a, sensed_c);
}

/// Waypoints: the goal index advances on each capture (within tolerance), and the source
/// arrives after the last goal.
#[test]
fn waypoints_are_taken_in_sequence() {
    let arm = rst_testkit::k1607();
    let g1 = goal_from_start(Vector3::new(0.1, 0.0, 0.0), Vector3::zeros());
    let g2 = goal_from_start(Vector3::new(0.1, 0.1, 0.0), Vector3::zeros());
    let g3 = goal_from_start(Vector3::new(0.1, 0.1, 0.0), Vector3::new(0.0, 0.2, 0.0));
    let wp = WaypointParams {
        goals: [g1, g2, g3].iter().map(PoseSpec::from_isometry).collect(),
        ..serde_roundtrip_defaults()
    };
    let mut source = GoalOriented::waypoints(&arm, &wp).unwrap();
    let mut resolver = whitney(&arm);
    let mut plant = ArmSim::ideal(&arm, &start_q()).unwrap();
    let trace = run(&arm, &mut source, &mut resolver, &mut plant, DT, 1000);
    assert_eq!(final_status(&trace), CommandStatus::Arrived);
    let goals = [g1, g2, g3];
    let mut index = 0;
    for w in trace.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        assert!(b.cmd.goal_index >= a.cmd.goal_index);
        if b.cmd.goal_index > a.cmd.goal_index {
            // captured goal `index` at b's sensed pose
            let e = rst_kinematics::pose_error(&goals[index], &b.sensed_por);
            assert!(Vector3::new(e[0], e[1], e[2]).norm() <= wp.position_tol_m);
            assert!(Vector3::new(e[3], e[4], e[5]).norm() <= wp.angle_tol_rad);
            index += 1;
            assert_eq!(b.cmd.goal_index as usize, index);
        }
        assert!(b.cmd.goal_in_base.is_some());
    }
    assert_eq!(index, 2);
    assert_eq!(trace.last().unwrap().cmd.goal_index, 2);
}

/// Waypoint defaults, as a RON file without limits gives them.
fn serde_roundtrip_defaults() -> WaypointParams {
    ron::from_str("(goals: [(xyz_m: (0.0, 0.0, 0.0))])").unwrap()
}

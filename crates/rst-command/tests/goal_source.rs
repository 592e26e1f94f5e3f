//! The goal-oriented source on its own and in an ideal loop: Eqs. 9 and 10 during cruise
//! (acceptance 6), parameter errors (acceptance 5), RON parsing.

// Test helpers outside `#[test]` functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use crate::common;

use approx::assert_relative_eq;
use common::*;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rst_arm_sim::ArmSim;
use rst_command::{GoalOriented, GoalParams, PoseSpec, WaypointParams};
use rst_core::{
    CommandSource, CommandStatus, JointState, JointVec, ModuleError, PoseJacobian, TaskCommand,
    Tick,
};
use rst_kinematics::{forward_kinematics, pose_error};

const DT: f64 = 0.08;

fn start_pose() -> Isometry3<f64> {
    forward_kinematics(&rst_testkit::k1607(), &start_q()).unwrap()
}

fn run_ideal(goal: &Isometry3<f64>) -> (GoalParams, Vec<Cycle>) {
    let arm = rst_testkit::k1607();
    let p = GoalParams::to_goal(PoseSpec::from_isometry(goal));
    let mut source = GoalOriented::new(&arm, &p).unwrap();
    let mut resolver = whitney(&arm);
    let mut plant = ArmSim::ideal(&arm, &start_q()).unwrap();
    let trace = run(&arm, &mut source, &mut resolver, &mut plant, DT, 500);
    (p, trace)
}

fn lin(c: &Cycle) -> Vector3<f64> {
    c.cmd.twist_por_in_base.fixed_rows::<3>(0).into_owned()
}

fn ang(c: &Cycle) -> Vector3<f64> {
    c.cmd.twist_por_in_base.fixed_rows::<3>(3).into_owned()
}

/// Eq. 10 in the loop: during cruise `|V_c| = V_lim` exactly and `V_c` is parallel to (and
/// along) `R_f - R_o` from the sensed pose; at the goal the twist is zero.
#[test]
fn eq10_cruise_speed_is_v_lim_along_the_sensed_error() {
    let s = start_pose();
    let goal = Isometry3::from_parts(
        (s.translation.vector + Vector3::new(0.1, 0.2, 0.0)).into(),
        s.rotation,
    );
    let (p, trace) = run_ideal(&goal);
    let mut cruise = 0;
    for c in &trace[..trace.len() - 1] {
        let e = pose_error(&goal, &c.sensed_por);
        let dp = Vector3::new(e[0], e[1], e[2]);
        let v = lin(c);
        assert_relative_eq!(
            v.normalize().cross(&dp.normalize()).norm(),
            0.0,
            epsilon = 1e-12
        );
        assert!(v.dot(&dp) > 0.0);
        assert!(v.norm() <= p.v_lim_m_s * (1.0 + 1e-12));
        if c.cmd.status == CommandStatus::Cruise {
            assert_relative_eq!(v.norm(), p.v_lim_m_s, epsilon = 1e-12);
            cruise += 1;
        }
        assert_relative_eq!(c.cmd.position_error_m, dp.norm(), epsilon = 1e-12);
    }
    // 0.2236 m at 0.1 m/s with 1 s ramps: about 1.24 s of cruise
    assert!(cruise >= 14, "only {cruise} cruise cycles");
    let last = trace.last().unwrap();
    assert_eq!(last.cmd.status, CommandStatus::Arrived);
    assert_eq!(last.cmd.twist_por_in_base, rst_core::Twist::zeros());
    assert!(last.cmd.position_error_m <= p.position_tol_m);
}

/// Eq. 9 in the loop: during cruise `|Omega_c| = Omega_lim` exactly and `Omega_c` is parallel to
/// the eigen-axis of the rotation from the sensed to the goal attitude; zero at the goal.
#[test]
fn eq9_cruise_rate_is_omega_lim_along_the_error_axis() {
    let s = start_pose();
    let goal = Isometry3::from_parts(
        s.translation,
        UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.1)) * s.rotation,
    );
    let (p, trace) = run_ideal(&goal);
    let mut cruise = 0;
    for c in &trace[..trace.len() - 1] {
        let e = pose_error(&goal, &c.sensed_por);
        let axis = Vector3::new(e[3], e[4], e[5]);
        let w = ang(c);
        assert_relative_eq!(
            w.normalize().cross(&axis.normalize()).norm(),
            0.0,
            epsilon = 1e-12
        );
        assert!(w.dot(&axis) > 0.0);
        // The literal reading of Eq. 9 (u in the sensed POR frame, times T_o) gives the same.
        let literal = rst_command::law::rotational_command_paper(
            &c.sensed_por.rotation,
            &goal.rotation,
            w.norm(),
        );
        assert_relative_eq!(literal, w, epsilon = 1e-12);
        if c.cmd.status == CommandStatus::Cruise {
            assert_relative_eq!(w.norm(), p.omega_lim_rad_s, epsilon = 1e-12);
            cruise += 1;
        }
        assert_relative_eq!(c.cmd.angle_error_rad, axis.norm(), epsilon = 1e-12);
    }
    // 0.374 rad at 0.1 rad/s with 1 s ramps: about 2.7 s of cruise
    assert!(cruise >= 30, "only {cruise} cruise cycles");
    let last = trace.last().unwrap();
    assert_eq!(last.cmd.status, CommandStatus::Arrived);
    assert_eq!(last.cmd.twist_por_in_base, rst_core::Twist::zeros());
    assert!(last.cmd.angle_error_rad <= p.angle_tol_rad);
}

/// A source whose goal is the sensed pose arrives on its first step, with a zero twist.
#[test]
fn goal_at_the_start_arrives_at_once_with_zero_twist() {
    let arm = rst_testkit::k1607();
    let p = GoalParams::to_goal(PoseSpec::from_isometry(&start_pose()));
    let mut source = GoalOriented::new(&arm, &p).unwrap();
    let mut out = TaskCommand::default();
    let q = JointState::at_rest(JointVec::from_vec(start_q()));
    source
        .step(&Tick::new(0, DT), &q, &kinematics_of(&arm, &q), &mut out)
        .unwrap();
    assert_eq!(out.status, CommandStatus::Arrived);
    assert_eq!(out.twist_por_in_base, rst_core::Twist::zeros());
    assert!(out.goal_in_base.is_some());
}

fn field_of(e: ModuleError) -> String {
    match e {
        ModuleError::InvalidParam { field, .. } => field,
        other => panic!("not an InvalidParam: {other}"),
    }
}

/// Acceptance 5: bad parameters give an error naming the field.
#[test]
fn bad_goal_params_name_their_field() {
    let arm = rst_testkit::k1607();
    let good = GoalParams::to_goal(PoseSpec::from_isometry(&start_pose()));
    type Edit = Box<dyn Fn(&mut GoalParams)>;
    let cases: Vec<(Edit, &str)> = vec![
        (Box::new(|p| p.v_lim_m_s = 0.0), "v_lim_m_s"),
        (Box::new(|p| p.v_lim_m_s = -0.1), "v_lim_m_s"),
        (
            Box::new(|p| p.omega_lim_rad_s = f64::NAN),
            "omega_lim_rad_s",
        ),
        (Box::new(|p| p.accel_m_s2 = 0.0), "accel_m_s2"),
        (
            Box::new(|p| p.angular_accel_rad_s2 = f64::INFINITY),
            "angular_accel_rad_s2",
        ),
        (Box::new(|p| p.position_tol_m = 0.0), "position_tol_m"),
        (Box::new(|p| p.angle_tol_rad = -1e-3), "angle_tol_rad"),
        (Box::new(|p| p.stall_time_s = 0.0), "stall_time_s"),
        (Box::new(|p| p.approach_fraction = 1.5), "approach_fraction"),
        (Box::new(|p| p.approach_fraction = 0.0), "approach_fraction"),
        (
            Box::new(|p| p.goal_in_base.xyz_m.2 = f64::NAN),
            "goal_in_base.xyz_m[2]",
        ),
        (
            Box::new(|p| p.goal_in_base.rpy_rad.0 = f64::NAN),
            "goal_in_base.rpy_rad[0]",
        ),
    ];
    for (edit, field) in cases {
        let mut p = good.clone();
        edit(&mut p);
        let e = GoalOriented::new(&arm, &p).unwrap_err();
        let text = e.to_string();
        assert!(text.contains(field), "{text}");
        assert_eq!(field_of(e), field);
    }
    let wp = WaypointParams {
        goals: vec![],
        ..ron::from_str("(goals: [])").unwrap()
    };
    assert_eq!(
        field_of(GoalOriented::waypoints(&arm, &wp).unwrap_err()),
        "goals"
    );
    let mut wp = wp;
    wp.goals = vec![PoseSpec::from_isometry(&start_pose()); 3];
    wp.goals[2].xyz_m.0 = f64::NAN;
    assert_eq!(
        field_of(GoalOriented::waypoints(&arm, &wp).unwrap_err()),
        "goals[2].xyz_m[0]"
    );
}

/// A sensed state with NaN or of the wrong size, or kinematics of the wrong size, is an error,
/// never a NaN command.
#[test]
fn bad_sensed_state_is_an_error() {
    let arm = rst_testkit::k1607();
    let p = GoalParams::to_goal(PoseSpec::from_isometry(&start_pose()));
    let mut source = GoalOriented::new(&arm, &p).unwrap();
    let mut out = TaskCommand::default();
    let good = JointState::at_rest(JointVec::from_vec(start_q()));
    let kinematics = kinematics_of(&arm, &good);
    let mut q = start_q();
    q[3] = f64::NAN;
    let e = source
        .step(
            &Tick::new(0, DT),
            &JointState::at_rest(JointVec::from_vec(q)),
            &kinematics,
            &mut out,
        )
        .unwrap_err();
    assert!(e.to_string().contains("joint 4"), "{e}");
    let e = source
        .step(
            &Tick::new(0, DT),
            &JointState::zeros(6),
            &kinematics,
            &mut out,
        )
        .unwrap_err();
    assert!(
        matches!(
            e,
            ModuleError::DofMismatch {
                expected: 7,
                got: 6
            }
        ),
        "{e}"
    );
    let e = source
        .step(&Tick::new(0, DT), &good, &PoseJacobian::zeros(6), &mut out)
        .unwrap_err();
    assert!(
        matches!(
            e,
            ModuleError::DofMismatch {
                expected: 7,
                got: 6
            }
        ),
        "{e}"
    );
}

/// Params parse from RON with defaults, and an unknown field is rejected.
#[test]
fn goal_params_parse_with_defaults_and_reject_unknown_fields() {
    let p: GoalParams = ron::from_str(
        "(goal_in_base: (xyz_m: (0.5, 0.0, 0.4), rpy_rad: (3.14159, 0.0, 0.0)), v_lim_m_s: 0.05)",
    )
    .unwrap();
    assert_eq!(p.v_lim_m_s, 0.05);
    assert_eq!(p.accel_m_s2, 0.1);
    assert_eq!(p.position_tol_m, 1e-3);
    assert!(!p.synchronize);
    let e = ron::from_str::<GoalParams>("(goal_in_base: (xyz_m: (0.5, 0.0, 0.4)), v_lim: 0.05)")
        .unwrap_err()
        .to_string();
    assert!(e.contains("v_lim"), "{e}");
}

//! Every source's step allocates nothing after construction (STYLE §5).

// Test helpers outside `#[test]` functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use crate::common;

use nalgebra::Vector3;
use rst_command::{
    GoalOriented, GoalParams, Jog, JogParams, PoseSpec, TwistStream, WaypointParams,
};
use rst_core::{CommandSource, JointState, JointVec, PoseJacobian, TaskCommand, Tick};
use rst_testkit::alloc::{count_allocations, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

/// Sensed states along a short joint-space path and their kinematics, built before counting.
fn states() -> Vec<(JointState, PoseJacobian)> {
    let arm = rst_testkit::k1607();
    let q0 = common::start_q();
    (0..50)
        .map(|k| {
            let q: Vec<f64> = q0
                .iter()
                .enumerate()
                .map(|(i, q)| q + 1e-3 * (k * (i + 1)) as f64)
                .collect();
            let sensed = JointState::at_rest(JointVec::from_vec(q));
            let kinematics = common::kinematics_of(&arm, &sensed);
            (sensed, kinematics)
        })
        .collect()
}

fn count_steps(source: &mut dyn CommandSource, states: &[(JointState, PoseJacobian)]) -> u64 {
    let mut out = TaskCommand::default();
    // first step outside the count (nothing is expected to allocate there either, but the
    // property is "after start")
    source
        .step(&Tick::new(0, 0.08), &states[0].0, &states[0].1, &mut out)
        .unwrap();
    let ((), n) = count_allocations(|| {
        let mut tick = Tick::new(1, 0.08);
        for (sensed, kinematics) in &states[1..] {
            source.step(&tick, sensed, kinematics, &mut out).unwrap();
            tick = tick.next();
        }
    });
    n
}

#[test]
fn sources_step_without_allocating() {
    let arm = rst_testkit::k1607();
    let start = rst_kinematics::forward_kinematics(&arm, &common::start_q()).unwrap();
    let mut g = start;
    g.translation.vector += Vector3::new(0.1, 0.0, 0.0);
    let states = states();

    let mut goal =
        GoalOriented::new(&arm, &GoalParams::to_goal(PoseSpec::from_isometry(&g))).unwrap();
    assert_eq!(count_steps(&mut goal, &states), 0, "goal source allocated");

    let mut p = GoalParams::to_goal(PoseSpec::from_isometry(&g));
    p.synchronize = true;
    let mut goal = GoalOriented::new(&arm, &p).unwrap();
    assert_eq!(
        count_steps(&mut goal, &states),
        0,
        "synchronized goal source allocated"
    );

    let wp: WaypointParams =
        ron::from_str("(goals: [(xyz_m: (0.5, 0.0, 0.5)), (xyz_m: (0.6, 0.0, 0.5))])").unwrap();
    let mut wps = GoalOriented::waypoints(&arm, &wp).unwrap();
    assert_eq!(
        count_steps(&mut wps, &states),
        0,
        "waypoint source allocated"
    );

    let mut jog = Jog::new(
        7,
        &JogParams {
            v_m_s: (0.01, 0.0, 0.0),
            omega_rad_s: (0.0, 0.0, 0.0),
            duration_s: Some(1.0),
        },
    )
    .unwrap();
    assert_eq!(count_steps(&mut jog, &states), 0, "jog allocated");

    let text = "t_s,vx,vy,vz,wx,wy,wz\n0,0.01,0,0,0,0,0\n1,0,0.01,0,0,0,0\n2,0,0,0,0,0,0\n";
    let mut stream = TwistStream::from_csv_str(7, "s.csv", text).unwrap();
    assert_eq!(
        count_steps(&mut stream, &states),
        0,
        "twist stream allocated"
    );
}

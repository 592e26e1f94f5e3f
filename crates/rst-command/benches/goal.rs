//! One `CommandSource::step` of the goal-oriented source on the K-1607 (pose error from the
//! sensed pose of the kinematics stage, profile, Eqs. 9 and 10), independent and synchronized
//! profiles. The sensed pose is computed once before timing, as the kinematics stage computes it
//! once per cycle for every consumer.
//!
//! `cargo bench -p rst-command --bench goal`; ids `command/goal_step/independent`,
//! `command/goal_step/synchronized`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rst_command::{GoalOriented, GoalParams, PoseSpec};
use rst_core::{
    CommandSource, JointState, JointVec, PoseJacobian, StateKinematics, TaskCommand, Tick,
};
use rst_kinematics::KinematicsStage;
use std::hint::black_box;

fn goal(c: &mut Criterion) {
    let arm = rst_testkit::k1607();
    let q = rst_testkit::k1607_center_q();
    let start = rst_kinematics::forward_kinematics(&arm, &q).expect("finite q");
    let mut goal = PoseSpec::from_isometry(&start);
    goal.xyz_m.0 += 0.3;
    goal.rpy_rad.2 += 0.2;
    let sensed = JointState::at_rest(JointVec::from_vec(q));
    let mut kinematics = PoseJacobian::zeros(arm.dof());
    KinematicsStage::new(&arm)
        .step(&Tick::new(0, 0.08), &sensed, &mut kinematics)
        .expect("finite q of the arm's size");
    let mut group = c.benchmark_group("command/goal_step");
    for (name, sync) in [("independent", false), ("synchronized", true)] {
        let mut p = GoalParams::to_goal(goal.clone());
        p.synchronize = sync;
        // the arm never moves here: a long stall time keeps the source in its moving phases
        p.stall_time_s = 1e12;
        let mut source = GoalOriented::new(&arm, &p).expect("valid params");
        let mut out = TaskCommand::default();
        let mut tick = Tick::new(0, 0.08);
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                source
                    .step(&tick, black_box(&sensed), black_box(&kinematics), &mut out)
                    .expect("step");
                tick = tick.next();
            })
        });
    }
    group.finish();
}

criterion_group!(benches, goal);
criterion_main!(benches);

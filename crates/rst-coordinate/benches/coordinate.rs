//! `coordinate/*`: one control cycle of cooperative control of two K-1607 arms holding one
//! object, in its two forms, on the kinematics of the sensed state (computed beforehand, as the
//! kinematics stage does; its cost is the same in both forms and not counted here):
//!
//! - `cooperative/2xk1607`: the per-arm form's coordinator alone (`Cooperative::step`: object
//!   pose, object command from a constant source, bound check, both arms' twists);
//! - `whitney/k1607`: one arm's per-arm resolver (`rst_resolve::Whitney`, unity weights,
//!   default damping, cheap diagnostics) on such a twist;
//! - `per_arm_form/2xk1607`: the per-arm form's whole cycle, the coordinator and both arms'
//!   Whitney resolvers (about `cooperative + 2 whitney`);
//! - `cooperative_joint/2xk1607`: the joint form (`CooperativeJoint::step`: the same object
//!   pose, command and bound check, then the stacked 12 x 14 priority solve and both arms'
//!   commands), cheap diagnostics; `cooperative_joint_exact/2xk1607` with exact diagnostics.
//!
//! The arms cycle over 64 poses within 0.02 rad of a held configuration.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Isometry3, Vector3};
use rst_coordinate::testing::{Arms, ObjectSource, Outs, TwoArms};
use rst_coordinate::{Cooperative, CooperativeJoint, CoordinatedArm, JointParams, Params};
use rst_core::{
    Coordinator, Diagnostics, JointCommand, JointCoordinator, Resolver, ResolverInput, TaskCommand,
    Tick, Twist,
};
use rst_resolve::Whitney;
use std::hint::black_box;

/// The object's command source: a constant twist in `world`.
fn constant() -> Box<ObjectSource> {
    Box::new(ObjectSource::constant(Twist::new(
        0.02, -0.01, 0.015, 0.02, 0.01, -0.02,
    )))
}

/// Two K-1607 arms facing each other at their center pose, holding an object between their
/// PORs, and the inputs of 64 cycles near that configuration.
struct Setup {
    arm: rst_kinematics::ArmModel,
    arms: Vec<CoordinatedArm>,
    cycles: Vec<Arms>,
    params: Params,
}

fn setup() -> Setup {
    let arm = rst_testkit::k1607();
    let bases = [
        Isometry3::new(Vector3::new(0.0, 0.7, 0.0), Vector3::new(0.0, 0.0, -1.5)),
        Isometry3::new(Vector3::new(0.0, -0.7, 0.0), Vector3::new(0.0, 0.0, 1.5)),
    ];
    let center = DVector::from_vec(rst_testkit::k1607_center_q());
    let arms = TwoArms::holding(
        ["arm1", "arm2"],
        [&arm, &arm],
        bases,
        [center.as_slice(), center.as_slice()],
        Isometry3::identity(),
    )
    .arms();
    let offsets = rst_testkit::resolver_suite::sample_poses(&arm, 128, 11);
    let cycles = (0..64)
        .map(|k| {
            let q: Vec<DVector<f64>> = (0..2)
                .map(|i| {
                    let d = &offsets[2 * k + i];
                    DVector::from_fn(7, |j, _| center[j] + 0.02 * d[j].sin())
                })
                .collect();
            Arms::at_rest(&[&arm, &arm], &q)
        })
        .collect();
    // wide bounds: every cycle runs to its end
    let params = Params {
        max_grasp_error_m: 1.0,
        max_grasp_error_rad: 3.0,
        ..Params::default()
    };
    Setup {
        arm,
        arms,
        cycles,
        params,
    }
}

fn coordinate(c: &mut Criterion) {
    let s = setup();
    let tick = Tick::new(1, 0.01);
    let mut group = c.benchmark_group("coordinate");
    let mut object = TaskCommand::default();
    let mut out = Outs::new(&[7, 7]);

    let mut cooperative = Cooperative::new(s.arms.clone(), constant(), &s.params).expect("valid");
    let mut k = 0;
    group.bench_function("cooperative/2xk1607", |b| {
        b.iter(|| {
            k = (k + 1) % s.cycles.len();
            Coordinator::step(
                &mut cooperative,
                &tick,
                black_box(&s.cycles[k]),
                &mut object,
                &mut out,
            )
            .expect("a step");
            black_box(out.commands[1].twist_por_in_base[0])
        })
    });

    // the per-arm twists of every cycle, for the resolver alone
    let twists: Vec<TaskCommand> = s
        .cycles
        .iter()
        .map(|arms| {
            Coordinator::step(&mut cooperative, &tick, arms, &mut object, &mut out)
                .expect("a step");
            out.commands[0].clone()
        })
        .collect();
    let mut whitney = Whitney::new(&s.arm, &rst_resolve::Params::default()).expect("default");
    let mut joint_out = JointCommand::zeros(7);
    group.bench_function("whitney/k1607", |b| {
        b.iter(|| {
            k = (k + 1) % s.cycles.len();
            let arms = &s.cycles[k];
            let input = ResolverInput {
                command: black_box(&twists[k]),
                sensed: &arms.states[0].sensed,
                kinematics: &arms.kinematics[0],
            };
            whitney.step(&tick, &input, &mut joint_out).expect("a step");
            black_box(joint_out.qd[0])
        })
    });

    let mut whitneys = [whitney.clone(), whitney];
    group.bench_function("per_arm_form/2xk1607", |b| {
        b.iter(|| {
            k = (k + 1) % s.cycles.len();
            let arms = black_box(&s.cycles[k]);
            Coordinator::step(&mut cooperative, &tick, arms, &mut object, &mut out)
                .expect("a step");
            for (i, w) in whitneys.iter_mut().enumerate() {
                let input = ResolverInput {
                    command: &out.commands[i],
                    sensed: &arms.states[i].sensed,
                    kinematics: &arms.kinematics[i],
                };
                w.step(&tick, &input, &mut out.joints[i]).expect("a step");
            }
            black_box(out.joints[1].qd[0])
        })
    });

    let limits = vec![rst_resolve::shared::rate_limits(s.arm.joints()); 2];
    for (name, diagnostics) in [
        ("cooperative_joint/2xk1607", Diagnostics::Cheap),
        ("cooperative_joint_exact/2xk1607", Diagnostics::Exact),
    ] {
        let mut joint = CooperativeJoint::new(
            s.arms.clone(),
            limits.clone(),
            constant(),
            &s.params,
            &JointParams::default(),
        )
        .expect("valid");
        joint.set_diagnostics(diagnostics);
        group.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % s.cycles.len();
                JointCoordinator::step(
                    &mut joint,
                    &tick,
                    black_box(&s.cycles[k]),
                    &mut object,
                    &mut out,
                )
                .expect("a step");
                black_box(out.joints[1].qd[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, coordinate);
criterion_main!(benches);

//! The shared criterion harness of the resolver benches: one control cycle of one arm (the
//! kinematics stage's FK and Jacobian of the sensed state, then the resolver's `step`: weights,
//! solve, diagnostics in the default [`rst_core::Diagnostics::Cheap`] mode) on the K-1607 and
//! the generated chains, under the benchmark ids `resolve/<formulation>/<arm>`.

use crate::resolver_suite::sample_poses;
use crate::ResolverDriver;
use criterion::Criterion;
use nalgebra::Vector6;
use rst_core::{JointCommand, JointState, Resolver, TaskCommand, Tick};
use rst_kinematics::ArmModel;
use std::hint::black_box;

/// The arms every resolver bench runs on, with their id suffixes: `k1607`, `chain7`,
/// `chain14`, `chain30`, `chain100`.
pub fn bench_arms() -> Vec<(String, ArmModel)> {
    let mut v = vec![("k1607".to_string(), crate::k1607())];
    for n in [7, 14, 30, 100] {
        v.push((format!("chain{n}"), crate::chain(n)));
    }
    v
}

/// Bench one arm's cycle (kinematics stage + resolver step) per arm of [`bench_arms`] as `resolve/<name>/<arm>`, cycling over
/// 64 sampled poses with a fixed twist; `make` builds the resolver for an arm.
pub fn bench_resolver_cycle(
    c: &mut Criterion,
    name: &str,
    make: &dyn Fn(&ArmModel) -> Box<dyn Resolver>,
) {
    let mut group = c.benchmark_group("resolve");
    for (arm_name, arm) in bench_arms() {
        let mut resolver = make(&arm);
        let poses = sample_poses(&arm, 64, 7);
        let states: Vec<JointState> = poses.into_iter().map(JointState::at_rest).collect();
        let cmd = TaskCommand {
            twist_por_in_base: Vector6::new(0.02, -0.01, 0.015, 0.02, 0.01, -0.02),
            ..TaskCommand::default()
        };
        let mut out = JointCommand::zeros(arm.dof());
        let mut driver = ResolverDriver::new(&arm);
        let tick = Tick::new(0, 0.08);
        let mut k = 0;
        group.bench_function(format!("{name}/{arm_name}"), |b| {
            b.iter(|| {
                k = (k + 1) % states.len();
                driver
                    .step(
                        resolver.as_mut(),
                        &tick,
                        black_box(&cmd),
                        black_box(&states[k]),
                        &mut out,
                    )
                    .expect("bench step");
                black_box(out.qd[0])
            })
        });
    }
    group.finish();
}

//! `resolve/qp/<arm>`: one control cycle of the QP resolver (default parameters), FK +
//! Jacobian + Whitney's solve + bounds + diagnostics, on the K-1607 and the 100-joint chain, in
//! two cases: `resolve/qp/<arm>` where no bound binds (a 3 cm/s twist at 1 kHz: Whitney's
//! solution is the command, no QP solve) and `resolve/qp/<arm>_bound` where bounds bind (the
//! same twist scaled to 10 m/s: every cycle runs clarabel's two solves and the exact finish).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use rst_core::{JointCommand, JointState, TaskCommand, Tick};
use rst_resolve_qp::{Params, Qp};
use rst_testkit::resolver_suite::sample_interior_poses;
use rst_testkit::{chain, k1607, ResolverDriver};
use std::hint::black_box;

fn qp(c: &mut Criterion) {
    let mut group = c.benchmark_group("resolve");
    for (arm_name, arm) in [("k1607", k1607()), ("chain100", chain(100))] {
        let states: Vec<JointState> = sample_interior_poses(&arm, 64, 7, 0.05)
            .into_iter()
            .map(JointState::at_rest)
            .collect();
        let slow = Vector6::new(0.02, -0.01, 0.015, 0.02, 0.01, -0.02);
        for (case, twist) in [("", slow), ("_bound", slow * 500.0)] {
            let mut resolver = Qp::new(&arm, &Params::default()).expect("default params");
            let cmd = TaskCommand {
                twist_por_in_base: twist,
                ..TaskCommand::default()
            };
            let mut out = JointCommand::zeros(arm.dof());
            let mut driver = ResolverDriver::new(&arm);
            let tick = Tick::new(0, 0.001);
            // the case is what it says: count the cycles that run the QP
            let mut solved = 0;
            for s in &states {
                driver
                    .step(&mut resolver, &tick, &cmd, s, &mut out)
                    .expect("bench step");
                solved += usize::from(resolver.last_solution().is_some());
            }
            eprintln!(
                "resolve/qp/{arm_name}{case}: the QP ran in {solved} of {} cycles",
                states.len()
            );
            let mut k = 0;
            group.bench_function(format!("qp/{arm_name}{case}"), |b| {
                b.iter(|| {
                    k = (k + 1) % states.len();
                    driver
                        .step(
                            &mut resolver,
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
    }
    group.finish();
}

criterion_group!(benches, qp);
criterion_main!(benches);

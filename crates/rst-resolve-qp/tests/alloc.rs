//! Allocation: a step whose Whitney solution is within the bounds allocates nothing after
//! construction; a step where a bound binds allocates (clarabel builds its matrices and its
//! factorisation per solve).

#![allow(clippy::unwrap_used)]

use nalgebra::Vector6;
use rst_core::{JointCommand, JointState, Module, Resolver, TaskCommand, Tick};
use rst_kinematics::ArmModel;
use rst_resolve_qp::{Params, Qp};
use rst_testkit::alloc::{count_allocations, CountingAllocator};
use rst_testkit::resolver_suite::{allocation_free, sample_interior_poses, SuiteOptions};
use rst_testkit::{k1607, ResolverDriver};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

/// The shared allocation check (which includes a 100x twist and a joint at its stop, cases
/// that bind) on the Whitney path: no bounds, so no QP.
#[test]
fn qp_step_without_bounds_allocates_nothing() {
    let make = |arm: &ArmModel| -> Box<dyn Resolver> {
        let p = Params {
            limit_rates: false,
            limit_positions: false,
            ..Params::default()
        };
        Box::new(Qp::new(arm, &p).unwrap())
    };
    allocation_free(&make, &SuiteOptions::exact());
}

fn steps(twist: Vector6<f64>) -> (u64, usize) {
    let arm = k1607();
    let mut qp = Qp::new(&arm, &Params::default()).unwrap();
    let states: Vec<JointState> = sample_interior_poses(&arm, 20, 5, 0.05)
        .into_iter()
        .map(JointState::at_rest)
        .collect();
    let cmd = TaskCommand {
        twist_por_in_base: twist,
        ..TaskCommand::default()
    };
    let mut out = JointCommand::zeros(arm.dof());
    let mut driver = ResolverDriver::new(&arm);
    let tick = Tick::new(0, 0.001);
    qp.start(&tick).unwrap();
    let mut ran = 0;
    let ((), count) = count_allocations(|| {
        for s in &states {
            driver.step(&mut qp, &tick, &cmd, s, &mut out).unwrap();
            ran += usize::from(qp.last_solution().is_some());
        }
    });
    (count, ran)
}

/// The default bounds with a slow twist at 1 kHz: none binds, nothing allocates.
#[test]
fn qp_step_with_inactive_bounds_allocates_nothing() {
    let (count, ran) = steps(Vector6::new(0.02, -0.01, 0.015, 0.02, 0.01, -0.02));
    assert_eq!(ran, 0, "a bound bound");
    assert_eq!(count, 0);
}

/// Documents the allocation when bounds bind: every such cycle allocates.
#[test]
fn qp_step_with_binding_bounds_allocates() {
    let (count, ran) = steps(Vector6::new(10.0, -5.0, 7.5, 0.0, 0.0, 0.0));
    assert_eq!(ran, 20, "every cycle should bind");
    assert!(
        count >= ran as u64,
        "{count} allocations in {ran} bound cycles"
    );
}

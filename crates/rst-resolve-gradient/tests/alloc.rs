//! After construction a gradient-projection step allocates nothing, whatever the criterion.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use rst_core::Resolver;
use rst_kinematics::ArmModel;
use rst_resolve_gradient::{Criterion, GradientProjection, Params, Term};
use rst_testkit::alloc::CountingAllocator;
use rst_testkit::resolver_suite::{allocation_free, SuiteOptions};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn gradient_step_allocates_nothing() {
    for criterion in [
        Criterion::Centers,
        Criterion::Stops,
        Criterion::Manipulability,
    ] {
        let make = move |arm: &ArmModel| -> Box<dyn Resolver> {
            let params = Params {
                criteria: vec![Term {
                    criterion,
                    weight: 1.0,
                }],
                ..Params::default()
            };
            Box::new(GradientProjection::new(arm, &params).unwrap())
        };
        allocation_free(&make, &SuiteOptions::exact());
    }
}

//! After construction a minimum-travel step allocates nothing.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use rst_core::Resolver;
use rst_kinematics::ArmModel;
use rst_resolve_mintravel::{MinTravel, Params};
use rst_testkit::alloc::CountingAllocator;
use rst_testkit::resolver_suite::{allocation_free, SuiteOptions};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn min_travel_step_allocates_nothing() {
    let make = |arm: &ArmModel| -> Box<dyn Resolver> {
        Box::new(MinTravel::new(arm, &Params::default()).unwrap())
    };
    allocation_free(&make, &SuiteOptions::exact());
}

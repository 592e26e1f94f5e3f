//! Recording a cycle allocates nothing in the steady state, apart from amortised growth of the
//! mcap writer's indexes: JSON goes through one reused buffer and the messages borrow the
//! caller's vectors. (`/scene`, once a second, allocates; this run of 0.6 s has none after
//! tick 0.)
// helpers of the tests below, outside #[test] functions
#![allow(clippy::unwrap_used)]

use crate::common;

use rst_core::Tick;
use rst_record::{McapRecorder, RecorderOptions};
use rst_testkit::alloc::{count_allocations, CountingAllocator};
use std::io::Cursor;

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn steady_state_cycles_allocate_almost_nothing() {
    let s = common::setup(2, 1000.0);
    let mut m = common::motion(&s, 10.0);
    let mut c = common::cycles(&s);
    let mut rec = McapRecorder::new(
        Cursor::new(Vec::with_capacity(1 << 24)),
        &s,
        &RecorderOptions::default(),
    )
    .unwrap();
    let mut counts = Vec::new();
    for k in 0..600u64 {
        let tick = Tick::new(k, 0.001);
        m.fill(&tick, &mut c);
        let ((), n) = count_allocations(|| rec.record(&tick, &c).unwrap());
        counts.push(n);
    }
    let steady: Vec<u64> = counts[100..].to_vec();
    let allocating: Vec<(usize, u64)> = steady
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(i, n)| (i + 100, *n))
        .collect();
    println!("cycles that allocated (tick, allocations): {allocating:?}");
    // what is left is amortised growth of the mcap writer's per-chunk message indexes (at
    // powers of two) and the start of a new chunk: never a per-message allocation
    assert!(
        allocating.len() <= steady.len() / 20,
        "{} of {} cycles allocated: {allocating:?}",
        allocating.len(),
        steady.len()
    );
}

/// A cooperative run adds the sensed forward kinematics, the object pose and the grasp errors
/// to every cycle, and still allocates nothing per cycle.
#[test]
fn cooperative_steady_state_cycles_allocate_almost_nothing() {
    let mut s = common::setup(2, 1000.0);
    s.cooperation = Some(rst_record::CooperationSetup {
        arms: vec![1, 0],
        object_from_grasp: vec![
            nalgebra::Isometry3::translation(0.0, 0.3, 0.0),
            nalgebra::Isometry3::translation(0.0, -0.3, 0.0),
        ],
        size_m: [0.6, 0.1, 0.1],
    });
    let mut m = common::motion(&s, 10.0);
    let mut c = common::cycles(&s);
    let mut rec = McapRecorder::new(
        Cursor::new(Vec::with_capacity(1 << 24)),
        &s,
        &RecorderOptions::default(),
    )
    .unwrap();
    let mut object = rst_core::TaskCommand {
        goal_in_base: Some(nalgebra::Isometry3::translation(0.5, 0.0, 0.5)),
        ..rst_core::TaskCommand::default()
    };
    let mut counts = Vec::new();
    for k in 0..600u64 {
        let tick = Tick::new(k, 0.001);
        m.fill(&tick, &mut c);
        object.twist_por_in_base[0] = 1e-3 * k as f64;
        let ((), n) =
            count_allocations(|| rec.record_with_object(&tick, &c, Some(&object)).unwrap());
        counts.push(n);
    }
    let allocating: Vec<(usize, u64)> = counts[100..]
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(i, n)| (i + 100, *n))
        .collect();
    println!("cycles that allocated (tick, allocations): {allocating:?}");
    assert!(
        allocating.len() <= (counts.len() - 100) / 20,
        "{} of {} cycles allocated: {allocating:?}",
        allocating.len(),
        counts.len() - 100
    );
}

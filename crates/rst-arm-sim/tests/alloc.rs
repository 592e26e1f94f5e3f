//! `Plant::step` allocates nothing (STYLE §5), with every imperfection on.

use rst_arm_sim::{output_for, ArmSim, Params};
use rst_core::{JointCommand, Plant, Tick};
use rst_testkit::alloc::{count_allocations, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn step_and_initial_allocate_nothing() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let params = Params {
        delay_cycles: 3,
        dropout_probability: 0.1,
        rate_noise_rad_s: 1e-3,
        ..Params::default()
    };
    let mut sim = ArmSim::new(&arm, &params, &q0, 9, 1).expect("valid sim");
    let mut out = output_for(&sim);
    let mut cmd = JointCommand::zeros(7);
    let ((), n) = count_allocations(|| {
        sim.initial(&mut out).expect("initial");
        let mut tick = Tick::new(0, 0.08);
        for k in 0..200 {
            for i in 0..7 {
                // rates beyond the limits and into the stops, to exercise every branch
                cmd.qd[i] = 0.8 * ((k as f64) * 0.07 * (i + 1) as f64).sin();
            }
            sim.step(&tick, &cmd, &mut out).expect("step");
            tick = tick.next();
        }
    });
    assert_eq!(n, 0, "the plant allocated {n} times");
    assert!(
        out.flags.iter().any(|f| f.bits() != 0),
        "no branch with flags was exercised"
    );
}

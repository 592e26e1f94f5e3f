//! The motor model: exact first-order lag, rate and acceleration limits, sub-steps.

// Test helpers outside `#[test]` functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use approx::assert_relative_eq;
use rst_arm_sim::{output_for, ArmSim, Params};
use rst_core::{JointCommand, JointFlags, Plant, PlantOutput, Tick};

fn lag_only(tau: f64, substep: f64) -> Params {
    Params {
        time_constant_s: Some(tau),
        substep_s: substep,
        rate_limit: false,
        accel_limit: false,
        ..Params::ideal()
    }
}

/// Apply `cmd` for `steps` cycles of `dt`; returns the output after each.
fn drive(sim: &mut ArmSim, cmd: &JointCommand, dt: f64, steps: usize) -> Vec<PlantOutput> {
    let mut out = output_for(sim);
    sim.initial(&mut out).unwrap();
    let mut tick = Tick::new(0, dt);
    let mut all = Vec::new();
    for _ in 0..steps {
        sim.step(&tick, cmd, &mut out).unwrap();
        all.push(out.clone());
        tick = tick.next();
    }
    all
}

fn cmd(values: &[f64]) -> JointCommand {
    let mut c = JointCommand::zeros(values.len());
    c.qd.as_mut_slice().copy_from_slice(values);
    c
}

/// The lag is integrated exactly: a step command c gives v = c (1 - e^{-t/tau}) and
/// q = q0 + c (t - tau (1 - e^{-t/tau})), to rounding, at every cycle end.
#[test]
fn lag_matches_the_exact_exponential_response() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let (tau, c) = (0.05, 0.2);
    let mut sim = ArmSim::new(&arm, &lag_only(tau, 1e-3), &q0, 0, 0).unwrap();
    let outs = drive(&mut sim, &cmd(&[c, 0.0, 0.0, 0.0, 0.0, 0.0, -c]), 0.08, 20);
    for (k, o) in outs.iter().enumerate() {
        let t = (k + 1) as f64 * 0.08;
        let e = (-t / tau).exp();
        assert_relative_eq!(o.actual.qd[0], c * (1.0 - e), epsilon = 1e-12);
        assert_relative_eq!(
            o.actual.q[0],
            q0[0] + c * (t - tau * (1.0 - e)),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            o.actual.q[6],
            q0[6] - c * (t - tau * (1.0 - e)),
            epsilon = 1e-12
        );
        assert_relative_eq!(o.actual.q[3], q0[3], epsilon = 0.0);
    }
}

/// Because each sub-step is exact, the sub-step size does not change the lag's result.
#[test]
fn lag_result_does_not_depend_on_the_substep() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let c = cmd(&[0.3, -0.2, 0.1, 0.05, -0.4, 0.2, 0.0]);
    let coarse = drive(
        &mut ArmSim::new(&arm, &lag_only(0.03, 0.02), &q0, 0, 0).unwrap(),
        &c,
        0.08,
        10,
    );
    let fine = drive(
        &mut ArmSim::new(&arm, &lag_only(0.03, 1e-4), &q0, 0, 0).unwrap(),
        &c,
        0.08,
        10,
    );
    for (a, b) in coarse.iter().zip(&fine) {
        assert_relative_eq!(a.actual.q, b.actual.q, epsilon = 1e-12);
        assert_relative_eq!(a.actual.qd, b.actual.qd, epsilon = 1e-12);
    }
}

/// tau = 0 is no lag at all, and a tau far below the sub-step is stable (no overshoot, no
/// oscillation): the rate equals the command after the first sub-step.
#[test]
fn zero_and_tiny_time_constants_are_exact_and_stable() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let c = 0.25;
    for tau in [0.0, 1e-9, 1e-6, 1e-4] {
        let mut sim = ArmSim::new(&arm, &lag_only(tau, 1e-3), &q0, 0, 0).unwrap();
        let outs = drive(&mut sim, &cmd(&[c, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 0.08, 10);
        for (k, o) in outs.iter().enumerate() {
            let t = (k + 1) as f64 * 0.08;
            assert_relative_eq!(o.actual.qd[0], c, epsilon = 1e-12);
            let expected = q0[0] + c * (t - tau * (1.0 - (-t / tau.max(1e-300)).exp()));
            assert_relative_eq!(o.actual.q[0], expected, epsilon = 1e-12);
        }
    }
}

/// A huge lag is the limit of no motion: with tau = 1e17 s (the 1e20 ms a hostile file gave)
/// the arm does not move. `1 - exp(-h/tau)` rounds to 0 there, which once made the position
/// follow the command with no lag at all (c h per sub-step) while the rate stayed 0.
#[test]
fn a_huge_lag_does_not_move_the_arm() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let c = 0.2;
    for tau in [1e15, 1e17, 1e300] {
        let mut sim = ArmSim::new(&arm, &lag_only(tau, 1e-3), &q0, 0, 0).unwrap();
        let outs = drive(&mut sim, &cmd(&[c, 0.0, 0.0, 0.0, 0.0, 0.0, -c]), 0.08, 100);
        let last = outs.last().unwrap();
        // exactly: q - q0 = c (t - tau (1 - e^{-t/tau})) ~ c t^2 / (2 tau) < 1e-14 rad
        assert!(
            (last.actual.q[0] - q0[0]).abs() < 1e-12,
            "tau {tau}: {}",
            last.actual.q[0] - q0[0]
        );
        assert!((last.actual.q[6] - q0[6]).abs() < 1e-12, "tau {tau}");
        assert!(last.actual.qd[0].abs() < 1e-12, "tau {tau}");
    }
}

/// A long lag that double precision still resolves follows the exact response closely:
/// tau = 1e6 s, where `1 - exp(-h/tau)` (h/tau = 1e-9) keeps only 7 correct digits and the
/// position error of 1e-10 rad per sub-step added up to 2 % of the motion after 8 s.
#[test]
fn a_long_lag_follows_the_exact_response() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let (tau, c) = (1e6, 0.2);
    let mut sim = ArmSim::new(&arm, &lag_only(tau, 1e-3), &q0, 0, 0).unwrap();
    let outs = drive(
        &mut sim,
        &cmd(&[c, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        0.08,
        100,
    );
    let t: f64 = 8.0;
    // c (t - tau (1 - e^{-t/tau})) = c tau (x + expm1(-x)) with x = t / tau, by its series
    let x = t / tau;
    let exact = c * tau * (x * x / 2.0 - x * x * x / 6.0);
    let moved = outs.last().unwrap().actual.q[0] - q0[0];
    assert_relative_eq!(moved, exact, max_relative = 1e-6);
}

/// The rate limit clips the command (flagged); the actual rate never exceeds it.
#[test]
fn rate_limit_clips_and_is_flagged() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let limit = arm.joints()[0].rate_limit_rad_s;
    let p = Params {
        time_constant_s: Some(0.03),
        accel_limit: false,
        ..Params::ideal()
    };
    let p = Params {
        rate_limit: true,
        ..p
    };
    let mut sim = ArmSim::new(&arm, &p, &q0, 0, 0).unwrap();
    let outs = drive(
        &mut sim,
        &cmd(&[2.0 * limit, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
        0.08,
        20,
    );
    for o in &outs {
        assert!(o.actual.qd[0].abs() <= limit * (1.0 + 1e-12));
        assert!(o.flags[0].contains(JointFlags::RATE_LIMITED));
        assert!(!o.flags[1].contains(JointFlags::RATE_LIMITED));
    }
    assert_relative_eq!(outs.last().unwrap().actual.qd[0], limit, epsilon = 1e-9);
}

/// The acceleration limit bounds the rate change per sub-step; with a 30 ms lag and 1 rad/s^2
/// a 0.1 rad/s step is acceleration-limited until v = c - a tau (t = 0.07 s), then follows the
/// lag: for t > 0.07 s, q = c t - 0.00545 rad + a tau^2 e^{-(t - 0.07)/tau} (analytic). The
/// discrete switch from the limit to the lag happens within a sub-step h of the analytic one,
/// with a rate difference of at most a h / 2 lasting about tau: a position error of order
/// a h tau = 3e-5 rad.
#[test]
fn acceleration_limit_shapes_the_step_response() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let a = arm.joints()[0].accel_limit_rad_s2;
    assert_relative_eq!(a, 1.0, epsilon = 1e-5);
    let p = Params {
        time_constant_s: Some(0.03),
        rate_limit: false,
        ..Params::ideal()
    };
    let p = Params {
        accel_limit: true,
        ..p
    };
    let mut sim = ArmSim::new(&arm, &p, &q0, 0, 0).unwrap();
    let dt = 0.01;
    let outs = drive(
        &mut sim,
        &cmd(&[0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        dt,
        200,
    );
    let mut prev = 0.0;
    for (k, o) in outs.iter().enumerate() {
        let t = (k + 1) as f64 * dt;
        let v = o.actual.qd[0];
        assert!(
            v - prev <= a * dt * (1.0 + 1e-9),
            "rate rose by {} in {dt} s",
            v - prev
        );
        prev = v;
        if t < 0.065 {
            assert!(o.flags[0].contains(JointFlags::ACCEL_LIMITED), "t = {t}");
            assert_relative_eq!(v, a * t, epsilon = 1e-4);
        }
        if t > 0.08 {
            assert!(!o.flags[0].contains(JointFlags::ACCEL_LIMITED), "t = {t}");
            let expected = 0.1 * t - 0.00545 + 0.03 * 0.03 * (-(t - 0.07) / 0.03).exp();
            assert_relative_eq!(o.actual.q[0] - q0[0], expected, epsilon = 1e-5);
        }
    }
    // README example: after 2 s, 0.2 - 0.00545 rad
    let q2 = outs[199].actual.q[0] - q0[0];
    assert_relative_eq!(q2, 0.2 - 0.00545, epsilon = 1e-5);
}

/// A wrong-sized or non-finite command is an error, not a NaN state.
#[test]
fn bad_commands_are_errors() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let mut sim = ArmSim::ideal(&arm, &q0).unwrap();
    let mut out = output_for(&sim);
    let e = sim
        .step(&Tick::new(0, 0.08), &JointCommand::zeros(6), &mut out)
        .unwrap_err();
    assert!(matches!(
        e,
        rst_core::ModuleError::DofMismatch {
            expected: 7,
            got: 6
        }
    ));
    let mut c = JointCommand::zeros(7);
    c.qd[2] = f64::NAN;
    let e = sim
        .step(&Tick::new(4, 0.08), &c, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("joint 3") && e.contains("tick 4"), "{e}");
    assert!(out.actual.q.iter().all(|v| v.is_finite()));
}

/// q0 outside a hardstop, or of the wrong length, is rejected naming the joint.
#[test]
fn initial_pose_outside_the_stops_is_rejected() {
    let arm = rst_testkit::k1607();
    let mut q0 = rst_testkit::k1607_center_q();
    q0[3] = 0.1; // joint 4 high stop is 0
    let e = ArmSim::ideal(&arm, &q0).unwrap_err();
    match e {
        rst_core::ModuleError::InvalidParam { field, reason } => {
            assert_eq!(field, "q0[3]");
            assert!(reason.contains("j4_elbow_pitch"), "{reason}");
        }
        other => panic!("{other}"),
    }
    assert!(ArmSim::ideal(&arm, &q0[..6]).is_err());
}

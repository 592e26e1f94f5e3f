//! Sensor corruption (bias, noise, quantization, delay, dropout) and determinism
//! (acceptance 4).

// Test helpers outside `#[test]` functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use approx::assert_relative_eq;
use rst_arm_sim::{arm_seed, output_for, ArmSim, Params};
use rst_core::{JointCommand, JointFlags, Plant, PlantOutput, Tick};

fn sensor_only(p: Params) -> Params {
    Params {
        time_constant_s: Some(0.0),
        rate_limit: false,
        accel_limit: false,
        noise_rad: Some(0.0),
        bias_rad: Some(0.0),
        quantize: false,
        ..p
    }
}

/// A smooth joint-rate command of cycle k.
fn command(k: usize) -> JointCommand {
    let mut c = JointCommand::zeros(7);
    for i in 0..7 {
        c.qd[i] = 0.1 * ((k as f64) * 0.05 * (i + 1) as f64).sin();
    }
    c
}

fn drive(sim: &mut ArmSim, steps: usize, dt: f64) -> (PlantOutput, Vec<PlantOutput>) {
    let mut out = output_for(sim);
    sim.initial(&mut out).unwrap();
    let first = out.clone();
    let mut tick = Tick::new(0, dt);
    let mut all = Vec::new();
    for k in 0..steps {
        sim.step(&tick, &command(k), &mut out).unwrap();
        all.push(out.clone());
        tick = tick.next();
    }
    (first, all)
}

/// Bias is added exactly to every sensed angle, and only to angles.
#[test]
fn bias_is_constant_on_sensed_angles() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let bias = [1e-3, -2e-3, 0.0, 5e-4, 0.0, 0.0, -1e-4];
    let p = sensor_only(Params {
        joint_bias_rad: Some(bias.to_vec()),
        ..Params::default()
    });
    let mut sim = ArmSim::new(&arm, &p, &q0, 0, 0).unwrap();
    let (first, all) = drive(&mut sim, 20, 0.08);
    for o in std::iter::once(&first).chain(&all) {
        for (i, b) in bias.iter().enumerate() {
            assert_relative_eq!(o.sensed.q[i] - o.actual.q[i], *b, epsilon = 1e-12);
            assert_eq!(o.sensed.qd[i], o.actual.qd[i]);
        }
    }
}

/// Quantized angles are whole multiples of the step and within half a step of the truth.
#[test]
fn quantization_gives_multiples_of_the_step() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let step = 1e-3;
    let p = sensor_only(Params {
        quantize: true,
        quantization_rad: Some(step),
        ..Params::default()
    });
    let p = Params {
        quantize: true,
        ..p
    };
    let mut sim = ArmSim::new(&arm, &p, &q0, 0, 0).unwrap();
    let (_, all) = drive(&mut sim, 30, 0.08);
    let mut moved = false;
    for o in &all {
        for (i, q0_i) in q0.iter().enumerate() {
            let s = o.sensed.q[i];
            assert!(
                ((s / step) - (s / step).round()).abs() < 1e-9,
                "{s} is not a multiple of {step}"
            );
            assert!((s - o.actual.q[i]).abs() <= step / 2.0 + 1e-12);
            moved |= (o.actual.q[i] - q0_i).abs() > step;
        }
    }
    assert!(moved);
}

/// Gaussian noise: zero mean and the configured standard deviation (checked on 7 x 2000 samples
/// against 5-sigma bounds of the sample statistics), independent of the rate noise.
#[test]
fn noise_has_the_configured_statistics() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let (sigma, sigma_rate) = (2e-3, 5e-3);
    let p = sensor_only(Params {
        noise_rad: Some(sigma),
        rate_noise_rad_s: sigma_rate,
        ..Params::default()
    });
    let p = Params {
        noise_rad: Some(sigma),
        ..p
    };
    let mut sim = ArmSim::new(&arm, &p, &q0, 99, 0).unwrap();
    let mut out = output_for(&sim);
    sim.initial(&mut out).unwrap();
    let zero = JointCommand::zeros(7);
    let mut tick = Tick::new(0, 0.08);
    let (mut e_q, mut e_r) = (Vec::new(), Vec::new());
    for _ in 0..2000 {
        sim.step(&tick, &zero, &mut out).unwrap();
        for i in 0..7 {
            e_q.push(out.sensed.q[i] - out.actual.q[i]);
            e_r.push(out.sensed.qd[i] - out.actual.qd[i]);
        }
        tick = tick.next();
    }
    for (e, s) in [(&e_q, sigma), (&e_r, sigma_rate)] {
        let n = e.len() as f64;
        let mean = e.iter().sum::<f64>() / n;
        let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert!(mean.abs() < 5.0 * s / n.sqrt(), "mean {mean}");
        // the sample std of a normal has relative std 1/sqrt(2n)
        assert!(
            (var.sqrt() / s - 1.0).abs() < 5.0 / (2.0 * n).sqrt(),
            "std {}",
            var.sqrt()
        );
    }
    // correlation of angle and rate noise is small
    let cov: f64 = e_q.iter().zip(&e_r).map(|(a, b)| a * b).sum::<f64>() / e_q.len() as f64;
    assert!((cov / (sigma * sigma_rate)).abs() < 5.0 / (e_q.len() as f64).sqrt());
}

/// A transport delay of k cycles: the sensed state at step n is the actual state of step n - k
/// (the initial state before that).
#[test]
fn delay_shifts_the_sensed_state_by_k_cycles() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    for k in [0usize, 1, 3] {
        let p = sensor_only(Params {
            delay_cycles: k as u32,
            rate_noise_rad_s: 0.0,
            ..Params::default()
        });
        let mut sim = ArmSim::new(&arm, &p, &q0, 0, 0).unwrap();
        let (first, all) = drive(&mut sim, 25, 0.08);
        for n in 0..all.len() {
            let expected = if n >= k {
                &all[n - k].actual
            } else {
                &first.actual
            };
            assert_eq!(all[n].sensed.q, expected.q, "k {k}, step {n}");
            assert_eq!(all[n].sensed.qd, expected.qd, "k {k}, step {n}");
        }
    }
}

/// Dropout: about the configured fraction of samples is lost; a lost sample holds the last
/// sensed value and is flagged.
#[test]
fn dropout_holds_the_last_value_and_is_flagged() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let prob = 0.3;
    let p = sensor_only(Params {
        dropout_probability: prob,
        ..Params::default()
    });
    let mut sim = ArmSim::new(&arm, &p, &q0, 4, 0).unwrap();
    let (first, all) = drive(&mut sim, 400, 0.08);
    let mut dropped = 0;
    let mut prev = first;
    for o in &all {
        for i in 0..7 {
            if o.flags[i].contains(JointFlags::SENSOR_DROPOUT) {
                dropped += 1;
                assert_eq!(o.sensed.q[i], prev.sensed.q[i]);
                assert_eq!(o.sensed.qd[i], prev.sensed.qd[i]);
            } else {
                assert_eq!(o.sensed.q[i], o.actual.q[i]);
            }
        }
        prev = o.clone();
    }
    let n = (400 * 7) as f64;
    let frac = dropped as f64 / n;
    let sd = (prob * (1.0 - prob) / n).sqrt();
    assert!((frac - prob).abs() < 5.0 * sd, "dropout fraction {frac}");
}

fn corrupted() -> Params {
    Params {
        delay_cycles: 2,
        dropout_probability: 0.1,
        rate_noise_rad_s: 1e-3,
        noise_rad: Some(1e-3),
        ..Params::default()
    }
}

fn bits(outs: &[PlantOutput]) -> Vec<u64> {
    outs.iter()
        .flat_map(|o| {
            o.actual
                .q
                .iter()
                .chain(o.actual.qd.iter())
                .chain(o.sensed.q.iter())
                .chain(o.sensed.qd.iter())
                .map(|v| v.to_bits())
                .chain(o.flags.iter().map(|f| u64::from(f.bits())))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Acceptance 4: the same scenario seed and arm index give bit-identical outputs; another seed
/// or another arm index gives different noise; `initial` replays from the start.
#[test]
fn same_seed_is_bit_identical_and_seeds_differ() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let run = |seed: u64, index: u32| {
        let mut sim = ArmSim::new(&arm, &corrupted(), &q0, seed, index).unwrap();
        assert_eq!(sim.seed(), arm_seed(seed, index));
        assert_eq!(sim.scenario_seed(), seed);
        assert_eq!(sim.arm_index(), index);
        drive(&mut sim, 200, 0.08).1
    };
    let a = run(42, 0);
    assert_eq!(bits(&a), bits(&run(42, 0)));
    let sensed = |o: &[PlantOutput]| -> Vec<u64> {
        o.iter()
            .flat_map(|o| o.sensed.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
            .collect()
    };
    assert_ne!(sensed(&a), sensed(&run(43, 0)));
    assert_ne!(sensed(&a), sensed(&run(42, 1)));
    // The actual motion does not depend on the seed (open loop): only what is sensed does.
    let actual = |o: &[PlantOutput]| -> Vec<u64> {
        o.iter()
            .flat_map(|o| o.actual.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
            .collect()
    };
    assert_eq!(actual(&a), actual(&run(43, 0)));

    // initial() resets the arm and reseeds: a second pass replays the first exactly.
    let mut sim = ArmSim::new(&arm, &corrupted(), &q0, 42, 0).unwrap();
    let first = drive(&mut sim, 200, 0.08).1;
    let second = drive(&mut sim, 200, 0.08).1;
    assert_eq!(bits(&first), bits(&second));
    assert_eq!(bits(&first), bits(&a));
}

/// The ideal arm senses the truth exactly and integrates the command exactly.
#[test]
fn ideal_arm_senses_the_truth() {
    let arm = rst_testkit::k1607();
    let q0 = rst_testkit::k1607_center_q();
    let mut sim = ArmSim::ideal(&arm, &q0).unwrap();
    let (_, all) = drive(&mut sim, 50, 0.08);
    let mut q = q0.clone();
    for (k, o) in all.iter().enumerate() {
        let c = command(k);
        for (i, q_i) in q.iter_mut().enumerate() {
            *q_i += c.qd[i] * 0.08;
            assert_relative_eq!(o.actual.q[i], *q_i, epsilon = 1e-12);
            assert_eq!(o.actual.qd[i], c.qd[i]);
        }
        assert_eq!(o.sensed, o.actual);
        assert!(o.flags.iter().all(|f| f.is_empty()));
    }
}

//! The simulated arm: motor model, hardstops, sensor corruption.

use crate::params::{Params, Settings};
use crate::seed::{arm_seed, chacha_from_seed};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal, StandardUniform};
use rst_core::{
    JointCommand, JointFlags, JointState, Module, ModuleError, Plant, PlantOutput, Tick,
};
use rst_kinematics::ArmModel;

/// Sub-step counts round `dt / substep_s` up, allowing this much floating-point excess.
const SUBSTEP_ROUND_EPS: f64 = 1e-9;

/// A simulated serial arm (the `Plant` role): see the crate documentation for the model.
#[derive(Clone, Debug)]
pub struct ArmSim {
    settings: Settings,
    low: Vec<f64>,
    high: Vec<f64>,
    q0: Vec<f64>,
    /// Actual joint angles \[rad\] and rates \[rad/s\].
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Ring of `delay_cycles + 1` measurements, `dof` values each, flat.
    ring_q: Vec<f64>,
    ring_qd: Vec<f64>,
    head: usize,
    /// The sensed output of the last cycle (held on dropout).
    held_q: Vec<f64>,
    held_qd: Vec<f64>,
    rng: ChaCha8Rng,
    scenario_seed: u64,
    arm_index: u32,
    seed: u64,
}

impl ArmSim {
    /// A simulated `model` at rest at `q0` \[rad\], with `params`, its random generator derived
    /// from the scenario seed and the arm's index (see [`crate::arm_seed`]).
    /// Errors: invalid params (naming the field), `q0` of the wrong length, not finite or
    /// outside the hardstops (field `q0[i]`).
    pub fn new(
        model: &ArmModel,
        params: &Params,
        q0: &[f64],
        scenario_seed: u64,
        arm_index: u32,
    ) -> Result<Self, ModuleError> {
        let settings = params.resolve(model)?;
        let n = model.dof();
        if q0.len() != n {
            return Err(ModuleError::DofMismatch {
                expected: n,
                got: q0.len(),
            });
        }
        for (i, (q, j)) in q0.iter().zip(model.joints()).enumerate() {
            if !q.is_finite() || *q < j.low_rad || *q > j.high_rad {
                return Err(ModuleError::InvalidParam {
                    field: format!("q0[{i}]"),
                    reason: format!(
                        "joint {} initial angle {} rad ({} deg) is not within its hardstops \
                         [{}, {}] deg",
                        j.name,
                        q,
                        q.to_degrees(),
                        j.low_rad.to_degrees(),
                        j.high_rad.to_degrees()
                    ),
                });
            }
        }
        let slots = settings.delay_cycles as usize + 1;
        let seed = arm_seed(scenario_seed, arm_index);
        let mut sim = Self {
            low: model.joints().iter().map(|j| j.low_rad).collect(),
            high: model.joints().iter().map(|j| j.high_rad).collect(),
            q0: q0.to_vec(),
            q: q0.to_vec(),
            qd: vec![0.0; n],
            ring_q: vec![0.0; slots * n],
            ring_qd: vec![0.0; slots * n],
            head: 0,
            held_q: vec![0.0; n],
            held_qd: vec![0.0; n],
            rng: chacha_from_seed(seed),
            settings,
            scenario_seed,
            arm_index,
            seed,
        };
        sim.reset();
        Ok(sim)
    }

    /// The ideal arm at `q0` (see [`Params::ideal`]); seed 0, arm 0 (it draws no numbers).
    pub fn ideal(model: &ArmModel, q0: &[f64]) -> Result<Self, ModuleError> {
        Self::new(model, &Params::ideal(), q0, 0, 0)
    }

    /// The resolved settings (every default filled in), for recording.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The seed of this arm's generator, derived from the scenario seed and the arm index.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The scenario seed this arm's seed was derived from.
    pub fn scenario_seed(&self) -> u64 {
        self.scenario_seed
    }

    /// The arm's index in the scenario.
    pub fn arm_index(&self) -> u32 {
        self.arm_index
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// The actual joint angles now \[rad\].
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// The actual joint rates now \[rad/s\].
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }

    /// Back to rest at `q0`, the generator reseeded, the delay line filled with one measurement
    /// of `q0`. Allocates nothing.
    pub fn reset(&mut self) {
        self.q.copy_from_slice(&self.q0);
        self.qd.iter_mut().for_each(|v| *v = 0.0);
        self.rng = chacha_from_seed(self.seed);
        self.head = 0;
        self.measure();
        let n = self.dof();
        let slots = self.settings.delay_cycles as usize + 1;
        for s in 1..slots {
            self.ring_q.copy_within(0..n, s * n);
            self.ring_qd.copy_within(0..n, s * n);
        }
        self.held_q.copy_from_slice(&self.ring_q[0..n]);
        self.held_qd.copy_from_slice(&self.ring_qd[0..n]);
    }

    /// Write a measurement of the actual state into the ring slot `head`.
    fn measure(&mut self) {
        let n = self.dof();
        let base = self.head * n;
        let s = &self.settings;
        for i in 0..n {
            let mut m = self.q[i] + s.bias_rad[i];
            if s.noise_rad > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                m += s.noise_rad * z;
            }
            if s.quantization_rad > 0.0 {
                m = (m / s.quantization_rad).round() * s.quantization_rad;
            }
            let mut r = self.qd[i];
            if s.rate_noise_rad_s > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                r += s.rate_noise_rad_s * z;
            }
            self.ring_q[base + i] = m;
            self.ring_qd[base + i] = r;
        }
    }

    fn write_output(&self, out: &mut PlantOutput) {
        out.actual.q.as_mut_slice().copy_from_slice(&self.q);
        out.actual.qd.as_mut_slice().copy_from_slice(&self.qd);
        out.sensed.q.as_mut_slice().copy_from_slice(&self.held_q);
        out.sensed.qd.as_mut_slice().copy_from_slice(&self.held_qd);
    }

    fn stop_flags(&self, i: usize) -> JointFlags {
        if self.q[i] <= self.low[i] {
            JointFlags::AT_LOW_STOP
        } else if self.q[i] >= self.high[i] {
            JointFlags::AT_HIGH_STOP
        } else {
            JointFlags::default()
        }
    }

    fn check_output(&self, out: &PlantOutput) -> Result<(), ModuleError> {
        let n = self.dof();
        for got in [
            out.actual.q.len(),
            out.actual.qd.len(),
            out.sensed.q.len(),
            out.sensed.qd.len(),
            out.flags.len(),
        ] {
            if got != n {
                return Err(ModuleError::DofMismatch { expected: n, got });
            }
        }
        Ok(())
    }

    /// Integrate joint `i` under the (rate-limited) command `c` \[rad/s\] over `substeps`
    /// sub-steps of `h` seconds; returns the flags of the joint for the period.
    fn integrate_joint(
        &mut self,
        i: usize,
        c: f64,
        substeps: usize,
        h: f64,
        (decay, rise): (f64, f64),
    ) -> JointFlags {
        let tau = self.settings.time_constant_s;
        let max_dv = self.settings.accel_limits_rad_s2[i] * h;
        let (low, high) = (self.low[i], self.high[i]);
        let mut flags = JointFlags::default();
        let mut q = self.q[i];
        let mut v = self.qd[i];
        let mut on_stop = q <= low || q >= high;
        for _ in 0..substeps {
            // Exact first-order lag over the sub-step for a constant command:
            // v(h) = c + (v0 - c) e^{-h/tau}, q(h) = q0 + c h + (v0 - c) tau (1 - e^{-h/tau}).
            let v_lag = c + (v - c) * decay;
            let dv = v_lag - v;
            let (v_new, dq) = if dv.abs() > max_dv {
                // Acceleration limit: constant acceleration +-a over the sub-step.
                flags.insert(JointFlags::ACCEL_LIMITED);
                let v_new = v + max_dv.copysign(dv);
                (v_new, 0.5 * (v + v_new) * h)
            } else {
                (v_lag, c * h + (v - c) * tau * rise)
            };
            let mut q_new = q + dq;
            let mut v_new = v_new;
            if q_new >= high || q_new <= low {
                q_new = q_new.clamp(low, high);
                v_new = 0.0;
                if !on_stop {
                    flags.insert(JointFlags::HIT_STOP);
                }
                on_stop = true;
            } else {
                on_stop = false;
            }
            q = q_new;
            v = v_new;
        }
        self.q[i] = q;
        self.qd[i] = v;
        flags
    }
}

impl Module for ArmSim {
    fn kind(&self) -> &'static str {
        "arm_sim"
    }
}

impl Plant for ArmSim {
    fn initial(&mut self, out: &mut PlantOutput) -> Result<(), ModuleError> {
        self.check_output(out)?;
        self.reset();
        self.write_output(out);
        for i in 0..self.dof() {
            out.flags[i] = self.stop_flags(i);
        }
        Ok(())
    }

    fn step(
        &mut self,
        tick: &Tick,
        cmd: &JointCommand,
        out: &mut PlantOutput,
    ) -> Result<(), ModuleError> {
        let n = self.dof();
        if cmd.qd.len() != n {
            return Err(ModuleError::DofMismatch {
                expected: n,
                got: cmd.qd.len(),
            });
        }
        self.check_output(out)?;
        if let Some(i) = cmd.qd.iter().position(|v| !v.is_finite()) {
            return Err(ModuleError::Failed {
                kind: "arm_sim",
                message: format!(
                    "tick {}: commanded rate of joint {} is not finite: {}",
                    tick.index,
                    i + 1,
                    cmd.qd[i]
                ),
            });
        }
        let dt = tick.dt_s;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ModuleError::Failed {
                kind: "arm_sim",
                message: format!("tick {}: period must be > 0, got {dt}", tick.index),
            });
        }
        let substeps = ((dt / self.settings.substep_s) - SUBSTEP_ROUND_EPS)
            .ceil()
            .max(1.0) as usize;
        let h = dt / substeps as f64;
        let tau = self.settings.time_constant_s;
        // e^{-h/tau} and 1 - e^{-h/tau}, the second by expm1: with a huge lag (h/tau below
        // 1e-16) `1 - exp` rounds to 0 and the position would follow the command with no lag
        let (decay, rise) = if tau > 0.0 {
            ((-h / tau).exp(), -(-h / tau).exp_m1())
        } else {
            (0.0, 1.0)
        };
        for i in 0..n {
            let limit = self.settings.rate_limits_rad_s[i];
            let mut c = cmd.qd[i];
            let mut flags = JointFlags::default();
            if c.abs() > limit {
                c = limit.copysign(c);
                flags.insert(JointFlags::RATE_LIMITED);
            }
            flags.insert(self.integrate_joint(i, c, substeps, h, (decay, rise)));
            flags.insert(self.stop_flags(i));
            out.flags[i] = flags;
        }
        // Sensor: measure now, deliver the measurement of `delay_cycles` cycles ago.
        let slots = self.settings.delay_cycles as usize + 1;
        self.measure();
        let oldest = (self.head + 1) % slots;
        self.head = oldest;
        let p = self.settings.dropout_probability;
        let base = oldest * n;
        for i in 0..n {
            if p > 0.0 {
                let u: f64 = StandardUniform.sample(&mut self.rng);
                if u < p {
                    out.flags[i].insert(JointFlags::SENSOR_DROPOUT);
                    continue;
                }
            }
            self.held_q[i] = self.ring_q[base + i];
            self.held_qd[i] = self.ring_qd[base + i];
        }
        self.write_output(out);
        Ok(())
    }
}

/// A zeroed output sized for `sim` (allocates; build it once, before the loop).
pub fn output_for(sim: &ArmSim) -> PlantOutput {
    PlantOutput {
        actual: JointState::zeros(sim.dof()),
        sensed: JointState::zeros(sim.dof()),
        flags: vec![JointFlags::default(); sim.dof()],
    }
}

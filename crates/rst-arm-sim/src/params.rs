//! Parameters of the simulated arm (SI) and their resolution against the arm model.

use rst_core::fmt::short;
use rst_core::limits;
use rst_core::ModuleError;
use rst_kinematics::ArmModel;
use serde::{Deserialize, Serialize};

/// Largest transport delay accepted \[cycles\] (bounds the preallocated ring buffer).
pub const MAX_DELAY_CYCLES: u32 = 10_000;

/// Parameters of [`crate::ArmSim`], SI. Fields left `None` take the model file's `motor` and
/// `sensor` defaults (`ArmModel::plant_defaults()`, labelled there as assumptions: no public
/// RRC motor or sensor data exists). `Params::default()` is "everything from the model, no
/// delay, no dropout"; [`Params::ideal`] turns every imperfection off.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// First-order motor lag time constant \[s\], >= 0 (0 = no lag). Default: the model's
    /// `motor.time_constant_ms`.
    #[serde(default)]
    pub time_constant_s: Option<f64>,
    /// Internal integration sub-step \[s\], > 0. Default 1e-3 (1 kHz). Each control period is
    /// split into `ceil(dt / substep_s)` equal sub-steps.
    #[serde(default = "default_substep")]
    pub substep_s: f64,
    /// Apply each joint's rate limit (`rate_limit_deg_s` of the model). Default true.
    #[serde(default = "yes")]
    pub rate_limit: bool,
    /// Apply each joint's acceleration limit (`accel_limit_deg_s2` of the model, none when the
    /// model gives none). Default true.
    #[serde(default = "yes")]
    pub accel_limit: bool,
    /// Standard deviation of Gaussian noise on each sensed joint angle \[rad\], >= 0. Default:
    /// the model's `sensor.noise_deg`.
    #[serde(default)]
    pub noise_rad: Option<f64>,
    /// Standard deviation of Gaussian noise on each sensed joint rate \[rad/s\], >= 0. Default 0.
    #[serde(default)]
    pub rate_noise_rad_s: f64,
    /// Constant bias added to every sensed joint angle \[rad\]. Default: the model's
    /// `sensor.bias_deg`. Overridden per joint by `joint_bias_rad`.
    #[serde(default)]
    pub bias_rad: Option<f64>,
    /// Per-joint constant bias \[rad\], base to tip, one per joint; replaces `bias_rad`.
    #[serde(default)]
    pub joint_bias_rad: Option<Vec<f64>>,
    /// Quantize sensed joint angles (encoder resolution). Default true; with the model's
    /// quantization of 0 there is none.
    #[serde(default = "yes")]
    pub quantize: bool,
    /// Encoder quantization step \[rad\], > 0 when given. Default: the model's
    /// `sensor.quantization_deg` (0 there = none).
    #[serde(default)]
    pub quantization_rad: Option<f64>,
    /// Transport delay of the sensed state \[control cycles\]. Default 0.
    #[serde(default)]
    pub delay_cycles: u32,
    /// Probability in [0, 1) that a joint's sensed sample is lost in a cycle (the last value is
    /// held and `SENSOR_DROPOUT` is flagged). Default 0.
    #[serde(default)]
    pub dropout_probability: f64,
}

/// The shortest integration sub-step \[s\]: 1 us.
pub const MIN_SUBSTEP_S: f64 = 1e-6;

fn default_substep() -> f64 {
    1e-3
}

fn yes() -> bool {
    true
}

impl Default for Params {
    fn default() -> Self {
        Self {
            time_constant_s: None,
            substep_s: default_substep(),
            rate_limit: true,
            accel_limit: true,
            noise_rad: None,
            rate_noise_rad_s: 0.0,
            bias_rad: None,
            joint_bias_rad: None,
            quantize: true,
            quantization_rad: None,
            delay_cycles: 0,
            dropout_probability: 0.0,
        }
    }
}

fn invalid(field: &str, reason: String) -> ModuleError {
    ModuleError::InvalidParam {
        field: field.to_string(),
        reason,
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), ModuleError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be finite and >= 0, got {}", rst_core::fmt::short(v)),
        ))
    }
}

impl Params {
    /// The ideal arm: no lag, no rate or acceleration limits, no noise, bias, quantization,
    /// delay or dropout. The joint rate is the commanded rate; hardstops remain (they are
    /// geometry).
    pub fn ideal() -> Self {
        Self {
            time_constant_s: Some(0.0),
            substep_s: default_substep(),
            rate_limit: false,
            accel_limit: false,
            noise_rad: Some(0.0),
            rate_noise_rad_s: 0.0,
            bias_rad: Some(0.0),
            joint_bias_rad: None,
            quantize: false,
            quantization_rad: None,
            delay_cycles: 0,
            dropout_probability: 0.0,
        }
    }

    /// Check every field given; errors name the field (`time_constant_s`, ...).
    pub fn validate(&self) -> Result<(), ModuleError> {
        if let Some(t) = self.time_constant_s {
            non_negative("time_constant_s", t)?;
        }
        // a bound on the work of one cycle: at most a million sub-steps per simulated second
        if !(self.substep_s.is_finite() && self.substep_s >= MIN_SUBSTEP_S) {
            return Err(invalid(
                "substep_s",
                format!(
                    "must be at least {MIN_SUBSTEP_S:e} s, got {}",
                    short(self.substep_s)
                ),
            ));
        }
        let range =
            |field: &str, check: Result<(), String>| check.map_err(|reason| invalid(field, reason));
        if let Some(n) = self.noise_rad {
            range("noise_rad", limits::angle_rad(n))?;
            non_negative("noise_rad", n)?;
        }
        range(
            "rate_noise_rad_s",
            limits::angular_speed_rad_s(self.rate_noise_rad_s),
        )?;
        non_negative("rate_noise_rad_s", self.rate_noise_rad_s)?;
        if let Some(b) = self.bias_rad {
            range("bias_rad", limits::angle_rad(b))?;
        }
        if let Some(bs) = &self.joint_bias_rad {
            for (i, b) in bs.iter().enumerate() {
                range(&format!("joint_bias_rad[{i}]"), limits::angle_rad(*b))?;
            }
        }
        if let Some(q) = self.quantization_rad {
            range("quantization_rad", limits::angle_rad(q))?;
            if q <= 0.0 {
                return Err(invalid(
                    "quantization_rad",
                    format!(
                        "quantization step must be > 0 (set `quantize: false` to turn \
                         quantization off), got {}",
                        rst_core::fmt::short(q)
                    ),
                ));
            }
        }
        if self.delay_cycles > MAX_DELAY_CYCLES {
            return Err(invalid(
                "delay_cycles",
                format!(
                    "must be at most {MAX_DELAY_CYCLES}, got {}",
                    self.delay_cycles
                ),
            ));
        }
        let p = self.dropout_probability;
        if !(p.is_finite() && (0.0..1.0).contains(&p)) {
            return Err(invalid(
                "dropout_probability",
                format!("must be in [0, 1), got {}", rst_core::fmt::short(p)),
            ));
        }
        Ok(())
    }

    /// Validate and resolve against `model`: every default filled in, SI.
    pub fn resolve(&self, model: &ArmModel) -> Result<Settings, ModuleError> {
        self.validate()?;
        let d = model.plant_defaults();
        let n = model.dof();
        let bias_rad = match &self.joint_bias_rad {
            Some(bs) if bs.len() != n => {
                return Err(invalid(
                    "joint_bias_rad",
                    format!("{} values for an arm of {n} joints", bs.len()),
                ))
            }
            Some(bs) => bs.clone(),
            None => vec![self.bias_rad.unwrap_or(d.bias_rad); n],
        };
        let quantization_rad = if self.quantize {
            self.quantization_rad.unwrap_or(d.quantization_rad)
        } else {
            0.0
        };
        Ok(Settings {
            time_constant_s: self.time_constant_s.unwrap_or(d.time_constant_s),
            substep_s: self.substep_s,
            rate_limits_rad_s: model
                .joints()
                .iter()
                .map(|j| {
                    if self.rate_limit {
                        j.rate_limit_rad_s
                    } else {
                        f64::INFINITY
                    }
                })
                .collect(),
            accel_limits_rad_s2: model
                .joints()
                .iter()
                .map(|j| {
                    if self.accel_limit {
                        j.accel_limit_rad_s2
                    } else {
                        f64::INFINITY
                    }
                })
                .collect(),
            noise_rad: self.noise_rad.unwrap_or(d.noise_rad),
            rate_noise_rad_s: self.rate_noise_rad_s,
            bias_rad,
            quantization_rad,
            delay_cycles: self.delay_cycles,
            dropout_probability: self.dropout_probability,
        })
    }
}

/// The resolved settings of a simulated arm, SI, every default filled in (for recording).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Motor lag time constant \[s\] (0 = none).
    pub time_constant_s: f64,
    /// Integration sub-step \[s\] (upper bound; the period is split evenly).
    pub substep_s: f64,
    /// Per-joint rate limits \[rad/s\] (infinite = none).
    pub rate_limits_rad_s: Vec<f64>,
    /// Per-joint acceleration limits \[rad/s^2\] (infinite = none).
    pub accel_limits_rad_s2: Vec<f64>,
    /// Sensed angle noise standard deviation \[rad\].
    pub noise_rad: f64,
    /// Sensed rate noise standard deviation \[rad/s\].
    pub rate_noise_rad_s: f64,
    /// Per-joint sensed angle bias \[rad\].
    pub bias_rad: Vec<f64>,
    /// Encoder quantization step \[rad\] (0 = none).
    pub quantization_rad: f64,
    /// Transport delay \[cycles\].
    pub delay_cycles: u32,
    /// Per-joint, per-cycle dropout probability.
    pub dropout_probability: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(e: ModuleError) -> String {
        match e {
            ModuleError::InvalidParam { field, .. } => field,
            other => panic!("not an InvalidParam: {other}"),
        }
    }

    #[test]
    fn bad_params_name_their_field() {
        let cases: Vec<(Params, &str)> = vec![
            (
                Params {
                    time_constant_s: Some(-0.01),
                    ..Params::default()
                },
                "time_constant_s",
            ),
            (
                Params {
                    time_constant_s: Some(f64::NAN),
                    ..Params::default()
                },
                "time_constant_s",
            ),
            (
                Params {
                    substep_s: 0.0,
                    ..Params::default()
                },
                "substep_s",
            ),
            (
                Params {
                    noise_rad: Some(-1e-4),
                    ..Params::default()
                },
                "noise_rad",
            ),
            (
                Params {
                    rate_noise_rad_s: f64::INFINITY,
                    ..Params::default()
                },
                "rate_noise_rad_s",
            ),
            (
                Params {
                    bias_rad: Some(f64::NAN),
                    ..Params::default()
                },
                "bias_rad",
            ),
            (
                Params {
                    joint_bias_rad: Some(vec![0.0, f64::NAN]),
                    ..Params::default()
                },
                "joint_bias_rad[1]",
            ),
            (
                Params {
                    quantization_rad: Some(0.0),
                    ..Params::default()
                },
                "quantization_rad",
            ),
            (
                Params {
                    quantization_rad: Some(-1e-4),
                    ..Params::default()
                },
                "quantization_rad",
            ),
            (
                Params {
                    delay_cycles: MAX_DELAY_CYCLES + 1,
                    ..Params::default()
                },
                "delay_cycles",
            ),
            (
                Params {
                    dropout_probability: 1.0,
                    ..Params::default()
                },
                "dropout_probability",
            ),
            (
                Params {
                    dropout_probability: -0.1,
                    ..Params::default()
                },
                "dropout_probability",
            ),
        ];
        for (p, field) in cases {
            let e = p.validate().unwrap_err();
            assert!(e.to_string().contains(field), "{e}");
            assert_eq!(field_of(e), field);
        }
        assert!(Params::default().validate().is_ok());
        assert!(Params::ideal().validate().is_ok());
    }

    #[test]
    fn defaults_come_from_the_model() {
        let arm = rst_testkit::k1607();
        let s = Params::default().resolve(&arm).unwrap();
        let d = arm.plant_defaults();
        assert_eq!(s.time_constant_s, d.time_constant_s);
        assert_eq!(s.noise_rad, d.noise_rad);
        assert_eq!(s.quantization_rad, d.quantization_rad);
        assert_eq!(s.bias_rad, vec![d.bias_rad; 7]);
        assert_eq!(s.rate_limits_rad_s[0], arm.joints()[0].rate_limit_rad_s);
        approx::assert_relative_eq!(s.time_constant_s, 0.03, epsilon = 1e-12);
        let ideal = Params::ideal().resolve(&arm).unwrap();
        assert_eq!(ideal.time_constant_s, 0.0);
        assert_eq!(ideal.quantization_rad, 0.0);
        assert!(ideal.rate_limits_rad_s.iter().all(|r| r.is_infinite()));
        let e = Params {
            joint_bias_rad: Some(vec![0.0; 6]),
            ..Params::default()
        }
        .resolve(&arm)
        .unwrap_err();
        assert_eq!(field_of(e), "joint_bias_rad");
    }

    #[test]
    fn params_parse_from_ron_and_reject_unknown_fields() {
        let p: Params = ron::from_str("(time_constant_s: Some(0.02), delay_cycles: 1)").unwrap();
        assert_eq!(p.time_constant_s, Some(0.02));
        assert_eq!(p.delay_cycles, 1);
        assert_eq!(p.substep_s, 1e-3);
        let e = ron::from_str::<Params>("(time_constant: 0.02)").unwrap_err();
        assert!(e.to_string().contains("time_constant"), "{e}");
    }
}

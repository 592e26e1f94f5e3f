//! Configuration of the null-space resolver, as written in a scenario's RON file.

use rst_core::ModuleError;
use serde::{Deserialize, Serialize};

/// Per-joint weights `w_i` of the joint-centering criterion `H(q) = 1/2 sum_i w_i (q_i - c_i)^2`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum CenterWeights {
    /// `w_i = 1`: every radian off center counts the same.
    Unity,
    /// `w_i = (h_min / h_i)^2`, `h_i` the half range of joint `i` (hardstop to hardstop, clipped
    /// to +/- 2 pi) and `h_min` the smallest of them: Liegeois' normalisation of each deviation
    /// by its joint's range, scaled so that the tightest joint has weight 1. The default.
    #[default]
    RangeNormalized,
    /// One weight per joint, base to tip, each finite and >= 0 (0 = that joint is not pulled).
    Constant(Vec<f64>),
}

/// Parameters of [`crate::Nullspace`]. Every field has a default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Params {
    /// Gain `k` of the gradient step `z = -k grad H` [1/s], >= 0 (0 = plain pseudoinverse);
    /// with unit weights a joint alone would approach its center with time constant `1/k`.
    /// Default 0.5.
    pub gain_per_s: f64,
    /// The per-joint weights of `H`; default `RangeNormalized`.
    pub weights: CenterWeights,
    /// Smallest singular value of `J` below which the pseudoinverse is damped (KDL's wdls rule,
    /// as in `rst-resolve`), >= 0; default 0.04.
    pub damping_threshold: f64,
    /// Damping factor at a singularity, >= 0; default 0.04.
    pub max_damping: f64,
    /// Condition number of `J` flagged `near_singular`, > 1; default 100.
    pub condition_warning: f64,
    /// Relative residual of the primary task flagged `residual`, > 0; default 1e-6.
    pub residual_tolerance: f64,
    /// Scale the whole rate vector down to the model's rate limits; default true.
    pub limit_rates: bool,
    /// A joint within this distance of a hardstop is at it \[rad\], >= 0; default 1e-3.
    pub stop_tolerance_rad: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            gain_per_s: 0.5,
            weights: CenterWeights::RangeNormalized,
            damping_threshold: 0.04,
            max_damping: 0.04,
            condition_warning: 100.0,
            residual_tolerance: 1e-6,
            limit_rates: true,
            stop_tolerance_rad: 1e-3,
        }
    }
}

fn invalid(field: &str, reason: String) -> ModuleError {
    ModuleError::InvalidParam {
        field: field.to_string(),
        reason,
    }
}

fn at_least(field: &str, v: f64, min: f64) -> Result<(), ModuleError> {
    if v.is_finite() && v >= min {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!(
                "must be finite and >= {min}, got {}",
                rst_core::fmt::short(v)
            ),
        ))
    }
}

impl Params {
    /// Check the values that do not depend on the arm (the number of constant weights is
    /// checked by [`crate::Nullspace::new`]).
    pub fn validate(&self) -> Result<(), ModuleError> {
        at_least("gain_per_s", self.gain_per_s, 0.0)?;
        if let CenterWeights::Constant(w) = &self.weights {
            for (i, v) in w.iter().enumerate() {
                at_least(&format!("weights[{i}]"), *v, 0.0)?;
            }
        }
        rst_resolve::shared::check_tolerances(
            self.damping_threshold,
            self.max_damping,
            self.condition_warning,
            self.residual_tolerance,
            self.stop_tolerance_rad,
        )
    }
}

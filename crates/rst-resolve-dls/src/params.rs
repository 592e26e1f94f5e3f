//! Configuration of the damped-least-squares resolver, as written in a scenario's RON file.

use rst_core::ModuleError;
use serde::{Deserialize, Serialize};

/// Parameters of [`crate::Dls`]. Every field has a default, so `Dls()` is the
/// damped law with `damping: 0.05` and `Dls(damping: 0)` the pseudoinverse.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Params {
    /// Damping factor `lambda` >= 0, in the units of the Jacobian's singular values (m/rad on
    /// linear rows, 1 on angular rows); every singular value `sigma` is inverted as
    /// `sigma / (sigma^2 + lambda^2)`. 0 gives the Moore-Penrose pseudoinverse. Default 0.05.
    pub damping: f64,
    /// With `damping = 0`: singular values at or below `rank_tolerance * sigma_max` are treated
    /// as zero (truncated pseudoinverse), in `[0, 1)`, dimensionless; default 1e-6.
    pub rank_tolerance: f64,
    /// Condition number of the Jacobian above which the cycle is flagged `near_singular`, > 1;
    /// default 100.
    pub condition_warning: f64,
    /// Relative residual `|J qd - x_dot| / |x_dot|` (before rate scaling) above which the cycle
    /// is flagged `residual`, > 0; default 1e-6.
    pub residual_tolerance: f64,
    /// Scale the whole rate vector down to the model's rate limits; default true.
    pub limit_rates: bool,
    /// A joint within this distance of a hardstop is at it \[rad\], >= 0; default 1e-3.
    pub stop_tolerance_rad: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            damping: 0.05,
            rank_tolerance: 1e-6,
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

impl Params {
    /// Check every value.
    pub fn validate(&self) -> Result<(), ModuleError> {
        let finite_at_least = |field: &str, v: f64, min: f64| {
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
        };
        finite_at_least("damping", self.damping, 0.0)?;
        finite_at_least("rank_tolerance", self.rank_tolerance, 0.0)?;
        if self.rank_tolerance >= 1.0 {
            return Err(invalid(
                "rank_tolerance",
                format!(
                    "must be below 1, got {}",
                    rst_core::fmt::short(self.rank_tolerance)
                ),
            ));
        }
        if !(self.condition_warning.is_finite() && self.condition_warning > 1.0) {
            return Err(invalid(
                "condition_warning",
                format!(
                    "must be finite and > 1, got {}",
                    rst_core::fmt::short(self.condition_warning)
                ),
            ));
        }
        if !(self.residual_tolerance.is_finite() && self.residual_tolerance > 0.0) {
            return Err(invalid(
                "residual_tolerance",
                format!(
                    "must be finite and > 0, got {}",
                    rst_core::fmt::short(self.residual_tolerance)
                ),
            ));
        }
        finite_at_least("stop_tolerance_rad", self.stop_tolerance_rad, 0.0)?;
        Ok(())
    }
}

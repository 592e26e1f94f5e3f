//! Configuration of the minimum-travel resolver, as written in a scenario's RON file.

use rst_core::ModuleError;
use serde::{Deserialize, Serialize};

/// Parameters of [`crate::MinTravel`]. Every field has a default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Params {
    /// Reweighted solves after the first (unity) one, 0 to 20; default 4. 0 is Whitney's law
    /// with unit weights.
    pub iterations: u32,
    /// The smoothing `eps` of the weights, as a fraction of the largest rate of the previous
    /// solve, > 0 and <= 1; default 0.05. Smaller approaches the least total rate more closely
    /// and conditions the weighted solve worse (weight ratios up to `1 + 1/eps`).
    pub epsilon_fraction: f64,
    /// Smallest singular value of the weighted Jacobian below which the solve is damped (as
    /// `rst-resolve`), >= 0; default 0.04.
    pub damping_threshold: f64,
    /// Damping factor at a singularity, >= 0; default 0.04.
    pub max_damping: f64,
    /// Condition number of `J` flagged `near_singular`, > 1; default 100.
    pub condition_warning: f64,
    /// Relative residual flagged `residual`, > 0; default 1e-6.
    pub residual_tolerance: f64,
    /// Scale the whole rate vector down to the model's rate limits; default true.
    pub limit_rates: bool,
    /// A joint within this distance of a hardstop is at it \[rad\], >= 0; default 1e-3.
    pub stop_tolerance_rad: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            iterations: 4,
            epsilon_fraction: 0.05,
            damping_threshold: 0.04,
            max_damping: 0.04,
            condition_warning: 100.0,
            residual_tolerance: 1e-6,
            limit_rates: true,
            stop_tolerance_rad: 1e-3,
        }
    }
}

fn check(field: &str, ok: bool, rule: &str, v: f64) -> Result<(), ModuleError> {
    if ok {
        Ok(())
    } else {
        Err(ModuleError::InvalidParam {
            field: field.into(),
            reason: format!("must be {rule}, got {}", rst_core::fmt::short(v)),
        })
    }
}

impl Params {
    /// Check every value.
    pub fn validate(&self) -> Result<(), ModuleError> {
        check(
            "iterations",
            self.iterations <= 20,
            "at most 20",
            f64::from(self.iterations),
        )?;
        check(
            "epsilon_fraction",
            self.epsilon_fraction > 0.0 && self.epsilon_fraction <= 1.0,
            "in (0, 1]",
            self.epsilon_fraction,
        )?;
        rst_resolve::shared::check_tolerances(
            self.damping_threshold,
            self.max_damping,
            self.condition_warning,
            self.residual_tolerance,
            self.stop_tolerance_rad,
        )
    }
}

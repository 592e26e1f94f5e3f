//! Configuration of the QP resolver, as written in a scenario's RON file.

use rst_core::ModuleError;
use rst_resolve::Weighting;
use serde::{Deserialize, Serialize};

/// Parameters of `rst_resolve_qp::Qp` (feature `solver`). Every field has a default (`Qp()`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Params {
    /// The weighting `A` of the least-norm objective `qd^T A qd / 2`, as Whitney's
    /// (`rst_resolve::Weighting`: `Unity`, `Constant([..])`, `Dynamic()`, `JointLimit()`,
    /// `Inertia`); default `Unity`.
    pub weights: Weighting,
    /// Bound each joint rate by the model's `rate_limit_deg_s`; default true.
    pub limit_rates: bool,
    /// Bound each joint rate so that one control period does not carry the joint past its
    /// stop less `margin_deg`; default true.
    pub limit_positions: bool,
    /// Distance from each hardstop that a joint may not enter in one period \[deg\], finite and
    /// >= 0; default 1. A joint already inside it may stay or move out, never further in.
    pub margin_deg: f64,
    /// Smallest singular value of the weighted Jacobian below which Whitney's solve is damped
    /// (as `rst-resolve`), >= 0; default 0.04.
    pub damping_threshold: f64,
    /// Damping factor at a singularity, >= 0; default 0.04.
    pub max_damping: f64,
    /// Condition number of `J` flagged `near_singular`, > 1; default 100.
    pub condition_warning: f64,
    /// Relative residual flagged `residual`, > 0; default 1e-6.
    pub residual_tolerance: f64,
    /// A joint within this distance of a hardstop is at it \[rad\], >= 0; default 1e-3.
    pub stop_tolerance_rad: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            weights: Weighting::Unity,
            limit_rates: true,
            limit_positions: true,
            margin_deg: 1.0,
            damping_threshold: 0.04,
            max_damping: 0.04,
            condition_warning: 100.0,
            residual_tolerance: 1e-6,
            stop_tolerance_rad: 1e-3,
        }
    }
}

impl Params {
    /// Check every value that does not depend on the arm (constant weights are checked
    /// against the dof by `Qp::new`).
    pub fn validate(&self) -> Result<(), ModuleError> {
        if !(self.margin_deg.is_finite() && self.margin_deg >= 0.0) {
            return Err(ModuleError::InvalidParam {
                field: "margin_deg".into(),
                reason: format!(
                    "must be finite and >= 0, got {}",
                    rst_core::fmt::short(self.margin_deg)
                ),
            });
        }
        self.whitney().validate()
    }

    /// The parameters of the inner Whitney solve: the same weights, damping and tolerances,
    /// no rate scaling (the bounds replace it), no locking.
    pub fn whitney(&self) -> rst_resolve::Params {
        rst_resolve::Params {
            weights: self.weights.clone(),
            damping_threshold: self.damping_threshold,
            max_damping: self.max_damping,
            condition_warning: self.condition_warning,
            residual_tolerance: self.residual_tolerance,
            limit_rates: false,
            stop_tolerance_rad: self.stop_tolerance_rad,
            lock_at_stop: false,
        }
    }
}

//! Configuration of the gradient-projection resolver, as written in a scenario's RON file.

use rst_core::ModuleError;
use serde::{Deserialize, Serialize};

/// A secondary criterion `H(q)` the redundancy is spent on; the step is `z = -k grad H`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum Criterion {
    /// Distance from the joint centres (Liegeois 1977; Klein and Huang 1983):
    /// `H = 1/2 sum_i ((q_i - c_i) / h_i)^2`, `h_i` the half range of joint `i` (clipped to
    /// +-2 pi), `c_i` its centre from the model file. Pulls every joint toward its centre.
    Centers,
    /// Distance from the stops (Zghal, Dubey and Euler 1990; Chan and Dubey 1995):
    /// `H = sum_i (u_i - l_i)^2 / (4 n (u_i - q_i)(q_i - l_i))`, 1/n per joint at its centre and
    /// unbounded at a stop; pushes away from the nearer stop, harder the closer it is. Joints
    /// whose range exceeds 4 pi (continuous in effect) do not take part.
    Stops,
    /// Manipulability (Yoshikawa 1985): `H = -w`, `w = sqrt(det(J J^T))`, so the step climbs
    /// `w`, away from singular poses. The gradient is analytic (the Jacobian's derivatives of a
    /// revolute chain, from `J` alone).
    Manipulability,
}

/// One term of the criterion: `weight * H_criterion`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Term {
    /// Which criterion.
    pub criterion: Criterion,
    /// Its weight, finite and >= 0.
    pub weight: f64,
}

/// Parameters of [`crate::GradientProjection`]. Every field has a default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Params {
    /// The criterion, a weighted sum of terms `H = sum_t weight_t H_t`; default
    /// `[(criterion: Centers, weight: 1.0)]`. An empty list is the plain pseudoinverse.
    pub criteria: Vec<Term>,
    /// Gain `k` of the step `z = -k grad H` [1/s], >= 0; default 0.5.
    pub gain_per_s: f64,
    /// Smallest singular value of `J` below which the pseudoinverse is damped, >= 0; default
    /// 0.04 (as `rst-resolve-nullspace`).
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
        let base = rst_resolve_nullspace::Params::default();
        Self {
            criteria: vec![Term {
                criterion: Criterion::Centers,
                weight: 1.0,
            }],
            gain_per_s: base.gain_per_s,
            damping_threshold: base.damping_threshold,
            max_damping: base.max_damping,
            condition_warning: base.condition_warning,
            residual_tolerance: base.residual_tolerance,
            limit_rates: base.limit_rates,
            stop_tolerance_rad: base.stop_tolerance_rad,
        }
    }
}

impl Params {
    /// The projection's parameters in `rst-resolve-nullspace`'s form (the gain, damping and
    /// tolerances; its centre weights unused).
    pub fn projection(&self) -> rst_resolve_nullspace::Params {
        rst_resolve_nullspace::Params {
            gain_per_s: self.gain_per_s,
            damping_threshold: self.damping_threshold,
            max_damping: self.max_damping,
            condition_warning: self.condition_warning,
            residual_tolerance: self.residual_tolerance,
            limit_rates: self.limit_rates,
            stop_tolerance_rad: self.stop_tolerance_rad,
            ..rst_resolve_nullspace::Params::default()
        }
    }

    /// Check every value (the projection's by `rst-resolve-nullspace`'s rules).
    pub fn validate(&self) -> Result<(), ModuleError> {
        for (i, t) in self.criteria.iter().enumerate() {
            if !(t.weight.is_finite() && t.weight >= 0.0) {
                return Err(ModuleError::InvalidParam {
                    field: format!("criteria[{i}].weight"),
                    reason: format!(
                        "must be finite and >= 0, got {}",
                        rst_core::fmt::short(t.weight)
                    ),
                });
            }
        }
        self.projection().validate()
    }
}

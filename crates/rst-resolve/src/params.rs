//! Configuration of the Whitney resolver, as written in a scenario's RON file.

use rst_core::ModuleError;
use serde::{Deserialize, Serialize};

/// How the diagonal weighting matrix `A` of Eq. 8 is chosen each cycle.
///
/// RON forms (the scenario loader enables `UNWRAP_VARIANT_NEWTYPES`):
/// `Unity`, `Constant([1, 1, 1, 1, 1, 100, 1])`, `Dynamic()`, `Dynamic(max_ratio: 100)`,
/// `JointLimit()`, `JointLimit(max_weight: 1e8)`, `Inertia`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum Weighting {
    /// `A = I`: the Moore-Penrose (minimum-norm) solution; the paper's Run 1.
    #[default]
    Unity,
    /// Constant per-joint weights, base to tip, each finite and > 0 (dimensionless; only their
    /// ratios matter). The paper's Run 2 is `Constant([1, 1, 1, 1, 1, 100, 1])`, Run 3
    /// `Constant([1, 100, 1, 1, 1, 100, 1])`.
    Constant(Vec<f64>),
    /// The paper's Run 4: each cycle, the joint nearest its center (in percent of the way to the
    /// hardstop on its side) gets 1, the farthest gets `max_ratio`, the others in proportion.
    /// See `weighting::run4_weights` in this crate for the exact formula.
    Dynamic {
        /// Weight of the joint farthest from its center, >= 1 (dimensionless); default 100,
        /// the paper's "magic 100".
        #[serde(default = "default_max_ratio")]
        max_ratio: f64,
    },
    /// Chan and Dubey's weighted least-norm joint-limit weighting (IEEE Trans. Robotics and
    /// Automation 11(2), 1995): `w_i = 1 + |dH/dq_i|` while joint `i` moves toward a limit
    /// (`|dH/dq_i|` not decreasing), else 1. See `weighting::chan_dubey_gradient` in this crate.
    JointLimit {
        /// Cap on a weight (reached at a hardstop, where `|dH/dq|` is infinite), > 1;
        /// default 1e8.
        #[serde(default = "default_max_weight")]
        max_weight: f64,
    },
    /// `A` = each segment's moment of inertia about its joint axis, from the model file's
    /// `inertia_kg_m2` (every joint must have one): the paper's kinetic-energy reading of Eq. 3.
    Inertia,
}

fn default_max_ratio() -> f64 {
    100.0
}

fn default_max_weight() -> f64 {
    1e8
}

impl Weighting {
    /// Stable lowercase name, for logs.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Unity => "unity",
            Self::Constant(_) => "constant",
            Self::Dynamic { .. } => "dynamic",
            Self::JointLimit { .. } => "joint_limit",
            Self::Inertia => "inertia",
        }
    }
}

/// Parameters of [`crate::Whitney`]. Every field has a default (`#[serde(default)]`), so
/// `Whitney()` is the unity-weighted law and `Whitney(weights: Constant([1,1,1,1,1,100,1]))`
/// the paper's Run 2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Params {
    /// The weighting scheme of `A`; default `Unity`.
    pub weights: Weighting,
    /// Smallest singular value of the weighted Jacobian `J A^-1/2` below which damping is
    /// added, >= 0 (0 = never damp); default 0.04. Units m/rad on linear rows, 1 on angular
    /// rows. The weights are normalised to a largest weight of 1, so `J A^-1 J^T >= J J^T` and
    /// this threshold is met away from the arm's singularities whatever the weights.
    pub damping_threshold: f64,
    /// Damping factor `lambda` used when the smallest singular value is 0, >= 0 (same units as
    /// `damping_threshold`); default 0.04. Between 0 and the threshold,
    /// `lambda = max_damping * sqrt(1 - (sigma_min / damping_threshold)^2)` (KDL's wdls rule).
    pub max_damping: f64,
    /// Condition number of the arm's (unweighted) Jacobian `J` above which the cycle is flagged
    /// `near_singular`, > 1 (dimensionless); default 100. (The reported `condition` is the
    /// weighted Jacobian's, which large weight ratios inflate at any pose.)
    pub condition_warning: f64,
    /// Relative residual `|J qd - x_dot| / |x_dot|` of the solve (before rate scaling) above
    /// which the cycle is flagged `residual`, > 0 (dimensionless); default 1e-6.
    pub residual_tolerance: f64,
    /// Scale the whole rate vector down so that no joint exceeds the model's
    /// `rate_limit_deg_s`; default true.
    pub limit_rates: bool,
    /// A joint is at a hardstop when it is within this distance of it \[rad\], >= 0;
    /// default 1e-3 (about ten times the K-1607 model's sensor noise).
    pub stop_tolerance_rad: f64,
    /// Remove joints that are at a stop and commanded into it from the solution (weight
    /// infinite) and resolve the task with the others; default false (report only).
    pub lock_at_stop: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            weights: Weighting::Unity,
            damping_threshold: 0.04,
            max_damping: 0.04,
            condition_warning: 100.0,
            residual_tolerance: 1e-6,
            limit_rates: true,
            stop_tolerance_rad: 1e-3,
            lock_at_stop: false,
        }
    }
}

/// An `InvalidParam` error naming `field`.
pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> ModuleError {
    ModuleError::InvalidParam {
        field: field.to_string(),
        reason: reason.into(),
    }
}

/// Check that `v` is finite and at least `min` (strictly above when `strict`).
pub(crate) fn check_min(field: &str, v: f64, min: f64, strict: bool) -> Result<(), ModuleError> {
    let ok = v.is_finite() && if strict { v > min } else { v >= min };
    if ok {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!(
                "must be finite and {} {min}, got {}",
                if strict { ">" } else { ">=" },
                rst_core::fmt::short(v)
            ),
        ))
    }
}

impl Params {
    /// Check the values that do not depend on the arm (the number of constant weights and the
    /// presence of inertias are checked by [`crate::Whitney::new`]).
    pub fn validate(&self) -> Result<(), ModuleError> {
        match &self.weights {
            Weighting::Unity | Weighting::Inertia => {}
            Weighting::Constant(w) => {
                if w.is_empty() {
                    return Err(invalid("weights", "constant weights: the list is empty"));
                }
                for (i, v) in w.iter().enumerate() {
                    check_min(&format!("weights[{i}]"), *v, 0.0, true)?;
                }
            }
            Weighting::Dynamic { max_ratio } => {
                check_min("weights.max_ratio", *max_ratio, 1.0, false)?
            }
            Weighting::JointLimit { max_weight } => {
                check_min("weights.max_weight", *max_weight, 1.0, true)?
            }
        }
        check_min("damping_threshold", self.damping_threshold, 0.0, false)?;
        check_min("max_damping", self.max_damping, 0.0, false)?;
        check_min("condition_warning", self.condition_warning, 1.0, true)?;
        check_min("residual_tolerance", self.residual_tolerance, 0.0, true)?;
        check_min("stop_tolerance_rad", self.stop_tolerance_rad, 0.0, false)?;
        Ok(())
    }

    /// The tolerances of the shared step prologue and epilogue.
    pub fn tolerances(&self) -> crate::shared::Tolerances {
        crate::shared::Tolerances {
            residual_tolerance: self.residual_tolerance,
            condition_warning: self.condition_warning,
            stop_tolerance_rad: self.stop_tolerance_rad,
            limit_rates: self.limit_rates,
        }
    }

    /// The damping rule of these parameters.
    pub fn damping(&self) -> crate::Damping {
        crate::Damping {
            threshold: self.damping_threshold,
            max: self.max_damping,
        }
    }
}

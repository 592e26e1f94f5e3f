//! Configuration of the task-priority resolver, as written in a scenario's RON file.

use rst_core::ModuleError;
use serde::{Deserialize, Serialize};

/// One level of the stack, highest priority first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum PriorityTask {
    /// The POR's linear velocity (rows `vx vy vz` of the twist and the Jacobian).
    Position,
    /// The POR's angular velocity (rows `wx wy wz`).
    Orientation,
    /// The whole twist (all six rows) as one level.
    Pose,
    /// A joint-space task: each joint toward its centre, `qd_i = -k (q_i - c_i) / h_i^2` with
    /// `k = gain_per_s` and `h_i` the joint's half range (clipped to +-2 pi), as far as the
    /// levels above leave room.
    Centers,
}

/// Parameters of [`crate::TaskPriority`]. Every field has a default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct Params {
    /// The stack, highest priority first; default `[Position, Orientation, Centers]`. Rows the
    /// command's mask leaves out are dropped from every level.
    pub tasks: Vec<PriorityTask>,
    /// Gain of the `Centers` level \[1/s\], >= 0; default 0.5.
    pub gain_per_s: f64,
    /// Smallest singular value of a level's projected Jacobian below which its pseudoinverse is
    /// damped (KDL's wdls rule, as `rst-resolve`), >= 0; default 0.04.
    pub damping_threshold: f64,
    /// Damping factor of a level at a singularity, >= 0; default 0.04.
    pub max_damping: f64,
    /// Condition number of `J` (over the active rows) flagged `near_singular`, > 1; default
    /// 100.
    pub condition_warning: f64,
    /// Relative residual of the whole twist flagged `residual`, > 0; default 1e-6.
    pub residual_tolerance: f64,
    /// Scale the whole rate vector down to the model's rate limits; default true.
    pub limit_rates: bool,
    /// A joint within this distance of a hardstop is at it \[rad\], >= 0; default 1e-3.
    pub stop_tolerance_rad: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            tasks: vec![
                PriorityTask::Position,
                PriorityTask::Orientation,
                PriorityTask::Centers,
            ],
            gain_per_s: 0.5,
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
            "gain_per_s",
            self.gain_per_s.is_finite() && self.gain_per_s >= 0.0,
            "finite and >= 0",
            self.gain_per_s,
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

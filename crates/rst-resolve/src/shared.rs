//! Pieces every formulation applies around its own solve, so that all of them check inputs,
//! limit rates, report stops and fill diagnostics the same way: a formulation's step is
//! [`StepFrame::begin`] (sizes, finiteness, reset, `masked`), its own solve,
//! [`StepFrame::stops`] (report joints driven into a hardstop, optionally lock them and
//! resolve) and [`StepFrame::finish`] (residual, reason flags, rate scaling, diagnostics).

use crate::solver::{masked_norm, task_residual, SolveReport};
use nalgebra::{DVector, Matrix6xX, Vector6};
use rst_core::{
    JointCommand, JointState, ModuleError, Reasons, ResolverInput, TaskCommand, TaskMask,
};
use rst_kinematics::{ArmModel, Joint};

/// The tolerances of a formulation's prologue and epilogue (from its `Params`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Residual `|J qd - x_dot|` relative to `|x_dot|` above which the cycle is flagged
    /// `residual`, > 0 (dimensionless).
    pub residual_tolerance: f64,
    /// Arm condition number above which the cycle is flagged `near_singular`, > 1.
    pub condition_warning: f64,
    /// A joint within this distance of a hardstop is at it \[rad\], >= 0.
    pub stop_tolerance_rad: f64,
    /// Scale the whole rate vector down to the model's rate limits.
    pub limit_rates: bool,
}

/// Check the damping and tolerance fields that the formulations' parameters share, in this
/// order: `damping_threshold` and `max_damping` finite and `>= 0`, `condition_warning` finite
/// and `> 1`, `residual_tolerance` finite and `> 0`, `stop_tolerance_rad` finite and `>= 0`.
/// The error names the field and shows the value (`must be finite and >= 0, got -1`).
pub fn check_tolerances(
    damping_threshold: f64,
    max_damping: f64,
    condition_warning: f64,
    residual_tolerance: f64,
    stop_tolerance_rad: f64,
) -> Result<(), ModuleError> {
    let nonneg = |v: f64| v.is_finite() && v >= 0.0;
    for (field, v, ok, rule) in [
        (
            "damping_threshold",
            damping_threshold,
            nonneg(damping_threshold),
            ">= 0",
        ),
        ("max_damping", max_damping, nonneg(max_damping), ">= 0"),
        (
            "condition_warning",
            condition_warning,
            condition_warning.is_finite() && condition_warning > 1.0,
            "> 1",
        ),
        (
            "residual_tolerance",
            residual_tolerance,
            residual_tolerance.is_finite() && residual_tolerance > 0.0,
            "> 0",
        ),
        (
            "stop_tolerance_rad",
            stop_tolerance_rad,
            nonneg(stop_tolerance_rad),
            ">= 0",
        ),
    ] {
        if !ok {
            return Err(ModuleError::InvalidParam {
                field: field.into(),
                reason: format!("must be finite and {rule}, got {}", rst_core::fmt::short(v)),
            });
        }
    }
    Ok(())
}

/// What a formulation's solve found, for [`StepFrame::finish`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Smallest singular value of the (weighted) Jacobian, as reported.
    pub sigma_min: f64,
    /// Its condition number, as reported.
    pub condition: f64,
    /// `sqrt(det(J J^T))` over the active rows.
    pub manipulability: f64,
    /// The arm condition number the `near_singular` flag is judged on.
    pub arm_condition: f64,
    /// The damping factor used (0 = the exact law); `damped` when positive.
    pub damping: f64,
    /// The solve had to be regularised or gave a non-finite result (flagged `residual`).
    pub failed: bool,
}

impl From<&SolveReport> for Outcome {
    fn from(r: &SolveReport) -> Self {
        Self {
            sigma_min: r.sigma_min,
            condition: r.condition,
            manipulability: r.manipulability,
            arm_condition: r.arm_condition,
            damping: r.damping,
            failed: r.regularised,
        }
    }
}

/// The shared prologue and epilogue of a formulation's step, with the arm's limits and the
/// formulation's tolerances. Allocation-free after construction.
#[derive(Clone, Debug)]
pub struct StepFrame {
    dof: usize,
    joints: Vec<Joint>,
    limits: Vec<f64>,
    scratch_stop: Vec<bool>,
    tolerances: Tolerances,
}

impl StepFrame {
    /// A frame for `arm` with `tolerances`.
    pub fn new(arm: &ArmModel, tolerances: Tolerances) -> Self {
        Self {
            dof: arm.dof(),
            joints: arm.joints().to_vec(),
            limits: rate_limits(arm.joints()),
            scratch_stop: vec![false; arm.dof()],
            tolerances,
        }
    }

    /// The tolerances it applies.
    pub fn tolerances(&self) -> &Tolerances {
        &self.tolerances
    }

    /// The prologue: check the sizes of the state, the kinematics and the output (an error if
    /// any differs from the arm's dof); on a non-finite twist or `q`, write the zero command
    /// ([`non_finite_command`]) and return `None` (the step is done); else reset the
    /// diagnostics, flag `masked` for a partial task and return the input to solve: `input`
    /// itself, or with its twist scaled down to [`MAX_TWIST`] in `scratch` ([`clamp_twist`]).
    pub fn begin<'a>(
        &self,
        input: &ResolverInput<'a>,
        scratch: &'a mut TaskCommand,
        out: &mut JointCommand,
    ) -> Result<Option<ResolverInput<'a>>, ModuleError> {
        check_sizes(self.dof, input.sensed, out)?;
        let got = input.kinematics.dof();
        if got != self.dof {
            return Err(ModuleError::DofMismatch {
                expected: self.dof,
                got,
            });
        }
        if !inputs_finite(input.command, input.sensed) {
            non_finite_command(out);
            return Ok(None);
        }
        let d = &mut out.diagnostics;
        d.reset();
        if input.command.mask != TaskMask::FULL {
            d.reasons.insert(Reasons::MASKED);
        }
        Ok(Some(clamp_twist(input, scratch)))
    }

    /// Mark the joints within the stop tolerance of a hardstop and commanded into it (flag
    /// `at_stop`). With `lock = Some(inv_weights)`, lock the offending joints (`A^-1` entry 0)
    /// and call `resolve(inv_weights, qd)` again, until no unlocked joint is driven into a stop
    /// (at most one pass per joint; flag `joint_locked`); a joint stays marked once marked.
    pub fn stops(
        &mut self,
        q: &DVector<f64>,
        lock: Option<&mut [f64]>,
        out: &mut JointCommand,
        mut resolve: impl FnMut(&[f64], &mut DVector<f64>),
    ) {
        let tol = self.tolerances.stop_tolerance_rad;
        let d = &mut out.diagnostics;
        if !mark_stops(&self.joints, q, &out.qd, tol, &mut d.at_stop) {
            return;
        }
        d.reasons.insert(Reasons::AT_STOP);
        let Some(inv_w) = lock else {
            return;
        };
        for _ in 0..self.dof {
            let mut locked_any = false;
            for (i, w) in inv_w.iter_mut().enumerate() {
                if d.at_stop[i] && *w != 0.0 {
                    *w = 0.0;
                    locked_any = true;
                }
            }
            if !locked_any {
                break;
            }
            d.reasons.insert(Reasons::JOINT_LOCKED);
            resolve(inv_w, &mut out.qd);
            mark_stops(&self.joints, q, &out.qd, tol, &mut self.scratch_stop);
            for (a, b) in d.at_stop.iter_mut().zip(&self.scratch_stop) {
                *a |= *b;
            }
        }
    }

    /// The epilogue, after the solve and [`StepFrame::stops`]: flag `residual` (relative
    /// residual above tolerance, or `outcome.failed`), `damped`, `near_singular`; scale the
    /// rates to their limits (flag `rate_limited`); write the residual after every alteration
    /// and the outcome's singular values, manipulability and damping.
    pub fn finish(
        &self,
        jac: &Matrix6xX<f64>,
        command: &TaskCommand,
        outcome: &Outcome,
        out: &mut JointCommand,
    ) {
        let t = &self.tolerances;
        let xdot: &Vector6<f64> = &command.twist_por_in_base;
        let mask = command.mask;
        let d = &mut out.diagnostics;
        let xdot_norm = masked_norm(xdot, mask);
        let solve_residual = task_residual(jac, &out.qd, xdot, mask);
        if solve_residual > t.residual_tolerance * xdot_norm || outcome.failed {
            d.reasons.insert(Reasons::RESIDUAL);
        }
        if outcome.damping > 0.0 {
            d.reasons.insert(Reasons::DAMPED);
        }
        if outcome.arm_condition > t.condition_warning {
            d.reasons.insert(Reasons::NEAR_SINGULAR);
        }
        if t.limit_rates {
            d.rate_scale = scale_to_rate_limits(&mut out.qd, &self.limits);
            if d.rate_scale < 1.0 {
                d.reasons.insert(Reasons::RATE_LIMITED);
            }
        }
        d.residual = if d.rate_scale < 1.0 {
            task_residual(jac, &out.qd, xdot, mask)
        } else {
            solve_residual
        };
        d.sigma_min = outcome.sigma_min;
        d.condition = outcome.condition;
        d.manipulability = outcome.manipulability;
        d.damping = outcome.damping;
    }
}

/// Check that the state and the caller-owned output are sized for `dof` joints (a step never
/// resizes its output).
pub fn check_sizes(dof: usize, state: &JointState, out: &JointCommand) -> Result<(), ModuleError> {
    for got in [
        state.q.len(),
        state.qd.len(),
        out.qd.len(),
        out.diagnostics.weights.len(),
        out.diagnostics.at_stop.len(),
    ] {
        if got != dof {
            return Err(ModuleError::DofMismatch { expected: dof, got });
        }
    }
    Ok(())
}

/// The largest twist component a resolver solves with \[m/s, rad/s\]. A larger one, far
/// beyond any arm (where the squares in a solve overflow: a jog at 1e308 m/s once gave zero
/// rates), is scaled down to it, its direction kept: the rates end at the rate limits either
/// way ([`scale_to_rate_limits`]).
pub const MAX_TWIST: f64 = 1e100;

/// `input` with its twist scaled down to [`MAX_TWIST`] when a component exceeds it (a copy in
/// `scratch`, on the caller's stack: no allocation), else `input` itself. A non-finite twist is
/// left for [`StepFrame::begin`] to refuse.
pub fn clamp_twist<'a>(
    input: &ResolverInput<'a>,
    scratch: &'a mut TaskCommand,
) -> ResolverInput<'a> {
    let largest = input.command.twist_por_in_base.amax();
    if !(largest.is_finite() && largest > MAX_TWIST) {
        return *input;
    }
    scratch.clone_from(input.command);
    scratch.twist_por_in_base *= MAX_TWIST / largest;
    ResolverInput {
        command: scratch,
        ..*input
    }
}

/// True when the commanded twist and the sensed joint angles are all finite.
pub fn inputs_finite(cmd: &TaskCommand, state: &JointState) -> bool {
    cmd.twist_por_in_base.iter().all(|v| v.is_finite()) && state.q.iter().all(|v| v.is_finite())
}

/// Write the zero command issued for a non-finite input: `qd = 0`, weights 1, reason
/// `NON_FINITE_INPUT` (the other diagnostics keep their reset values).
pub fn non_finite_command(out: &mut JointCommand) {
    out.qd.fill(0.0);
    let d = &mut out.diagnostics;
    d.reset();
    d.weights.fill(1.0);
    d.reasons.insert(Reasons::NON_FINITE_INPUT);
}

/// Scale `qd` [rad/s] down as a whole so that `|qd_i| <= limits_i` [rad/s] for every joint, and
/// return the factor applied, in `(0, 1]` (1 = unchanged). The direction of `qd`, and with it
/// the Cartesian direction of the POR twist, is kept.
pub fn scale_to_rate_limits(qd: &mut DVector<f64>, limits: &[f64]) -> f64 {
    let mut scale = 1.0_f64;
    for (v, lim) in qd.iter().zip(limits) {
        let a = v.abs();
        if a > *lim {
            scale = scale.min(lim / a);
        }
    }
    if scale < 1.0 {
        *qd *= scale;
        // Rounding can leave a joint a hair above its limit; clamp exactly onto it.
        for (v, lim) in qd.iter_mut().zip(limits) {
            *v = v.clamp(-*lim, *lim);
        }
    }
    scale
}

/// Mark in `at_stop` the joints that are within `tol` \[rad\] of a hardstop and commanded into
/// it (`qd_i > 0` at the high stop, `qd_i < 0` at the low one); return true if any is.
pub fn mark_stops(
    joints: &[Joint],
    q: &DVector<f64>,
    qd: &DVector<f64>,
    tol: f64,
    at_stop: &mut [bool],
) -> bool {
    let mut any = false;
    for (i, j) in joints.iter().enumerate() {
        let into =
            (q[i] >= j.high_rad - tol && qd[i] > 0.0) || (q[i] <= j.low_rad + tol && qd[i] < 0.0);
        at_stop[i] = into;
        any |= into;
    }
    any
}

/// Half the range of each joint \[rad\], stop to stop with the stops clipped to +-2 pi (a
/// continuous joint counts as one turn each way): the normalisation of the joint-centring
/// criteria (Liegeois' deviation divided by the range).
pub fn half_ranges(joints: &[Joint]) -> Vec<f64> {
    joints
        .iter()
        .map(|j| {
            let lo = j.low_rad.max(-std::f64::consts::TAU);
            let hi = j.high_rad.min(std::f64::consts::TAU);
            0.5 * (hi - lo)
        })
        .collect()
}

/// The model's joint-rate limits [rad/s], base to tip.
pub fn rate_limits(joints: &[Joint]) -> Vec<f64> {
    joints.iter().map(|j| j.rate_limit_rad_s).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rate_scaling_keeps_direction_and_hits_the_tightest_limit() {
        let mut qd = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let s = scale_to_rate_limits(&mut qd, &[0.5, 0.5, 0.5]);
        assert_relative_eq!(s, 0.25, epsilon = 1e-15);
        assert_relative_eq!(qd[1], -0.5, epsilon = 1e-15);
        assert_relative_eq!(qd[0], 0.25, epsilon = 1e-15);
        let mut small = DVector::from_vec(vec![0.1, 0.2]);
        assert_eq!(scale_to_rate_limits(&mut small, &[0.5, 0.5]), 1.0);
        assert_eq!(small[1], 0.2);
    }
}

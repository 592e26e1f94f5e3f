//! The damped-least-squares resolver behind the `Resolver` role.

use crate::params::Params;
use crate::svd::TaskSvd;
use rst_core::{
    Diagnostics, JointCommand, Module, ModuleError, Resolver, ResolverInput, TaskCommand, Tick,
};
use rst_kinematics::ArmModel;
use rst_resolve::shared::{Outcome, StepFrame, Tolerances};

/// Damped least squares: `qd = sum_i v_i sigma_i / (sigma_i^2 + lambda^2) u_i^T x_dot` over the
/// SVD `J = U S V^T` of the (masked) Jacobian, which minimises
/// `|J qd - x_dot|^2 + lambda^2 |qd|^2` (Wampler 1986; Nakamura and Hanafusa 1986). With
/// `lambda = 0` it is the Moore-Penrose pseudoinverse `J^+ x_dot`, with singular values below
/// `rank_tolerance * sigma_max` treated as zero. The SVD that solves also gives the exact
/// singular values, so its diagnostics are exact with either [`Diagnostics`] setting.
#[derive(Clone, Debug)]
pub struct Dls {
    params: Params,
    frame: StepFrame,
    svd: TaskSvd,
    diagnostics: Diagnostics,
}

impl Dls {
    /// A resolver for `arm` with `params` (checked by [`Params::validate`]).
    pub fn new(arm: &ArmModel, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        if arm.dof() < 6 {
            return Err(ModuleError::InvalidParam {
                field: "model".into(),
                reason: format!("needs at least 6 joints, the arm has {}", arm.dof()),
            });
        }
        let tolerances = Tolerances {
            residual_tolerance: params.residual_tolerance,
            condition_warning: params.condition_warning,
            stop_tolerance_rad: params.stop_tolerance_rad,
            limit_rates: params.limit_rates,
        };
        Ok(Self {
            params: params.clone(),
            frame: StepFrame::new(arm, tolerances),
            svd: TaskSvd::new(arm.dof()),
            diagnostics: Diagnostics::default(),
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The diagnostics setting (exact either way; see [`Dls`]).
    pub fn diagnostics(&self) -> Diagnostics {
        self.diagnostics
    }
}

impl Module for Dls {
    fn kind(&self) -> &'static str {
        "dls"
    }
}

impl Resolver for Dls {
    fn step(
        &mut self,
        _tick: &Tick,
        input: &ResolverInput<'_>,
        out: &mut JointCommand,
    ) -> Result<(), ModuleError> {
        let mut clamped = TaskCommand::default();
        let Some(input) = self.frame.begin(input, &mut clamped, out)? else {
            return Ok(());
        };
        let input = &input;
        out.diagnostics.weights.fill(1.0);
        let mask = input.command.mask;
        let rows = mask.count();
        let jac = &input.kinematics.jac_por_in_base;
        let mut xdot = input.command.twist_por_in_base;
        for k in 0..6 {
            if !mask.is_active(k) {
                xdot[k] = 0.0;
            }
        }
        self.svd.factor(jac, mask);
        let active = self.svd.active_singular_values();
        let (sigma_max, sigma_min) = if rows == 0 {
            (0.0, 0.0)
        } else {
            (active[0].max(0.0), active[rows - 1].max(0.0))
        };
        let lambda = self.params.damping;
        let cutoff = self.params.rank_tolerance * sigma_max;
        if lambda > 0.0 {
            let l2 = lambda * lambda;
            self.svd.apply(
                &xdot,
                |s| if s > 0.0 { s / (s * s + l2) } else { 0.0 },
                &mut out.qd,
            );
        } else {
            self.svd.apply(
                &xdot,
                |s| if s > cutoff && s > 0.0 { 1.0 / s } else { 0.0 },
                &mut out.qd,
            );
        }
        let mut non_finite = false;
        if out.qd.iter().any(|v| !v.is_finite()) {
            out.qd.fill(0.0);
            non_finite = true;
        }
        let condition = if rows == 0 {
            1.0
        } else if sigma_min > 0.0 {
            sigma_max / sigma_min
        } else {
            f64::INFINITY
        };
        let outcome = Outcome {
            sigma_min,
            condition,
            manipulability: if rows == 0 {
                0.0
            } else {
                active.iter().map(|s| s.max(0.0)).product()
            },
            arm_condition: condition,
            damping: lambda,
            failed: non_finite,
        };
        self.frame.stops(&input.sensed.q, None, out, |_, _| {});
        self.frame.finish(jac, input.command, &outcome, out);
        Ok(())
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.diagnostics = diagnostics;
    }
}

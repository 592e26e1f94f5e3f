//! The QP resolver behind the `Resolver` role.

use crate::params::Params;
use crate::qp::{bounds, solve_bounded, within, BoundedProblem, BoundedSolution};
use nalgebra::DVector;
use rst_core::{
    Diagnostics, JointCommand, Module, ModuleError, Reasons, Resolver, ResolverInput, TaskCommand,
    Tick,
};
use rst_kinematics::{ArmModel, Joint};
use rst_resolve::shared::{clamp_twist, mark_stops};
use rst_resolve::solver::{masked_norm, task_residual};
use rst_resolve::Whitney;

/// Whitney's weighted least-norm law with hard joint-rate and joint-position bounds, in the
/// manner of Drake's `DifferentialInverseKinematics`: each cycle, Whitney's solution `qd_W`
/// (Eq. 8, `rst_resolve::Whitney`, the same code) is returned as it is when it lies within
/// the bounds `lo <= qd <= hi` ([`crate::qp::bounds`]); otherwise the task velocity is scaled
/// by the largest `alpha in [0, 1]` for which `J qd = alpha x_dot` and the bounds can both
/// hold, and `qd` is the `A`-weighted least-norm solution of those constraints
/// ([`crate::qp::solve_bounded`], by clarabel). The Cartesian direction is kept, the
/// magnitude scaled. Allocation-free on the Whitney path; the QP path allocates.
#[derive(Clone, Debug)]
pub struct Qp {
    params: Params,
    joints: Vec<Joint>,
    margin_rad: f64,
    whitney: Whitney,
    lo: Vec<f64>,
    hi: Vec<f64>,
    at_stop: Vec<bool>,
    qd: DVector<f64>,
    last: Option<BoundedSolution>,
}

impl Qp {
    /// A resolver for `arm` with `params` (checked by [`Params::validate`]; the weights as
    /// `rst_resolve::Whitney::new` checks them).
    pub fn new(arm: &ArmModel, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        let n = arm.dof();
        Ok(Self {
            params: params.clone(),
            joints: arm.joints().to_vec(),
            margin_rad: params.margin_deg.to_radians(),
            whitney: Whitney::new(arm, &params.whitney())?,
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            at_stop: vec![false; n],
            qd: DVector::zeros(n),
            last: None,
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The bounds of the last step [rad/s] (`lo`, `hi`), base to tip.
    pub fn last_bounds(&self) -> (&[f64], &[f64]) {
        (&self.lo, &self.hi)
    }

    /// What the QP found in the last step, or `None` when Whitney's solution was within the
    /// bounds (or the input was refused).
    pub fn last_solution(&self) -> Option<BoundedSolution> {
        self.last
    }
}

impl Module for Qp {
    fn kind(&self) -> &'static str {
        "qp"
    }

    fn start(&mut self, tick: &Tick) -> Result<(), ModuleError> {
        self.whitney.start(tick)
    }
}

impl Resolver for Qp {
    fn step(
        &mut self,
        tick: &Tick,
        input: &ResolverInput<'_>,
        out: &mut JointCommand,
    ) -> Result<(), ModuleError> {
        self.last = None;
        // Whitney's law, unscaled: the prologue (sizes, finiteness, twist clamp), the weights,
        // the solve, the stop reports and the diagnostics.
        self.whitney.step(tick, input, out)?;
        if out.diagnostics.reasons.contains(Reasons::NON_FINITE_INPUT) {
            return Ok(());
        }
        let q = &input.sensed.q;
        bounds(
            &self.joints,
            q,
            tick.dt_s,
            self.margin_rad,
            self.params.limit_rates,
            self.params.limit_positions,
            &mut self.lo,
            &mut self.hi,
        );
        if within(&out.qd, &self.lo, &self.hi) {
            return Ok(());
        }

        // The QP path (allocates).
        let mut scratch = TaskCommand::default();
        let input = clamp_twist(input, &mut scratch);
        let jac = &input.kinematics.jac_por_in_base;
        let xdot = &input.command.twist_por_in_base;
        let mask = input.command.mask;
        let problem = BoundedProblem {
            jac,
            mask,
            xdot,
            weights: out.diagnostics.weights.as_slice(),
            lo: &self.lo,
            hi: &self.hi,
        };
        let solution = solve_bounded(&problem, &mut self.qd);
        self.last = Some(solution);
        out.qd.copy_from(&self.qd);

        let d = &mut out.diagnostics;
        // Whitney's marks (the joints its law drives into a stop, now held by the bounds),
        // and any the bounded rates still drive into one (none: the bounds forbid it).
        let tol = self.params.stop_tolerance_rad;
        if mark_stops(&self.joints, q, &out.qd, tol, &mut self.at_stop) {
            for (a, b) in d.at_stop.iter_mut().zip(&self.at_stop) {
                *a |= *b;
            }
        }
        d.reasons.remove(Reasons::AT_STOP);
        if d.at_stop.iter().any(|b| *b) {
            d.reasons.insert(Reasons::AT_STOP);
        }
        // The rates are undamped: flags of the Whitney solve that no longer describe them.
        d.reasons
            .remove(Reasons::DAMPED | Reasons::RESIDUAL | Reasons::RATE_LIMITED);
        d.damping = 0.0;
        // the diagnostics' rate_scale is in (0, 1]
        d.rate_scale = solution.alpha.max(f64::EPSILON);
        if d.rate_scale < 1.0 {
            d.reasons.insert(Reasons::RATE_LIMITED);
        }
        // the QP ran: at least one joint is held at a rate or position bound
        d.reasons.insert(Reasons::JOINT_LOCKED);
        let scaled = xdot * solution.alpha;
        let scaled_residual = task_residual(jac, &out.qd, &scaled, mask);
        if !solution.solved
            || scaled_residual > self.params.residual_tolerance * masked_norm(&scaled, mask)
        {
            d.reasons.insert(Reasons::RESIDUAL);
        }
        d.residual = task_residual(jac, &out.qd, xdot, mask);
        Ok(())
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.whitney.set_diagnostics(diagnostics);
    }
}

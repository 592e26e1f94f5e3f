//! The null-space resolver behind the `Resolver` role.

use crate::params::{CenterWeights, Params};
use nalgebra::{DVector, Vector6};
use rst_core::{
    Diagnostics, JointCommand, Module, ModuleError, Resolver, ResolverInput, TaskCommand, Tick,
};
use rst_kinematics::ArmModel;
use rst_resolve::shared::{Outcome, StepFrame, Tolerances};
use rst_resolve::solver::SolveInput;
use rst_resolve::{Damping, WeightedSolver};

/// Liegeois' resolution (1977): `qd = J^+ x_dot + (I - J^+ J) z` with the projected gradient
/// `z = -k grad H(q)` of the joint-centering criterion `H = 1/2 sum_i w_i (q_i - c_i)^2`. The
/// primary task is met exactly (away from singularities); the redundancy is spent pulling the
/// joints toward their centers without disturbing the POR.
///
/// Computed as `qd = z + J^+ (x_dot - J z)`, which equals the form above, with `J^+` from the
/// unity-weighted solve of `rst-resolve` (Cholesky of `J J^T`, adaptive damping near
/// singularities): one factorisation, no explicit projector.
#[derive(Clone, Debug)]
pub struct Nullspace {
    params: Params,
    frame: StepFrame,
    solver: WeightedSolver,
    diagnostics: Diagnostics,
    center_weights: Vec<f64>,
    centers: Vec<f64>,
    ones: Vec<f64>,
    z: DVector<f64>,
}

impl Nullspace {
    /// A resolver for `arm` with `params` (checked by [`Params::validate`]; constant weights
    /// must have one value per joint).
    pub fn new(arm: &ArmModel, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        let n = arm.dof();
        let center_weights = match &params.weights {
            CenterWeights::Unity => vec![1.0; n],
            CenterWeights::Constant(w) => {
                if w.len() != n {
                    return Err(ModuleError::InvalidParam {
                        field: "weights".into(),
                        reason: format!("{} weights for {n} joints", w.len()),
                    });
                }
                w.clone()
            }
            CenterWeights::RangeNormalized => {
                let half = rst_resolve::shared::half_ranges(arm.joints());
                let h_min = half.iter().copied().fold(f64::INFINITY, f64::min);
                half.iter().map(|h| (h_min / h).powi(2)).collect()
            }
        };
        let tolerances = Tolerances {
            residual_tolerance: params.residual_tolerance,
            condition_warning: params.condition_warning,
            stop_tolerance_rad: params.stop_tolerance_rad,
            limit_rates: params.limit_rates,
        };
        Ok(Self {
            params: params.clone(),
            frame: StepFrame::new(arm, tolerances),
            solver: WeightedSolver::new(n),
            diagnostics: Diagnostics::default(),
            center_weights,
            centers: arm.joints().iter().map(|j| j.center_rad).collect(),
            ones: vec![1.0; n],
            z: DVector::zeros(n),
        })
    }

    /// The per-joint weights `w_i` of the centering criterion.
    pub fn center_weights(&self) -> &[f64] {
        &self.center_weights
    }

    /// The gradient step `z = -k grad H(q)` [rad/s] at `q` \[rad\] into `z`.
    pub fn gradient_step(&self, q: &[f64], z: &mut DVector<f64>) {
        gradient_step(
            self.params.gain_per_s,
            &self.center_weights,
            &self.centers,
            q,
            z,
        );
    }
}

/// `z_i = -k w_i (q_i - c_i)`.
fn gradient_step(gain: f64, weights: &[f64], centers: &[f64], q: &[f64], z: &mut DVector<f64>) {
    for i in 0..q.len() {
        z[i] = -gain * weights[i] * (q[i] - centers[i]);
    }
}

/// The projection of Liegeois' law, shared by every null-space formulation: `qd = J^+ x_dot +
/// (I - J^+ J) z` for a secondary step `z` [rad/s], computed as `qd = z + J^+ (x_dot - J z)`
/// with the unity-weighted solve (`ones`: a slice of `n` ones) of `solver`. Near a singularity
/// the damped `J^+` no longer projects `z` exactly onto the null space, so `z` is faded out as
/// the damping rises, `f = (1 - lambda / lambda_max)^2` (1 undamped, 0 at a singularity,
/// continuous like lambda), and dropped when the solve had to regularise. Returns the report
/// of the solve that made `qd`'s task part. Allocation-free.
#[allow(clippy::too_many_arguments)]
pub fn project(
    solver: &mut WeightedSolver,
    input: &ResolverInput<'_>,
    ones: &[f64],
    damping: Damping,
    condition_warning: f64,
    diagnostics: Diagnostics,
    z: &DVector<f64>,
    qd: &mut DVector<f64>,
) -> rst_resolve::SolveReport {
    let jac = &input.kinematics.jac_por_in_base;
    let xdot = input.command.twist_por_in_base;
    // b = x_dot - J z, then qd = z + J^+ b.
    let mut b: Vector6<f64> = xdot;
    for (i, zi) in z.iter().enumerate() {
        b -= jac.fixed_view::<6, 1>(0, i) * *zi;
    }
    let solve = SolveInput {
        jac,
        inv_weights: ones,
        unity: true,
        xdot: &b,
        mask: input.command.mask,
        damping,
        condition_warning,
        diagnostics,
    };
    let report = solver.solve(&solve, qd);
    let fade = if report.regularised {
        0.0
    } else if report.damping > 0.0 && damping.max > 0.0 {
        (1.0 - (report.damping / damping.max).min(1.0)).powi(2)
    } else {
        1.0
    };
    if fade > 0.0 {
        // qd = J^+ (x_dot - f J z) + f z: solve again with the faded step if it changed.
        if fade < 1.0 {
            let mut b: Vector6<f64> = xdot;
            for (i, zi) in z.iter().enumerate() {
                b -= jac.fixed_view::<6, 1>(0, i) * (*zi * fade);
            }
            solver.solve(&SolveInput { xdot: &b, ..solve }, qd);
        }
        qd.axpy(fade, z, 1.0);
    } else {
        // qd = J^+ x_dot alone.
        solver.solve(
            &SolveInput {
                xdot: &xdot,
                ..solve
            },
            qd,
        );
    }
    report
}

impl Module for Nullspace {
    fn kind(&self) -> &'static str {
        "nullspace"
    }
}

impl Resolver for Nullspace {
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
        gradient_step(
            self.params.gain_per_s,
            &self.center_weights,
            &self.centers,
            input.sensed.q.as_slice(),
            &mut self.z,
        );
        out.diagnostics.weights.fill(1.0);
        let damping = Damping {
            threshold: self.params.damping_threshold,
            max: self.params.max_damping,
        };
        let report = project(
            &mut self.solver,
            input,
            &self.ones,
            damping,
            self.params.condition_warning,
            self.diagnostics,
            &self.z,
            &mut out.qd,
        );
        let jac = &input.kinematics.jac_por_in_base;
        self.frame.stops(&input.sensed.q, None, out, |_, _| {});
        self.frame
            .finish(jac, input.command, &Outcome::from(&report), out);
        Ok(())
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.diagnostics = diagnostics;
    }
}

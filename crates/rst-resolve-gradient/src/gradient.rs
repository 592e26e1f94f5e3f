//! The gradient-projection resolver behind the `Resolver` role.

use crate::criteria::{add_centers_gradient, add_stops_gradient, manipulability_gradient};
use crate::params::{Criterion, Params};
use nalgebra::{DVector, Matrix6xX};
use rst_core::{
    Diagnostics, JointCommand, Module, ModuleError, Resolver, ResolverInput, TaskCommand, Tick,
};
use rst_kinematics::{ArmModel, Joint};
use rst_resolve::shared::{half_ranges, Outcome, StepFrame, Tolerances};
use rst_resolve::{Damping, WeightedSolver};

/// The most of a joint's rate limit the step `z` may take: `z` is scaled down as a whole so
/// that `|z_i| <= STEP_RATE_FRACTION * limit_i`. The criterion never takes more than half of a
/// joint's rate budget from the task, however steep it is (the stops criterion is unbounded at
/// a stop).
pub const STEP_RATE_FRACTION: f64 = 0.5;

/// Liegeois' gradient projection with a chosen criterion: `qd = J^+ x_dot + (I - J^+ J) z`,
/// `z = -k grad H(q)`, `H = sum_t weight_t H_t` over the terms of [`Params::criteria`]
/// ([`Criterion`]: joint centres, distance from the stops, manipulability). The POR follows
/// `x_dot` exactly away from singularities; the redundancy lowers `H`. The projection is
/// `rst-resolve-nullspace`'s ([`rst_resolve_nullspace::project`]), its damping and fade near
/// singularities included. Allocation-free after construction.
#[derive(Clone, Debug)]
pub struct GradientProjection {
    params: Params,
    frame: StepFrame,
    solver: WeightedSolver,
    diagnostics: Diagnostics,
    joints: Vec<Joint>,
    rate_limits: Vec<f64>,
    centers: Vec<f64>,
    half: Vec<f64>,
    ones: Vec<f64>,
    grad: Vec<f64>,
    term: Vec<f64>,
    scratch: Matrix6xX<f64>,
    z: DVector<f64>,
}

impl GradientProjection {
    /// A resolver for `arm` with `params` (checked by [`Params::validate`]).
    pub fn new(arm: &ArmModel, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        let n = arm.dof();
        let projection = params.projection();
        let tolerances = Tolerances {
            residual_tolerance: projection.residual_tolerance,
            condition_warning: projection.condition_warning,
            stop_tolerance_rad: projection.stop_tolerance_rad,
            limit_rates: projection.limit_rates,
        };
        Ok(Self {
            params: params.clone(),
            frame: StepFrame::new(arm, tolerances),
            solver: WeightedSolver::new(n),
            diagnostics: Diagnostics::default(),
            joints: arm.joints().to_vec(),
            rate_limits: arm.joints().iter().map(|j| j.rate_limit_rad_s).collect(),
            centers: arm.joints().iter().map(|j| j.center_rad).collect(),
            half: half_ranges(arm.joints()),
            ones: vec![1.0; n],
            grad: vec![0.0; n],
            term: vec![0.0; n],
            scratch: Matrix6xX::zeros(n),
            z: DVector::zeros(n),
        })
    }

    /// `grad H` at `q` \[rad\] with the POR Jacobian `jac` of `q`, into [`Self::gradient`].
    fn compute_gradient(&mut self, q: &[f64], jac: &Matrix6xX<f64>) {
        self.grad.fill(0.0);
        for t in &self.params.criteria {
            match t.criterion {
                Criterion::Centers => {
                    add_centers_gradient(t.weight, &self.centers, &self.half, q, &mut self.grad)
                }
                Criterion::Stops => add_stops_gradient(t.weight, &self.joints, q, &mut self.grad),
                Criterion::Manipulability => {
                    // H = -w
                    manipulability_gradient(jac, &mut self.scratch, &mut self.term);
                    for (g, d) in self.grad.iter_mut().zip(&self.term) {
                        *g -= t.weight * d;
                    }
                }
            }
        }
    }

    /// The gradient `grad H` at `q` \[rad\] (with `jac`, the POR Jacobian at `q`, for the
    /// manipulability term): what the step descends, scaled by `-gain_per_s`.
    pub fn gradient(&mut self, q: &[f64], jac: &Matrix6xX<f64>) -> &[f64] {
        self.compute_gradient(q, jac);
        &self.grad
    }
}

impl Module for GradientProjection {
    fn kind(&self) -> &'static str {
        "gradient_projection"
    }
}

impl Resolver for GradientProjection {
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
        let jac = &input.kinematics.jac_por_in_base;
        self.compute_gradient(input.sensed.q.as_slice(), jac);
        let k = self.params.gain_per_s;
        let mut over = 1.0_f64;
        for ((zi, g), limit) in self.z.iter_mut().zip(&self.grad).zip(&self.rate_limits) {
            *zi = -k * g;
            over = over.max(zi.abs() / (STEP_RATE_FRACTION * limit));
        }
        if over > 1.0 {
            self.z /= over;
        }
        out.diagnostics.weights.fill(1.0);
        let report = rst_resolve_nullspace::project(
            &mut self.solver,
            input,
            &self.ones,
            Damping {
                threshold: self.params.damping_threshold,
                max: self.params.max_damping,
            },
            self.params.condition_warning,
            self.diagnostics,
            &self.z,
            &mut out.qd,
        );
        self.frame.stops(&input.sensed.q, None, out, |_, _| {});
        self.frame
            .finish(jac, input.command, &Outcome::from(&report), out);
        Ok(())
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.diagnostics = diagnostics;
    }
}

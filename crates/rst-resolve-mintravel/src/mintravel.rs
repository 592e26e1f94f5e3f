//! The minimum-travel resolver behind the `Resolver` role.

use crate::params::Params;
use nalgebra::DVector;
use rst_core::{
    Diagnostics, JointCommand, Module, ModuleError, Resolver, ResolverInput, TaskCommand, Tick,
};
use rst_kinematics::ArmModel;
use rst_resolve::shared::{Outcome, StepFrame, Tolerances};
use rst_resolve::solver::SolveInput;
use rst_resolve::{Damping, WeightedSolver};

/// Minimum joint travel: the rates `qd` with the least total joint motion `sum_i |qd_i|` (the
/// L1 norm: the joint travel of the cycle, `dt sum_i |qd_i|`) among those that meet the task,
/// approached by iteratively reweighted least squares on Whitney's law (Eq. 8): the first solve
/// is the minimum-norm one (`A = I`); each following solve weights joint `i` by
/// `A_i^-1 = |qd_i| + eps` from the solve before, `eps = epsilon_fraction * max_j |qd_j|`
/// (normalised so that the smallest `A^-1` is 1), kept only while it lowers the total rate. A
/// joint that moves little is made expensive
/// and moves less; the solution tends to a sparse one, where the joints that do the work are the
/// ones whose motion buys the most. Each cycle starts afresh from the unity solve: the step is a
/// function of its input alone, like every other formulation here. Then `rst-resolve`'s rate
/// scaling and stop reports. Allocation-free after construction.
#[derive(Clone, Debug)]
pub struct MinTravel {
    params: Params,
    frame: StepFrame,
    solver: WeightedSolver,
    diagnostics: Diagnostics,
    inv_w: Vec<f64>,
    kept_w: Vec<f64>,
    ones: Vec<f64>,
    qd: DVector<f64>,
}

impl MinTravel {
    /// A resolver for `arm` with `params` (checked by [`Params::validate`]).
    pub fn new(arm: &ArmModel, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        let n = arm.dof();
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
            inv_w: vec![1.0; n],
            kept_w: vec![1.0; n],
            ones: vec![1.0; n],
            qd: DVector::zeros(n),
        })
    }
}

impl Module for MinTravel {
    fn kind(&self) -> &'static str {
        "mintravel"
    }
}

impl Resolver for MinTravel {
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
        let solve = SolveInput {
            jac,
            inv_weights: &self.ones,
            unity: true,
            xdot: &input.command.twist_por_in_base,
            mask: input.command.mask,
            damping: Damping {
                threshold: self.params.damping_threshold,
                max: self.params.max_damping,
            },
            condition_warning: self.params.condition_warning,
            diagnostics: self.diagnostics,
        };
        let mut report = self.solver.solve(&solve, &mut out.qd);
        self.inv_w.fill(1.0);
        let total = |qd: &DVector<f64>| qd.iter().map(|v| v.abs()).sum::<f64>();
        let mut best = total(&out.qd);
        for _ in 0..self.params.iterations {
            let largest = out.qd.amax();
            if !(largest.is_finite() && largest > 0.0) {
                break;
            }
            let eps = self.params.epsilon_fraction * largest;
            let smallest = out.qd.iter().map(|v| v.abs()).fold(f64::INFINITY, f64::min) + eps;
            self.kept_w.copy_from_slice(&self.inv_w);
            for (w, v) in self.inv_w.iter_mut().zip(out.qd.iter()) {
                *w = (v.abs() + eps) / smallest;
            }
            self.qd.copy_from(&out.qd);
            let weighted = SolveInput {
                inv_weights: &self.inv_w,
                unity: false,
                ..solve
            };
            let next = self.solver.solve(&weighted, &mut self.qd);
            let t = total(&self.qd);
            // keep a solve only if it lowers the total rate: the smoothed reweighting lowers
            // sum |qd_i| - eps log(|qd_i| + eps), not always sum |qd_i| itself
            if next.regularised || !t.is_finite() || t >= best {
                // the weights of the solve kept, for the diagnostics
                self.inv_w.copy_from_slice(&self.kept_w);
                break;
            }
            best = t;
            out.qd.copy_from(&self.qd);
            report = next;
        }
        for (d, w) in out.diagnostics.weights.iter_mut().zip(&self.inv_w) {
            // A = 1 / A^-1: the smallest A^-1 is 1, so the largest weight is 1 (as Whitney
            // reports them)
            *d = 1.0 / w;
        }
        self.frame.stops(&input.sensed.q, None, out, |_, _| {});
        self.frame
            .finish(jac, input.command, &Outcome::from(&report), out);
        Ok(())
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.diagnostics = diagnostics;
    }
}

//! The Whitney resolver: the paper's Eq. 8 behind the `Resolver` role.

use crate::params::Params;
use crate::shared::{Outcome, StepFrame};
use crate::solver::{SolveInput, WeightedSolver};
use crate::weighting::WeightState;
use rst_core::{
    Diagnostics, JointCommand, Module, ModuleError, Resolver, ResolverInput, TaskCommand, Tick,
};
use rst_kinematics::ArmModel;

/// Whitney's weighted resolved-rate law (Bailey, Quiocho and Cleghorn, Eq. 8):
/// `qd = A^-1 J^T (J A^-1 J^T)^-1 x_dot`, the joint rates that meet the commanded POR twist
/// `x_dot` while minimising `qd^T A qd / 2` (Eq. 3), with `A` diagonal and chosen by a
/// [`crate::Weighting`]. Built by [`Whitney::new`]; [`Resolver::step`] reads the Jacobian of
/// the sensed state from its input and computes the weights and the solve without allocating.
#[derive(Clone, Debug)]
pub struct Whitney {
    arm: ArmModel,
    params: Params,
    frame: StepFrame,
    solver: WeightedSolver,
    weighting: WeightState,
    diagnostics: Diagnostics,
    raw_w: Vec<f64>,
    inv_w: Vec<f64>,
}

impl Whitney {
    /// A resolver for `arm` with `params` (checked by [`Params::validate`]; constant weights
    /// must have one value per joint, inertia weighting needs `inertia_kg_m2` on every joint).
    pub fn new(arm: &ArmModel, params: &Params) -> Result<Self, ModuleError> {
        params.validate()?;
        let n = arm.dof();
        let weighting = WeightState::new(&params.weights, arm.joints())?;
        Ok(Self {
            arm: arm.clone(),
            params: params.clone(),
            frame: StepFrame::new(arm, params.tolerances()),
            solver: WeightedSolver::new(n),
            weighting,
            diagnostics: Diagnostics::default(),
            raw_w: vec![1.0; n],
            inv_w: vec![1.0; n],
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The arm it was built for.
    pub fn arm(&self) -> &ArmModel {
        &self.arm
    }
}

impl Module for Whitney {
    fn kind(&self) -> &'static str {
        "whitney"
    }

    fn start(&mut self, _tick: &Tick) -> Result<(), ModuleError> {
        self.weighting.reset();
        Ok(())
    }
}

impl Resolver for Whitney {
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
        let n = self.arm.dof();
        let state = input.sensed;
        let d = &mut out.diagnostics;

        // Weights, normalised to a largest weight of exactly 1 (A^-1 >= 1, so the weighted
        // Jacobian's singular values are at least the arm's: damping starts only near a
        // singularity of the arm, whatever the weights).
        self.weighting.compute(
            self.arm.joints(),
            state.q.as_slice(),
            state.qd.as_slice(),
            &mut self.raw_w,
        );
        let w_max = self.raw_w.iter().copied().fold(0.0, f64::max);
        let mut unity = true;
        for i in 0..n {
            d.weights[i] = self.raw_w[i] / w_max;
            self.inv_w[i] = w_max / self.raw_w[i];
            unity &= self.inv_w[i] == 1.0;
        }

        // The solve without its weights (also that of the re-solves with locked joints, whose
        // weights are not unity).
        let template = SolveInput {
            jac: &input.kinematics.jac_por_in_base,
            inv_weights: &[],
            unity: false,
            xdot: &input.command.twist_por_in_base,
            mask: input.command.mask,
            damping: self.params.damping(),
            condition_warning: self.params.condition_warning,
            diagnostics: self.diagnostics,
        };
        let solve = SolveInput {
            inv_weights: &self.inv_w,
            unity,
            ..template
        };
        let mut report = self.solver.solve(&solve, &mut out.qd);
        let solver = &mut self.solver;
        let lock = self.params.lock_at_stop.then_some(&mut self.inv_w[..]);
        self.frame.stops(&state.q, lock, out, |inv_w, qd| {
            let locked = SolveInput {
                inv_weights: inv_w,
                ..template
            };
            report = solver.solve(&locked, qd);
        });
        self.frame.finish(
            &input.kinematics.jac_por_in_base,
            input.command,
            &Outcome::from(&report),
            out,
        );
        Ok(())
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        self.diagnostics = diagnostics;
    }
}

//! The task-priority resolver behind the `Resolver` role.

use crate::params::{Params, PriorityTask};
use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX, OMatrix, SymmetricEigen, Vector6, U6};
use rst_core::{
    Diagnostics, JointCommand, Module, ModuleError, Resolver, ResolverInput, TaskCommand, TaskMask,
    Tick,
};
use rst_kinematics::ArmModel;
use rst_resolve::shared::{Outcome, StepFrame, Tolerances};
use rst_resolve::solver::gram;
use rst_resolve::Damping;

/// Singular values of a level's projected Jacobian below this fraction of its largest are
/// treated as zero (the directions the levels above took).
const RANK_RTOL: f64 = 1e-9;

/// Task priority by successive null-space projection (Nakamura, Hanafusa and Yoshikawa 1987;
/// Siciliano and Slotine 1991). With `N_0 = I` and `qd_0 = 0`, level `i` (Jacobian `J_i`,
/// velocity `x_i`) adds what it can in the null space of the levels above:
///
/// ```text
/// Jh_i = J_i N_{i-1},   qd_i = qd_{i-1} + Jh_i^+ (x_i - J_i qd_{i-1}),   N_i = N_{i-1} - Jh_i^+ Jh_i
/// ```
///
/// `Jh_i^+` is the pseudoinverse (singular values below `1e-9 sigma_max` dropped), damped by
/// the KDL rule when its smallest singular value falls below `damping_threshold`. Because every
/// later term is premultiplied by `N_{i-1}`, a lower level never disturbs a higher one. A
/// `Centers` level is the joint-space task `J = I`, `x = -k (q - c) / h^2`. The projector
/// comes from the undamped `Jh_i^+`, so that it stays a projector when the velocity is damped.
/// Where the stack would do worse than standing still on the rows it tasks (levels in conflict
/// near a singular pose), one damped level takes those rows instead. Allocation-free after
/// construction (the `n x n` projector is kept).
#[derive(Clone, Debug)]
pub struct TaskPriority {
    params: Params,
    frame: StepFrame,
    diagnostics: Diagnostics,
    centers: Vec<f64>,
    half: Vec<f64>,
    null: DMatrix<f64>,
    j_level: Matrix6xX<f64>,
    j_hat: Matrix6xX<f64>,
    j_pinv: OMatrix<f64, nalgebra::Dyn, U6>,
    z: DVector<f64>,
}

impl TaskPriority {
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
            diagnostics: Diagnostics::default(),
            centers: arm.joints().iter().map(|j| j.center_rad).collect(),
            half: rst_resolve::shared::half_ranges(arm.joints()),
            null: DMatrix::identity(n, n),
            j_level: Matrix6xX::zeros(n),
            j_hat: Matrix6xX::zeros(n),
            j_pinv: OMatrix::<f64, nalgebra::Dyn, U6>::zeros(n),
            z: DVector::zeros(n),
        })
    }

    /// The rows of the twist a level works on.
    fn rows(task: PriorityTask) -> TaskMask {
        match task {
            PriorityTask::Position => TaskMask::POSITION,
            PriorityTask::Orientation => TaskMask::ORIENTATION,
            PriorityTask::Pose | PriorityTask::Centers => TaskMask::FULL,
        }
    }

    /// One Cartesian level on the rows of `mask`: `qd += Jh^+ (x - J qd)`, `N -= Jh^+ Jh`.
    /// Returns the damping used.
    fn cartesian_level(
        &mut self,
        jac: &Matrix6xX<f64>,
        xdot: &Vector6<f64>,
        mask: TaskMask,
        qd: &mut DVector<f64>,
    ) -> f64 {
        if mask.count() == 0 {
            return 0.0;
        }
        self.j_level.copy_from(jac);
        let mut x = *xdot;
        for r in 0..6 {
            if !mask.is_active(r) {
                self.j_level.row_mut(r).fill(0.0);
                x[r] = 0.0;
            }
        }
        // Jh = J_level N, by hand: nalgebra's gemm packs through matrixmultiply, which
        // allocates its buffers on every call
        let n = self.null.ncols();
        for c in 0..n {
            for r in 0..6 {
                let mut s = 0.0;
                for k in 0..n {
                    s += self.j_level[(r, k)] * self.null[(k, c)];
                }
                self.j_hat[(r, c)] = s;
            }
        }
        let m = gram(&self.j_hat, TaskMask::FULL);
        let eig = SymmetricEigen::new(m);
        let sigma_max = eig.eigenvalues.max().max(0.0).sqrt();
        let tol = RANK_RTOL * sigma_max;
        // the smallest singular value the level keeps
        let sigma_min = eig
            .eigenvalues
            .iter()
            .map(|l| l.max(0.0).sqrt())
            .filter(|s| *s > tol)
            .fold(f64::INFINITY, f64::min);
        if !sigma_min.is_finite() {
            // the levels above took every direction this one has
            return 0.0;
        }
        let lambda = Damping {
            threshold: self.params.damping_threshold,
            max: self.params.max_damping,
        }
        .lambda(sigma_min);
        // (Jh Jh^T + lambda^2 I)^+ for the velocity, and the undamped (Jh Jh^T)^+ for the
        // projector: a damped Jh^+ Jh is no projector, and lower levels would leak into this one
        let mut m_damped = Matrix6::<f64>::zeros();
        let mut m_exact = Matrix6::<f64>::zeros();
        for k in 0..6 {
            let l = eig.eigenvalues[k];
            if l.max(0.0).sqrt() > tol {
                let v = eig.eigenvectors.column(k);
                let vv = v * v.transpose();
                m_damped += vv / (l + lambda * lambda);
                m_exact += vv / l;
            }
        }
        // qd += Jh^T (Jh Jh^T + lambda^2 I)^+ (x - J qd)
        let r: Vector6<f64> = x - &self.j_level * &*qd;
        let y: Vector6<f64> = m_damped * r;
        for c in 0..n {
            qd[c] += self.j_hat.column(c).dot(&y);
        }
        // N -= Jh^T (Jh Jh^T)^+ Jh, through j_pinv = Jh^T (Jh Jh^T)^+ (n x 6)
        for c in 0..n {
            let row: Vector6<f64> = m_exact * self.j_hat.column(c);
            for s in 0..6 {
                self.j_pinv[(c, s)] = row[s];
            }
        }
        for b in 0..n {
            for a in 0..n {
                let mut s = 0.0;
                for k in 0..6 {
                    s += self.j_pinv[(a, k)] * self.j_hat[(k, b)];
                }
                self.null[(a, b)] -= s;
            }
        }
        lambda
    }

    /// The joint-space centring level: `qd += N (z - qd)`, then `N = 0`.
    fn centers_level(&mut self, q: &[f64], qd: &mut DVector<f64>) {
        let k = self.params.gain_per_s;
        for i in 0..q.len() {
            self.z[i] = -k * (q[i] - self.centers[i]) / (self.half[i] * self.half[i]) - qd[i];
        }
        let n = q.len();
        for a in 0..n {
            let mut s = 0.0;
            for b in 0..n {
                s += self.null[(a, b)] * self.z[b];
            }
            qd[a] += s;
        }
        self.null.fill(0.0);
    }
}

impl TaskPriority {
    /// The twist rows the stack's Cartesian levels task, within `mask`.
    fn covered(&self, mask: TaskMask) -> TaskMask {
        TaskMask(std::array::from_fn(|r| {
            mask.is_active(r)
                && self
                    .params
                    .tasks
                    .iter()
                    .any(|t| *t != PriorityTask::Centers && Self::rows(*t).is_active(r))
        }))
    }

    /// Run the stack into `qd` (or, with `as_one_level`, the whole twist as one level and then
    /// the centring level if the stack has one); returns the largest damping a level used.
    fn levels(
        &mut self,
        input: &ResolverInput<'_>,
        as_one_level: bool,
        qd: &mut DVector<f64>,
    ) -> f64 {
        let jac = &input.kinematics.jac_por_in_base;
        let xdot = input.command.twist_por_in_base;
        let mask = input.command.mask;
        qd.fill(0.0);
        self.null.fill_with_identity();
        let mut damping = 0.0_f64;
        if as_one_level {
            let covered = self.covered(mask);
            damping = self.cartesian_level(jac, &xdot, covered, qd);
            if self.params.tasks.contains(&PriorityTask::Centers) {
                self.centers_level(input.sensed.q.as_slice(), qd);
            }
            return damping;
        }
        for t in 0..self.params.tasks.len() {
            let task = self.params.tasks[t];
            if task == PriorityTask::Centers {
                self.centers_level(input.sensed.q.as_slice(), qd);
            } else {
                let rows = Self::rows(task);
                let level = TaskMask(std::array::from_fn(|r| {
                    rows.is_active(r) && mask.is_active(r)
                }));
                damping = damping.max(self.cartesian_level(jac, &xdot, level, qd));
            }
        }
        damping
    }
}

impl Module for TaskPriority {
    fn kind(&self) -> &'static str {
        "task_priority"
    }
}

impl Resolver for TaskPriority {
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
        let xdot = input.command.twist_por_in_base;
        let mask = input.command.mask;
        out.diagnostics.weights.fill(1.0);
        let mut damping = self.levels(input, false, &mut out.qd);
        // Near a singular pose two levels can conflict so that the stack does worse than
        // standing still: then one damped level takes the whole twist (and the centring level,
        // if the stack has one, the self-motion).
        let covered = self.covered(mask);
        let masked = |v: Vector6<f64>| {
            Vector6::from_fn(|r, _| if covered.is_active(r) { v[r] } else { 0.0 })
        };
        let x = masked(xdot);
        let achieved = masked(jac * &out.qd);
        if x.norm() > 0.0 && ((achieved - x).norm() >= x.norm() || achieved.dot(&x) <= 0.0) {
            damping = damping.max(self.levels(input, true, &mut out.qd));
        }
        // the arm's singular values over the active rows, exact every cycle
        let eig = SymmetricEigen::new(gram(jac, mask));
        let mut values: Vector6<f64> = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
        values.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
        let m = mask.count().max(1);
        let (sigma_max, sigma_min) = (values[0], values[m - 1]);
        let condition = if sigma_min > 0.0 {
            sigma_max / sigma_min
        } else {
            f64::INFINITY
        };
        let outcome = Outcome {
            sigma_min,
            condition,
            manipulability: values.iter().take(m).product(),
            arm_condition: condition,
            damping,
            failed: !out.qd.iter().all(|v| v.is_finite()),
        };
        if outcome.failed {
            out.qd.fill(0.0);
        }
        self.frame.stops(&input.sensed.q, None, out, |_, _| {});
        self.frame.finish(jac, input.command, &outcome, out);
        Ok(())
    }

    fn set_diagnostics(&mut self, diagnostics: Diagnostics) {
        // the singular values are exact every cycle either way
        self.diagnostics = diagnostics;
    }
}

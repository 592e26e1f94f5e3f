//! Messages exchanged by the roles. Every vector is sized once, at construction, by the arm's
//! number of joints; a cycle overwrites them in place, so no message allocates after start.
//!
//! Frames and units: see `docs/conventions.md`. All quantities are SI; twists are linear first.

use crate::{JointVec, Twist};
use nalgebra::{Isometry3, Matrix6xX};
use serde::{Deserialize, Serialize};

/// Which of the six task rows (`[vx, vy, vz, wx, wy, wz]`, linear first) a resolver must meet.
/// The other rows are left free.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TaskMask(pub [bool; 6]);

impl TaskMask {
    /// All six rows: full pose control.
    pub const FULL: TaskMask = TaskMask([true; 6]);
    /// The three linear rows only: position control, orientation free.
    pub const POSITION: TaskMask = TaskMask([true, true, true, false, false, false]);
    /// The three angular rows only.
    pub const ORIENTATION: TaskMask = TaskMask([false, false, false, true, true, true]);

    /// Number of active rows (0 to 6).
    pub fn count(&self) -> usize {
        self.0.iter().filter(|b| **b).count()
    }

    /// True when row `i` (0 to 5) is active.
    pub fn is_active(&self, i: usize) -> bool {
        self.0[i]
    }
}

impl Default for TaskMask {
    fn default() -> Self {
        Self::FULL
    }
}

/// What a command source is doing this cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum CommandStatus {
    /// Not yet started, or nothing commanded (zero twist).
    #[default]
    Idle,
    /// Speeding up toward the cruise speed.
    Accelerating,
    /// At the cruise speed (`V_lim`, `Omega_lim` of the paper's Eqs. 9 and 10).
    Cruise,
    /// Slowing down to stop at the goal.
    Decelerating,
    /// Within the position and angle tolerances of the final goal: twist is zero.
    Arrived,
    /// No progress toward the goal for the configured stall time: twist is zero.
    Stalled,
    /// A constant twist (jog) or a streamed twist, with no goal.
    Streaming,
}

impl CommandStatus {
    /// Stable lowercase name, as recorded in MCAP.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Accelerating => "accelerating",
            Self::Cruise => "cruise",
            Self::Decelerating => "decelerating",
            Self::Arrived => "arrived",
            Self::Stalled => "stalled",
            Self::Streaming => "streaming",
        }
    }

    /// True for the states that end a goal-directed run (arrived or stalled).
    pub fn is_terminal(&self) -> bool {
        matches!(self, Self::Arrived | Self::Stalled)
    }
}

/// Output of a `CommandSource`: the POR twist to resolve, in the arm's `base` frame.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskCommand {
    /// Commanded POR twist in `base`, linear first, m/s and rad/s.
    pub twist_por_in_base: Twist,
    /// Rows of the twist the resolver must meet.
    pub mask: TaskMask,
    /// Command generator state.
    pub status: CommandStatus,
    /// Current goal pose of the POR in `base`, when the source has one.
    pub goal_in_base: Option<Isometry3<f64>>,
    /// Remaining position error to the current goal \[m\] (0 without a goal).
    pub position_error_m: f64,
    /// Remaining attitude error to the current goal \[rad\] (0 without a goal).
    pub angle_error_rad: f64,
    /// Index of the current goal in a waypoint list (0 for a single goal).
    pub goal_index: u32,
}

impl Default for TaskCommand {
    fn default() -> Self {
        Self {
            twist_por_in_base: Twist::zeros(),
            mask: TaskMask::FULL,
            status: CommandStatus::Idle,
            goal_in_base: None,
            position_error_m: 0.0,
            angle_error_rad: 0.0,
            goal_index: 0,
        }
    }
}

/// Joint positions and rates, base to tip.
#[derive(Clone, Debug, PartialEq)]
pub struct JointState {
    /// Joint angles \[rad\], paper convention of the model file.
    pub q: JointVec,
    /// Joint rates \[rad/s\].
    pub qd: JointVec,
}

impl JointState {
    /// A zero state of `dof` joints.
    pub fn zeros(dof: usize) -> Self {
        Self {
            q: JointVec::zeros(dof),
            qd: JointVec::zeros(dof),
        }
    }

    /// A state at rest at `q`.
    pub fn at_rest(q: JointVec) -> Self {
        let n = q.len();
        Self {
            q,
            qd: JointVec::zeros(n),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// Copy `other` into `self` without allocating (same dof required).
    pub fn copy_from(&mut self, other: &JointState) {
        self.q.copy_from(&other.q);
        self.qd.copy_from(&other.qd);
    }
}

/// Bit set of reasons why a resolver altered its command, or of conditions it met (a
/// `bitflags` set: `insert`, `contains`, `|`, `bits`, `from_bits_retain`, ...).
/// Stable bit values: they are recorded in MCAP and documented in `docs/recording.md`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Reasons(u32);

bitflags::bitflags! {
    impl Reasons: u32 {
        /// Smallest singular value below the damping threshold: damping was added.
        const DAMPED = 1 << 0;
        /// Some joint rate would have exceeded its limit: the whole vector was scaled down.
        const RATE_LIMITED = 1 << 1;
        /// A joint at a hardstop was commanded further into it (see
        /// `ResolverDiagnostics::at_stop`).
        const AT_STOP = 1 << 2;
        /// The task could not be met exactly (residual above tolerance).
        const RESIDUAL = 1 << 3;
        /// The input twist or state was not finite; a zero command was issued instead.
        const NON_FINITE_INPUT = 1 << 4;
        /// Near a singularity (condition number above the warning threshold), even if undamped.
        const NEAR_SINGULAR = 1 << 5;
        /// Only some task rows were resolved (a `TaskMask` other than full).
        const MASKED = 1 << 6;
        /// A joint at a stop was removed from the solution (locked) and the task resolved
        /// without it.
        const JOINT_LOCKED = 1 << 7;
    }
}

impl Reasons {
    /// No alteration: the exact law was applied (the empty set).
    pub const NONE: Reasons = Reasons::empty();

    /// Every named reason with its stable name, for recording and printing (the recorded
    /// names are lower case, unlike the constants').
    pub const ALL: [(Reasons, &'static str); 8] = [
        (Self::DAMPED, "damped"),
        (Self::RATE_LIMITED, "rate_limited"),
        (Self::AT_STOP, "at_stop"),
        (Self::RESIDUAL, "residual"),
        (Self::NON_FINITE_INPUT, "non_finite_input"),
        (Self::NEAR_SINGULAR, "near_singular"),
        (Self::MASKED, "masked"),
        (Self::JOINT_LOCKED, "joint_locked"),
    ];

    /// Stable names of the set bits, in bit order (unnamed bits are skipped).
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        Self::ALL
            .iter()
            .filter(|(r, _)| self.contains(*r))
            .map(|(_, n)| *n)
    }
}

/// Per-cycle diagnostics of a resolver. Every field is filled every cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolverDiagnostics {
    /// Smallest singular value of the weighted Jacobian `J A^-1/2` over the active rows.
    pub sigma_min: f64,
    /// Condition number `sigma_max / sigma_min` of the weighted Jacobian (inf when singular).
    pub condition: f64,
    /// Yoshikawa manipulability `sqrt(det(J J^T))` of the unweighted Jacobian (active rows).
    pub manipulability: f64,
    /// Residual `|J qd - x_dot|` over the active rows, after all alterations (SI, mixed units).
    pub residual: f64,
    /// Factor in (0, 1] applied to the whole rate vector to respect rate limits (1 = none).
    pub rate_scale: f64,
    /// Damping factor lambda used (0 = exact law).
    pub damping: f64,
    /// The diagonal of the weighting matrix `A` used this cycle (dimensionless).
    pub weights: JointVec,
    /// Per joint: true when the joint is at a hardstop and was commanded into it.
    pub at_stop: Vec<bool>,
    /// Why the command differs from the exact law, and conditions met.
    pub reasons: Reasons,
}

impl ResolverDiagnostics {
    /// Diagnostics for `dof` joints, weights 1, nothing altered.
    pub fn new(dof: usize) -> Self {
        Self {
            sigma_min: 0.0,
            condition: 1.0,
            manipulability: 0.0,
            residual: 0.0,
            rate_scale: 1.0,
            damping: 0.0,
            weights: JointVec::from_element(dof, 1.0),
            at_stop: vec![false; dof],
            reasons: Reasons::NONE,
        }
    }

    /// Reset the per-cycle fields before a step (keeps buffers).
    pub fn reset(&mut self) {
        self.sigma_min = 0.0;
        self.condition = 1.0;
        self.manipulability = 0.0;
        self.residual = 0.0;
        self.rate_scale = 1.0;
        self.damping = 0.0;
        self.at_stop.iter_mut().for_each(|b| *b = false);
        self.reasons = Reasons::NONE;
    }
}

/// Output of a `Resolver`: the commanded joint rates, and how they were obtained.
#[derive(Clone, Debug, PartialEq)]
pub struct JointCommand {
    /// Commanded joint rates \[rad/s\].
    pub qd: JointVec,
    /// Diagnostics of the cycle.
    pub diagnostics: ResolverDiagnostics,
}

impl JointCommand {
    /// A zero command for `dof` joints.
    pub fn zeros(dof: usize) -> Self {
        Self {
            qd: JointVec::zeros(dof),
            diagnostics: ResolverDiagnostics::new(dof),
        }
    }
}

/// Per-joint events of a plant step, as a `bitflags` set.
/// Stable bit values: they are recorded in MCAP and documented in `docs/recording.md`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct JointFlags(u8);

bitflags::bitflags! {
    impl JointFlags: u8 {
        /// The joint rests on its low hardstop.
        const AT_LOW_STOP = 1 << 0;
        /// The joint rests on its high hardstop.
        const AT_HIGH_STOP = 1 << 1;
        /// The joint hit a stop during this step (an event: set only on the step of contact).
        const HIT_STOP = 1 << 2;
        /// The motor's rate limit clipped the rate during this step.
        const RATE_LIMITED = 1 << 3;
        /// The motor's acceleration limit clipped the rate change during this step.
        const ACCEL_LIMITED = 1 << 4;
        /// The sensor dropped out: the sensed value is the last one held.
        const SENSOR_DROPOUT = 1 << 5;
    }
}

impl JointFlags {
    /// True when the joint is on either stop.
    pub fn at_stop(&self) -> bool {
        self.intersects(Self::AT_LOW_STOP | Self::AT_HIGH_STOP)
    }
}

/// Output of a `Plant` step over one control period: the state at the end of the period.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantOutput {
    /// True joint state (what the arm really does).
    pub actual: JointState,
    /// Joint state as the controller sees it (noise, bias, quantization, delay, dropout).
    pub sensed: JointState,
    /// Per-joint events of the step.
    pub flags: Vec<JointFlags>,
}

impl PlantOutput {
    /// An output for `dof` joints at rest at `q` (actual and sensed equal).
    pub fn at_rest(q: &JointVec) -> Self {
        Self {
            actual: JointState::at_rest(q.clone()),
            sensed: JointState::at_rest(q.clone()),
            flags: vec![JointFlags::default(); q.len()],
        }
    }

    /// Copy `other` into `self` without allocating (same dof required).
    pub fn copy_from(&mut self, other: &PlantOutput) {
        self.actual.copy_from(&other.actual);
        self.sensed.copy_from(&other.sensed);
        self.flags.copy_from_slice(&other.flags);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reasons_bits_are_distinct_and_named() {
        let mut all = Reasons::empty();
        for (r, _) in Reasons::ALL {
            assert_eq!(r.bits().count_ones(), 1);
            assert!(!all.intersects(r), "bit reused");
            all |= r;
        }
        // every flag has a recorded name, and no name is left without its flag
        assert_eq!(all, Reasons::all());
        let r = Reasons::DAMPED | Reasons::RATE_LIMITED;
        assert_eq!(
            r.names().collect::<Vec<_>>(),
            vec!["damped", "rate_limited"]
        );
        assert_eq!(Reasons::NONE.names().count(), 0);
        assert!(Reasons::NONE.is_empty());
        // unnamed bits are kept, and skipped by `names`
        let odd = Reasons::from_bits_retain(1 << 31 | 1);
        assert_eq!(odd.bits(), 1 << 31 | 1);
        assert_eq!(odd.names().collect::<Vec<_>>(), vec!["damped"]);
    }

    #[test]
    fn flag_sets_serialise_as_their_bits() {
        // the file forms that were written before the sets were `bitflags` ones
        let r = Reasons::DAMPED | Reasons::AT_STOP;
        assert_eq!(ron::to_string(&r).expect("ron"), "(5)");
        assert_eq!(ron::from_str::<Reasons>("(5)").expect("ron"), r);
        let f = JointFlags::HIT_STOP | JointFlags::AT_HIGH_STOP;
        assert_eq!(ron::to_string(&f).expect("ron"), "(6)");
    }

    #[test]
    fn task_mask_counts_rows() {
        assert_eq!(TaskMask::FULL.count(), 6);
        assert_eq!(TaskMask::POSITION.count(), 3);
        assert!(!TaskMask::POSITION.is_active(4));
    }

    #[test]
    fn joint_flags_report_stops() {
        let mut f = JointFlags::default();
        assert!(!f.at_stop());
        f.insert(JointFlags::AT_HIGH_STOP);
        assert!(f.at_stop());
        assert!(f.contains(JointFlags::AT_HIGH_STOP));
        assert!(!f.contains(JointFlags::AT_LOW_STOP));
    }
}

/// Everything the executive knows about one arm in one cycle `k`, as handed to a recorder.
/// Built in place by the executive and reused every cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmCycle {
    /// The state the controller saw at tick `k` (sensed, with corruption).
    pub sensed: JointState,
    /// The true state at tick `k`.
    pub actual: JointState,
    /// Plant events of the step that produced the state at tick `k`.
    pub plant_flags: Vec<JointFlags>,
    /// The task command of tick `k`.
    pub command: TaskCommand,
    /// The joint command of tick `k`, with resolver diagnostics.
    pub joint_command: JointCommand,
}

impl ArmCycle {
    /// A cycle record for `dof` joints, all zero.
    pub fn zeros(dof: usize) -> Self {
        Self {
            sensed: JointState::zeros(dof),
            actual: JointState::zeros(dof),
            plant_flags: vec![JointFlags::default(); dof],
            command: TaskCommand::default(),
            joint_command: JointCommand::zeros(dof),
        }
    }
}

/// The kinematics of one arm's joint state with the controller's model of the arm: the pose of
/// the point of resolution and its Jacobian, both in `base` (`docs/conventions.md`). Computed
/// once per arm per cycle by the arm's kinematics stage, from the sensed state, and read by
/// the command source and the resolver.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseJacobian {
    /// Pose of the POR in `base`.
    pub base_from_por: Isometry3<f64>,
    /// Jacobian of the POR in `base`, 6 x dof, linear rows first; maps `qd` \[rad/s\] to the
    /// POR twist in `base` (the paper's Eq. 1, reordered linear first).
    pub jac_por_in_base: Matrix6xX<f64>,
}

impl PoseJacobian {
    /// Identity pose and a zero Jacobian for `dof` joints.
    pub fn zeros(dof: usize) -> Self {
        Self {
            base_from_por: Isometry3::identity(),
            jac_por_in_base: Matrix6xX::zeros(dof),
        }
    }

    /// Number of joints (columns of the Jacobian).
    pub fn dof(&self) -> usize {
        self.jac_por_in_base.ncols()
    }
}

/// A message that crosses a port of the executive's graph: sendable, and copyable into a
/// buffer of the same shape without allocating (what lets a cycle run allocation-free).
pub trait Message: Send + 'static {
    /// Overwrite `self` with `other`, reusing `self`'s buffers (same shape required).
    fn copy_from_msg(&mut self, other: &Self);
}

impl Message for JointState {
    fn copy_from_msg(&mut self, other: &Self) {
        self.copy_from(other);
    }
}

impl Message for PlantOutput {
    fn copy_from_msg(&mut self, other: &Self) {
        self.copy_from(other);
    }
}

impl Message for TaskCommand {
    fn copy_from_msg(&mut self, other: &Self) {
        // every field is `Copy`: a plain assignment allocates nothing
        *self = other.clone();
    }
}

impl Message for JointCommand {
    fn copy_from_msg(&mut self, other: &Self) {
        self.qd.copy_from(&other.qd);
        // Destructured so that a new field is a compile error here, not a silently stale copy.
        let ResolverDiagnostics {
            sigma_min,
            condition,
            manipulability,
            residual,
            rate_scale,
            damping,
            weights,
            at_stop,
            reasons,
        } = &other.diagnostics;
        let d = &mut self.diagnostics;
        d.sigma_min = *sigma_min;
        d.condition = *condition;
        d.manipulability = *manipulability;
        d.residual = *residual;
        d.rate_scale = *rate_scale;
        d.damping = *damping;
        d.weights.copy_from(weights);
        d.at_stop.copy_from_slice(at_stop);
        d.reasons = *reasons;
    }
}

impl Message for PoseJacobian {
    fn copy_from_msg(&mut self, other: &Self) {
        self.base_from_por = other.base_from_por;
        self.jac_por_in_base.copy_from(&other.jac_por_in_base);
    }
}

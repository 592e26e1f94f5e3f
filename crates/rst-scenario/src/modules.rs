//! The module registry: one serde enum per role, each variant the file form of one module
//! crate's `Params`, and the functions that build the modules.
//!
//! Adding a formulation is one variant here and one match arm in [`build_resolver`]
//! (see `docs/adding-a-formulation.md`).

use crate::ArmSetup;
use nalgebra::Isometry3;
use rst_core::{CommandSource, ModuleError, Plant, Resolver};
use rst_kinematics::Kinematics;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Why a module could not be built.
#[derive(Debug)]
pub enum BuildError {
    /// A field of the role's configuration is invalid; `field` is relative to the role.
    Field {
        /// Field path inside the role's configuration, as written in the file.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The module's constructor failed for another reason.
    Module(ModuleError),
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::Field { field, message } if field.is_empty() => f.write_str(message),
            BuildError::Field { field, message } => write!(f, "field `{field}`: {message}"),
            BuildError::Module(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for BuildError {}

/// The file name of a module parameter, from the SI name its crate reports: the scenario file
/// writes degrees and milliseconds where the crates take radians and seconds. Also the factor
/// from the crate's unit to the file's, when the last renamed part changes the unit.
fn file_field(si: &str) -> (String, Option<f64>) {
    const DEG: f64 = 180.0 / std::f64::consts::PI;
    const RENAMES: [(&str, &str, f64); 6] = [
        ("_rad_s2", "_deg_s2", DEG),
        ("_rad_s", "_deg_s", DEG),
        ("_rad", "_deg", DEG),
        ("time_constant_s", "time_constant_ms", 1e3),
        ("substep_s", "substep_ms", 1e3),
        ("goal_in_base", "goal", 1.0),
    ];
    let mut out = String::new();
    let mut factor = None;
    for part in si.split('.') {
        if !out.is_empty() {
            out.push('.');
        }
        let (name, index) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let renamed = RENAMES.iter().find_map(|(from, to, k)| {
            name.strip_suffix(from)
                .map(|stem| (format!("{stem}{to}"), *k))
        });
        match renamed {
            Some((n, k)) => {
                out.push_str(&n);
                factor = (k != 1.0).then_some(k);
            }
            None => out.push_str(name),
        }
        out.push_str(index);
    }
    (out, factor)
}

/// `reason` with its trailing `got VALUE` in the file's unit (`VALUE * factor`), so that a
/// `_deg` field's bad value is shown in degrees.
fn in_file_units(reason: String, factor: Option<f64>) -> String {
    let Some(k) = factor else { return reason };
    let Some(i) = reason.rfind("got ") else {
        return reason;
    };
    match reason[i + 4..].trim().parse::<f64>() {
        Ok(v) => format!("{}got {}", &reason[..i], rst_core::fmt::short(v * k)),
        Err(_) => reason,
    }
}

/// A module's error about a field of a configuration written in file units (degrees,
/// milliseconds): the field renamed and its value converted to what the file says.
fn module_error(e: ModuleError) -> BuildError {
    match e {
        ModuleError::InvalidParam { field, reason } => {
            let (field, factor) = file_field(&field);
            BuildError::Field {
                field,
                message: in_file_units(reason, factor),
            }
        }
        other => BuildError::Module(other),
    }
}

/// A module's error about a field of a configuration the file writes as the crate takes it
/// (the resolvers' parameters, SI): field and value as they are.
fn module_error_as_written(e: ModuleError) -> BuildError {
    match e {
        ModuleError::InvalidParam { field, reason } => BuildError::Field {
            field,
            message: reason,
        },
        other => BuildError::Module(other),
    }
}

// ---------------------------------------------------------------- command sources

/// The frame a goal is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum GoalFrame {
    /// The arm's base frame.
    #[default]
    Base,
    /// The world frame (converted with the arm's `world_from_base`).
    World,
}

/// A goal pose as written: absolute, or relative to the POR's initial pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct GoalPose {
    /// Position \[m\] (with `relative`, the displacement from the initial POR position).
    #[serde(default)]
    pub xyz_m: (f64, f64, f64),
    /// Orientation, roll-pitch-yaw \[deg\] (with `relative`, the rotation applied to the initial
    /// POR orientation, about axes of `frame`).
    #[serde(default)]
    pub rpy_deg: (f64, f64, f64),
    /// The frame of the numbers (default `Base`).
    #[serde(default)]
    pub frame: GoalFrame,
    /// Relative to the POR pose at the initial joint angles (default false).
    #[serde(default)]
    pub relative: bool,
}

impl GoalPose {
    /// The goal in the arm's base frame, given the initial POR pose in base.
    pub fn in_base(
        &self,
        world_from_base: &Isometry3<f64>,
        base_from_por0: &Isometry3<f64>,
    ) -> Isometry3<f64> {
        let pose = self.pose().to_isometry();
        match (self.frame, self.relative) {
            (GoalFrame::Base, false) => pose,
            (GoalFrame::World, false) => world_from_base.inverse() * pose,
            (frame, true) => {
                // displacement and rotation expressed in `frame`, applied to the initial pose
                let base_from_frame = match frame {
                    GoalFrame::Base => nalgebra::UnitQuaternion::identity(),
                    GoalFrame::World => world_from_base.rotation.inverse(),
                };
                let dp = base_from_frame * pose.translation.vector;
                let dr = base_from_frame * pose.rotation * base_from_frame.inverse();
                Isometry3::from_parts(
                    nalgebra::Translation3::from(base_from_por0.translation.vector + dp),
                    dr * base_from_por0.rotation,
                )
            }
        }
    }

    /// The numbers of the goal as a pose (the frame and `relative` aside).
    pub fn pose(&self) -> crate::PoseFile {
        crate::PoseFile {
            xyz_m: self.xyz_m,
            rpy_deg: self.rpy_deg,
        }
    }
}

/// Limits and tolerances of the goal-oriented sources (paper Eqs. 9 and 10), file units.
/// Defaults are those of `rst_command::goal::Params`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct GoalFile {
    /// The goal (`GoalOriented` only).
    #[serde(default)]
    pub goal: Option<GoalPose>,
    /// The goals in sequence (`Waypoints` only).
    #[serde(default)]
    pub goals: Option<Vec<GoalPose>>,
    /// `V_lim` \[m/s\], default 0.1.
    #[serde(default)]
    pub v_lim_m_s: Option<f64>,
    /// `Omega_lim` \[deg/s\], default 5.73 (0.1 rad/s).
    #[serde(default)]
    pub omega_lim_deg_s: Option<f64>,
    /// Linear acceleration limit \[m/s^2\], default 0.1.
    #[serde(default)]
    pub accel_m_s2: Option<f64>,
    /// Angular acceleration limit \[deg/s^2\], default 5.73 (0.1 rad/s^2).
    #[serde(default)]
    pub angular_accel_deg_s2: Option<f64>,
    /// Position capture tolerance \[m\], default 1e-3.
    #[serde(default)]
    pub position_tol_m: Option<f64>,
    /// Attitude capture tolerance \[deg\], default 0.115 (2e-3 rad).
    #[serde(default)]
    pub angle_tol_deg: Option<f64>,
    /// No progress for this long gives `Stalled` \[s\], default 2.
    #[serde(default)]
    pub stall_time_s: Option<f64>,
    /// Translation and rotation finish together, default false.
    #[serde(default)]
    pub synchronize: Option<bool>,
    /// Largest fraction of the remaining distance covered in one cycle, (0, 1], default 1.
    #[serde(default)]
    pub approach_fraction: Option<f64>,
}

/// A constant twist, file units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct JogFile {
    /// Linear velocity of the POR in `base` \[m/s\].
    #[serde(default)]
    pub v_m_s: (f64, f64, f64),
    /// Angular velocity of the POR in `base` \[deg/s\].
    #[serde(default)]
    pub omega_deg_s: (f64, f64, f64),
    /// How long \[s\]; default: the whole run.
    #[serde(default)]
    pub duration_s: Option<f64>,
}

/// A twist stream from a CSV file (see `rst_command::stream`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct TwistFileConfig {
    /// CSV path, relative to the scenario file's folder.
    pub path: String,
}

/// The command source of an arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum CommandConfig {
    /// Goal-oriented commands to one goal (paper Eqs. 9 and 10).
    GoalOriented(GoalFile),
    /// Goal-oriented commands through a list of goals.
    Waypoints(GoalFile),
    /// A constant twist.
    Jog(JogFile),
    /// A twist stream read from a CSV file.
    TwistFile(TwistFileConfig),
}

impl CommandConfig {
    /// Stable name of the variant.
    pub fn name(&self) -> &'static str {
        match self {
            Self::GoalOriented(_) => "GoalOriented",
            Self::Waypoints(_) => "Waypoints",
            Self::Jog(_) => "Jog",
            Self::TwistFile(_) => "TwistFile",
        }
    }
}

fn motion(g: &GoalFile) -> rst_command::goal::Motion {
    let d = rst_command::GoalParams::to_goal(rst_command::PoseSpec {
        xyz_m: (0.0, 0.0, 0.0),
        rpy_rad: (0.0, 0.0, 0.0),
    })
    .motion();
    rst_command::goal::Motion {
        v_lim_m_s: g.v_lim_m_s.unwrap_or(d.v_lim_m_s),
        omega_lim_rad_s: g
            .omega_lim_deg_s
            .map(f64::to_radians)
            .unwrap_or(d.omega_lim_rad_s),
        accel_m_s2: g.accel_m_s2.unwrap_or(d.accel_m_s2),
        angular_accel_rad_s2: g
            .angular_accel_deg_s2
            .map(f64::to_radians)
            .unwrap_or(d.angular_accel_rad_s2),
        position_tol_m: g.position_tol_m.unwrap_or(d.position_tol_m),
        angle_tol_rad: g
            .angle_tol_deg
            .map(f64::to_radians)
            .unwrap_or(d.angle_tol_rad),
        stall_time_s: g.stall_time_s.unwrap_or(d.stall_time_s),
        synchronize: g.synchronize.unwrap_or(d.synchronize),
        approach_fraction: g.approach_fraction.unwrap_or(d.approach_fraction),
    }
}

/// Where a command source is built for: an arm (its joints, its base in `world` and its POR at
/// the start, in `base`), or an object a coordinator commands (no joints, `base` = `world`,
/// the object's start pose).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandTarget {
    /// Joints of the arm (0 for an object).
    pub dof: usize,
    /// Pose of the target's `base` in `world` (identity for an object).
    pub world_from_base: Isometry3<f64>,
    /// The POR (or object) pose at the start, in `base`: what relative goals move from.
    pub start_in_base: Isometry3<f64>,
}

impl CommandTarget {
    /// The command target of an arm: its POR at `q0` by forward kinematics.
    pub fn of_arm(setup: &ArmSetup) -> Result<Self, BuildError> {
        let mut kin = Kinematics::new(&setup.arm.model);
        kin.update_fk(&setup.arm.model, setup.q0.as_slice())
            .map_err(|e| BuildError::Module(ModuleError::Other(Box::new(e))))?;
        Ok(Self {
            dof: setup.arm.model.dof(),
            world_from_base: setup.arm.world_from_base,
            start_in_base: *kin.base_from_por(),
        })
    }

    /// The command target of an object that starts at `world_from_object`.
    pub fn object(world_from_object: Isometry3<f64>) -> Self {
        Self {
            dof: 0,
            world_from_base: Isometry3::identity(),
            start_in_base: world_from_object,
        }
    }
}

fn goal_in_base(
    target: &CommandTarget,
    field: &str,
    g: &GoalPose,
) -> Result<Isometry3<f64>, BuildError> {
    for (name, v) in g.pose().numbers() {
        if !v.is_finite() {
            return Err(BuildError::Field {
                field: format!("{field}.{name}"),
                message: format!("not a finite number: {v}"),
            });
        }
    }
    Ok(g.in_base(&target.world_from_base, &target.start_in_base))
}

fn no_command(setup: &ArmSetup) -> BuildError {
    BuildError::Field {
        field: String::new(),
        message: format!(
            "arm `{}` has no `command` and no coordination commands it",
            setup.arm.id
        ),
    }
}

/// The goals of a goal-oriented source in the arm's base frame (one for `GoalOriented`).
pub fn goals_in_base(setup: &ArmSetup) -> Result<Vec<Isometry3<f64>>, BuildError> {
    let command = setup.command.as_ref().ok_or_else(|| no_command(setup))?;
    goals_for(command, &CommandTarget::of_arm(setup)?)
}

/// The goals of a goal-oriented `command` for `target`, in its `base` (one for
/// `GoalOriented`, none for the other forms).
pub fn goals_for(
    command: &CommandConfig,
    target: &CommandTarget,
) -> Result<Vec<Isometry3<f64>>, BuildError> {
    match command {
        CommandConfig::GoalOriented(g) => {
            if g.goals.is_some() {
                return Err(BuildError::Field {
                    field: "goals".into(),
                    message: "`GoalOriented` takes one `goal`; use `Waypoints` for a list".into(),
                });
            }
            let goal = g.goal.as_ref().ok_or_else(|| BuildError::Field {
                field: String::new(),
                message: "missing field `goal`".into(),
            })?;
            Ok(vec![goal_in_base(target, "goal", goal)?])
        }
        CommandConfig::Waypoints(g) => {
            if g.goal.is_some() {
                return Err(BuildError::Field {
                    field: "goal".into(),
                    message: "`Waypoints` takes a list `goals`; use `GoalOriented` for one goal"
                        .into(),
                });
            }
            let goals = g.goals.as_ref().ok_or_else(|| BuildError::Field {
                field: String::new(),
                message: "missing field `goals`".into(),
            })?;
            if goals.is_empty() {
                return Err(BuildError::Field {
                    field: "goals".into(),
                    message: "the list of goals is empty".into(),
                });
            }
            goals
                .iter()
                .enumerate()
                .map(|(i, g)| goal_in_base(target, &format!("goals[{i}]"), g))
                .collect()
        }
        _ => Ok(Vec::new()),
    }
}

/// The kinematics stage of an arm: the POR pose and Jacobian of its sensed state with the
/// controller's model of the arm (the scenario's model), once per cycle, for the arm's command
/// source and resolver.
pub fn build_kinematics(setup: &ArmSetup) -> Box<dyn rst_core::StateKinematics> {
    Box::new(rst_kinematics::KinematicsStage::new(&setup.arm.model))
}

/// Build the command source of an arm; `dir` resolves relative data paths.
pub fn build_command(setup: &ArmSetup, dir: &Path) -> Result<Box<dyn CommandSource>, BuildError> {
    let command = setup.command.as_ref().ok_or_else(|| no_command(setup))?;
    build_command_for(command, &CommandTarget::of_arm(setup)?, dir)
}

/// Build `command` for `target` (an arm, or an object a coordinator commands); `dir` resolves
/// relative data paths.
pub fn build_command_for(
    command: &CommandConfig,
    target: &CommandTarget,
    dir: &Path,
) -> Result<Box<dyn CommandSource>, BuildError> {
    use rst_command::PoseSpec;
    let dof = target.dof;
    Ok(match command {
        CommandConfig::GoalOriented(g) => {
            let goal = goals_for(command, target)?.remove(0);
            let m = motion(g);
            let p = rst_command::goal::Params {
                goal_in_base: PoseSpec::from_isometry(&goal),
                v_lim_m_s: m.v_lim_m_s,
                omega_lim_rad_s: m.omega_lim_rad_s,
                accel_m_s2: m.accel_m_s2,
                angular_accel_rad_s2: m.angular_accel_rad_s2,
                position_tol_m: m.position_tol_m,
                angle_tol_rad: m.angle_tol_rad,
                stall_time_s: m.stall_time_s,
                synchronize: m.synchronize,
                approach_fraction: m.approach_fraction,
            };
            Box::new(rst_command::GoalOriented::for_dof(dof, &p).map_err(module_error)?)
        }
        CommandConfig::Waypoints(g) => {
            let goals = goals_for(command, target)?;
            let m = motion(g);
            let p = rst_command::goal::WaypointParams {
                goals: goals.iter().map(PoseSpec::from_isometry).collect(),
                v_lim_m_s: m.v_lim_m_s,
                omega_lim_rad_s: m.omega_lim_rad_s,
                accel_m_s2: m.accel_m_s2,
                angular_accel_rad_s2: m.angular_accel_rad_s2,
                position_tol_m: m.position_tol_m,
                angle_tol_rad: m.angle_tol_rad,
                stall_time_s: m.stall_time_s,
                synchronize: m.synchronize,
                approach_fraction: m.approach_fraction,
            };
            Box::new(rst_command::GoalOriented::waypoints_for_dof(dof, &p).map_err(module_error)?)
        }
        CommandConfig::Jog(j) => {
            let (a, b, c) = j.omega_deg_s;
            let p = rst_command::jog::Params {
                v_m_s: j.v_m_s,
                omega_rad_s: (a.to_radians(), b.to_radians(), c.to_radians()),
                duration_s: j.duration_s,
            };
            Box::new(rst_command::Jog::new(dof, &p).map_err(module_error)?)
        }
        CommandConfig::TwistFile(t) => {
            let path = dir.join(&t.path);
            if !path.is_file() {
                return Err(BuildError::Field {
                    field: "path".into(),
                    message: format!(
                        "twist file `{}` not found (looked for {})",
                        t.path,
                        path.display()
                    ),
                });
            }
            let p = rst_command::stream::Params {
                path: path.display().to_string(),
            };
            Box::new(rst_command::TwistStream::new(dof, &p).map_err(module_error)?)
        }
    })
}

// ---------------------------------------------------------------- resolvers

/// The redundancy resolution of an arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum ResolverConfig {
    /// Whitney's weighted law, paper Eq. 8, with the paper's weighting schemes.
    Whitney(rst_resolve::Params),
    /// SVD damped least squares (0 damping: the pseudoinverse).
    Dls(rst_resolve_dls::Params),
    /// Liegeois 1977: pseudoinverse plus a projected gradient toward the joint centers.
    Nullspace(rst_resolve_nullspace::Params),
    /// Liegeois' gradient projection with a chosen criterion: joint centres, distance from the
    /// stops, manipulability, or a weighted sum of them.
    GradientProjection(rst_resolve_gradient::Params),
    /// Task priority (Nakamura 1987; Siciliano and Slotine 1991): a stack of tasks, each in the
    /// null space of those above.
    TaskPriority(rst_resolve_priority::Params),
    /// Minimum joint travel: the least total joint rate (L1) that meets the task, by
    /// iteratively reweighted Whitney solves.
    MinTravel(rst_resolve_mintravel::Params),
    /// Hard joint-rate and joint-position bounds by a quadratic program (Drake's differential
    /// IK): Whitney's law when within the bounds, else the task scaled, its direction kept.
    Qp(rst_resolve_qp::Params),
}

impl ResolverConfig {
    /// The formulation id, as in benchmark ids and MCAP metadata.
    pub fn id(&self) -> &'static str {
        match self {
            Self::Whitney(_) => "whitney",
            Self::Dls(_) => "dls",
            Self::Nullspace(_) => "nullspace",
            Self::GradientProjection(_) => "gradient_projection",
            Self::TaskPriority(_) => "task_priority",
            Self::MinTravel(_) => "mintravel",
            Self::Qp(_) => "qp",
        }
    }

    /// Parse a resolver configuration from RON text (as `rst-sim inspect --resolver` takes it).
    pub fn from_ron(text: &str) -> Result<Self, rst_core::source::SourceError> {
        rst_core::source::from_ron_str("--resolver", text)
    }

    /// Build the resolver for `model`.
    pub fn build(&self, model: &rst_kinematics::ArmModel) -> Result<Box<dyn Resolver>, BuildError> {
        Ok(match self {
            Self::Whitney(p) => {
                Box::new(rst_resolve::Whitney::new(model, p).map_err(module_error_as_written)?)
            }
            Self::Dls(p) => {
                Box::new(rst_resolve_dls::Dls::new(model, p).map_err(module_error_as_written)?)
            }
            Self::Nullspace(p) => Box::new(
                rst_resolve_nullspace::Nullspace::new(model, p).map_err(module_error_as_written)?,
            ),
            Self::GradientProjection(p) => Box::new(
                rst_resolve_gradient::GradientProjection::new(model, p)
                    .map_err(module_error_as_written)?,
            ),
            Self::TaskPriority(p) => Box::new(
                rst_resolve_priority::TaskPriority::new(model, p)
                    .map_err(module_error_as_written)?,
            ),
            Self::MinTravel(p) => Box::new(
                rst_resolve_mintravel::MinTravel::new(model, p).map_err(module_error_as_written)?,
            ),
            Self::Qp(p) => qp(model, p)?,
        })
    }
}

/// The `Qp` resolver (cargo feature `qp`).
#[cfg(feature = "qp")]
fn qp(
    model: &rst_kinematics::ArmModel,
    p: &rst_resolve_qp::Params,
) -> Result<Box<dyn Resolver>, BuildError> {
    Ok(Box::new(
        rst_resolve_qp::Qp::new(model, p).map_err(module_error_as_written)?,
    ))
}

/// Without the cargo feature `qp` there is no QP solver: say how to get one.
#[cfg(not(feature = "qp"))]
fn qp(
    _model: &rst_kinematics::ArmModel,
    p: &rst_resolve_qp::Params,
) -> Result<Box<dyn Resolver>, BuildError> {
    p.validate().map_err(module_error_as_written)?;
    Err(BuildError::Field {
        field: String::new(),
        message: "`Qp` needs rst built with the cargo feature `qp` (its QP solver, clarabel, is \
                  optional): `cargo run --release -p rst-sim --features qp -- ...`"
            .into(),
    })
}

/// Build the resolver of an arm.
pub fn build_resolver(setup: &ArmSetup) -> Result<Box<dyn Resolver>, BuildError> {
    let resolver = setup.resolver.as_ref().ok_or_else(|| BuildError::Field {
        field: String::new(),
        message: format!(
            "arm `{}` has no `resolver`: the joint form of its coordination resolves it",
            setup.arm.id
        ),
    })?;
    resolver.build(&setup.arm.model)
}

// ---------------------------------------------------------------- plants

/// The simulated arm's parameters, file units. Every field left out takes the model file's
/// `motor` and `sensor` defaults or `rst_arm_sim::Params`'s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct SimulatedFile {
    /// Motor lag time constant \[ms\], >= 0.
    #[serde(default)]
    pub time_constant_ms: Option<f64>,
    /// Integration sub-step \[ms\], > 0 (default 1).
    #[serde(default)]
    pub substep_ms: Option<f64>,
    /// Apply the model's rate limits (default true).
    #[serde(default)]
    pub rate_limit: Option<bool>,
    /// Apply the model's acceleration limits (default true).
    #[serde(default)]
    pub accel_limit: Option<bool>,
    /// Sensor noise on joint angles, 1 sigma \[deg\].
    #[serde(default)]
    pub noise_deg: Option<f64>,
    /// Sensor noise on joint rates, 1 sigma \[deg/s\] (default 0).
    #[serde(default)]
    pub rate_noise_deg_s: Option<f64>,
    /// Sensor bias on every joint angle \[deg\].
    #[serde(default)]
    pub bias_deg: Option<f64>,
    /// Per-joint sensor bias \[deg\], one per joint (replaces `bias_deg`).
    #[serde(default)]
    pub joint_bias_deg: Option<Vec<f64>>,
    /// Quantize sensed angles (default true).
    #[serde(default)]
    pub quantize: Option<bool>,
    /// Encoder step \[deg\].
    #[serde(default)]
    pub quantization_deg: Option<f64>,
    /// Transport delay [control cycles] (default 0).
    #[serde(default)]
    pub delay_cycles: Option<u32>,
    /// Probability of a lost sensor sample per joint and cycle, in [0, 1) (default 0).
    #[serde(default)]
    pub dropout_probability: Option<f64>,
}

/// The arm of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum PlantConfig {
    /// The simulated arm with motor lag, limits and sensor corruption.
    Simulated(SimulatedFile),
    /// The ideal arm: joint rates as commanded, sensed state exact (hardstops remain).
    Ideal,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self::Simulated(SimulatedFile::default())
    }
}

impl SimulatedFile {
    /// The SI parameters of `rst_arm_sim`.
    pub fn to_params(&self) -> rst_arm_sim::Params {
        let d = rst_arm_sim::Params::default();
        let ms = |v: f64| v * 1e-3;
        rst_arm_sim::Params {
            time_constant_s: self.time_constant_ms.map(ms),
            substep_s: self.substep_ms.map(ms).unwrap_or(d.substep_s),
            rate_limit: self.rate_limit.unwrap_or(d.rate_limit),
            accel_limit: self.accel_limit.unwrap_or(d.accel_limit),
            noise_rad: self.noise_deg.map(f64::to_radians),
            rate_noise_rad_s: self
                .rate_noise_deg_s
                .map(f64::to_radians)
                .unwrap_or(d.rate_noise_rad_s),
            bias_rad: self.bias_deg.map(f64::to_radians),
            joint_bias_rad: self
                .joint_bias_deg
                .as_ref()
                .map(|v| v.iter().map(|d| d.to_radians()).collect()),
            quantize: self.quantize.unwrap_or(d.quantize),
            quantization_rad: self.quantization_deg.map(f64::to_radians),
            delay_cycles: self.delay_cycles.unwrap_or(d.delay_cycles),
            dropout_probability: self.dropout_probability.unwrap_or(d.dropout_probability),
        }
    }
}

/// Build the plant of arm number `arm_index` (0-based) with the scenario seed.
pub fn build_plant(
    setup: &ArmSetup,
    seed: u64,
    arm_index: u32,
) -> Result<Box<dyn Plant>, BuildError> {
    let params = match &setup.plant {
        PlantConfig::Simulated(s) => s.to_params(),
        PlantConfig::Ideal => rst_arm_sim::Params::ideal(),
    };
    Ok(Box::new(
        rst_arm_sim::ArmSim::new(
            &setup.arm.model,
            &params,
            setup.q0.as_slice(),
            seed,
            arm_index,
        )
        .map_err(module_error)?,
    ))
}

/// Build every module of an arm once (and drop them), so that errors surface at load time.
pub(crate) fn check_arm(setup: &ArmSetup, dir: &Path) -> Result<(), (&'static str, BuildError)> {
    if setup.command.is_some() {
        build_command(setup, dir).map_err(|e| ("command", e))?;
    }
    if setup.resolver.is_some() {
        build_resolver(setup).map_err(|e| ("resolver", e))?;
    }
    build_plant(setup, 0, 0).map_err(|e| ("plant", e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn si_field_names_map_to_file_names() {
        let name = |si: &str| file_field(si).0;
        assert_eq!(name("omega_lim_rad_s"), "omega_lim_deg_s");
        assert_eq!(name("angular_accel_rad_s2"), "angular_accel_deg_s2");
        assert_eq!(name("angle_tol_rad"), "angle_tol_deg");
        assert_eq!(name("time_constant_s"), "time_constant_ms");
        assert_eq!(name("goal_in_base.xyz_m[1]"), "goal.xyz_m[1]");
        assert_eq!(name("weights[3]"), "weights[3]");
        assert_eq!(name("v_lim_m_s"), "v_lim_m_s");
        assert_eq!(file_field("goal_in_base.xyz_m[1]").1, None);
        assert_eq!(file_field("time_constant_s").1, Some(1e3));
    }
}

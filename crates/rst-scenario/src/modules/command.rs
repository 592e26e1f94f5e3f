//! Command sources: their file forms (`CommandConfig` and the goal, jog and twist-file
//! forms), where a command is built for ([`CommandTarget`]: an arm, or an object a coordinator
//! commands), and the functions that build them.

use super::{module_error, BuildError};
use crate::ArmSetup;
use nalgebra::Isometry3;
use rst_core::{CommandSource, ModuleError};
use rst_kinematics::Kinematics;
use serde::{Deserialize, Serialize};
use std::path::Path;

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

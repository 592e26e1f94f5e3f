//! The scenario's `coordination`: how arms are commanded together.
//!
//! - `None` (default): every arm has its own `command`; the paper's Run 5 is two arms given
//!   identical commands, open loop between them.
//! - `Cooperative(...)`: the listed arms hold one rigid object. The object's command lives
//!   here (the same command forms as an arm's, for an object whose `base` is `world`), a
//!   coordinator (`rst-coordinate`) turns it into every arm's POR twist and holds the grasps,
//!   and each arm is resolved by its own `resolver`. A coordinated arm has no `command`.

use crate::modules::{self, BuildError, CommandConfig, CommandTarget};
use crate::{ArmSetup, PoseFile};
use nalgebra::Isometry3;
use rst_coordinate::{CooperativeSpace, CoordinatedArm};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How the arms of a scenario are commanded together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum CoordinationFile {
    /// Each arm follows its own command (open loop between the arms).
    #[default]
    None,
    /// The listed arms hold one rigid object (boxed: the file form is large beside `None`).
    Cooperative(Box<CooperativeFile>),
}

impl CoordinationFile {
    /// No coordination (each arm its own command): left out when a scenario is written back.
    pub fn is_none(&self) -> bool {
        matches!(self, Self::None)
    }
}

/// Arms holding one rigid object, as written in the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct CooperativeFile {
    /// The arms that hold the object, by id (default: every arm), at least two. The first is
    /// the reference of the relative grasp poses.
    #[serde(default)]
    pub arms: Option<Vec<String>>,
    /// The object's pose in `world` at the start. Default: what the grasps say of it (the
    /// absolute pose of the arms' start PORs), or arm 1's POR when no grasps are given.
    #[serde(default)]
    pub object: Option<PoseFile>,
    /// Each arm's grasp, in the order of `arms`: its POR in the object frame while holding.
    /// Default: what the arms hold at the start (each POR at `q0_deg` seen from the object).
    #[serde(default)]
    pub grasps: Option<Vec<PoseFile>>,
    /// The object's command (`GoalOriented`, `Waypoints`, `Jog`, `TwistFile`); its `base` is
    /// `world`, and relative goals move from the object's start pose.
    pub command: CommandConfig,
    /// Correction gains of the grasp errors.
    #[serde(default)]
    pub gains: GainsFile,
    /// Bounds of the relative grasp error, checked every cycle: beyond one, the run stops
    /// (exit code 9).
    #[serde(default)]
    pub bounds: BoundsFile,
    /// Size of the object as drawn in the 3D view \[m\] (default 0.1 m each way).
    #[serde(default)]
    pub size_m: Option<(f64, f64, f64)>,
    /// How the arms are resolved: `PerArm` (default; the coordinator gives each arm a POR
    /// twist, its own `resolver` resolves it) or `Joint(damping: ..., weights: ...)` (the
    /// stacked task of all arms over all their joints, the grasps first; the arms have no
    /// `resolver`).
    #[serde(default)]
    pub form: CooperativeForm,
}

/// How the arms of a cooperative coordination are resolved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum CooperativeForm {
    /// Each arm by its own resolver, from the twist the coordinator gives it.
    #[default]
    PerArm,
    /// All arms together over all their joints: the relative (grasp) task first, the object's
    /// task in its null space, in the weighted norm of `weights` (per arm, per joint).
    Joint(rst_coordinate::JointParams),
}

/// Grasp correction gains \[1/s\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct GainsFile {
    /// Position gain \[1/s\] (default 2).
    #[serde(default)]
    pub position_per_s: Option<f64>,
    /// Attitude gain \[1/s\] (default 2).
    #[serde(default)]
    pub attitude_per_s: Option<f64>,
}

/// Bounds of the relative grasp error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct BoundsFile {
    /// Largest relative grasp position error \[m\] (default 0.02).
    #[serde(default)]
    pub grasp_position_m: Option<f64>,
    /// Largest relative grasp attitude error \[deg\] (default 5).
    #[serde(default)]
    pub grasp_attitude_deg: Option<f64>,
}

/// A checked cooperative coordination, SI.
#[derive(Clone, Debug)]
pub struct Cooperation {
    /// Indices into the scenario's arms, in the order of the coordination. A loaded
    /// [`crate::Scenario`] puts the coordinated arms first, in this order, so these are
    /// `0..n` there.
    pub arms: Vec<usize>,
    /// The object's pose in `world` at the start.
    pub world_from_object: Isometry3<f64>,
    /// Each arm's grasp (`object_from_grasp`), in the order of `arms`.
    pub grasps: Vec<Isometry3<f64>>,
    /// The object's command (file form).
    pub command: CommandConfig,
    /// Gains and bounds.
    pub params: rst_coordinate::Params,
    /// Drawn size \[m\].
    pub size_m: (f64, f64, f64),
    /// Per arm or joint.
    pub form: CooperativeForm,
}

/// Default drawn size of the object \[m\].
pub const DEFAULT_OBJECT_SIZE_M: f64 = 0.1;

impl CooperativeFile {
    /// The SI parameters, with defaults for what is left out.
    pub fn params(&self) -> rst_coordinate::Params {
        let d = rst_coordinate::Params::default();
        rst_coordinate::Params {
            position_gain_per_s: self.gains.position_per_s.unwrap_or(d.position_gain_per_s),
            attitude_gain_per_s: self.gains.attitude_per_s.unwrap_or(d.attitude_gain_per_s),
            max_grasp_error_m: self.bounds.grasp_position_m.unwrap_or(d.max_grasp_error_m),
            max_grasp_error_rad: self
                .bounds
                .grasp_attitude_deg
                .map(f64::to_radians)
                .unwrap_or(d.max_grasp_error_rad),
        }
    }
}

/// A located error of the coordination: the field path (from the scenario's root) and why.
pub(crate) type Located = (String, String);

fn at(field: impl Into<String>, message: impl Into<String>) -> Located {
    (field.into(), message.into())
}

/// The file field of a coordinator parameter.
fn param_field(si: &str) -> &'static str {
    match si {
        "position_gain_per_s" => "coordination.gains.position_per_s",
        "attitude_gain_per_s" => "coordination.gains.attitude_per_s",
        "max_grasp_error_m" => "coordination.bounds.grasp_position_m",
        "max_grasp_error_rad" => "coordination.bounds.grasp_attitude_deg",
        _ => "coordination",
    }
}

fn build_error(prefix: &str, e: BuildError) -> Located {
    match e {
        BuildError::Field { field, message } if field.is_empty() => at(prefix, message),
        BuildError::Field { field, message } => at(format!("{prefix}.{field}"), message),
        BuildError::Module(m) => at(prefix, m.to_string()),
    }
}

/// The POR pose in `world` of every arm at its start.
fn start_pors(arms: &[ArmSetup]) -> Result<Vec<Isometry3<f64>>, Located> {
    arms.iter()
        .enumerate()
        .map(|(i, a)| {
            CommandTarget::of_arm(a)
                .map(|t| t.world_from_base * t.start_in_base)
                .map_err(|e| build_error(&format!("arms[{i}]"), e))
        })
        .collect()
}

/// The POR pose in `world` of the coordinated arms (`index`, in the coordination's order,
/// which is their order in the run) at the sensed start: forward kinematics of each plant's
/// initial sensed angles, the plant built with the run's seed and stream.
fn sensed_start_pors(
    arms: &[ArmSetup],
    index: &[usize],
    seed: u64,
) -> Result<Vec<Isometry3<f64>>, Located> {
    index
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let a = &arms[i];
            let field = format!("arms[{i}].plant");
            let mut plant =
                modules::build_plant(a, seed, k as u32).map_err(|e| build_error(&field, e))?;
            let mut out = rst_core::PlantOutput::at_rest(&a.q0);
            plant
                .initial(&mut out)
                .map_err(|e| at(field.clone(), e.to_string()))?;
            let mut kin = rst_kinematics::Kinematics::new(&a.arm.model);
            kin.update_fk(&a.arm.model, out.sensed.q.as_slice())
                .map_err(|e| at(field.clone(), format!("the sensed start: {e}")))?;
            Ok(a.arm.world_from_base * kin.base_from_por())
        })
        .collect()
}

/// Check `file` against the loaded `arms` (every arm's own command is checked by the caller:
/// a coordinated arm must have none, any other arm one); `dir` resolves data paths.
pub(crate) fn check(
    file: &CooperativeFile,
    arms: &[ArmSetup],
    dt_s: f64,
    seed: u64,
    dir: &Path,
) -> Result<Cooperation, Located> {
    let ids: Vec<String> = match &file.arms {
        Some(ids) => ids.clone(),
        None => arms.iter().map(|a| a.arm.id.clone()).collect(),
    };
    let mut index = Vec::with_capacity(ids.len());
    for (k, id) in ids.iter().enumerate() {
        let field = format!("coordination.arms[{k}]");
        let Some(i) = arms.iter().position(|a| &a.arm.id == id) else {
            let known: Vec<&str> = arms.iter().map(|a| a.arm.id.as_str()).collect();
            return Err(at(
                field,
                format!("no arm `{id}` in the scenario (arms: {})", known.join(", ")),
            ));
        };
        if id == rst_exec::OBJECT_TAP {
            return Err(at(
                field,
                format!(
                    "`{id}` names the object a cooperative run records (`/object/...`): rename \
                     the arm"
                ),
            ));
        }
        if index.contains(&i) {
            return Err(at(field, format!("arm `{id}` is listed twice")));
        }
        index.push(i);
    }
    if index.len() < 2 {
        return Err(at(
            if file.arms.is_some() {
                "coordination.arms"
            } else {
                "arms"
            },
            format!(
                "a cooperative task needs at least two arms, got {}",
                index.len()
            ),
        ));
    }
    let params = file.params();
    params
        .validate()
        .and_then(|()| params.validate_rate(dt_s))
        .map_err(|e| match e {
            rst_core::ModuleError::InvalidParam { field, reason } => {
                let reason = if field == "max_grasp_error_rad" {
                    format!(
                        "must be a finite bound > 0, got {}",
                        rst_core::fmt::short(params.max_grasp_error_rad.to_degrees())
                    )
                } else {
                    reason
                };
                at(param_field(&field), reason)
            }
            other => at("coordination", other.to_string()),
        })?;
    let size = file.size_m.unwrap_or((
        DEFAULT_OBJECT_SIZE_M,
        DEFAULT_OBJECT_SIZE_M,
        DEFAULT_OBJECT_SIZE_M,
    ));
    for (k, v) in [size.0, size.1, size.2].into_iter().enumerate() {
        if !(v.is_finite() && v > 0.0) || rst_core::limits::length_m(v).is_err() {
            return Err(at(
                format!("coordination.size_m[{k}]"),
                format!(
                    "must be a finite length > 0 m, got {}",
                    rst_core::fmt::short(v)
                ),
            ));
        }
    }
    let poses = |name: &str, p: &PoseFile| -> Result<Isometry3<f64>, Located> {
        for (field, v) in p.numbers() {
            let check = if field.starts_with("xyz_m") {
                rst_core::limits::length_m(v)
            } else {
                rst_core::limits::angle_deg(v)
            };
            check.map_err(|m| at(format!("{name}.{field}"), m))?;
        }
        Ok(p.to_isometry())
    };
    let all_starts = start_pors(arms)?;
    let starts: Vec<Isometry3<f64>> = index.iter().map(|&i| all_starts[i]).collect();
    let dofs: Vec<usize> = index.iter().map(|&i| arms[i].arm.model.dof()).collect();
    let object = file
        .object
        .as_ref()
        .map(|p| poses("coordination.object", p))
        .transpose()?;
    let grasps: Vec<Isometry3<f64>> = match &file.grasps {
        Some(g) => {
            if g.len() != index.len() {
                return Err(at(
                    "coordination.grasps",
                    format!(
                        "{} grasps for the {} coordinated arms",
                        g.len(),
                        index.len()
                    ),
                ));
            }
            g.iter()
                .enumerate()
                .map(|(k, p)| poses(&format!("coordination.grasps[{k}]"), p))
                .collect::<Result<_, _>>()?
        }
        None => {
            let o = object.unwrap_or(starts[0]);
            starts.iter().map(|t| o.inverse() * t).collect()
        }
    };
    let space = CooperativeSpace::new(grasps.clone(), &dofs)
        .map_err(|e| at("coordination.grasps", e.to_string()))?;
    let world_from_object = object.unwrap_or_else(|| space.absolute_pose(&starts));
    // the arms must hold the object at the start: their grasps within the bounds
    let e = rst_coordinate::grasp_error(&space, &starts);
    if e.position_m > params.max_grasp_error_m || e.attitude_rad > params.max_grasp_error_rad {
        let worst = if e.position_m > params.max_grasp_error_m {
            e.worst_position_arm
        } else {
            e.worst_attitude_arm
        };
        return Err(at(
            if file.grasps.is_some() {
                "coordination.grasps"
            } else {
                "coordination"
            },
            format!(
                "at the start the arms do not hold the object: the grasp of arm `{}` relative \
                 to arm `{}` is off by {} mm and {} deg (bounds {} mm, {} deg)",
                arms[index[worst]].arm.id,
                arms[index[0]].arm.id,
                rst_core::fmt::short(e.position_m * 1e3),
                rst_core::fmt::short(e.attitude_rad.to_degrees()),
                rst_core::fmt::short(params.max_grasp_error_m * 1e3),
                rst_core::fmt::short(params.max_grasp_error_rad.to_degrees()),
            ),
        ));
    }
    // ... and as the coordinator sees them at tick 0: the sensed start (the plants' initial
    // sensed state, with their sensor errors, the run's seed and noise streams) moved by each
    // grasp's lever; what passes here passes the coordinator's first check
    let sensed = sensed_start_pors(arms, &index, seed)?;
    let e = rst_coordinate::grasp_error(&space, &sensed);
    if e.position_m > params.max_grasp_error_m || e.attitude_rad > params.max_grasp_error_rad {
        let worst = if e.position_m > params.max_grasp_error_m {
            e.worst_position_arm
        } else {
            e.worst_attitude_arm
        };
        let lever = grasps[worst]
            .translation
            .vector
            .norm()
            .max(grasps[0].translation.vector.norm());
        return Err(at(
            if file.grasps.is_some() {
                "coordination.grasps"
            } else {
                "coordination"
            },
            format!(
                "at the start the arms' sensed poses put the grasp of arm `{}` relative to arm \
                 `{}` {} mm and {} deg from the held one (bounds {} mm, {} deg): the sensor \
                 errors of the plants, times grasp levers of up to {} m",
                arms[index[worst]].arm.id,
                arms[index[0]].arm.id,
                rst_core::fmt::short((e.position_m * 1e6).round() / 1e3),
                rst_core::fmt::short((e.attitude_rad.to_degrees() * 1e3).round() / 1e3),
                rst_core::fmt::short(params.max_grasp_error_m * 1e3),
                rst_core::fmt::short(params.max_grasp_error_rad.to_degrees()),
                rst_core::fmt::short((lever * 1e3).round() / 1e3),
            ),
        ));
    }
    if let Some(o) = object {
        // an object given with grasps: each grasp must be where its arm is
        for (k, t) in starts.iter().enumerate() {
            let d = rst_kinematics::pose_error(&(o * grasps[k]), t);
            let (p, a) = (d.fixed_rows::<3>(0).norm(), d.fixed_rows::<3>(3).norm());
            if p > params.max_grasp_error_m || a > params.max_grasp_error_rad {
                return Err(at(
                    "coordination.object",
                    format!(
                        "at the start arm `{}` is {} mm and {} deg from its grasp on the object \
                         (bounds {} mm, {} deg)",
                        arms[index[k]].arm.id,
                        rst_core::fmt::short(p * 1e3),
                        rst_core::fmt::short(a.to_degrees()),
                        rst_core::fmt::short(params.max_grasp_error_m * 1e3),
                        rst_core::fmt::short(params.max_grasp_error_rad.to_degrees()),
                    ),
                ));
            }
        }
    }
    let coop = Cooperation {
        arms: index,
        world_from_object,
        grasps,
        command: file.command.clone(),
        params,
        size_m: size,
        form: file.form.clone(),
    };
    // build the coordinator once, so that command errors surface at load time
    match &coop.form {
        CooperativeForm::PerArm => {
            build(&coop, arms, dir).map_err(|e| build_error("coordination.command", e))?;
        }
        CooperativeForm::Joint(_) => {
            build_joint(&coop, arms, dir).map_err(|e| match e {
                BuildError::Module(rst_core::ModuleError::InvalidParam { field, reason })
                    if field.starts_with("damping") || field.starts_with("weights") =>
                {
                    at(format!("coordination.form.{field}"), reason)
                }
                BuildError::Module(rst_core::ModuleError::InvalidParam { field, reason })
                    if field == "arms" =>
                {
                    at("coordination.arms", reason)
                }
                e => build_error("coordination.command", e),
            })?;
        }
    }
    Ok(coop)
}

/// The coordinated arms of `coop` as the coordinators take them.
fn held_arms(coop: &Cooperation, arms: &[ArmSetup]) -> Vec<CoordinatedArm> {
    coop.arms
        .iter()
        .zip(&coop.grasps)
        .map(|(&i, g)| CoordinatedArm {
            id: arms[i].arm.id.clone(),
            dof: arms[i].arm.model.dof(),
            world_from_base: arms[i].arm.world_from_base,
            object_from_grasp: *g,
        })
        .collect()
}

/// Build the joint form's coordinator of `coop` (whatever its `form` says) over `arms`;
/// `dir` resolves data paths.
pub fn build_joint(
    coop: &Cooperation,
    arms: &[ArmSetup],
    dir: &Path,
) -> Result<rst_coordinate::CooperativeJoint, BuildError> {
    let joint = match &coop.form {
        CooperativeForm::Joint(p) => p.clone(),
        CooperativeForm::PerArm => rst_coordinate::JointParams::default(),
    };
    let source = modules::build_command_for(
        &coop.command,
        &CommandTarget::object(coop.world_from_object),
        dir,
    )?;
    let limits = coop
        .arms
        .iter()
        .map(|&i| rst_resolve::shared::rate_limits(arms[i].arm.model.joints()))
        .collect();
    rst_coordinate::CooperativeJoint::new(
        held_arms(coop, arms),
        limits,
        source,
        &coop.params,
        &joint,
    )
    .map_err(BuildError::Module)
}

/// Build the coordinator of `coop` over `arms` (the scenario's, all of them); `dir` resolves
/// data paths.
pub fn build(
    coop: &Cooperation,
    arms: &[ArmSetup],
    dir: &Path,
) -> Result<rst_coordinate::Cooperative, BuildError> {
    let source = modules::build_command_for(
        &coop.command,
        &CommandTarget::object(coop.world_from_object),
        dir,
    )?;
    rst_coordinate::Cooperative::new(held_arms(coop, arms), source, &coop.params)
        .map_err(BuildError::Module)
}

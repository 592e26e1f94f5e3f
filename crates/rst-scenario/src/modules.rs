//! The module registry: one serde enum per role, each variant the file form of one module
//! crate's `Params`, and the functions that build the modules.
//!
//! Adding a formulation is one variant here and one match arm in [`build_resolver`]
//! (see `docs/adding-a-formulation.md`).

use crate::ArmSetup;
use rst_core::{ModuleError, Plant, Resolver};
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

mod command;
pub use command::{
    build_command, build_command_for, goals_for, goals_in_base, CommandConfig, CommandTarget,
    GoalFile, GoalFrame, GoalPose, JogFile, TwistFileConfig,
};

/// The kinematics stage of an arm: the POR pose and Jacobian of its sensed state with the
/// controller's model of the arm (the scenario's model), once per cycle, for the arm's command
/// source and resolver.
pub fn build_kinematics(setup: &ArmSetup) -> Box<dyn rst_core::StateKinematics> {
    Box::new(rst_kinematics::KinematicsStage::new(&setup.arm.model))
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

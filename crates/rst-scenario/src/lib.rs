#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod coordination;
mod error;
pub mod modules;
mod paths;

pub use coordination::{Cooperation, CoordinationFile};
pub use error::ScenarioError;
pub use modules::{CommandConfig, PlantConfig, ResolverConfig};

use nalgebra::{Isometry3, Translation3, Vector3};
use rst_core::fmt::short;
use rst_core::source::{self, SourceError};
use rst_core::JointVec;
use rst_exec::OverrunPolicy;
use rst_kinematics::{from_rpy, ArmModel, PlacedArm};
use rst_record::{Compression, Encoding};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A pose as written in files: position \[m\] and roll-pitch-yaw \[deg\] (fixed X, Y, Z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct PoseFile {
    /// Position \[m\].
    #[serde(default)]
    pub xyz_m: (f64, f64, f64),
    /// Roll, pitch, yaw \[deg\], `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    #[serde(default)]
    pub rpy_deg: (f64, f64, f64),
}

impl PoseFile {
    /// The pose as an isometry (SI).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let (x, y, z) = self.xyz_m;
        let (r, p, yaw) = self.rpy_deg;
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            from_rpy(r.to_radians(), p.to_radians(), yaw.to_radians()),
        )
    }

    /// Every number with its field path relative to the pose, for finiteness checks.
    pub(crate) fn numbers(&self) -> [(&'static str, f64); 6] {
        [
            ("xyz_m[0]", self.xyz_m.0),
            ("xyz_m[1]", self.xyz_m.1),
            ("xyz_m[2]", self.xyz_m.2),
            ("rpy_deg[0]", self.rpy_deg.0),
            ("rpy_deg[1]", self.rpy_deg.1),
            ("rpy_deg[2]", self.rpy_deg.2),
        ]
    }
}

/// Recording options as written in the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct RecordFile {
    /// Output MCAP path, relative to the working directory (default `runs/<name>.mcap`).
    #[serde(default)]
    pub path: Option<String>,
    /// Longest stretch of sim time in one MCAP chunk \[ms\] (default 1000).
    #[serde(default = "default_chunk_ms")]
    pub chunk_ms: f64,
    /// Record at all (default true).
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Encoding of the per-cycle messages, `Json` (default) or `Protobuf`
    /// (`docs/recording.md`).
    #[serde(default)]
    pub encoding: Encoding,
    /// Compression of the MCAP chunks, `Zstd` (default), `Lz4` or `None`
    /// (`docs/recording.md`).
    #[serde(default)]
    pub compression: Compression,
}

impl Default for RecordFile {
    fn default() -> Self {
        Self {
            path: None,
            chunk_ms: default_chunk_ms(),
            enabled: true,
            encoding: Encoding::default(),
            compression: Compression::default(),
        }
    }
}

fn default_chunk_ms() -> f64 {
    1000.0
}
fn yes() -> bool {
    true
}
fn default_rate() -> f64 {
    12.5
}

/// One arm as written in the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct ArmFile {
    /// Arm id, unique in the scenario; prefixes its MCAP topics and frames.
    pub id: String,
    /// Arm file, relative to the scenario file's folder: an rst model (RON), a URDF (`.urdf`
    /// or `.xml`), or a RON file that points at a URDF (`docs/urdf.md`).
    pub model: String,
    /// URDF import options (`base_link`, `tip_link`, ...; `docs/urdf.md`) when `model` is a
    /// URDF or points at one; each overrides the option file's value. Not for an rst model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<rst_urdf::UrdfOptions>,
    /// Pose of the arm's base in `world`.
    #[serde(default)]
    pub world_from_base: PoseFile,
    /// Point of resolution in the last joint frame \[m\], overriding the model's.
    #[serde(default)]
    pub por_offset_m: Option<(f64, f64, f64)>,
    /// Initial joint angles \[deg\], one per joint, in the model's joint convention.
    pub q0_deg: Vec<f64>,
    /// Command source; none for an arm a `coordination` commands.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<CommandConfig>,
    /// Redundancy resolution; none for an arm the joint form of a cooperative coordination
    /// resolves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolver: Option<ResolverConfig>,
    /// The arm itself (default: the simulated arm with the model's motor and sensor defaults).
    #[serde(default)]
    pub plant: PlantConfig,
}

/// A scenario file as written (degrees, milliseconds). [`Scenario::load`] checks and converts it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct ScenarioFile {
    /// Scenario name (default output file `runs/<name>.mcap`).
    pub name: String,
    /// Control rate \[Hz\], > 0 (default 12.5, the paper's).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Longest run time \[s\], > 0.
    pub duration_s: f64,
    /// Seed of every random generator of the run (default 0).
    #[serde(default)]
    pub seed: u64,
    /// End the run as soon as every arm has arrived or stalled (default true).
    #[serde(default = "yes")]
    pub stop_when_done: bool,
    /// The arms, at least one.
    pub arms: Vec<ArmFile>,
    /// Recording options.
    #[serde(default)]
    pub record: RecordFile,
    /// What `--realtime` does on a missed deadline: `Warn` (default), `Skip` or `Abort`.
    #[serde(default)]
    pub overrun_policy: OverrunPolicy,
    /// The most control cycles a run may take, `duration_s` times `rate_hz` (default
    /// [`DEFAULT_MAX_CYCLES`]); raise it for a longer run.
    #[serde(default = "default_max_cycles")]
    pub max_cycles: u64,
    /// How the arms are commanded together: `None` (default, each arm its own command) or
    /// `Cooperative(...)` (arms holding one object; see [`coordination`]).
    #[serde(default, skip_serializing_if = "CoordinationFile::is_none")]
    pub coordination: CoordinationFile,
}

/// The most control cycles a scenario runs unless its `max_cycles` says otherwise: ten million
/// (2.8 hours at 1 kHz, 9 days at the paper's 12.5 Hz). A bound on the work a file can ask for.
pub const DEFAULT_MAX_CYCLES: u64 = 10_000_000;

fn default_max_cycles() -> u64 {
    DEFAULT_MAX_CYCLES
}

/// One arm of a loaded scenario, SI.
#[derive(Clone, Debug)]
pub struct ArmSetup {
    /// Its id, the model (with the scenario's POR override applied) and the pose of its base
    /// in `world`: what the recorder and the reports are given of it.
    pub arm: PlacedArm,
    /// Model file as resolved from the scenario.
    pub model_path: PathBuf,
    /// Initial joint angles \[rad\].
    pub q0: JointVec,
    /// Command source configuration (file form); none for an arm a coordination commands.
    pub command: Option<CommandConfig>,
    /// Resolver configuration; none for an arm the joint form of a coordination resolves.
    pub resolver: Option<ResolverConfig>,
    /// Plant configuration.
    pub plant: PlantConfig,
}

/// A checked scenario, SI inside.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The scenario file path.
    pub path: PathBuf,
    /// Its text, for recording as metadata.
    pub text: String,
    /// The file form, as parsed.
    pub file: ScenarioFile,
    /// Control period \[s\].
    pub dt_s: f64,
    /// Longest run time \[s\].
    pub duration_s: f64,
    /// Seed.
    pub seed: u64,
    /// The arms.
    pub arms: Vec<ArmSetup>,
    /// Output MCAP path (None when recording is disabled).
    pub record_path: Option<PathBuf>,
    /// Longest sim time in one chunk \[s\].
    pub chunk_s: f64,
    /// The cooperative coordination, when the scenario has one.
    pub coordination: Option<Cooperation>,
}

/// The model files in the folder of a model path that does not exist, as the alternatives of
/// a "not found" message: `; models there: `a.ron`, `b.ron``, or nothing when the folder does
/// not exist or holds no arm model (a RON file with a top-level `geometry`).
fn models_beside(missing: &Path) -> String {
    let Some(dir) = missing.parent() else {
        return String::new();
    };
    let Ok(entries) = std::fs::read_dir(if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    }) else {
        return String::new();
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "ron"))
        // arm models have a top-level `geometry`; scenarios beside them are no alternative
        .filter(|p| {
            source::read_text(p).is_ok_and(|text| source::locate(&text, "geometry").is_some())
        })
        .filter_map(|p| p.file_name().map(|n| format!("`{}`", n.to_string_lossy())))
        .collect();
    if names.is_empty() {
        return String::new();
    }
    names.sort();
    format!("; models there: {}", names.join(", "))
}

/// The model of arm `i` (`arm`, as written in the scenario `text` of `file_name`) from its
/// resolved arm file `model_path`, through [`rst_urdf::load_arm`]: an rst model, a URDF, or a
/// RON file pointing at a URDF, with the arm's `urdf` options over the file's.
///
/// Errors are located: an rst model file that does not load is [`ScenarioError::Model`];
/// a URDF error about an option the arm sets points at that option (`arms[0].urdf.tip_link`),
/// any other URDF error at the arm's `urdf` or `model` field, with the URDF's own file, line
/// and element in the message.
fn load_model(
    file_name: &str,
    text: &str,
    i: usize,
    arm: &ArmFile,
    model_path: &Path,
) -> Result<ArmModel, ScenarioError> {
    let f = |name: &str| format!("arms[{i}].{name}");
    let options = arm.urdf.clone().unwrap_or_default();
    let loaded = rst_urdf::load_arm(model_path, &options).map_err(|e| match e {
        rst_urdf::UrdfError::Model(source) => ScenarioError::Model {
            scenario: file_name.to_string(),
            arm: arm.id.clone(),
            model: model_path.display().to_string(),
            source: Box::new(source),
        },
        e => {
            let field = e
                .option()
                .map(|o| f(&format!("urdf.{o}")))
                .filter(|p| source::locate(text, p).is_some())
                .or_else(|| Some(f("urdf")).filter(|p| source::locate(text, p).is_some()))
                .unwrap_or_else(|| f("model"));
            SourceError::at_field(file_name, text, &field, e.to_string()).into()
        }
    })?;
    match loaded {
        rst_urdf::ArmSource::Ron(_) if arm.urdf.is_some() => Err(SourceError::at_field(
            file_name,
            text,
            &f("urdf"),
            format!(
                "URDF import options, but model `{}` is an rst model, not a URDF",
                arm.model
            ),
        )
        .into()),
        loaded => Ok(loaded.into_model()),
    }
}

impl Scenario {
    /// Read, parse and check a scenario file; model files are resolved relative to its folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = source::read_text(path).map_err(|e| ScenarioError::Io {
            file: e.file,
            message: e.kind.to_string(),
        })?;
        Self::from_str(path, &text)
    }

    /// Parse and check scenario `text`, as if read from `path`.
    pub fn from_str(path: &Path, text: &str) -> Result<Self, ScenarioError> {
        let file_name = path.display().to_string();
        source::check_nesting(&file_name, text)?;
        let file: ScenarioFile = source::ron_options().from_str(text).map_err(|e| {
            let mut located = source::ron_error(&file_name, &e);
            // RON names an unknown variant by its type (`ResolverConfig`) and an unknown field
            // by its bare name: name the scenario's field instead (`arms[0].resolver`).
            if matches!(
                e.code,
                ron::Error::NoSuchEnumVariant { .. } | ron::Error::NoSuchStructField { .. }
            ) {
                if let Some(path) = located.pos.and_then(|p| paths::field_path_at(text, p)) {
                    located.field = Some(path);
                }
            }
            ScenarioError::from(located)
        })?;
        let at = |field: &str, message: String| -> ScenarioError {
            SourceError::at_field(&file_name, text, field, message).into()
        };
        if !(rst_exec::MIN_RATE_HZ..=rst_exec::MAX_RATE_HZ).contains(&file.rate_hz) {
            return Err(at(
                "rate_hz",
                format!(
                    "rate must be from {} Hz (a period of 1000 s) to {} Hz (1 us), got {}",
                    short(rst_exec::MIN_RATE_HZ),
                    short(rst_exec::MAX_RATE_HZ),
                    short(file.rate_hz)
                ),
            ));
        }
        if !(file.duration_s.is_finite() && file.duration_s > 0.0) {
            return Err(at(
                "duration_s",
                format!(
                    "duration must be a finite number > 0 s, got {}",
                    short(file.duration_s)
                ),
            ));
        }
        if let Err(message) = cycles_within(file.rate_hz, file.duration_s, file.max_cycles) {
            return Err(at("duration_s", message));
        }
        if !(file.record.chunk_ms.is_finite() && file.record.chunk_ms > 0.0) {
            return Err(at(
                "record.chunk_ms",
                format!(
                    "chunk length must be > 0 ms, got {}",
                    rst_core::fmt::short(file.record.chunk_ms)
                ),
            ));
        }
        if file.arms.is_empty() {
            return Err(at("arms", "the scenario has no arms".into()));
        }
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        // the arms a coordination commands have no command of their own
        let coordinated: Vec<&str> = match &file.coordination {
            CoordinationFile::None => Vec::new(),
            CoordinationFile::Cooperative(c) => match &c.arms {
                Some(ids) => ids.iter().map(String::as_str).collect(),
                None => file.arms.iter().map(|a| a.id.as_str()).collect(),
            },
        };
        // ... and with the joint form, no resolver of their own either
        let joint_form = matches!(
            &file.coordination,
            CoordinationFile::Cooperative(c) if matches!(c.form, coordination::CooperativeForm::Joint(_))
        );
        let mut arms = Vec::with_capacity(file.arms.len());
        for (i, a) in file.arms.iter().enumerate() {
            let f = |name: &str| format!("arms[{i}].{name}");
            if a.id.trim().is_empty()
                || a.id
                    .contains(|c: char| c.is_whitespace() || c.is_control() || c == '/')
            {
                return Err(at(
                    &f("id"),
                    format!(
                        "arm id `{}` must be non-empty, without spaces, control characters or `/`",
                        a.id.escape_debug()
                    ),
                ));
            }
            if let Some(j) = file.arms[..i].iter().position(|b| b.id == a.id) {
                return Err(at(
                    &f("id"),
                    format!("arm id `{}` is already used by arms[{j}]", a.id),
                ));
            }
            for (name, v) in a.world_from_base.numbers() {
                let check = if name.starts_with("xyz_m") {
                    rst_core::limits::length_m(v)
                } else {
                    rst_core::limits::angle_deg(v)
                };
                if let Err(m) = check {
                    return Err(at(&f(&format!("world_from_base.{name}")), m));
                }
            }
            match (coordinated.contains(&a.id.as_str()), &a.command) {
                (true, Some(_)) => {
                    return Err(at(
                        &f("command"),
                        format!(
                            "arm `{}` holds the object of the cooperative `coordination`: it \
                             moves with the object, whose command is `coordination.command`; \
                             remove this `command`",
                            a.id
                        ),
                    ))
                }
                (false, None) => {
                    return Err(at(
                        &format!("arms[{i}]"),
                        format!(
                            "arm `{}` has no `command` (missing field `command`), and no \
                             coordination commands it",
                            a.id
                        ),
                    ))
                }
                _ => {}
            }
            let resolved_jointly = joint_form && coordinated.contains(&a.id.as_str());
            match (resolved_jointly, &a.resolver) {
                (true, Some(_)) => {
                    return Err(at(
                        &f("resolver"),
                        format!(
                            "arm `{}` is resolved with the other arms by the joint form of the \
                             `coordination` (`form: Joint(...)`): remove this `resolver`",
                            a.id
                        ),
                    ))
                }
                (false, None) => {
                    return Err(at(
                        &format!("arms[{i}]"),
                        format!(
                            "arm `{}` has no `resolver` (missing field `resolver`)",
                            a.id
                        ),
                    ))
                }
                _ => {}
            }
            let model_path = dir.join(&a.model);
            if model_path.is_dir() {
                return Err(at(
                    &f("model"),
                    format!(
                        "model `{}` is a folder ({}), not a model file",
                        a.model,
                        model_path.display()
                    ),
                ));
            }
            if !model_path.exists() {
                return Err(at(
                    &f("model"),
                    format!(
                        "model file `{}` not found (looked for {}){}",
                        a.model,
                        model_path.display(),
                        models_beside(&model_path)
                    ),
                ));
            }
            let mut model = load_model(&file_name, text, i, a, &model_path)?;
            if let Some((x, y, z)) = a.por_offset_m {
                for (k, v) in [x, y, z].iter().enumerate() {
                    if let Err(m) = rst_core::limits::length_m(*v) {
                        return Err(at(&f(&format!("por_offset_m[{k}]")), m));
                    }
                }
                model = model.with_por_offset(Vector3::new(x, y, z));
            }
            if a.q0_deg.len() != model.dof() {
                return Err(at(
                    &f("q0_deg"),
                    format!(
                        "{} initial joint angles for the {} joints of model `{}`",
                        a.q0_deg.len(),
                        model.dof(),
                        model.name()
                    ),
                ));
            }
            for (k, (v, j)) in a.q0_deg.iter().zip(model.joints()).enumerate() {
                if !v.is_finite() {
                    return Err(at(
                        &f(&format!("q0_deg[{k}]")),
                        format!("not a finite number: {v}"),
                    ));
                }
                // the plant's own test, on the same radians: a start the loader takes, the plant
                // takes too
                let r = v.to_radians();
                if r < j.low_rad || r > j.high_rad {
                    return Err(at(
                        &f(&format!("q0_deg[{k}]")),
                        format!(
                            "{} deg is outside the hardstops [{}, {}] deg of joint `{}`",
                            short(*v),
                            short(j.low_rad.to_degrees()),
                            short(j.high_rad.to_degrees()),
                            j.name
                        ),
                    ));
                }
            }
            let q0 = JointVec::from_iterator(model.dof(), a.q0_deg.iter().map(|d| d.to_radians()));
            let setup = ArmSetup {
                arm: PlacedArm {
                    id: a.id.clone(),
                    model,
                    world_from_base: a.world_from_base.to_isometry(),
                },
                model_path,
                q0,
                command: a.command.clone(),
                resolver: a.resolver.clone(),
                plant: a.plant.clone(),
            };
            // Build every module once, so that parameter errors surface at load time.
            modules::check_arm(&setup, &dir).map_err(|(role, e)| match e {
                modules::BuildError::Field { field, message } if field.is_empty() => {
                    at(&f(role), message)
                }
                modules::BuildError::Field { field, message } => {
                    at(&f(&format!("{role}.{field}")), message)
                }
                modules::BuildError::Module(source) => ScenarioError::Module {
                    file: file_name.clone(),
                    pos: source::locate(text, &f(role)),
                    arm: a.id.clone(),
                    role,
                    source: Box::new(source),
                },
            })?;
            arms.push(setup);
        }
        let coordination = match &file.coordination {
            CoordinationFile::None => None,
            CoordinationFile::Cooperative(c) => {
                let mut coop = coordination::check(c, &arms, 1.0 / file.rate_hz, file.seed, &dir)
                    .map_err(|(field, message)| at(&field, message))?;
                // a run has the coordinated arms first, in the coordination's order, then the
                // others in the file's order: the order of the graph's arm taps, the topics,
                // the summary and the plants' noise streams
                let order: Vec<usize> = coop
                    .arms
                    .iter()
                    .copied()
                    .chain((0..arms.len()).filter(|i| !coop.arms.contains(i)))
                    .collect();
                let mut taken: Vec<Option<ArmSetup>> = arms.into_iter().map(Some).collect();
                arms = order
                    .iter()
                    .map(|&i| taken[i].take().expect("a permutation"))
                    .collect();
                coop.arms = (0..coop.arms.len()).collect();
                Some(coop)
            }
        };
        let record_path = file.record.enabled.then(|| {
            PathBuf::from(
                file.record
                    .path
                    .clone()
                    .unwrap_or_else(|| format!("runs/{}.mcap", file.name)),
            )
        });
        Ok(Self {
            path: path.to_path_buf(),
            text: text.to_string(),
            dt_s: 1.0 / file.rate_hz,
            duration_s: file.duration_s,
            seed: file.seed,
            arms,
            record_path,
            chunk_s: file.record.chunk_ms * 1e-3,
            coordination,
            file,
        })
    }

    /// The number of control cycles of a run of `duration_s` (the scenario's, or one given
    /// on the command line), or why it exceeds the scenario's `max_cycles`.
    pub fn cycles_for(&self, duration_s: f64) -> Result<u64, String> {
        cycles_within(1.0 / self.dt_s, duration_s, self.file.max_cycles)
    }

    /// Number of control cycles in the full duration (`ceil(duration / dt)`, at least 1).
    pub fn max_ticks(&self) -> u64 {
        ((self.duration_s / self.dt_s) - 1e-9).ceil().max(1.0) as u64
    }

    /// The folder model and data paths are resolved against.
    pub fn dir(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
}

/// The cycles of `duration_s` at `rate_hz` (as the executive counts them), or why they are more
/// than `max_cycles`.
fn cycles_within(rate_hz: f64, duration_s: f64, max_cycles: u64) -> Result<u64, String> {
    let ticks =
        rst_exec::ExecConfig::ticks_for_duration(rate_hz, duration_s).map_err(|e| e.to_string())?;
    if ticks > max_cycles {
        return Err(format!(
            "{} s at {} Hz is {ticks} cycles, more than `max_cycles` ({max_cycles}); raise \
             `max_cycles` to run that long",
            short(duration_s),
            short(rate_hz)
        ));
    }
    Ok(ticks)
}

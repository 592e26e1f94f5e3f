//! What the recorder is told about a run before its first cycle.

use crate::RecordError;
use nalgebra::Isometry3;
use rst_kinematics::PlacedArm;

/// Everything about the run that goes into the file once, at the start, as MCAP metadata.
#[derive(Clone, Debug)]
pub struct RecorderSetup {
    /// Run name (the scenario's `name`).
    pub name: String,
    /// The arms, in the order `record` receives their cycles. Arm 0 is the reference of
    /// `/coordination/error`.
    pub arms: Vec<PlacedArm>,
    /// Path of the scenario file as given (for the record only).
    pub scenario_file: String,
    /// The scenario file's text, verbatim.
    pub scenario_text: String,
    /// The resolved parameters in SI units, as text (pretty JSON or RON, the caller's choice).
    pub parameters_si: String,
    /// Media type of `parameters_si`, e.g. `application/json` or `text/x-ron`.
    pub parameters_format: String,
    /// Seed of the run's random number generators.
    pub seed: u64,
    /// Control rate \[Hz\], > 0. `log_time = tick * round(1e9 / rate_hz)` ns.
    pub rate_hz: f64,
    /// The arms that hold one rigid object together, when they do (a cooperative run:
    /// `/object/pose`, the `object` frame and box, and the grasp errors of
    /// `/coordination/error`); `None` records exactly what a run without one records.
    pub cooperation: Option<CooperationSetup>,
}

/// Arms holding one rigid object (`rst_coordinate::CooperativeSpace`): which arms, where each
/// holds the object, and the object's size for the drawing. See `docs/recording.md`, "Cooperative
/// runs".
#[derive(Clone, Debug, PartialEq)]
pub struct CooperationSetup {
    /// Indices into [`RecorderSetup::arms`] of the holding arms, in the coordination's order
    /// (at least two, each once); `arms[0]` is the reference of the grasp errors.
    pub arms: Vec<usize>,
    /// Grasp `i` (of `arms[i]`): `G_i = object_from_grasp[i]`, that arm's POR pose in the object
    /// frame while holding (`world_from_por = world_from_object * G_i`) \[m\]. One per arm.
    pub object_from_grasp: Vec<Isometry3<f64>>,
    /// Edge lengths of the object's box along its frame's x, y, z \[m\], finite and >= 0 (the
    /// `/scene` drawing only).
    pub size_m: [f64; 3],
}

/// How the per-cycle messages are encoded (`/<arm>/joint_state`, `/<arm>/por`,
/// `/<arm>/resolver`, `/<arm>/events`, `/tf`, `/coordination/error`, `/object/pose`). `/scene`, `/log` and the
/// topics of [`crate::McapRecorder::add_topic`] are JSON either way. Both carry the same fields
/// and values, and [`crate::read`] gives the same JSON values for both (tested).
///
/// A scenario's `record.encoding` spells it `Json` or `Protobuf` (serde); with the cargo
/// feature `clap`, the command line's `--encoding` spells it `json` or `protobuf`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum Encoding {
    /// JSON with a JSON schema (default): human-readable payloads; non-finite numbers become
    /// `null`.
    #[default]
    #[cfg_attr(
        feature = "clap",
        value(help = "JSON with JSON schemas (readable payloads)")
    )]
    Json,
    /// Protocol buffers with a `FileDescriptorSet` schema: doubles as 8 raw bytes instead of up
    /// to 24 characters of text, no field names in the payload. About a third of the bytes of
    /// JSON before compression, smaller files after it, and a cycle about three times cheaper
    /// to record (`docs/performance.md`). Non-finite numbers keep their IEEE value.
    #[cfg_attr(
        feature = "clap",
        value(help = "Protocol buffers (same content, smaller, cheaper to write)")
    )]
    Protobuf,
}

/// How MCAP chunks are compressed. All three are deterministic (single-threaded); they differ
/// in file size and in the cost of a cycle (`docs/performance.md` has the figures).
///
/// A scenario's `record.compression` spells it `Zstd`, `Lz4` or `None` (serde); with the cargo
/// feature `clap`, the command line's `--compression` spells it `zstd`, `lz4` or `none`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum Compression {
    /// zstd at [`RecorderOptions::zstd_level`] (default): the smallest files.
    #[default]
    #[cfg_attr(feature = "clap", value(help = "zstd (smallest files)"))]
    Zstd,
    /// LZ4 (frame format, fast mode): larger files, compression several times cheaper.
    #[cfg_attr(feature = "clap", value(help = "LZ4 (cheaper, larger)"))]
    Lz4,
    /// Uncompressed chunks: the largest files, no compression cost at all.
    #[cfg_attr(feature = "clap", value(help = "Uncompressed chunks"))]
    None,
}

/// Recorder tuning; [`Default`] is what runs use.
#[derive(Clone, Debug, PartialEq)]
pub struct RecorderOptions {
    /// End the current chunk once it spans this much sim time \[s\], > 0. Default 1 s: a killed
    /// run loses at most the last chunk, so at most this much.
    pub chunk_period_s: f64,
    /// Also end a chunk when its uncompressed size passes this many bytes (default 4 MiB).
    pub chunk_size_bytes: u64,
    /// Re-send `/scene` every this much sim time \[s\], > 0 (default 1 s).
    pub scene_period_s: f64,
    /// zstd level, 1 to 19 (default 1: on these payloads it is both faster and smaller than
    /// zstd's usual 3, see `docs/recording.md`).
    pub zstd_level: u32,
    /// Encoding of the per-cycle messages (default [`Encoding::Json`]).
    pub encoding: Encoding,
    /// Chunk compression (default [`Compression::Zstd`]).
    pub compression: Compression,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            chunk_period_s: 1.0,
            chunk_size_bytes: 4 * 1024 * 1024,
            scene_period_s: 1.0,
            zstd_level: 1,
            encoding: Encoding::default(),
            compression: Compression::default(),
        }
    }
}

impl RecorderSetup {
    /// A setup with empty scenario text and parameters, seed 0, for tools and tests.
    pub fn new(name: impl Into<String>, rate_hz: f64, arms: Vec<PlacedArm>) -> Self {
        Self {
            name: name.into(),
            arms,
            scenario_file: String::new(),
            scenario_text: String::new(),
            parameters_si: String::new(),
            parameters_format: "application/json".to_string(),
            seed: 0,
            rate_hz,
            cooperation: None,
        }
    }

    /// Period in integer nanoseconds, the unit of every MCAP time in the file.
    pub fn dt_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }

    pub(crate) fn validate(&self, options: &RecorderOptions) -> Result<(), RecordError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(RecordError::setup("rate_hz", "must be finite and > 0"));
        }
        if self.dt_ns() == 0 {
            return Err(RecordError::setup(
                "rate_hz",
                "period is below 1 ns (rate above 1 GHz)",
            ));
        }
        if self.arms.is_empty() {
            return Err(RecordError::setup("arms", "at least one arm is needed"));
        }
        for (i, arm) in self.arms.iter().enumerate() {
            if arm.id.is_empty()
                || !arm
                    .id
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(RecordError::setup(
                    format!("arms[{i}].id"),
                    format!(
                        "`{}` must be non-empty and use only letters, digits, `_` and `-`",
                        arm.id
                    ),
                ));
            }
            if arm.id == "coordination" || arm.id == "exec" {
                return Err(RecordError::setup(
                    format!("arms[{i}].id"),
                    format!("`{}` is reserved for other topics", arm.id),
                ));
            }
            if let Some(j) = self.arms[..i].iter().position(|a| a.id == arm.id) {
                return Err(RecordError::setup(
                    format!("arms[{i}].id"),
                    format!("`{}` is already the id of arms[{j}]", arm.id),
                ));
            }
            let t = &arm.world_from_base;
            if !(t.translation.vector.iter().all(|v| v.is_finite())
                && t.rotation.coords.iter().all(|v| v.is_finite()))
            {
                return Err(RecordError::setup(
                    format!("arms[{i}].world_from_base"),
                    "must be finite",
                ));
            }
        }
        if let Some(c) = &self.cooperation {
            self.validate_cooperation(c)?;
        }
        if !(options.chunk_period_s.is_finite() && options.chunk_period_s > 0.0) {
            return Err(RecordError::setup(
                "options.chunk_period_s",
                "must be finite and > 0",
            ));
        }
        if !(options.scene_period_s.is_finite() && options.scene_period_s > 0.0) {
            return Err(RecordError::setup(
                "options.scene_period_s",
                "must be finite and > 0",
            ));
        }
        if options.chunk_size_bytes == 0 {
            return Err(RecordError::setup(
                "options.chunk_size_bytes",
                "must be > 0",
            ));
        }
        if !(1..=19).contains(&options.zstd_level) {
            return Err(RecordError::setup(
                "options.zstd_level",
                format!("{} is outside 1 to 19", options.zstd_level),
            ));
        }
        Ok(())
    }

    fn validate_cooperation(&self, c: &CooperationSetup) -> Result<(), RecordError> {
        if c.arms.len() < 2 {
            return Err(RecordError::setup(
                "cooperation.arms",
                format!(
                    "a cooperation needs at least two arms, got {}",
                    c.arms.len()
                ),
            ));
        }
        for (i, &a) in c.arms.iter().enumerate() {
            if a >= self.arms.len() {
                return Err(RecordError::setup(
                    format!("cooperation.arms[{i}]"),
                    format!(
                        "{a} is not an arm index (the setup has {})",
                        self.arms.len()
                    ),
                ));
            }
            if let Some(j) = c.arms[..i].iter().position(|b| *b == a) {
                return Err(RecordError::setup(
                    format!("cooperation.arms[{i}]"),
                    format!("arm {a} is already cooperation.arms[{j}]"),
                ));
            }
        }
        if let Some(i) = self.arms.iter().position(|a| a.id == "object") {
            return Err(RecordError::setup(
                format!("arms[{i}].id"),
                "`object` is reserved for the object's topic in a cooperative run",
            ));
        }
        if c.object_from_grasp.len() != c.arms.len() {
            return Err(RecordError::setup(
                "cooperation.object_from_grasp",
                format!(
                    "{} grasps for {} arms: one grasp per arm",
                    c.object_from_grasp.len(),
                    c.arms.len()
                ),
            ));
        }
        for (i, g) in c.object_from_grasp.iter().enumerate() {
            if !(g.translation.vector.iter().all(|v| v.is_finite())
                && g.rotation.coords.iter().all(|v| v.is_finite()))
            {
                return Err(RecordError::setup(
                    format!("cooperation.object_from_grasp[{i}]"),
                    "must be finite",
                ));
            }
        }
        if !c.size_m.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(RecordError::setup(
                "cooperation.size_m",
                format!("{:?} must be finite and >= 0", c.size_m),
            ));
        }
        Ok(())
    }
}

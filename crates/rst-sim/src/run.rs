//! Running a scenario: `rst-sim SCENARIO.ron [options]`, the main job.
//!
//! The scenario (`rst-scenario`) builds every module; the executive (`rst-exec`) runs them at
//! the scenario's rate; a [`RunSink`] records every cycle to MCAP (`rst-record`) and keeps the
//! run statistics of the summary table. On a terminal, a run that lasts longer than a second
//! shows a progress bar, drawn by the calling thread from the executive's progress counter
//! while the executive runs on a thread of its own. Whatever ends the run (every
//! arm arrived, a stall, a module error or panic, SIGINT, a failing writer), the sink's
//! `finish` closes the MCAP file with its summary where the process survives, and the exit code
//! says what happened (see [`ExitKind`] and `docs/cli.md`).

use crate::UsageError;
use anyhow::Context;
use clap::{Args, ValueEnum};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rst_core::{ArmCycle, JointFlags, ModuleError, Reasons, Tick};
use rst_exec::{
    ArmModules, CycleSink, EndReason, ExecConfig, ExecError, Executive, OverrunPolicy, Pacing,
    RunInfo, RunReport, SinkError, Threads,
};
use rst_kinematics::{pose_error, Kinematics};
use rst_record::{
    Compression, Encoding, McapRecorder, RecordReport, RecorderOptions, RecorderSetup,
};
use rst_scenario::{modules, RecordCompression, RecordEncoding, Scenario};
use serde::Serialize;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Arguments of the run form, `rst-sim SCENARIO.ron [options]`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file to run (RON).
    #[arg(value_name = "SCENARIO.ron")]
    pub scenario: Option<PathBuf>,
    /// Output MCAP file (default: the scenario's `record.path`, else `runs/<name>.mcap`).
    #[arg(short = 'o', long = "output", value_name = "OUT.mcap")]
    pub output: Option<PathBuf>,
    /// Pace cycles on the wall clock at the scenario's rate; measure jitter and overruns and
    /// apply the scenario's `overrun_policy`.
    #[arg(long)]
    pub realtime: bool,
    /// Seed of every random generator, overriding the scenario's.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Longest run time in seconds, overriding the scenario's `duration_s`.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// No progress bar, no summary table: errors only.
    #[arg(long)]
    pub quiet: bool,
    /// Do not record (no MCAP file).
    #[arg(long)]
    pub no_record: bool,
    /// Encoding of the per-cycle messages, overriding the scenario's `record.encoding`.
    #[arg(long, value_enum, value_name = "ENCODING")]
    pub encoding: Option<EncodingArg>,
    /// Chunk compression, overriding the scenario's `record.compression`.
    #[arg(long, value_enum, value_name = "COMPRESSION")]
    pub compression: Option<CompressionArg>,
    /// How module stages map to threads.
    #[arg(long, value_enum, default_value_t = ThreadsArg::PerStage)]
    pub threads: ThreadsArg,
    /// Fault injection for tests of the failure paths: `error@TICK`, `panic@TICK` or
    /// `nan@TICK` in the first arm's resolver, `write@BYTES` for an output that fails after
    /// that many bytes.
    #[arg(long, value_name = "KIND@N", hide = true)]
    pub inject_fault: Option<String>,
}

/// `--encoding`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EncodingArg {
    /// JSON with JSON schemas (readable payloads).
    Json,
    /// Protocol buffers (same content, smaller, cheaper to write).
    Protobuf,
}

/// `--compression`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CompressionArg {
    /// zstd (smallest files).
    Zstd,
    /// LZ4 (cheaper, larger).
    Lz4,
    /// Uncompressed chunks.
    None,
}

/// `--threads`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ThreadsArg {
    /// One thread per module and one for the recorder, over bounded channels (STYLE §2).
    PerStage,
    /// Everything on one thread, same order and bit-identical results.
    Single,
}

/// Why a run failed, with its exit code (documented in `docs/cli.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExitKind {
    /// 3: the run ended but some arm stalled or did not arrive within the duration.
    NotArrived,
    /// 4: a module returned an error, panicked, or output a non-finite value.
    Module,
    /// 5: the MCAP file could not be written.
    Write,
    /// 6: a real-time cycle overran with the `Abort` policy.
    Overrun,
    /// 130: interrupted (SIGINT).
    Cancelled,
}

impl ExitKind {
    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            Self::NotArrived => 3,
            Self::Module => 4,
            Self::Write => 5,
            Self::Overrun => 6,
            Self::Cancelled => 130,
        }
    }
}

/// An error that ends `rst-sim` with a specific exit code.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct RunFailure {
    /// What kind of failure.
    pub kind: ExitKind,
    /// What happened.
    pub message: String,
}

/// Output stream of the recorder.
pub trait WriteSeek: Write + Seek + Send {}
impl<T: Write + Seek + Send> WriteSeek for T {}

/// A writer that fails once `limit` bytes have been written (fault injection `write@BYTES`).
struct FailAfter<W> {
    inner: W,
    limit: u64,
    written: u64,
}

impl<W: Write> Write for FailAfter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.written >= self.limit {
            return Err(std::io::Error::other("injected write failure"));
        }
        let n = buf.len().min((self.limit - self.written) as usize);
        let n = self.inner.write(&buf[..n])?;
        self.written += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl<W: Seek> Seek for FailAfter<W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// A parsed `--inject-fault`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fault {
    Error(u64),
    Panic(u64),
    Nan(u64),
    Write(u64),
}

fn parse_fault(text: &str) -> anyhow::Result<Fault> {
    let (kind, n) = text
        .split_once('@')
        .ok_or_else(|| UsageError(format!("--inject-fault `{text}`: expected KIND@N")))?;
    let n: u64 = n.parse().map_err(|_| {
        UsageError(format!(
            "--inject-fault `{text}`: `{n}` is not a whole number"
        ))
    })?;
    Ok(match kind {
        "error" => Fault::Error(n),
        "panic" => Fault::Panic(n),
        "nan" => Fault::Nan(n),
        "write" => Fault::Write(n),
        _ => {
            return Err(UsageError(format!(
                "--inject-fault `{text}`: kind must be error, panic, nan or write"
            ))
            .into())
        }
    })
}

/// A resolver that fails on purpose at one tick (fault injection).
struct FaultyResolver {
    inner: Box<dyn rst_core::Resolver>,
    fault: Fault,
}

impl rst_core::Module for FaultyResolver {
    fn kind(&self) -> &'static str {
        self.inner.kind()
    }
    fn start(&mut self, tick: &Tick) -> Result<(), ModuleError> {
        self.inner.start(tick)
    }
    fn stop(&mut self) -> Result<(), ModuleError> {
        self.inner.stop()
    }
}

impl rst_core::Resolver for FaultyResolver {
    fn step(
        &mut self,
        tick: &Tick,
        cmd: &rst_core::TaskCommand,
        state: &rst_core::JointState,
        out: &mut rst_core::JointCommand,
    ) -> Result<(), ModuleError> {
        self.inner.step(tick, cmd, state, out)?;
        match self.fault {
            Fault::Error(t) if t == tick.index => Err(ModuleError::Failed {
                kind: "fault",
                message: format!("injected error at tick {t}"),
            }),
            Fault::Panic(t) if t == tick.index => panic!("injected panic at tick {t}"),
            Fault::Nan(t) if t == tick.index => {
                out.qd[0] = f64::NAN;
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// Per-arm statistics of a run, for the summary table and the MCAP run summary.
#[derive(Clone, Debug, Serialize)]
pub struct ArmSummary {
    /// Arm id.
    pub id: String,
    /// Command status at the last cycle.
    pub status: String,
    /// Sim time of the first cycle with status arrived \[s\].
    pub arrival_time_s: Option<f64>,
    /// Actual POR position error to the (last) goal at the end \[m\].
    pub final_position_error_m: Option<f64>,
    /// Actual POR attitude error to the (last) goal at the end \[rad\].
    pub final_angle_error_rad: Option<f64>,
    /// Total travel of each joint \[rad\] (sum of |dq| of the actual angles).
    pub joint_travel_rad: Vec<f64>,
    /// Stop contacts per joint.
    pub hit_stop: Vec<u64>,
    /// Cycles in which some joint rested on a stop.
    pub at_stop_cycles: u64,
    /// Cycles in which the plant's rate limit clipped some joint.
    pub plant_rate_limited_cycles: u64,
    /// Cycles in which the resolver scaled its rates down to respect the limits.
    pub resolver_rate_scaled_cycles: u64,
    /// Cycles in which the resolver added damping.
    pub damped_cycles: u64,
}

/// Inter-arm errors relative to the first arm (the paper's Figure 9).
#[derive(Clone, Debug, Serialize, Default)]
pub struct CoordinationSummary {
    /// Largest POR position error between an arm and arm 0 (relative to the initial offset) \[m\].
    pub max_position_m: f64,
    /// RMS of it over the run \[m\].
    pub rms_position_m: f64,
    /// Largest attitude error \[rad\].
    pub max_attitude_rad: f64,
    /// RMS attitude error \[rad\].
    pub rms_attitude_rad: f64,
}

/// The deterministic run summary (no wall-clock data): printed, and written into the MCAP.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Seed used.
    pub seed: u64,
    /// Control rate \[Hz\].
    pub rate_hz: f64,
    /// Complete cycles.
    pub ticks: u64,
    /// Sim time covered \[s\].
    pub sim_time_s: f64,
    /// Why the run ended.
    pub end: String,
    /// Per arm.
    pub arms: Vec<ArmSummary>,
    /// Inter-arm errors (runs of two or more arms).
    pub coordination: Option<CoordinationSummary>,
}

struct ArmStats {
    model: rst_kinematics::ArmModel,
    world_from_base: Isometry3<f64>,
    kin: Kinematics,
    prev_q: Vec<f64>,
    travel: Vec<f64>,
    hit_stop: Vec<u64>,
    at_stop_cycles: u64,
    plant_rate_limited_cycles: u64,
    resolver_rate_scaled_cycles: u64,
    damped_cycles: u64,
    arrival_tick: Option<u64>,
    status: rst_core::CommandStatus,
    final_error: Option<(f64, f64)>,
    goal: Option<Isometry3<f64>>,
    world_from_por: Isometry3<f64>,
}

/// The sink of a run: MCAP recorder (optional) and the statistics of the summary.
pub struct RunSink {
    recorder: Option<McapRecorder<Box<dyn WriteSeek>>>,
    output: Option<PathBuf>,
    arms: Vec<ArmStats>,
    initial_offsets: Vec<Option<(Vector3<f64>, UnitQuaternion<f64>)>>,
    coordination: CoordinationSummary,
    coordination_sq: (f64, f64, u64),
    tick_log: Option<std::fs::File>,
    ticks: u64,
    dt_s: f64,
    name: String,
    seed: u64,
    rate_hz: f64,
    record_error: Option<String>,
    /// Set by `finish`.
    pub summary: Option<RunSummary>,
    /// What the recorder wrote, after `finish`.
    pub record_report: Option<RecordReport>,
}

impl RunSink {
    /// The sink of a run of `scenario`, recording with `recorder` (none: statistics only) into
    /// the file `output` (named in messages).
    pub fn new(
        scenario: &Scenario,
        recorder: Option<McapRecorder<Box<dyn WriteSeek>>>,
        output: Option<PathBuf>,
    ) -> Self {
        let arms = scenario
            .arms
            .iter()
            .map(|a| ArmStats {
                model: a.model.clone(),
                world_from_base: a.world_from_base,
                kin: Kinematics::new(&a.model),
                prev_q: a.q0.as_slice().to_vec(),
                travel: vec![0.0; a.model.dof()],
                hit_stop: vec![0; a.model.dof()],
                at_stop_cycles: 0,
                plant_rate_limited_cycles: 0,
                resolver_rate_scaled_cycles: 0,
                damped_cycles: 0,
                arrival_tick: None,
                status: rst_core::CommandStatus::Idle,
                final_error: None,
                goal: None,
                world_from_por: Isometry3::identity(),
            })
            .collect::<Vec<_>>();
        let n = arms.len();
        Self {
            recorder,
            output,
            arms,
            initial_offsets: vec![None; n],
            coordination: CoordinationSummary::default(),
            coordination_sq: (0.0, 0.0, 0),
            tick_log: None,
            ticks: 0,
            dt_s: scenario.dt_s,
            name: scenario.file.name.clone(),
            seed: scenario.seed,
            rate_hz: 1.0 / scenario.dt_s,
            record_error: None,
            summary: None,
            record_report: None,
        }
    }

    /// Append the index of every cycle handed to the recorder to `log` (one line each,
    /// unbuffered): lets a test that kills the process know which cycles it had completed.
    pub fn with_tick_log(mut self, log: std::fs::File) -> Self {
        self.tick_log = Some(log);
        self
    }

    /// What a recorder error means for the user: names the output file, not the writer.
    fn write_error_message(&self, e: &rst_record::RecordError) -> String {
        let file = self
            .output
            .as_ref()
            .map_or_else(|| "the output".to_string(), |p| p.display().to_string());
        match e {
            rst_record::RecordError::Io { .. } => {
                format!("cannot write {file}: {}", record_error_text(e))
            }
            other => format!("recording to {file} failed: {other}"),
        }
    }

    fn update_stats(&mut self, tick: &Tick, cycles: &[ArmCycle]) {
        for (s, c) in self.arms.iter_mut().zip(cycles) {
            let q = c.actual.q.as_slice();
            for (i, (qi, pi)) in q.iter().zip(s.prev_q.iter_mut()).enumerate() {
                s.travel[i] += (qi - *pi).abs();
                *pi = *qi;
            }
            let mut at_stop = false;
            let mut limited = false;
            for (i, f) in c.plant_flags.iter().enumerate() {
                if f.contains(JointFlags::HIT_STOP) {
                    s.hit_stop[i] += 1;
                }
                at_stop |= f.at_stop();
                limited |= f.contains(JointFlags::RATE_LIMITED);
            }
            s.at_stop_cycles += u64::from(at_stop);
            s.plant_rate_limited_cycles += u64::from(limited);
            let r = c.joint_command.diagnostics.reasons;
            s.resolver_rate_scaled_cycles += u64::from(r.contains(Reasons::RATE_LIMITED));
            s.damped_cycles += u64::from(r.contains(Reasons::DAMPED));
            s.status = c.command.status;
            if s.arrival_tick.is_none() && c.command.status == rst_core::CommandStatus::Arrived {
                s.arrival_tick = Some(tick.index);
            }
            if let Some(goal) = c.command.goal_in_base {
                s.goal = Some(goal);
            }
            if s.kin.update_fk(&s.model, q).is_ok() {
                let base_from_por = *s.kin.base_from_por();
                s.world_from_por = s.world_from_base * base_from_por;
                s.final_error = s.goal.map(|g| {
                    let e = pose_error(&g, &base_from_por);
                    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
                });
            }
        }
        if self.arms.len() > 1 {
            let reference = self.arms[0].world_from_por;
            for k in 1..self.arms.len() {
                let por = self.arms[k].world_from_por;
                let dp = por.translation.vector - reference.translation.vector;
                let dr = por.rotation * reference.rotation.inverse();
                let (p0, r0) = *self.initial_offsets[k].get_or_insert((dp, dr));
                let pos = (dp - p0).norm();
                let att = (dr * r0.inverse()).angle();
                let c = &mut self.coordination;
                c.max_position_m = c.max_position_m.max(pos);
                c.max_attitude_rad = c.max_attitude_rad.max(att);
                self.coordination_sq.0 += pos * pos;
                self.coordination_sq.1 += att * att;
                self.coordination_sq.2 += 1;
            }
        }
    }

    fn build_summary(&self, report: &RunReport) -> RunSummary {
        let coordination = (self.arms.len() > 1).then(|| {
            let n = self.coordination_sq.2.max(1) as f64;
            CoordinationSummary {
                rms_position_m: (self.coordination_sq.0 / n).sqrt(),
                rms_attitude_rad: (self.coordination_sq.1 / n).sqrt(),
                ..self.coordination.clone()
            }
        });
        RunSummary {
            scenario: self.name.clone(),
            seed: self.seed,
            rate_hz: self.rate_hz,
            ticks: report.ticks_run,
            sim_time_s: report.sim_time_s(),
            end: report.end.to_string(),
            arms: self
                .arms
                .iter()
                .zip(&report.arms)
                .map(|(s, r)| ArmSummary {
                    id: r.id.clone(),
                    status: s.status.as_str().to_string(),
                    arrival_time_s: s.arrival_tick.map(|t| t as f64 * self.dt_s),
                    final_position_error_m: s.final_error.map(|e| e.0),
                    final_angle_error_rad: s.final_error.map(|e| e.1),
                    joint_travel_rad: s.travel.clone(),
                    hit_stop: s.hit_stop.clone(),
                    at_stop_cycles: s.at_stop_cycles,
                    plant_rate_limited_cycles: s.plant_rate_limited_cycles,
                    resolver_rate_scaled_cycles: s.resolver_rate_scaled_cycles,
                    damped_cycles: s.damped_cycles,
                })
                .collect(),
            coordination,
        }
    }
}

impl CycleSink for RunSink {
    fn start(&mut self, _info: &RunInfo) -> Result<(), SinkError> {
        Ok(())
    }

    fn cycle(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), SinkError> {
        self.update_stats(tick, arms);
        self.ticks = tick.index + 1;
        if let Some(r) = self.recorder.as_mut() {
            if let Err(e) = r.record(tick, arms) {
                let message = self.write_error_message(&e);
                self.record_error = Some(message.clone());
                return Err(SinkError::failed(message));
            }
        }
        if let Some(log) = self.tick_log.as_mut() {
            writeln!(log, "{}", tick.index).map_err(SinkError::Io)?;
        }
        Ok(())
    }

    fn finish(&mut self, report: &RunReport) -> Result<(), SinkError> {
        let summary = self.build_summary(report);
        let result = match self.recorder.take() {
            Some(r) => match r.finish(&summary) {
                Ok(done) => {
                    self.record_report = Some(done.report);
                    Ok(())
                }
                Err(e) => {
                    let message = self.write_error_message(&e);
                    self.record_error.get_or_insert_with(|| message.clone());
                    Err(SinkError::failed(message))
                }
            },
            None => Ok(()),
        };
        self.summary = Some(summary);
        result
    }

    fn records(&self) -> bool {
        // statistics need every cycle even without a file
        true
    }
}

/// Resolved SI parameters of a scenario, as recorded in the MCAP metadata.
fn parameters_si(s: &Scenario) -> String {
    #[derive(Serialize)]
    struct Arm<'a> {
        id: &'a str,
        model: String,
        dof: usize,
        world_from_base_xyz_m: [f64; 3],
        world_from_base_quat_wxyz: [f64; 4],
        por_offset_m: [f64; 3],
        q0_rad: Vec<f64>,
        command: &'a rst_scenario::CommandConfig,
        goals_in_base: Vec<[f64; 7]>,
        resolver: &'a rst_scenario::ResolverConfig,
        plant: rst_arm_sim::Params,
    }
    #[derive(Serialize)]
    struct Params<'a> {
        name: &'a str,
        rate_hz: f64,
        dt_s: f64,
        duration_s: f64,
        seed: u64,
        arms: Vec<Arm<'a>>,
    }
    let arms = s
        .arms
        .iter()
        .map(|a| {
            let t = a.world_from_base.translation.vector;
            let r = a.world_from_base.rotation;
            let por = a.model.por_offset_m();
            let goals = modules::goals_in_base(a)
                .unwrap_or_default()
                .iter()
                .map(|g| {
                    let (p, q) = (g.translation.vector, g.rotation);
                    [p.x, p.y, p.z, q.w, q.i, q.j, q.k]
                })
                .collect();
            Arm {
                id: &a.id,
                model: a.model_path.display().to_string(),
                dof: a.model.dof(),
                world_from_base_xyz_m: [t.x, t.y, t.z],
                world_from_base_quat_wxyz: [r.w, r.i, r.j, r.k],
                por_offset_m: [por.x, por.y, por.z],
                q0_rad: a.q0.as_slice().to_vec(),
                command: &a.command,
                goals_in_base: goals,
                resolver: &a.resolver,
                plant: match &a.plant {
                    rst_scenario::PlantConfig::Simulated(f) => f.to_params(),
                    rst_scenario::PlantConfig::Ideal => rst_arm_sim::Params::ideal(),
                },
            }
        })
        .collect();
    let p = Params {
        name: &s.file.name,
        rate_hz: 1.0 / s.dt_s,
        dt_s: s.dt_s,
        duration_s: s.duration_s,
        seed: s.seed,
        arms,
    };
    serde_json::to_string_pretty(&p).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// Build the modules of every arm of a loaded scenario.
pub fn build_arms(s: &Scenario) -> anyhow::Result<Vec<ArmModules>> {
    let dir = s.dir();
    s.arms
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let ctx =
                |role: &str| format!("{}: arm `{}`: building the {role}", s.path.display(), a.id);
            let source = modules::build_command(a, &dir)
                .map_err(anyhow::Error::new)
                .with_context(|| ctx("command source"))?;
            let resolver = modules::build_resolver(a)
                .map_err(anyhow::Error::new)
                .with_context(|| ctx("resolver"))?;
            let plant = modules::build_plant(a, s.seed, i as u32)
                .map_err(anyhow::Error::new)
                .with_context(|| ctx("plant"))?;
            Ok(ArmModules::new(
                a.id.clone(),
                a.model.dof(),
                source,
                resolver,
                plant,
            ))
        })
        .collect()
}

/// Everything a finished run produced.
pub struct RunResult {
    /// The executive's report (with wall-clock timing).
    pub report: RunReport,
    /// The deterministic summary.
    pub summary: RunSummary,
    /// The MCAP file, if any.
    pub output: Option<PathBuf>,
    /// What the recorder wrote.
    pub record_report: Option<RecordReport>,
    /// The run's error, if it failed.
    pub error: Option<ExecError>,
    /// The recorder's error, if writing failed.
    pub record_error: Option<String>,
}

/// Load, build and run a scenario with the options of `args`.
pub fn run_scenario(
    args: &RunArgs,
    path: &Path,
    cancel: Arc<AtomicBool>,
    progress: bool,
) -> anyhow::Result<RunResult> {
    let mut scenario = Scenario::load(path).map_err(|e| UsageError(e.to_string()))?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(UsageError(format!(
                "--duration {d}: must be a positive number of seconds"
            ))
            .into());
        }
        scenario.duration_s = d;
    }
    if let Some(e) = args.encoding {
        scenario.file.record.encoding = match e {
            EncodingArg::Json => RecordEncoding::Json,
            EncodingArg::Protobuf => RecordEncoding::Protobuf,
        };
    }
    if let Some(c) = args.compression {
        scenario.file.record.compression = match c {
            CompressionArg::Zstd => RecordCompression::Zstd,
            CompressionArg::Lz4 => RecordCompression::Lz4,
            CompressionArg::None => RecordCompression::None,
        };
    }
    let fault = args.inject_fault.as_deref().map(parse_fault).transpose()?;
    let mut arms = build_arms(&scenario).map_err(|e| UsageError(format!("{e:#}")))?;
    if let Some(f @ (Fault::Error(_) | Fault::Panic(_) | Fault::Nan(_))) = fault {
        let arm = &mut arms[0];
        let inner = std::mem::replace(&mut arm.resolver, Box::new(NoResolver));
        arm.resolver = Box::new(FaultyResolver { inner, fault: f });
    }
    let output = if args.no_record || !scenario.file.record.enabled && args.output.is_none() {
        None
    } else {
        args.output.clone().or_else(|| scenario.record_path.clone())
    };
    let recorder = match &output {
        None => None,
        Some(out) => {
            if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| RunFailure {
                    kind: ExitKind::Write,
                    message: match dir.ancestors().find(|a| a.is_file()) {
                        Some(file) => format!(
                            "cannot create the output folder {}: {} is a file",
                            dir.display(),
                            file.display()
                        ),
                        None => format!("cannot create the output folder {}: {e}", dir.display()),
                    },
                })?;
            }
            let file = std::fs::File::create(out).map_err(|e| RunFailure {
                kind: ExitKind::Write,
                message: format!("cannot create the output file {}: {e}", out.display()),
            })?;
            let buffered = std::io::BufWriter::new(file);
            let writer: Box<dyn WriteSeek> = match fault {
                Some(Fault::Write(limit)) => Box::new(FailAfter {
                    inner: buffered,
                    limit,
                    written: 0,
                }),
                _ => Box::new(buffered),
            };
            let setup = recorder_setup(&scenario);
            let options = recorder_options(&scenario);
            Some(
                McapRecorder::new(writer, &setup, &options).map_err(|e| RunFailure {
                    kind: ExitKind::Write,
                    message: format!(
                        "cannot start recording to {}: {}",
                        out.display(),
                        record_error_text(&e)
                    ),
                })?,
            )
        }
    };
    let mut config = ExecConfig::for_duration(1.0 / scenario.dt_s, scenario.duration_s)
        .map_err(|e| UsageError(e.to_string()))?;
    config.stop_when_all_terminal = scenario.file.stop_when_done;
    config.threads = match args.threads {
        ThreadsArg::PerStage => Threads::PerStage,
        ThreadsArg::Single => Threads::Single,
    };
    if args.realtime {
        config.pacing = Pacing::Realtime {
            policy: match scenario.file.overrun_policy {
                rst_scenario::OverrunPolicy::Warn => OverrunPolicy::Warn,
                rst_scenario::OverrunPolicy::Skip => OverrunPolicy::Skip,
                rst_scenario::OverrunPolicy::Abort => OverrunPolicy::Abort,
            },
        };
    }
    let mut sink = RunSink::new(&scenario, recorder, output.clone());
    if let Some(path) = std::env::var_os(TICK_LOG_ENV) {
        let log = std::fs::File::create(&path).with_context(|| {
            format!(
                "creating the tick log {} (${TICK_LOG_ENV})",
                Path::new(&path).display()
            )
        })?;
        sink = sink.with_tick_log(log);
    }
    let max_ticks = config.max_ticks;
    let exec = Executive::new(config, arms)
        .map_err(|e| UsageError(e.to_string()))?
        .with_cancel_flag(cancel);
    let outcome = if progress {
        execute_with_progress(exec, &mut sink, max_ticks)
            .context("cannot start the executive thread")?
    } else {
        exec.execute(&mut sink)
    };
    let summary = sink
        .summary
        .take()
        .unwrap_or_else(|| sink.build_summary(&outcome.report));
    Ok(RunResult {
        report: outcome.report,
        summary,
        output: sink.output.clone(),
        record_report: sink.record_report.take(),
        error: outcome.error,
        record_error: sink.record_error.take(),
    })
}

/// The environment variable that names a tick log file (see [`RunSink::with_tick_log`]): for
/// tests that kill `rst-sim` and need to know which cycles it had recorded.
pub const TICK_LOG_ENV: &str = "RST_SIM_TICK_LOG";

/// Wall time after which a run shows its progress bar.
const PROGRESS_AFTER: std::time::Duration = std::time::Duration::from_secs(1);

/// Run `exec` on a thread of its own while this thread draws a progress bar on stderr from the
/// executive's progress counter, once the run has lasted [`PROGRESS_AFTER`]; the bar is cleared
/// at the end. Drawing here, not in the sink, keeps terminal output off the stage threads
/// (whose writes to stderr would wait for `main`'s lock on it) and off the cycle's path.
fn execute_with_progress(
    exec: Executive,
    sink: &mut RunSink,
    max_ticks: u64,
) -> std::io::Result<rst_exec::RunOutcome> {
    let counter = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let exec = exec.with_progress_counter(counter.clone());
    let started = std::time::Instant::now();
    std::thread::scope(|scope| {
        let run = std::thread::Builder::new()
            .name("rst-executive".into())
            .spawn_scoped(scope, move || exec.execute(sink))?;
        let mut bar: Option<indicatif::ProgressBar> = None;
        while !run.is_finished() {
            std::thread::sleep(std::time::Duration::from_millis(50));
            if bar.is_none() && started.elapsed() >= PROGRESS_AFTER {
                let b = indicatif::ProgressBar::new(max_ticks).with_elapsed(started.elapsed());
                b.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} cycles",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                bar = Some(b);
            }
            if let Some(b) = &bar {
                b.set_position(counter.load(Ordering::Relaxed));
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Ok(run.join())
    })
    .map(|joined| match joined {
        Ok(outcome) => outcome,
        // the executive catches module and sink panics; anything else is a bug: re-raise it
        Err(panic) => std::panic::resume_unwind(panic),
    })
}

/// A recorder error without the writer's placeholder name (`<writer>`): the i/o cause alone.
fn record_error_text(e: &rst_record::RecordError) -> String {
    match e {
        rst_record::RecordError::Io { source, .. } => source.to_string(),
        other => other.to_string(),
    }
}

/// The recorder setup of a scenario: arms, scenario text, resolved SI parameters, seed, rate.
pub fn recorder_setup(scenario: &Scenario) -> RecorderSetup {
    RecorderSetup {
        name: scenario.file.name.clone(),
        arms: scenario
            .arms
            .iter()
            .map(|a| rst_record::ArmSetup {
                id: a.id.clone(),
                model: a.model.clone(),
                world_from_base: a.world_from_base,
            })
            .collect(),
        scenario_file: scenario.path.display().to_string(),
        scenario_text: scenario.text.clone(),
        parameters_si: parameters_si(scenario),
        parameters_format: "application/json".into(),
        seed: scenario.seed,
        rate_hz: 1.0 / scenario.dt_s,
    }
}

/// The recorder options of a scenario (its chunk period; defaults otherwise).
pub fn recorder_options(scenario: &Scenario) -> RecorderOptions {
    let record = &scenario.file.record;
    RecorderOptions {
        chunk_period_s: scenario.chunk_s,
        encoding: match record.encoding {
            RecordEncoding::Json => Encoding::Json,
            RecordEncoding::Protobuf => Encoding::Protobuf,
        },
        compression: match record.compression {
            RecordCompression::Zstd => Compression::Zstd,
            RecordCompression::Lz4 => Compression::Lz4,
            RecordCompression::None => Compression::None,
        },
        ..RecorderOptions::default()
    }
}

/// A placeholder resolver used only while swapping in the fault injector.
struct NoResolver;
impl rst_core::Module for NoResolver {
    fn kind(&self) -> &'static str {
        "none"
    }
}
impl rst_core::Resolver for NoResolver {
    fn step(
        &mut self,
        _tick: &Tick,
        _cmd: &rst_core::TaskCommand,
        _state: &rst_core::JointState,
        _out: &mut rst_core::JointCommand,
    ) -> Result<(), ModuleError> {
        Err(ModuleError::Failed {
            kind: "none",
            message: "placeholder resolver".into(),
        })
    }
}

/// Print the summary table.
pub fn print_summary(out: &mut dyn Write, r: &RunResult) -> std::io::Result<()> {
    let s = &r.summary;
    writeln!(
        out,
        "scenario {}  seed {}  {:.3} Hz  {} cycles  {:.3} s sim time",
        s.scenario, s.seed, s.rate_hz, s.ticks, s.sim_time_s
    )?;
    writeln!(out, "ended: {}", s.end)?;
    if let Some(p) = &r.output {
        match &r.record_report {
            Some(rr) => writeln!(
                out,
                "recorded {} ({} messages, {} chunks)",
                p.display(),
                rr.messages,
                rr.chunks
            )?,
            None => writeln!(
                out,
                "recording {} incomplete: {}",
                p.display(),
                r.record_error.as_deref().unwrap_or("not finished")
            )?,
        }
    }
    writeln!(out)?;
    writeln!(
        out,
        "{:<10} {:<12} {:>10} {:>12} {:>12} {:>8} {:>8} {:>8}",
        "arm", "status", "arrival s", "pos err mm", "att err deg", "stops", "limited", "damped"
    )?;
    for a in &s.arms {
        writeln!(
            out,
            "{:<10} {:<12} {:>10} {:>12} {:>12} {:>8} {:>8} {:>8}",
            a.id,
            a.status,
            a.arrival_time_s
                .map(|t| format!("{t:.2}"))
                .unwrap_or_else(|| "-".into()),
            a.final_position_error_m
                .map(|e| format!("{:.3}", e * 1e3))
                .unwrap_or_else(|| "-".into()),
            a.final_angle_error_rad
                .map(|e| format!("{:.4}", e.to_degrees()))
                .unwrap_or_else(|| "-".into()),
            a.hit_stop.iter().sum::<u64>(),
            a.plant_rate_limited_cycles + a.resolver_rate_scaled_cycles,
            a.damped_cycles,
        )?;
    }
    writeln!(out)?;
    writeln!(out, "joint travel [deg]")?;
    for a in &s.arms {
        write!(out, "{:<10}", a.id)?;
        for t in &a.joint_travel_rad {
            write!(out, " {:>8.2}", t.to_degrees())?;
        }
        writeln!(out)?;
    }
    if let Some(c) = &s.coordination {
        writeln!(out)?;
        writeln!(
            out,
            "inter-arm POR error: position max {:.3} mm (rms {:.3} mm), attitude max {:.4} deg (rms {:.4} deg)",
            c.max_position_m * 1e3,
            c.rms_position_m * 1e3,
            c.max_attitude_rad.to_degrees(),
            c.rms_attitude_rad.to_degrees()
        )?;
    }
    let t = &r.report.timing;
    writeln!(out)?;
    writeln!(
        out,
        "timing: {:.3} s wall, {:.0} cycles/s ({:.1} x real time), cycle mean {:.2} us, max {:.2} us, overruns {}",
        t.wall_s,
        t.cycles_per_s,
        if t.wall_s > 0.0 { s.sim_time_s / t.wall_s } else { 0.0 },
        t.cycle.mean_s * 1e6,
        t.cycle.max_s * 1e6,
        t.overruns
    )?;
    for m in &t.modules {
        writeln!(
            out,
            "  {:<10} {:<9} {:<12} mean {:>8.2} us  p99 {:>8.2} us  max {:>8.2} us",
            m.arm,
            m.role.as_str(),
            m.kind,
            m.step.mean_s * 1e6,
            m.step.p99_s * 1e6,
            m.step.max_s * 1e6
        )?;
    }
    if let Some(j) = &t.start_jitter {
        writeln!(
            out,
            "  start jitter mean {:.1} us, p99 {:.1} us, max {:.1} us",
            j.mean_s * 1e6,
            j.p99_s * 1e6,
            j.max_s * 1e6
        )?;
    }
    Ok(())
}

/// The failure of a finished run, if any, as an error with its exit code.
pub fn failure(r: &RunResult) -> Option<RunFailure> {
    if let Some(e) = &r.error {
        let kind = match e {
            ExecError::Cancelled { .. } => ExitKind::Cancelled,
            ExecError::Overrun { .. } => ExitKind::Overrun,
            ExecError::Sink { .. } => ExitKind::Write,
            _ => ExitKind::Module,
        };
        let mut message = match (e, &r.record_error) {
            (ExecError::Sink { phase, tick, .. }, Some(w)) => match phase {
                rst_exec::SinkPhase::Finish => format!("recording failed closing the file: {w}"),
                _ => format!("recording failed at tick {tick}: {w}"),
            },
            (_, Some(w)) => format!("{e}; recording also failed: {w}"),
            (_, None) => e.to_string(),
        };
        if let Some(p) = &r.output {
            message.push_str(&match &r.record_report {
                Some(rr) => format!(
                    " (the MCAP file {} holds {} cycles, closed with its summary)",
                    p.display(),
                    rr.ticks
                ),
                None => format!(
                    " (the MCAP file {p} is incomplete: `rst-sim recover {p} OUT.mcap` keeps its \
                     complete chunks)",
                    p = p.display()
                ),
            });
        }
        return Some(RunFailure { kind, message });
    }
    if let Some(w) = &r.record_error {
        return Some(RunFailure {
            kind: ExitKind::Write,
            message: format!("recording failed: {w}"),
        });
    }
    let not_arrived: Vec<String> = r
        .summary
        .arms
        .iter()
        .filter(|a| a.status != "arrived")
        .map(|a| format!("`{}` is {}", a.id, a.status))
        .collect();
    if !not_arrived.is_empty()
        && matches!(r.report.end, EndReason::TicksDone | EndReason::AllTerminal)
    {
        return Some(RunFailure {
            kind: ExitKind::NotArrived,
            message: format!("not every arm arrived: {}", not_arrived.join(", ")),
        });
    }
    None
}

/// Run the scenario of `args`: `rst-sim SCENARIO.ron [options]`.
pub fn command(args: &RunArgs, out: &mut dyn Write) -> anyhow::Result<ExitCode> {
    let path = args
        .scenario
        .as_ref()
        .ok_or_else(|| UsageError("no scenario file given".into()))?;
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let flag = cancel.clone();
        // A second handler cannot be installed in one process (tests call `execute` once per
        // process); a failure to install only means SIGINT keeps its default action.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let progress = !args.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let result = run_scenario(args, path, cancel, progress)?;
    if !args.quiet {
        print_summary(out, &result).context("writing the summary")?;
    }
    match failure(&result) {
        None => Ok(ExitCode::SUCCESS),
        Some(f) => Err(f.into()),
    }
}

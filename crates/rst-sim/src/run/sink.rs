//! The sink of a run ([`RunSink`]): the MCAP recorder (optional) and the statistics of the run
//! summary, fed every cycle by the executive; and what the recorder is told about a scenario
//! ([`recorder_setup`], [`recorder_options`]).

use super::summary::{ArmSummary, CoordinationSummary, GraspSummary, ObjectSummary, RunSummary};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rst_core::{ArmCycle, CommandStatus, JointFlags, Message, Reasons, TaskCommand, Tick};
use rst_exec::{CycleSink, RunInfo, RunReport, SinkError};
use rst_kinematics::{pose_error, ArmModel, Kinematics};
use rst_record::{McapRecorder, RecordError, RecordReport, RecorderOptions, RecorderSetup};
use rst_scenario::{modules, Scenario};
use serde::Serialize;
use std::io::{Seek, Write};
use std::path::PathBuf;

/// Output stream of the recorder.
pub trait WriteSeek: Write + Seek + Send {}
impl<T: Write + Seek + Send> WriteSeek for T {}

/// The recorder of a run, writing to any output stream.
type Recorder = McapRecorder<Box<dyn WriteSeek>>;

/// What the summary keeps of one arm.
struct ArmStats {
    model: ArmModel,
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
    status: CommandStatus,
    goal: Option<Isometry3<f64>>,
    /// The actual POR pose in `world` at the last cycle (kept only for two or more arms).
    world_from_por: Isometry3<f64>,
}

impl ArmStats {
    /// Actual POR position and attitude error to the last goal at the last cycle's actual
    /// angles (`prev_q`): with the recorder's POR pose in `base` of that cycle (`recorded`)
    /// when it recorded it, else from forward kinematics of its own (the same pose).
    fn final_error(&mut self, recorded: Option<Isometry3<f64>>) -> Option<(f64, f64)> {
        let goal = self.goal?;
        let base_from_por = match recorded {
            Some(pose) => pose,
            None => {
                self.kin.update_fk(&self.model, &self.prev_q).ok()?;
                *self.kin.base_from_por()
            }
        };
        let e = pose_error(&goal, &base_from_por);
        Some((e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm()))
    }
}

/// The actual POR pose in `world` of arm `index` at this cycle's actual angles `q`: the
/// recorder's, which computed it for `/tf` and `/<arm>/por`, when it recorded this cycle;
/// forward kinematics of its own (FK only, the same pose bit for bit) when not recording.
/// `None` when the kinematics fail (the previous pose is kept then).
fn actual_world_from_por(
    recorded: Option<&Recorder>,
    index: usize,
    s: &mut ArmStats,
    q: &[f64],
) -> Option<Isometry3<f64>> {
    match recorded {
        // INTEGRATE: `McapRecorder::world_from_por(arm)` (the actual POR pose in world of the
        // last recorded cycle, None when not finite) comes with rst-record's recorder split.
        Some(r) => r.world_from_por(index),
        None => {
            s.kin.update_fk(&s.model, q).ok()?;
            Some(s.world_from_base * s.kin.base_from_por())
        }
    }
}

/// What the summary keeps of the object of a cooperative run.
struct CooperationStats {
    space: rst_coordinate::CooperativeSpace,
    /// The actual POR poses in `world` of the coordinated arms (the first arms of the run).
    por: Vec<Isometry3<f64>>,
    /// The object's command of the last cycle.
    command: TaskCommand,
    arrival_tick: Option<u64>,
    max: (f64, f64),
    sum_sq: (f64, f64),
    samples: u64,
}

impl CooperationStats {
    fn update(&mut self, tick: &Tick, arms: &[ArmStats], object: Option<&TaskCommand>) {
        for (p, a) in self.por.iter_mut().zip(arms) {
            *p = a.world_from_por;
        }
        let e = rst_coordinate::grasp_error(&self.space, &self.por);
        self.max.0 = self.max.0.max(e.position_m);
        self.max.1 = self.max.1.max(e.attitude_rad);
        self.sum_sq.0 += e.position_m * e.position_m;
        self.sum_sq.1 += e.attitude_rad * e.attitude_rad;
        self.samples += 1;
        if let Some(c) = object {
            self.command.copy_from_msg(c);
            if self.arrival_tick.is_none() && c.status == CommandStatus::Arrived {
                self.arrival_tick = Some(tick.index);
            }
        }
    }

    fn grasps(&self) -> GraspSummary {
        let n = self.samples.max(1) as f64;
        GraspSummary {
            max_position_m: self.max.0,
            rms_position_m: (self.sum_sq.0 / n).sqrt(),
            max_attitude_rad: self.max.1,
            rms_attitude_rad: (self.sum_sq.1 / n).sqrt(),
        }
    }

    fn object(&self, dt_s: f64) -> ObjectSummary {
        let error = self.command.goal_in_base.map(|goal| {
            let e = pose_error(&goal, &self.space.absolute_pose(&self.por));
            (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
        });
        ObjectSummary {
            status: self.command.status.as_str().to_string(),
            arrival_time_s: self.arrival_tick.map(|t| t as f64 * dt_s),
            final_position_error_m: error.map(|e| e.0),
            final_angle_error_rad: error.map(|e| e.1),
        }
    }
}

/// The sink of a run: MCAP recorder (optional) and the statistics of the summary.
pub struct RunSink {
    recorder: Option<Recorder>,
    output: Option<PathBuf>,
    /// Where `output` is renamed once closed with its summary ([`RunSink::renaming_to`]).
    rename_to: Option<PathBuf>,
    arms: Vec<ArmStats>,
    initial_offsets: Vec<Option<(Vector3<f64>, UnitQuaternion<f64>)>>,
    coordination: CoordinationSummary,
    coordination_sq: (f64, f64, u64),
    cooperation: Option<CooperationStats>,
    tick_log: Option<std::fs::File>,
    dt_s: f64,
    name: String,
    seed: u64,
    rate_hz: f64,
    record_error: Option<String>,
    /// The recorder recorded the last cycle (and holds its poses).
    last_recorded: bool,
    /// Set by `finish`.
    pub summary: Option<RunSummary>,
    /// What the recorder wrote, after `finish`.
    pub record_report: Option<RecordReport>,
}

impl RunSink {
    /// The sink of a run of `scenario`, recording with `recorder` (none: statistics only) into
    /// the file `output` (named in messages).
    pub fn new(scenario: &Scenario, recorder: Option<Recorder>, output: Option<PathBuf>) -> Self {
        let arms = scenario
            .arms
            .iter()
            .map(|a| ArmStats {
                model: a.arm.model.clone(),
                world_from_base: a.arm.world_from_base,
                kin: Kinematics::new(&a.arm.model),
                prev_q: a.q0.as_slice().to_vec(),
                travel: vec![0.0; a.arm.model.dof()],
                hit_stop: vec![0; a.arm.model.dof()],
                at_stop_cycles: 0,
                plant_rate_limited_cycles: 0,
                resolver_rate_scaled_cycles: 0,
                damped_cycles: 0,
                arrival_tick: None,
                status: CommandStatus::Idle,
                goal: None,
                world_from_por: Isometry3::identity(),
            })
            .collect::<Vec<_>>();
        let n = arms.len();
        Self {
            recorder,
            output,
            rename_to: None,
            arms,
            initial_offsets: vec![None; n],
            coordination: CoordinationSummary::default(),
            coordination_sq: (0.0, 0.0, 0),
            cooperation: scenario.coordination.as_ref().map(|c| {
                let dofs: Vec<usize> = c
                    .arms
                    .iter()
                    .map(|&i| scenario.arms[i].arm.model.dof())
                    .collect();
                CooperationStats {
                    space: rst_coordinate::CooperativeSpace::new(c.grasps.clone(), &dofs)
                        .expect("the scenario checked the grasps"),
                    por: vec![Isometry3::identity(); c.arms.len()],
                    command: TaskCommand::default(),
                    arrival_tick: None,
                    max: (0.0, 0.0),
                    sum_sq: (0.0, 0.0),
                    samples: 0,
                }
            }),
            tick_log: None,
            dt_s: scenario.dt_s,
            name: scenario.file.name.clone(),
            seed: scenario.seed,
            rate_hz: 1.0 / scenario.dt_s,
            record_error: None,
            last_recorded: false,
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

    /// Rename the output file to `target` once it is closed with its summary (the run writes
    /// `OUT.mcap.partial` and keeps an older `OUT.mcap` until then); a file left unclosed keeps
    /// its partial name.
    pub fn renaming_to(mut self, target: PathBuf) -> Self {
        self.rename_to = Some(target);
        self
    }

    /// The MCAP file this sink records to, if any: after `finish`, its final name.
    pub fn output(&self) -> Option<&PathBuf> {
        self.output.as_ref()
    }

    /// Give the closed output file its final name, if it has one to take.
    fn rename_closed_file(&mut self) -> Result<(), SinkError> {
        let (Some(from), Some(to)) = (self.output.clone(), self.rename_to.take()) else {
            return Ok(());
        };
        match std::fs::rename(&from, &to) {
            Ok(()) => {
                self.output = Some(to);
                Ok(())
            }
            Err(e) => {
                let message = format!(
                    "cannot rename the closed recording {} to {}: {e}",
                    from.display(),
                    to.display()
                );
                self.record_error.get_or_insert_with(|| message.clone());
                Err(SinkError::failed(message))
            }
        }
    }

    /// The summary: the one `finish` wrote into the file, or, when the executive did not call
    /// `finish`, one built from `report` now.
    pub fn take_summary(&mut self, report: &RunReport) -> RunSummary {
        match self.summary.take() {
            Some(s) => s,
            None => self.build_summary(report),
        }
    }

    /// The recorder's error, if writing failed, as a message naming the output file.
    pub(crate) fn take_record_error(&mut self) -> Option<String> {
        self.record_error.take()
    }

    /// What a recorder error means for the user: names the output file, not the writer.
    fn write_error_message(&self, e: &RecordError) -> String {
        let file = self
            .output
            .as_ref()
            .map_or_else(|| "the output".to_string(), |p| p.display().to_string());
        match e {
            RecordError::Io { .. } => format!("cannot write {file}: {}", record_error_text(e)),
            other => format!("recording to {file} failed: {other}"),
        }
    }

    /// Update the statistics with one cycle; `recorded`: the recorder recorded it (and holds
    /// its poses).
    fn update_stats(
        &mut self,
        tick: &Tick,
        cycles: &[ArmCycle],
        object: Option<&TaskCommand>,
        recorded: bool,
    ) {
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
            if s.arrival_tick.is_none() && c.command.status == CommandStatus::Arrived {
                s.arrival_tick = Some(tick.index);
            }
            if let Some(goal) = c.command.goal_in_base {
                s.goal = Some(goal);
            }
        }
        if self.arms.len() > 1 {
            let recorder = self.recorder.as_ref().filter(|_| recorded);
            for (i, (s, c)) in self.arms.iter_mut().zip(cycles).enumerate() {
                if let Some(pose) = actual_world_from_por(recorder, i, s, c.actual.q.as_slice()) {
                    s.world_from_por = pose;
                }
            }
            self.update_coordination();
            if let Some(c) = self.cooperation.as_mut() {
                c.update(tick, &self.arms, object);
            }
        }
    }

    /// The POR errors of every arm relative to arm 0, beyond their offsets at the first cycle.
    fn update_coordination(&mut self) {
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

    fn build_summary(&mut self, report: &RunReport) -> RunSummary {
        let coordination = (self.arms.len() > 1).then(|| {
            let n = self.coordination_sq.2.max(1) as f64;
            CoordinationSummary {
                rms_position_m: (self.coordination_sq.0 / n).sqrt(),
                rms_attitude_rad: (self.coordination_sq.1 / n).sqrt(),
                grasps: self.cooperation.as_ref().map(CooperationStats::grasps),
                ..self.coordination.clone()
            }
        });
        let object = self.cooperation.as_ref().map(|c| c.object(self.dt_s));
        let dt_s = self.dt_s;
        let recorder = self.recorder.as_ref().filter(|_| self.last_recorded);
        RunSummary {
            scenario: self.name.clone(),
            seed: self.seed,
            rate_hz: self.rate_hz,
            ticks: report.ticks_run,
            sim_time_s: report.sim_time_s(),
            end: report.end.to_string(),
            arms: self
                .arms
                .iter_mut()
                .zip(&report.arms)
                .enumerate()
                .map(|(i, (s, r))| {
                    // INTEGRATE: `McapRecorder::base_from_por(arm)` comes with rst-record's
                    // recorder split, as `world_from_por` does.
                    let final_error = s.final_error(recorder.and_then(|rec| rec.base_from_por(i)));
                    ArmSummary {
                        id: r.id.clone(),
                        status: s.status.as_str().to_string(),
                        arrival_time_s: s.arrival_tick.map(|t| t as f64 * dt_s),
                        final_position_error_m: final_error.map(|e| e.0),
                        final_angle_error_rad: final_error.map(|e| e.1),
                        joint_travel_rad: s.travel.clone(),
                        hit_stop: s.hit_stop.clone(),
                        at_stop_cycles: s.at_stop_cycles,
                        plant_rate_limited_cycles: s.plant_rate_limited_cycles,
                        resolver_rate_scaled_cycles: s.resolver_rate_scaled_cycles,
                        damped_cycles: s.damped_cycles,
                    }
                })
                .collect(),
            coordination,
            object,
        }
    }
}

impl CycleSink for RunSink {
    fn start(&mut self, _info: &RunInfo) -> Result<(), SinkError> {
        Ok(())
    }

    fn cycle(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), SinkError> {
        self.cycle_with_tasks(tick, arms, &[])
    }

    fn cycle_with_tasks(
        &mut self,
        tick: &Tick,
        arms: &[ArmCycle],
        tasks: &[TaskCommand],
    ) -> Result<(), SinkError> {
        // the only task tap of a run is the cooperative object's
        let object = tasks.first();
        let recorded = match self
            .recorder
            .as_mut()
            .map(|r| r.record_with_object(tick, arms, object))
        {
            Some(Err(e)) => {
                // the statistics still count this cycle (from their own kinematics)
                self.last_recorded = false;
                self.update_stats(tick, arms, object, false);
                let message = self.write_error_message(&e);
                self.record_error = Some(message.clone());
                return Err(SinkError::failed(message));
            }
            Some(Ok(_)) => true,
            None => false,
        };
        self.last_recorded = recorded;
        self.update_stats(tick, arms, object, recorded);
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
                    // closed (flushed above) before it takes its final name
                    drop(done.writer);
                    self.rename_closed_file()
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

    fn diagnostics(&self) -> rst_core::Diagnostics {
        // the file gets the exact singular values; the statistics read none of them
        if self.recorder.is_some() {
            rst_core::Diagnostics::Exact
        } else {
            rst_core::Diagnostics::Cheap
        }
    }
}

/// A recorder error without the writer's placeholder name (`<writer>`): the i/o cause alone.
pub(crate) fn record_error_text(e: &RecordError) -> String {
    match e {
        RecordError::Io { source, .. } => source.to_string(),
        other => other.to_string(),
    }
}

/// The recorder setup of a scenario: arms, scenario text, resolved SI parameters, seed, rate.
pub fn recorder_setup(scenario: &Scenario) -> RecorderSetup {
    RecorderSetup {
        name: scenario.file.name.clone(),
        arms: scenario.arms.iter().map(|a| a.arm.clone()).collect(),
        scenario_file: scenario.path.display().to_string(),
        scenario_text: scenario.text.clone(),
        parameters_si: parameters_si(scenario),
        parameters_format: "application/json".into(),
        seed: scenario.seed,
        rate_hz: 1.0 / scenario.dt_s,
        cooperation: scenario
            .coordination
            .as_ref()
            .map(|c| rst_record::CooperationSetup {
                arms: c.arms.clone(),
                object_from_grasp: c.grasps.clone(),
                size_m: [c.size_m.0, c.size_m.1, c.size_m.2],
            }),
    }
}

/// The recorder options of a scenario (its chunk period, encoding and compression; defaults
/// otherwise).
pub fn recorder_options(scenario: &Scenario) -> RecorderOptions {
    let record = &scenario.file.record;
    RecorderOptions {
        chunk_period_s: scenario.chunk_s,
        encoding: record.encoding,
        compression: record.compression,
        ..RecorderOptions::default()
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
        command: &'a Option<rst_scenario::CommandConfig>,
        goals_in_base: Vec<[f64; 7]>,
        resolver: &'a Option<rst_scenario::ResolverConfig>,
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
            let t = a.arm.world_from_base.translation.vector;
            let r = a.arm.world_from_base.rotation;
            let por = a.arm.model.por_offset_m();
            let goals = modules::goals_in_base(a)
                .unwrap_or_default()
                .iter()
                .map(|g| {
                    let (p, q) = (g.translation.vector, g.rotation);
                    [p.x, p.y, p.z, q.w, q.i, q.j, q.k]
                })
                .collect();
            Arm {
                id: &a.arm.id,
                model: a.model_path.display().to_string(),
                dof: a.arm.model.dof(),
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

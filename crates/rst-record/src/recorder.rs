//! [`McapRecorder`]: every cycle of every arm into one MCAP file.

use crate::msg::{
    CoordinationMsg, Event, Events, EventsMsg, FlagBits, FlagTest, FrameTransformMsg, GoalMsg,
    JointStateMsg, LogMsg, PairError, Pairs, PorMsg, ReasonNames, ResolverMsg, Rpy, Time, V3,
};
use crate::scene::{scene_update, SceneArm};
use crate::schema::{
    self, names, MESSAGE_ENCODING, PROTOBUF_MESSAGE_ENCODING, PROTOBUF_SCHEMA_ENCODING,
    SCHEMA_ENCODING,
};
use crate::{Compression, Encoding, RecordError, RecorderOptions, RecorderSetup};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, WriteOptions, Writer};
use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};
use rst_core::{ArmCycle, CommandStatus, JointFlags, Reasons, Tick};
use rst_kinematics::{pose_error, rotation_vector, ArmModel, Kinematics};
use serde::Serialize;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

/// MCAP profile string of the files this crate writes.
pub const PROFILE: &str = "rst";
/// Metadata record names.
pub mod metadata_names {
    /// Run facts: name, seed, rate, dt_ns, arm ids, recorder version.
    pub const RUN: &str = "rst.run";
    /// The scenario: `file` and `text`.
    pub const SCENARIO: &str = "rst.scenario";
    /// Resolved SI parameters: `format` and `text`.
    pub const PARAMETERS: &str = "rst.parameters";
    /// Prefix of one record per arm: `rst.arm.<id>`.
    pub const ARM_PREFIX: &str = "rst.arm.";
    /// The run summary given to `finish`: `json`, `ticks`, `last_tick`.
    pub const SUMMARY: &str = "rst.summary";
    /// Name of the run-summary attachment.
    pub const SUMMARY_ATTACHMENT: &str = "summary.json";
}

/// A channel opened by [`McapRecorder::add_topic`], for [`McapRecorder::write_json`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TopicId(u16);

/// Sim time as Foxglove's `{sec, nsec}`, for the `timestamp` field of custom messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct SimTime {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds, 0 to 999 999 999.
    pub nsec: u32,
}

/// What [`McapRecorder::finish`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordReport {
    /// Cycles recorded.
    pub ticks: u64,
    /// Messages in the file.
    pub messages: u64,
    /// Messages per topic.
    pub per_topic: BTreeMap<String, u64>,
    /// Chunks in the file.
    pub chunks: u32,
    /// Log time of the first and the last message \[ns\] (0 when there are none).
    pub start_ns: u64,
    /// Log time of the last message \[ns\].
    pub end_ns: u64,
}

/// The finished output and what was written to it.
#[derive(Debug)]
pub struct Finished<W> {
    /// The output stream, flushed.
    pub writer: W,
    /// Counts.
    pub report: RecordReport,
}

/// Per-arm counters of events seen so far (for run summaries).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ArmEventCounts {
    /// Per joint: stop contacts (`hit_stop` events).
    pub hit_stop: Vec<u64>,
    /// Per joint: cycles with the plant's rate limit active.
    pub rate_limited_cycles: Vec<u64>,
    /// Per joint: cycles resting on a stop.
    pub at_stop_cycles: Vec<u64>,
    /// Cycles where the resolver reported any reason bit.
    pub resolver_altered_cycles: u64,
}

struct ArmState {
    id: String,
    model: ArmModel,
    world_from_base: Isometry3<f64>,
    kin: Kinematics,
    /// base, link1..linkN, por, goal
    frames: Vec<String>,
    joint_names: Vec<String>,
    ch_joint_state: u16,
    ch_por: u16,
    ch_resolver: u16,
    ch_events: u16,
    /// [world_from_base, base_from_link1, link1_from_link2, .., linkN_from_por]
    tf: Vec<Isometry3<f64>>,
    base_from_goal: Option<Isometry3<f64>>,
    valid: bool,
    world_from_por: Isometry3<f64>,
    prev_flags: Vec<JointFlags>,
    prev_reasons: Reasons,
    prev_status: Option<CommandStatus>,
    goal_in_scene: bool,
    events: Vec<Event>,
    counts: ArmEventCounts,
}

struct Coordination {
    channel: u16,
    ids: Vec<String>,
    pairs: Vec<PairError>,
    /// Relative pose of each arm to arm 0 at the first cycle: (p_k - p_0, R_k R_0^T).
    initial: Vec<Option<(Vector3<f64>, UnitQuaternion<f64>)>>,
    sum_sq_position: f64,
    sum_sq_attitude: f64,
    samples: u64,
}

/// Records a run to MCAP: per cycle `/<arm>/joint_state`, `/<arm>/por`, `/<arm>/resolver`,
/// `/<arm>/events` (on events), `/tf`, `/coordination/error` (2+ arms), `/log` (on events),
/// and `/scene` every `scene_period_s`. See `docs/recording.md` for every field.
///
/// Chunks are zstd-compressed and end every `chunk_period_s` of sim time (and at
/// `chunk_size_bytes`), and the output only grows by whole chunks (the chunk is assembled in
/// memory), so a killed process leaves a file that [`crate::recover()`] restores up to the last
/// complete chunk.
///
/// **If `finish` is never called** (an early return, a panic unwinding through the owner), the
/// recorder's drop still closes the file: the mcap writer ends the open chunk and writes the
/// summary section and footer, ignoring errors. Such a file is valid and indexed but lacks the
/// `rst.summary` metadata and attachment. Only a process that dies without unwinding (SIGKILL,
/// abort) leaves a file without summary; run [`crate::recover()`] on it.
pub struct McapRecorder<W: Write + Seek> {
    writer: Writer<W>,
    label: String,
    encoding: Encoding,
    dt_ns: u64,
    dt_s: f64,
    chunk_period_ns: u64,
    scene_period_ns: u64,
    arms: Vec<ArmState>,
    ch_tf: u16,
    ch_scene: u16,
    ch_log: u16,
    coordination: Option<Coordination>,
    /// Sequence counter per channel id.
    seq: Vec<u32>,
    /// Custom channels and their topics.
    custom: Vec<(u16, String)>,
    buf: Vec<u8>,
    text: String,
    last_tick: Option<u64>,
    chunk_start_ns: Option<u64>,
    last_scene_ns: Option<u64>,
    ticks: u64,
    last_log_time: u64,
}

/// The mcap write options every file of this crate uses (also for recovered files).
pub(crate) fn write_options(options: &RecorderOptions) -> WriteOptions {
    let (compression, level) = match options.compression {
        Compression::Zstd => (Some(mcap::Compression::Zstd), options.zstd_level),
        // LZ4's fast mode (levels below 3)
        Compression::Lz4 => (Some(mcap::Compression::Lz4), 0),
        Compression::None => (None, 0),
    };
    WriteOptions::new()
        .profile(PROFILE)
        .library(concat!("rst-record ", env!("CARGO_PKG_VERSION")))
        .compression(compression)
        .compression_level(level)
        // single-threaded zstd: byte-identical output, no worker threads
        .compression_threads(0)
        .chunk_size(Some(options.chunk_size_bytes))
        // assemble each chunk in memory and write it whole: the file only grows by complete
        // records, so a kill leaves a clean prefix
        .disable_seeking(true)
}

impl McapRecorder<BufWriter<File>> {
    /// Create (truncate) the file at `path` and start recording into it.
    pub fn create(
        path: impl AsRef<Path>,
        setup: &RecorderSetup,
        options: &RecorderOptions,
    ) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let file = File::create(path).map_err(|e| RecordError::io(&label, e))?;
        Self::with_label(BufWriter::new(file), label, setup, options)
    }
}

impl<W: Write + Seek> McapRecorder<W> {
    /// Start recording into `out` (a file, a `Cursor<Vec<u8>>`, ...): writes the header, the
    /// run metadata, and the schemas and channels.
    pub fn new(
        out: W,
        setup: &RecorderSetup,
        options: &RecorderOptions,
    ) -> Result<Self, RecordError> {
        Self::with_label(out, "<writer>".to_string(), setup, options)
    }

    fn with_label(
        out: W,
        label: String,
        setup: &RecorderSetup,
        options: &RecorderOptions,
    ) -> Result<Self, RecordError> {
        setup.validate(options)?;
        let map_err = |e: mcap::McapError| mcap_error(&label, e);
        let mut writer = write_options(options).create(out).map_err(map_err)?;

        // metadata first, outside any chunk
        for m in run_metadata(setup) {
            writer.write_metadata(&m).map_err(map_err)?;
        }

        let encoding = options.encoding;
        // protobuf for the per-cycle messages when asked for, JSON for the rest
        let add = |w: &mut Writer<W>, topic: &str, name: &str, schema: &serde_json::Value| {
            match schema::protobuf_schema(name).filter(|_| encoding == Encoding::Protobuf) {
                Some(descriptor) => {
                    let sid = w.add_schema(name, PROTOBUF_SCHEMA_ENCODING, &descriptor)?;
                    w.add_channel(sid, topic, PROTOBUF_MESSAGE_ENCODING, &BTreeMap::new())
                }
                None => {
                    let sid = w.add_schema(name, SCHEMA_ENCODING, &schema::schema_bytes(schema))?;
                    w.add_channel(sid, topic, MESSAGE_ENCODING, &BTreeMap::new())
                }
            }
        };
        let js = schema::joint_state_schema();
        let por = schema::por_schema();
        let res = schema::resolver_schema();
        let ev = schema::events_schema();
        let mut arms = Vec::with_capacity(setup.arms.len());
        for a in &setup.arms {
            let n = a.model.dof();
            let id = a.id.clone();
            let mut frames = Vec::with_capacity(n + 3);
            frames.push(format!("{id}/base"));
            frames.extend((1..=n).map(|i| format!("{id}/link{i}")));
            frames.push(format!("{id}/por"));
            frames.push(format!("{id}/goal"));
            let ch_joint_state = add(
                &mut writer,
                &schema::joint_state_topic(&id),
                names::JOINT_STATE,
                &js,
            )
            .map_err(map_err)?;
            let ch_por = add(&mut writer, &schema::por_topic(&id), names::POR_STATE, &por)
                .map_err(map_err)?;
            let ch_resolver = add(
                &mut writer,
                &schema::resolver_topic(&id),
                names::RESOLVER,
                &res,
            )
            .map_err(map_err)?;
            let ch_events = add(&mut writer, &schema::events_topic(&id), names::EVENTS, &ev)
                .map_err(map_err)?;
            arms.push(ArmState {
                joint_names: a.model.joints().iter().map(|j| j.name.clone()).collect(),
                kin: Kinematics::new(&a.model),
                model: a.model.clone(),
                world_from_base: a.world_from_base,
                frames,
                ch_joint_state,
                ch_por,
                ch_resolver,
                ch_events,
                tf: vec![Isometry3::identity(); n + 2],
                base_from_goal: None,
                valid: false,
                world_from_por: Isometry3::identity(),
                prev_flags: vec![JointFlags::default(); n],
                prev_reasons: Reasons::NONE,
                prev_status: None,
                goal_in_scene: false,
                events: Vec::with_capacity(4 * n + 16),
                counts: ArmEventCounts {
                    hit_stop: vec![0; n],
                    rate_limited_cycles: vec![0; n],
                    at_stop_cycles: vec![0; n],
                    resolver_altered_cycles: 0,
                },
                id,
            });
        }
        let ch_tf = add(
            &mut writer,
            schema::TF_TOPIC,
            names::FRAME_TRANSFORMS,
            &schema::frame_transforms_schema(),
        )
        .map_err(map_err)?;
        let ch_scene = add(
            &mut writer,
            schema::SCENE_TOPIC,
            names::SCENE_UPDATE,
            &schema::scene_update_schema(),
        )
        .map_err(map_err)?;
        let ch_log = add(
            &mut writer,
            schema::LOG_TOPIC,
            names::LOG,
            &schema::log_schema(),
        )
        .map_err(map_err)?;
        let coordination = if arms.len() >= 2 {
            let channel = add(
                &mut writer,
                schema::COORDINATION_TOPIC,
                names::COORDINATION,
                &schema::coordination_schema(),
            )
            .map_err(map_err)?;
            Some(Coordination {
                channel,
                ids: arms.iter().map(|a| a.id.clone()).collect(),
                pairs: Vec::with_capacity(arms.len() - 1),
                initial: vec![None; arms.len()],
                sum_sq_position: 0.0,
                sum_sq_attitude: 0.0,
                samples: 0,
            })
        } else {
            None
        };
        let dt_ns = setup.dt_ns();
        let max_channel = [ch_tf, ch_scene, ch_log]
            .into_iter()
            .chain(coordination.as_ref().map(|c| c.channel))
            .chain(
                arms.iter()
                    .flat_map(|a| [a.ch_joint_state, a.ch_por, a.ch_resolver, a.ch_events]),
            )
            .max()
            .unwrap_or(0);
        Ok(Self {
            writer,
            label,
            encoding,
            dt_ns,
            dt_s: 1.0 / setup.rate_hz,
            chunk_period_ns: (options.chunk_period_s * 1e9).round().max(1.0) as u64,
            scene_period_ns: (options.scene_period_s * 1e9).round().max(1.0) as u64,
            arms,
            ch_tf,
            ch_scene,
            ch_log,
            coordination,
            seq: vec![0; usize::from(max_channel) + 1],
            custom: Vec::new(),
            buf: Vec::with_capacity(64 * 1024),
            text: String::with_capacity(256),
            last_tick: None,
            chunk_start_ns: None,
            last_scene_ns: None,
            ticks: 0,
            last_log_time: 0,
        })
    }

    /// Period in integer nanoseconds: `log_time = tick * dt_ns`.
    pub fn dt_ns(&self) -> u64 {
        self.dt_ns
    }

    /// Sim time of tick `index` as `{sec, nsec}`.
    pub fn sim_time(&self, index: u64) -> SimTime {
        let t = Time::from_ns(index * self.dt_ns);
        SimTime {
            sec: t.sec,
            nsec: t.nsec,
        }
    }

    /// Cycles recorded so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Event counters of arm `index` so far (setup order).
    pub fn event_counts(&self, index: usize) -> Option<&ArmEventCounts> {
        self.arms.get(index).map(|a| &a.counts)
    }

    /// Open a further JSON channel (e.g. `/exec/timing`); `schema` must be an object schema with
    /// `properties`. Messages should carry a `timestamp` ([`Self::sim_time`]).
    pub fn add_topic(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &serde_json::Value,
    ) -> Result<TopicId, RecordError> {
        let bad = |reason: &str| RecordError::Topic {
            topic: topic.to_string(),
            reason: reason.to_string(),
        };
        if !topic.starts_with('/') {
            return Err(bad("must start with `/`"));
        }
        if schema.get("type").and_then(|t| t.as_str()) != Some("object")
            || schema.get("properties").is_none()
        {
            return Err(bad(
                "schema must be an object schema with `properties` (Foxglove rejects others)",
            ));
        }
        if self.custom.iter().any(|(_, t)| t == topic) || self.is_builtin_topic(topic) {
            return Err(bad("topic already in use"));
        }
        let label = self.label.clone();
        let sid = self
            .writer
            .add_schema(schema_name, SCHEMA_ENCODING, &schema::schema_bytes(schema))
            .map_err(|e| mcap_error(&label, e))?;
        let id = self
            .writer
            .add_channel(sid, topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(|e| mcap_error(&label, e))?;
        if self.seq.len() <= usize::from(id) {
            self.seq.resize(usize::from(id) + 1, 0);
        }
        self.custom.push((id, topic.to_string()));
        Ok(TopicId(id))
    }

    fn is_builtin_topic(&self, topic: &str) -> bool {
        [
            schema::TF_TOPIC,
            schema::SCENE_TOPIC,
            schema::LOG_TOPIC,
            schema::COORDINATION_TOPIC,
        ]
        .contains(&topic)
            || self
                .arms
                .iter()
                .any(|a| topic.starts_with(&format!("/{}/", a.id)))
    }

    /// Write one message on a channel from [`Self::add_topic`] at tick `index` (log and publish
    /// time `index * dt_ns`). Serialised with serde_json into a reused buffer.
    pub fn write_json<T: Serialize>(
        &mut self,
        topic: TopicId,
        index: u64,
        msg: &T,
    ) -> Result<(), RecordError> {
        if !self.custom.iter().any(|(id, _)| *id == topic.0) {
            return Err(RecordError::Topic {
                topic: format!("#{}", topic.0),
                reason: "not opened by add_topic on this recorder".to_string(),
            });
        }
        let log_time = index * self.dt_ns;
        Out {
            writer: &mut self.writer,
            label: &self.label,
            encoding: self.encoding,
            buf: &mut self.buf,
            seq: &mut self.seq,
            log_time,
        }
        .emit_json(topic.0, msg)?;
        self.last_log_time = self.last_log_time.max(log_time);
        Ok(())
    }

    fn check(&self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), RecordError> {
        if arms.len() != self.arms.len() {
            return Err(RecordError::ArmCount {
                expected: self.arms.len(),
                got: arms.len(),
            });
        }
        if let Some(prev) = self.last_tick {
            if tick.index <= prev {
                return Err(RecordError::TickOrder {
                    previous: prev,
                    got: tick.index,
                });
            }
        }
        let period_ok = (tick.dt_s - self.dt_s).abs() <= 1e-9 * self.dt_s.max(1.0);
        if !period_ok {
            return Err(RecordError::TickPeriod {
                tick: tick.index,
                dt_s: tick.dt_s,
                expected_s: self.dt_s,
            });
        }
        for (state, c) in self.arms.iter().zip(arms) {
            let n = state.model.dof();
            let sizes: [(&'static str, usize); 8] = [
                ("sensed.q", c.sensed.q.len()),
                ("sensed.qd", c.sensed.qd.len()),
                ("actual.q", c.actual.q.len()),
                ("actual.qd", c.actual.qd.len()),
                ("plant_flags", c.plant_flags.len()),
                ("joint_command.qd", c.joint_command.qd.len()),
                (
                    "joint_command.diagnostics.weights",
                    c.joint_command.diagnostics.weights.len(),
                ),
                (
                    "joint_command.diagnostics.at_stop",
                    c.joint_command.diagnostics.at_stop.len(),
                ),
            ];
            for (field, got) in sizes {
                if got != n {
                    return Err(RecordError::DofMismatch {
                        arm: state.id.clone(),
                        field,
                        expected: n,
                        got,
                    });
                }
            }
        }
        Ok(())
    }

    /// Record cycle `tick` of every arm (`arms` in setup order). Checks sizes and tick order
    /// before writing anything, so a rejected cycle leaves the file as it was; an i/o error
    /// leaves the file recoverable up to the last complete chunk.
    pub fn record(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), RecordError> {
        self.check(tick, arms)?;
        let log_time = tick.index * self.dt_ns;
        let t = Time::from_ns(log_time);
        let t_s = log_time as f64 * 1e-9;
        let label = self.label.as_str();

        // chunk cadence: end the chunk once it spans chunk_period of sim time
        match self.chunk_start_ns {
            Some(start) if log_time - start >= self.chunk_period_ns => {
                self.writer.flush().map_err(|e| mcap_error(label, e))?;
                self.chunk_start_ns = Some(log_time);
            }
            None => self.chunk_start_ns = Some(log_time),
            _ => {}
        }

        let mut out = Out {
            writer: &mut self.writer,
            label,
            encoding: self.encoding,
            buf: &mut self.buf,
            seq: &mut self.seq,
            log_time,
        };

        // kinematics and events of every arm
        for (state, c) in self.arms.iter_mut().zip(arms) {
            update_arm(state, c);
        }

        // the scene first, so that it leads the chunk it starts
        let goal_changed = self
            .arms
            .iter()
            .zip(arms)
            .any(|(s, c)| s.goal_in_scene != c.command.goal_in_base.is_some());
        let scene_due = match self.last_scene_ns {
            None => true,
            Some(last) => log_time - last >= self.scene_period_ns || goal_changed,
        };
        if scene_due {
            let scene_arms: Vec<SceneArm<'_>> = self
                .arms
                .iter()
                .zip(arms)
                .enumerate()
                .map(|(index, (s, c))| SceneArm {
                    index,
                    id: &s.id,
                    model: &s.model,
                    frames: &s.frames,
                    has_goal: c.command.goal_in_base.is_some(),
                    delete_goal: s.goal_in_scene && c.command.goal_in_base.is_none(),
                })
                .collect();
            let scene = scene_update(t, &scene_arms);
            out.emit_json(self.ch_scene, &scene)?;
            for (s, c) in self.arms.iter_mut().zip(arms) {
                s.goal_in_scene = c.command.goal_in_base.is_some();
            }
            self.last_scene_ns = Some(log_time);
        }

        for (state, c) in self.arms.iter().zip(arms) {
            write_arm(&mut out, state, c, t, tick.index, t_s)?;
        }

        // /tf: every frame of every arm
        let tf = TfMsg {
            t,
            arms: &self.arms,
        };
        out.emit_as(self.ch_tf, &tf, |b| tf.proto(b))?;

        if let Some(coord) = self.coordination.as_mut() {
            write_coordination(&mut out, coord, &self.arms, t, tick.index, t_s)?;
        }

        // /log: one line per event
        for state in &self.arms {
            for e in &state.events {
                self.text.clear();
                let level = describe_event(&mut self.text, state, e);
                let msg = LogMsg {
                    timestamp: t,
                    level,
                    message: &self.text,
                    name: &state.id,
                    file: "",
                    line: 0,
                };
                out.emit_json(self.ch_log, &msg)?;
            }
        }

        self.last_tick = Some(tick.index);
        self.last_log_time = self.last_log_time.max(log_time);
        self.ticks += 1;
        Ok(())
    }

    /// Write the run summary (metadata `rst.summary` with the JSON text, and the attachment
    /// `summary.json`), then the summary section and footer, and flush. `summary` should
    /// serialise deterministically (structs or `BTreeMap`s, not `HashMap`s).
    pub fn finish<S: Serialize>(mut self, summary: &S) -> Result<Finished<W>, RecordError> {
        let label = self.label.clone();
        let map_err = |e: mcap::McapError| mcap_error(&label, e);
        let text = serde_json::to_string_pretty(summary)?;
        let mut meta = BTreeMap::new();
        meta.insert("json".to_string(), text.clone());
        meta.insert("ticks".to_string(), self.ticks.to_string());
        meta.insert(
            "last_tick".to_string(),
            self.last_tick.map(|t| t.to_string()).unwrap_or_default(),
        );
        self.writer
            .write_metadata(&Metadata {
                name: metadata_names::SUMMARY.to_string(),
                metadata: meta,
            })
            .map_err(map_err)?;
        self.writer
            .attach(&Attachment {
                log_time: self.last_log_time,
                create_time: self.last_log_time,
                name: metadata_names::SUMMARY_ATTACHMENT.to_string(),
                media_type: "application/json".to_string(),
                data: Cow::Owned(text.into_bytes()),
            })
            .map_err(map_err)?;
        let summary = self.writer.finish().map_err(map_err)?;
        let mut per_topic = BTreeMap::new();
        let (messages, chunks, start_ns, end_ns) = match &summary.stats {
            Some(s) => {
                for (cid, n) in &s.channel_message_counts {
                    if let Some(ch) = summary.channels.get(cid) {
                        per_topic.insert(ch.topic.clone(), *n);
                    }
                }
                (
                    s.message_count,
                    s.chunk_count,
                    s.message_start_time,
                    s.message_end_time,
                )
            }
            None => (0, 0, 0, 0),
        };
        let mut writer = self.writer.into_inner();
        writer.flush().map_err(|e| RecordError::io(&label, e))?;
        Ok(Finished {
            writer,
            report: RecordReport {
                ticks: self.ticks,
                messages,
                per_topic,
                chunks,
                start_ns,
                end_ns,
            },
        })
    }
}

fn mcap_error(label: &str, e: mcap::McapError) -> RecordError {
    match e {
        mcap::McapError::Io(io) => RecordError::io(label, io),
        other => RecordError::Mcap(other),
    }
}

/// Where a cycle's messages go: the MCAP writer and what every message of the cycle shares (the
/// output's label for errors, the encoding, the reused payload buffer, the channels' sequence
/// numbers and the log time).
struct Out<'a, W: Write + Seek> {
    writer: &'a mut Writer<W>,
    label: &'a str,
    encoding: Encoding,
    buf: &'a mut Vec<u8>,
    seq: &'a mut [u32],
    log_time: u64,
}

impl<W: Write + Seek> Out<'_, W> {
    /// One per-cycle message on channel `ch` in the recorder's encoding: `msg` serialised as
    /// JSON, or `proto` writing its protobuf form into the buffer.
    #[inline]
    fn emit_as<T: Serialize + ?Sized>(
        &mut self,
        ch: u16,
        msg: &T,
        proto: impl FnOnce(&mut Vec<u8>),
    ) -> Result<(), RecordError> {
        match self.encoding {
            Encoding::Json => self.emit_json(ch, msg),
            Encoding::Protobuf => {
                self.buf.clear();
                proto(self.buf);
                self.write_payload(ch)
            }
        }
    }

    /// `msg` serialised as JSON on channel `ch`, whatever the encoding (the JSON-schema channels:
    /// `/scene`, `/log`, the custom topics).
    fn emit_json<T: Serialize + ?Sized>(&mut self, ch: u16, msg: &T) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut *self.buf, msg)?;
        self.write_payload(ch)
    }

    /// The payload in the buffer on channel `ch`, with the channel's next sequence number.
    fn write_payload(&mut self, ch: u16) -> Result<(), RecordError> {
        let s = &mut self.seq[usize::from(ch)];
        let header = MessageHeader {
            channel_id: ch,
            sequence: *s,
            log_time: self.log_time,
            publish_time: self.log_time,
        };
        *s = s.wrapping_add(1);
        let label = self.label;
        self.writer
            .write_to_known_channel(&header, self.buf)
            .map_err(|e| mcap_error(label, e))
    }
}

fn run_metadata(setup: &RecorderSetup) -> Vec<Metadata> {
    let mut out = Vec::new();
    let mut run = BTreeMap::new();
    run.insert("name".to_string(), setup.name.clone());
    run.insert("seed".to_string(), setup.seed.to_string());
    run.insert("rate_hz".to_string(), format!("{}", setup.rate_hz));
    run.insert("dt_ns".to_string(), setup.dt_ns().to_string());
    run.insert(
        "arms".to_string(),
        setup
            .arms
            .iter()
            .map(|a| a.id.as_str())
            .collect::<Vec<_>>()
            .join(","),
    );
    run.insert(
        "clock".to_string(),
        "sim time: log_time = tick * dt_ns".to_string(),
    );
    run.insert(
        "recorder".to_string(),
        concat!("rst-record ", env!("CARGO_PKG_VERSION")).to_string(),
    );
    out.push(Metadata {
        name: metadata_names::RUN.to_string(),
        metadata: run,
    });
    let mut sc = BTreeMap::new();
    sc.insert("file".to_string(), setup.scenario_file.clone());
    sc.insert("text".to_string(), setup.scenario_text.clone());
    out.push(Metadata {
        name: metadata_names::SCENARIO.to_string(),
        metadata: sc,
    });
    let mut p = BTreeMap::new();
    p.insert("format".to_string(), setup.parameters_format.clone());
    p.insert("text".to_string(), setup.parameters_si.clone());
    out.push(Metadata {
        name: metadata_names::PARAMETERS.to_string(),
        metadata: p,
    });
    for a in &setup.arms {
        let mut m = BTreeMap::new();
        let t = a.world_from_base.translation.vector;
        let q = a.world_from_base.rotation;
        let por = a.model.por_offset_m();
        m.insert("model".to_string(), a.model.name().to_string());
        m.insert("dof".to_string(), a.model.dof().to_string());
        m.insert(
            "joint_names".to_string(),
            a.model
                .joints()
                .iter()
                .map(|j| j.name.as_str())
                .collect::<Vec<_>>()
                .join(","),
        );
        m.insert(
            "world_from_base_xyz_m".to_string(),
            format!("{},{},{}", t.x, t.y, t.z),
        );
        m.insert(
            "world_from_base_quat_wxyz".to_string(),
            format!("{},{},{},{}", q.w, q.i, q.j, q.k),
        );
        m.insert(
            "por_offset_m".to_string(),
            format!("{},{},{}", por.x, por.y, por.z),
        );
        m.insert(
            "frames".to_string(),
            format!(
                "{0}/base,{0}/link1..{0}/link{1},{0}/por,{0}/goal",
                a.id,
                a.model.dof()
            ),
        );
        out.push(Metadata {
            name: format!("{}{}", metadata_names::ARM_PREFIX, a.id),
            metadata: m,
        });
    }
    out
}

const STOP_BITS: u8 = JointFlags::AT_LOW_STOP.0 | JointFlags::AT_HIGH_STOP.0;

fn side(f: JointFlags) -> &'static str {
    if f.contains(JointFlags::AT_LOW_STOP) {
        "low"
    } else if f.contains(JointFlags::AT_HIGH_STOP) {
        "high"
    } else {
        ""
    }
}

/// Forward kinematics, `/tf` transforms, and the events of this cycle.
fn update_arm(s: &mut ArmState, c: &ArmCycle) {
    let n = s.model.dof();
    s.valid = s.kin.update(&s.model, c.actual.q.as_slice()).is_ok()
        && c.actual.qd.iter().all(|v| v.is_finite());
    s.tf[0] = s.world_from_base;
    if s.valid {
        let frames = s.kin.joint_frames();
        s.tf[1] = frames[0];
        for i in 1..n {
            s.tf[i + 1] = frames[i - 1].inverse() * frames[i];
        }
        s.tf[n + 1] = frames[n - 1].inverse() * s.kin.base_from_por();
        s.world_from_por = s.world_from_base * s.kin.base_from_por();
    }
    s.base_from_goal = c.command.goal_in_base;

    s.events.clear();
    for j in 0..n {
        let f = c.plant_flags[j];
        let p = s.prev_flags[j];
        let q = c.actual.q[j];
        let mut push = |kind, detail| {
            s.events.push(Event {
                kind,
                joint: j as i32,
                detail,
                value: q,
            })
        };
        if f.contains(JointFlags::HIT_STOP) {
            push("hit_stop", side(f));
            s.counts.hit_stop[j] += 1;
        }
        let (now_at, was_at) = (f.0 & STOP_BITS != 0, p.0 & STOP_BITS != 0);
        if now_at && !was_at {
            push("stop_begin", side(f));
        } else if !now_at && was_at {
            push("stop_end", side(p));
        }
        for (bit, begin, end) in [
            (
                JointFlags::RATE_LIMITED,
                "rate_limit_begin",
                "rate_limit_end",
            ),
            (
                JointFlags::ACCEL_LIMITED,
                "accel_limit_begin",
                "accel_limit_end",
            ),
            (
                JointFlags::SENSOR_DROPOUT,
                "sensor_dropout_begin",
                "sensor_dropout_end",
            ),
        ] {
            match (f.contains(bit), p.contains(bit)) {
                (true, false) => push(begin, ""),
                (false, true) => push(end, ""),
                _ => {}
            }
        }
        if now_at {
            s.counts.at_stop_cycles[j] += 1;
        }
        if f.contains(JointFlags::RATE_LIMITED) {
            s.counts.rate_limited_cycles[j] += 1;
        }
    }
    s.prev_flags.copy_from_slice(&c.plant_flags);

    let reasons = c.joint_command.diagnostics.reasons;
    for (r, name) in Reasons::ALL {
        match (reasons.contains(r), s.prev_reasons.contains(r)) {
            (true, false) => s.events.push(Event {
                kind: "reason_begin",
                joint: -1,
                detail: name,
                value: 0.0,
            }),
            (false, true) => s.events.push(Event {
                kind: "reason_end",
                joint: -1,
                detail: name,
                value: 0.0,
            }),
            _ => {}
        }
    }
    if !reasons.is_empty() {
        s.counts.resolver_altered_cycles += 1;
    }
    s.prev_reasons = reasons;
    let status = c.command.status;
    if s.prev_status != Some(status) {
        s.events.push(Event {
            kind: "status",
            joint: -1,
            detail: status.as_str(),
            value: 0.0,
        });
        s.prev_status = Some(status);
    }
}

fn status_code(s: CommandStatus) -> u8 {
    match s {
        CommandStatus::Idle => 0,
        CommandStatus::Accelerating => 1,
        CommandStatus::Cruise => 2,
        CommandStatus::Decelerating => 3,
        CommandStatus::Arrived => 4,
        CommandStatus::Stalled => 5,
        CommandStatus::Streaming => 6,
    }
}

fn nan3() -> Vector3<f64> {
    Vector3::repeat(f64::NAN)
}

fn write_arm<W: Write + Seek>(
    out: &mut Out<'_, W>,
    s: &ArmState,
    c: &ArmCycle,
    t: Time,
    tick: u64,
    t_s: f64,
) -> Result<(), RecordError> {
    let js = JointStateMsg {
        timestamp: t,
        tick,
        t_s,
        position: c.actual.q.as_slice(),
        velocity: c.actual.qd.as_slice(),
        commanded_velocity: c.joint_command.qd.as_slice(),
        sensed_position: c.sensed.q.as_slice(),
        sensed_velocity: c.sensed.qd.as_slice(),
        flags: FlagBits(&c.plant_flags),
        at_stop: FlagTest(&c.plant_flags, STOP_BITS),
        rate_limited: FlagTest(&c.plant_flags, JointFlags::RATE_LIMITED.0),
    };
    out.emit_as(s.ch_joint_state, &js, |b| js.proto(b))?;

    let r_wb = s.world_from_base.rotation;
    let (position, orientation, twist) = if s.valid {
        let tw: Vector6<f64> = s.kin.jacobian() * &c.actual.qd;
        (
            s.world_from_por.translation.vector,
            s.world_from_por.rotation,
            tw,
        )
    } else {
        (
            nan3(),
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
                f64::NAN,
                f64::NAN,
                f64::NAN,
                f64::NAN,
            )),
            Vector6::repeat(f64::NAN),
        )
    };
    let v = r_wb * twist.fixed_rows::<3>(0).into_owned();
    let w = r_wb * twist.fixed_rows::<3>(3).into_owned();
    let cmd = &c.command.twist_por_in_base;
    let cv = r_wb * cmd.fixed_rows::<3>(0).into_owned();
    let cw = r_wb * cmd.fixed_rows::<3>(3).into_owned();
    let world_from_goal = c.command.goal_in_base.map(|g| s.world_from_base * g);
    let (goal, actual_pe, actual_ae) = match &world_from_goal {
        Some(g) => {
            let e = if s.valid {
                pose_error(g, &s.world_from_por)
            } else {
                Vector6::repeat(f64::NAN)
            };
            (
                GoalMsg::new(g),
                e.fixed_rows::<3>(0).norm(),
                e.fixed_rows::<3>(3).norm(),
            )
        }
        None => (GoalMsg::new(&Isometry3::identity()), 0.0, 0.0),
    };
    let por = PorMsg {
        timestamp: t,
        tick,
        t_s,
        frame_id: "world",
        valid: s.valid,
        position: position.into(),
        orientation: (&orientation).into(),
        rpy_rad: if s.valid {
            (&orientation).into()
        } else {
            Rpy {
                roll: f64::NAN,
                pitch: f64::NAN,
                yaw: f64::NAN,
            }
        },
        velocity: v.into(),
        angular_velocity: w.into(),
        speed_m_s: v.norm(),
        angular_speed_rad_s: w.norm(),
        commanded_velocity: cv.into(),
        commanded_angular_velocity: cw.into(),
        mask: c.command.mask.0,
        status: c.command.status.as_str(),
        status_code: status_code(c.command.status),
        has_goal: world_from_goal.is_some(),
        goal_index: c.command.goal_index,
        goal,
        position_error_m: c.command.position_error_m,
        angle_error_rad: c.command.angle_error_rad,
        actual_position_error_m: actual_pe,
        actual_angle_error_rad: actual_ae,
    };
    out.emit_as(s.ch_por, &por, |b| por.proto(b))?;

    let d = &c.joint_command.diagnostics;
    let res = ResolverMsg {
        timestamp: t,
        tick,
        t_s,
        weights: d.weights.as_slice(),
        sigma_min: d.sigma_min,
        condition: d.condition,
        manipulability: d.manipulability,
        residual: d.residual,
        rate_scale: d.rate_scale,
        damping: d.damping,
        at_stop: &d.at_stop,
        reasons: d.reasons.0,
        reason_names: ReasonNames(d.reasons),
    };
    out.emit_as(s.ch_resolver, &res, |b| res.proto(b))?;

    if !s.events.is_empty() {
        let ev = EventsMsg {
            timestamp: t,
            tick,
            t_s,
            events: Events {
                events: &s.events,
                joint_names: &s.joint_names,
            },
        };
        out.emit_as(s.ch_events, &ev, |b| ev.proto(b))?;
    }
    Ok(())
}

fn write_coordination<W: Write + Seek>(
    out: &mut Out<'_, W>,
    coord: &mut Coordination,
    arms: &[ArmState],
    t: Time,
    tick: u64,
    t_s: f64,
) -> Result<(), RecordError> {
    let reference = &arms[0];
    let p0 = reference.world_from_por.translation.vector;
    let r0 = reference.world_from_por.rotation;
    coord.pairs.clear();
    let (mut worst_p, mut worst_a, mut worst_dp, mut worst_da) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut any_invalid = !reference.valid;
    for (k, arm) in arms.iter().enumerate().skip(1) {
        let valid = reference.valid && arm.valid;
        any_invalid |= !arm.valid;
        let (delta, rel) = if valid {
            (
                arm.world_from_por.translation.vector - p0,
                arm.world_from_por.rotation * r0.inverse(),
            )
        } else {
            (nan3(), UnitQuaternion::identity())
        };
        if valid && coord.initial[k].is_none() {
            coord.initial[k] = Some((delta, rel));
        }
        let (position_drift_m, attitude_drift_rad) = match (&coord.initial[k], valid) {
            (Some((d0, r_init)), true) => (
                (delta - d0).norm(),
                rotation_vector(&(rel * r_init.inverse())).norm(),
            ),
            _ => (f64::NAN, f64::NAN),
        };
        let position_m = delta.norm();
        let attitude_rad = if valid {
            rotation_vector(&rel).norm()
        } else {
            f64::NAN
        };
        worst_p = worst_p.max(position_m);
        worst_a = worst_a.max(attitude_rad);
        worst_dp = worst_dp.max(position_drift_m);
        worst_da = worst_da.max(attitude_drift_rad);
        coord.pairs.push(PairError {
            arm: k,
            position_m,
            attitude_rad,
            delta: V3::from(delta),
            position_drift_m,
            attitude_drift_rad,
        });
    }
    if any_invalid {
        worst_p = f64::NAN;
        worst_a = f64::NAN;
        worst_dp = f64::NAN;
        worst_da = f64::NAN;
    } else {
        coord.sum_sq_position += worst_p * worst_p;
        coord.sum_sq_attitude += worst_a * worst_a;
        coord.samples += 1;
    }
    let (rms_p, rms_a) = if coord.samples > 0 {
        let n = coord.samples as f64;
        (
            (coord.sum_sq_position / n).sqrt(),
            (coord.sum_sq_attitude / n).sqrt(),
        )
    } else {
        (f64::NAN, f64::NAN)
    };
    let msg = CoordinationMsg {
        timestamp: t,
        tick,
        t_s,
        reference_arm: &reference.id,
        position_m: worst_p,
        attitude_rad: worst_a,
        position_rms_m: rms_p,
        attitude_rms_rad: rms_a,
        position_drift_m: worst_dp,
        attitude_drift_rad: worst_da,
        pairs: Pairs {
            pairs: &coord.pairs,
            ids: &coord.ids,
        },
    };
    out.emit_as(coord.channel, &msg, |b| msg.proto(b))
}

/// `/tf` of all arms: world -> base -> link1 .. linkN -> por, and base -> goal.
struct TfMsg<'a> {
    t: Time,
    arms: &'a [ArmState],
}

impl Serialize for TfMsg<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("FrameTransforms", 1)?;
        st.serialize_field("transforms", &TfList(self))?;
        st.end()
    }
}

struct TfList<'a, 'b>(&'b TfMsg<'a>);

impl Serialize for TfList<'_, '_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let t = self.0.t;
        let mut seq = s.serialize_seq(None)?;
        for a in self.0.arms {
            let n = a.model.dof();
            seq.serialize_element(&FrameTransformMsg::new(t, "world", &a.frames[0], &a.tf[0]))?;
            if a.valid {
                for k in 1..=n + 1 {
                    seq.serialize_element(&FrameTransformMsg::new(
                        t,
                        &a.frames[k - 1],
                        &a.frames[k],
                        &a.tf[k],
                    ))?;
                }
            }
            if let Some(g) = &a.base_from_goal {
                if goal_is_finite(g) {
                    seq.serialize_element(&FrameTransformMsg::new(
                        t,
                        &a.frames[0],
                        &a.frames[n + 2],
                        g,
                    ))?;
                }
            }
        }
        seq.end()
    }
}

impl TfMsg<'_> {
    /// `foxglove.FrameTransforms`: the transforms of [`TfList`], in the same order.
    fn proto(&self, b: &mut Vec<u8>) {
        let t = self.t;
        for a in self.arms {
            let n = a.model.dof();
            FrameTransformMsg::new(t, "world", &a.frames[0], &a.tf[0]).proto(b, 1);
            if a.valid {
                for k in 1..=n + 1 {
                    FrameTransformMsg::new(t, &a.frames[k - 1], &a.frames[k], &a.tf[k]).proto(b, 1);
                }
            }
            if let Some(g) = &a.base_from_goal {
                if goal_is_finite(g) {
                    FrameTransformMsg::new(t, &a.frames[0], &a.frames[n + 2], g).proto(b, 1);
                }
            }
        }
    }
}

/// A goal pose with finite numbers only (others get no `/tf` transform).
fn goal_is_finite(g: &Isometry3<f64>) -> bool {
    g.translation.vector.iter().all(|v| v.is_finite())
        && g.rotation.coords.iter().all(|v| v.is_finite())
}

/// One `/log` line for event `e`; returns the foxglove.Log level.
fn describe_event(out: &mut String, s: &ArmState, e: &Event) -> u8 {
    use std::fmt::Write as _;
    const INFO: u8 = 2;
    const WARNING: u8 = 3;
    const ERROR: u8 = 4;
    let joint = usize::try_from(e.joint).ok();
    let name = joint
        .and_then(|j| s.joint_names.get(j))
        .map(String::as_str)
        .unwrap_or("");
    let level = match e.kind {
        "hit_stop" | "stop_begin" => WARNING,
        "reason_begin" if e.detail == "non_finite_input" => ERROR,
        "reason_begin" if matches!(e.detail, "near_singular" | "at_stop" | "joint_locked") => {
            WARNING
        }
        "status" if e.detail == "stalled" => WARNING,
        _ => INFO,
    };
    let _ = match (e.kind, joint) {
        ("status", _) => write!(out, "{}: command status {}", s.id, e.detail),
        ("reason_begin", _) => write!(out, "{}: resolver {} begins", s.id, e.detail),
        ("reason_end", _) => write!(out, "{}: resolver {} ends", s.id, e.detail),
        (kind, Some(j)) => {
            let what = match kind {
                "hit_stop" => "hit its stop",
                "stop_begin" => "rests on its stop",
                "stop_end" => "left its stop",
                "rate_limit_begin" => "rate limited",
                "rate_limit_end" => "no longer rate limited",
                "accel_limit_begin" => "acceleration limited",
                "accel_limit_end" => "no longer acceleration limited",
                "sensor_dropout_begin" => "sensor dropout",
                "sensor_dropout_end" => "sensor back",
                other => other,
            };
            write!(
                out,
                "{}: joint {} ({}) {}{}{} at q = {:.6} rad",
                s.id,
                j + 1,
                name,
                what,
                if e.detail.is_empty() { "" } else { ", " },
                e.detail,
                e.value
            )
        }
        (kind, None) => write!(out, "{}: {} {}", s.id, kind, e.detail),
    };
    level
}

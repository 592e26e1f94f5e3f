//! [`McapRecorder`]: every cycle of every arm into one MCAP file. The recorder owns the writer
//! and the per-cycle order of topics; the parts of a cycle live beside it: each arm's state,
//! kinematics and messages (`arm`), `/tf` (`tf`), the events (`events`), the inter-arm error
//! (`coordination`), the held object of a cooperative run (`cooperation`), the metadata records
//! (`metadata`) and the writer context (`writer`).

use crate::arm::ArmState;
use crate::cooperation::Cooperation;
use crate::coordination::Coordination;
use crate::events::{describe_event, ArmEventCounts};
use crate::metadata::{metadata_names, run_metadata};
use crate::msg::{LogMsg, Time};
use crate::scene::{scene_update, SceneArm, SceneObject};
use crate::schema::{
    self, names, MESSAGE_ENCODING, PROTOBUF_MESSAGE_ENCODING, PROTOBUF_SCHEMA_ENCODING,
    SCHEMA_ENCODING,
};
use crate::tf::{ObjectFrames, TfMsg};
use crate::writer::{mcap_error, write_options, Out};
use crate::{Encoding, RecordError, RecorderOptions, RecorderSetup};
use mcap::records::Metadata;
use mcap::{Attachment, Writer};
use nalgebra::Isometry3;
use rst_core::{ArmCycle, TaskCommand, Tick};
use serde::Serialize;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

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

/// Records a run to MCAP: per cycle `/<arm>/joint_state`, `/<arm>/por`, `/<arm>/resolver`,
/// `/<arm>/events` (on events), `/tf`, `/coordination/error` (2+ arms), `/object/pose` (a
/// cooperative run, [`crate::RecorderSetup::cooperation`]), `/log` (on events), and `/scene`
/// every `scene_period_s`. See `docs/recording.md` for every field.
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
    /// The held object of a cooperative run.
    cooperation: Option<Cooperation>,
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
            let id = &a.id;
            let ch_joint_state = add(
                &mut writer,
                &schema::joint_state_topic(id),
                names::JOINT_STATE,
                &js,
            )
            .map_err(map_err)?;
            let ch_por = add(&mut writer, &schema::por_topic(id), names::POR_STATE, &por)
                .map_err(map_err)?;
            let ch_resolver = add(
                &mut writer,
                &schema::resolver_topic(id),
                names::RESOLVER,
                &res,
            )
            .map_err(map_err)?;
            let ch_events =
                add(&mut writer, &schema::events_topic(id), names::EVENTS, &ev).map_err(map_err)?;
            arms.push(ArmState::new(
                a,
                ch_joint_state,
                ch_por,
                ch_resolver,
                ch_events,
            ));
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
            // a cooperative run's error has its own schema: the others' stays what it was
            let channel = match &setup.cooperation {
                None => add(
                    &mut writer,
                    schema::COORDINATION_TOPIC,
                    names::COORDINATION,
                    &schema::coordination_schema(),
                ),
                Some(_) => add(
                    &mut writer,
                    schema::COORDINATION_TOPIC,
                    names::COOPERATIVE_COORDINATION,
                    &schema::cooperative_coordination_schema(),
                ),
            }
            .map_err(map_err)?;
            Some(Coordination::new(channel, &arms))
        } else {
            None
        };
        let cooperation = match &setup.cooperation {
            Some(c) => {
                let channel = add(
                    &mut writer,
                    schema::OBJECT_POSE_TOPIC,
                    names::OBJECT_POSE,
                    &schema::object_pose_schema(),
                )
                .map_err(map_err)?;
                Some(Cooperation::new(channel, c, &mut arms)?)
            }
            None => None,
        };
        let dt_ns = setup.dt_ns();
        let max_channel = [ch_tf, ch_scene, ch_log]
            .into_iter()
            .chain(coordination.as_ref().map(|c| c.channel))
            .chain(cooperation.as_ref().map(|c| c.channel))
            .chain(arms.iter().flat_map(ArmState::channels))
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
            cooperation,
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
        self.arms.get(index).map(|a| &a.events.counts)
    }

    /// Actual POR pose in `world` of arm `arm` (setup order) in the last recorded cycle:
    /// `world_from_base * base_from_por`, from the forward kinematics of the cycle's actual joint
    /// angles that the recorder ran once for `/tf` (the pose `/<arm>/por` records when its
    /// `valid` is true). `None` before the first cycle, for an arm index out of range, and when
    /// the cycle's actual joint angles were not finite (its `valid` is then false too). Lets a
    /// caller that also needs the pose (a run summary) read it instead of computing it again.
    pub fn world_from_por(&self, arm: usize) -> Option<Isometry3<f64>> {
        let a = self.arms.get(arm)?;
        a.pose_ok.then_some(a.world_from_por)
    }

    /// Actual POR pose in the `base` of arm `arm` (setup order) in the last recorded cycle, from
    /// the same forward kinematics as [`Self::world_from_por`] (`world_from_por = world_from_base
    /// * base_from_por`); `None` in the same cases. For errors to a goal given in `base`.
    pub fn base_from_por(&self, arm: usize) -> Option<Isometry3<f64>> {
        self.arms.get(arm)?.base_from_por().copied()
    }

    /// Pose in `world` of the held object of a cooperative run in the last recorded cycle: the
    /// absolute pose of the holding arms' actual POR poses
    /// (`rst_coordinate::CooperativeSpace::absolute_pose`), what `/object/pose` records when its
    /// `valid` is true. `None` without a cooperation, before the first cycle, and when a holding
    /// arm's actual joint angles were not finite.
    pub fn world_from_object(&self) -> Option<Isometry3<f64>> {
        self.cooperation.as_ref()?.object_pose()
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
            || (self.cooperation.is_some() && topic.starts_with("/object/"))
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
    /// leaves the file recoverable up to the last complete chunk. The same as
    /// [`Self::record_with_object`] without an object command.
    pub fn record(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), RecordError> {
        self.record_with_object(tick, arms, None)
    }

    /// Record cycle `tick` of every arm (`arms` in setup order) and, in a cooperative run, the
    /// coordinator's command of the object: `object` is a task command whose
    /// `twist_por_in_base` is the object's twist and whose `goal_in_base` is its goal, both in
    /// `world` (`None`: no command this cycle, recorded as such). Checks as [`Self::record`];
    /// an object command without a cooperation in the setup is an error
    /// ([`RecordError::ObjectWithoutCooperation`]).
    pub fn record_with_object(
        &mut self,
        tick: &Tick,
        arms: &[ArmCycle],
        object: Option<&TaskCommand>,
    ) -> Result<(), RecordError> {
        self.check(tick, arms)?;
        if object.is_some() && self.cooperation.is_none() {
            return Err(RecordError::ObjectWithoutCooperation { tick: tick.index });
        }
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
            state.update(c);
        }
        if let Some(coop) = self.cooperation.as_mut() {
            coop.update(&self.arms, object);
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
            let object = self.cooperation.as_ref().map(|c| SceneObject {
                size_m: c.size_m,
                arms: &c.arm_ids,
            });
            let scene = scene_update(t, &scene_arms, object.as_ref());
            out.emit_json(self.ch_scene, &scene)?;
            for (s, c) in self.arms.iter_mut().zip(arms) {
                s.goal_in_scene = c.command.goal_in_base.is_some();
            }
            self.last_scene_ns = Some(log_time);
        }

        for (state, c) in self.arms.iter().zip(arms) {
            state.write(&mut out, c, t, tick.index, t_s)?;
        }

        // /tf: every frame of every arm
        let tf = TfMsg {
            t,
            arms: &self.arms,
            object: self.cooperation.as_ref().map(|c| ObjectFrames {
                object: c.object_pose(),
                goal: c.world_from_goal,
            }),
        };
        out.emit_as(self.ch_tf, &tf, |b| tf.proto(b))?;

        if let Some(coord) = self.coordination.as_mut() {
            let coop = self.cooperation.as_ref();
            coord.write(&mut out, &self.arms, coop, t, tick.index, t_s)?;
        }

        if let Some(coop) = self.cooperation.as_ref() {
            coop.write(&mut out, object, t, tick.index, t_s)?;
        }

        // /log: one line per event
        for state in &self.arms {
            for e in &state.events.events {
                self.text.clear();
                let level = describe_event(&mut self.text, &state.id, &state.joint_names, e);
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

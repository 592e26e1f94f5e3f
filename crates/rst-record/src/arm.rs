//! One arm's part of the recording: its frames and channels, the forward kinematics of its
//! actual state (once per cycle, for `/tf`, `/<arm>/por`, the coordination error and the run
//! summary), its events, and its per-cycle messages.

use crate::events::{EventLog, STOP_BITS};
use crate::msg::{
    Events, EventsMsg, FlagBits, FlagTest, GoalMsg, JointStateMsg, PorMsg, ReasonNames,
    ResolverMsg, Rpy, Time,
};
use crate::writer::Out;
use crate::{PlacedArm, RecordError};
use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};
use rst_core::{ArmCycle, CommandStatus, JointFlags};
use rst_kinematics::{pose_error, ArmModel, Kinematics};
use std::io::{Seek, Write};

/// The recording state of one arm.
pub(crate) struct ArmState {
    pub id: String,
    pub model: ArmModel,
    pub world_from_base: Isometry3<f64>,
    /// Forward kinematics and Jacobian of the actual joint angles of the last cycle (the
    /// Jacobian gives the actual POR twist of `/<arm>/por`).
    kin: Kinematics,
    /// base, link1..linkN, por, goal
    pub frames: Vec<String>,
    pub joint_names: Vec<String>,
    ch_joint_state: u16,
    ch_por: u16,
    ch_resolver: u16,
    ch_events: u16,
    /// [world_from_base, base_from_link1, link1_from_link2, .., linkN_from_por]
    pub tf: Vec<Isometry3<f64>>,
    pub base_from_goal: Option<Isometry3<f64>>,
    /// The actual joint angles of the last cycle were finite: `kin`, `tf` and `world_from_por`
    /// hold their kinematics.
    pub pose_ok: bool,
    /// `pose_ok`, and the actual joint rates were finite too: the cycle's pose, twist and
    /// frames are recorded (else NaN and no link transforms).
    pub valid: bool,
    /// Actual POR pose in `world` of the last cycle with `pose_ok`.
    pub world_from_por: Isometry3<f64>,
    /// Forward kinematics of the sensed joint angles: only for the arms that hold the object of
    /// a cooperative run ([`Self::track_sensed_pose`]), `None` otherwise.
    sensed_kin: Option<Kinematics>,
    /// `sensed_kin` is kept and the sensed joint angles of the last cycle were finite.
    pub sensed_pose_ok: bool,
    /// Sensed POR pose in `world` of the last cycle with `sensed_pose_ok`.
    pub world_from_sensed_por: Isometry3<f64>,
    pub goal_in_scene: bool,
    pub events: EventLog,
}

impl ArmState {
    /// The state of arm `a` before its first cycle, writing on the given channels.
    pub fn new(
        a: &PlacedArm,
        ch_joint_state: u16,
        ch_por: u16,
        ch_resolver: u16,
        ch_events: u16,
    ) -> Self {
        let n = a.model.dof();
        let id = a.id.clone();
        let mut frames = Vec::with_capacity(n + 3);
        frames.push(format!("{id}/base"));
        frames.extend((1..=n).map(|i| format!("{id}/link{i}")));
        frames.push(format!("{id}/por"));
        frames.push(format!("{id}/goal"));
        Self {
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
            pose_ok: false,
            valid: false,
            world_from_por: Isometry3::identity(),
            sensed_kin: None,
            sensed_pose_ok: false,
            world_from_sensed_por: Isometry3::identity(),
            goal_in_scene: false,
            events: EventLog::new(n),
            id,
        }
    }

    /// The channels of the arm's topics.
    pub fn channels(&self) -> [u16; 4] {
        [
            self.ch_joint_state,
            self.ch_por,
            self.ch_resolver,
            self.ch_events,
        ]
    }

    /// Also run the forward kinematics of the sensed joint angles every cycle (an arm holding
    /// the object of a cooperative run): [`Self::world_from_sensed_por`]. Allocates the buffers
    /// once, here.
    pub fn track_sensed_pose(&mut self) {
        self.sensed_kin = Some(Kinematics::new(&self.model));
    }

    /// Actual POR pose in `base` of the last cycle, when its actual angles were finite.
    pub fn base_from_por(&self) -> Option<&Isometry3<f64>> {
        self.pose_ok.then(|| self.kin.base_from_por())
    }

    /// Forward kinematics of the actual state (the one pass of the cycle), `/tf` transforms, the
    /// goal, and the events of cycle `c`; and of the sensed joint angles when tracked.
    pub fn update(&mut self, c: &ArmCycle) {
        let n = self.model.dof();
        // FK and the Jacobian: the Jacobian gives the actual POR twist of `/<arm>/por`
        self.pose_ok = self.kin.update(&self.model, c.actual.q.as_slice()).is_ok();
        self.valid = self.pose_ok && c.actual.qd.iter().all(|v| v.is_finite());
        self.tf[0] = self.world_from_base;
        if self.pose_ok {
            let frames = self.kin.joint_frames();
            self.tf[1] = frames[0];
            for i in 1..n {
                self.tf[i + 1] = frames[i - 1].inverse() * frames[i];
            }
            self.tf[n + 1] = frames[n - 1].inverse() * self.kin.base_from_por();
            self.world_from_por = self.world_from_base * self.kin.base_from_por();
        }
        if let Some(kin) = self.sensed_kin.as_mut() {
            // the POR pose only: the sensed state needs no Jacobian here
            self.sensed_pose_ok = kin.update_fk(&self.model, c.sensed.q.as_slice()).is_ok();
            if self.sensed_pose_ok {
                self.world_from_sensed_por = self.world_from_base * kin.base_from_por();
            }
        }
        self.base_from_goal = c.command.goal_in_base;
        self.events.update(c);
    }

    /// Write `/<arm>/joint_state`, `/<arm>/por`, `/<arm>/resolver` and, on a cycle with
    /// events, `/<arm>/events` of cycle `c` (after [`Self::update`] with the same cycle).
    pub fn write<W: Write + Seek>(
        &self,
        out: &mut Out<'_, W>,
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
            rate_limited: FlagTest(&c.plant_flags, JointFlags::RATE_LIMITED.bits()),
        };
        out.emit_as(self.ch_joint_state, &js, |b| js.proto(b))?;

        let r_wb = self.world_from_base.rotation;
        let (position, orientation, twist) = if self.valid {
            let tw: Vector6<f64> = self.kin.jacobian() * &c.actual.qd;
            (
                self.world_from_por.translation.vector,
                self.world_from_por.rotation,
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
        let world_from_goal = c.command.goal_in_base.map(|g| self.world_from_base * g);
        let (goal, actual_pe, actual_ae) = match &world_from_goal {
            Some(g) => {
                let e = if self.valid {
                    pose_error(g, &self.world_from_por)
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
            valid: self.valid,
            position: position.into(),
            orientation: (&orientation).into(),
            rpy_rad: if self.valid {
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
        out.emit_as(self.ch_por, &por, |b| por.proto(b))?;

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
            reasons: d.reasons.bits(),
            reason_names: ReasonNames(d.reasons),
        };
        out.emit_as(self.ch_resolver, &res, |b| res.proto(b))?;

        if !self.events.events.is_empty() {
            let ev = EventsMsg {
                timestamp: t,
                tick,
                t_s,
                events: Events {
                    events: &self.events.events,
                    joint_names: &self.joint_names,
                },
            };
            out.emit_as(self.ch_events, &ev, |b| ev.proto(b))?;
        }
        Ok(())
    }
}

pub(crate) fn status_code(s: CommandStatus) -> u8 {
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

/// A 3-vector of NaN (a value that could not be computed).
pub(crate) fn nan3() -> Vector3<f64> {
    Vector3::repeat(f64::NAN)
}

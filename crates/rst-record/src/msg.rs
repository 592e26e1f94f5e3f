//! Serialisable views of the per-cycle messages. They borrow the caller's data, so serialising
//! into the recorder's reused buffer allocates nothing.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rst_core::JointFlags;
use serde::ser::{SerializeSeq, Serializer};
use serde::Serialize;

/// `{sec, nsec}` of a nanosecond sim time.
#[derive(Clone, Copy, Debug, Serialize)]
pub(crate) struct Time {
    pub sec: u64,
    pub nsec: u32,
}

impl Time {
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(Clone, Copy, Debug, Serialize)]
pub(crate) struct V3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl V3 {
    /// Not known.
    pub const NAN: Self = Self {
        x: f64::NAN,
        y: f64::NAN,
        z: f64::NAN,
    };
}

impl From<Vector3<f64>> for V3 {
    fn from(v: Vector3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

#[derive(Clone, Copy, Debug, Serialize)]
pub(crate) struct Q4 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Q4 {
    /// Not known.
    pub const NAN: Self = Self {
        x: f64::NAN,
        y: f64::NAN,
        z: f64::NAN,
        w: f64::NAN,
    };
}

impl From<&UnitQuaternion<f64>> for Q4 {
    fn from(q: &UnitQuaternion<f64>) -> Self {
        Self {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }
    }
}

#[derive(Clone, Copy, Debug, Serialize)]
pub(crate) struct Rpy {
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

impl Rpy {
    /// Not known.
    pub const NAN: Self = Self {
        roll: f64::NAN,
        pitch: f64::NAN,
        yaw: f64::NAN,
    };
}

impl From<&UnitQuaternion<f64>> for Rpy {
    fn from(q: &UnitQuaternion<f64>) -> Self {
        let v = rst_kinematics::rpy(q);
        Self {
            roll: v.x,
            pitch: v.y,
            yaw: v.z,
        }
    }
}

/// Joint flags as integers.
pub(crate) struct FlagBits<'a>(pub &'a [JointFlags]);

impl Serialize for FlagBits<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for f in self.0 {
            seq.serialize_element(&f.bits())?;
        }
        seq.end()
    }
}

/// One bit set of joint flags as booleans (any of `mask`).
pub(crate) struct FlagTest<'a>(pub &'a [JointFlags], pub u8);

impl Serialize for FlagTest<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for f in self.0 {
            seq.serialize_element(&(f.bits() & self.1 != 0))?;
        }
        seq.end()
    }
}

/// Names of the set reason bits.
pub(crate) struct ReasonNames(pub rst_core::Reasons);

impl Serialize for ReasonNames {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.names())
    }
}

#[derive(Serialize)]
pub(crate) struct JointStateMsg<'a> {
    pub timestamp: Time,
    pub tick: u64,
    pub t_s: f64,
    pub position: &'a [f64],
    pub velocity: &'a [f64],
    pub commanded_velocity: &'a [f64],
    pub sensed_position: &'a [f64],
    pub sensed_velocity: &'a [f64],
    pub flags: FlagBits<'a>,
    pub at_stop: FlagTest<'a>,
    pub rate_limited: FlagTest<'a>,
}

#[derive(Serialize)]
pub(crate) struct GoalMsg {
    pub position: V3,
    pub orientation: Q4,
    pub rpy_rad: Rpy,
}

impl GoalMsg {
    /// No goal, where the message says so with NaN (`/object/pose`).
    pub const NAN: Self = Self {
        position: V3::NAN,
        orientation: Q4::NAN,
        rpy_rad: Rpy::NAN,
    };

    pub fn new(world_from_goal: &Isometry3<f64>) -> Self {
        Self {
            position: world_from_goal.translation.vector.into(),
            orientation: (&world_from_goal.rotation).into(),
            rpy_rad: (&world_from_goal.rotation).into(),
        }
    }
}

#[derive(Serialize)]
pub(crate) struct PorMsg<'a> {
    pub timestamp: Time,
    pub tick: u64,
    pub t_s: f64,
    pub frame_id: &'a str,
    pub valid: bool,
    pub position: V3,
    pub orientation: Q4,
    pub rpy_rad: Rpy,
    pub velocity: V3,
    pub angular_velocity: V3,
    pub speed_m_s: f64,
    pub angular_speed_rad_s: f64,
    pub commanded_velocity: V3,
    pub commanded_angular_velocity: V3,
    pub mask: [bool; 6],
    pub status: &'a str,
    pub status_code: u8,
    pub has_goal: bool,
    pub goal_index: u32,
    pub goal: GoalMsg,
    pub position_error_m: f64,
    pub angle_error_rad: f64,
    pub actual_position_error_m: f64,
    pub actual_angle_error_rad: f64,
}

#[derive(Serialize)]
pub(crate) struct ResolverMsg<'a> {
    pub timestamp: Time,
    pub tick: u64,
    pub t_s: f64,
    pub weights: &'a [f64],
    pub sigma_min: f64,
    pub condition: f64,
    pub manipulability: f64,
    pub residual: f64,
    pub rate_scale: f64,
    pub damping: f64,
    pub at_stop: &'a [bool],
    pub reasons: u32,
    pub reason_names: ReasonNames,
}

/// One event of an arm in one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Event {
    pub kind: &'static str,
    /// Joint index, or -1 for arm-level events.
    pub joint: i32,
    pub detail: &'static str,
    pub value: f64,
}

#[derive(Serialize)]
struct EventMsg<'a> {
    kind: &'a str,
    joint: i32,
    joint_name: &'a str,
    detail: &'a str,
    value: f64,
}

pub(crate) struct Events<'a> {
    pub events: &'a [Event],
    pub joint_names: &'a [String],
}

impl Serialize for Events<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.events.len()))?;
        for e in self.events {
            let joint_name = usize::try_from(e.joint)
                .ok()
                .and_then(|j| self.joint_names.get(j))
                .map(String::as_str)
                .unwrap_or("");
            seq.serialize_element(&EventMsg {
                kind: e.kind,
                joint: e.joint,
                joint_name,
                detail: e.detail,
                value: e.value,
            })?;
        }
        seq.end()
    }
}

#[derive(Serialize)]
pub(crate) struct EventsMsg<'a> {
    pub timestamp: Time,
    pub tick: u64,
    pub t_s: f64,
    pub events: Events<'a>,
}

/// Error of one arm against the reference arm.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairError {
    pub arm: usize,
    pub position_m: f64,
    pub attitude_rad: f64,
    pub delta: V3,
    pub position_drift_m: f64,
    pub attitude_drift_rad: f64,
    /// The arm's grasp errors (cooperative runs; written only there).
    pub grasp: GraspErrors,
}

/// Relative grasp errors (cooperative runs): of one arm, or the largest over the arms; from the
/// actual and from the sensed POR poses. NaN when unknown.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GraspErrors {
    pub position_m: f64,
    pub attitude_rad: f64,
    pub sensed_position_m: f64,
    pub sensed_attitude_rad: f64,
}

impl GraspErrors {
    pub const NAN: Self = Self {
        position_m: f64::NAN,
        attitude_rad: f64::NAN,
        sensed_position_m: f64::NAN,
        sensed_attitude_rad: f64::NAN,
    };
}

#[derive(Serialize)]
struct PairMsg<'a> {
    arm: &'a str,
    position_m: f64,
    attitude_rad: f64,
    delta: V3,
    position_drift_m: f64,
    attitude_drift_rad: f64,
}

#[derive(Serialize)]
struct CooperativePairMsg<'a> {
    arm: &'a str,
    position_m: f64,
    attitude_rad: f64,
    delta: V3,
    position_drift_m: f64,
    attitude_drift_rad: f64,
    grasp_position_error_m: f64,
    grasp_attitude_error_rad: f64,
    sensed_grasp_position_error_m: f64,
    sensed_grasp_attitude_error_rad: f64,
}

pub(crate) struct Pairs<'a> {
    pub pairs: &'a [PairError],
    pub ids: &'a [String],
    /// Write each pair's grasp errors (`rst.CooperativePairError`).
    pub cooperative: bool,
}

impl Serialize for Pairs<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.pairs.len()))?;
        for p in self.pairs {
            let arm = self.ids.get(p.arm).map(String::as_str).unwrap_or("");
            if self.cooperative {
                seq.serialize_element(&CooperativePairMsg {
                    arm,
                    position_m: p.position_m,
                    attitude_rad: p.attitude_rad,
                    delta: p.delta,
                    position_drift_m: p.position_drift_m,
                    attitude_drift_rad: p.attitude_drift_rad,
                    grasp_position_error_m: p.grasp.position_m,
                    grasp_attitude_error_rad: p.grasp.attitude_rad,
                    sensed_grasp_position_error_m: p.grasp.sensed_position_m,
                    sensed_grasp_attitude_error_rad: p.grasp.sensed_attitude_rad,
                })?;
            } else {
                seq.serialize_element(&PairMsg {
                    arm,
                    position_m: p.position_m,
                    attitude_rad: p.attitude_rad,
                    delta: p.delta,
                    position_drift_m: p.position_drift_m,
                    attitude_drift_rad: p.attitude_drift_rad,
                })?;
            }
        }
        seq.end()
    }
}

/// `/coordination/error`: `rst.CoordinationError`, or with `grasp` (a cooperative run)
/// `rst.CooperativeCoordinationError`, which adds the grasp errors after the same fields.
pub(crate) struct CoordinationMsg<'a> {
    pub timestamp: Time,
    pub tick: u64,
    pub t_s: f64,
    pub reference_arm: &'a str,
    pub position_m: f64,
    pub attitude_rad: f64,
    pub position_rms_m: f64,
    pub attitude_rms_rad: f64,
    pub position_drift_m: f64,
    pub attitude_drift_rad: f64,
    pub pairs: Pairs<'a>,
    /// The grasp reference arm's id and the largest grasp errors (cooperative runs).
    pub grasp: Option<(&'a str, GraspErrors)>,
}

impl Serialize for CoordinationMsg<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let n = if self.grasp.is_some() { 16 } else { 11 };
        let mut st = s.serialize_struct("CoordinationMsg", n)?;
        st.serialize_field("timestamp", &self.timestamp)?;
        st.serialize_field("tick", &self.tick)?;
        st.serialize_field("t_s", &self.t_s)?;
        st.serialize_field("reference_arm", self.reference_arm)?;
        st.serialize_field("position_m", &self.position_m)?;
        st.serialize_field("attitude_rad", &self.attitude_rad)?;
        st.serialize_field("position_rms_m", &self.position_rms_m)?;
        st.serialize_field("attitude_rms_rad", &self.attitude_rms_rad)?;
        st.serialize_field("position_drift_m", &self.position_drift_m)?;
        st.serialize_field("attitude_drift_rad", &self.attitude_drift_rad)?;
        st.serialize_field("pairs", &self.pairs)?;
        if let Some((reference, g)) = &self.grasp {
            st.serialize_field("grasp_reference_arm", reference)?;
            st.serialize_field("grasp_position_error_m", &g.position_m)?;
            st.serialize_field("grasp_attitude_error_rad", &g.attitude_rad)?;
            st.serialize_field("sensed_grasp_position_error_m", &g.sensed_position_m)?;
            st.serialize_field("sensed_grasp_attitude_error_rad", &g.sensed_attitude_rad)?;
        }
        st.end()
    }
}

/// `/object/pose` (`rst.ObjectPose`).
#[derive(Serialize)]
pub(crate) struct ObjectPoseMsg<'a> {
    pub timestamp: Time,
    pub tick: u64,
    pub t_s: f64,
    pub frame_id: &'a str,
    pub valid: bool,
    pub position: V3,
    pub orientation: Q4,
    pub rpy_rad: Rpy,
    pub sensed_valid: bool,
    pub sensed_position: V3,
    pub sensed_orientation: Q4,
    pub sensed_rpy_rad: Rpy,
    pub has_command: bool,
    pub commanded_velocity: V3,
    pub commanded_angular_velocity: V3,
    pub status: &'a str,
    pub status_code: i32,
    pub has_goal: bool,
    pub goal_index: u32,
    pub goal: GoalMsg,
    pub position_error_m: f64,
    pub angle_error_rad: f64,
    pub actual_position_error_m: f64,
    pub actual_angle_error_rad: f64,
}

/// A transform of `/tf`, by frame-name reference.
#[derive(Serialize)]
pub(crate) struct FrameTransformMsg<'a> {
    pub timestamp: Time,
    pub parent_frame_id: &'a str,
    pub child_frame_id: &'a str,
    pub translation: V3,
    pub rotation: Q4,
}

impl<'a> FrameTransformMsg<'a> {
    pub fn new(
        timestamp: Time,
        parent: &'a str,
        child: &'a str,
        parent_from_child: &Isometry3<f64>,
    ) -> Self {
        Self {
            timestamp,
            parent_frame_id: parent,
            child_frame_id: child,
            translation: parent_from_child.translation.vector.into(),
            rotation: (&parent_from_child.rotation).into(),
        }
    }
}

#[derive(Serialize)]
pub(crate) struct LogMsg<'a> {
    pub timestamp: Time,
    pub level: u8,
    pub message: &'a str,
    pub name: &'a str,
    pub file: &'a str,
    pub line: u32,
}

// protobuf: the same messages in the wire format of `crate::proto`'s definitions
mod wire;

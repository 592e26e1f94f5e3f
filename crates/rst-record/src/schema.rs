//! Topic names, the JSON schemas of every channel the recorder writes, and the protobuf schemas
//! of the per-cycle channels.
//!
//! With [`crate::Encoding::Json`] (the default) every channel is JSON: custom messages with a full JSON
//! schema (`type: object` with `properties`, every property `required`), so Foxglove can plot
//! them; Foxglove's own messages (`foxglove.FrameTransforms`, `foxglove.SceneUpdate`,
//! `foxglove.Log`) with schema texts written here after Foxglove's published schema definitions
//! (the fields this recorder fills; Foxglove reads them by schema name). With
//! [`crate::Encoding::Protobuf`] the per-cycle channels (`rst.JointState`,
//! `rst.PorState`, `rst.ResolverDiagnostics`, `rst.ArmEvents`, `rst.CoordinationError`,
//! `foxglove.FrameTransforms`, and in cooperative runs `rst.CooperativeCoordinationError` and
//! `rst.ObjectPose`) are protobuf instead, with the same fields
//! ([`protobuf_schema`]); `/scene` and `/log` stay JSON.

use serde_json::Value;

mod foxglove;
mod json;
mod rst;

pub use foxglove::{frame_transforms_schema, log_schema, scene_update_schema};
pub use rst::{
    cooperative_coordination_schema, coordination_schema, events_schema, joint_state_schema,
    object_pose_schema, por_schema, resolver_schema,
};

/// Schema encoding of the JSON channels.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of the JSON channels.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of the protobuf channels (a serialized `FileDescriptorSet`).
pub const PROTOBUF_SCHEMA_ENCODING: &str = "protobuf";
/// Message encoding of the protobuf channels.
pub const PROTOBUF_MESSAGE_ENCODING: &str = "protobuf";

/// The protobuf schema of the per-cycle message `name` (one of the per-cycle [`names`]): a
/// serialized `google.protobuf.FileDescriptorSet` holding the file that defines it and
/// `google/protobuf/timestamp.proto`. `None` for the JSON-only messages (`/scene`, `/log`).
pub fn protobuf_schema(name: &str) -> Option<Vec<u8>> {
    matches!(
        name,
        names::JOINT_STATE
            | names::POR_STATE
            | names::RESOLVER
            | names::EVENTS
            | names::COORDINATION
            | names::COOPERATIVE_COORDINATION
            | names::OBJECT_POSE
            | names::FRAME_TRANSFORMS
    )
    .then(|| crate::proto::descriptor_set(name))
}

/// `foxglove.FrameTransforms` with every frame of every arm, each cycle.
pub const TF_TOPIC: &str = "/tf";
/// `foxglove.SceneUpdate` drawing the links, joints, POR and goal; re-sent periodically.
pub const SCENE_TOPIC: &str = "/scene";
/// Inter-arm POR error (runs with two or more arms).
pub const COORDINATION_TOPIC: &str = "/coordination/error";
/// The held object's pose and command (cooperative runs).
pub const OBJECT_POSE_TOPIC: &str = "/object/pose";
/// `/tf` frame of the held object (child of `world`; cooperative runs).
pub const OBJECT_FRAME: &str = "object";
/// `/tf` frame of the object's goal (child of `world`, while the object's command has a goal).
pub const OBJECT_GOAL_FRAME: &str = "object_goal";
/// `foxglove.Log`: one line per event (stop contact, rate limit, status change).
pub const LOG_TOPIC: &str = "/log";

/// `/<arm>/joint_state`: joint angles and rates, actual, sensed and commanded.
pub fn joint_state_topic(arm: &str) -> String {
    format!("/{arm}/joint_state")
}
/// `/<arm>/por`: POR pose and twist (actual and commanded), goal, errors, status.
pub fn por_topic(arm: &str) -> String {
    format!("/{arm}/por")
}
/// `/<arm>/resolver`: weights and resolver diagnostics with reason codes.
pub fn resolver_topic(arm: &str) -> String {
    format!("/{arm}/resolver")
}
/// `/<arm>/events`: written only on cycles where something happened.
pub fn events_topic(arm: &str) -> String {
    format!("/{arm}/events")
}

pub mod names;

/// Serialise a schema for a Schema record (compact, deterministic).
pub(crate) fn schema_bytes(schema: &Value) -> Vec<u8> {
    serde_json::to_vec(schema).expect("a serde_json::Value always serialises")
}

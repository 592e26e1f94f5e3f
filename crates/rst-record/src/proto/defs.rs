//! The message definitions: Foxglove's (after its published schemas) and rst's (the fields of
//! the JSON schemas in `schema.rs`, in the same order), from which `super::descriptor_set`
//! builds each channel's schema.

use super::Ty::{Bool, Double, Int32, Message, String as Str, Uint32, Uint64};
use super::{f, rep, MessageDef};

// Foxglove's messages, after the published schemas (foxglove/FrameTransforms.proto and the
// files it imports): same names, field numbers and types.

/// `foxglove.Vector3`.
pub(crate) const FOXGLOVE_VECTOR3: MessageDef = MessageDef {
    full_name: "foxglove.Vector3",
    fields: &[f("x", 1, Double), f("y", 2, Double), f("z", 3, Double)],
};
/// `foxglove.Quaternion`.
pub(crate) const FOXGLOVE_QUATERNION: MessageDef = MessageDef {
    full_name: "foxglove.Quaternion",
    fields: &[
        f("x", 1, Double),
        f("y", 2, Double),
        f("z", 3, Double),
        f("w", 4, Double),
    ],
};
/// `foxglove.FrameTransform`.
pub(crate) const FOXGLOVE_FRAME_TRANSFORM: MessageDef = MessageDef {
    full_name: "foxglove.FrameTransform",
    fields: &[
        f("timestamp", 1, Message("google.protobuf.Timestamp")),
        f("parent_frame_id", 2, Str),
        f("child_frame_id", 3, Str),
        f("translation", 4, Message("foxglove.Vector3")),
        f("rotation", 5, Message("foxglove.Quaternion")),
    ],
};
/// `foxglove.FrameTransforms`.
pub(crate) const FOXGLOVE_FRAME_TRANSFORMS: MessageDef = MessageDef {
    full_name: "foxglove.FrameTransforms",
    fields: &[rep("transforms", 1, Message("foxglove.FrameTransform"))],
};

// rst's messages: the fields of the JSON schemas in `schema.rs`, in the same order.

/// `rst.Vector3` `{x, y, z}`.
pub(crate) const RST_VECTOR3: MessageDef = MessageDef {
    full_name: "rst.Vector3",
    fields: &[f("x", 1, Double), f("y", 2, Double), f("z", 3, Double)],
};
/// `rst.Quaternion` `{x, y, z, w}`.
pub(crate) const RST_QUATERNION: MessageDef = MessageDef {
    full_name: "rst.Quaternion",
    fields: &[
        f("x", 1, Double),
        f("y", 2, Double),
        f("z", 3, Double),
        f("w", 4, Double),
    ],
};
/// `rst.Rpy` `{roll, pitch, yaw}`.
pub(crate) const RST_RPY: MessageDef = MessageDef {
    full_name: "rst.Rpy",
    fields: &[
        f("roll", 1, Double),
        f("pitch", 2, Double),
        f("yaw", 3, Double),
    ],
};
/// `rst.Goal`: the goal pose in world.
pub(crate) const RST_GOAL: MessageDef = MessageDef {
    full_name: "rst.Goal",
    fields: &[
        f("position", 1, Message("rst.Vector3")),
        f("orientation", 2, Message("rst.Quaternion")),
        f("rpy_rad", 3, Message("rst.Rpy")),
    ],
};
/// `rst.JointState`.
pub(crate) const RST_JOINT_STATE: MessageDef = MessageDef {
    full_name: "rst.JointState",
    fields: &[
        f("timestamp", 1, Message("google.protobuf.Timestamp")),
        f("tick", 2, Uint64),
        f("t_s", 3, Double),
        rep("position", 4, Double),
        rep("velocity", 5, Double),
        rep("commanded_velocity", 6, Double),
        rep("sensed_position", 7, Double),
        rep("sensed_velocity", 8, Double),
        rep("flags", 9, Uint32),
        rep("at_stop", 10, Bool),
        rep("rate_limited", 11, Bool),
    ],
};
/// `rst.PorState`.
pub(crate) const RST_POR_STATE: MessageDef = MessageDef {
    full_name: "rst.PorState",
    fields: &[
        f("timestamp", 1, Message("google.protobuf.Timestamp")),
        f("tick", 2, Uint64),
        f("t_s", 3, Double),
        f("frame_id", 4, Str),
        f("valid", 5, Bool),
        f("position", 6, Message("rst.Vector3")),
        f("orientation", 7, Message("rst.Quaternion")),
        f("rpy_rad", 8, Message("rst.Rpy")),
        f("velocity", 9, Message("rst.Vector3")),
        f("angular_velocity", 10, Message("rst.Vector3")),
        f("speed_m_s", 11, Double),
        f("angular_speed_rad_s", 12, Double),
        f("commanded_velocity", 13, Message("rst.Vector3")),
        f("commanded_angular_velocity", 14, Message("rst.Vector3")),
        rep("mask", 15, Bool),
        f("status", 16, Str),
        f("status_code", 17, Uint32),
        f("has_goal", 18, Bool),
        f("goal_index", 19, Uint32),
        f("goal", 20, Message("rst.Goal")),
        f("position_error_m", 21, Double),
        f("angle_error_rad", 22, Double),
        f("actual_position_error_m", 23, Double),
        f("actual_angle_error_rad", 24, Double),
    ],
};
/// `rst.ResolverDiagnostics`.
pub(crate) const RST_RESOLVER: MessageDef = MessageDef {
    full_name: "rst.ResolverDiagnostics",
    fields: &[
        f("timestamp", 1, Message("google.protobuf.Timestamp")),
        f("tick", 2, Uint64),
        f("t_s", 3, Double),
        rep("weights", 4, Double),
        f("sigma_min", 5, Double),
        f("condition", 6, Double),
        f("manipulability", 7, Double),
        f("residual", 8, Double),
        f("rate_scale", 9, Double),
        f("damping", 10, Double),
        rep("at_stop", 11, Bool),
        f("reasons", 12, Uint32),
        rep("reason_names", 13, Str),
    ],
};
/// `rst.ArmEvent`: one event of `rst.ArmEvents`.
pub(crate) const RST_ARM_EVENT: MessageDef = MessageDef {
    full_name: "rst.ArmEvent",
    fields: &[
        f("kind", 1, Str),
        f("joint", 2, Int32),
        f("joint_name", 3, Str),
        f("detail", 4, Str),
        f("value", 5, Double),
    ],
};
/// `rst.ArmEvents`.
pub(crate) const RST_ARM_EVENTS: MessageDef = MessageDef {
    full_name: "rst.ArmEvents",
    fields: &[
        f("timestamp", 1, Message("google.protobuf.Timestamp")),
        f("tick", 2, Uint64),
        f("t_s", 3, Double),
        rep("events", 4, Message("rst.ArmEvent")),
    ],
};
/// `rst.PairError`: one arm against the reference arm.
pub(crate) const RST_PAIR_ERROR: MessageDef = MessageDef {
    full_name: "rst.PairError",
    fields: &[
        f("arm", 1, Str),
        f("position_m", 2, Double),
        f("attitude_rad", 3, Double),
        f("delta", 4, Message("rst.Vector3")),
        f("position_drift_m", 5, Double),
        f("attitude_drift_rad", 6, Double),
    ],
};
/// `rst.CoordinationError`.
pub(crate) const RST_COORDINATION: MessageDef = MessageDef {
    full_name: "rst.CoordinationError",
    fields: &[
        f("timestamp", 1, Message("google.protobuf.Timestamp")),
        f("tick", 2, Uint64),
        f("t_s", 3, Double),
        f("reference_arm", 4, Str),
        f("position_m", 5, Double),
        f("attitude_rad", 6, Double),
        f("position_rms_m", 7, Double),
        f("attitude_rms_rad", 8, Double),
        f("position_drift_m", 9, Double),
        f("attitude_drift_rad", 10, Double),
        rep("pairs", 11, Message("rst.PairError")),
    ],
};

// The messages of cooperative runs: in a file of their own (importing rst/messages.proto for
// the vectors, quaternions and goals), so that the schemas of the other runs, which hold the
// whole of rst/messages.proto, stay byte for byte what they were.

/// `rst.CooperativePairError`: `rst.PairError` and the grasp errors of the pair's arm.
pub(crate) const RST_COOPERATIVE_PAIR_ERROR: MessageDef = MessageDef {
    full_name: "rst.CooperativePairError",
    fields: &[
        f("arm", 1, Str),
        f("position_m", 2, Double),
        f("attitude_rad", 3, Double),
        f("delta", 4, Message("rst.Vector3")),
        f("position_drift_m", 5, Double),
        f("attitude_drift_rad", 6, Double),
        f("grasp_position_error_m", 7, Double),
        f("grasp_attitude_error_rad", 8, Double),
        f("sensed_grasp_position_error_m", 9, Double),
        f("sensed_grasp_attitude_error_rad", 10, Double),
    ],
};
/// `rst.CooperativeCoordinationError`: `rst.CoordinationError` and the grasp errors.
pub(crate) const RST_COOPERATIVE_COORDINATION: MessageDef = MessageDef {
    full_name: "rst.CooperativeCoordinationError",
    fields: &[
        f("timestamp", 1, Message("google.protobuf.Timestamp")),
        f("tick", 2, Uint64),
        f("t_s", 3, Double),
        f("reference_arm", 4, Str),
        f("position_m", 5, Double),
        f("attitude_rad", 6, Double),
        f("position_rms_m", 7, Double),
        f("attitude_rms_rad", 8, Double),
        f("position_drift_m", 9, Double),
        f("attitude_drift_rad", 10, Double),
        rep("pairs", 11, Message("rst.CooperativePairError")),
        f("grasp_reference_arm", 12, Str),
        f("grasp_position_error_m", 13, Double),
        f("grasp_attitude_error_rad", 14, Double),
        f("sensed_grasp_position_error_m", 15, Double),
        f("sensed_grasp_attitude_error_rad", 16, Double),
    ],
};
/// `rst.ObjectPose`: the held object's pose, actual and sensed, and its command.
pub(crate) const RST_OBJECT_POSE: MessageDef = MessageDef {
    full_name: "rst.ObjectPose",
    fields: &[
        f("timestamp", 1, Message("google.protobuf.Timestamp")),
        f("tick", 2, Uint64),
        f("t_s", 3, Double),
        f("frame_id", 4, Str),
        f("valid", 5, Bool),
        f("position", 6, Message("rst.Vector3")),
        f("orientation", 7, Message("rst.Quaternion")),
        f("rpy_rad", 8, Message("rst.Rpy")),
        f("sensed_valid", 9, Bool),
        f("sensed_position", 10, Message("rst.Vector3")),
        f("sensed_orientation", 11, Message("rst.Quaternion")),
        f("sensed_rpy_rad", 12, Message("rst.Rpy")),
        f("has_command", 13, Bool),
        f("commanded_velocity", 14, Message("rst.Vector3")),
        f("commanded_angular_velocity", 15, Message("rst.Vector3")),
        f("status", 16, Str),
        f("status_code", 17, Int32),
        f("has_goal", 18, Bool),
        f("goal_index", 19, Uint32),
        f("goal", 20, Message("rst.Goal")),
        f("position_error_m", 21, Double),
        f("angle_error_rad", 22, Double),
        f("actual_position_error_m", 23, Double),
        f("actual_angle_error_rad", 24, Double),
    ],
};

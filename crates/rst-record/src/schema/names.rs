//! Schema names of the messages the recorder writes.

/// Schema of `/<arm>/joint_state`.
pub const JOINT_STATE: &str = "rst.JointState";
/// Schema of `/<arm>/por`.
pub const POR_STATE: &str = "rst.PorState";
/// Schema of `/<arm>/resolver`.
pub const RESOLVER: &str = "rst.ResolverDiagnostics";
/// Schema of `/<arm>/events`.
pub const EVENTS: &str = "rst.ArmEvents";
/// Schema of `/coordination/error`.
pub const COORDINATION: &str = "rst.CoordinationError";
/// Schema of `/coordination/error` in a cooperative run (the fields of [`COORDINATION`] and the
/// grasp errors).
pub const COOPERATIVE_COORDINATION: &str = "rst.CooperativeCoordinationError";
/// Schema of `/object/pose` (cooperative runs).
pub const OBJECT_POSE: &str = "rst.ObjectPose";
/// Foxglove's transform list.
pub const FRAME_TRANSFORMS: &str = "foxglove.FrameTransforms";
/// Foxglove's scene update.
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";
/// Foxglove's log line.
pub const LOG: &str = "foxglove.Log";

//! The one error type of the crate.

/// Why recording, reading or recovering failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The output (or input) failed: disk full, read-only directory, a writer that gave up.
    #[error("i/o error on `{path}`: {source}")]
    Io {
        /// File concerned, or `<writer>` for a caller-supplied stream.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP layer failed (usually an i/o error underneath, or a damaged input file).
    #[error("mcap: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A message could not be serialised or a payload could not be parsed as JSON.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// A protobuf payload or schema could not be decoded.
    #[error("topic `{topic}` (schema `{schema}`): protobuf: {reason}")]
    Protobuf {
        /// Topic of the message.
        topic: String,
        /// Schema name.
        schema: String,
        /// What is wrong.
        reason: String,
    },
    /// The recorder setup is invalid (named field and reason).
    #[error("recorder setup: field `{field}`: {reason}")]
    InvalidSetup {
        /// Field of [`crate::RecorderSetup`] or [`crate::RecorderOptions`], e.g. `arms[1].id`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// `record` was given a different number of arms than the setup declares.
    #[error("cycle has {got} arm records, the setup declares {expected}")]
    ArmCount {
        /// Arms in the setup.
        expected: usize,
        /// Arm records given.
        got: usize,
    },
    /// A vector of an arm's cycle record does not have the arm's number of joints.
    #[error("arm `{arm}`: `{field}` has {got} entries, the model has {expected} joints")]
    DofMismatch {
        /// Arm id.
        arm: String,
        /// Field of `ArmCycle`, e.g. `joint_command.qd`.
        field: &'static str,
        /// Joints of the model.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// Ticks must be recorded in strictly increasing order.
    #[error("tick {got} recorded after tick {previous}: ticks must increase")]
    TickOrder {
        /// Last recorded tick index.
        previous: u64,
        /// Tick index given.
        got: u64,
    },
    /// The tick's period differs from the setup's rate.
    #[error("tick {tick} has dt_s = {dt_s} s, the setup's rate gives {expected_s} s")]
    TickPeriod {
        /// Tick index.
        tick: u64,
        /// Period carried by the tick \[s\].
        dt_s: f64,
        /// Period from the setup's `rate_hz` \[s\].
        expected_s: f64,
    },
    /// `record_with_object` was given an object command, but the setup has no cooperation.
    #[error("tick {tick}: an object command was given, but the recorder setup has no cooperation")]
    ObjectWithoutCooperation {
        /// Tick index.
        tick: u64,
    },
    /// A custom topic was given an id this recorder did not hand out, or a name already used.
    #[error("topic `{topic}`: {reason}")]
    Topic {
        /// Topic name or id.
        topic: String,
        /// What is wrong.
        reason: String,
    },
    /// The file has no MCAP structure that can be read or recovered.
    #[error("`{path}` is not a readable MCAP file: {reason}")]
    NotMcap {
        /// File concerned.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

impl RecordError {
    pub(crate) fn io(path: impl Into<String>, source: std::io::Error) -> Self {
        RecordError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn setup(field: impl Into<String>, reason: impl Into<String>) -> Self {
        RecordError::InvalidSetup {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod arm;
mod cooperation;
mod coordination;
mod decode;
mod error;
mod events;
mod metadata;
mod msg;
mod proto;
pub mod read;
mod recorder;
pub mod recover;
mod scene;
pub mod schema;
mod setup;
pub mod testing;
mod tf;
mod writer;

#[cfg(test)]
mod encoding_tests;

pub use error::RecordError;
pub use events::ArmEventCounts;
pub use metadata::{metadata_names, PROFILE};
pub use read::{read_messages, topic_counts, RecordedMessage};
pub use recorder::{Finished, McapRecorder, RecordReport, SimTime, TopicId};
pub use recover::{recover, recover_file, RecoverReport};
/// The arms of a [`RecorderSetup`] (rst-kinematics' type, re-exported for convenience).
pub use rst_kinematics::PlacedArm;
pub use setup::{Compression, CooperationSetup, Encoding, RecorderOptions, RecorderSetup};

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod coordinator;
mod joint;
pub mod space;
mod stacked;
#[cfg(feature = "testing")]
pub mod testing;

pub use coordinator::{
    grasp_error, Cooperative, CoordinatedArm, GraspError, Params, MAX_GAIN_TIMES_PERIOD,
};
pub use joint::{CooperativeJoint, JointParams, CONDITION_WARNING, MAX_ARMS, RESIDUAL_TOLERANCE};
pub use space::CooperativeSpace;

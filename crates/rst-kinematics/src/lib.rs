#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod analysis;
mod error;
mod fk;
pub mod model;
mod placed;
pub mod pose;
mod stage;

pub use analysis::{JacobianSvd, RANK_RTOL};
pub use error::KinematicsError;
pub use fk::{fk_calls_on_this_thread, forward_kinematics, jacobian, Kinematics};
pub use model::{ArmModel, ArmSpec, Geometry, Joint, PlantDefaults};
pub use placed::PlacedArm;
pub use pose::{from_rpy, pose_error, rotation_vector, rpy};
pub use stage::KinematicsStage;

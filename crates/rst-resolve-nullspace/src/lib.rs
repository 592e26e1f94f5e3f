#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod nullspace;
mod params;

pub use nullspace::{project, Nullspace};
pub use params::{CenterWeights, Params};

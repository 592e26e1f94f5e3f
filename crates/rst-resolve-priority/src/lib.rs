#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod params;
mod priority;

pub use params::{Params, PriorityTask};
pub use priority::TaskPriority;

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod mintravel;
mod params;

pub use mintravel::MinTravel;
pub use params::Params;

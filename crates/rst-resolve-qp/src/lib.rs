#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod params;
#[cfg(feature = "solver")]
pub mod qp;
#[cfg(feature = "solver")]
mod resolver;

pub use params::Params;
#[cfg(feature = "solver")]
pub use qp::{BoundedProblem, BoundedSolution};
#[cfg(feature = "solver")]
pub use resolver::Qp;

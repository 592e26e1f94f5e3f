#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod chol6;
pub mod eigen6;
pub mod params;
pub mod shared;
pub mod solver;
pub mod weighting;
mod whitney;

pub use params::{Params, Weighting};
pub use solver::{Damping, SolveReport, WeightedSolver};
pub use whitney::Whitney;

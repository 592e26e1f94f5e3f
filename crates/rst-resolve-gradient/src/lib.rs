#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod criteria;
mod gradient;
mod params;

pub use criteria::{
    manipulability, manipulability_gradient, stops_cost, stops_gradient, CONTINUOUS_RANGE_RAD,
};
pub use gradient::{GradientProjection, STEP_RATE_FRACTION};
pub use params::{Criterion, Params, Term};

//! What to evaluate: axes, grids, parameter distributions and the counter-based random numbers
//! shared by CPU and GPU.

pub mod axis;
pub mod dist;
pub mod pulse_spec;
pub mod rng;
pub mod space;

pub use axis::Axis;
pub use dist::{Bound, Dist};

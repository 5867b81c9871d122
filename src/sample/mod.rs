//! What to evaluate: axes, grids and parameter specs.

pub mod axis;

pub use axis::Axis;

//! What the numbers mean: the optimum ridge, the critical impedance ratio, the WOB sweet spot
//! and Monte Carlo statistics.

pub mod ridge;
pub mod sobol;
pub mod stats;
pub mod sweetspot;

pub use ridge::{lambda_critical, ridge, RidgeRow};
pub mod claims;
pub use sweetspot::{sweet_spot, SweetSpot};

//! What the numbers mean: the optimum ridge and the critical impedance ratio.

pub mod ridge;

pub use ridge::{lambda_critical, ridge, RidgeRow};
pub mod claims;

//! What the numbers mean: the optimum ridge and the critical impedance ratio; identification of
//! the interface from measured waves.

pub mod eq16;
pub mod identify;
pub mod record;
pub mod ridge;
pub mod synth;

pub use ridge::{lambda_critical, ridge, RidgeRow};

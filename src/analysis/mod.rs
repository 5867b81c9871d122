//! What the numbers mean: the optimum ridge, the critical impedance ratio, the WOB sweet spot,
//! Monte Carlo statistics, and identification of the interface from measured waves.

pub mod calibrate;
pub mod denoise;
pub mod eiv;
pub mod eq16;
pub mod identify;
pub mod lsq;
pub mod record;
pub mod report;
pub mod ridge;
pub mod sobol;
pub mod stats;
pub mod sweetspot;
pub mod synth;

pub use ridge::{lambda_critical, ridge, RidgeRow};
pub mod claims;
pub use sweetspot::{sweet_spot, SweetSpot};

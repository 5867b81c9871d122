//! Numerical building blocks below every layer (they import nothing of the crate): the lane
//! maths of the vectorised kernels and the exact, mergeable reducers of Monte Carlo.

pub mod extremes;
pub mod lane;
pub mod reduce;
pub mod student;

//! The Monte Carlo reducers, where analysis reads them: they live in the leaf
//! `numeric::reduce`, which the engine's kernels use too.

pub use crate::numeric::reduce::*;

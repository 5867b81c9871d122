//! Ranges of a grid's values, where render reads them: they live in the leaf
//! `numeric::extremes`, which the engine's colour scale uses too.

pub use crate::numeric::extremes::*;

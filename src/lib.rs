//! sweetspot: stress-wave energy transfer in percussive drilling (docs/model.md), evaluated over
//! millions of cases on the CPU (rayon) or a GPU (wgpu).

// First: the print macros (outln!, errln!) are used by every module below.
#[macro_use]
pub mod process;

pub mod analysis;
pub mod cli;
pub mod config;
pub mod engine;
pub mod error;
pub mod explore;
pub mod figures;
pub mod inputs;
pub mod model;
pub mod numeric;
pub mod render;
pub mod sample;

pub use cli::error::{Error, Result};
pub use error::InputError;

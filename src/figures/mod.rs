//! Figure scenes built from results passed in as data: the cli commands compute, then call
//! these to draw (render draws the scenes).

pub mod calibrate;
pub mod curve;
pub mod identify;
pub mod map;
pub mod mc;
pub mod paper;
pub mod sobol;
pub mod wob;

/// The text with its first letter in upper case (a title from a label).
pub fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

/// What drawing a figure that computes its own data can fail on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Input(#[from] crate::InputError),
    #[error(transparent)]
    Engine(#[from] crate::engine::EngineError),
    #[error(transparent)]
    Output(#[from] crate::render::output::OutputError),
}

pub type Result<T> = std::result::Result<T, Error>;

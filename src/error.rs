//! The errors main reports: each area has its own type; this one says which exit code.

use thiserror::Error;

/// A value the user gave that cannot be used: the flag (or key) and the value are named.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{flag} {value}: {reason}")]
pub struct InputError {
    pub flag: String,
    pub value: String,
    pub reason: String,
}

impl InputError {
    pub fn new(flag: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> Self {
        InputError {
            flag: flag.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Everything a command can fail with.
#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Engine(#[from] crate::engine::EngineError),
    #[error(transparent)]
    Output(#[from] crate::render::output::OutputError),
}

impl Error {
    /// 2 for bad input, 1 for a failure at run time (DESIGN.md).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Engine(e) if e.is_input() => 2,
            Error::Output(e) if e.is_input() => 2,
            _ => 1,
        }
    }

    /// A write to a closed stdout (`| head`), which ends a command quietly.
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, Error::Output(e) if e.is_broken_pipe())
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

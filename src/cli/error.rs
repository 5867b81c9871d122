//! What a command can fail with, and the exit code main gives it: bad input (`InputError`,
//! the leaf `crate::error`), the engine's errors and the writers' errors.

use thiserror::Error;

use crate::error::InputError;

/// Everything a command can fail with.
#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error(transparent)]
    Engine(#[from] crate::engine::EngineError),
    #[error(transparent)]
    Output(#[from] crate::render::output::OutputError),
    /// A question the data cannot answer (a fit whose parameters are not identifiable): the
    /// report is printed, the answer withheld (exit code 1).
    #[error("{0}")]
    Unanswered(String),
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

/// A figure's error is the command's, variant for variant (the same exit codes).
impl From<crate::figures::Error> for Error {
    fn from(e: crate::figures::Error) -> Error {
        match e {
            crate::figures::Error::Input(e) => Error::Input(e),
            crate::figures::Error::Engine(e) => Error::Engine(e),
            crate::figures::Error::Output(e) => Error::Output(e),
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

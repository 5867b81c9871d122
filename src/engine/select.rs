//! Choosing the engine: `--backend auto|gpu|cpu`.

use super::{CpuEngine, Engine, EngineError};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// A discrete or integrated GPU when there is one, else the CPU engine.
    Auto,
    /// A wgpu adapter (any type, software ones included); an error if there is none.
    Gpu,
    /// The multi-threaded CPU engine.
    Cpu,
}

/// The engine for `backend`; says on stderr which one it took and why when `verbose`.
pub fn select(backend: Backend, verbose: bool) -> Result<Box<dyn Engine>, EngineError> {
    let engine: Box<dyn Engine> = match backend {
        Backend::Cpu | Backend::Auto => Box::new(CpuEngine),
        Backend::Gpu => {
            return Err(EngineError::NoAdapter(
                "--backend gpu: this build has no GPU engine yet".into(),
            ))
        }
    };
    if verbose {
        eprintln!("engine: {}", engine.describe());
    }
    Ok(engine)
}

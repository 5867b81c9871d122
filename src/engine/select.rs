//! Choosing the engine: `--backend auto|gpu|cpu` and `--adapter SUBSTRING`.
//!
//! - `cpu`: the CPU engine.
//! - `gpu`: the best wgpu adapter of any type (discrete, integrated, virtual, software);
//!   none is an error (exit 1) that says how to get one.
//! - `auto`: a discrete or integrated GPU when there is one, otherwise the CPU engine (a
//!   software adapter is slower than the CPU engine, so it is only taken when asked for).
//! - `--adapter S`, or wgpu's `WGPU_ADAPTER_NAME` when no flag is given, keeps the adapters
//!   whose name contains S (case-insensitive) and asks for one of them whatever its type;
//!   no match is an error. wgpu's `WGPU_BACKEND` picks the backends searched.

use super::gpu::{context, GpuEngine, GpuOptions};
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

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
        }
    }
}

/// The engine for `backend`; says on stderr which one it took and why when `verbose`.
pub fn select(backend: Backend, verbose: bool) -> Result<Box<dyn Engine>, EngineError> {
    select_with(backend, None, verbose)
}

/// Where an adapter-name filter came from, for messages.
fn name_filter(adapter: Option<&str>) -> Option<(&'static str, String)> {
    match adapter {
        Some(a) => Some(("--adapter", a.to_string())),
        None => std::env::var("WGPU_ADAPTER_NAME")
            .ok()
            .filter(|s| !s.is_empty())
            .map(|s| ("WGPU_ADAPTER_NAME", s)),
    }
}

/// The best adapter of any type whose name contains `adapter` (or WGPU_ADAPTER_NAME), as a
/// GPU engine, and why it was taken; an error that says how to get one when there is none.
pub fn open_gpu(adapter: Option<&str>) -> Result<(GpuEngine, String), EngineError> {
    context::check_backend_env()?;
    let mut found = context::adapters(false);
    context::sort(&mut found);
    let listed: Vec<String> = found
        .iter()
        .map(|a| context::label(&a.get_info()))
        .collect();
    match name_filter(adapter) {
        Some((source, name)) => {
            let candidates = context::matching(found, &name);
            let Some(a) = candidates.first() else {
                return Err(EngineError::NoAdapter(format!(
                    "{source} {name}: no adapter's name contains it (found: {}); \
                     `sweetspot adapters` lists them",
                    if listed.is_empty() {
                        format!("none; {}", context::DRIVER_HINT)
                    } else {
                        listed.join("; ")
                    }
                )));
            };
            Ok((
                GpuEngine::new(a, GpuOptions::default())?,
                format!("{source} {name}"),
            ))
        }
        None => {
            let Some(a) = found.first() else {
                return Err(EngineError::NoAdapter(format!(
                    "--backend gpu: wgpu found no adapter; {}",
                    context::DRIVER_HINT
                )));
            };
            Ok((
                GpuEngine::new(a, GpuOptions::default())?,
                "the best adapter found".into(),
            ))
        }
    }
}

/// The engine for `backend` on the adapter whose name contains `adapter`, if given.
pub fn select_with(
    backend: Backend,
    adapter: Option<&str>,
    verbose: bool,
) -> Result<Box<dyn Engine>, EngineError> {
    select_for(backend, adapter, None, verbose)
}

/// As `select_with`, for a job of `closed_form_cases` closed-form cases when known: `auto`
/// takes the CPU engine without looking for a GPU when the job is so small that the CPU
/// finishes it before a GPU would be ready (`SMALL_JOB_CASES_PER_THREAD`).
pub fn select_for(
    backend: Backend,
    adapter: Option<&str>,
    closed_form_cases: Option<u64>,
    verbose: bool,
) -> Result<Box<dyn Engine>, EngineError> {
    let say = |engine: &dyn Engine, why: &str| {
        if verbose {
            errln!("engine: {} ({why})", engine.describe());
        }
    };
    if backend == Backend::Cpu {
        if adapter.is_some() && verbose {
            errln!("warning: --adapter is ignored with --backend cpu");
        }
        let e = CpuEngine;
        say(&e, "--backend cpu");
        return Ok(Box::new(e));
    }
    if name_filter(adapter).is_some() || backend == Backend::Gpu {
        let (e, why) = open_gpu(adapter)?;
        say(&e, &format!("--backend {}: {why}", backend.name()));
        return Ok(Box::new(e));
    }
    // auto, no name given: the CPU for a small job, else a real GPU or the CPU engine.
    let threads = rayon::current_num_threads() as u64;
    if let Some(cases) = closed_form_cases {
        if cases <= SMALL_JOB_CASES_PER_THREAD.saturating_mul(threads) {
            let e = CpuEngine;
            say(
                &e,
                &format!(
                    "--backend auto: {cases} cases is a small job, done on the CPU before a \
                     GPU could start; --backend gpu takes one"
                ),
            );
            return Ok(Box::new(e));
        }
    }
    context::check_backend_env()?;
    let mut found = context::adapters(false);
    context::sort(&mut found);
    let listed: Vec<String> = found
        .iter()
        .map(|a| context::label(&a.get_info()))
        .collect();
    let real = found
        .iter()
        .find(|a| context::is_real_gpu(a.get_info().device_type));
    let why = match real {
        Some(a) => match GpuEngine::new(a, GpuOptions::default()) {
            Ok(e) => {
                say(&e, "--backend auto: a discrete or integrated GPU");
                return Ok(Box::new(e));
            }
            Err(err) => format!(
                "--backend auto: {} could not be opened ({err})",
                context::label(&a.get_info())
            ),
        },
        None if listed.is_empty() => "--backend auto: no GPU adapter".to_string(),
        None => format!(
            "--backend auto: no discrete or integrated GPU; {} is slower than the CPU \
             engine (--backend gpu takes it)",
            listed.join(", ")
        ),
    };
    let e = CpuEngine;
    say(&e, &why);
    Ok(Box::new(e))
}

/// Closed-form cases per CPU thread that `auto` runs on the CPU without looking for a GPU:
/// at a conservative 50 million cases/s per thread that is 50 ms, less than opening a GPU
/// device (instance, adapter, device, pipelines: 0.1 s or more) and reading back the result.
pub const SMALL_JOB_CASES_PER_THREAD: u64 = 2_500_000;

/// The backend for work that only the CPU engine has a kernel for (the time-stepped solver,
/// Monte Carlo): `auto` takes the CPU and says so on stderr when `verbose`; an explicit
/// choice is kept, so `--backend gpu` gets the GPU engine's error.
pub fn cpu_only_work(backend: Backend, what: &str, verbose: bool) -> Backend {
    if backend == Backend::Auto {
        if verbose {
            errln!("{what} has no GPU kernel yet; --backend auto takes the CPU engine");
        }
        return Backend::Cpu;
    }
    backend
}

//! Batch evaluation: one `Engine` interface, a CPU implementation (rayon) and a GPU one (wgpu).
//!
//! A batch is a set of cases (a grid given by its axes, generated where it is evaluated, or a
//! list) and the quantity wanted; the engine returns one f32 per case, in batch order.
//! Every GPU kernel (shaders/x.wgsl) has a CPU twin of the same name in `cpu`.

pub mod batch;
pub mod cpu;
pub mod gpu;
pub mod heatmap;
pub mod lanes;
pub mod maximise;
pub mod mc;
pub mod mc_block;
pub mod misfit;
pub mod options;
pub mod select;
pub mod shard;
pub mod sobol;
pub mod tile;
pub mod transient_lanes;

pub use batch::{Batch, Bit, CasePoint, Cases, Grid, Model, Quantity, SolverChoice};
pub use cpu::CpuEngine;
pub use gpu::GpuEngine;
pub use mc::{McJob, McSummary};
pub use misfit::{MisfitJob, MisfitMap};
pub use options::ModelOptions;
pub use select::{select, select_with, Backend};

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

use thiserror::Error;

#[derive(Debug, Error)]
pub enum EngineError {
    /// The request cannot be met with the memory there is (input error: exit code 2).
    #[error("{what} needs about {needed} but only {available} is available")]
    TooLarge {
        what: String,
        needed: Bytes,
        available: Bytes,
    },
    /// An environment variable the engine reads holds a value it cannot use (input error).
    #[error("{0}")]
    BadEnv(String),
    /// `--backend gpu` (or `--adapter`) and no usable adapter.
    #[error("{0}")]
    NoAdapter(String),
    /// The engine has no kernel for this work.
    #[error("{0}")]
    Unsupported(String),
    /// The device failed: validation, out of memory, loss, a map that never completed.
    #[error("GPU: {0}")]
    Device(String),
    /// The caller's cancel flag was set while the work ran (the Python binding's Ctrl-C).
    #[error("cancelled")]
    Cancelled,
}

impl EngineError {
    pub fn is_input(&self) -> bool {
        matches!(self, EngineError::TooLarge { .. } | EngineError::BadEnv(_))
    }
}

/// A byte count that prints in binary units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Bytes(pub u64);

impl std::fmt::Display for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let b = self.0 as f64;
        let (v, u) = if b >= 1024f64.powi(3) {
            (b / 1024f64.powi(3), "GiB")
        } else if b >= 1024f64.powi(2) {
            (b / 1024f64.powi(2), "MiB")
        } else if b >= 1024.0 {
            (b / 1024.0, "KiB")
        } else {
            return write!(f, "{} B", self.0);
        };
        write!(f, "{v:.1} {u}")
    }
}

/// What an evaluation counts as it goes (`Engine::evaluate_counted`).
#[derive(Debug, Default)]
pub struct Counts {
    /// Cases evaluated so far.
    pub done: AtomicUsize,
    /// Multiple reflections stopped at the cost bound or the sampling-defect bound before the
    /// stop rule held (`model::reflections::StopReason::Cap`, `Defect`).
    pub capped: AtomicUsize,
    /// Multiple reflections whose step control ended above the accuracy asked (the levels
    /// stalled or ran out, docs/model.md §8).
    pub short: AtomicUsize,
    /// The largest `accuracy` of those runs (f64 bits; 0 when none has one).
    worst: AtomicU64,
}

impl Counts {
    /// Notes one run's `accuracy` against the accuracy asked `rel` (NaN counts as infinite).
    pub fn note_accuracy(&self, accuracy: f64, rel: f64) {
        let a = if accuracy.is_nan() {
            f64::INFINITY
        } else {
            accuracy.max(0.0)
        };
        if a > rel {
            self.short.fetch_add(1, Ordering::Relaxed);
        }
        // Non-negative floats order as their bits.
        self.worst.fetch_max(a.to_bits(), Ordering::Relaxed);
    }

    /// The largest accuracy noted (0 when none).
    pub fn worst_accuracy(&self) -> f64 {
        f64::from_bits(self.worst.load(Ordering::Relaxed))
    }
}

/// Evaluates batches of cases.
pub trait Engine: Send + Sync {
    /// Which kind of engine this is.
    fn backend(&self) -> Backend;
    /// One line for stderr and run metadata: the engine and its device.
    fn describe(&self) -> String;
    /// The batch's quantity for every case, in batch order (grid: kappa fastest).
    fn evaluate(&self, batch: &Batch) -> Result<Vec<f32>, EngineError>;
    /// As `evaluate`, stopping early with `EngineError::Cancelled` once `cancel` is set (the
    /// CPU engine looks at it between rows and chunks; the default, and the GPU engine, only
    /// after the whole batch).
    fn evaluate_until(&self, batch: &Batch, cancel: &AtomicBool) -> Result<Vec<f32>, EngineError> {
        let values = self.evaluate(batch)?;
        cancelled(cancel)?;
        Ok(values)
    }
    /// As `evaluate_until`, keeping `counts` as it goes: the cases evaluated (for a progress
    /// bar: the CPU engine adds each chunk of the time-stepped solver as it ends; the default,
    /// and the GPU engine, the whole batch at the end) and what the runs of multiple
    /// reflections reached.
    fn evaluate_counted(
        &self,
        batch: &Batch,
        cancel: &AtomicBool,
        counts: &Counts,
    ) -> Result<Vec<f32>, EngineError> {
        let values = self.evaluate_until(batch, cancel)?;
        counts.done.fetch_add(batch.len(), Ordering::Relaxed);
        Ok(values)
    }
    /// RGBA8 heatmap of a `cols x rows` grid of values (row 0 at the bottom), top row first.
    /// The default is the CPU renderer; the GPU engine renders with shaders/heatmap.wgsl.
    fn render_heatmap(
        &self,
        values: &[f32],
        cols: usize,
        rows: usize,
        lut: &[[u8; 4]],
        scale: heatmap::ColorScale,
    ) -> Result<Vec<u8>, EngineError> {
        Ok(heatmap::heatmap(values, cols, rows, lut, scale))
    }
    /// Monte Carlo: the summary of blocks `blocks` of `job`, generated and reduced where they
    /// are evaluated (engine::mc: block layout, exact merges).
    fn monte_carlo(
        &self,
        job: &McJob,
        blocks: std::ops::Range<u64>,
    ) -> Result<McSummary, EngineError>;
    /// As `monte_carlo`, stopping early with `EngineError::Cancelled` once `cancel` is set
    /// (the CPU engine looks between blocks; the default only at the end).
    fn monte_carlo_until(
        &self,
        job: &McJob,
        blocks: std::ops::Range<u64>,
        cancel: &AtomicBool,
    ) -> Result<McSummary, EngineError> {
        let s = self.monte_carlo(job, blocks)?;
        cancelled(cancel)?;
        Ok(s)
    }
    /// The vectors of samples `samples` of a Saltelli design (engine::sobol; the kernel
    /// `mc_sobol`, shaders/mc_sobol.wgsl, CPU twin engine::cpu::mc_sobol).
    fn mc_sobol(
        &self,
        job: &sobol::SobolJob,
        samples: std::ops::Range<u64>,
    ) -> Result<sobol::SobolDesign, EngineError>;
    /// The `misfit` kernel (engine/misfit.rs) over a grid; the CPU twin unless an engine has
    /// its own.
    fn misfit(&self, job: &MisfitJob) -> Result<MisfitMap, EngineError> {
        Ok(misfit::misfit(job))
    }
}

/// `Err(Cancelled)` once `cancel` is set.
pub fn cancelled(cancel: &AtomicBool) -> Result<(), EngineError> {
    if cancel.load(Ordering::Relaxed) {
        Err(EngineError::Cancelled)
    } else {
        Ok(())
    }
}

/// Memory this machine can still give, from /proc/meminfo (MemAvailable); None where unknown.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses a request whose estimated host memory exceeds what is available.
pub fn check_host_memory(what: &str, needed: u64) -> Result<(), EngineError> {
    if let Some(available) = available_memory() {
        if needed > available {
            return Err(EngineError::TooLarge {
                what: what.to_string(),
                needed: Bytes(needed),
                available: Bytes(available),
            });
        }
    }
    Ok(())
}

/// A zeroed buffer of `n` values for a result. Large ones are backed by transparent huge pages
/// where the kernel offers them on request (Linux `madvise`): a 64 MiB map then takes 32 page
/// faults instead of 16384, which is about a tenth of the closed form's time at 4096 x 4096.
pub fn output_buffer(n: usize) -> Vec<f32> {
    let mut v: Vec<f32> = Vec::with_capacity(n);
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = n * std::mem::size_of::<f32>();
        if bytes >= 2 * HUGE {
            // The whole huge pages inside the allocation (madvise needs an aligned start).
            let start = v.as_mut_ptr() as usize;
            let first = start.next_multiple_of(HUGE);
            let end = (start + bytes) / HUGE * HUGE;
            if end > first {
                // SAFETY: [first, end) lies inside the allocation just made and not yet
                // touched; MADV_HUGEPAGE is only advice and leaves its contents as they are.
                unsafe {
                    libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
                }
            }
        }
    }
    v.resize(n, 0.0);
    v
}

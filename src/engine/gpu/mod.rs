//! The GPU engine: WGSL kernels through wgpu on any adapter (a real GPU or a software one
//! such as Mesa's lavapipe).
//!
//! - `context`: adapters (discovery, ranking, name filters), the device, error scopes,
//!   bounded waits, device loss.
//! - `pipelines`: shader modules (common.wgsl + kernel), explicit bind-group layouts.
//! - `chunk`: chunk and tile sizes from the limits; `dispatch`: the chunked closed form with
//!   overlapped readback; `misfit`: the identification's brute force (shaders/misfit.wgsl);
//!   `render`: the heatmap render pass.
//! - `layout`: the Rust twins of the WGSL structs.
//! - `monte_carlo`: the Monte Carlo kernel's host side (shaders/monte_carlo.wgsl).
//! - `mc_sobol`: the Saltelli design's kernel's host side (shaders/mc_sobol.wgsl).

pub mod buffers;
pub mod chunk;
pub mod context;
pub mod dispatch;
pub mod ladder;
pub mod layout;
pub mod mc_sobol;
pub mod misfit;
pub mod monte_carlo;
pub mod pipelines;
pub mod render;

use std::time::Duration;

pub use chunk::DispatchLimits;
pub use context::Context;

use super::{check_host_memory, Backend, Batch, Engine, EngineError};
use crate::engine::heatmap::ColorScale;

/// Cases per chunk unless the limits demand fewer: 4 Mi cases (16 MiB of f32) keeps the
/// per-chunk cost (a submit and a map, tens of microseconds) small against the chunk's
/// work even at 1e10 cases/s, while a 4096 x 4096 map is cut in 4 chunks whose readbacks
/// overlap the next chunk's kernel.
pub const TARGET_CHUNK_CASES: u64 = 1 << 22;

/// Knobs of the GPU engine; the defaults are for real use, the rest is a test hook.
#[derive(Debug, Clone)]
pub struct GpuOptions {
    /// Limits below the device's (forces many small chunks and tiles in tests).
    pub limits: Option<DispatchLimits>,
    /// Preferred cases per chunk.
    pub chunk_cases: u64,
    /// Preferred pixels per render tile.
    pub tile_pixels: u64,
    /// Longest wait for one submission.
    pub timeout: Duration,
    /// Steps of the node table per transient dispatch; None: by adapter type
    /// (`transient_segment`).
    pub transient_segment: Option<usize>,
    /// Preferred Monte Carlo blocks (of MC_BLOCK samples) per chunk.
    pub mc_chunk_blocks: u64,
    /// Monte Carlo blocks between readings of the bucket counters (at most
    /// `monte_carlo::MAX_FLUSH_BLOCKS`; lower in tests, to run that path).
    pub mc_flush_blocks: u64,
    /// Cases that go through the step doubling's levels together (`ladder::LADDER_BLOCK`;
    /// lower in tests).
    pub ladder_block: usize,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            limits: None,
            chunk_cases: TARGET_CHUNK_CASES,
            tile_pixels: render::TILE_PIXELS,
            timeout: Duration::from_secs(120),
            transient_segment: None,
            mc_chunk_blocks: monte_carlo::TARGET_CHUNK_BLOCKS,
            mc_flush_blocks: monte_carlo::MAX_FLUSH_BLOCKS,
            ladder_block: ladder::LADDER_BLOCK,
        }
    }
}

/// Steps per transient dispatch on a software (CPU) adapter: Mesa's llvmpipe ends all loops
/// of an invocation after 65535 iterations in total, and a segment of 256 steps needs at most
/// 40963 of them (shaders/transient.wgsl).
pub const SOFTWARE_TRANSIENT_SEGMENT: usize = 256;
/// Steps per transient dispatch elsewhere: long enough that the state traffic between
/// segments (64 bytes per case each way) is small against the steps' arithmetic, short
/// enough that one dispatch of a large chunk stays far from a driver's watchdog.
pub const TRANSIENT_SEGMENT: usize = 4096;

/// What of `model` the GPU engine cannot run, if anything: the closed form and the one-pass
/// time-stepped solver (one incident wave per batch, or per row when the rows sweep the pulse
/// parameter) have kernels; multiple reflections (`--bit-length`) do not.
pub fn cpu_only_model(model: &crate::engine::Model) -> Option<&'static str> {
    if model.uses_closed_form() {
        None
    } else if model.bit.is_some() {
        Some("the multiple-reflection solver (--bit-length)")
    } else {
        None
    }
}

/// Batches on a wgpu device.
pub struct GpuEngine {
    ctx: Context,
    closed_form: pipelines::ClosedFormPipeline,
    transient: pipelines::TransientPipeline,
    misfit: pipelines::MisfitPipeline,
    heatmap: pipelines::HeatmapPipeline,
    /// Built on first use (most commands never run Monte Carlo).
    mc: std::sync::OnceLock<monte_carlo::McKernel>,
    /// The Saltelli design's kernel, built on first use.
    sobol: std::sync::OnceLock<mc_sobol::SobolKernel>,
    limits: DispatchLimits,
    opts: GpuOptions,
}

impl GpuEngine {
    /// Opens `adapter` and builds the pipelines (validation errors come back as errors).
    pub fn new(adapter: &wgpu::Adapter, opts: GpuOptions) -> Result<Self, EngineError> {
        let ctx = Context::new(adapter, opts.timeout)?;
        let (closed_form, transient, misfit, heatmap) =
            ctx.scoped("building the pipelines", || {
                Ok((
                    pipelines::ClosedFormPipeline::new(&ctx.device),
                    pipelines::ClosedFormPipeline::transient(&ctx.device),
                    pipelines::MisfitPipeline::new(&ctx.device),
                    pipelines::HeatmapPipeline::new(&ctx.device),
                ))
            })?;
        let mut limits = DispatchLimits::of(&ctx.limits);
        if let Some(l) = opts.limits {
            limits = limits.min(l);
        }
        Ok(GpuEngine {
            ctx,
            closed_form,
            transient,
            misfit,
            heatmap,
            mc: std::sync::OnceLock::new(),
            sobol: std::sync::OnceLock::new(),
            limits,
            opts,
        })
    }

    /// The best adapter of any type (software ones included) whose name contains
    /// WGPU_ADAPTER_NAME when that is set, or None when there is none.
    pub fn first_available(opts: GpuOptions) -> Result<Option<Self>, EngineError> {
        let mut found = context::adapters(false);
        if let Ok(name) = std::env::var("WGPU_ADAPTER_NAME") {
            found = context::matching(found, &name);
        }
        context::sort(&mut found);
        match found.first() {
            Some(a) => Self::new(a, opts).map(Some),
            None => Ok(None),
        }
    }

    pub fn context(&self) -> &Context {
        &self.ctx
    }

    /// The limits chunks and tiles are cut to.
    pub fn limits(&self) -> DispatchLimits {
        self.limits
    }

    /// Kernel time of `batch` in seconds, summed over its chunks from timestamp queries
    /// (no readback); None when the adapter has no timestamp queries.
    pub fn kernel_seconds(&self, batch: &Batch) -> Result<Option<f64>, EngineError> {
        if !self.ctx.timestamps {
            return Ok(None);
        }
        self.dispatch(batch, None, true)
    }

    /// Steps of the node table per transient dispatch on this adapter.
    pub fn transient_segment(&self) -> usize {
        self.opts.transient_segment.unwrap_or(
            if self.ctx.info.device_type == wgpu::DeviceType::Cpu {
                SOFTWARE_TRANSIENT_SEGMENT
            } else {
                TRANSIENT_SEGMENT
            },
        )
    }

    /// Runs `batch` without reading it back (end-to-end minus the copy-out, for bench).
    pub fn run_only(&self, batch: &Batch) -> Result<(), EngineError> {
        self.dispatch(batch, None, false).map(|_| ())
    }

    /// The kernel of `batch`'s model: the closed form, or the one-pass time-stepped solver
    /// (shaders/transient.wgsl) with the batch's incident wave; a grid whose rows sweep the
    /// pulse parameter runs with one wave per row (`transient_rows`).
    /// Multiple reflections have no GPU kernel: an explicit error.
    fn dispatch(
        &self,
        batch: &Batch,
        out: Option<&mut [f32]>,
        timed: bool,
    ) -> Result<Option<f64>, EngineError> {
        let m = &batch.model;
        if m.uses_closed_form() {
            return dispatch::closed_form(
                &self.ctx,
                &self.closed_form,
                &self.limits,
                self.opts.chunk_cases,
                batch,
                out,
                timed,
            );
        }
        if let Some(why) = cpu_only_model(m) {
            return Err(EngineError::Unsupported(format!(
                "{why} has no GPU kernel yet: run it with --backend cpu"
            )));
        }
        let swept = match (&m.pulse_axis, &batch.cases) {
            (Some(_), crate::engine::Cases::Grid(g)) => Some(g),
            _ => None,
        };
        // The default accuracy of a smooth profile: the CPU's per-case step doubling, its
        // levels on the kernel (ladder.rs).
        // (A piecewise-linear profile, swept or not, is exact on its one table.)
        if let (crate::model::Steps::Accuracy { rel }, false) =
            (m.steps, m.pulse.is_piecewise_linear())
        {
            let rel = ladder::gpu_accuracy(rel);
            let ladders: Vec<crate::model::Ladder> = match swept {
                Some(g) => (0..g.lambda.n)
                    .map(|r| crate::model::Ladder::new(&m.row_pulse(&g.lambda, r), rel))
                    .collect(),
                None => vec![crate::model::Ladder::new(&m.pulse, rel)],
            };
            return self.transient_ladder(batch, &ladders, swept.is_some(), out, timed);
        }
        if let Some(g) = swept {
            return self.transient_rows(batch, g, out, timed);
        }
        // One table for every case: a piecewise-linear profile's (exact), or the table of
        // `--tol` or `--steps`.
        let inc = m.pulse.incident(m.steps);
        dispatch::transient(
            &self.ctx,
            &self.transient,
            &self.limits,
            self.opts.chunk_cases,
            self.transient_segment(),
            batch,
            std::slice::from_ref(&inc),
            out,
            timed,
        )
    }
}

impl GpuEngine {
    /// A grid whose rows sweep the pulse parameter: each row's table is built as the CPU
    /// engine's row (`Model::row_pulse`) and as an unswept batch's (`Pulse::incident` of the
    /// model's steps); the rows run together, their tables packed in one binding (in groups
    /// of consecutive rows where they do not fit one), every case at the model's lambda.
    fn transient_rows(
        &self,
        batch: &Batch,
        g: &crate::engine::Grid,
        mut out: Option<&mut [f32]>,
        timed: bool,
    ) -> Result<Option<f64>, EngineError> {
        let m = &batch.model;
        let incs: Vec<crate::model::Incident> = (0..g.lambda.n)
            .map(|r| m.row_pulse(&g.lambda, r).incident(m.steps))
            .collect();
        let cap = dispatch::table_capacity(&self.limits);
        let n = g.kappa.n;
        let mut total: Option<f64> = None;
        let mut first = 0;
        while first < incs.len() {
            // The next group: at least one row (one too long for a binding is refused by
            // dispatch::transient, as an unswept batch's), as many more as fit.
            let mut end = first + 1;
            let mut nodes = incs[first].t.len();
            while end < incs.len() && nodes + incs[end].t.len() <= cap {
                nodes += incs[end].t.len();
                end += 1;
            }
            let rows = end - first;
            let group = Batch {
                cases: crate::engine::Cases::Grid(crate::engine::Grid {
                    kappa: g.kappa,
                    // lambda on every row (the rows index the tables).
                    lambda: crate::sample::Axis::new(m.lambda, m.lambda, rows, false),
                }),
                quantity: batch.quantity,
                model: crate::engine::Model {
                    pulse_axis: None,
                    ..m.clone()
                },
            };
            let slice = out.as_deref_mut().map(|o| &mut o[first * n..end * n]);
            let t = dispatch::transient(
                &self.ctx,
                &self.transient,
                &self.limits,
                self.opts.chunk_cases,
                self.transient_segment(),
                &group,
                &incs[first..end],
                slice,
                timed,
            )?;
            if let Some(t) = t {
                *total.get_or_insert(0.0) += t;
            }
            first = end;
        }
        Ok(total)
    }
}

/// kappa where the f32 closed form (shaders/closed_form.wgsl) holds: with lambda up to
/// [`F32_LAMBDA_MAX`], every product in it (a, (1+lambda)(a+1), (1+lambda)^2, 1/a^2) stays
/// within 1e36 and above 1e-36, inside f32's normal range (1.2e-38..3.4e38). The f32
/// time-stepped kernel (shaders/transient.wgsl) holds over the same range for both of its
/// slopes, kappa and (finite gamma) gamma kappa: its forces are of order kappa for a soft
/// interface and 1 for a stiff one, its penetrations of order 1/kappa, and every product it
/// forms (rates k (1+lambda) h, energies k p^2 and f^2/k) stays inside f32's normal range.
pub const F32_KAPPA: (f64, f64) = (1e-12, 1e12);
/// See [`F32_KAPPA`].
pub const F32_LAMBDA_MAX: f64 = 1e12;

/// Which input of a batch leaves the range of the f32 kernels ([`F32_KAPPA`]), if any: kappa,
/// lambda, and for the time-stepped kernel with finite gamma the elastic slope gamma kappa.
pub fn outside_f32_kernel(batch: &Batch) -> Option<String> {
    let in_range = |k: f64| (F32_KAPPA.0..=F32_KAPPA.1).contains(&k);
    // The time-stepped kernel's elastic slope gamma kappa (the closed form has gamma = inf).
    let gamma = batch.model.gamma;
    let elastic = !batch.model.uses_closed_form() && gamma.is_finite();
    let kappa_ok = |k: f64| in_range(k) && (!elastic || in_range(gamma * k));
    let lambda_ok = |l: f64| (0.0..=F32_LAMBDA_MAX).contains(&l);
    let short = crate::error::num;
    let what = |k: f64| {
        if elastic && in_range(k) {
            format!("gamma kappa {}", short(gamma * k))
        } else {
            format!("kappa {}", short(k))
        }
    };
    match &batch.cases {
        crate::engine::Cases::Grid(g) => {
            // Rows that sweep the pulse parameter hold it, not lambda: every case has the
            // model's one lambda.
            let lambda = match batch.model.pulse_axis {
                Some(_) => {
                    crate::sample::Axis::new(batch.model.lambda, batch.model.lambda, 1, false)
                }
                None => g.lambda,
            };
            if !kappa_ok(g.kappa.lo) || !kappa_ok(g.kappa.hi) {
                let bad = if kappa_ok(g.kappa.lo) {
                    g.kappa.hi
                } else {
                    g.kappa.lo
                };
                return Some(format!(
                    "kappa {}:{} ({})",
                    short(g.kappa.lo),
                    short(g.kappa.hi),
                    what(bad)
                ));
            }
            if !lambda_ok(lambda.lo) || !lambda_ok(lambda.hi) {
                return Some(if batch.model.pulse_axis.is_some() {
                    format!("lambda {}", short(lambda.lo))
                } else {
                    format!("lambda {}:{}", short(lambda.lo), short(lambda.hi))
                });
            }
            None
        }
        crate::engine::Cases::List(list) => list
            .iter()
            .find(|c| !kappa_ok(c.kappa) || !lambda_ok(c.lambda))
            .map(|c| {
                format!(
                    "the case kappa {}, lambda {} ({})",
                    short(c.kappa),
                    short(c.lambda),
                    if lambda_ok(c.lambda) {
                        what(c.kappa)
                    } else {
                        format!("lambda {}", short(c.lambda))
                    }
                )
            }),
    }
}

/// Largest sum of squared residuals the f32 misfit kernel accumulates: 1e36 leaves room below
/// f32's 3.4e38 for the Kahan sums' partial terms.
pub const F32_MISFIT_SUM_MAX: f64 = 1e36;
/// Smallest incident peak the f32 misfit kernel takes: residuals 1e-6 of it still square to
/// 1e-36, inside f32's normal range (1.2e-38).
pub const F32_FORCE_MIN: f64 = 1e-12;

/// Which input of a misfit job leaves the range of the f32 kernel (shaders/misfit.wgsl), if
/// any: the grid's kappa, lambda and gamma kappa as [`outside_f32_kernel`]; the node spacing
/// and the rates `kappa (1 + lambda) h` it forms; the incident peak `P_i` (at least
/// [`F32_FORCE_MIN`]); and the sum of squares, bounded by `N (3 P_i + P_t)^2` over the `N`
/// compared nodes (the model's `|f_r| = |f_t - f_i| <= 3 P_i`, since `|f_t| <= 2 |f_i|/(1 +
/// lambda)`; `P_t` the targets' peak), at most [`F32_MISFIT_SUM_MAX`]; the penetrations, of
/// order `P_i / kappa`, inside 1e-36..1e36.
pub fn outside_f32_misfit(job: &crate::engine::MisfitJob) -> Option<String> {
    // Three digits: the note says which bound, not the value to the last bit.
    let short = |v: f64| crate::error::num(format!("{v:.2e}").parse().unwrap_or(v));
    let g = &job.grid;
    let in_range = |k: f64| (F32_KAPPA.0..=F32_KAPPA.1).contains(&k);
    let elastic = job.gamma.is_finite();
    for k in [g.kappa.lo, g.kappa.hi] {
        if !in_range(k) {
            return Some(format!("kappa {}", short(k)));
        }
        if elastic && !in_range(job.gamma * k) {
            return Some(format!("gamma kappa {}", short(job.gamma * k)));
        }
    }
    for l in [g.lambda.lo, g.lambda.hi] {
        if !(0.0..=F32_LAMBDA_MAX).contains(&l) {
            return Some(format!("lambda {}", short(l)));
        }
    }
    let slope_max = g.kappa.lo.max(g.kappa.hi) * if elastic { job.gamma.max(1.0) } else { 1.0 };
    let slope_min = g.kappa.lo.min(g.kappa.hi);
    let rate_max = slope_max * (1.0 + g.lambda.lo.max(g.lambda.hi)) * job.h;
    let rate_min = slope_min * job.h;
    if !(job.h.is_finite() && rate_min >= 1e-36 && rate_max <= 1e36) {
        return Some(format!(
            "the node spacing {} (rates kappa (1 + lambda) h {}..{})",
            short(job.h),
            short(rate_min),
            short(rate_max)
        ));
    }
    let peak = |f: &[f64]| {
        f.iter().fold(0.0f64, |m, v| {
            if v.abs() > m || v.is_nan() {
                v.abs()
            } else {
                m
            }
        })
    };
    let ns = job.shifts.clamp(1, crate::engine::misfit::MAX_SHIFTS);
    let n = job.incident.len();
    let p_i = peak(job.incident);
    let p_t = peak(&job.targets[..(ns * n).min(job.targets.len())]);
    if !(p_i >= F32_FORCE_MIN && p_i.is_finite()) {
        return Some(format!("the incident peak {}", short(p_i)));
    }
    let compared = job.compare.1.min(n).saturating_sub(job.compare.0).max(1) as f64;
    let r = 3.0 * p_i + p_t;
    let sum = compared * r * r;
    if sum > F32_MISFIT_SUM_MAX || sum.is_nan() {
        return Some(format!(
            "the squared residuals' sum (up to {} for the incident peak {} and the reflected {})",
            short(sum),
            short(p_i),
            short(p_t)
        ));
    }
    let (pen_max, pen_min) = (3.0 * p_i / slope_min, p_i / slope_max);
    if !(pen_max <= 1e36 && pen_min >= 1e-36) {
        return Some(format!(
            "the penetrations, {}..{} for the incident peak {}",
            short(pen_min),
            short(pen_max),
            short(p_i)
        ));
    }
    None
}

impl Engine for GpuEngine {
    fn backend(&self) -> Backend {
        Backend::Gpu
    }

    /// shaders/misfit.wgsl, chunked and segmented as the transient kernel.
    fn misfit(
        &self,
        job: &crate::engine::MisfitJob,
    ) -> Result<crate::engine::MisfitMap, EngineError> {
        // A record or grid the f32 kernel cannot hold runs on the CPU twin in f64.
        if let Some(what) = outside_f32_misfit(job) {
            errln!(
                "note: {what} leaves the range of the GPU's f32 misfit (kappa and gamma kappa {}..{}, lambda <= {}, incident peak >= {}, squared residuals' sum <= {}): the brute force runs on the CPU",
                crate::error::num(F32_KAPPA.0),
                crate::error::num(F32_KAPPA.1),
                crate::error::num(F32_LAMBDA_MAX),
                crate::error::num(F32_FORCE_MIN),
                crate::error::num(F32_MISFIT_SUM_MAX)
            );
            return super::CpuEngine.misfit(job);
        }
        misfit::misfit(
            &self.ctx,
            &self.misfit,
            &self.limits,
            self.opts.chunk_cases,
            self.transient_segment(),
            job,
        )
    }

    fn monte_carlo(
        &self,
        job: &crate::engine::McJob,
        blocks: std::ops::Range<u64>,
    ) -> Result<crate::engine::McSummary, EngineError> {
        if let Some(ph) = &job.space.physics {
            return Err(EngineError::Unsupported(format!(
                "a Monte Carlo of {} (the time-stepped solver) has no GPU kernel yet: run it with --backend cpu",
                ph.why_cpu()
            )));
        }
        monte_carlo::run(
            &self.ctx,
            self.mc_kernel()?,
            &self.limits,
            self.opts.mc_chunk_blocks,
            self.opts.mc_flush_blocks,
            job,
            blocks,
        )
    }

    /// shaders/mc_sobol.wgsl: one invocation per vector, each with its sweet-spot search.
    fn mc_sobol(
        &self,
        job: &crate::engine::sobol::SobolJob,
        samples: std::ops::Range<u64>,
    ) -> Result<crate::engine::sobol::SobolDesign, EngineError> {
        if let Some(why) = job.gpu_unsupported() {
            return Err(EngineError::Unsupported(format!(
                "{why}: run it with --backend cpu"
            )));
        }
        mc_sobol::run(&self.ctx, self.sobol_kernel()?, &self.limits, job, samples)
    }

    fn describe(&self) -> String {
        format!(
            "gpu: {} ({:?}, {:?}, driver {} {})",
            self.ctx.info.name,
            self.ctx.info.device_type,
            self.ctx.info.backend,
            self.ctx.info.driver,
            self.ctx.info.driver_info
        )
    }

    fn evaluate(&self, batch: &Batch) -> Result<Vec<f32>, EngineError> {
        // A batch the f32 kernels cannot hold runs on the CPU in f64 (the CPU-only models
        // below are refused before any range matters).
        if cpu_only_model(&batch.model).is_none() {
            if let Some(what) = outside_f32_kernel(batch) {
                let kernel = if batch.model.uses_closed_form() {
                    "closed form"
                } else {
                    "time-stepped solver"
                };
                errln!(
                    "note: {what} leaves the range of the GPU's f32 {kernel} (kappa{} {}..{}, lambda <= {}): the batch runs on the CPU",
                    if batch.model.uses_closed_form() { "" } else { " and gamma kappa" },
                    crate::error::num(F32_KAPPA.0),
                    crate::error::num(F32_KAPPA.1),
                    crate::error::num(F32_LAMBDA_MAX)
                );
                return super::CpuEngine.evaluate(batch);
            }
        }
        if let Some(why) = cpu_only_model(&batch.model) {
            return Err(EngineError::Unsupported(format!(
                "{why} has no GPU kernel yet: run it with --backend cpu"
            )));
        }
        check_host_memory(
            &format!("reading back {} cases", batch.len()),
            batch.len() as u64 * 4,
        )?;
        let mut out = crate::engine::output_buffer(batch.len());
        self.dispatch(batch, Some(&mut out), false)?;
        Ok(out)
    }

    fn render_heatmap(
        &self,
        values: &[f32],
        cols: usize,
        rows: usize,
        lut: &[[u8; 4]],
        scale: ColorScale,
    ) -> Result<Vec<u8>, EngineError> {
        render::heatmap(
            &self.ctx,
            &self.heatmap,
            &self.limits,
            self.opts.tile_pixels,
            values,
            cols,
            rows,
            lut,
            scale,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{Grid, MisfitJob};
    use crate::sample::Axis;

    #[test]
    fn swept_pulse_maps_are_checked_at_their_one_lambda() {
        // The rows hold the pulse parameter (0.5..4): the range check reads the model's lambda.
        let rows = Axis::new(0.5, 4.0, 8, false);
        let swept = |lambda: f64| {
            Batch::grid(
                Axis::new(0.1, 10.0, 4, true),
                rows,
                crate::engine::Quantity::Eta,
            )
            .with_model(crate::engine::Model {
                pulse: crate::model::Pulse::Rect { duration: 1.0 },
                pulse_axis: Some(rows),
                lambda,
                solver: crate::engine::SolverChoice::Transient,
                ..crate::engine::Model::default()
            })
        };
        assert_eq!(outside_f32_kernel(&swept(0.3)), None);
        let got = outside_f32_kernel(&swept(1e13)).expect("lambda 1e13 is beyond f32");
        assert!(got.contains("lambda 1e13"), "{got}");
        assert_eq!(cpu_only_model(&swept(0.3).model), None);
    }

    #[test]
    fn misfit_jobs_beyond_f32_are_named() {
        let n = 64;
        let inc: Vec<f64> = (0..n).map(|k| -(-(k as f64) * 0.1).exp()).collect();
        let tgt: Vec<f64> = inc.iter().map(|v| -0.5 * v).collect();
        let grid = Grid {
            kappa: Axis::new(0.1, 10.0, 8, true),
            lambda: Axis::new(0.0, 1.0, 4, false),
        };
        let job = MisfitJob {
            grid,
            gamma: f64::INFINITY,
            h: 0.1,
            incident: &inc,
            targets: &tgt,
            shifts: 1,
            compare: (0, n),
        };
        assert_eq!(outside_f32_misfit(&job), None);
        // The bound itself: N (3 P_i + P_t)^2 at P_i = 1, P_t = 0.5 is 64 x 12.25 = 784.
        let scaled = |s: f64, t: f64| -> (Vec<f64>, Vec<f64>) {
            (
                inc.iter().map(|v| v * s).collect(),
                tgt.iter().map(|v| v * t).collect(),
            )
        };
        let edge = (F32_MISFIT_SUM_MAX / 784.0).sqrt();
        for (s, t, ok, what) in [
            (0.99 * edge, 0.99 * edge, true, ""),
            (1.01 * edge, 1.01 * edge, false, "squared residuals"),
            (1.0, 1e20, false, "squared residuals"),
            (2f64.powi(-50), 2f64.powi(-50), false, "incident peak"),
            (1.0, f64::INFINITY, false, "squared residuals"),
            (f64::NAN, 1.0, false, "incident peak"),
        ] {
            let (i, t) = scaled(s, t);
            let got = outside_f32_misfit(&MisfitJob {
                incident: &i,
                targets: &t,
                ..job
            });
            assert_eq!(got.is_none(), ok, "{s} {got:?}");
            if let Some(g) = got {
                assert!(g.contains(what), "{g}");
            }
        }
        // The grid and the derived constants: kappa, gamma kappa, lambda, the rates a h.
        let with = |kappa: Axis, lambda: Axis, gamma: f64, h: f64| {
            outside_f32_misfit(&MisfitJob {
                grid: Grid { kappa, lambda },
                gamma,
                h,
                ..job
            })
        };
        let (k, l) = (grid.kappa, grid.lambda);
        assert!(with(Axis::new(1e-20, 1.0, 4, true), l, f64::INFINITY, 0.1)
            .unwrap()
            .contains("kappa 1e-20"));
        assert!(with(k, l, 1e12, 0.1).unwrap().contains("gamma kappa"));
        assert!(with(k, Axis::new(0.0, 1e13, 4, false), f64::INFINITY, 0.1)
            .unwrap()
            .contains("lambda"));
        assert!(with(k, l, f64::INFINITY, 1e-40)
            .unwrap()
            .contains("node spacing"));
        assert_eq!(with(k, l, 3.0, 0.1), None);
    }
}

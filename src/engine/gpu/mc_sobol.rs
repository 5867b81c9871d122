//! Host side of shaders/mc_sobol.wgsl, the GPU twin of engine::cpu::mc_sobol: the job's
//! inputs in the Monte Carlo kernel's form (monte_carlo::McSetup), dispatches of whole samples
//! (every vector of a sample in one dispatch), and the vectors read back as `DesignPoint`s.

use std::ops::Range;

use super::buffers::{buffer, buffer_init};
use super::context::Context;
pub use super::layout::SobolParams;
use super::monte_carlo::{McInput, McParams, McSetup, LAW_POWER, MC_WG};
use super::{DispatchLimits, GpuEngine};
use crate::engine::maximise::RangeEnd;
use crate::engine::mc::McJob;
use crate::engine::sobol::{DesignPoint, SobolDesign, SobolJob};
use crate::engine::EngineError;

/// u32 words per vector in the kernel's output.
pub const SOBOL_WORDS: usize = 8;
/// Most vectors per dispatch: 8 MiB of results, and on a software adapter a few seconds.
pub const MAX_DISPATCH_VECTORS: u64 = 1 << 18;
/// Points of the device's sweet-spot scan and its zoom levels (shaders/mc_sobol.wgsl).
pub const SOBOL_SCAN: usize = 192;
pub const SOBOL_ZOOM: u32 = 6;
/// How closely the device places a flat maximum (relative WOB): its bound is
/// sqrt(4 (SOBOL_ZOOM + 2) eps_R / c) for an f32 ROP within eps_R of the f64 one and a
/// curvature c of ln ROP in ln WOB (docs/model.md §11); with the f32 evaluation's own
/// rounding, a few 1e-7, and the flat maxima of the examples (c ~ 0.05) that is about 1e-2,
/// of which tests/gpu_sobol.rs sees up to a third. A spread of the sweet-spot WOB below this
/// fraction of its mean is counted as none.
pub const DEVICE_SPOT_RESOLUTION: f64 = 1e-2;

/// The layout of `SobolParams`, for the test against naga's layout of the WGSL.
pub fn layouts() -> Vec<super::layout::StructLayout> {
    use std::mem::{offset_of, size_of};
    vec![(
        "SobolParams",
        size_of::<SobolParams>(),
        vec![
            ("first_lo", offset_of!(SobolParams, first_lo)),
            ("first_hi", offset_of!(SobolParams, first_hi)),
            ("count", offset_of!(SobolParams, count)),
            ("per_sample", offset_of!(SobolParams, per_sample)),
            ("groups_x", offset_of!(SobolParams, groups_x)),
            ("at_spot", offset_of!(SobolParams, at_spot)),
            ("search", offset_of!(SobolParams, search)),
            ("_pad0", offset_of!(SobolParams, _pad0)),
            ("ln_lo", offset_of!(SobolParams, ln_lo)),
            ("ln_hi", offset_of!(SobolParams, ln_hi)),
            ("wob_lo", offset_of!(SobolParams, wob_lo)),
            ("wob_hi", offset_of!(SobolParams, wob_hi)),
            ("curve_n", offset_of!(SobolParams, curve_n)),
            ("_pad1", offset_of!(SobolParams, _pad1)),
            ("_pad2", offset_of!(SobolParams, _pad2)),
            ("_pad3", offset_of!(SobolParams, _pad3)),
        ],
    )]
}

/// The `mc_sobol` pipeline.
pub struct SobolKernel {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl SobolKernel {
    pub fn new(device: &wgpu::Device) -> SobolKernel {
        let kernel = super::pipelines::Kernel::McSobol;
        let (layout, pl) = kernel.layouts(device);
        let module = kernel.module(device);
        let pipeline = kernel.compute_pipeline(device, &pl, &module, "mc_sobol", "mc_sobol");
        SobolKernel { layout, pipeline }
    }
}

/// The Monte Carlo kernel's setup of `job`: the law's K at the job's WOB, or with a range the
/// power law at every WOB of the search.
fn setup(job: &SobolJob, n: u64) -> Result<McSetup, EngineError> {
    // A sweet-spot-only job has no WOB of its own: any inside the range serves the setup.
    let wob = match job.range {
        Some(r) if !job.wob.is_finite() => r.lo,
        _ => job.wob,
    };
    let mc = McJob::with_objective(job.space.clone(), wob, job.seed, n.max(1), job.objective);
    let mut s = McSetup::new(&mc)?;
    if job.range.is_some() {
        s.params.law = LAW_POWER;
    }
    Ok(s)
}

/// Workgroups `(x, y)` covering `groups` in a 2D dispatch; None past the limit.
fn grid(groups: u32, max_per_dim: u32) -> Option<(u32, u32)> {
    let x = groups.clamp(1, max_per_dim.max(1));
    let y = groups.div_ceil(x).max(1);
    (y <= max_per_dim).then_some((x, y))
}

/// Twin of engine::cpu::mc_sobol on the device: the vectors of samples `samples` of `job`.
pub fn run(
    ctx: &Context,
    k: &SobolKernel,
    limits: &DispatchLimits,
    job: &SobolJob,
    samples: Range<u64>,
) -> Result<SobolDesign, EngineError> {
    let per = job.per_sample();
    let mut design = SobolDesign {
        first: samples.start,
        per_sample: per,
        points: Vec::with_capacity((samples.end.saturating_sub(samples.start)) as usize * per),
        curves: Vec::new(),
        spot_resolution: DEVICE_SPOT_RESOLUTION,
    };
    let m = job.curve.len();
    let words = SOBOL_WORDS + m;
    if samples.is_empty() {
        return Ok(design);
    }
    let setup = setup(job, samples.end)?;
    let bind_max = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let per_dispatch =
        (MAX_DISPATCH_VECTORS.min(bind_max / (words as u64 * 4)) / per as u64).max(1);
    let (lo, hi) = job.range.map_or((1.0, 1.0), |r| (r.lo, r.hi));
    let base_params = SobolParams {
        per_sample: per as u32,
        at_spot: job.at_spot as u32,
        search: job.range.is_some() as u32,
        ln_lo: lo.ln() as f32,
        ln_hi: hi.ln() as f32,
        wob_lo: lo as f32,
        wob_hi: hi as f32,
        curve_n: m as u32,
        ..Default::default()
    };
    ctx.scoped("mc_sobol", || {
        let device = &ctx.device;
        use wgpu::BufferUsages as U;
        let inputs = if setup.inputs.is_empty() {
            vec![McInput::default()]
        } else {
            setup.inputs.clone()
        };
        let inputs = buffer_init(
            device,
            "sobol inputs",
            bytemuck::cast_slice(&inputs),
            U::STORAGE,
        );
        let base = buffer_init(
            device,
            "sobol base",
            bytemuck::cast_slice(&setup.base),
            U::STORAGE,
        );
        let mp = buffer_init(
            device,
            "sobol mc params",
            bytemuck::bytes_of::<McParams>(&setup.params),
            U::UNIFORM,
        );
        let cap = per_dispatch * per as u64 * words as u64 * 4;
        let curve: Vec<f32> = if m == 0 {
            vec![0.0]
        } else {
            job.curve.iter().map(|&w| w as f32).collect()
        };
        let curve = buffer_init(
            device,
            "sobol curve",
            bytemuck::cast_slice(&curve),
            U::STORAGE,
        );
        let sp = buffer(
            device,
            "sobol params",
            std::mem::size_of::<SobolParams>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let out = buffer(device, "sobol out", cap, U::STORAGE | U::COPY_SRC);
        let staging = buffer(device, "sobol staging", cap, U::MAP_READ | U::COPY_DST);
        fn e(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: b.as_entire_binding(),
            }
        }
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mc_sobol"),
            layout: &k.layout,
            entries: &[
                e(8, &mp),
                e(9, &inputs),
                e(10, &base),
                e(14, &sp),
                e(15, &out),
                e(16, &curve),
            ],
        });
        let mut first = samples.start;
        while first < samples.end {
            let ns = per_dispatch.min(samples.end - first);
            let count = ns * per as u64;
            let (gx, gy) = grid(
                (count as u32).div_ceil(MC_WG),
                limits.max_workgroups_per_dimension,
            )
            .ok_or_else(|| EngineError::Device("dispatch larger than the limit".into()))?;
            let p = SobolParams {
                first_lo: first as u32,
                first_hi: (first >> 32) as u32,
                count: count as u32,
                groups_x: gx,
                ..base_params
            };
            ctx.queue.write_buffer(&sp, 0, bytemuck::bytes_of(&p));
            let bytes = count * words as u64 * 4;
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("mc_sobol"),
            });
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&k.pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            enc.copy_buffer_to_buffer(&out, 0, &staging, 0, bytes);
            let slice = staging.slice(..bytes);
            ctx.map_read(slice, ctx.queue.submit([enc.finish()]))?;
            {
                let view = slice
                    .get_mapped_range()
                    .map_err(|e| EngineError::Device(format!("reading back: {e}")))?;
                let view_words: &[u32] = bytemuck::cast_slice(&view);
                for w in view_words.chunks_exact(words) {
                    design.points.push(point(job, lo, hi, w));
                    design
                        .curves
                        .extend(w[SOBOL_WORDS..].iter().map(|&x| f32::from_bits(x) as f64));
                }
            }
            staging.unmap();
            first += ns;
        }
        Ok(design)
    })
}

/// One vector's words as a design point (a range end is the range's own f64 end).
fn point(job: &SobolJob, lo: f64, hi: f64, w: &[u32]) -> DesignPoint {
    let f = |k: usize| f32::from_bits(w[k]) as f64;
    let end = match w[6] {
        1 => Some(RangeEnd::Low),
        2 => Some(RangeEnd::High),
        _ => None,
    };
    let spot_wob = match (job.range, end) {
        (None, _) => f64::NAN,
        (Some(_), Some(RangeEnd::Low)) => lo,
        (Some(_), Some(RangeEnd::High)) => hi,
        (Some(_), None) => f(5),
    };
    DesignPoint {
        q: std::array::from_fn(f),
        spot_wob,
        end,
    }
}

impl GpuEngine {
    /// The `mc_sobol` pipeline, built (inside the error scopes) on first use.
    pub(super) fn sobol_kernel(&self) -> Result<&SobolKernel, EngineError> {
        if let Some(k) = self.sobol.get() {
            return Ok(k);
        }
        let k = self.ctx.scoped("building the Sobol design pipeline", || {
            Ok(SobolKernel::new(&self.ctx.device))
        })?;
        Ok(self.sobol.get_or_init(|| k))
    }
}

//! Host side of shaders/monte_carlo.wgsl, the GPU twin of engine::cpu::monte_carlo: the job's
//! inputs in the kernel's form, chunks of whole blocks (memory flat in the sample count), and
//! the reduction of what each chunk returns into an `McSummary`.
//!
//! Each block's f32 sums `sum (x - s32)`, `sum (x - s32)^2` (s32: the shift rounded to f32)
//! are moved to the f64 shift `s` exactly as algebra allows, `S1 = s1 + g d`,
//! `S2 = s2 + 2 d s1 + g d^2` with `d = s32 - s` and `g` the block's finite samples, and added
//! into the exact accumulators one block at a time, as the CPU adds its per-block f64 sums.
//! Bucket counts come back as u32 and are added into the u64 counts, read before any of them
//! can wrap (every 2^32 - 1 samples at most). How the blocks are cut into chunks does not
//! change a single bit of the result.

use std::ops::Range;

use bytemuck::{Pod, Zeroable};

use super::buffers::{buffer, buffer_init};
use super::context::Context;
pub use super::layout::McParams;
use super::{DispatchLimits, GpuEngine};
use crate::engine::mc::{McJob, McSummary, ETA_BINS, MC_BLOCK};
use crate::engine::EngineError;
use crate::numeric::reduce::{sketch_bucket, SKETCH_BUCKETS};
use crate::sample::dist::Dist;
use crate::sample::space::{LawShape, TABLE_K};

/// Invocations per workgroup of `mc_main` and `mc_draws`; one workgroup per block.
pub const MC_WG: u32 = 64;
/// Buckets per quantity of the workgroup-memory sketch window (shaders/monte_carlo.wgsl).
pub const MC_WINDOW: usize = 512;
/// Effective slots of the kernel: the 15 of `Space` before the table, and two table points.
pub const N_SLOTS: usize = 17;
/// u32 words per block in the kernel's output (and per sample in `mc_draws`).
pub const BLOCK_WORDS: usize = 22;
/// Blocks per chunk unless the limits demand fewer: 64 Mi samples, 1.4 MiB of block sums.
pub const TARGET_CHUNK_BLOCKS: u64 = 16384;
/// Most blocks between two readings of the u32 bucket counters: no count can reach 2^32.
pub const MAX_FLUSH_BLOCKS: u64 = u32::MAX as u64 / MC_BLOCK;

const LAW_FIXED: u32 = 0;
/// The power law evaluated per sample and WOB (McParams::law).
pub const LAW_POWER: u32 = 1;
const LAW_TABLE: u32 = 2;

const OBJECTIVE_ETA: u32 = 0;
const OBJECTIVE_ETA_FRAG: u32 = 1;

/// WGSL `McInput`: an uncertain input's effective slot and its law's parameters.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct McInput {
    pub slot: u32,
    pub kind: u32,
    pub p: [f32; 5],
    pub _pad0: u32,
}

impl McInput {
    /// The kernel's form of `dist` (parameters combined in f64, rounded once).
    pub fn of(slot: u32, dist: &Dist) -> McInput {
        let (kind, p) = match *dist {
            Dist::Uniform { lo, hi } => (0, [lo, hi - lo, 0.0, 0.0, 0.0]),
            Dist::Normal {
                mean,
                std,
                fa,
                floor,
            } => {
                // No infinity on the device: an untruncated normal has the lowest f32 as floor.
                let floor = if floor.is_finite() {
                    floor
                } else {
                    -(f32::MAX as f64)
                };
                (1, [mean, std, fa, 1.0 - fa, floor])
            }
            Dist::Lognormal { median, sigma } => (2, [median, sigma, 0.0, 0.0, 0.0]),
            Dist::Triangular { lo, mode, hi } => (
                3,
                [
                    lo,
                    hi,
                    (mode - lo) / (hi - lo),
                    (hi - lo) * (mode - lo),
                    (hi - lo) * (hi - mode),
                ],
            ),
        };
        McInput {
            slot,
            kind,
            p: p.map(|x| x as f32),
            _pad0: 0,
        }
    }
}

/// The layouts of `McParams` and `McInput`, for the test against naga's layout of the WGSL.
pub fn layouts() -> Vec<super::layout::StructLayout> {
    use std::mem::{offset_of, size_of};
    vec![
        (
            "McParams",
            size_of::<McParams>(),
            vec![
                ("shift_a", offset_of!(McParams, shift_a)),
                ("win_a", offset_of!(McParams, win_a)),
                ("shift_e", offset_of!(McParams, shift_e)),
                ("win_e", offset_of!(McParams, win_e)),
                ("key_lo", offset_of!(McParams, key_lo)),
                ("key_hi", offset_of!(McParams, key_hi)),
                ("first_block", offset_of!(McParams, first_block)),
                ("n_blocks", offset_of!(McParams, n_blocks)),
                ("n_lo", offset_of!(McParams, n_lo)),
                ("n_hi", offset_of!(McParams, n_hi)),
                ("groups_x", offset_of!(McParams, groups_x)),
                ("n_inputs", offset_of!(McParams, n_inputs)),
                ("law", offset_of!(McParams, law)),
                ("hole_from_bit", offset_of!(McParams, hole_from_bit)),
                ("stiffness", offset_of!(McParams, stiffness)),
                ("wob", offset_of!(McParams, wob)),
                ("table_t", offset_of!(McParams, table_t)),
                ("objective", offset_of!(McParams, objective)),
            ],
        ),
        (
            "McInput",
            size_of::<McInput>(),
            vec![
                ("slot", offset_of!(McInput, slot)),
                ("kind", offset_of!(McInput, kind)),
                ("p0", offset_of!(McInput, p)),
                ("p1", offset_of!(McInput, p) + 4),
                ("p2", offset_of!(McInput, p) + 8),
                ("p3", offset_of!(McInput, p) + 12),
                ("p4", offset_of!(McInput, p) + 16),
                ("_pad0", offset_of!(McInput, _pad0)),
            ],
        ),
    ]
}

/// `numeric::reduce::sketch_bucket` of an f32 from its own bits: the formula of
/// shaders/monte_carlo.wgsl `sketch_bucket`, kept here to test it against the f64 one.
pub fn sketch_bucket_f32(x: f32) -> usize {
    const LO: u32 = (127 - 48) << 8;
    const HI: u32 = (127 + 48) << 8;
    let b = x.to_bits();
    if b >= 0x8000_0000 || x.is_nan() {
        return 0;
    }
    let top = b >> 15;
    if top < LO {
        0
    } else if top >= HI {
        SKETCH_BUCKETS - 1
    } else {
        (top - LO) as usize + 1
    }
}

/// What the kernel needs of a job besides the chunk: parameters (chunk fields left at 0),
/// the uncertain inputs and the nominal effective slots.
pub struct McSetup {
    pub params: McParams,
    pub inputs: Vec<McInput>,
    pub base: [f32; N_SLOTS],
}

impl McSetup {
    pub fn new(job: &McJob) -> Result<McSetup, EngineError> {
        let space = &job.space;
        if job.blocks() > u32::MAX as u64 {
            return Err(EngineError::Unsupported(format!(
                "{} samples are more than the GPU kernel's 2^44: run them with --backend cpu \
                 or in shards (--shard)",
                job.n
            )));
        }
        let mut base = [0f32; N_SLOTS];
        for (s, b) in base.iter_mut().enumerate().take(TABLE_K) {
            *b = space.base.get(s).copied().unwrap_or(0.0) as f32;
        }
        // The stiffness law: fixed K (computed here in f64, as the CPU does once per block),
        // the power law per sample, or the table's two points around the WOB. The WOB is fixed,
        // so the table's segment and weight are too: table_interpolate's search, done once.
        let (law, stiffness, mut table_t) = (LAW_FIXED, space.stiffness(&space.base, job.wob), 0.0);
        let mut law = law;
        let mut table = None;
        if space.law_uncertain() {
            match &space.law {
                LawShape::Power => law = LAW_POWER,
                LawShape::Table { wob: w } => {
                    law = LAW_TABLE;
                    let n = w.len();
                    let (a, b, t) = if job.wob <= w[0] {
                        (0, 0, 0.0)
                    } else if job.wob >= w[n - 1] {
                        (n - 1, n - 1, 0.0)
                    } else {
                        let j = w.partition_point(|&v| v <= job.wob);
                        (j - 1, j, (job.wob - w[j - 1]) / (w[j] - w[j - 1]))
                    };
                    table_t = t;
                    base[15] = space.base[TABLE_K + a] as f32;
                    base[16] = space.base[TABLE_K + b] as f32;
                    table = Some((a, b));
                }
            }
        }
        let inputs: Vec<McInput> = space
            .uncertain
            .iter()
            .map(|u| {
                let slot = match table {
                    _ if u.slot < TABLE_K => u.slot,
                    Some((a, _)) if u.slot == TABLE_K + a => 15,
                    Some((_, b)) if u.slot == TABLE_K + b => 16,
                    _ => N_SLOTS, // not needed at this WOB
                };
                McInput::of(slot as u32, &u.dist)
            })
            .collect();
        let shift = job.shift.map(|s| s as f32);
        let win = shift.map(|s| {
            sketch_bucket(s as f64)
                .saturating_sub(MC_WINDOW / 2)
                .min(SKETCH_BUCKETS - MC_WINDOW) as u32
        });
        let [k_lo, k_hi] = job.key();
        let params = McParams {
            shift_a: [shift[0], shift[1], shift[2], shift[3]],
            win_a: [win[0], win[1], win[2], win[3]],
            shift_e: shift[4],
            win_e: win[4],
            key_lo: k_lo,
            key_hi: k_hi,
            n_lo: job.n as u32,
            n_hi: (job.n >> 32) as u32,
            n_inputs: inputs.len() as u32,
            law,
            hole_from_bit: space.hole_from_bit as u32,
            stiffness: stiffness as f32,
            wob: job.wob as f32,
            table_t: table_t as f32,
            objective: match job.objective {
                crate::model::Objective::Eta => OBJECTIVE_ETA,
                crate::model::Objective::EtaFrag => OBJECTIVE_ETA_FRAG,
            },
            ..Default::default()
        };
        Ok(McSetup {
            params,
            inputs,
            base,
        })
    }
}

/// The Monte Carlo pipelines: `mc_main` (reduction) and `mc_draws` (the draws, for tests).
pub struct McKernel {
    pub layout: wgpu::BindGroupLayout,
    pub main: wgpu::ComputePipeline,
    pub draws: wgpu::ComputePipeline,
}

/// Bytes of the sketch counters: five quantities of SKETCH_BUCKETS u32.
const SKETCH_BYTES: u64 = 5 * SKETCH_BUCKETS as u64 * 4;
const HIST_BYTES: u64 = ETA_BINS as u64 * 4;

impl McKernel {
    pub fn new(device: &wgpu::Device) -> McKernel {
        let kernel = super::pipelines::Kernel::MonteCarlo;
        let (layout, pl) = kernel.layouts(device);
        let module = kernel.module(device);
        let pipe = |entry: &str| kernel.compute_pipeline(device, &pl, &module, entry, entry);
        McKernel {
            main: pipe("mc_main"),
            draws: pipe("mc_draws"),
            layout,
        }
    }
}

/// The job's constant buffers and the shared counters.
struct JobBuffers {
    inputs: wgpu::Buffer,
    base: wgpu::Buffer,
    sketch: wgpu::Buffer,
    hist: wgpu::Buffer,
}

impl JobBuffers {
    fn new(device: &wgpu::Device, setup: &McSetup) -> JobBuffers {
        use wgpu::BufferUsages as U;
        let inputs = if setup.inputs.is_empty() {
            vec![McInput::default()]
        } else {
            setup.inputs.clone()
        };
        JobBuffers {
            inputs: buffer_init(
                device,
                "mc inputs",
                bytemuck::cast_slice(&inputs),
                U::STORAGE,
            ),
            base: buffer_init(
                device,
                "mc base",
                bytemuck::cast_slice(&setup.base),
                U::STORAGE,
            ),
            sketch: buffer(
                device,
                "mc sketch",
                SKETCH_BYTES,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            ),
            hist: buffer(
                device,
                "mc hist",
                HIST_BYTES,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            ),
        }
    }

    fn bind(
        &self,
        device: &wgpu::Device,
        k: &McKernel,
        params: &wgpu::Buffer,
        out: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        fn e(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: b.as_entire_binding(),
            }
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("monte_carlo"),
            layout: &k.layout,
            entries: &[
                e(8, params),
                e(9, &self.inputs),
                e(10, &self.base),
                e(11, out),
                e(12, &self.sketch),
                e(13, &self.hist),
            ],
        })
    }
}

/// One in-flight chunk's buffers.
struct Slot {
    params: wgpu::Buffer,
    out: wgpu::Buffer,
    staging: wgpu::Buffer,
    bind: wgpu::BindGroup,
}

/// Workgroups `(x, y)` covering `groups` in a 2D dispatch; None past the limit.
fn grid(groups: u32, max_per_dim: u32) -> Option<(u32, u32)> {
    let x = groups.clamp(1, max_per_dim.max(1));
    let y = groups.div_ceil(x).max(1);
    (y <= max_per_dim).then_some((x, y))
}

/// Blocks per chunk: `target`, within one storage binding, one 2D dispatch and one reading of
/// the counters.
fn chunk_blocks(limits: &DispatchLimits, target: u64) -> u64 {
    let by_memory = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size)
        / (BLOCK_WORDS as u64 * 4);
    let d = limits.max_workgroups_per_dimension.max(1) as u64;
    // No chunk so large that one bucket could count 2^32 samples before it is read.
    target.min(by_memory).min(d * d).clamp(1, MAX_FLUSH_BLOCKS)
}

/// Adds the per-block words of `n` blocks into `s` (see the module notes).
fn add_blocks(s: &mut McSummary, words: &[u32], shift32: &[f32; 5]) {
    let d: [f64; 5] = std::array::from_fn(|q| shift32[q] as f64 - s.shift[q]);
    for w in words.chunks_exact(BLOCK_WORDS) {
        let f = |k: usize| f32::from_bits(w[k]) as f64;
        let (good, bad) = (w[20] as u64, w[21] as u64);
        s.nonfinite += bad;
        if good == 0 {
            continue;
        }
        s.n += good;
        let g = good as f64;
        for (q, a) in s.quantities.iter_mut().enumerate() {
            let (s1, s2) = (f(q), f(5 + q));
            a.s1.add(s1 + g * d[q]);
            a.s2.add(s2 + 2.0 * d[q] * s1 + g * d[q] * d[q]);
            a.min = a.min.min(f(10 + q));
            a.max = a.max.max(f(15 + q));
        }
    }
}

/// Twin of engine::cpu::monte_carlo on the device: the summary of blocks `blocks` of `job`.
pub fn run(
    ctx: &Context,
    k: &McKernel,
    limits: &DispatchLimits,
    target_blocks: u64,
    flush_blocks: u64,
    job: &McJob,
    blocks: Range<u64>,
) -> Result<McSummary, EngineError> {
    let blocks = blocks.start..blocks.end.min(job.blocks());
    let mut summary = job.empty_summary();
    if blocks.is_empty() {
        return Ok(summary);
    }
    let setup = McSetup::new(job)?;
    let bind_max = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    if SKETCH_BYTES > bind_max {
        return Err(EngineError::Unsupported(format!(
            "the Monte Carlo sketch ({} KiB) does not fit one GPU storage binding here: run it \
             with --backend cpu",
            SKETCH_BYTES / 1024
        )));
    }
    let per = chunk_blocks(limits, target_blocks);
    // Whole chunks between two readings of the u32 counters (each holds fewer than 2^32).
    let chunks_per_flush = (flush_blocks.min(MAX_FLUSH_BLOCKS) / per).max(1);
    let shift32 = [
        setup.params.shift_a[0],
        setup.params.shift_a[1],
        setup.params.shift_a[2],
        setup.params.shift_a[3],
        setup.params.shift_e,
    ];
    ctx.scoped("monte_carlo", || {
        let device = &ctx.device;
        use wgpu::BufferUsages as U;
        let jb = JobBuffers::new(device, &setup);
        let out_bytes = per * BLOCK_WORDS as u64 * 4;
        let slots: Vec<Slot> = (0..2)
            .map(|_| {
                let params = buffer(
                    device,
                    "mc params",
                    std::mem::size_of::<McParams>() as u64,
                    U::UNIFORM | U::COPY_DST,
                );
                let out = buffer(device, "mc blocks", out_bytes, U::STORAGE | U::COPY_SRC);
                let staging = buffer(device, "mc staging", out_bytes, U::MAP_READ | U::COPY_DST);
                let bind = jb.bind(device, k, &params, &out);
                Slot {
                    params,
                    out,
                    staging,
                    bind,
                }
            })
            .collect();
        let counts = buffer(
            device,
            "mc counts",
            SKETCH_BYTES + HIST_BYTES,
            U::MAP_READ | U::COPY_DST,
        );
        let mut enc = device.create_command_encoder(&Default::default());
        enc.clear_buffer(&jb.sketch, 0, None);
        enc.clear_buffer(&jb.hist, 0, None);
        ctx.queue.submit([enc.finish()]);

        let plan: Vec<(u64, u64)> = (blocks.start..blocks.end)
            .step_by(per as usize)
            .map(|b| (b, per.min(blocks.end - b)))
            .collect();
        let submit = |c: usize| -> Result<wgpu::SubmissionIndex, EngineError> {
            let (first, nb) = plan[c];
            let slot = &slots[c % 2];
            let (gx, gy) =
                grid(nb as u32, limits.max_workgroups_per_dimension).ok_or_else(|| {
                    EngineError::Device("chunk larger than the dispatch limit".into())
                })?;
            let p = McParams {
                first_block: first as u32,
                n_blocks: nb as u32,
                groups_x: gx,
                ..setup.params
            };
            ctx.queue
                .write_buffer(&slot.params, 0, bytemuck::bytes_of(&p));
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("monte_carlo"),
            });
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&k.main);
                pass.set_bind_group(0, &slot.bind, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            enc.copy_buffer_to_buffer(&slot.out, 0, &slot.staging, 0, nb * BLOCK_WORDS as u64 * 4);
            Ok(ctx.queue.submit([enc.finish()]))
        };
        // Reads the counters into the summary and clears them (after everything submitted).
        let flush = |s: &mut McSummary| -> Result<(), EngineError> {
            let mut enc = device.create_command_encoder(&Default::default());
            enc.copy_buffer_to_buffer(&jb.sketch, 0, &counts, 0, SKETCH_BYTES);
            enc.copy_buffer_to_buffer(&jb.hist, 0, &counts, SKETCH_BYTES, HIST_BYTES);
            enc.clear_buffer(&jb.sketch, 0, None);
            enc.clear_buffer(&jb.hist, 0, None);
            let slice = counts.slice(..);
            ctx.map_read(slice, ctx.queue.submit([enc.finish()]))?;
            {
                let view = slice
                    .get_mapped_range()
                    .map_err(|e| EngineError::Device(format!("reading back: {e}")))?;
                let c: &[u32] = bytemuck::cast_slice(&view);
                let (sk, hi) = c.split_at(5 * SKETCH_BUCKETS);
                for (q, a) in s.quantities.iter_mut().enumerate() {
                    for (dst, &x) in a.sketch.counts.iter_mut().zip(&sk[q * SKETCH_BUCKETS..]) {
                        *dst += x as u64;
                    }
                }
                for (dst, &x) in s.eta_hist.counts.iter_mut().zip(hi) {
                    *dst += x as u64;
                }
            }
            counts.unmap();
            Ok(())
        };
        let mut pending = Some(submit(0)?);
        for c in 0..plan.len() {
            let this = pending
                .take()
                .ok_or_else(|| EngineError::Device(format!("chunk {c} was never submitted")))?;
            // Chunk c+1 computes while chunk c is read, unless the counters are due first.
            let due = ((c + 1) as u64).is_multiple_of(chunks_per_flush);
            if c + 1 < plan.len() && !due {
                pending = Some(submit(c + 1)?);
            }
            let nb = plan[c].1;
            let slot = &slots[c % 2];
            let slice = slot.staging.slice(..nb * BLOCK_WORDS as u64 * 4);
            ctx.map_read(slice, this)?;
            {
                let view = slice
                    .get_mapped_range()
                    .map_err(|e| EngineError::Device(format!("reading back: {e}")))?;
                add_blocks(&mut summary, bytemuck::cast_slice(&view), &shift32);
            }
            slot.staging.unmap();
            if due || c + 1 == plan.len() {
                flush(&mut summary)?;
                if c + 1 < plan.len() {
                    pending = Some(submit(c + 1)?);
                }
            }
        }
        Ok(summary)
    })
}

/// The draws of one sample on the device: its effective slots and its five quantities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceSample {
    pub slots: [f32; N_SLOTS],
    pub q: [f32; 5],
}

impl GpuEngine {
    /// The Monte Carlo pipelines, built (inside the error scopes) on first use.
    pub(super) fn mc_kernel(&self) -> Result<&McKernel, EngineError> {
        if let Some(k) = self.mc.get() {
            return Ok(k);
        }
        let k = self.ctx.scoped("building the Monte Carlo pipelines", || {
            Ok(McKernel::new(&self.ctx.device))
        })?;
        Ok(self.mc.get_or_init(|| k))
    }

    /// Samples `first_block * MC_BLOCK ..` (`count` of them) of `job` as the kernel draws
    /// and evaluates them (`mc_draws`), for the cross-checks against the CPU.
    pub fn mc_draws(
        &self,
        job: &McJob,
        first_block: u32,
        count: u32,
    ) -> Result<Vec<DeviceSample>, EngineError> {
        let setup = McSetup::new(job)?;
        let kernel = self.mc_kernel()?;
        let ctx = &self.ctx;
        let (gx, gy) = grid(
            count.div_ceil(MC_WG),
            self.limits.max_workgroups_per_dimension,
        )
        .ok_or_else(|| EngineError::Unsupported("too many samples for mc_draws".into()))?;
        ctx.scoped("mc_draws", || {
            let device = &ctx.device;
            use wgpu::BufferUsages as U;
            let jb = JobBuffers::new(device, &setup);
            let p = McParams {
                first_block,
                n_lo: count,
                groups_x: gx,
                ..setup.params
            };
            let params = buffer_init(device, "mc params", bytemuck::bytes_of(&p), U::UNIFORM);
            let bytes = count.max(1) as u64 * BLOCK_WORDS as u64 * 4;
            let out = buffer(device, "mc draws", bytes, U::STORAGE | U::COPY_SRC);
            let staging = buffer(device, "mc staging", bytes, U::MAP_READ | U::COPY_DST);
            let bind = jb.bind(device, kernel, &params, &out);
            let mut enc = device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&kernel.draws);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            enc.copy_buffer_to_buffer(&out, 0, &staging, 0, bytes);
            let slice = staging.slice(..);
            ctx.map_read(slice, ctx.queue.submit([enc.finish()]))?;
            let v: Vec<u32> = bytemuck::cast_slice(
                &slice
                    .get_mapped_range()
                    .map_err(|e| EngineError::Device(format!("reading back: {e}")))?,
            )
            .to_vec();
            staging.unmap();
            Ok(v.chunks_exact(BLOCK_WORDS)
                .take(count as usize)
                .map(|w| DeviceSample {
                    slots: std::array::from_fn(|k| f32::from_bits(w[k])),
                    q: std::array::from_fn(|k| f32::from_bits(w[N_SLOTS + k])),
                })
                .collect())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_sketch_bucket_is_the_f64_bucket_of_the_same_value() {
        // Every exponent of f32 and a spread of mantissas, plus the special values.
        let mut checked = 0;
        for e in 0..=255u32 {
            for m in [0u32, 1, 0x7fff, 0x8000, 0x12_3456, 0x40_0000, 0x7f_ffff] {
                for sign in [0u32, 1] {
                    let x = f32::from_bits(sign << 31 | e << 23 | m);
                    if x.is_nan() {
                        continue;
                    }
                    assert_eq!(
                        sketch_bucket_f32(x),
                        sketch_bucket(x as f64),
                        "{x:e} ({:#x})",
                        x.to_bits()
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 3000);
    }

    #[test]
    fn chunk_plan_respects_the_limits() {
        let l = DispatchLimits {
            max_workgroups_per_dimension: 3,
            max_storage_buffer_binding_size: 88 * 5,
            max_buffer_size: 1 << 30,
            max_texture_dimension_2d: 16,
        };
        assert_eq!(chunk_blocks(&l, 1000), 5);
        let big = DispatchLimits {
            max_workgroups_per_dimension: 65535,
            max_storage_buffer_binding_size: u64::MAX / 2,
            max_buffer_size: u64::MAX / 2,
            ..l
        };
        assert_eq!(chunk_blocks(&big, u64::MAX), MAX_FLUSH_BLOCKS);
        assert_eq!(grid(5, 3), Some((3, 2)));
        assert_eq!(grid(10, 3), None);
        assert_eq!(grid(1, 65535), Some((1, 1)));
    }
}

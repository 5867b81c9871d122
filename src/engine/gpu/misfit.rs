//! The misfit kernel on the device (shaders/misfit.wgsl; CPU twin engine::misfit): the
//! incident wave and the targets uploaded once, the grid's cases in chunks (the per-case
//! state between segments, up to 34 vec4, bounds a chunk), each chunk as segments of the
//! node table (one dispatch each, as the transient kernel), then (misfit, shift) read back.

use super::buffers::{buffer, buffer_init};
use super::chunk::{chunks, dispatch_size, DispatchLimits};
use super::context::Context;
use super::layout::{MisfitParams, Params};
use super::pipelines::MisfitPipeline;
use crate::engine::misfit::{MisfitJob, MisfitMap, MAX_SHIFTS};
use crate::engine::EngineError;

/// Most bytes of per-case state one chunk keeps on the device.
pub const MAX_STATE_BYTES: u64 = 128 << 20;

/// Runs `job` on the device; `target_chunk` caps the cases per chunk, `per_segment` the
/// steps per dispatch.
pub fn misfit(
    ctx: &Context,
    pipe: &MisfitPipeline,
    limits: &DispatchLimits,
    target_chunk: u64,
    per_segment: usize,
    job: &MisfitJob,
) -> Result<MisfitMap, EngineError> {
    let g = job.grid;
    let total = g.len() as u64;
    let n = job.incident.len();
    let ns = job.shifts.clamp(1, MAX_SHIFTS);
    if total == 0 {
        return Ok(MisfitMap {
            misfit: Vec::new(),
            shift: Vec::new(),
        });
    }
    if n == 0 || job.targets.len() < ns * n {
        return Err(EngineError::Unsupported(format!(
            "misfit: {} targets for {ns} shifts of {n} nodes",
            job.targets.len()
        )));
    }
    let segments = MisfitParams::segments(job, per_segment);
    let state_bytes = segments[0].state_vec4() * 16;
    let binding = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    if (ns * n * 4) as u64 > binding || n > u32::MAX as usize / (ns + 1) {
        return Err(EngineError::Unsupported(format!(
            "a record of {n} nodes x {ns} shifts does not fit one GPU storage binding: run it \
             with --backend cpu"
        )));
    }
    let per_chunk =
        limits.chunk_cases(state_bytes, target_chunk.min(MAX_STATE_BYTES / state_bytes));
    if g.kappa.n as u64 + per_chunk > u32::MAX as u64 || g.lambda.n as u64 > u32::MAX as u64 {
        return Err(EngineError::TooLarge {
            what: format!("a grid of {} x {} cases on the GPU", g.lambda.n, g.kappa.n),
            needed: crate::engine::Bytes(total * 8),
            available: crate::engine::Bytes(u32::MAX as u64 * 8),
        });
    }
    crate::engine::check_host_memory(&format!("reading back {total} misfits"), total * 8)?;
    let align = ctx.limits.min_uniform_buffer_offset_alignment.max(1) as u64;
    let stride = (std::mem::size_of::<MisfitParams>() as u64).div_ceil(align) * align;
    ctx.scoped("misfit", || {
        let device = &ctx.device;
        let mut table = vec![0u8; segments.len() * stride as usize];
        for (i, sp) in segments.iter().enumerate() {
            let at = i * stride as usize;
            table[at..at + std::mem::size_of::<MisfitParams>()]
                .copy_from_slice(bytemuck::bytes_of(sp));
        }
        use wgpu::BufferUsages as U;
        let init = |label, contents: &[u8], usage| buffer_init(device, label, contents, usage);
        let seg_params = init("misfit segments", &table, U::UNIFORM);
        let inc: Vec<f32> = job.incident.iter().map(|&v| v as f32).collect();
        let tgt: Vec<f32> = job.targets[..ns * n].iter().map(|&v| v as f32).collect();
        let inc = init("incident", bytemuck::cast_slice(&inc), U::STORAGE);
        let tgt = init("targets", bytemuck::cast_slice(&tgt), U::STORAGE);
        let buf = |label, size, usage| buffer(device, label, size, usage);
        let params = buf(
            "params",
            std::mem::size_of::<Params>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let state = buf("misfit state", per_chunk * state_bytes, U::STORAGE);
        let out = buf("misfit out", per_chunk * 8, U::STORAGE | U::COPY_SRC);
        let staging = buf("misfit staging", per_chunk * 8, U::MAP_READ | U::COPY_DST);
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("misfit"),
            layout: &pipe.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &seg_params,
                        offset: 0,
                        size: std::num::NonZeroU64::new(std::mem::size_of::<MisfitParams>() as u64),
                    }),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: inc.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: tgt.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: state.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: out.as_entire_binding(),
                },
            ],
        });
        let mut misfit = vec![0f32; total as usize];
        let mut shift = vec![0u32; total as usize];
        for (first, count) in chunks(total, per_chunk) {
            let (gx, gy, row) = dispatch_size(count as u32, limits.max_workgroups_per_dimension)
                .ok_or_else(|| {
                    EngineError::Device("chunk larger than the dispatch limit".into())
                })?;
            let p = Params::grid(&g, first, count as u32, row, 0);
            ctx.queue.write_buffer(&params, 0, bytemuck::bytes_of(&p));
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("misfit"),
            });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("misfit"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&pipe.pipeline);
                // The segments in order; each dispatch sees the state the previous wrote.
                for seg in 0..segments.len() as u64 {
                    pass.set_bind_group(0, &bind, &[(seg * stride) as u32]);
                    pass.dispatch_workgroups(gx, gy, 1);
                }
            }
            enc.copy_buffer_to_buffer(&out, 0, &staging, 0, count * 8);
            let sub = ctx.queue.submit([enc.finish()]);
            let slice = staging.slice(..count * 8);
            ctx.map_read(slice, sub)?;
            {
                let view = slice
                    .get_mapped_range()
                    .map_err(|e| EngineError::Device(format!("reading back: {e}")))?;
                let words: &[[u32; 2]] = bytemuck::cast_slice(&view);
                let (a, b) = (first as usize, (first + count) as usize);
                for ((m, s), w) in misfit[a..b].iter_mut().zip(&mut shift[a..b]).zip(words) {
                    *m = f32::from_bits(w[0]);
                    *s = w[1];
                }
            }
            staging.unmap();
        }
        Ok(MisfitMap { misfit, shift })
    })
}

//! The per-case kernels over any number of cases: chunks sized to the limits, two slots
//! that ping-pong so that the readback of chunk k overlaps the computation of chunk k+1.
//! The transient kernel runs each chunk as a sequence of segments of the node table (one
//! dispatch each, its state kept on the device in between; shaders/transient.wgsl says why).

use super::buffers::{buffer, buffer_init};
use super::chunk::{chunks, dispatch_size, DispatchLimits};
use super::context::Context;
use super::layout::{Params, TransientParams, Q_ALL, Q_ALL_WIDTH, TRANSIENT_STATE_WORDS};
use super::pipelines::ClosedFormPipeline;
use crate::engine::{Batch, Cases, EngineError};

/// Bytes a chunk's largest per-case buffer takes: the f32 output, a list's (kappa, lambda),
/// or the transient kernel's state.
fn bytes_per_case(batch: &Batch, transient: bool) -> u64 {
    let input = match batch.cases {
        Cases::Grid(_) => 4,
        Cases::List(_) => 8,
    };
    if transient {
        input.max(TRANSIENT_STATE_WORDS * 4)
    } else {
        input
    }
}

/// What the transient kernel shares across a batch: the segments' parameters (one per
/// `stride` bytes, bound at a dynamic offset), the node tables one after the other, and
/// each table's (first node, node count).
pub struct TransientInputs {
    pub params: wgpu::Buffer,
    pub segments: u32,
    pub stride: u64,
    pub nodes: wgpu::Buffer,
    pub tables: wgpu::Buffer,
}

/// The buffers of one in-flight chunk.
struct Slot {
    params: wgpu::Buffer,
    cases: wgpu::Buffer,
    out: wgpu::Buffer,
    /// The transient kernel's per-case state (held by the bind group; kept for clarity).
    _state: Option<wgpu::Buffer>,
    staging: Option<wgpu::Buffer>,
    bind: wgpu::BindGroup,
}

impl Slot {
    fn new(
        device: &wgpu::Device,
        pipe: &ClosedFormPipeline,
        per_chunk: u64,
        width: u64,
        list: bool,
        readback: bool,
        extra: Option<&TransientInputs>,
    ) -> Slot {
        let buf = |label, size, usage| buffer(device, label, size, usage);
        use wgpu::BufferUsages as U;
        let params = buf(
            "params",
            std::mem::size_of::<Params>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let cases = buf(
            "cases",
            if list { per_chunk * 8 } else { 8 },
            U::STORAGE | U::COPY_DST,
        );
        let out = buf("out", per_chunk * 4 * width, U::STORAGE | U::COPY_SRC);
        let staging =
            readback.then(|| buf("staging", per_chunk * 4 * width, U::MAP_READ | U::COPY_DST));
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: params.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: cases.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: out.as_entire_binding(),
            },
        ];
        let state = extra.map(|_| {
            buf(
                "transient state",
                per_chunk * TRANSIENT_STATE_WORDS * 4,
                U::STORAGE,
            )
        });
        if let (Some(x), Some(state)) = (extra, &state) {
            entries.push(wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &x.params,
                    offset: 0,
                    size: std::num::NonZeroU64::new(std::mem::size_of::<TransientParams>() as u64),
                }),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: 4,
                resource: x.nodes.as_entire_binding(),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: 5,
                resource: state.as_entire_binding(),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: 6,
                resource: x.tables.as_entire_binding(),
            });
        }
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("kernel"),
            layout: &pipe.layout,
            entries: &entries,
        });
        Slot {
            params,
            cases,
            out,
            _state: state,
            staging,
            bind,
        }
    }
}

/// Timestamp queries around each compute pass (bench: kernel time).
struct Timer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
}

impl Timer {
    fn new(device: &wgpu::Device) -> Timer {
        let set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("kernel time"),
            ty: wgpu::QueryType::Timestamp,
            count: 2,
        });
        let b = |usage| buffer(device, "timestamps", 16, usage);
        use wgpu::BufferUsages as U;
        Timer {
            set,
            resolve: b(U::QUERY_RESOLVE | U::COPY_SRC),
            read: b(U::MAP_READ | U::COPY_DST),
        }
    }
}

/// Runs the closed form of `batch`. With `out`, the values are read back into it (its
/// length is the batch's); without, only the kernels run, and with `timer` the summed kernel
/// time in seconds (timestamp queries) is returned.
pub fn closed_form(
    ctx: &Context,
    pipe: &ClosedFormPipeline,
    limits: &DispatchLimits,
    target_chunk: u64,
    batch: &Batch,
    out: Option<&mut [f32]>,
    timed: bool,
) -> Result<Option<f64>, EngineError> {
    run(
        ctx,
        pipe,
        limits,
        target_chunk,
        batch,
        out,
        timed,
        None,
        false,
    )
}

/// Nodes that one storage binding of the transient kernel's tables holds.
pub fn table_capacity(limits: &DispatchLimits) -> usize {
    let bytes = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    (bytes / 8).min(u32::MAX as u64 / 2) as usize
}

/// Runs the transient kernel (shaders/transient.wgsl) of `batch` (one pass): `incs` is one
/// incident wave for the whole batch, or one per grid row (the rows of a swept pulse
/// parameter). The tables are uploaded once, packed one after the other, then each chunk
/// runs as segments of at most `per_segment` steps of the longest table, one dispatch each.
#[allow(clippy::too_many_arguments)]
pub fn transient(
    ctx: &Context,
    pipe: &super::pipelines::TransientPipeline,
    limits: &DispatchLimits,
    target_chunk: u64,
    per_segment: usize,
    batch: &Batch,
    incs: &[crate::model::Incident],
    out: Option<&mut [f32]>,
    timed: bool,
) -> Result<Option<f64>, EngineError> {
    transient_tables(
        ctx,
        pipe,
        limits,
        target_chunk,
        per_segment,
        batch,
        incs,
        None,
        false,
        out,
        timed,
    )
}

/// [`transient`] where case `i` of a list batch runs on the table `incs[case_table[i]]`
/// (`case_table` None: as [`transient`]), each distinct table uploaded once. With `all`,
/// every quantity of each case is written, [`Q_ALL_WIDTH`] values per case in `out`, the
/// batch's quantity unused.
#[allow(clippy::too_many_arguments)]
pub fn transient_tables(
    ctx: &Context,
    pipe: &super::pipelines::TransientPipeline,
    limits: &DispatchLimits,
    target_chunk: u64,
    per_segment: usize,
    batch: &Batch,
    incs: &[crate::model::Incident],
    case_table: Option<&[u32]>,
    all: bool,
    out: Option<&mut [f32]>,
    timed: bool,
) -> Result<Option<f64>, EngineError> {
    let total: usize = incs.iter().map(|inc| inc.t.len()).sum();
    if total.max(1) > table_capacity(limits) {
        return Err(EngineError::Unsupported(format!(
            "an incident wave of {total} nodes does not fit one GPU storage binding: run it with --backend cpu"
        )));
    }
    let mut nodes: Vec<[f32; 2]> = Vec::with_capacity(total);
    let mut tables: Vec<[u32; 2]> = Vec::with_capacity(incs.len().max(1));
    for inc in incs {
        tables.push([nodes.len() as u32, inc.t.len() as u32]);
        nodes.extend(
            inc.t
                .iter()
                .zip(&inc.f)
                .map(|(&t, &f)| [t as f32, f as f32]),
        );
    }
    if let Some(which) = case_table {
        if !matches!(batch.cases, Cases::List(_)) || which.len() != batch.len() {
            return Err(EngineError::Device(
                "per-case tables need a list batch with one table index per case".into(),
            ));
        }
        let per_table = tables;
        tables = which
            .iter()
            .map(|&i| per_table.get(i as usize).copied().unwrap_or([0, 0]))
            .collect();
    }
    if tables.is_empty() {
        tables.push([0, 0]);
    }
    let longest = incs.iter().map(|inc| inc.t.len()).max().unwrap_or(0);
    let segments = TransientParams::segments(batch.model.gamma, longest, per_segment);
    let align = ctx.limits.min_uniform_buffer_offset_alignment.max(1) as u64;
    let stride = (std::mem::size_of::<TransientParams>() as u64).div_ceil(align) * align;
    let inputs = ctx.scoped("transient inputs", || {
        let mut table = vec![0u8; segments.len() * stride as usize];
        for (i, sp) in segments.iter().enumerate() {
            let at = i * stride as usize;
            table[at..at + std::mem::size_of::<TransientParams>()]
                .copy_from_slice(bytemuck::bytes_of(sp));
        }
        let params = buffer_init(
            &ctx.device,
            "transient segments",
            &table,
            wgpu::BufferUsages::UNIFORM,
        );
        let data: Vec<[f32; 2]> = if nodes.is_empty() {
            vec![[0.0; 2]]
        } else {
            nodes.clone()
        };
        let nodes = buffer_init(
            &ctx.device,
            "incident nodes",
            bytemuck::cast_slice(&data),
            wgpu::BufferUsages::STORAGE,
        );
        let tables = buffer_init(
            &ctx.device,
            "incident tables",
            bytemuck::cast_slice(&tables),
            wgpu::BufferUsages::STORAGE,
        );
        Ok(TransientInputs {
            params,
            segments: segments.len() as u32,
            stride,
            nodes,
            tables,
        })
    })?;
    run(
        ctx,
        pipe,
        limits,
        target_chunk,
        batch,
        out,
        timed,
        Some(&inputs),
        all,
    )
}

#[allow(clippy::too_many_arguments)]
fn run(
    ctx: &Context,
    pipe: &ClosedFormPipeline,
    limits: &DispatchLimits,
    target_chunk: u64,
    batch: &Batch,
    mut out: Option<&mut [f32]>,
    timed: bool,
    extra: Option<&TransientInputs>,
    all: bool,
) -> Result<Option<f64>, EngineError> {
    let total = batch.len() as u64;
    // f32 values written per case.
    let width = if all { Q_ALL_WIDTH } else { 1 };
    if total == 0 {
        return Ok(None);
    }
    // (No larger than the batch: a small batch, such as one row of a swept pulse parameter,
    // allocates only what it uses.)
    let per_chunk = limits
        .chunk_cases(
            bytes_per_case(batch, extra.is_some()).max(4 * width),
            target_chunk,
        )
        .min(total);
    if let Cases::Grid(g) = &batch.cases {
        // first_col + local and the axis counts are u32 on the device.
        if g.kappa.n as u64 + per_chunk > u32::MAX as u64 || g.lambda.n as u64 > u32::MAX as u64 {
            return Err(EngineError::TooLarge {
                what: format!("a grid of {} x {} cases on the GPU", g.lambda.n, g.kappa.n),
                needed: crate::engine::Bytes(total * 4),
                available: crate::engine::Bytes(u32::MAX as u64 * 4),
            });
        }
    }
    // Buffer creation, too, inside the error scopes: an allocation the device refuses
    // comes back as an error.
    ctx.scoped("closed_form", || {
        let device = &ctx.device;
        let list = matches!(batch.cases, Cases::List(_));
        let readback = out.is_some();
        let slots: Vec<Slot> = (0..2)
            .map(|_| Slot::new(device, pipe, per_chunk, width, list, readback, extra))
            .collect();
        let timer = (timed && ctx.timestamps).then(|| Timer::new(device));
        let period_ns = ctx.queue.get_timestamp_period() as f64;
        let plan: Vec<(u64, u64)> = chunks(total, per_chunk).collect();
        let q = if all { Q_ALL } else { batch.quantity.id() };

        // Records and submits chunk k into its slot; returns the submission.
        let submit = |k: usize| -> Result<wgpu::SubmissionIndex, EngineError> {
            let (first, count) = plan[k];
            let slot = &slots[k % 2];
            let (gx, gy, stride) = dispatch_size(count as u32, limits.max_workgroups_per_dimension)
                .ok_or_else(|| {
                    EngineError::Device("chunk larger than the dispatch limit".into())
                })?;
            let params = match &batch.cases {
                Cases::Grid(g) => Params::grid(g, first, count as u32, stride, q),
                Cases::List(l) => {
                    let cases: Vec<[f32; 2]> = l[first as usize..(first + count) as usize]
                        .iter()
                        .map(|c| [c.kappa as f32, c.lambda as f32])
                        .collect();
                    ctx.queue
                        .write_buffer(&slot.cases, 0, bytemuck::cast_slice(&cases));
                    Params::list(first, count as u32, stride, q)
                }
            };
            ctx.queue
                .write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("closed_form"),
            });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("closed_form"),
                    timestamp_writes: timer.as_ref().map(|t| wgpu::ComputePassTimestampWrites {
                        query_set: &t.set,
                        beginning_of_pass_write_index: Some(0),
                        end_of_pass_write_index: Some(1),
                    }),
                });
                pass.set_pipeline(&pipe.pipeline);
                match extra {
                    None => {
                        pass.set_bind_group(0, &slot.bind, &[]);
                        pass.dispatch_workgroups(gx, gy, 1);
                    }
                    // The segments in order; each dispatch sees the state the previous wrote.
                    Some(x) => {
                        for seg in 0..x.segments {
                            let offset = seg as u64 * x.stride;
                            pass.set_bind_group(0, &slot.bind, &[offset as u32]);
                            pass.dispatch_workgroups(gx, gy, 1);
                        }
                    }
                }
            }
            if let Some(staging) = &slot.staging {
                enc.copy_buffer_to_buffer(&slot.out, 0, staging, 0, count * 4 * width);
            }
            if let Some(t) = &timer {
                enc.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
                enc.copy_buffer_to_buffer(&t.resolve, 0, &t.read, 0, 16);
            }
            Ok(ctx.queue.submit([enc.finish()]))
        };
        let mut kernel_s = 0.0;
        let mut pending = Some(submit(0)?);
        for k in 0..plan.len() {
            let Some(this) = pending.take() else {
                return Err(EngineError::Device(format!(
                    "chunk {k} was never submitted"
                )));
            };
            // Queue chunk k+1 (into the other slot, whose readback finished) before
            // waiting for chunk k: the device computes while the host copies. Timed runs
            // read each chunk's timestamps first, so they stay serial.
            if timer.is_none() && k + 1 < plan.len() {
                pending = Some(submit(k + 1)?);
            }
            let (first, count) = plan[k];
            match (&slots[k % 2].staging, out.as_deref_mut()) {
                (Some(staging), Some(dst)) => {
                    let slice = staging.slice(..count * 4 * width);
                    ctx.map_read(slice, this)?;
                    {
                        let view = slice
                            .get_mapped_range()
                            .map_err(|e| EngineError::Device(format!("reading back: {e}")))?;
                        dst[(first * width) as usize..((first + count) * width) as usize]
                            .copy_from_slice(bytemuck::cast_slice(&view));
                    }
                    staging.unmap();
                }
                _ => ctx.wait(this)?,
            }
            if let Some(t) = &timer {
                let slice = t.read.slice(..);
                ctx.map_read(slice, ctx.queue.submit([]))?;
                {
                    let view = slice
                        .get_mapped_range()
                        .map_err(|e| EngineError::Device(format!("timestamps: {e}")))?;
                    let ts: &[u64] = bytemuck::cast_slice(&view);
                    kernel_s += ts[1].saturating_sub(ts[0]) as f64 * period_ns * 1e-9;
                }
                t.read.unmap();
                if k + 1 < plan.len() {
                    pending = Some(submit(k + 1)?);
                }
            }
        }
        Ok(timer.is_some().then_some(kernel_s))
    })
}

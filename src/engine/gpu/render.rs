//! The heatmap render pass (shaders/heatmap.wgsl): values uploaded tile by tile into an
//! R32Float texture, coloured through the LUT texture into an RGBA8 target, copied out with
//! 256-byte aligned rows. CPU twin: render::heatmap.

use super::buffers::buffer;
use super::chunk::{tile_size, DispatchLimits};
use super::context::Context;
use super::layout::HeatParams;
use super::pipelines::{HeatmapPipeline, IMAGE_FORMAT, VALUE_FORMAT};
use crate::engine::heatmap::{ColorScale, NAN_COLOR};
use crate::engine::EngineError;

/// Pixels per tile at most (a 4096 x 4096 map is one tile; larger ones are cut in bands).
pub const TILE_PIXELS: u64 = 1 << 24;

fn texture(
    device: &wgpu::Device,
    label: &str,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// RGBA8 pixels, top row first, of the `cols x rows` grid `values` (row 0 = bottom).
#[allow(clippy::too_many_arguments)]
pub fn heatmap(
    ctx: &Context,
    pipe: &HeatmapPipeline,
    limits: &DispatchLimits,
    max_tile_pixels: u64,
    values: &[f32],
    cols: usize,
    rows: usize,
    lut: &[[u8; 4]],
    scale: ColorScale,
) -> Result<Vec<u8>, EngineError> {
    if cols == 0 || rows == 0 {
        return Ok(Vec::new());
    }
    if values.len() != cols * rows || cols > u32::MAX as usize || rows > u32::MAX as usize {
        return Err(EngineError::Device(format!(
            "heatmap: {} values for {cols} x {rows} pixels",
            values.len()
        )));
    }
    let device = &ctx.device;
    let (tw, th) = tile_size(cols as u32, rows as u32, limits, max_tile_pixels);
    let mut px = vec![0u8; cols * rows * 4];
    ctx.scoped("heatmap", || {
        use wgpu::TextureUsages as T;
        let lut_tex = texture(
            device,
            "lut",
            lut.len() as u32,
            1,
            IMAGE_FORMAT,
            T::TEXTURE_BINDING | T::COPY_DST,
        );
        ctx.queue.write_texture(
            lut_tex.as_image_copy(),
            bytemuck::cast_slice(lut),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(lut.len() as u32 * 4),
                rows_per_image: None,
            },
            lut_tex.size(),
        );
        let lut_view = lut_tex.create_view(&Default::default());
        let params = buffer(
            device,
            "heat params",
            std::mem::size_of::<HeatParams>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        for y0 in (0..rows).step_by(th as usize) {
            let h = (th as usize).min(rows - y0);
            for x0 in (0..cols).step_by(tw as usize) {
                let w = (tw as usize).min(cols - x0);
                tile(
                    ctx,
                    pipe,
                    &params,
                    &lut_view,
                    values,
                    cols,
                    rows,
                    (x0, y0, w, h),
                    &scale,
                    &mut px,
                )?;
            }
        }
        Ok(())
    })?;
    Ok(px)
}

/// Renders image rows `y0..y0+h`, columns `x0..x0+w` into `px`.
#[allow(clippy::too_many_arguments)]
fn tile(
    ctx: &Context,
    pipe: &HeatmapPipeline,
    params: &wgpu::Buffer,
    lut_view: &wgpu::TextureView,
    values: &[f32],
    cols: usize,
    rows: usize,
    (x0, y0, w, h): (usize, usize, usize, usize),
    scale: &ColorScale,
    px: &mut [u8],
) -> Result<(), EngineError> {
    use wgpu::TextureUsages as T;
    let device = &ctx.device;
    // Image rows y0..y0+h hold value rows r0..r0+h, r0 = rows - y0 - h (bottom row first).
    let r0 = rows - y0 - h;
    let vtex = texture(
        device,
        "values",
        w as u32,
        h as u32,
        VALUE_FORMAT,
        T::TEXTURE_BINDING | T::COPY_DST,
    );
    let start = r0 * cols + x0;
    let end = (r0 + h - 1) * cols + x0 + w;
    ctx.queue.write_texture(
        vtex.as_image_copy(),
        bytemuck::cast_slice(&values[start..end]),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(cols as u32 * 4),
            rows_per_image: Some(h as u32),
        },
        vtex.size(),
    );
    ctx.queue.write_buffer(
        params,
        0,
        bytemuck::bytes_of(&HeatParams::new(scale, h as u32, NAN_COLOR)),
    );
    let target = texture(
        device,
        "image",
        w as u32,
        h as u32,
        IMAGE_FORMAT,
        T::RENDER_ATTACHMENT | T::COPY_SRC,
    );
    let target_view = target.create_view(&Default::default());
    let vview = vtex.create_view(&Default::default());
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("heatmap"),
        layout: &pipe.layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: params.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&vview),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(lut_view),
            },
        ],
    });
    // Rows of the readback buffer are padded to COPY_BYTES_PER_ROW_ALIGNMENT (256).
    let row_bytes = w * 4;
    let padded = row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize)
        * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize;
    let readback = buffer(
        device,
        "image readback",
        (padded * h) as u64,
        wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
    );
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("heatmap"),
    });
    {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("heatmap"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipe.pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.draw(0..3, 0..1);
    }
    enc.copy_texture_to_buffer(
        target.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded as u32),
                rows_per_image: Some(h as u32),
            },
        },
        target.size(),
    );
    let sub = ctx.queue.submit([enc.finish()]);
    let slice = readback.slice(..);
    ctx.map_read(slice, sub)?;
    {
        let view = slice
            .get_mapped_range()
            .map_err(|e| EngineError::Device(format!("image readback: {e}")))?;
        for y in 0..h {
            let dst = ((y0 + y) * cols + x0) * 4;
            px[dst..dst + row_bytes].copy_from_slice(&view[y * padded..y * padded + row_bytes]);
        }
    }
    readback.unmap();
    Ok(())
}

//! Shader modules, explicit bind-group layouts and the pipelines built from them.
//! Each kernel is compiled from shaders/common.wgsl (then shaders/solver.wgsl for the kernels
//! that step the solver) followed by its own file, all embedded
//! at build time (`include_wgsl!`-style, so a shader edit rebuilds the binary).

use std::borrow::Cow;
use std::num::NonZeroU64;

use super::layout::{HeatParams, MisfitParams, Params, TransientParams};

/// The WGSL of a kernel: common.wgsl then shaders/NAME.wgsl; with `solver`, the
/// time-stepped solver (shaders/solver.wgsl) in between.
macro_rules! kernel_source {
    ($name:literal) => {
        concat!(
            include_str!("../../../shaders/common.wgsl"),
            "\n",
            include_str!(concat!("../../../shaders/", $name, ".wgsl"))
        )
    };
    ($name:literal, solver) => {
        concat!(
            include_str!("../../../shaders/common.wgsl"),
            "\n",
            include_str!("../../../shaders/solver.wgsl"),
            "\n",
            include_str!(concat!("../../../shaders/", $name, ".wgsl"))
        )
    };
}

/// Every kernel and its full source (the naga test validates exactly these strings).
pub const KERNELS: &[(&str, &str)] = &[
    ("closed_form", kernel_source!("closed_form")),
    ("heatmap", kernel_source!("heatmap")),
    ("transient", kernel_source!("transient", solver)),
    ("misfit", kernel_source!("misfit", solver)),
    // Monte Carlo reuses the closed form's functions (its bindings stay unused).
    (
        "monte_carlo",
        concat!(
            kernel_source!("closed_form"),
            "\n",
            include_str!("../../../shaders/monte_carlo.wgsl")
        ),
    ),
];

pub(super) fn module(device: &wgpu::Device, name: &'static str) -> wgpu::ShaderModule {
    let src = KERNELS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .unwrap_or_default();
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(src)),
    })
}

fn uniform_entry(binding: u32, vis: wgpu::ShaderStages, size: usize) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: vis,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(size as u64),
        },
        count: None,
    }
}

fn storage_entry(binding: u32, read_only: bool, min: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(min),
        },
        count: None,
    }
}

fn texture_entry(binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A per-case compute kernel: params (uniform), cases (list chunk), out; the transient
/// kernel adds its segment parameters (uniform at a dynamic offset, binding 3), the incident
/// node table (storage, binding 4) and the per-case state between segments (binding 5).
pub struct ClosedFormPipeline {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

/// The time-stepped kernel (shaders/transient.wgsl): the same struct, two more bindings.
pub type TransientPipeline = ClosedFormPipeline;

impl ClosedFormPipeline {
    pub fn new(device: &wgpu::Device) -> Self {
        Self::build(device, "closed_form")
    }

    /// shaders/transient.wgsl.
    pub fn transient(device: &wgpu::Device) -> Self {
        Self::build(device, "transient")
    }

    fn build(device: &wgpu::Device, name: &'static str) -> Self {
        let mut entries = vec![
            uniform_entry(
                0,
                wgpu::ShaderStages::COMPUTE,
                std::mem::size_of::<Params>(),
            ),
            storage_entry(1, true, 8),
            storage_entry(2, false, 4),
        ];
        if name == "transient" {
            // One TransientParams per segment, at a dynamic offset.
            let mut seg = uniform_entry(
                3,
                wgpu::ShaderStages::COMPUTE,
                std::mem::size_of::<TransientParams>(),
            );
            if let wgpu::BindingType::Buffer {
                has_dynamic_offset, ..
            } = &mut seg.ty
            {
                *has_dynamic_offset = true;
            }
            entries.push(seg);
            entries.push(storage_entry(4, true, 8));
            entries.push(storage_entry(5, false, 16));
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(name),
            entries: &entries,
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(name),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = module(device, name);
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(name),
            layout: Some(&pl),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        ClosedFormPipeline { layout, pipeline }
    }
}

/// The misfit kernel (shaders/misfit.wgsl): chunk params (uniform), segment params (uniform
/// at a dynamic offset), incident wave and targets (read-only storage), per-case state
/// between segments, (misfit, shift) out.
pub struct MisfitPipeline {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

impl MisfitPipeline {
    pub fn new(device: &wgpu::Device) -> Self {
        let mut seg = uniform_entry(
            1,
            wgpu::ShaderStages::COMPUTE,
            std::mem::size_of::<MisfitParams>(),
        );
        if let wgpu::BindingType::Buffer {
            has_dynamic_offset, ..
        } = &mut seg.ty
        {
            *has_dynamic_offset = true;
        }
        let entries = [
            uniform_entry(
                0,
                wgpu::ShaderStages::COMPUTE,
                std::mem::size_of::<Params>(),
            ),
            seg,
            storage_entry(2, true, 4),
            storage_entry(3, true, 4),
            storage_entry(4, false, 16),
            storage_entry(5, false, 8),
        ];
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("misfit"),
            entries: &entries,
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("misfit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = module(device, "misfit");
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("misfit"),
            layout: Some(&pl),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        MisfitPipeline { layout, pipeline }
    }
}

/// Format of the colormap texture and of the rendered image: exact bytes, no conversion.
pub const IMAGE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Uint;
/// Format of the value texture.
pub const VALUE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

/// The heatmap render pass: params (uniform), values (R32Float), colormap LUT (RGBA8 uint).
pub struct HeatmapPipeline {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::RenderPipeline,
}

impl HeatmapPipeline {
    pub fn new(device: &wgpu::Device) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("heatmap"),
            entries: &[
                uniform_entry(
                    0,
                    wgpu::ShaderStages::FRAGMENT,
                    std::mem::size_of::<HeatParams>(),
                ),
                texture_entry(1, wgpu::TextureSampleType::Float { filterable: false }),
                texture_entry(2, wgpu::TextureSampleType::Uint),
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("heatmap"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = module(device, "heatmap");
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("heatmap"),
            layout: Some(&pl),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: IMAGE_FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        HeatmapPipeline { layout, pipeline }
    }
}

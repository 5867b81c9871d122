//! The kernels (`Kernel`): shader modules, explicit bind-group layouts and the pipelines
//! built from them. Each kernel is compiled from shaders/common.wgsl (then shaders/solver.wgsl
//! for the kernels that step the solver) followed by its own file, all embedded at build time
//! (`include_str!`, so a shader edit rebuilds the binary).

use std::borrow::Cow;
use std::num::NonZeroU64;

use super::layout::{HeatParams, McParams, MisfitParams, Params, SobolParams, TransientParams};

/// The WGSL of a kernel: its files of shaders/ one after the other, embedded at build time.
macro_rules! wgsl {
    ($($file:literal),+) => {
        concat!($(include_str!(concat!("../../../shaders/", $file, ".wgsl")), "\n"),+)
    };
}

/// The name of a kernel's CPU twin, by its path: a twin renamed or removed fails to compile.
macro_rules! twin {
    ($first:ident $(:: $rest:ident)*) => {{
        let _ = crate::$first$(::$rest)*;
        concat!(stringify!($first) $(, "::", stringify!($rest))*)
    }};
}

/// Every GPU kernel. Each gives its WGSL source, its bind-group layout and the name of its
/// CPU twin; the matches below are exhaustive, so a kernel added without them (a twin
/// included) does not compile.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// shaders/closed_form.wgsl: the closed form of one quantity per case.
    ClosedForm,
    /// shaders/heatmap.wgsl: the colour map's render pass.
    Heatmap,
    /// shaders/transient.wgsl: the time-stepped solver, one pass.
    Transient,
    /// shaders/misfit.wgsl: the identification's misfit over a grid.
    Misfit,
    /// shaders/monte_carlo.wgsl: draw, evaluate and reduce Monte Carlo blocks.
    MonteCarlo,
    /// shaders/mc_sobol.wgsl: the vectors of a Saltelli design, each with its sweet spot.
    McSobol,
}

impl Kernel {
    /// Every kernel.
    pub const ALL: [Kernel; 6] = [
        Kernel::ClosedForm,
        Kernel::Heatmap,
        Kernel::Transient,
        Kernel::Misfit,
        Kernel::MonteCarlo,
        Kernel::McSobol,
    ];

    /// The kernel's own file in shaders/ (without `.wgsl`), also the label of its objects.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::ClosedForm => "closed_form",
            Kernel::Heatmap => "heatmap",
            Kernel::Transient => "transient",
            Kernel::Misfit => "misfit",
            Kernel::MonteCarlo => "monte_carlo",
            Kernel::McSobol => "mc_sobol",
        }
    }

    /// The files of shaders/ its module is compiled from, in order: common.wgsl, the
    /// time-stepped solver (solver.wgsl) for the kernels that step it, then its own file
    /// (Monte Carlo reuses the closed form's functions, the Sobol design those of Monte Carlo;
    /// their bindings stay unused).
    pub fn files(self) -> &'static [&'static str] {
        match self {
            Kernel::ClosedForm => &["common", "closed_form"],
            Kernel::Heatmap => &["common", "heatmap"],
            Kernel::Transient => &["common", "solver", "transient"],
            Kernel::Misfit => &["common", "solver", "misfit"],
            Kernel::MonteCarlo => &["common", "closed_form", "monte_carlo"],
            Kernel::McSobol => &["common", "closed_form", "monte_carlo", "mc_sobol"],
        }
    }

    /// The entry points its pipelines are built from (a module may hold others: Monte Carlo's
    /// includes the closed form's `main`, which its layout does not serve).
    pub fn entry_points(self) -> &'static [&'static str] {
        match self {
            Kernel::ClosedForm | Kernel::Transient | Kernel::Misfit => &["main"],
            Kernel::Heatmap => &["vs_main", "fs_main"],
            Kernel::MonteCarlo => &["mc_main", "mc_draws"],
            Kernel::McSobol => &["mc_sobol"],
        }
    }

    /// The module's WGSL source: `files()` each followed by a newline.
    pub fn source(self) -> &'static str {
        match self {
            Kernel::ClosedForm => wgsl!("common", "closed_form"),
            Kernel::Heatmap => wgsl!("common", "heatmap"),
            Kernel::Transient => wgsl!("common", "solver", "transient"),
            Kernel::Misfit => wgsl!("common", "solver", "misfit"),
            Kernel::MonteCarlo => wgsl!("common", "closed_form", "monte_carlo"),
            Kernel::McSobol => wgsl!("common", "closed_form", "monte_carlo", "mc_sobol"),
        }
    }

    /// The CPU function of the same algorithm that the tests cross-check it against.
    pub fn cpu_twin(self) -> &'static str {
        match self {
            Kernel::ClosedForm => twin!(engine::cpu::closed_form),
            Kernel::Heatmap => twin!(engine::heatmap::heatmap),
            Kernel::Transient => twin!(engine::cpu::transient),
            Kernel::Misfit => twin!(engine::misfit::misfit),
            Kernel::MonteCarlo => twin!(engine::cpu::monte_carlo),
            Kernel::McSobol => twin!(engine::cpu::mc_sobol),
        }
    }

    /// Its bind group 0, entry by entry (tests/gpu.rs checks each against the bindings of
    /// the WGSL).
    pub fn layout_entries(self) -> Vec<wgpu::BindGroupLayoutEntry> {
        use wgpu::ShaderStages as S;
        let params = uniform_entry(0, S::COMPUTE, size_of::<Params>(), false);
        match self {
            Kernel::ClosedForm => vec![
                params,
                storage_entry(1, true, 8),
                storage_entry(2, false, 4),
            ],
            Kernel::Transient => vec![
                params,
                storage_entry(1, true, 8),
                storage_entry(2, false, 4),
                // One TransientParams per segment, at a dynamic offset.
                uniform_entry(3, S::COMPUTE, size_of::<TransientParams>(), true),
                storage_entry(4, true, 8),
                storage_entry(5, false, 16),
                // (first node, node count) of each table in binding 4.
                storage_entry(6, true, 8),
            ],
            Kernel::Misfit => vec![
                params,
                // One MisfitParams per segment, at a dynamic offset.
                uniform_entry(1, S::COMPUTE, size_of::<MisfitParams>(), true),
                storage_entry(2, true, 4),
                storage_entry(3, true, 4),
                storage_entry(4, false, 16),
                storage_entry(5, false, 8),
            ],
            Kernel::Heatmap => vec![
                uniform_entry(0, S::FRAGMENT, size_of::<HeatParams>(), false),
                texture_entry(1, wgpu::TextureSampleType::Float { filterable: false }),
                texture_entry(2, wgpu::TextureSampleType::Uint),
            ],
            Kernel::MonteCarlo => vec![
                uniform_entry(8, S::COMPUTE, size_of::<McParams>(), false),
                storage_entry(9, true, 32),
                storage_entry(10, true, 4),
                storage_entry(11, false, 4),
                storage_entry(12, false, 4),
                storage_entry(13, false, 4),
            ],
            Kernel::McSobol => vec![
                uniform_entry(8, S::COMPUTE, size_of::<McParams>(), false),
                storage_entry(9, true, 32),
                storage_entry(10, true, 4),
                uniform_entry(14, S::COMPUTE, size_of::<SobolParams>(), false),
                storage_entry(15, false, 4),
                storage_entry(16, true, 4),
            ],
        }
    }

    /// The compiled module.
    pub(super) fn module(self, device: &wgpu::Device) -> wgpu::ShaderModule {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(self.name()),
            source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(self.source())),
        })
    }

    /// Its bind-group layout and a pipeline layout of that one group.
    pub(super) fn layouts(
        self,
        device: &wgpu::Device,
    ) -> (wgpu::BindGroupLayout, wgpu::PipelineLayout) {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(self.name()),
            entries: &self.layout_entries(),
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(self.name()),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        (layout, pl)
    }

    /// A compute pipeline of entry point `entry` (labelled `label`).
    pub(super) fn compute_pipeline(
        self,
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        label: &str,
        entry: &str,
    ) -> wgpu::ComputePipeline {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: Some(layout),
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        })
    }
}

fn uniform_entry(
    binding: u32,
    vis: wgpu::ShaderStages,
    size: usize,
    has_dynamic_offset: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: vis,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset,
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
/// node tables (storage, binding 4), the per-case state between segments (binding 5) and
/// where each table lies in binding 4 (binding 6).
pub struct ClosedFormPipeline {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

/// The time-stepped kernel (shaders/transient.wgsl): the same struct, four more bindings.
pub type TransientPipeline = ClosedFormPipeline;

impl ClosedFormPipeline {
    pub fn new(device: &wgpu::Device) -> Self {
        Self::build(device, Kernel::ClosedForm)
    }

    /// shaders/transient.wgsl.
    pub fn transient(device: &wgpu::Device) -> Self {
        Self::build(device, Kernel::Transient)
    }

    fn build(device: &wgpu::Device, kernel: Kernel) -> Self {
        let (layout, pl) = kernel.layouts(device);
        let module = kernel.module(device);
        let pipeline = kernel.compute_pipeline(device, &pl, &module, kernel.name(), "main");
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
        let kernel = Kernel::Misfit;
        let (layout, pl) = kernel.layouts(device);
        let module = kernel.module(device);
        let pipeline = kernel.compute_pipeline(device, &pl, &module, kernel.name(), "main");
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
        let (layout, pl) = Kernel::Heatmap.layouts(device);
        let module = Kernel::Heatmap.module(device);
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

//! GPU engine tests: WGSL validated with naga (no adapter needed), Rust/WGSL layouts, and on
//! whatever adapter exists (lavapipe in CI) the kernels against their CPU twins.
//!
//! GPU tests skip with a message when there is no adapter, unless SWEETSPOT_REQUIRE_GPU=1,
//! under which they fail.

use std::path::Path;
use std::sync::OnceLock;

mod common;

use sweetspot::engine::gpu::pipelines::Kernel;
use sweetspot::engine::gpu::{layout, DispatchLimits, GpuEngine, GpuOptions};
use sweetspot::engine::{Batch, CasePoint, CpuEngine, Engine, EngineError, Quantity};
use sweetspot::model;
use sweetspot::render::{self, colormap::lut_index, ColorScale, Colormap};
use sweetspot::sample::Axis;

// ---------------------------------------------------------------------------------------
// Without an adapter

fn shader_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

fn parse(name: &str, src: &str) -> naga::Module {
    naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)))
}

/// The module source of kernel `k` read from shaders/ as the engine compiles it: its files
/// (common.wgsl, solver.wgsl for the kernels that step the solver, its own) each followed by
/// a newline.
fn kernel_src(k: Kernel) -> String {
    k.files()
        .iter()
        .map(|f| std::fs::read_to_string(shader_dir().join(format!("{f}.wgsl"))).unwrap() + "\n")
        .collect()
}

fn kernel_named(name: &str) -> Kernel {
    *Kernel::ALL
        .iter()
        .find(|k| k.name() == name)
        .unwrap_or_else(|| panic!("no kernel {name}"))
}

fn validate(name: &str, src: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = parse(name, src);
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    (module, info)
}

/// Every .wgsl file in shaders/ parses and validates (kernels after common.wgsl and, for the
/// solver's users, solver.wgsl, as the engine compiles them), every kernel file is one the
/// engine builds, and the embedded sources are those of the files.
#[test]
fn every_wgsl_file_validates_with_naga() {
    let mut seen = Vec::new();
    for entry in std::fs::read_dir(shader_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
            continue;
        }
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        if name == "solver" {
            // A library: validated inside the kernels that include it.
            continue;
        }
        if name == "common" {
            let src = std::fs::read_to_string(&path).unwrap();
            validate(&name, &src);
            continue;
        }
        let k = kernel_named(&name);
        let src = kernel_src(k);
        validate(&name, &src);
        assert_eq!(k.source(), src, "{name}: the embedded source is stale");
        seen.push(k);
    }
    assert_eq!(seen.len(), Kernel::ALL.len(), "a kernel without its file");
}

/// Every kernel names a CPU twin of its own name's function (the kernel and twin share a name:
/// `engine::cpu::closed_form` for shaders/closed_form.wgsl, `render::heatmap::heatmap` for
/// the heatmap pass).
#[test]
fn every_kernel_has_a_twin_of_its_name() {
    for k in Kernel::ALL {
        let twin = k.cpu_twin();
        assert!(
            twin.rsplit("::").next() == Some(k.name()),
            "{k:?}: twin {twin} is not of the name {}",
            k.name()
        );
    }
}

/// Every entry of each kernel's bind-group layout against the bindings that naga reflects
/// from its WGSL: the same binding numbers as the resources its pipelines' entry points use (no more, no
/// fewer), uniform against `var<uniform>`, read-only storage against `var<storage, read>`,
/// read-write against `read_write`, the minimum binding size the WGSL type's size (one element
/// of a runtime-sized array), textures of the sample type of the WGSL's, and the visibility
/// the stages of the entry points that use it.
#[test]
fn every_layout_entry_matches_the_wgsl_bindings() {
    use naga::valid::GlobalUse;
    for k in Kernel::ALL {
        let name = k.name();
        let (module, info) = validate(name, k.source());
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        // binding -> (variable, stages of the entry points that use it)
        let mut used: std::collections::BTreeMap<u32, (&naga::GlobalVariable, wgpu::ShaderStages)> =
            Default::default();
        for want in k.entry_points() {
            assert!(
                module.entry_points.iter().any(|ep| ep.name == *want),
                "{name}: no entry point {want}"
            );
        }
        for (i, ep) in module.entry_points.iter().enumerate() {
            if !k.entry_points().contains(&ep.name.as_str()) {
                continue;
            }
            let stage = match ep.stage {
                naga::ShaderStage::Compute => wgpu::ShaderStages::COMPUTE,
                naga::ShaderStage::Vertex => wgpu::ShaderStages::VERTEX,
                naga::ShaderStage::Fragment => wgpu::ShaderStages::FRAGMENT,
                other => panic!("{name}: stage {other:?}"),
            };
            let fi = info.get_entry_point(i);
            for (h, var) in module.global_variables.iter() {
                if fi[h] == GlobalUse::empty() {
                    continue;
                }
                let Some(rb) = &var.binding else { continue };
                assert_eq!(rb.group, 0, "{name}: {:?} not in group 0", var.name);
                used.entry(rb.binding)
                    .or_insert((var, wgpu::ShaderStages::NONE))
                    .1 |= stage;
            }
        }
        let entries = k.layout_entries();
        let bound: Vec<u32> = entries.iter().map(|e| e.binding).collect();
        let want: Vec<u32> = used.keys().copied().collect();
        let mut sorted = bound.clone();
        sorted.sort();
        assert_eq!(sorted, want, "{name}: layout bindings against the WGSL's");
        for e in &entries {
            let (var, stages) = used[&e.binding];
            let what = format!("{name} binding {} ({:?})", e.binding, var.name);
            assert_eq!(e.visibility, stages, "{what}: visibility");
            assert!(e.count.is_none(), "{what}: not an array of bindings");
            let inner = &module.types[var.ty].inner;
            match (e.ty, var.space) {
                (
                    wgpu::BindingType::Buffer {
                        ty,
                        min_binding_size,
                        ..
                    },
                    space,
                ) => {
                    match (ty, space) {
                        (wgpu::BufferBindingType::Uniform, naga::AddressSpace::Uniform) => {}
                        (
                            wgpu::BufferBindingType::Storage { read_only },
                            naga::AddressSpace::Storage { access },
                        ) => assert_eq!(
                            read_only,
                            !access.contains(naga::StorageAccess::STORE),
                            "{what}: read-only"
                        ),
                        (t, s) => panic!("{what}: layout {t:?}, WGSL {s:?}"),
                    }
                    let size = match inner {
                        naga::TypeInner::Array {
                            size: naga::ArraySize::Dynamic,
                            stride,
                            ..
                        } => *stride,
                        _ => layouter[var.ty].size,
                    };
                    assert_eq!(
                        min_binding_size.map(|s| s.get()),
                        Some(size as u64),
                        "{what}: minimum binding size"
                    );
                }
                (
                    wgpu::BindingType::Texture {
                        sample_type,
                        view_dimension,
                        multisampled,
                    },
                    naga::AddressSpace::Handle,
                ) => {
                    let naga::TypeInner::Image {
                        dim: naga::ImageDimension::D2,
                        arrayed: false,
                        class: naga::ImageClass::Sampled { kind, multi },
                    } = inner
                    else {
                        panic!("{what}: WGSL {inner:?} is not a sampled 2D texture");
                    };
                    assert_eq!(view_dimension, wgpu::TextureViewDimension::D2, "{what}");
                    assert_eq!(multisampled, *multi, "{what}: multisampled");
                    let kind_ok = match sample_type {
                        wgpu::TextureSampleType::Float { .. } => *kind == naga::ScalarKind::Float,
                        wgpu::TextureSampleType::Uint => *kind == naga::ScalarKind::Uint,
                        wgpu::TextureSampleType::Sint => *kind == naga::ScalarKind::Sint,
                        wgpu::TextureSampleType::Depth => false,
                    };
                    assert!(
                        kind_ok,
                        "{what}: sample type {sample_type:?} against {kind:?}"
                    );
                }
                (t, s) => panic!("{what}: layout {t:?}, WGSL {s:?}"),
            }
        }
    }
}

/// The Rust twins of the WGSL structs have the same size and field offsets as naga computes.
#[test]
fn rust_and_wgsl_struct_layouts_agree() {
    let modules: Vec<naga::Module> = [Kernel::Heatmap, Kernel::Transient, Kernel::Misfit]
        .iter()
        .map(|k| parse(k.name(), k.source()))
        .collect();
    common::assert_struct_layouts(&modules, layout::layouts());
}

// ---------------------------------------------------------------------------------------
// On an adapter

fn require_gpu() -> bool {
    std::env::var("SWEETSPOT_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

fn open(opts: GpuOptions) -> Option<GpuEngine> {
    match GpuEngine::first_available(opts) {
        Ok(Some(e)) => Some(e),
        Ok(None) if require_gpu() => {
            panic!("SWEETSPOT_REQUIRE_GPU=1 but no adapter (install mesa-vulkan-drivers)")
        }
        Ok(None) => {
            eprintln!("skipped: no GPU adapter (SWEETSPOT_REQUIRE_GPU=1 makes this a failure)");
            None
        }
        Err(e) => panic!("opening the adapter failed: {e}"),
    }
}

/// One engine with the default options, shared by the tests (device creation is slow).
fn gpu() -> Option<&'static GpuEngine> {
    static ENGINE: OnceLock<Option<GpuEngine>> = OnceLock::new();
    ENGINE.get_or_init(|| open(GpuOptions::default())).as_ref()
}

/// Tiny limits: 3 x 3 workgroups per dispatch, 4 KiB bindings, 6 KiB buffers, 16-pixel
/// textures, 100-pixel tiles. Every path through the chunking and tiling runs many times.
fn tiny() -> GpuOptions {
    GpuOptions {
        limits: Some(DispatchLimits {
            max_workgroups_per_dimension: 3,
            max_storage_buffer_binding_size: 4096,
            max_buffer_size: 6144,
            max_texture_dimension_2d: 16,
        }),
        tile_pixels: 100,
        ..GpuOptions::default()
    }
}

/// splitmix64: a small, well-mixed counter-based generator for test cases.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform on [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + self.unit() * (hi.ln() - lo.ln())).exp()
    }
}

/// A fresh seed each run (SWEETSPOT_TEST_SEED reproduces one).
fn seed() -> u64 {
    std::env::var("SWEETSPOT_TEST_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos() as u64)
                .unwrap_or(1)
        })
}

/// Random cases over the tested range: kappa log-uniform on [1e-6, 1e6]; lambda uniform on
/// [0, 100], log-uniform on [1e-6, 100], or 0; and a third of them in a dense band around
/// a = kappa (1 + lambda) = 1, with |a - 1| log-uniform on [1e-9, 0.5] of either sign.
/// Inputs are rounded to f32 first, so that the kernel and the twin see the same case.
fn random_cases(rng: &mut Rng, n: usize) -> Vec<CasePoint> {
    (0..n)
        .map(|i| {
            let lambda = match rng.next() % 3 {
                0 => 100.0 * rng.unit(),
                1 => rng.log_uniform(1e-6, 100.0),
                _ => 0.0,
            };
            let kappa = if i % 3 == 0 {
                let d = rng.log_uniform(1e-9, 0.5) * if rng.next() & 1 == 0 { 1.0 } else { -1.0 };
                ((1.0 + d) / (1.0 + lambda)).max(1e-6)
            } else {
                rng.log_uniform(1e-6, 1e6)
            };
            CasePoint {
                kappa: kappa as f32 as f64,
                lambda: lambda as f32 as f64,
            }
        })
        .collect()
}

/// Largest relative error of `got` against the f64 twin over `cases`, with its case.
fn worst(cases: &[CasePoint], q: Quantity, got: &[f32]) -> (f64, CasePoint) {
    let mut w = (0.0, cases[0]);
    for (c, &g) in cases.iter().zip(got) {
        let want = q.of(&model::closed_form(c.kappa, c.lambda));
        let rel = ((g as f64 - want) / want).abs();
        // NaN counts as the worst error.
        let rel = if rel.is_nan() { f64::INFINITY } else { rel };
        if rel > w.0 {
            w = (rel, *c);
        }
    }
    w
}

/// The f32 kernels' accuracy target: relative error <= 1e-4 on eta and ft_max against the f64 twin.
const RTOL: f64 = 1e-4;

#[test]
fn closed_form_random_cases_match_f64_twin() {
    let Some(gpu) = gpu() else { return };
    let seed = seed();
    let mut rng = Rng(seed);
    let cases = random_cases(&mut rng, 300_000);
    for q in [
        Quantity::Eta,
        Quantity::FtMax,
        Quantity::TauP,
        Quantity::EtaFrag,
    ] {
        let got = gpu.evaluate(&Batch::list(cases.clone(), q)).unwrap();
        let (err, at) = worst(&cases, q, &got);
        eprintln!(
            "{}: max relative error {err:.3e} at {at:?} (seed {seed})",
            q.name()
        );
        assert!(
            err <= RTOL,
            "{}: relative error {err:e} at {at:?}; reproduce with SWEETSPOT_TEST_SEED={seed}",
            q.name()
        );
    }
}

/// eta_rad and eta_refl are sums and differences: their error is bounded relative to eta
/// (eta_rad's loading-phase bracket cancels where eta_rad is a vanishing share of eta;
/// eta_refl = 1 - eta has absolute accuracy), which is what this checks.
#[test]
fn closed_form_parts_are_accurate_relative_to_eta() {
    let Some(gpu) = gpu() else { return };
    let seed = seed();
    let cases = random_cases(&mut Rng(seed), 100_000);
    for q in [Quantity::EtaRad, Quantity::EtaRefl] {
        let got = gpu.evaluate(&Batch::list(cases.clone(), q)).unwrap();
        for (c, &g) in cases.iter().zip(&got) {
            let cf = model::closed_form(c.kappa, c.lambda);
            let scale = cf.eta.max(if q == Quantity::EtaRefl { 1.0 } else { 0.0 });
            let err = (g as f64 - q.of(&cf)).abs() / scale;
            assert!(
                err <= RTOL,
                "{}: error {err:e} of eta at {c:?}; SWEETSPOT_TEST_SEED={seed}",
                q.name()
            );
        }
    }
}

/// A grid generated on the device from its axes equals the CPU twin's grid.
#[test]
fn closed_form_grid_matches_cpu_twin() {
    let Some(gpu) = gpu() else { return };
    let batch = |q| {
        Batch::grid(
            Axis::new(1e-6, 1e6, 1201, true),
            Axis::new(0.0, 100.0, 101, false),
            q,
        )
    };
    for q in [Quantity::Eta, Quantity::FtMax] {
        let b = batch(q);
        let got = gpu.evaluate(&b).unwrap();
        let want = CpuEngine.evaluate(&b).unwrap();
        let mut w: (f64, usize) = (0.0, 0);
        for (i, (&g, &c)) in got.iter().zip(&want).enumerate() {
            let rel = ((g - c) as f64 / c as f64).abs();
            let rel = if rel.is_nan() { f64::INFINITY } else { rel };
            if rel > w.0 {
                w = (rel, i);
            }
        }
        // The device forms the axis points in f32 (a relative error below 1e-6 in kappa),
        // and the CPU output is rounded to f32: both far inside the tolerance.
        assert!(
            w.0 <= RTOL,
            "{}: {:e} at case {:?}",
            q.name(),
            w.0,
            b.cases.case(w.1)
        );
    }
}

/// Degenerate and small grids: single-point axes (the device returns lo), fewer cases than
/// a workgroup, and an axis's exact endpoints.
#[test]
fn small_and_single_point_grids_match_cpu_twin() {
    let Some(gpu) = gpu() else { return };
    for (k, l) in [
        (Axis::new(0.7, 0.7, 1, false), Axis::new(0.3, 0.3, 1, false)),
        (Axis::new(1e-6, 1e6, 5, true), Axis::new(0.0, 0.0, 1, false)),
        (
            Axis::new(2.0, 2.0, 1, false),
            Axis::new(0.0, 100.0, 7, false),
        ),
        (
            Axis::new(0.5, 2.0, 63, false),
            Axis::new(0.0, 1.0, 3, false),
        ),
    ] {
        let b = Batch::grid(k, l, Quantity::Eta);
        let got = gpu.evaluate(&b).unwrap();
        let want = CpuEngine.evaluate(&b).unwrap();
        assert_eq!(got.len(), want.len());
        for (i, (g, c)) in got.iter().zip(&want).enumerate() {
            assert!(
                ((g - c) / c).abs() <= RTOL as f32,
                "{k:?} {l:?} case {i}: {g} vs {c}"
            );
        }
    }
}

/// Chunked to tiny limits, the results are bit for bit those of the unchunked engine.
#[test]
fn chunked_equals_unchunked() {
    let Some(gpu) = gpu() else { return };
    let Some(small) = open(tiny()) else { return };
    let grid = Batch::grid(
        Axis::new(1e-3, 1e3, 301, true),
        Axis::new(0.0, 5.0, 217, false),
        Quantity::Eta,
    );
    let a = gpu.evaluate(&grid).unwrap();
    let b = small.evaluate(&grid).unwrap();
    assert_eq!(a.len(), 301 * 217);
    assert!(a == b, "grid: chunked differs from unchunked");
    let list = Batch::list(random_cases(&mut Rng(seed()), 5000), Quantity::FtMax);
    assert!(
        gpu.evaluate(&list).unwrap() == small.evaluate(&list).unwrap(),
        "list"
    );
    // Tiled rendering (16-pixel textures, 100-pixel tiles) equals one tile.
    let lut = Colormap::Magma.lut();
    let scale = ColorScale::fit(&a, false);
    let one = gpu.render_heatmap(&a, 301, 217, &lut, scale).unwrap();
    let tiled = small.render_heatmap(&a, 301, 217, &lut, scale).unwrap();
    assert!(one == tiled, "tiled rendering differs");
}

fn save_pair(name: &str, cols: usize, rows: usize, gpu: &[u8], cpu: &[u8]) -> String {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let (g, c) = (
        dir.join(format!("{name}-gpu.png")),
        dir.join(format!("{name}-cpu.png")),
    );
    render::output::write_png(&g, gpu, cols as u32, rows as u32).unwrap();
    render::output::write_png(&c, cpu, cols as u32, rows as u32).unwrap();
    format!("saved {} and {}", g.display(), c.display())
}

/// Values that probe every branch of the colour step: a smooth field, NaNs, values below
/// and above the scale, and values exactly on LUT entry edges (t = k/256).
fn probe_values(cols: usize, rows: usize, scale: &ColorScale) -> Vec<f32> {
    let (offset, inv) = scale.coefficients();
    (0..cols * rows)
        .map(|i| {
            let (x, y) = (i % cols, i / cols);
            match (x + 7 * y) % 11 {
                0 => f32::NAN,
                1 => scale.lo - 1.0,
                2 => scale.hi + 1.0,
                3 => offset + ((i % 257) as f32 / 256.0) / inv,
                _ => {
                    scale.lo
                        + (scale.hi - scale.lo)
                            * ((x as f32 * 0.37 + y as f32 * 0.11).sin() * 0.5 + 0.5)
                }
            }
        })
        .collect()
}

/// The GPU render pass and the CPU renderer give the same image, pixel for pixel (linear
/// scale), for every colormap.
#[test]
fn heatmap_gpu_equals_cpu_pixel_by_pixel() {
    let Some(gpu) = gpu() else { return };
    let (cols, rows) = (333, 129);
    let scale = ColorScale {
        lo: -0.25,
        hi: 1.75,
        log: false,
    };
    let values = probe_values(cols, rows, &scale);
    for cm in [
        Colormap::Viridis,
        Colormap::Magma,
        Colormap::Cividis,
        Colormap::Rdbu,
    ] {
        let lut = cm.lut();
        let g = gpu
            .render_heatmap(&values, cols, rows, &lut, scale)
            .unwrap();
        let c = render::heatmap(&values, cols, rows, &lut, scale);
        if g != c {
            let bad = g
                .chunks(4)
                .zip(c.chunks(4))
                .position(|(a, b)| a != b)
                .unwrap_or(0);
            panic!(
                "{cm:?}: first differing pixel ({}, {}) of {cols} x {rows}; {}",
                bad % cols,
                bad / cols,
                save_pair(&format!("heatmap-{cm:?}"), cols, rows, &g, &c)
            );
        }
    }
    // A single-valued map (empty scale range) is mid-colour on both.
    let flat = vec![0.3f32; 40 * 30];
    let s = ColorScale::fit(&flat, false);
    let lut = Colormap::Viridis.lut();
    assert!(
        gpu.render_heatmap(&flat, 40, 30, &lut, s).unwrap()
            == render::heatmap(&flat, 40, 30, &lut, s)
    );
}

/// Log scale: WGSL's log is not correctly rounded, so a value on an entry's edge may land on
/// the neighbouring entry; nothing else may differ.
#[test]
fn heatmap_log_scale_within_one_lut_entry() {
    let Some(gpu) = gpu() else { return };
    let (cols, rows) = (257, 64);
    let values: Vec<f32> = (0..cols * rows)
        .map(|i| {
            if i % 97 == 0 {
                f32::NAN
            } else {
                10f32.powf(-6.0 + 9.0 * (i as f32 / (cols * rows) as f32))
            }
        })
        .collect();
    let scale = ColorScale::fit(&values, true);
    let lut = Colormap::Viridis.lut();
    let g = gpu
        .render_heatmap(&values, cols, rows, &lut, scale)
        .unwrap();
    let c = render::heatmap(&values, cols, rows, &lut, scale);
    let mut differ = 0;
    for (p, (a, b)) in g.chunks(4).zip(c.chunks(4)).enumerate() {
        if a != b {
            differ += 1;
            let v = values[(rows - 1 - p / cols) * cols + p % cols];
            let i = lut_index(scale.normalise(v)) as i64;
            let near = [i - 1, i + 1]
                .iter()
                .any(|&j| (0..256).contains(&j) && lut[j as usize] == a[..4]);
            assert!(
                near,
                "pixel {p}: {a:?} vs {b:?}; {}",
                save_pair("heatmap-log", cols, rows, &g, &c)
            );
        }
    }
    assert!(differ * 1000 <= cols * rows, "{differ} pixels differ");
}

/// A validation error inside an error scope comes back as EngineError::Device, not a panic.
#[test]
fn validation_errors_are_errors() {
    let Some(gpu) = gpu() else { return };
    let ctx = gpu.context();
    let r: Result<(), EngineError> = ctx.scoped("oversized buffer", || {
        let _b = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: ctx.limits.max_buffer_size.saturating_add(4),
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        Ok(())
    });
    assert!(matches!(r, Err(EngineError::Device(_))), "{r:?}");
    // The device is still usable afterwards.
    let b = Batch::list(
        vec![CasePoint {
            kappa: 1.0,
            lambda: 0.0,
        }],
        Quantity::Eta,
    );
    let eta = gpu.evaluate(&b).unwrap()[0] as f64;
    // eta(kappa = 1, lambda = 0) = 4 e^-2 (docs/model.md §5).
    assert!((eta - 4.0 * (-2f64).exp()).abs() < 1e-6, "{eta}");
}

/// Timestamp queries give a positive kernel time wherever the adapter has them.
#[test]
fn kernel_time_from_timestamps() {
    let Some(gpu) = gpu() else { return };
    let b = Batch::grid(
        Axis::new(1e-2, 1e2, 512, true),
        Axis::new(0.0, 1.0, 512, false),
        Quantity::Eta,
    );
    match gpu.kernel_seconds(&b).unwrap() {
        Some(s) => assert!(s > 0.0 && s < 10.0, "{s}"),
        None => assert!(!gpu.context().timestamps),
    }
}

/// A lost device (here destroyed on purpose) makes evaluate and render return
/// EngineError::Device promptly: no panic, no hang.
#[test]
fn device_loss_is_an_error() {
    let Some(e) = open(GpuOptions {
        timeout: std::time::Duration::from_secs(20),
        ..GpuOptions::default()
    }) else {
        return;
    };
    e.context().device.destroy();
    let b = Batch::grid(
        Axis::new(1e-2, 1e2, 64, true),
        Axis::new(0.0, 1.0, 8, false),
        Quantity::Eta,
    );
    let t = std::time::Instant::now();
    let r = e.evaluate(&b);
    assert!(
        matches!(&r, Err(EngineError::Device(m)) if m.contains("lost")),
        "{r:?}"
    );
    let lut = Colormap::Viridis.lut();
    let r = e.render_heatmap(
        &[0.5; 64],
        8,
        8,
        &lut,
        ColorScale {
            lo: 0.0,
            hi: 1.0,
            log: false,
        },
    );
    assert!(matches!(r, Err(EngineError::Device(_))), "{r:?}");
    assert!(t.elapsed().as_secs() < 20, "took {:?}", t.elapsed());
}

/// A large map: 16384 x 16384 (268 million cases, 1 GiB of f32, eight times
/// lavapipe's 128 MiB binding limit) through the chunked dispatch and the tiled render.
/// Rows spread over the grid are checked against the CPU twin. About a minute on lavapipe
/// with two cores, so run on demand: `cargo test --release --test gpu -- --ignored`.
#[test]
#[ignore = "a minute or more on a software adapter"]
fn map_16384_square() {
    let Some(gpu) = gpu() else { return };
    let n = 16384;
    let (k, l) = (
        Axis::new(1e-6, 1e6, n, true),
        Axis::new(0.0, 100.0, n, false),
    );
    let values = gpu.evaluate(&Batch::grid(k, l, Quantity::Eta)).unwrap();
    assert_eq!(values.len(), n * n);
    for row in [0, 1, 4097, 8191, 12288, n - 1] {
        let lambda = l.value(row);
        for col in (0..n).step_by(97).chain([n - 1]) {
            let want = model::closed_form(k.value(col), lambda).eta;
            let got = values[row * n + col] as f64;
            assert!(
                ((got - want) / want).abs() <= RTOL,
                "row {row} col {col}: {got} vs {want}"
            );
        }
    }
    let lut = Colormap::Viridis.lut();
    let scale = ColorScale::fit(&values, false);
    let px = gpu.render_heatmap(&values, n, n, &lut, scale).unwrap();
    // Spot rows of the image against the CPU renderer's rule.
    for y in [0, 5000, n - 1] {
        let cpu = render::heatmap(&values[(n - 1 - y) * n..][..n], n, 1, &lut, scale);
        assert!(px[y * n * 4..(y + 1) * n * 4] == cpu[..], "image row {y}");
    }
}

// ---------------------------------------------------------------------------------------
// The time-stepped solver (shaders/transient.wgsl) against its f64 twin

/// Compression, tension (separation), compression again (re-contact and reloading with the
/// interface's memory): the wave of model::transient's own tests, as a sampled profile.
fn bumpy_wave() -> model::Pulse {
    model::Pulse::Sampled {
        source: "bumpy.csv".into(),
        t: vec![0.0, 0.3, 1.1, 1.7, 2.5, 3.0, 3.6, 4.5],
        f: vec![-0.2, -1.0, -0.7, 0.4, 0.3, -0.9, -0.5, 0.0],
    }
}

fn transient_pulses() -> Vec<model::Pulse> {
    use model::Pulse;
    vec![
        Pulse::Exp,
        Pulse::Rect { duration: 0.7 },
        Pulse::Texp,
        Pulse::HalfSine { duration: 2.0 },
        Pulse::Stepped { ratio: 3.0 },
        // r < 1: the hammer rebounds, the wave turns tensile (separation).
        Pulse::Stepped { ratio: 0.5 },
        bumpy_wave(),
    ]
}

fn transient_model(pulse: model::Pulse, gamma: f64) -> sweetspot::engine::Model {
    sweetspot::engine::Model {
        pulse,
        gamma,
        solver: sweetspot::engine::SolverChoice::Transient,
        ..Default::default()
    }
}

/// The largest |GPU - CPU| of `q` over `batch` (the CPU engine is the f64 twin).
fn transient_error(gpu: &GpuEngine, batch: &Batch) -> (f64, usize) {
    let got = gpu.evaluate(batch).unwrap();
    let want = CpuEngine.evaluate(batch).unwrap();
    assert_eq!(got.len(), want.len());
    got.iter()
        .zip(&want)
        .enumerate()
        .map(|(i, (&g, &w))| {
            assert!(g.is_finite(), "case {i}: {g}");
            ((g as f64 - w as f64).abs(), i)
        })
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
}

/// eta, the reflected energy and the peak force within 1e-4 absolute of the f64 solver for every
/// profile and regime: rigid unloading (gamma = inf), a linear law (gamma = 1: nothing
/// dissipated), hysteresis (3, 30); kappa 0.01..1e4 (loading slower than the wave, and the
/// stiff limit), lambda 0..2; one table for both, at `--tol 1e-9` (24860 nodes for exp; the
/// default step doubling is tests/gpu_ladder.rs). The peak time is not compared: where the
/// peak is flat (small kappa) it is ill-conditioned.
#[test]
fn transient_matches_cpu_twin_for_every_profile_and_regime() {
    let Some(gpu) = gpu() else { return };
    let mut cases = Vec::new();
    for i in 0..9 {
        let kappa = 0.01 * 10f64.powf(0.75 * i as f64);
        for lambda in [0.0, 0.3, 2.0] {
            cases.push(CasePoint { kappa, lambda });
        }
    }
    let mut worst_all = 0.0f64;
    for pulse in transient_pulses() {
        for gamma in [f64::INFINITY, 1.0, 3.0, 30.0] {
            // (eta_refl = incident - eta involves every running integral.)
            for q in [Quantity::Eta, Quantity::EtaRefl, Quantity::FtMax] {
                let model = sweetspot::engine::Model {
                    steps: model::Steps::Auto { tol: 1e-9 },
                    ..transient_model(pulse.clone(), gamma)
                };
                let batch = Batch::list(cases.clone(), q).with_model(model);
                let (err, at) = transient_error(gpu, &batch);
                let c = cases[at];
                eprintln!(
                    "{} gamma {gamma} {}: max |gpu - cpu| {err:.2e} at kappa {} lambda {}",
                    pulse.spec(),
                    q.name(),
                    c.kappa,
                    c.lambda
                );
                assert!(
                    err < 1e-4,
                    "{} gamma {gamma} {}: {err} at {c:?}",
                    pulse.spec(),
                    q.name()
                );
                if q == Quantity::Eta {
                    worst_all = worst_all.max(err);
                }
            }
        }
    }
    eprintln!("transient: worst eta error over every profile and regime {worst_all:.2e}");
}

/// Grids are generated on the device from the axes (chunked, with rows split across
/// chunks), and give the CPU's values.
#[test]
fn transient_grid_matches_cpu_twin() {
    let Some(gpu) = gpu() else { return };
    let kappa = Axis::new(0.05, 500.0, 37, true);
    let lambda = Axis::new(0.0, 2.0, 5, false);
    for (pulse, gamma) in [
        (model::Pulse::HalfSine { duration: 1.5 }, 3.0),
        (bumpy_wave(), f64::INFINITY),
    ] {
        let batch =
            Batch::grid(kappa, lambda, Quantity::Eta).with_model(transient_model(pulse, gamma));
        let (err, at) = transient_error(gpu, &batch);
        assert!(err < 1e-4, "grid: {err} at case {at}");
    }
}

/// Cutting the node table into segments (one dispatch each, the state carried on the
/// device) and the cases into chunks changes nothing, to the bit: segments of 7 steps with
/// tiny limits (chunks of at most 64 cases) against one segment per 4096 steps.
#[test]
fn transient_segments_and_chunks_change_nothing() {
    let Some(gpu) = gpu() else { return };
    let Some(small) = open(GpuOptions {
        transient_segment: Some(7),
        ..tiny()
    }) else {
        return;
    };
    let Some(whole) = open(GpuOptions {
        transient_segment: Some(4096),
        ..GpuOptions::default()
    }) else {
        return;
    };
    assert!(small.limits().chunk_cases(64, u64::MAX) <= 64);
    let kappa = Axis::new(0.05, 500.0, 23, true);
    let lambda = Axis::new(0.0, 2.0, 9, false);
    for (pulse, gamma) in [
        (model::Pulse::HalfSine { duration: 1.5 }, 3.0),
        (bumpy_wave(), 1.5),
        (model::Pulse::Stepped { ratio: 0.5 }, f64::INFINITY),
    ] {
        let model = sweetspot::engine::Model {
            steps: model::Steps::Fixed(300),
            ..transient_model(pulse, gamma)
        };
        for q in [Quantity::Eta, Quantity::FtMax, Quantity::TauP] {
            let batch = Batch::grid(kappa, lambda, q).with_model(model.clone());
            let a = small.evaluate(&batch).unwrap();
            let b = whole.evaluate(&batch).unwrap();
            let c = gpu.evaluate(&batch).unwrap();
            assert_eq!(a, b, "{} {}", model.pulse.spec(), q.name());
            assert_eq!(b, c, "{} {}", model.pulse.spec(), q.name());
        }
    }
}

/// A table longer than lavapipe's loop budget for one invocation (65535 loop iterations in
/// all, shaders/transient.wgsl): 80000 steps still follow the whole wave.
#[test]
fn transient_long_tables_follow_the_whole_wave() {
    let Some(gpu) = gpu() else { return };
    let cases: Vec<CasePoint> = [0.1, 1.0, 30.0]
        .iter()
        .flat_map(|&kappa| [0.0, 0.5].map(|lambda| CasePoint { kappa, lambda }))
        .collect();
    for gamma in [f64::INFINITY, 3.0] {
        let model = sweetspot::engine::Model {
            steps: model::Steps::Fixed(80_000),
            ..transient_model(model::Pulse::Exp, gamma)
        };
        for q in [Quantity::Eta, Quantity::EtaRefl] {
            let batch = Batch::list(cases.clone(), q).with_model(model.clone());
            let (err, at) = transient_error(gpu, &batch);
            eprintln!(
                "exp, 80000 steps, gamma {gamma} {}: max |gpu - cpu| {err:.2e}",
                q.name()
            );
            assert!(
                err < 1e-4,
                "gamma {gamma} {}: {err} at {:?}",
                q.name(),
                cases[at]
            );
        }
    }
}

/// A grid whose rows sweep the pulse parameter (a map over kappa and D at one lambda): the
/// GPU runs each row on its own incident wave (the tables packed in one binding) and agrees
/// with the CPU engine within the bound of the time-stepped kernel, eta and the peak force
/// within 1e-4 absolute of the f64 solver (shaders/transient.wgsl, test
/// transient_matches_cpu_twin_for_every_profile_and_regime). With `--steps` both engines
/// run the same table per row (`Pulse::incident`). With the default accuracy both run the
/// per-case step doubling on the row's ladder (docs/model.md §7), the GPU to
/// `GPU_ACCURACY` = 1e-5 and the CPU to 1e-6 (relative, of values at most 2), so the two
/// differ by a further 2.2e-5 at most, inside the bound.
#[test]
fn swept_pulse_map_matches_cpu_twin() {
    let Some(gpu) = gpu() else { return };
    let kappa = Axis::new(0.05, 500.0, 29, true);
    let rows = Axis::new(0.5, 4.0, 6, false);
    let ratios = Axis::new(0.5, 3.0, 4, false);
    for (pulse, rows, gamma) in [
        (model::Pulse::Rect { duration: 1.0 }, rows, f64::INFINITY),
        (model::Pulse::HalfSine { duration: 1.0 }, rows, 3.0),
        // r < 1 rebounds (tension and separation), r > 1 a stepped train.
        (model::Pulse::Stepped { ratio: 1.0 }, ratios, 1.5),
    ] {
        for steps in [model::Steps::default(), model::Steps::Fixed(300)] {
            let model = sweetspot::engine::Model {
                pulse_axis: Some(rows),
                lambda: 0.3,
                steps,
                ..transient_model(pulse.clone(), gamma)
            };
            for q in [Quantity::Eta, Quantity::FtMax] {
                let batch = Batch::grid(kappa, rows, q).with_model(model.clone());
                let (err, at) = transient_error(gpu, &batch);
                eprintln!(
                    "swept {} gamma {gamma} {steps:?} {}: max |gpu - cpu| {err:.2e} at case {at}",
                    pulse.spec(),
                    q.name()
                );
                assert!(
                    err < 1e-4,
                    "{} {steps:?} {}: {err} at case {at}",
                    pulse.spec(),
                    q.name()
                );
            }
        }
    }
}

/// Row r of a swept map is the map at that row's pulse and the one lambda, to the bit (the
/// same kernel on the same table; segments change nothing, so neither does running the row
/// with the others, over the segments of the longest table), and the rows differ: each is
/// run on its own wave. At the default accuracy every case runs the step doubling on its
/// row's ladder, its levels from 2 on as a list of the cases not yet done, whatever rows
/// they come from. With tiny limits (bindings of 512 nodes) the rows' tables of 101
/// nodes go in groups of 5, and the chunks of at most 64 cases split the rows.
#[test]
fn swept_pulse_rows_are_the_unswept_maps_of_their_pulses() {
    let Some(gpu) = gpu() else { return };
    let Some(small) = open(GpuOptions {
        transient_segment: Some(7),
        ..tiny()
    }) else {
        return;
    };
    let kappa = Axis::new(0.1, 100.0, 17, true);
    let rows = Axis::new(0.5, 4.0, 7, true);
    for (steps, engine) in [
        (model::Steps::default(), gpu),
        (model::Steps::Fixed(100), gpu),
        (model::Steps::Fixed(100), &small),
    ] {
        let model = sweetspot::engine::Model {
            pulse_axis: Some(rows),
            lambda: 0.3,
            steps,
            ..transient_model(model::Pulse::HalfSine { duration: 1.0 }, 3.0)
        };
        let batch = Batch::grid(kappa, rows, Quantity::Eta).with_model(model.clone());
        let swept = engine.evaluate(&batch).unwrap();
        assert_eq!(swept.len(), kappa.n * rows.n);
        for r in 0..rows.n {
            let one = Batch::grid(kappa, Axis::new(0.3, 0.3, 1, false), Quantity::Eta).with_model(
                sweetspot::engine::Model {
                    pulse: model.row_pulse(&rows, r),
                    pulse_axis: None,
                    ..model.clone()
                },
            );
            let want = gpu.evaluate(&one).unwrap();
            let got = &swept[r * kappa.n..(r + 1) * kappa.n];
            assert_eq!(got, &want[..], "{steps:?} row {r}");
            if r > 0 {
                assert_ne!(
                    got,
                    &swept[(r - 1) * kappa.n..r * kappa.n],
                    "{steps:?}: rows {} and {r} are the same wave",
                    r - 1
                );
            }
        }
    }
}

/// What still has no GPU kernel says so instead of computing something else.
#[test]
fn transient_multiple_reflections_are_unsupported_on_the_gpu() {
    let Some(gpu) = gpu() else { return };
    let model = sweetspot::engine::Model {
        bit: Some(sweetspot::engine::Bit {
            tau_b: 1.0,
            steps_per_trip: None,
            stop: model::Stop::Passes(2),
        }),
        ..transient_model(model::Pulse::Exp, f64::INFINITY)
    };
    let batch = Batch::list(
        vec![CasePoint {
            kappa: 1.0,
            lambda: 0.5,
        }],
        Quantity::Eta,
    )
    .with_model(model);
    assert!(matches!(
        gpu.evaluate(&batch),
        Err(EngineError::Unsupported(_))
    ));
}

// ---------------------------------------------------------------------------------------
// The misfit kernel (shaders/misfit.wgsl) against its f64 twin (engine::misfit)

use sweetspot::engine::misfit::{misfit_case, reflected_uniform, MisfitJob};
use sweetspot::engine::Grid;
use sweetspot::model::interface::Law;

/// A noisy 96-node record on h = 0.06: compression, tension (separation), recompression
/// (re-contact with the interface's memory), noise everywhere (many regime switches).
fn misfit_record() -> (f64, Vec<f64>) {
    misfit_record_of(96, 0.06)
}

/// The record of [`misfit_record`] on `n` nodes of spacing `h`.
fn misfit_record_of(n: usize, h: f64) -> (f64, Vec<f64>) {
    let mut rng = Rng(77);
    let f = (0..n)
        .map(|k| {
            let t = k as f64 * h;
            let u = (rng.next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let s = if t < 2.0 {
                -(-t).exp() * t.min(0.2) * 5.0
            } else if t < 3.0 {
                0.3
            } else if t < 4.5 {
                -0.5
            } else {
                0.0
            };
            s + 0.04 * u
        })
        .collect();
    (h, f)
}

/// Targets for `shifts` candidate shifts: the model's reflected wave at (kappa 1.3, lambda
/// 0.35) moved by s - shifts/2 nodes, plus 2% noise.
fn misfit_targets(h: f64, inc: &[f64], gamma: f64, shifts: usize) -> Vec<f64> {
    let n = inc.len();
    let law = Law {
        kappa: 1.3,
        lambda: 0.35,
        gamma,
    };
    let mut fr = vec![0.0; n];
    reflected_uniform(law, h, inc, &mut fr);
    let mut rng = Rng(5);
    let mut t = vec![0.0; shifts * n];
    for s in 0..shifts {
        for k in 0..n {
            let j = (k as i64 + s as i64 - (shifts / 2) as i64).clamp(0, n as i64 - 1) as usize;
            let u = (rng.next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            t[s * n + k] = fr[j] + 0.02 * u;
        }
    }
    t
}

fn misfit_grid() -> Grid {
    Grid {
        kappa: Axis::new(0.05, 200.0, 64, true),
        lambda: Axis::new(0.0, 0.9, 32, false),
    }
}

/// Relative tolerance of a GPU misfit against the f64 one. Derivation: over n steps the f32
/// solver's f_r carries at most delta ~ n eps_32 ~ 6e-6 of rounding (each sub-step is exact,
/// the carried state is rounded once per step and damped; n = 96), the f32 targets and
/// incident wave eps_32 |y|, the Kahan sums ~eps_32 M. Cauchy-Schwarz bounds the misfit's
/// change by 2 delta sqrt(N M) + N delta^2: relative 2 delta sqrt(N / M) <= 2e-3 at the
/// noise floor here (M >= N 0.02^2/12 ~ 3e-3, N = 90). That worst case needs the rounding
/// aligned with the residual; uncorrelated, it averages down by ~sqrt(N): ~2e-4. Measured
/// worst 7.1e-6 (lavapipe, BENCHMARKS.md); the test takes 1e-4.
const MISFIT_RTOL: f64 = 1e-4;

/// Worst relative difference of the GPU map to the CPU's over `job`, with checks of the
/// argmin case and of every case's chosen shift.
fn misfit_check(gpu: &GpuEngine, job: &MisfitJob) -> f64 {
    let got = gpu.misfit(job).unwrap();
    let want = CpuEngine.misfit(job).unwrap();
    let n = job.incident.len();
    let cases = sweetspot::engine::Cases::Grid(job.grid);
    let mut worst: f64 = 0.0;
    for i in 0..job.grid.len() {
        let (g, w) = (got.misfit[i] as f64, want.misfit[i] as f64);
        assert!(g.is_finite() && g >= 0.0, "case {i}: {g}");
        let rel = (g - w).abs() / w;
        assert!(rel <= MISFIT_RTOL, "case {i}: gpu {g} cpu {w}");
        worst = worst.max(rel);
        // The GPU's shift: its f64 misfit alone is within the tolerance of the least.
        let s = got.shift[i] as usize;
        assert!(s < job.shifts, "case {i}: shift {s}");
        let c = cases.case(i);
        let law = Law {
            kappa: c.kappa,
            lambda: c.lambda,
            gamma: job.gamma,
        };
        let one = MisfitJob {
            targets: &job.targets[s * n..(s + 1) * n],
            shifts: 1,
            ..*job
        };
        let (at, _) = misfit_case(law, &one);
        assert!(
            at <= w * (1.0 + 2.0 * MISFIT_RTOL),
            "case {i}: shift {s}: {at} vs {w}"
        );
    }
    // The argmin: the same case, or one whose f64 misfit is within the tolerance of the least.
    let argmin = |m: &[f32]| (0..m.len()).min_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap();
    let (ig, iw) = (argmin(&got.misfit), argmin(&want.misfit));
    let (mg, mw) = (want.misfit[ig] as f64, want.misfit[iw] as f64);
    assert!(
        ig == iw || mg <= mw * (1.0 + 2.0 * MISFIT_RTOL),
        "argmin {ig} vs {iw}"
    );
    worst
}

/// 64 x 32 cases, kappa 0.05..200, lambda 0..0.9, gamma inf and finite, 1 and 5 shifts, on a
/// record that visits every regime: within MISFIT_RTOL of the f64 twin, the same argmin.
#[test]
fn misfit_matches_cpu_twin() {
    let Some(gpu) = gpu() else { return };
    let (h, inc) = misfit_record();
    let n = inc.len();
    let mut worst: f64 = 0.0;
    for gamma in [f64::INFINITY, 2.5] {
        for shifts in [1, 5] {
            let targets = misfit_targets(h, &inc, gamma, shifts);
            let job = MisfitJob {
                grid: misfit_grid(),
                gamma,
                h,
                incident: &inc,
                targets: &targets,
                shifts,
                compare: (3, n - 3),
            };
            let w = misfit_check(gpu, &job);
            eprintln!("misfit gamma {gamma} shifts {shifts}: worst relative difference {w:.2e}");
            worst = worst.max(w);
        }
    }
    eprintln!("misfit: worst relative difference {worst:.2e}");
}

/// Records beyond the f32 kernel's range (sums of squares near 1e37 at 2^57, an incident peak
/// of 2^-50 below F32_FORCE_MIN): the GPU engine runs them on the f64 twin, so the map is
/// the CPU's bit for bit and every misfit is finite and positive (never inf, NaN or zero).
#[test]
fn misfit_beyond_f32_is_the_cpu_twin_s() {
    let Some(gpu) = gpu() else { return };
    let (h, inc) = misfit_record();
    let n = inc.len();
    let targets = misfit_targets(h, &inc, f64::INFINITY, 3);
    for e in [57, -50] {
        let s = 2f64.powi(e);
        let (i, t): (Vec<f64>, Vec<f64>) = (
            inc.iter().map(|v| v * s).collect(),
            targets.iter().map(|v| v * s).collect(),
        );
        let job = MisfitJob {
            grid: misfit_grid(),
            gamma: f64::INFINITY,
            h,
            incident: &i,
            targets: &t,
            shifts: 3,
            compare: (3, n - 3),
        };
        assert!(sweetspot::engine::gpu::outside_f32_misfit(&job).is_some());
        let (got, want) = (gpu.misfit(&job).unwrap(), CpuEngine.misfit(&job).unwrap());
        assert_eq!(got, want, "2^{e}");
        assert!(
            got.misfit.iter().all(|m| m.is_finite() && *m > 0.0),
            "2^{e}"
        );
    }
}

/// MAX_SHIFTS shifts on a 600-node record (three segments of 256 steps on a software
/// adapter; the loop budget of misfit.wgsl's header at its largest): within MISFIT_RTOL.
#[test]
fn misfit_with_the_most_shifts_over_several_segments() {
    let Some(gpu) = gpu() else { return };
    let (h, inc) = misfit_record_of(600, 0.01);
    let n = inc.len();
    let shifts = sweetspot::engine::misfit::MAX_SHIFTS;
    let targets = misfit_targets(h, &inc, 2.0, shifts);
    let job = MisfitJob {
        grid: Grid {
            kappa: Axis::new(0.1, 100.0, 16, true),
            lambda: Axis::new(0.0, 0.8, 8, false),
        },
        gamma: 2.0,
        h,
        incident: &inc,
        targets: &targets,
        shifts,
        compare: (0, n),
    };
    let w = misfit_check(gpu, &job);
    eprintln!("misfit {shifts} shifts, {n} nodes: worst relative difference {w:.2e}");
}

/// Segments of 7 steps and tiny chunks give the same map, bit for bit, as one segment per
/// 256 steps in large chunks: the state between dispatches is kept exactly.
#[test]
fn misfit_segments_and_chunks_change_nothing() {
    let Some(gpu) = gpu() else { return };
    let (h, inc) = misfit_record();
    let n = inc.len();
    let targets = misfit_targets(h, &inc, 3.0, 4);
    let job = MisfitJob {
        grid: Grid {
            kappa: Axis::new(0.1, 50.0, 23, true),
            lambda: Axis::new(0.0, 0.8, 9, false),
        },
        gamma: 3.0,
        h,
        incident: &inc,
        targets: &targets,
        shifts: 4,
        compare: (0, n),
    };
    let Some(small) = open(GpuOptions {
        transient_segment: Some(7),
        ..tiny()
    }) else {
        return;
    };
    assert_eq!(small.misfit(&job).unwrap(), gpu.misfit(&job).unwrap());
}

/// The generating case of noiseless targets: the GPU's misfit there is f32 rounding only,
/// far below every other case's, and its shift is the matching one.
#[test]
fn misfit_is_least_at_the_generating_case() {
    let Some(gpu) = gpu() else { return };
    let (h, inc) = misfit_record();
    let n = inc.len();
    let grid = misfit_grid();
    let (ik, il) = (40, 12);
    let law = Law {
        kappa: grid.kappa.value(ik),
        lambda: grid.lambda.value(il),
        gamma: f64::INFINITY,
    };
    let mut fr = vec![0.0; n];
    reflected_uniform(law, h, &inc, &mut fr);
    let mut targets = vec![0.0; 3 * n];
    for k in 0..n {
        targets[k] = fr[k] + 0.1;
        targets[n + k] = fr[k];
        targets[2 * n + k] = -fr[k];
    }
    let job = MisfitJob {
        grid,
        gamma: f64::INFINITY,
        h,
        incident: &inc,
        targets: &targets,
        shifts: 3,
        compare: (0, n),
    };
    let m = gpu.misfit(&job).unwrap();
    let i = il * grid.kappa.n + ik;
    assert_eq!(m.shift[i], 1);
    assert!(m.misfit[i] < 1e-6, "{}", m.misfit[i]);
    let best = (0..m.misfit.len())
        .min_by(|&a, &b| m.misfit[a].total_cmp(&m.misfit[b]))
        .unwrap();
    assert_eq!(best, i);
}

/// `identify --backend gpu` on a synthetic record (kappa 2, lambda 0.3, 2% noise, 2000
/// samples; a 128 x 128 brute force so that it takes a second on a software adapter)
/// recovers kappa and lambda within 3%, with the brute force on the GPU; `--backend auto`
/// takes the GPU only when it is a real one.
#[test]
fn identify_on_the_gpu_recovers_the_interface() {
    let Some(gpu) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let w = dir.path().join("w.csv");
    let bin = || assert_cmd::Command::cargo_bin("sweetspot").unwrap();
    bin()
        .args([
            "synth", "--kappa", "2", "--lambda", "0.3", "--pulse", "rect:15",
        ])
        .args([
            "--duration",
            "20",
            "--pre",
            "1",
            "--noise",
            "0.02",
            "--seed",
            "9",
        ])
        .arg("-o")
        .arg(&w)
        .assert()
        .success();
    let grid = [
        "--kappa",
        "1e-2:1e2:128:log",
        "--lambda",
        "0:1.5:128",
        "--coarse",
        "64",
        "--json",
    ];
    let run = |backend: &str| {
        let out = bin()
            .arg("identify")
            .arg(&w)
            .args(grid)
            .args(["--backend", backend])
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
        v
    };
    let v = run("gpu");
    let engine = v["brute_force"]["engine"].as_str().unwrap().to_string();
    assert!(engine.starts_with("gpu"), "{v}");
    let (k, l) = (v["kappa"].as_f64().unwrap(), v["lambda"].as_f64().unwrap());
    assert!(
        (k / 2.0 - 1.0).abs() < 0.03 && (l / 0.3 - 1.0).abs() < 0.03,
        "{v}"
    );
    let auto = run("auto");
    let real = gpu.context().info.device_type != wgpu::DeviceType::Cpu;
    let took_gpu = auto["brute_force"]["engine"]
        .as_str()
        .unwrap()
        .starts_with("gpu");
    assert_eq!(took_gpu, real, "{auto}");
}

//! `sweetspot bench`: each engine kernel on fixed sizes, after a warm-up, and `map` end to
//! end (compute, render, PNG) on every engine in the same run.

use std::time::Instant;

use clap::Args;
use serde_json::{json, Value};

use crate::engine::{
    self, Backend, Batch, CpuEngine, Engine, GpuEngine, Model, Quantity, SolverChoice,
};
use crate::model::{Pulse, Steps};
use crate::render::{output, ColorScale, Colormap};
use crate::sample::Axis;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Side of the square closed-form grid.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u32).range(16..=65536))]
    pub side: u32,
    /// Side of the square `map` timed end to end (0: skip).
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u32).range(0..=32768))]
    pub map_side: u32,
    /// Side of the square grid of the time-stepped rows.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(2..=65536))]
    pub transient_side: u32,
    /// Steps per case of the time-stepped rows (uniform over the pulse).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub transient_steps: u32,
    /// BenchEngines repetitions (the best is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,
    /// Samples of the Monte Carlo row (closed form at one WOB, four uncertain inputs).
    #[arg(long, value_parser = super::args::count, default_value = "1e7")]
    pub mc_samples: u64,
    /// Samples of the Saltelli-design row: the Monte Carlo row's configuration as `mc --sobol
    /// --at sweet-spot` runs it over WOB 2-40 kN (d + 2 = 6 vectors per sample, each with its
    /// sweet-spot search; kernel mc_sobol).
    #[arg(long, value_parser = super::args::count, default_value = "1000")]
    pub sobol_samples: u64,
    /// Engines to time: all (the CPU and, where there is one, any GPU adapter, software
    /// ones included), cpu or gpu (an error without an adapter).
    #[arg(long, value_enum, default_value = "all")]
    pub engines: Engines,
    /// GPU adapter whose name contains this (see `sweetspot adapters`).
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Engines {
    All,
    Cpu,
    Gpu,
}

/// Best wall time of `repeat` runs of `f` after one warm-up run.
pub fn best_of(repeat: u32, mut f: impl FnMut() -> crate::Result<()>) -> crate::Result<f64> {
    f()?;
    let mut best = f64::INFINITY;
    for _ in 0..repeat {
        let t = Instant::now();
        f()?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best)
}

fn row(kernel: &str, what: &str, e: &dyn Engine, n: usize, s: f64) -> Value {
    json!({
        "kernel": kernel,
        "measure": what,
        "backend": e.backend(),
        "device": e.describe(),
        "n": n,
        "seconds": s,
        "cases_per_s": n as f64 / s,
    })
}

/// `map` end to end as the command runs it: evaluate, fit the colour scale, render with the
/// engine's renderer, write the PNG.
fn map_once(
    e: &dyn Engine,
    batch: &Batch,
    side: usize,
    png: &std::path::Path,
) -> crate::Result<()> {
    let values = e.evaluate(batch)?;
    let lut = Colormap::Viridis.lut();
    let px = e.render_heatmap(&values, side, side, &lut, ColorScale::fit(&values, false))?;
    output::write_png(png, &px, side as u32, side as u32)?;
    Ok(())
}

/// The engines a run times: the CPU engine unless `--engines gpu`, a GPU adapter unless
/// `--engines cpu` (its absence an error only with `--engines gpu`).
struct BenchEngines {
    cpu: Vec<Box<dyn Engine>>,
    gpu: Option<GpuEngine>,
}

impl BenchEngines {
    fn open(args: &BenchArgs) -> crate::Result<BenchEngines> {
        let mut cpu: Vec<Box<dyn Engine>> = Vec::new();
        let mut gpu: Option<GpuEngine> = None;
        if args.engines != Engines::Gpu {
            cpu.push(Box::new(CpuEngine));
        }
        if args.engines != Engines::Cpu {
            match engine::select::open_gpu(args.adapter.as_deref()) {
                Ok((g, _)) => gpu = Some(g),
                Err(e) if args.engines == Engines::Gpu => return Err(e.into()),
                Err(e) => errln!("bench: no GPU rows ({e})"),
            }
        }
        Ok(BenchEngines { cpu, gpu })
    }

    /// Every engine, the CPU first.
    fn all(&self) -> Vec<&dyn Engine> {
        self.cpu
            .iter()
            .map(|e| e.as_ref())
            .chain(self.gpu.as_ref().map(|g| g as &dyn Engine))
            .collect()
    }

    /// The GPU engine for the time-stepped rows: a real GPU, or any adapter with `--engines
    /// gpu` (on a software adapter, lavapipe: ~1e7 case-steps/s, a tenth of the CPU engine,
    /// they take minutes at the default sizes).
    fn gpu_transient(&self, args: &BenchArgs) -> Option<&GpuEngine> {
        self.gpu.as_ref().filter(|g| {
            args.engines == Engines::Gpu
                || engine::gpu::context::is_real_gpu(g.context().info.device_type)
        })
    }

    /// The CPU engines alone.
    fn cpu_only(&self) -> impl Iterator<Item = &dyn Engine> {
        self.cpu
            .iter()
            .map(|e| e.as_ref())
            .filter(|e| e.backend() == Backend::Cpu)
    }
}

/// The best of `repeat` kernel timestamps of `batch` on `g` (None where the adapter has no
/// timestamps).
fn best_kernel_seconds(g: &GpuEngine, batch: &Batch, repeat: u32) -> crate::Result<Option<f64>> {
    let mut best = f64::INFINITY;
    for _ in 0..repeat {
        match g.kernel_seconds(batch)? {
            Some(k) => best = best.min(k),
            None => break,
        }
    }
    Ok(best.is_finite().then_some(best))
}

/// The best time of evaluating `batch` on `e`.
fn time_evaluate(e: &dyn Engine, batch: &Batch, repeat: u32) -> crate::Result<f64> {
    best_of(repeat, || {
        std::hint::black_box(e.evaluate(batch)?);
        Ok(())
    })
}

/// The (kappa, lambda) square of `side` points of eta.
fn square(side: usize) -> Batch {
    Batch::grid(
        Axis::new(1e-2, 1e2, side, true),
        Axis::new(0.0, 1.0, side, false),
        Quantity::Eta,
    )
}

pub fn run(args: BenchArgs) -> crate::Result<()> {
    let engines = BenchEngines::open(&args)?;
    let mut results = Vec::new();
    closed_form_rows(&args, &engines, &mut results)?;
    if args.map_side > 0 {
        map_rows(&args, &engines, &mut results)?;
    }
    mc_rows(&args, &engines, &mut results)?;
    sobol_rows(&args, &engines, &mut results)?;
    transient_rows(&args, &engines, &mut results)?;
    accuracy_rows(&args, &engines, &mut results)?;
    reflection_rows(&args, &engines, &mut results)?;
    print(&args, &results);
    Ok(())
}

/// The closed form end to end on every engine; on the GPU also the device work alone
/// (kernels and chunk submits, no copy back to the host) and the kernel timestamps.
fn closed_form_rows(
    args: &BenchArgs,
    engines: &BenchEngines,
    results: &mut Vec<Value>,
) -> crate::Result<()> {
    let batch = square(args.side as usize);
    for e in engines.all() {
        let s = time_evaluate(e, &batch, args.repeat)?;
        results.push(row("closed_form", "end_to_end", e, batch.len(), s));
    }
    if let Some(g) = &engines.gpu {
        let s = best_of(args.repeat, || Ok(g.run_only(&batch)?))?;
        results.push(row("closed_form", "device_no_readback", g, batch.len(), s));
        if let Some(best) = best_kernel_seconds(g, &batch, args.repeat)? {
            results.push(row(
                "closed_form",
                "kernel_timestamps",
                g,
                batch.len(),
                best,
            ));
        }
    }
    Ok(())
}

/// `map` end to end (compute, render, PNG) on every engine.
fn map_rows(
    args: &BenchArgs,
    engines: &BenchEngines,
    results: &mut Vec<Value>,
) -> crate::Result<()> {
    let side = args.map_side as usize;
    let map = square(side);
    let dir = tempfile::tempdir().map_err(|e| output::OutputError::Io {
        path: "a temporary folder".into(),
        source: e,
    })?;
    let png = dir.path().join("map.png");
    for e in engines.all() {
        // Fewer repetitions: each one is a whole command's work.
        let s = best_of(args.repeat.min(3), || map_once(e, &map, side, &png))?;
        results.push(row("map_png", "end_to_end", e, map.len(), s));
    }
    Ok(())
}

/// Monte Carlo: generation (Philox, inversion), closed form and reduction, all included (on
/// the GPU: the kernel, the per-block sums added on the host and the counters read).
fn mc_rows(
    args: &BenchArgs,
    engines: &BenchEngines,
    results: &mut Vec<Value>,
) -> crate::Result<()> {
    let job = mc_bench_job(args.mc_samples);
    let mc_engines = engines
        .cpu_only()
        .chain(engines.gpu.as_ref().map(|g| g as &dyn Engine));
    for e in mc_engines {
        let s = best_of(args.repeat, || {
            std::hint::black_box(e.monte_carlo(&job, 0..job.blocks())?);
            Ok(())
        })?;
        results.push(json!({
            "kernel": "mc",
            "measure": "end_to_end",
            "backend": e.backend(),
            "device": e.describe(),
            "n": job.n,
            "seconds": s,
            "samples_per_s": job.n as f64 / s,
        }));
    }
    Ok(())
}

/// The Saltelli design at each vector's sweet spot (kernel mc_sobol; the indices, on the host,
/// are not timed): vectors per second, each of about 240 closed-form evaluations.
fn sobol_rows(
    args: &BenchArgs,
    engines: &BenchEngines,
    results: &mut Vec<Value>,
) -> crate::Result<()> {
    use crate::engine::sobol::{SobolJob, Vectors};
    let mc = mc_bench_job(1);
    let job = SobolJob {
        space: mc.space,
        wob: f64::NAN,
        at_spot: true,
        range: Some(crate::sample::Axis {
            lo: 2e3,
            hi: 4e4,
            n: 60,
            log: false,
        }),
        seed: 1,
        objective: crate::model::Objective::Eta,
        vectors: Vectors::Saltelli,
        curve: Vec::new(),
    };
    let n = args.sobol_samples;
    let vectors = n * job.per_sample() as u64;
    let sobol_engines = engines
        .cpu_only()
        .chain(engines.gpu.as_ref().map(|g| g as &dyn Engine));
    for e in sobol_engines {
        let s = best_of(args.repeat, || {
            std::hint::black_box(e.mc_sobol(&job, 0..n)?);
            Ok(())
        })?;
        results.push(json!({
            "kernel": "mc_sobol",
            "measure": "end_to_end",
            "backend": e.backend(),
            "device": e.describe(),
            "n": n,
            "vectors": vectors,
            "seconds": s,
            "vectors_per_s": vectors as f64 / s,
        }));
    }
    Ok(())
}

/// The time-stepped solver at fixed steps: the rigid hammer with gamma = inf (the row
/// compared with benches/python), then a finite gamma and a general pulse, on the CPU engine
/// and the GPU one (shaders/transient.wgsl) on the same batch.
fn transient_rows(
    args: &BenchArgs,
    engines: &BenchEngines,
    results: &mut Vec<Value>,
) -> crate::Result<()> {
    let m = args.transient_side as usize;
    let steps = args.transient_steps as usize;
    let gpu_transient = engines.gpu_transient(args);
    if engines.gpu.is_some() && gpu_transient.is_none() {
        errln!("bench: no GPU rows of the time-stepped solver on a software adapter (--engines gpu times them)");
    }
    let all_transient: Vec<&dyn Engine> = engines
        .cpu
        .iter()
        .map(|e| e.as_ref())
        .chain(gpu_transient.map(|g| g as &dyn Engine))
        .collect();
    let rows: [(&str, Pulse, f64); 3] = [
        ("transient", Pulse::Exp, f64::INFINITY),
        ("transient_gamma3", Pulse::Exp, 3.0),
        (
            "transient_halfsine",
            Pulse::HalfSine { duration: 2.0 },
            f64::INFINITY,
        ),
    ];
    for (name, pulse, gamma) in rows {
        let model = Model {
            pulse,
            gamma,
            solver: SolverChoice::Transient,
            steps: Steps::Fixed(steps),
            ..Model::default()
        };
        let batch = square(m).with_model(model);
        let case_steps = (batch.len() * steps) as f64;
        let mut timed = |e: &dyn Engine, measure: &str, s: f64| {
            results.push(json!({
                "kernel": name,
                "measure": measure,
                "backend": e.backend(),
                "device": e.describe(),
                "n": batch.len(),
                "steps": steps,
                "seconds": s,
                "cases_per_s": batch.len() as f64 / s,
                "case_steps_per_s": case_steps / s,
            }));
        };
        for &e in &all_transient {
            let s = time_evaluate(e, &batch, args.repeat)?;
            timed(e, "end_to_end", s);
        }
        if let Some(g) = gpu_transient {
            if let Some(best) = best_kernel_seconds(g, &batch, args.repeat)? {
                timed(g, "kernel_timestamps", best);
            }
        }
    }
    Ok(())
}

/// The default step choice (per-case step doubling to 1e-6, docs/model.md §7) at gamma 3,
/// every profile, on the CPU engines and the GPU one (`BenchEngines::gpu_transient`: its
/// step doubling holds 1e-5, engine/gpu/ladder.rs).
/// The `_rigid` rows are the smooth profiles with rigid unloading on the time-stepped solver.
/// The smooth profiles' rows at both gammas are the cases of the Numba twins
/// (benches/python/equal_accuracy.py).
fn accuracy_rows(
    args: &BenchArgs,
    engines: &BenchEngines,
    results: &mut Vec<Value>,
) -> crate::Result<()> {
    let m = args.transient_side as usize;
    let rows: [(&str, Pulse, f64); 8] = [
        ("accuracy_exp", Pulse::Exp, 3.0),
        ("accuracy_rect", Pulse::Rect { duration: 1.0 }, 3.0),
        ("accuracy_texp", Pulse::Texp, 3.0),
        ("accuracy_halfsine", Pulse::HalfSine { duration: 2.0 }, 3.0),
        ("accuracy_stepped", Pulse::Stepped { ratio: 3.0 }, 3.0),
        ("accuracy_exp_rigid", Pulse::Exp, f64::INFINITY),
        ("accuracy_texp_rigid", Pulse::Texp, f64::INFINITY),
        (
            "accuracy_halfsine_rigid",
            Pulse::HalfSine { duration: 2.0 },
            f64::INFINITY,
        ),
    ];
    for (name, pulse, gamma) in rows {
        let model = Model {
            pulse,
            gamma,
            solver: SolverChoice::Transient,
            steps: Steps::default(),
            ..Model::default()
        };
        let batch = square(m).with_model(model);
        let gpu = engines.gpu_transient(args).map(|g| g as &dyn Engine);
        for e in engines.cpu_only().chain(gpu) {
            let s = time_evaluate(e, &batch, args.repeat)?;
            results.push(json!({
                "kernel": name,
                "measure": "end_to_end",
                "backend": e.backend(),
                "device": e.describe(),
                "n": batch.len(),
                "accuracy": batch.model.step_accuracy(e.backend()),
                "gamma": super::args::gamma_json(gamma),
                "seconds": s,
                "cases_per_s": batch.len() as f64 / s,
            }));
        }
    }
    Ok(())
}

/// Multiple reflections (docs/model.md §8) at the default accuracy: a round trip of 4 T*
/// until settled, on a grid a sixteenth of the time-stepped rows' side (a case costs some
/// hundred passes' worth of steps where the interface is soft).
fn reflection_rows(
    args: &BenchArgs,
    engines: &BenchEngines,
    results: &mut Vec<Value>,
) -> crate::Result<()> {
    let mr = (args.transient_side as usize / 16).max(2);
    let model = Model {
        solver: SolverChoice::Transient,
        bit: Some(engine::Bit {
            tau_b: 4.0,
            steps_per_trip: None,
            stop: crate::model::Stop::Settled(1e-6),
        }),
        ..Model::default()
    };
    let batch = square(mr).with_model(model);
    for e in engines.cpu_only() {
        let s = time_evaluate(e, &batch, args.repeat)?;
        results.push(json!({
            "kernel": "reflections_tau4",
            "measure": "end_to_end",
            "backend": e.backend(),
            "device": e.describe(),
            "n": batch.len(),
            "accuracy": crate::model::pulse::DEFAULT_ACCURACY,
            "seconds": s,
            "cases_per_s": batch.len() as f64 / s,
        }));
    }
    Ok(())
}

/// The results: one JSON object with `--json`, else a line each.
fn print(args: &BenchArgs, results: &[Value]) {
    if args.json {
        outln!("{}", json!({ "results": results }));
        return;
    }
    for r in results {
        if let Some(cs) = r["case_steps_per_s"].as_f64() {
            outln!(
                "{:<18} {:<17} {:<4} n = {:>8}  {:>9.4} s  {:>8.3e} case-steps/s   ({})",
                r["kernel"].as_str().unwrap_or(""),
                r["measure"].as_str().unwrap_or(""),
                r["backend"].as_str().unwrap_or(""),
                r["n"],
                r["seconds"].as_f64().unwrap_or(0.0),
                cs,
                r["device"].as_str().unwrap_or("")
            );
            continue;
        }
        if let Some(acc) = r["accuracy"].as_f64() {
            outln!(
                "{:<18} {:<17} {:<4} n = {:>8}  {:>9.4} s  {:>8.3e} cases/s at accuracy {:e}   ({})",
                r["kernel"].as_str().unwrap_or(""),
                r["measure"].as_str().unwrap_or(""),
                r["backend"].as_str().unwrap_or(""),
                r["n"],
                r["seconds"].as_f64().unwrap_or(0.0),
                r["cases_per_s"].as_f64().unwrap_or(0.0),
                acc,
                r["device"].as_str().unwrap_or("")
            );
            continue;
        }
        outln!(
            "{:<12} {:<19} {:<4} n = {:>10}  {:>9.4} s  {:>8.1} M/s   ({})",
            r["kernel"].as_str().unwrap_or(""),
            r["measure"].as_str().unwrap_or(""),
            r["backend"].as_str().unwrap_or(""),
            r["n"],
            r["seconds"].as_f64().unwrap_or(0.0),
            r["cases_per_s"]
                .as_f64()
                .or(r["samples_per_s"].as_f64())
                .or(r["vectors_per_s"].as_f64())
                .unwrap_or(0.0)
                / 1e6,
            r["device"].as_str().unwrap_or("")
        );
    }
}

/// The benchmark's Monte Carlo: a DTH hammer in granite with four uncertain inputs (normal,
/// normal, triangular, lognormal), as in examples/dth_granite.toml.
pub fn mc_bench_job(n: u64) -> crate::engine::McJob {
    const CONFIG: &str = r#"
[hammer]
mass = 12.0
impact_velocity = { dist = "normal", mean = 9.0, std = 0.3 }
frequency = 25.0
[bit]
modulus = 210e9
density = 7850.0
area = 4.5e-3
[rock]
modulus = { dist = "normal", mean = 60e9, std = 6e9 }
density = { dist = "triangular", lo = 2600.0, mode = 2650.0, hi = 2700.0 }
area = 7.5e-2
specific_energy = { dist = "lognormal", median = 2.5e8, sigma = 0.25 }
hole_area = 1.04e-2
[interface]
law = "power"
stiffness_ref = 4e9
wob_ref = 8e3
exponent = 0.7
"#;
    let c =
        crate::config::Config::parse("bench", CONFIG).expect("the benchmark configuration parses");
    crate::engine::McJob::new(c.space(), 8e3, 1, n)
}

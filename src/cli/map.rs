//! `sweetspot map`: a quantity over a (kappa, lambda) grid.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde_json::json;

use super::args::{non_negative_axis, positive_axis, warn_range, KAPPA_RANGE, LAMBDA_MAX};
use super::mapfig::MapStyle;
use super::model_args::ModelArgs;
use super::progress::{allowed, Progress};
use crate::engine::tile::{self, MapInputs, MapTile};
use crate::engine::{self, check_host_memory, Backend, Batch, Quantity};
use crate::error::sig;
use crate::figures::{self, map::MapFigureStyle};
use crate::render::{self, output, Colormap};
use crate::sample::Axis;

#[derive(Debug, Args)]
pub struct MapArgs {
    /// Kappa axis LO:HI:N[:log] (columns, left to right).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_axis, default_value = "1e-2:1e2:1024:log")]
    pub kappa: Axis,
    /// Lambda axis LO:HI:N[:log] (rows, bottom to top); a single value when --pulse sweeps
    /// its parameter (the rows are then the pulse parameter).
    #[arg(long, allow_hyphen_values = true, value_parser = non_negative_axis, default_value = "0:1:512")]
    pub lambda: Axis,
    /// Quantity to map.
    #[arg(long, value_enum, default_value = "eta")]
    pub quantity: Quantity,
    /// Figure: an annotated map (PNG or SVG), lambda up, kappa right; with --bare the plain
    /// grid as PNG, one pixel per case.
    #[arg(short = 'o', long = "output", value_name = "FILE.png|FILE.svg")]
    pub output: Option<PathBuf>,
    /// Data: FILE.npy (float32, shape (n_lambda, n_kappa), metadata in FILE.json) or FILE.csv
    /// (long format kappa,lambda,value).
    #[arg(long, value_name = "FILE.npy|FILE.csv")]
    pub data: Option<PathBuf>,
    /// Colormap of the image.
    #[arg(long, value_enum, default_value = "viridis")]
    pub colormap: Colormap,
    #[command(flatten)]
    pub style: MapStyle,
    /// Engine: auto takes a discrete or integrated GPU when there is one, else the CPU; gpu takes
    /// any adapter, software ones included.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Use the adapter whose name contains this (case-insensitive; see `sweetspot adapters`).
    /// Overrides WGPU_ADAPTER_NAME.
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// Compute only shard I of N (1-based) of the lambda rows into --data FILE.npy (a tile, with
    /// FILE.json beside it); `sweetspot merge` joins the tiles.
    #[arg(long, value_parser = super::args::shard, value_name = "I/N")]
    pub shard: Option<super::args::Shard>,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Bytes per case that a map holds at once: the f32 values and the RGBA image.
const BYTES_PER_CASE: u64 = 4 + 4;

pub fn run(args: MapArgs) -> crate::Result<()> {
    let (mut model, spec) = args.model.model(None, None)?;
    // Rows: lambda, or the swept pulse parameter at one lambda.
    let rows = Batch::map_rows(args.lambda, &mut model)?;
    let (nk, nl) = (args.kappa.n as u64, rows.n as u64);
    if let Some(shard) = args.shard {
        if spec.sweep.is_some() {
            return Err(crate::InputError::new(
                "--shard",
                format!("{}/{}", shard.index, shard.count),
                "shards split lambda rows: a swept --pulse cannot be sharded",
            )
            .into());
        }
        return run_shard(args, shard, model);
    }
    warn_range("--kappa", args.kappa.lo, args.kappa.hi, KAPPA_RANGE);
    warn_range(
        "--lambda",
        args.lambda.lo,
        args.lambda.hi,
        (0.0, LAMBDA_MAX),
    );
    if let Some(o) = &args.output {
        let exts: &[&str] = if args.style.bare {
            &["png"]
        } else {
            &render::export::FIGURE_EXTS
        };
        output::check_output("--output", o, exts)?;
    }
    let data_csv = match &args.data {
        Some(d) => {
            output::check_output("--data", d, &["npy", "csv"])?;
            d.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        }
        None => false,
    };
    let cases = nk.saturating_mul(nl);
    let per_case = BYTES_PER_CASE + if data_csv { 48 } else { 0 };
    check_host_memory(
        &format!("--kappa x --lambda grid of {nk} x {nl} cases"),
        cases.saturating_mul(per_case),
    )?;
    // (u32 image dimensions: also the PNG limit.)
    if nk > u32::MAX as u64 || nl > u32::MAX as u64 {
        return Err(crate::InputError::new("--kappa", args.kappa.spec(), "too many points").into());
    }

    let backend = match engine::gpu::cpu_only_model(&model) {
        None => args.backend,
        Some(what) => engine::select::cpu_only_work(args.backend, what, true),
    };
    let batch = Batch::grid(args.kappa, rows, args.quantity).with_model(model);
    let closed_form_cases = batch.model.uses_closed_form().then_some(cases);
    let engine =
        engine::select::select_for(backend, args.adapter.as_deref(), closed_form_cases, true)?;
    let style = MapFigureStyle::from(&args.style);
    style.check()?;
    let t0 = Instant::now();
    // The time-stepped solver (minutes for multiple reflections) counts its cases as they
    // end; the closed form is done at once.
    let counted = !batch.model.uses_closed_form();
    let spin = Progress::new(
        counted.then_some(cases),
        &format!("evaluating {cases} cases"),
        allowed(args.json),
    );
    note_gpu_accuracy(engine.as_ref(), &batch.model);
    let counts = engine::Counts::default();
    let never = std::sync::atomic::AtomicBool::new(false);
    let values = spin.following(&counts.done, || {
        engine.evaluate_counted(&batch, &never, &counts)
    })?;
    let accuracy =
        report_reflections(&batch, &counts).or(batch.model.step_accuracy(engine.backend()));
    let compute_s = t0.elapsed().as_secs_f64();
    let stats = Stats::of(&values);

    // The image and the data are written side by side.
    let write_image = || -> crate::Result<Option<f64>> {
        let Some(o) = &args.output else {
            return Ok(None);
        };
        let t = Instant::now();
        spin.message("drawing the map");
        let scale = style.scale(&values)?;
        let lut = args.colormap.lut();
        if style.bare {
            let px = engine.render_heatmap(&values, nk as usize, nl as usize, &lut, scale)?;
            output::write_png(o, &px, nk as u32, nl as u32)?;
        } else {
            let grid = figures::map::Grid {
                values: &values,
                kappa: args.kappa,
                lambda: args.lambda,
                quantity: args.quantity,
                model: &batch.model,
            };
            let scene = figures::map::figure(engine.as_ref(), &grid, &style, lut, scale)?;
            render::export::write_scene(o, &scene)?;
        }
        Ok(Some(t.elapsed().as_secs_f64()))
    };
    let write_data = || -> crate::Result<Option<PathBuf>> {
        let Some(d) = &args.data else { return Ok(None) };
        if data_csv {
            write_csv(d, &batch, &values)?;
            return Ok(None);
        }
        output::write_npy(d, &values, &[nl, nk])?;
        let meta = output::sibling(d, "json");
        let describe = engine.describe();
        output::write_json(
            &meta,
            &MapMeta::of(&args, &batch, &describe, accuracy).json(&stats),
        )?;
        Ok(Some(meta))
    };
    // One group: the image, the data and its sidecar appear together (render::output).
    let (render_s, metadata_path) = output::group(|| {
        let (image, data) = rayon::join(write_image, write_data);
        Ok::<_, crate::Error>((image?, data?))
    })?;
    spin.finish();
    let (k_at, l_at) = (
        args.kappa.value(stats.argmax % nk as usize),
        rows.value(stats.argmax / nk as usize),
    );
    let row_name = match &batch.model.pulse_axis {
        Some(_) => batch.model.pulse.parameter_name().unwrap_or("parameter"),
        None => "lambda",
    };
    if args.json {
        outln!(
            "{}",
            json!({
                "image": args.output,
                "data": args.data,
                "metadata": metadata_path,
                "shape": [nl, nk],
                "quantity": args.quantity.name(),
                "min": stats.min,
                "max": stats.max,
                "argmax": {"kappa": k_at, row_name: l_at},
                "rows": row_name,
                "model": batch.model.describe(),
                "engine": engine.describe(),
                "compute_seconds": compute_s,
                "image_seconds": render_s,
            })
        );
    } else {
        outln!(
            "{} over {nl} x {nk} ({row_name} x kappa): min {}, max {} at kappa = {}, {row_name} = {}",
            args.quantity.name(),
            sig(stats.min as f64),
            sig(stats.max as f64),
            sig(k_at),
            sig(l_at)
        );
        for p in [&args.output, &args.data, &metadata_path]
            .into_iter()
            .flatten()
        {
            outln!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// Min, max and where the max is (NaNs ignored).
pub(crate) struct Stats {
    pub(crate) min: f32,
    pub(crate) max: f32,
    pub(crate) argmax: usize,
}

impl Stats {
    pub(crate) fn of(values: &[f32]) -> Stats {
        use crate::render::extremes;
        let (min, max) = extremes::range(values);
        // The first maximum, as a serial scan finds it (0 when nothing is above -inf).
        let argmax = if max > f32::NEG_INFINITY {
            extremes::first_index_of(values, max).unwrap_or(0)
        } else {
            0
        };
        Stats { min, max, argmax }
    }
}

/// A note on stderr where the GPU's f32 kernel holds the default step control to a looser
/// accuracy than the one asked (docs/model.md §7).
fn note_gpu_accuracy(engine: &dyn crate::engine::Engine, model: &crate::engine::Model) {
    let cpu = model.step_accuracy(crate::engine::Backend::Cpu);
    if let (Some(held), Some(asked)) = (model.step_accuracy(engine.backend()), cpu) {
        if held > asked {
            errln!(
                "note: the GPU's f32 kernel holds eta and ft_max to {} by step doubling ({} asked); --backend cpu holds {}",
                crate::error::num(held),
                crate::error::num(asked),
                crate::error::num(asked)
            );
        }
    }
}

/// Warnings for the runs of multiple reflections that stopped on a bound or whose step
/// control ended above the accuracy asked; returns the largest accuracy the step control
/// reached over the batch (None without multiple reflections or with `--steps`).
fn report_reflections(batch: &Batch, counts: &engine::Counts) -> Option<f64> {
    use std::sync::atomic::Ordering::Relaxed;
    let b = batch.model.bit?;
    let short = counts.short.load(Relaxed);
    let worst = counts.worst_accuracy();
    if short > 0 {
        let worst_text = if worst.is_finite() {
            format!("up to {worst:.1e}")
        } else {
            "no estimate for some (one level run)".to_string()
        };
        errln!(
            "warning: --bit-length {}: {short} of {} cases reached an accuracy of only {worst_text} ({} asked): their step levels stalled or ran out (docs/model.md §8: soft interfaces whose re-contacts move with the step, stiff fronts whose peak force converges at first order); the map's JSON gives the largest as accuracy",
            b.tau_b,
            batch.len(),
            crate::error::num(crate::model::pulse::DEFAULT_ACCURACY)
        );
    }
    let n = counts.capped.load(Relaxed);
    if n > 0 {
        errln!(
            "warning: --bit-length {}: {n} of {} cases stopped at the cost bound ({} steps or {} passes computed, {} passes in all) or the sampling-defect bound ({} of the impact energy) before the stop rule held; their values are off by up to the energy still in the bit and the hammer, or by that defect",
            b.tau_b,
            batch.len(),
            crate::model::reflections::MAX_STEPS,
            crate::model::reflections::MAX_PASSES,
            crate::model::reflections::MAX_ALL_PASSES,
            crate::model::reflections::DEFECT_MAX
        );
    }
    b.steps_per_trip.is_none().then_some(worst)
}

/// What a map's metadata (FILE.json beside FILE.npy) says besides its min and max.
pub(crate) struct MapMeta<'a> {
    pub(crate) quantity: Quantity,
    pub(crate) kappa: Axis,
    /// The name of the rows ("lambda", or the swept pulse parameter) and their axis.
    pub(crate) rows: &'a str,
    pub(crate) row_axis: Axis,
    /// The lambda axis, or the one lambda of a pulse sweep.
    pub(crate) lambda: serde_json::Value,
    pub(crate) model: String,
    /// gamma as every JSON output writes it (see `args::gamma_json`).
    pub(crate) gamma: serde_json::Value,
    pub(crate) engine: &'a str,
    /// The accuracy the default step control held every case to (`Model::step_accuracy`),
    /// or for multiple reflections the largest one their runs reached; None where there is
    /// no step control, or it is not known (a merge of tiles).
    pub(crate) accuracy: Option<f64>,
}

impl MapMeta<'_> {
    fn of<'a>(
        args: &MapArgs,
        batch: &'a Batch,
        engine: &'a str,
        accuracy: Option<f64>,
    ) -> MapMeta<'a> {
        let (rows, row_axis) = match &batch.model.pulse_axis {
            Some(a) => (
                batch.model.pulse.parameter_name().unwrap_or("parameter"),
                *a,
            ),
            None => ("lambda", args.lambda),
        };
        MapMeta {
            quantity: args.quantity,
            kappa: args.kappa,
            rows,
            row_axis,
            lambda: if batch.model.pulse_axis.is_some() {
                json!(batch.model.lambda)
            } else {
                json!(args.lambda)
            },
            model: batch.model.describe(),
            gamma: super::args::gamma_json(batch.model.gamma),
            engine,
            accuracy,
        }
    }

    pub(crate) fn json(&self, stats: &Stats) -> serde_json::Value {
        let mut j = json!({
            "program": concat!("sweetspot ", env!("CARGO_PKG_VERSION")),
            "quantity": self.quantity.name(),
            "dtype": "float32",
            "shape": [self.row_axis.n, self.kappa.n],
            "layout": format!("row-major: row i is {}[i], column j is kappa[j]", self.rows),
            "kappa": self.kappa,
            "rows": self.rows,
            self.rows: self.row_axis,
            "lambda": self.lambda,
            "axis_rule": "linear: lo + (hi - lo) i/(n - 1); log: exp(ln lo + (ln hi - ln lo) i/(n - 1))",
            "model": self.model,
            "gamma": self.gamma,
            "engine": self.engine,
            "min": stats.min,
            "max": stats.max,
        });
        if let Some(a) = self.accuracy {
            j["accuracy"] = json!(a);
        }
        j
    }
}

fn write_csv(
    path: &std::path::Path,
    batch: &Batch,
    values: &[f32],
) -> Result<(), output::OutputError> {
    use std::io::Write;
    output::write_atomic(path, |w| {
        let swept = batch.model.pulse_axis.is_some();
        let row = batch.model.pulse.parameter_name().unwrap_or("parameter");
        if swept {
            writeln!(w, "kappa,lambda,{row},{}", batch.quantity.name())?;
        } else {
            writeln!(w, "kappa,lambda,{}", batch.quantity.name())?;
        }
        for (i, v) in values.iter().enumerate() {
            // In a sweep the grid's row value is the pulse parameter.
            let c = batch.cases.case(i);
            if swept {
                writeln!(w, "{},{},{},{}", c.kappa, batch.model.lambda, c.lambda, v)?;
            } else {
                writeln!(w, "{},{},{}", c.kappa, c.lambda, v)?;
            }
        }
        Ok(())
    })
}

/// One shard of a map: the lambda rows of the shard, evaluated at the full axes' points (so every
/// value is bit-identical to the unsharded map's), written as an npy tile with its metadata.
fn run_shard(
    args: MapArgs,
    shard: super::args::Shard,
    model: crate::engine::Model,
) -> crate::Result<()> {
    use crate::engine::CasePoint;
    let data = args.data.clone().ok_or_else(|| {
        crate::InputError::new(
            "--shard",
            format!("{}/{}", shard.index, shard.count),
            "a shard writes its tile to --data FILE.npy",
        )
    })?;
    output::check_output("--data", &data, &["npy"])?;
    if let Some(o) = &args.output {
        return Err(crate::InputError::new(
            "--output",
            o.display(),
            "a shard writes no image: merge the tiles first (sweetspot merge ... -o FILE.png)",
        )
        .into());
    }
    let (nk, nl) = (args.kappa.n as u64, args.lambda.n as u64);
    let rows = tile::shard_rows(nl, shard.index, shard.count);
    let cases = (rows.end - rows.start).saturating_mul(nk);
    check_host_memory(
        &format!("shard {}/{} of {nl} x {nk} cases", shard.index, shard.count),
        cases.saturating_mul(16 + 4),
    )?;
    let kappas = args.kappa.values();
    let list: Vec<CasePoint> = rows
        .clone()
        .flat_map(|r| {
            let lambda = args.lambda.value(r as usize);
            kappas.iter().map(move |&kappa| CasePoint { kappa, lambda })
        })
        .collect();
    let backend = match engine::gpu::cpu_only_model(&model) {
        None => args.backend,
        Some(what) => engine::select::cpu_only_work(args.backend, what, !args.json),
    };
    let engine = engine::select_with(backend, args.adapter.as_deref(), !args.json)?;
    let inputs = MapInputs::new(args.quantity, args.kappa, args.lambda, &model);
    let batch = Batch::list(list, args.quantity).with_model(model);
    if !args.json {
        note_gpu_accuracy(engine.as_ref(), &batch.model);
    }
    let counts = engine::Counts::default();
    let values =
        engine.evaluate_counted(&batch, &std::sync::atomic::AtomicBool::new(false), &counts)?;
    report_reflections(&batch, &counts);
    let tile = MapTile::new(
        inputs,
        [shard.index, shard.count],
        &batch.model.describe(),
        &engine.describe(),
        &values,
    );
    let meta_path = output::sibling(&data, "json");
    // One group: the tile's npy and its sidecar appear together (render::output).
    output::group(|| {
        output::write_npy(&data, &values, &[rows.end - rows.start, nk])?;
        output::write_json(
            &meta_path,
            &serde_json::to_value(&tile).expect("plain data"),
        )
    })?;
    if args.json {
        outln!(
            "{}",
            json!({"shard": [shard.index, shard.count], "row_range": [rows.start, rows.end], "data": data, "metadata": meta_path})
        );
    } else {
        outln!(
            "shard {}/{}: lambda rows {}..{} of {nl}; wrote {} and {}",
            shard.index,
            shard.count,
            rows.start,
            rows.end,
            data.display(),
            meta_path.display()
        );
    }
    Ok(())
}

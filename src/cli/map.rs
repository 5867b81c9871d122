//! `sweetspot map`: a quantity over a (kappa, lambda) grid.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde_json::json;

use super::args::{non_negative_axis, positive_axis, warn_range, KAPPA_RANGE, LAMBDA_MAX};
use super::model_args::ModelArgs;
use crate::engine::{self, check_host_memory, Backend, Batch, Quantity};
use crate::render::{self, output, ColorScale, Colormap};
use crate::sample::Axis;

#[derive(Debug, Args)]
pub struct MapArgs {
    /// Kappa axis LO:HI:N[:log] (columns, left to right).
    #[arg(long, value_parser = positive_axis, default_value = "1e-2:1e2:1024:log")]
    pub kappa: Axis,
    /// Lambda axis LO:HI:N[:log] (rows, bottom to top); a single value when --pulse sweeps
    /// its parameter (the rows are then the pulse parameter).
    #[arg(long, value_parser = non_negative_axis, default_value = "0:1:512")]
    pub lambda: Axis,
    /// Quantity to map.
    #[arg(long, value_enum, default_value = "eta")]
    pub quantity: Quantity,
    /// Image of the grid (PNG), lambda up, kappa right.
    #[arg(short = 'o', long = "output", value_name = "FILE.png")]
    pub output: Option<PathBuf>,
    /// Data: FILE.npy (float32, shape (n_lambda, n_kappa), metadata in FILE.json) or FILE.csv
    /// (long format kappa,lambda,value).
    #[arg(long, value_name = "FILE.npy|FILE.csv")]
    pub data: Option<PathBuf>,
    /// Colormap of the image.
    #[arg(long, value_enum, default_value = "viridis")]
    pub colormap: Colormap,
    /// Engine: auto takes a GPU when there is one, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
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
    let rows = match spec.sweep {
        Some(axis) => {
            if args.lambda.n != 1 {
                return Err(crate::InputError::new(
                    "--lambda",
                    args.lambda.spec(),
                    "a swept --pulse maps over (kappa, pulse parameter): give one --lambda value",
                )
                .into());
            }
            model.lambda = args.lambda.lo;
            axis
        }
        None => args.lambda,
    };
    let (nk, nl) = (args.kappa.n as u64, rows.n as u64);
    warn_range("--kappa", args.kappa.lo, args.kappa.hi, KAPPA_RANGE);
    warn_range(
        "--lambda",
        args.lambda.lo,
        args.lambda.hi,
        (0.0, LAMBDA_MAX),
    );
    if let Some(o) = &args.output {
        output::check_output("--output", o, &["png"])?;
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

    let engine = engine::select(args.backend, true)?;
    let batch = Batch::grid(args.kappa, rows, args.quantity).with_model(model);
    let t0 = Instant::now();
    let values = engine.evaluate(&batch)?;
    let compute_s = t0.elapsed().as_secs_f64();
    let stats = Stats::of(&values);

    if let Some(o) = &args.output {
        let lut = args.colormap.lut();
        let px = render::heatmap(
            &values,
            nk as usize,
            nl as usize,
            &lut,
            ColorScale::fit(&values, false),
        );
        output::write_png(o, &px, nk as u32, nl as u32)?;
    }
    let mut metadata_path = None;
    if let Some(d) = &args.data {
        if data_csv {
            write_csv(d, &batch, &values)?;
        } else {
            output::write_npy(d, &values, &[nl, nk])?;
            let meta = output::sibling(d, "json");
            output::write_json(&meta, &metadata(&args, &batch, &engine.describe(), &stats))?;
            metadata_path = Some(meta);
        }
    }
    let (k_at, l_at) = (
        args.kappa.value(stats.argmax % nk as usize),
        rows.value(stats.argmax / nk as usize),
    );
    let row_name = match &batch.model.pulse_axis {
        Some(_) => batch.model.pulse.parameter_name().unwrap_or("parameter"),
        None => "lambda",
    };
    if args.json {
        println!(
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
            })
        );
    } else {
        println!(
            "{} over {nl} x {nk} ({row_name} x kappa): min {:.6}, max {:.6} at kappa = {k_at:.6}, {row_name} = {l_at:.6}",
            args.quantity.name(),
            stats.min,
            stats.max
        );
        for p in [&args.output, &args.data, &metadata_path]
            .into_iter()
            .flatten()
        {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// Min, max and where the max is (NaNs ignored).
struct Stats {
    min: f32,
    max: f32,
    argmax: usize,
}

impl Stats {
    fn of(values: &[f32]) -> Stats {
        let mut s = Stats {
            min: f32::INFINITY,
            max: f32::NEG_INFINITY,
            argmax: 0,
        };
        for (i, &v) in values.iter().enumerate() {
            if v < s.min {
                s.min = v;
            }
            if v > s.max {
                s.max = v;
                s.argmax = i;
            }
        }
        s
    }
}

fn metadata(args: &MapArgs, batch: &Batch, engine: &str, stats: &Stats) -> serde_json::Value {
    let (rows, row_axis) = match &batch.model.pulse_axis {
        Some(a) => (
            batch.model.pulse.parameter_name().unwrap_or("parameter"),
            *a,
        ),
        None => ("lambda", args.lambda),
    };
    json!({
        "program": concat!("sweetspot ", env!("CARGO_PKG_VERSION")),
        "quantity": args.quantity.name(),
        "dtype": "float32",
        "shape": [row_axis.n, args.kappa.n],
        "layout": format!("row-major: row i is {rows}[i], column j is kappa[j]"),
        "kappa": args.kappa,
        "rows": rows,
        rows: row_axis,
        "lambda": if batch.model.pulse_axis.is_some() { json!(batch.model.lambda) } else { json!(args.lambda) },
        "axis_rule": "linear: lo + (hi - lo) i/(n - 1); log: exp(ln lo + (ln hi - ln lo) i/(n - 1))",
        "model": batch.model.describe(),
        "engine": engine,
        "min": stats.min,
        "max": stats.max,
    })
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

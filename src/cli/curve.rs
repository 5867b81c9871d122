//! `sweetspot curve`: a quantity against kappa, one curve per impedance ratio, optima marked.

use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::args::{positive_axis, warn_range, KAPPA_RANGE, LAMBDA_MAX};
use super::progress::{allowed, Progress};
use crate::engine::{self, Backend, Batch, CasePoint, Quantity};
use crate::model::Objective;
use crate::render::plot::line_plot;
use crate::render::text::format_number;
use crate::render::{export, output};
use crate::sample::axis::{parse_value, Domain};
use crate::sample::Axis;

/// A comma-separated list of impedance ratios.
#[derive(Debug, Clone, PartialEq)]
pub struct LambdaList(pub Vec<f64>);

pub fn lambda_list(s: &str) -> Result<LambdaList, String> {
    let v = s
        .split(',')
        .map(|p| parse_value("", p, Domain::NonNegative).map_err(|e| format!("'{p}' {}", e.reason)))
        .collect::<Result<Vec<f64>, String>>()?;
    if v.len() > 20 {
        return Err("at most 20 curves".into());
    }
    Ok(LambdaList(v))
}

#[derive(Debug, Args)]
pub struct CurveArgs {
    /// Impedance ratios, comma-separated: one curve each.
    #[arg(long, value_parser = lambda_list, default_value = "0,0.1,0.3", value_name = "L1,L2,...")]
    pub lambda: LambdaList,
    /// Kappa axis LO:HI:N[:log].
    #[arg(long, value_parser = positive_axis, default_value = "1e-2:1e3:600:log")]
    pub kappa: Axis,
    /// Quantity on the y axis (default: the objective's efficiency, eta unless --objective
    /// says otherwise).
    #[arg(long, value_enum)]
    pub quantity: Option<Quantity>,
    /// The efficiency whose optimum is marked on each curve (docs/model.md §6): eta (the
    /// paper's) or eta_frag (the interface's loop alone). Without it the marker is the plotted
    /// quantity's own maximum.
    #[arg(long, value_enum, value_name = "OBJECTIVE")]
    pub objective: Option<Objective>,
    /// Figure, PNG or SVG.
    #[arg(short = 'o', long = "output", value_name = "FILE.png|FILE.svg")]
    pub output: Option<PathBuf>,
    /// The curves as CSV: a kappa column, then one column per curve.
    #[arg(long, value_name = "FILE.csv")]
    pub data: Option<PathBuf>,
    /// Title of the figure.
    #[arg(long)]
    pub title: Option<String>,
    /// Engine: auto takes a GPU when there is one, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

impl CurveArgs {
    /// The quantity plotted: `--quantity`, else the objective's efficiency.
    pub fn quantity(&self) -> Quantity {
        self.quantity
            .unwrap_or_else(|| Quantity::of_objective(self.objective.unwrap_or_default()))
    }
}

/// One curve to draw: its label and the cases along kappa.
///
/// Impact profiles (`--pulse`) add specs here: one per (profile, lambda), with the
/// profile carried in the cases once the engine's batch takes one.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveSpec {
    pub label: String,
    pub column: String,
    pub lambda: f64,
}

/// The curves the arguments ask for.
pub fn curve_specs(args: &CurveArgs) -> Vec<CurveSpec> {
    args.lambda
        .0
        .iter()
        .map(|&l| CurveSpec {
            label: format!("λ = {}", format_number(l, 4)),
            column: format!("{}_lambda_{l}", args.quantity().name()),
            lambda: l,
        })
        .collect()
}

pub fn run(args: CurveArgs) -> crate::Result<()> {
    warn_range("--kappa", args.kappa.lo, args.kappa.hi, KAPPA_RANGE);
    for &l in &args.lambda.0 {
        warn_range("--lambda", l, l, (0.0, LAMBDA_MAX));
    }
    if let Some(o) = &args.output {
        output::check_output("--output", o, &export::FIGURE_EXTS)?;
    }
    if let Some(d) = &args.data {
        output::check_output("--data", d, &["csv"])?;
    }
    if args.kappa.n < 2 {
        return Err(
            crate::InputError::new("--kappa", args.kappa.spec(), "a curve needs N >= 2").into(),
        );
    }
    if args.kappa.n > 1 << 20 {
        return Err(
            crate::InputError::new("--kappa", args.kappa.spec(), "at most 1048576 points").into(),
        );
    }
    let engine = engine::select(args.backend, true)?;
    let quantity = args.quantity();
    let specs = curve_specs(&args);
    let kappas = args.kappa.values();
    let progress = Progress::new(Some(specs.len() as u64), "curves", allowed(args.json));
    let mut curves = Vec::new();
    for s in &specs {
        let cases = kappas
            .iter()
            .map(|&kappa| CasePoint {
                kappa,
                lambda: s.lambda,
            })
            .collect();
        let values = engine.evaluate(&Batch::list(cases, quantity))?;
        let opt = crate::analysis::ridge::optimum(
            engine.as_ref(),
            quantity,
            args.objective,
            &args.kappa,
            s.lambda,
            &values,
        )?;
        curves.push((s, values, opt));
        progress.inc();
    }
    progress.finish();

    // One group: the figure and the data appear together (render::output).
    output::group(|| {
        if let Some(o) = &args.output {
            let drawn: Vec<crate::figures::curve::Curve> = curves
                .iter()
                .map(|(s, v, opt)| crate::figures::curve::Curve {
                    label: &s.label,
                    values: v,
                    optimum: *opt,
                })
                .collect();
            let plot = crate::figures::curve::curve_plot(
                &drawn,
                &args.kappa,
                quantity,
                args.objective,
                args.title.clone(),
            );
            export::write_scene(o, &line_plot(&plot))?;
        }
        if let Some(d) = &args.data {
            use std::io::Write;
            output::write_atomic(d, |w| {
                write!(w, "kappa")?;
                for (s, _, _) in &curves {
                    write!(w, ",{}", s.column)?;
                }
                writeln!(w)?;
                for (i, k) in kappas.iter().enumerate() {
                    write!(w, "{k}")?;
                    for (_, v, _) in &curves {
                        write!(w, ",{}", v[i])?;
                    }
                    writeln!(w)?;
                }
                Ok(())
            })?;
        }
        Ok::<_, crate::Error>(())
    })?;
    if args.json {
        let list: Vec<_> = curves
            .iter()
            .map(|(s, _, opt)| json!({"lambda": s.lambda, "optimum": opt}))
            .collect();
        let mut out = json!({
                "quantity": quantity.name(),
                "kappa": args.kappa,
                "curves": list,
                "image": args.output,
                "data": args.data,
                "engine": engine.describe(),
        });
        if let Some(o) = args.objective {
            out["objective"] = json!(o.name());
        }
        outln!("{out}");
    } else {
        outln!(
            "{:>10} {:>16} {:>14}  interior",
            "lambda",
            "kappa_opt",
            quantity.name()
        );
        for (s, _, o) in &curves {
            outln!(
                "{:>10.6} {:>16.9e} {:>14.10}  {}",
                s.lambda,
                o.kappa,
                o.value,
                if o.interior {
                    "yes"
                } else {
                    "no (at the end of --kappa)"
                }
            );
        }
        for p in [&args.output, &args.data].into_iter().flatten() {
            outln!("wrote {}", p.display());
        }
    }
    Ok(())
}

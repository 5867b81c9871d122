//! `sweetspot curve`: a quantity against kappa, one curve per impedance ratio, optima marked.

use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::args::{positive_axis, warn_range, KAPPA_RANGE, LAMBDA_MAX};
use super::progress::{allowed, Progress};
use crate::analysis::ridge::ridge_of;
use crate::engine::{self, Backend, Batch, CasePoint, Engine, Quantity};
use crate::model::Objective;
use crate::render::figure::{quantity_label, KAPPA_LABEL};
use crate::render::plot::{auto_range, line_plot, LinePlot, PlotAxis, Series};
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
            .unwrap_or_else(|| objective_quantity(self.objective.unwrap_or_default()))
    }
}

/// The engine's quantity of an objective's efficiency.
pub fn objective_quantity(objective: Objective) -> Quantity {
    Quantity::of_objective(objective)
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

/// The optimum of one curve: where it is, its value, and whether it lies inside the range.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Optimum {
    pub kappa: f64,
    pub value: f64,
    pub interior: bool,
}

/// The optimum marked on a curve of `q`. With an objective (or when `q` is eta or eta_frag,
/// its own objective), the objective's maximiser refined in f64 (analysis::ridge), and the
/// value of `q` there; other quantities take the sampled maximum, interior when it is not at
/// either end.
pub fn optimum(
    engine: &dyn Engine,
    q: Quantity,
    objective: Option<Objective>,
    kappa: &Axis,
    lambda: f64,
    values: &[f32],
) -> Result<Optimum, crate::engine::EngineError> {
    let objective = objective.or(match q {
        Quantity::Eta => Some(Objective::Eta),
        Quantity::EtaFrag => Some(Objective::EtaFrag),
        _ => None,
    });
    if let Some(objective) = objective.filter(|_| kappa.n >= 3 && kappa.hi > kappa.lo) {
        let r = ridge_of(
            engine,
            Axis::new(lambda, lambda, 1, false),
            kappa.lo,
            kappa.hi,
            &Default::default(),
            objective,
        )?[0];
        let value = if objective_quantity(objective) == q {
            r.eta_max
        } else {
            let case = CasePoint {
                kappa: r.kappa_opt,
                lambda,
            };
            engine.evaluate(&Batch::list(vec![case], q))?[0] as f64
        };
        return Ok(Optimum {
            kappa: r.kappa_opt,
            value,
            interior: r.interior && r.kappa_opt > kappa.lo,
        });
    }
    let (mut j, mut best) = (0, f32::NEG_INFINITY);
    for (i, &v) in values.iter().enumerate() {
        if v > best {
            (j, best) = (i, v);
        }
    }
    Ok(Optimum {
        kappa: kappa.value(j),
        value: best as f64,
        interior: j > 0 && j + 1 < values.len(),
    })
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
        let opt = optimum(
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
            let (long, _) = quantity_label(quantity);
            let series: Vec<Series> = curves
                .iter()
                .map(|(s, v, opt)| Series {
                    label: s.label.clone(),
                    points: kappas.iter().zip(v).map(|(&k, &y)| (k, y as f64)).collect(),
                    marker: opt.interior.then_some((opt.kappa, opt.value)),
                })
                .collect();
            let (ylo, yhi) = auto_range(
                curves
                    .iter()
                    .flat_map(|(_, v, _)| v.iter().map(|&y| y as f64)),
                false,
                Some(0.0),
            );
            let plot = LinePlot {
                title: args
                    .title
                    .clone()
                    .unwrap_or_else(|| crate::figures::capitalise(long) + " against κ"),
                x: PlotAxis {
                    label: KAPPA_LABEL.into(),
                    lo: args.kappa.lo,
                    hi: args.kappa.hi,
                    log: args.kappa.log,
                },
                y: PlotAxis {
                    label: long.into(),
                    lo: ylo,
                    hi: yhi,
                    log: false,
                },
                series,
                refs: Vec::new(),
                marker_label: Some(match args.objective {
                    Some(o) if objective_quantity(o) != quantity => {
                        format!("optimum of {}", quantity_label(objective_quantity(o)).1)
                    }
                    _ => "optimum".into(),
                }),
                width: 720,
                height: 440,
            };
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

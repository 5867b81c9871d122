//! `sweetspot identify`: kappa, lambda (and gamma) of the interface from measured incident and
//! reflected waves (docs/model.md §12).

// Index loops over nodes, cases and shifts, as the WGSL twin writes them.
#![allow(clippy::needless_range_loop)]

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use serde_json::Value;

use super::args::{non_negative, non_negative_axis, positive, positive_axis};
use crate::analysis::eq16::THRESHOLD;
use crate::analysis::identify::{
    FitOptions, IncidentModel, ALIGN_STEPS, COARSE_SAMPLES, TRIM_LEVEL,
};
use crate::analysis::record::Record;
use crate::analysis::report;
use crate::engine::{self, Backend};
use crate::figures::identify::{landscape_scene, waves_scene, Units, Waves};
use crate::render::text::format_number;
use crate::render::{export, output};
use crate::sample::pulse_spec::TimeUnit;
use crate::sample::Axis;
use crate::InputError;

/// Units of the force columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ForceUnit {
    /// Units of F* (dimensionless).
    #[value(name = "f*", alias = "fstar")]
    FStar,
    /// Newtons: divided by F* (from --force-scale or the SI inputs).
    #[value(name = "N", alias = "n")]
    Newton,
}

/// `--incident`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Incident {
    /// Measured, with its noise's bias removed and the intervals widened by a parametric
    /// bootstrap.
    Bootstrap,
    /// Estimated jointly with the interface (errors in variables).
    Joint,
    /// The measured wave as it is.
    Measured,
}

impl From<Incident> for IncidentModel {
    fn from(i: Incident) -> Self {
        match i {
            Incident::Bootstrap => IncidentModel::Bootstrap,
            Incident::Joint => IncidentModel::Joint,
            Incident::Measured => IncidentModel::Measured,
        }
    }
}

const SI: &str = "SI bit and hammer (for the scales T* and F*)";

#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// CSV with the header t,f_i,f_r: incident and reflected force at one section, the
    /// reflected one already shifted to the interface.
    #[arg(value_name = "FILE.csv")]
    pub input: PathBuf,
    /// Unit of the time column (and of --baseline, --window, --align).
    #[arg(long, value_enum, default_value = "t*")]
    pub time_unit: TimeUnit,
    /// Unit of the force columns.
    #[arg(long, value_enum, default_value = "f*")]
    pub force_unit: ForceUnit,
    /// T* in seconds (with --time-unit s), instead of the SI inputs.
    #[arg(long, value_parser = positive)]
    pub time_scale: Option<f64>,
    /// F* in newtons (with --force-unit N), instead of the SI inputs.
    #[arg(long, value_parser = positive)]
    pub force_scale: Option<f64>,
    /// Hammer (piston) mass, kg.
    #[arg(long, value_parser = positive, help_heading = SI)]
    pub hammer_mass: Option<f64>,
    /// Impact velocity, m/s.
    #[arg(long, value_parser = positive, help_heading = SI)]
    pub impact_velocity: Option<f64>,
    /// Bit Young's modulus, Pa.
    #[arg(long, value_parser = positive, help_heading = SI)]
    pub bit_modulus: Option<f64>,
    /// Bit density, kg/m^3.
    #[arg(long, value_parser = positive, help_heading = SI)]
    pub bit_density: Option<f64>,
    /// Bit cross-section, m^2.
    #[arg(long, value_parser = positive, help_heading = SI)]
    pub bit_area: Option<f64>,
    /// Subtract from each wave its mean over the first T of the record (pre-trigger).
    #[arg(long, value_name = "T", value_parser = positive)]
    pub baseline: Option<f64>,
    /// Use only the samples with T0 <= t <= T1.
    #[arg(long, value_name = "T0:T1")]
    pub window: Option<String>,
    /// Search the shift of the reflected wave within +-MAX (fitted with kappa and lambda).
    #[arg(long, value_name = "MAX", value_parser = non_negative, default_value_t = 0.0)]
    pub align: f64,
    /// Candidate shifts of the brute force when aligning.
    #[arg(long, default_value_t = ALIGN_STEPS as u32, value_parser = clap::value_parser!(u32).range(2..=64))]
    pub align_steps: u32,
    /// Unloading slope ratio gamma (>= 1, or inf): held fixed unless --fit-gamma.
    #[arg(long, value_parser = gamma, default_value = "inf")]
    pub gamma: f64,
    /// Fit gamma as well (starting from --gamma).
    #[arg(long)]
    pub fit_gamma: bool,
    /// Brute-force kappa axis LO:HI:N[:log].
    #[arg(long, value_parser = positive_axis, default_value = "1e-2:1e2:1024:log")]
    pub kappa: Axis,
    /// Brute-force lambda axis LO:HI:N[:log].
    #[arg(long, value_parser = non_negative_axis, default_value = "0:1.5:1024")]
    pub lambda: Axis,
    /// Samples of the brute force's box-averaged copy of the record.
    #[arg(long, default_value_t = COARSE_SAMPLES as u32, value_parser = clap::value_parser!(u32).range(8..=100000))]
    pub coarse: u32,
    /// Fit only where the waves exceed this fraction of the incident peak (with margins);
    /// 0 fits the whole record.
    #[arg(long, value_parser = non_negative, default_value_t = TRIM_LEVEL)]
    pub trim: f64,
    /// The incident wave that drives the model: bootstrap takes it as measured and removes
    /// the bias its noise gives the fit, with intervals that count both waves' noise (a
    /// parametric bootstrap of 40 refits); measured takes it as it is (intervals from the
    /// reflected wave's noise only); joint estimates it with kappa and lambda (it does not
    /// remove the bias). Noise levels are estimated from the record; docs/model.md §12.
    #[arg(long, value_enum, default_value = "bootstrap")]
    pub incident: Incident,
    /// Loading-phase threshold of the paper's estimate, relative to the peaks.
    #[arg(long, value_parser = non_negative, default_value_t = THRESHOLD)]
    pub eq16_threshold: f64,
    /// Write t, f_i, f_r, f_r_model, residual, lambda_eq16 (units of T*, F*) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub waves: Option<PathBuf>,
    /// Plot of the waves (PNG or SVG): incident, measured and fitted reflected waves with the
    /// fitted window shaded; the residual below.
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Misfit landscape of the brute force over (kappa, lambda) (PNG or SVG, log colour
    /// scale, dark is small) with the fit marked.
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub landscape: Option<PathBuf>,
    /// Engine of the brute force: auto takes a discrete or integrated GPU when there is one
    /// (shaders/misfit.wgsl), else the CPU; gpu takes any adapter, software ones included.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Use the adapter whose name contains this (case-insensitive; see `sweetspot adapters`).
    /// Overrides WGPU_ADAPTER_NAME.
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// gamma: a number >= 1 or inf (above 1e16: inf), as every command reads it.
fn gamma(s: &str) -> Result<f64, String> {
    super::model_args::gamma(s)
}

/// The bar's numbers from the SI inputs, when given: (T*, F*, EA, c, m_h).
struct Bar {
    time_scale: Option<f64>,
    force_scale: Option<f64>,
    /// (E A, c, m_h) when the stiffness can be given in N/m.
    stiffness: Option<(f64, f64, f64)>,
}

impl IdentifyArgs {
    fn bar(&self) -> Bar {
        let (e, rho, a) = (self.bit_modulus, self.bit_density, self.bit_area);
        let c = match (e, rho) {
            (Some(e), Some(r)) => Some((e / r).sqrt()),
            _ => None,
        };
        let ea = e.zip(a).map(|(e, a)| e * a);
        let time_scale = match (self.hammer_mass, c, ea) {
            (Some(m), Some(c), Some(ea)) => Some(m * c / ea), // T* = m_h c/(E A) (P 7)
            _ => None,
        };
        let force_scale = match (self.impact_velocity, c, ea) {
            (Some(v), Some(c), Some(ea)) => Some(ea * v / c), // F* = E A V0/c (P 7)
            _ => None,
        };
        let stiffness = match (ea, c, self.hammer_mass) {
            (Some(ea), Some(c), Some(m)) => Some((ea, c, m)),
            _ => None,
        };
        Bar {
            time_scale,
            force_scale,
            stiffness,
        }
    }

    fn scales(&self, bar: &Bar) -> Result<(f64, f64), InputError> {
        let t = match self.time_unit {
            TimeUnit::TStar => 1.0,
            TimeUnit::Seconds => self.time_scale.or(bar.time_scale).ok_or_else(|| {
                InputError::new(
                    "--time-scale",
                    "(missing)",
                    "--time-unit s needs T*: give --time-scale SECONDS, or --hammer-mass --bit-modulus --bit-density --bit-area",
                )
            })?,
        };
        let f = match self.force_unit {
            ForceUnit::FStar => 1.0,
            ForceUnit::Newton => self.force_scale.or(bar.force_scale).ok_or_else(|| {
                InputError::new(
                    "--force-scale",
                    "(missing)",
                    "--force-unit N needs F*: give --force-scale NEWTONS, or --impact-velocity --bit-modulus --bit-density --bit-area",
                )
            })?,
        };
        Ok((t, f))
    }
}

fn parse_window(s: &str) -> Result<(f64, f64), InputError> {
    let err = |r: &str| InputError::new("--window", s, r);
    let (a, b) = s.split_once(':').ok_or_else(|| err("expected T0:T1"))?;
    let a: f64 = a.trim().parse().map_err(|_| err("T0 is not a number"))?;
    let b: f64 = b.trim().parse().map_err(|_| err("T1 is not a number"))?;
    if !a.is_finite() || !b.is_finite() {
        return Err(err("T0 and T1 must be finite"));
    }
    if b <= a {
        return Err(err("T1 must be above T0"));
    }
    Ok((a, b))
}

pub fn run(args: IdentifyArgs) -> crate::Result<()> {
    for (flag, p, exts) in [
        ("--waves", &args.waves, &["csv"][..]),
        ("--plot", &args.plot, &export::FIGURE_EXTS[..]),
        ("--landscape", &args.landscape, &export::FIGURE_EXTS[..]),
    ] {
        if let Some(p) = p {
            output::check_output(flag, p, exts)?;
        }
    }
    let window = args.window.as_deref().map(parse_window).transpose()?;
    let bar = args.bar();
    let (ts, fs) = args.scales(&bar)?;
    let file = args.input.display().to_string();
    let in_err = |reason: String| InputError::new("input", &file, reason);
    let rec = Record::read(&args.input, ts, fs).map_err(in_err)?;
    let prep = report::Preparation {
        baseline: args.baseline.map(|b| (b / ts, b)),
        window: window.map(|(a, b)| ((a / ts, b / ts), args.window.clone().unwrap_or_default())),
    };
    let prepared = report::prepare(rec, &prep, &file)?;
    if prepared.resampled {
        errln!(
            "note: {file}: the time step is not uniform; resampled to {} samples at step {:.6e} T*",
            prepared.rec.len(),
            prepared.step
        );
    }
    for w in &prepared.warnings {
        errln!("warning: {file}: {w}");
    }
    let opts = FitOptions {
        kappa: args.kappa,
        lambda: args.lambda,
        gamma: args.gamma,
        fit_gamma: args.fit_gamma,
        align: args.align / ts,
        align_steps: args.align_steps as usize,
        coarse: args.coarse as usize,
        trim: args.trim,
        incident: args.incident.into(),
    };
    // auto: a real GPU when there is one, else the CPU (a software adapter is slower).
    let engine = engine::select_with(args.backend, args.adapter.as_deref(), true)?;
    let id = report::identify_prepared(engine.as_ref(), prepared, &opts, args.eq16_threshold)?;
    let (rec, f, l16, window_t) = (&id.rec, &id.fit, &id.lambda_eq16, id.window);
    // One group: the waves, the plot and the landscape appear together (render::output).
    output::group(|| {
        if let Some(p) = &args.waves {
            output::write_atomic(p, |w| {
                writeln!(w, "t,f_i,f_r,f_r_model,residual,lambda_eq16")?;
                for k in 0..rec.len() {
                    writeln!(
                        w,
                        "{:e},{:e},{:e},{:e},{:e},{:e}",
                        rec.t[k],
                        rec.fi[k],
                        f.measured[k],
                        f.model[k],
                        f.model[k] - f.measured[k],
                        l16[k]
                    )?;
                }
                Ok(())
            })?;
        }
        if let Some(p) = &args.plot {
            let units = Units {
                time_s: (args.time_unit == TimeUnit::Seconds).then_some(ts),
                force_n: (args.force_unit == ForceUnit::Newton).then_some(fs),
            };
            let w = Waves {
                t: &rec.t,
                incident: &rec.fi,
                measured: &f.measured,
                model: &f.model,
                window: window_t,
            };
            let scene = waves_scene(&w, units, (f.kappa.value, f.lambda.value));
            export::write_scene(p, &scene)?;
        }
        if let Some(p) = &args.landscape {
            let scene = landscape_scene(
                &f.brute.grid.kappa,
                &f.brute.grid.lambda,
                &f.brute.map.misfit,
                (f.kappa.value, f.lambda.value),
                f.residual,
            );
            export::write_scene(p, &scene)?;
        }
        Ok::<_, crate::Error>(())
    })?;
    for w in &id.edge_warnings {
        errln!("{w}");
    }
    let ctx = report::IdentifyContext {
        input: Some(&args.input),
        waves: args.waves.as_deref(),
        plot: args.plot.as_deref(),
        landscape: args.landscape.as_deref(),
        stiffness: bar.stiffness,
        time_scale: bar.time_scale.or(args.time_scale),
        force_scale: bar.force_scale.or(args.force_scale),
    };
    let out = id.json(&ctx, &engine.describe());
    if args.json {
        outln!("{out}");
    } else {
        print_table(&out);
    }
    Ok(())
}

fn print_table(out: &Value) {
    let fmt = |v: &Value| match v {
        Value::Number(n) if n.is_u64() => n.to_string(),
        Value::Number(n) => format!("{:.6}", n.as_f64().unwrap_or(f64::NAN)),
        Value::Array(a) => format!(
            "[{}]",
            a.iter()
                .map(|x| match x.as_f64() {
                    Some(v) => format!("{v:.6}"),
                    None => x.to_string(),
                })
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Value::Null => "-".into(),
        other => other.to_string(),
    };
    let rows: &[(&str, &str)] = &[
        ("kappa", "scaled interface stiffness (fit)"),
        ("kappa_ci", "  95% interval"),
        ("lambda", "bit/rock impedance ratio (fit)"),
        ("lambda_ci", "  95% interval"),
        ("gamma", "unloading slope ratio"),
        ("gamma_ci", "  95% interval"),
        ("shift", "shift of the reflected wave, T*"),
        ("shift_ci", "  95% interval"),
        ("residual", "RMS residual, F*"),
        ("residual_relative", "  over the incident peak"),
        ("samples", "samples compared"),
        ("fit_window", "fitted window, T*"),
        ("lambda_eq16", "paper's estimate (P 16), loading phase RMS"),
        ("lambda_eq16_phase", "  loading phase, T*"),
        (
            "lambda_eq16_valid",
            "  large-kappa condition holds at the fit",
        ),
        ("lambda_eq16_lag", "  its relative error at the fit"),
        ("stiffness_n_per_m", "interface stiffness K, N/m"),
        ("stiffness_ci_n_per_m", "  95% interval"),
        ("rock_impedance_kg_per_s", "rock impedance Z_r, kg/s"),
    ];
    for &(key, label) in rows {
        if let Some(v) = out.get(key) {
            outln!("{key:<24}{:>34}   {label}", fmt(v));
        }
    }
    let b = &out["brute_force"];
    outln!(
        "brute force: {} cases on {} samples in {:.2} s ({}); refinement {} iterations, {:.3} s",
        b["cases"],
        b["coarse_samples"],
        b["seconds"].as_f64().unwrap_or(0.0),
        b["engine"].as_str().unwrap_or(""),
        out["refinement"]["iterations"],
        out["refinement"]["seconds"].as_f64().unwrap_or(0.0)
    );
    let n = &out["noise"];
    let sigma = |k: &str| format_number(n[k].as_f64().unwrap_or(f64::NAN), 3);
    let how = match n["incident_model"].as_str() {
        Some("bootstrap") => format!(
            "bootstrap: the incident noise's bias removed and the intervals from {} refits (in the refinement's time)",
            n["bootstrap_replicas"]
        ),
        Some("joint") => "joint: estimated with kappa and lambda".into(),
        _ => "measured: taken as it is (intervals from the reflected wave's noise)".into(),
    };
    outln!(
        "incident wave {how}; noise estimated on the record: incident {} F*, reflected {} F*",
        sigma("incident"),
        sigma("reflected")
    );
}

//! `sweetspot paper`: the paper's analysis from the engine's own numbers, as figures and a
//! report (report.md, report.html) that lists each claim of docs/model.md §5 with the computed value
//! and whether it holds.

use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use super::mapfig::{self, Levels, MapStyle};
use super::progress::{allowed, Progress};
use crate::analysis::claims::{self, Claim};
use crate::analysis::lambda_critical;
use crate::engine::{self, Backend, Batch, Engine, Quantity};
use crate::engine::{CpuEngine, Model};
use crate::model::{Pulse, Steps};
use crate::render::figure::{self, KAPPA_LABEL};
use crate::render::plot::{auto_range, line_plot, LinePlot, PlotAxis, RefLine, Series};
use crate::render::{self, export, output, Colormap};
use crate::sample::Axis;
use crate::InputError;

#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Folder for the figures and the report (created if missing; its parent must exist).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
    /// Kappa points of each map (lambda gets half as many).
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(32..=4096))]
    pub resolution: u32,
    /// Colormap of the maps.
    #[arg(long, value_enum, default_value = "viridis")]
    pub colormap: Colormap,
    /// Engine: auto takes a GPU when there is one, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Print one JSON object on stdout (the claims and the files).
    #[arg(long)]
    pub json: bool,
}

/// An impact profile of the side-by-side comparison (docs/model.md §2).
///
/// The rigid hammer is the closed form; the others run the time-stepped solver with
/// automatic steps to an interpolation tolerance of 1e-6 of the peak (second order: the
/// efficiency is then good to about 1e-6 as well, far below what a colour map shows).
pub struct Profile {
    pub name: &'static str,
    pub label: &'static str,
    pub pulse: Pulse,
}

/// Interpolation tolerance of the profile panels' automatic steps.
const PROFILE_TOL: f64 = 1e-6;

impl Profile {
    fn batch(&self, kappa: Axis, lambda: Axis, q: Quantity) -> Batch {
        let model = Model {
            pulse: self.pulse.clone(),
            steps: Steps::Auto { tol: PROFILE_TOL },
            ..Model::default()
        };
        Batch::grid(kappa, lambda, q).with_model(model)
    }
}

pub fn profiles() -> Vec<Profile> {
    vec![
        Profile {
            name: "exp",
            label: "rigid hammer, f_{i} = −e^{−τ}",
            pulse: Pulse::Exp,
        },
        Profile {
            name: "rect:2",
            label: "elastic hammer, rect:2",
            pulse: Pulse::Rect { duration: 2.0 },
        },
        Profile {
            name: "texp",
            label: "FE load, −τ e^{−τ}",
            pulse: Pulse::Texp,
        },
        Profile {
            name: "halfsine:2",
            label: "half sine, D = 2",
            pulse: Pulse::HalfSine { duration: 2.0 },
        },
        Profile {
            name: "stepped:2",
            label: "stepped hammer, A_{h}/A = 2",
            pulse: Pulse::Stepped { ratio: 2.0 },
        },
    ]
}

/// A figure of the report: file name and caption.
struct Figure {
    file: String,
    caption: String,
}

/// The output folder: created when missing; an existing file or a missing parent is refused.
fn prepare_dir(dir: &Path) -> Result<(), crate::Error> {
    let bad = |reason: &str| InputError::new("--output", dir.display(), reason);
    if dir.exists() && !dir.is_dir() {
        return Err(bad("exists and is not a folder").into());
    }
    if !dir.exists() {
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !parent.is_dir() {
            return Err(bad("its parent folder does not exist").into());
        }
        std::fs::create_dir(dir).map_err(|e| bad(&format!("cannot be created ({e})")))?;
    }
    output::check_output("--output", &dir.join("report.md"), &["md"])?;
    Ok(())
}

/// Computes one map and writes its annotated figure.
#[allow(clippy::too_many_arguments)]
fn map(
    engine: &dyn Engine,
    dir: &Path,
    file: &str,
    kappa: Axis,
    lambda: Axis,
    q: Quantity,
    style: &MapStyle,
    colormap: Colormap,
) -> crate::Result<()> {
    let values = engine.evaluate(&Batch::grid(kappa, lambda, q))?;
    let scale = style.scale(&values)?;
    let lut = colormap.lut();
    let px = render::heatmap(&values, kappa.n, lambda.n, &lut, scale);
    let g = mapfig::Grid {
        values: &values,
        kappa,
        lambda,
        quantity: q,
    };
    let scene = mapfig::map_scene(
        engine,
        &g,
        mapfig::raster(px, kappa.n, lambda.n),
        style,
        lut,
        scale,
    )?;
    export::write_scene(&dir.join(file), &scene)?;
    Ok(())
}

pub fn run(args: PaperArgs) -> crate::Result<()> {
    prepare_dir(&args.output)?;
    let dir = args.output.as_path();
    let engine = engine::select(args.backend, true)?;
    let e = engine.as_ref();
    let nk = args.resolution as usize;
    let nl = nk.div_ceil(2);
    let profiles = profiles();
    let steps = 8 + u64::from(profiles.len() > 1);
    let bar = Progress::new(Some(steps), "paper", allowed(args.json));
    let mut figs: Vec<Figure> = Vec::new();
    let mut claims: Vec<(Claim, Option<&'static str>)> = Vec::new();
    let kappa_wide = Axis::new(1e-2, 1e3, nk, true);

    // 1. Peak transmitted force over (kappa, lambda).
    bar.message("peak force map");
    let style = MapStyle {
        contours: Some(Levels(vec![0.5, 1.0, 1.5, 1.9])),
        no_ridge: true,
        title: Some("Peak transmitted force |f_{t,max}| / F^{*}".into()),
        ..Default::default()
    };
    map(
        e,
        dir,
        "ft_max_map.png",
        kappa_wide,
        Axis::new(0.0, 1.0, nl, false),
        Quantity::FtMax,
        &style,
        args.colormap,
    )?;
    figs.push(Figure {
        file: "ft_max_map.png".into(),
        caption: "Peak transmitted force over (κ, λ), contours at 0.5, 1, 1.5, 1.9".into(),
    });
    claims.push((claims::fixed_end_force(e)?, Some("ft_max_map.png")));
    bar.inc();

    // 2. eta against kappa at lambda = 0, with the optimum.
    bar.message("eta at lambda = 0");
    let ridge0 = crate::analysis::ridge(e, Axis::new(0.0, 0.0, 1, false), 1e-6, 1e6)?[0];
    let k_axis = Axis::new(1e-2, 1e2, 600, true);
    let eta0 = eval_line(e, &k_axis, 0.0)?;
    let (ylo, yhi) = auto_range(eta0.iter().copied(), false, Some(0.0));
    let plot = LinePlot {
        title: "Transmission efficiency at λ = 0".into(),
        x: PlotAxis {
            label: KAPPA_LABEL.into(),
            lo: k_axis.lo,
            hi: k_axis.hi,
            log: true,
        },
        y: PlotAxis {
            label: "transmission efficiency η".into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series: vec![Series {
            label: "λ = 0".into(),
            points: k_axis
                .values()
                .into_iter()
                .zip(eta0.iter().copied())
                .collect(),
            marker: Some((ridge0.kappa_opt, ridge0.eta_max)),
        }],
        refs: vec![
            RefLine {
                vertical: false,
                value: 4.0 * (-2.0f64).exp(),
                label: "4 e^{−2}".into(),
            },
            RefLine {
                vertical: true,
                value: 1.0,
                label: "κ = 1".into(),
            },
        ],
        marker_label: Some("optimum".into()),
        width: 720,
        height: 420,
    };
    export::write_scene(&dir.join("eta_lambda0.png"), &line_plot(&plot))?;
    figs.push(Figure {
        file: "eta_lambda0.png".into(),
        caption: "η against κ at λ = 0; the optimum is marked".into(),
    });
    claims.push((
        claims::optimum_at_lambda_zero(&ridge0),
        Some("eta_lambda0.png"),
    ));
    bar.inc();

    // 3. eta over (kappa, lambda).
    bar.message("eta map");
    let style = MapStyle {
        contours: Some(Levels(vec![0.3, 0.5, 0.6, 0.8])),
        ..Default::default()
    };
    map(
        e,
        dir,
        "eta_map.png",
        kappa_wide,
        Axis::new(0.0, 1.0, nl, false),
        Quantity::Eta,
        &style,
        args.colormap,
    )?;
    figs.push(Figure {
        file: "eta_map.png".into(),
        caption: "η over (κ, λ) with the optimum ridge κ*(λ) and contours".into(),
    });
    bar.inc();

    // 4. eta over (kappa, small lambda).
    bar.message("eta map, small lambda");
    let style = MapStyle {
        contours: Some(Levels(vec![0.3, 0.4, 0.5, 0.55])),
        title: Some("Transmission efficiency η at small λ".into()),
        ..Default::default()
    };
    map(
        e,
        dir,
        "eta_map_small_lambda.png",
        Axis::new(1e-2, 1e2, nk, true),
        Axis::new(0.0, 0.1, nl, false),
        Quantity::Eta,
        &style,
        args.colormap,
    )?;
    figs.push(Figure {
        file: "eta_map_small_lambda.png".into(),
        caption: "η over (κ, λ ≤ 0.1) with the optimum ridge".into(),
    });
    bar.inc();

    // 5. eta against kappa for several lambda: the rise towards 1 at lambda = 1.
    bar.message("eta curves");
    let lambdas = [0.0, 0.1, 0.3, 0.5, 1.0];
    let k_axis = Axis::new(1e-3, 1e6, 2001, true);
    let (mono, _) = claims::monotone_at_lambda_one(e, k_axis)?;
    let mut series = Vec::new();
    for &l in &lambdas {
        let v = eval_line(e, &k_axis, l)?;
        let r = crate::analysis::ridge(e, Axis::new(l, l, 1, false), k_axis.lo, k_axis.hi)?[0];
        series.push(Series {
            label: format!("λ = {l}"),
            points: k_axis.values().into_iter().zip(v).collect(),
            marker: r.interior.then_some((r.kappa_opt, r.eta_max)),
        });
    }
    let plot = LinePlot {
        title: "Transmission efficiency against κ".into(),
        x: PlotAxis {
            label: KAPPA_LABEL.into(),
            lo: k_axis.lo,
            hi: k_axis.hi,
            log: true,
        },
        y: PlotAxis {
            label: "transmission efficiency η".into(),
            lo: 0.0,
            hi: 1.04,
            log: false,
        },
        series,
        refs: Vec::new(),
        marker_label: Some("optimum".into()),
        width: 720,
        height: 420,
    };
    export::write_scene(&dir.join("eta_curves.png"), &line_plot(&plot))?;
    figs.push(Figure {
        file: "eta_curves.png".into(),
        caption: "η against κ for λ = 0, 0.1, 0.3, 0.5, 1; interior optima marked".into(),
    });
    claims.push((mono, Some("eta_curves.png")));
    claims.push((claims::vanishing_at_small_kappa(e)?, Some("eta_curves.png")));
    bar.inc();

    // 6. The ridge and the critical impedance ratio.
    bar.message("ridge");
    let kappa_max = 1e6;
    let (exists, critical, rows, lc) =
        claims::critical_ratio(e, Axis::new(0.0, 1.0, 201, false), kappa_max)?;
    let inner: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.interior)
        .map(|r| (r.lambda, r.kappa_opt))
        .collect();
    let (klo, khi) = auto_range(inner.iter().map(|p| p.1), true, None);
    let plot = LinePlot {
        title: "Optimum ridge κ^{*}(λ)".into(),
        x: PlotAxis {
            label: figure::LAMBDA_LABEL.into(),
            lo: 0.0,
            hi: 0.6,
            log: false,
        },
        y: PlotAxis {
            label: "optimal stiffness κ^{*}".into(),
            lo: klo,
            hi: khi,
            log: true,
        },
        series: vec![Series {
            label: "κ^{*}(λ), interior optima".into(),
            points: inner.clone(),
            marker: None,
        }],
        refs: vec![RefLine {
            vertical: true,
            value: lc,
            label: format!("λ_{{c}} = {lc:.4}"),
        }],
        marker_label: None,
        width: 720,
        height: 420,
    };
    export::write_scene(&dir.join("ridge.png"), &line_plot(&plot))?;
    figs.push(Figure {
        file: "ridge.png".into(),
        caption: format!(
            "The optimum ridge κ*(λ) for κ up to {kappa_max:e}, and the critical ratio λ_c"
        ),
    });
    claims.push((exists, Some("ridge.png")));
    bar.inc();

    // 7. The critical ratio against the largest kappa considered: it tends to 1/2.
    bar.message("critical ratio");
    // (Up to 1e8: see claims::critical_ratio on the precision of lambda_critical.)
    let kmaxes = Axis::new(1e1, 1e8, 57, true);
    let lcs: Vec<(f64, f64)> = kmaxes
        .values()
        .into_iter()
        .map(|k| (k, lambda_critical(k, 1e-8)))
        .collect();
    let (llo, lhi) = auto_range(lcs.iter().map(|p| p.1).chain([0.5]), false, None);
    let plot = LinePlot {
        title: "Critical impedance ratio λ_{c} against the stiffness range".into(),
        x: PlotAxis {
            label: "largest stiffness considered κ_{max}".into(),
            lo: kmaxes.lo,
            hi: kmaxes.hi,
            log: true,
        },
        y: PlotAxis {
            label: "critical ratio λ_{c}".into(),
            lo: llo,
            hi: lhi,
            log: false,
        },
        series: vec![Series {
            label: "λ_{c}(κ_{max})".into(),
            points: lcs.clone(),
            marker: None,
        }],
        refs: vec![RefLine {
            vertical: false,
            value: 0.5,
            label: "asymptote 1/2".into(),
        }],
        marker_label: None,
        width: 720,
        height: 420,
    };
    export::write_scene(&dir.join("lambda_critical.png"), &line_plot(&plot))?;
    figs.push(Figure {
        file: "lambda_critical.png".into(),
        caption: "λ_c, above which η has no interior maximum below κ_max, against κ_max".into(),
    });
    claims.push((critical, Some("lambda_critical.png")));
    bar.inc();

    // 8. Other impact profiles side by side (when the build has more than one).
    let mut missing = Vec::new();
    if profiles.len() > 1 {
        bar.message("impact profiles");
        profile_panels(e, dir, &profiles, nk, nl, args.colormap)?;
        figs.push(Figure {
            file: "eta_profiles.png".into(),
            caption: "η over (κ, λ) for each impact profile, one colour scale".into(),
        });
        bar.inc();
    } else {
        missing.push("eta over (kappa, lambda) for other impact profiles side by side: this build evaluates only the rigid hammer (exp)");
    }

    // The self-check of §4 and the report.
    bar.message("report");
    claims.insert(0, (claims::energy_balance(e)?, None));
    write_reports(dir, &claims, &figs, &missing, &engine.describe())?;
    bar.inc();
    bar.finish();

    let all = claims.iter().all(|(c, _)| c.holds);
    if args.json {
        println!(
            "{}",
            json!({
                "folder": dir,
                "claims": claims.iter().map(|(c, _)| c).collect::<Vec<_>>(),
                "all_hold": all,
                "lambda_critical": lc,
                "figures": figs.iter().map(|f| &f.file).collect::<Vec<_>>(),
                "reports": ["report.md", "report.html"],
                "missing": missing,
                "profiles": profiles.iter().map(|p| p.name).collect::<Vec<_>>(),
                "engine": engine.describe(),
            })
        );
    } else {
        for (c, _) in &claims {
            println!(
                "{:<5} {}: {}",
                if c.holds { "holds" } else { "FAILS" },
                c.id,
                c.computed
            );
        }
        for m in &missing {
            println!("not drawn: {m}");
        }
        println!(
            "wrote {} figures, report.md and report.html to {}",
            figs.len(),
            dir.display()
        );
    }
    Ok(())
}

/// eta along `kappa` at one lambda, from the engine.
fn eval_line(e: &dyn Engine, kappa: &Axis, lambda: f64) -> crate::Result<Vec<f64>> {
    let b = Batch::grid(*kappa, Axis::new(lambda, lambda, 1, false), Quantity::Eta);
    Ok(e.evaluate(&b)?.into_iter().map(|v| v as f64).collect())
}

/// The eta map of every profile, one colour scale for all.
fn profile_panels(
    e: &dyn Engine,
    dir: &Path,
    profiles: &[Profile],
    nk: usize,
    nl: usize,
    colormap: Colormap,
) -> crate::Result<()> {
    let (kappa, lambda) = (
        Axis::new(1e-2, 1e3, nk / 2, true),
        Axis::new(0.0, 1.0, nl / 2, false),
    );
    // The time-stepped solver runs on the CPU engine where the selected engine has no kernel
    // for it (said on stderr).
    let maps: Vec<Vec<f32>> = profiles
        .iter()
        .map(|p| {
            let batch = p.batch(kappa, lambda, Quantity::Eta);
            match e.evaluate(&batch) {
                Err(crate::engine::EngineError::Unsupported(why)) => {
                    eprintln!("paper: {why}; profile {} on the CPU engine", p.name);
                    CpuEngine.evaluate(&batch)
                }
                r => r,
            }
        })
        .collect::<Result<_, _>>()?;
    let all: Vec<f32> = maps.iter().flatten().copied().collect();
    // The ridge overlay is the closed form's (rigid hammer): left off the profile panels.
    let style = MapStyle {
        no_ridge: true,
        ..MapStyle::default()
    };
    let scale = style.scale(&all)?;
    let lut = colormap.lut();
    let mut panels = Vec::new();
    for (p, v) in profiles.iter().zip(&maps) {
        let g = mapfig::Grid {
            values: v,
            kappa,
            lambda,
            quantity: Quantity::Eta,
        };
        let px = render::heatmap(v, kappa.n, lambda.n, &lut, scale);
        panels.push(mapfig::panel(
            e,
            &g,
            mapfig::raster(px, kappa.n, lambda.n),
            &style,
            p.label.into(),
        )?);
    }
    let (bar, legend) = mapfig::bar_and_legend(Quantity::Eta, lut, scale);
    let (pw, ph) = (360, 260);
    let scene = figure::map_figure(
        &panels,
        &bar,
        &legend,
        Some("Transmission efficiency η by impact profile"),
        pw,
        ph,
    );
    export::write_scene(&dir.join("eta_profiles.png"), &scene)?;
    Ok(())
}

fn write_reports(
    dir: &Path,
    claims: &[(Claim, Option<&str>)],
    figs: &[Figure],
    missing: &[&str],
    engine: &str,
) -> crate::Result<()> {
    use std::io::Write;
    let plain = |s: &str| render::text::plain(s);
    let all = claims.iter().all(|(c, _)| c.holds);
    let mut md = String::new();
    md.push_str("# The paper's claims, from sweetspot's own numbers\n\n");
    md.push_str(&format!(
        "Generated by sweetspot {} (`sweetspot paper`), engine: {engine}. Each claim of docs/model.md §5 with the value computed here, the criterion applied, and whether it holds.\n\n",
        env!("CARGO_PKG_VERSION")
    ));
    md.push_str(&format!(
        "**{} of {} claims hold.**\n\n",
        claims.iter().filter(|(c, _)| c.holds).count(),
        claims.len()
    ));
    md.push_str("| claim | computed | criterion | holds | figure |\n|---|---|---|---|---|\n");
    // A '|' inside a cell would end it.
    let cell = |s: &str| s.replace('|', "\\|");
    for (c, f) in claims {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            cell(c.statement),
            cell(&c.computed),
            cell(&c.criterion),
            if c.holds { "yes" } else { "**no**" },
            f.map(|f| format!("[{f}]({f})")).unwrap_or_default()
        ));
    }
    md.push_str("\n## Figures\n\n");
    for f in figs {
        md.push_str(&format!(
            "### {}\n\n![{}]({})\n\n",
            plain(&f.caption),
            plain(&f.caption),
            f.file
        ));
    }
    if !missing.is_empty() {
        md.push_str("## Not drawn\n\n");
        for m in missing {
            md.push_str(&format!("- {m}\n"));
        }
    }
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"/><title>sweetspot paper report</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:4px 8px;vertical-align:top}.no{color:#b00;font-weight:bold}img{max-width:100%}</style></head><body>\n");
    html.push_str("<h1>The paper's claims, from sweetspot's own numbers</h1>\n");
    html.push_str(&format!(
        "<p>Generated by sweetspot {} (<code>sweetspot paper</code>), engine: {}. Each claim of docs/model.md §5 with the value computed here, the criterion applied, and whether it holds.</p>\n<p><b>{} of {} claims hold.</b></p>\n",
        env!("CARGO_PKG_VERSION"),
        esc(engine),
        claims.iter().filter(|(c, _)| c.holds).count(),
        claims.len()
    ));
    html.push_str("<table><tr><th>claim</th><th>computed</th><th>criterion</th><th>holds</th><th>figure</th></tr>\n");
    for (c, f) in claims {
        html.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td{}>{}</td><td>{}</td></tr>\n",
            esc(c.statement),
            esc(&c.computed),
            esc(&c.criterion),
            if c.holds { "" } else { " class=\"no\"" },
            if c.holds { "yes" } else { "no" },
            f.map(|f| format!("<a href=\"{f}\">{f}</a>"))
                .unwrap_or_default()
        ));
    }
    html.push_str("</table>\n<h2>Figures</h2>\n");
    for f in figs {
        let cap = esc(&plain(&f.caption));
        html.push_str(&format!(
            "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{cap}\"/></a><figcaption>{cap}</figcaption></figure>\n",
            f.file
        ));
    }
    if !missing.is_empty() {
        html.push_str("<h2>Not drawn</h2><ul>\n");
        for m in missing {
            html.push_str(&format!("<li>{}</li>\n", esc(m)));
        }
        html.push_str("</ul>\n");
    }
    html.push_str("</body></html>\n");
    let _ = all;
    output::write_atomic(&dir.join("report.md"), |w| w.write_all(md.as_bytes()))?;
    output::write_atomic(&dir.join("report.html"), |w| w.write_all(html.as_bytes()))?;
    Ok(())
}

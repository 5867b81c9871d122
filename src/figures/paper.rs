//! The figures and the report of `sweetspot paper` (a referee's report on the paper from the
//! project's own numbers): each figure names the paper figure it redoes, and report.md and
//! report.html have one row per quantitative claim, the paper's value, ours, a verdict and
//! what explains a difference (analysis::claims), then the model's self-checks.
//!
//! The figures are a table of specs (`FIGURES`): adding one is one entry and one function.

use std::path::Path;

use serde_json::json;

use crate::analysis::claims::{self, Check, Claim, RidgeLine, RidgeMarks, Verdict};
use crate::analysis::{lambda_critical, RidgeRow};
use crate::engine::{Batch, Engine, Quantity};
use crate::engine::{CpuEngine, Model};
use crate::figures::{self, map::MapFigureStyle};
use crate::model::{Pulse, Steps};
use crate::render::figure::{self, KAPPA_LABEL};
use crate::render::plot::{auto_range, line_plot, LinePlot, PlotAxis, RefLine, Series};
use crate::render::{self, export, output, Colormap};
use crate::sample::Axis;

use super::Result;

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
    fn model(&self) -> Model {
        Model {
            pulse: self.pulse.clone(),
            steps: Steps::Auto { tol: PROFILE_TOL },
            ..Model::default()
        }
    }

    fn batch(&self, kappa: Axis, lambda: Axis, q: Quantity) -> Batch {
        Batch::grid(kappa, lambda, q).with_model(self.model())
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

/// What every figure function gets.
pub struct Ctx<'a> {
    pub engine: &'a dyn Engine,
    pub dir: &'a Path,
    pub nk: usize,
    pub nl: usize,
    pub colormap: Colormap,
    pub kappa_max: f64,
    /// The ridge over lambda in [0, 1] (201 rows) and its marks, shared by several figures.
    pub rows: Vec<RidgeRow>,
    pub marks: RidgeMarks,
}

/// What a figure function returns: its caption and the claims it illustrates.
pub struct Drawn {
    pub caption: String,
    pub claims: Vec<Claim>,
}

/// A figure of the report: its file and the function that computes and writes it.
pub struct FigureSpec {
    pub file: &'static str,
    pub draw: fn(&Ctx, &str) -> Result<Drawn>,
}

/// The report's figures, in order.
pub const FIGURES: &[FigureSpec] = &[
    FigureSpec {
        file: "ft_max_map.png",
        draw: fig_ft_max,
    },
    FigureSpec {
        file: "eta_lambda0.png",
        draw: fig_eta_lambda0,
    },
    FigureSpec {
        file: "eta_map.png",
        draw: fig_eta_map,
    },
    FigureSpec {
        file: "eta_map_small_lambda.png",
        draw: fig_eta_small_lambda,
    },
    FigureSpec {
        file: "eta_curves.png",
        draw: fig_eta_curves,
    },
    FigureSpec {
        file: "ridge.png",
        draw: fig_ridge,
    },
    FigureSpec {
        file: "ridge_objectives.png",
        draw: fig_objectives,
    },
    FigureSpec {
        file: "prominence.png",
        draw: fig_prominence,
    },
    FigureSpec {
        file: "lambda_critical.png",
        draw: fig_lambda_critical,
    },
    FigureSpec {
        file: "eta_profiles.png",
        draw: fig_profiles,
    },
    FigureSpec {
        file: "eq16_bias.png",
        draw: fig_eq16,
    },
    FigureSpec {
        file: "fe_load.png",
        draw: fig_fe_load,
    },
];

/// Lambda of the ridge table in the report.
pub const TABLE_LAMBDAS: [f64; 12] = [
    0.0, 0.05, 0.1, 0.13, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.48, 0.49,
];

/// Every figure of [`FIGURES`] in order: their captions, and the claims each illustrates
/// linked to its file. `started(name)` and `done()` are called around each figure (the
/// command's progress).
#[allow(clippy::type_complexity)]
pub fn draw_figures(
    ctx: &Ctx,
    started: &dyn Fn(&str),
    done: &dyn Fn(),
) -> Result<(
    Vec<(&'static str, String)>,
    Vec<(Claim, Option<&'static str>)>,
)> {
    let mut figs = Vec::new();
    let mut rows = Vec::new();
    for f in FIGURES {
        started(f.file.trim_end_matches(".png"));
        let d = (f.draw)(ctx, f.file)?;
        rows.extend(d.claims.into_iter().map(|c| (c, Some(f.file))));
        figs.push((f.file, d.caption));
        done();
    }
    Ok((figs, rows))
}

/// Rows in the order of the brief's list of claims (the paper's order).
pub fn sort_claims(rows: &mut [(Claim, Option<&str>)]) {
    let order = [
        "lambda0-optimum",
        "lambda0-limits",
        "fixed-end-force",
        "lambda1-monotone",
        "optimum-small-lambda",
        "critical-ratio",
        "radiation-small",
        "fe-lambda",
        "eq16-bias",
        "fe-sweet-spot",
    ];
    rows.sort_by_key(|(c, _)| {
        order
            .iter()
            .position(|id| *id == c.id)
            .unwrap_or(order.len())
    });
}

/// Computes one map and writes its annotated figure.
fn map(
    ctx: &Ctx,
    file: &str,
    kappa: Axis,
    lambda: Axis,
    q: Quantity,
    style: &MapFigureStyle,
) -> Result<()> {
    let e = ctx.engine;
    let values = e.evaluate(&Batch::grid(kappa, lambda, q))?;
    let scale = style.scale(&values)?;
    let lut = ctx.colormap.lut();
    let px = render::heatmap(&values, kappa.n, lambda.n, &lut, scale);
    let g = figures::map::Grid {
        values: &values,
        kappa,
        lambda,
        quantity: q,
        model: &Model::default(),
    };
    let scene = figures::map::map_scene(
        e,
        &g,
        figures::map::raster(px, kappa.n, lambda.n),
        style,
        lut,
        scale,
    )?;
    export::write_scene(&ctx.dir.join(file), &scene)?;
    Ok(())
}

/// eta along `kappa` at one lambda, from the engine.
fn eval_line(e: &dyn Engine, kappa: &Axis, lambda: f64) -> Result<Vec<f64>> {
    let b = Batch::grid(*kappa, Axis::new(lambda, lambda, 1, false), Quantity::Eta);
    Ok(e.evaluate(&b)?.into_iter().map(|v| v as f64).collect())
}

fn kappa_axis_of(a: &Axis) -> PlotAxis {
    PlotAxis {
        label: KAPPA_LABEL.into(),
        lo: a.lo,
        hi: a.hi,
        log: true,
    }
}

fn fig_ft_max(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let style = MapFigureStyle {
        contours: Some(vec![0.5, 1.0, 1.5, 1.9]),
        ridge: None,
        title: Some("Peak transmitted force |f_{t,max}| / F^{*}".into()),
        ..Default::default()
    };
    map(
        ctx,
        file,
        Axis::new(1e-2, 1e3, ctx.nk, true),
        Axis::new(0.0, 1.0, ctx.nl, false),
        Quantity::FtMax,
        &style,
    )?;
    Ok(Drawn {
        caption: "Peak transmitted force over (κ, λ), contours at 0.5, 1, 1.5, 1.9 (cf. the paper's Fig. 13); it rises with κ and falls with λ, towards 2 at λ = 0".into(),
        claims: vec![claims::fixed_end_force()],
    })
}

fn fig_eta_lambda0(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let e = ctx.engine;
    let ridge0 = crate::analysis::ridge(e, Axis::new(0.0, 0.0, 1, false), 1e-6, ctx.kappa_max)?[0];
    let k_axis = Axis::new(1e-2, 1e2, 600, true);
    let eta0 = eval_line(e, &k_axis, 0.0)?;
    let (ylo, yhi) = auto_range(eta0.iter().copied(), false, Some(0.0));
    let plot = LinePlot {
        title: "Transmission efficiency at λ = 0".into(),
        x: kappa_axis_of(&k_axis),
        y: PlotAxis {
            label: "transmission efficiency η".into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series: vec![Series {
            label: "λ = 0".into(),
            points: k_axis.values().into_iter().zip(eta0).collect(),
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
    export::write_scene(&ctx.dir.join(file), &line_plot(&plot))?;
    Ok(Drawn {
        caption: "η against κ at λ = 0 with its optimum (cf. the paper's Fig. 14)".into(),
        claims: vec![
            claims::optimum_at_lambda_zero(&ridge0),
            claims::lambda_zero_limits(),
        ],
    })
}

fn fig_eta_map(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let style = MapFigureStyle {
        contours: Some(vec![0.3, 0.5, 0.6, 0.8]),
        ..Default::default()
    };
    map(
        ctx,
        file,
        Axis::new(1e-2, 1e3, ctx.nk, true),
        Axis::new(0.0, 1.0, ctx.nl, false),
        Quantity::Eta,
        &style,
    )?;
    let leaves = ctx
        .marks
        .kappa_edges
        .iter()
        .find(|(k, _)| *k == 1000.0)
        .map(|(_, l)| {
            format!("; the ridge leaves this κ range at λ = {l:.4} and runs on to κ = ∞ at λ = 1/2")
        })
        .unwrap_or_default();
    Ok(Drawn {
        caption: format!("η over (κ, λ) with the optimum ridge κ*(λ) and contours (cf. the paper's Fig. 15){leaves}. A largest value on the edge of the range is marked as such, not as a maximum"),
        claims: Vec::new(),
    })
}

fn fig_eta_small_lambda(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let style = MapFigureStyle {
        contours: Some(vec![0.3, 0.4, 0.5, 0.55]),
        title: Some("Transmission efficiency η at small λ".into()),
        ..Default::default()
    };
    map(
        ctx,
        file,
        Axis::new(1e-2, 1e2, ctx.nk, true),
        Axis::new(0.0, 0.1, ctx.nl, false),
        Quantity::Eta,
        &style,
    )?;
    Ok(Drawn {
        caption: "η over (κ, λ ≤ 0.1) with the optimum ridge (cf. the paper's Fig. 16): the optimum rises with λ here, so the largest value sits on the top edge λ = 0.1".into(),
        claims: Vec::new(),
    })
}

fn fig_eta_curves(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let e = ctx.engine;
    let lambdas = [0.0, 0.1, 0.3, 0.5, 1.0];
    let k_axis = Axis::new(1e-3, 1e6, 2001, true);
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
        x: kappa_axis_of(&k_axis),
        y: PlotAxis {
            label: "transmission efficiency η".into(),
            lo: 0.0,
            hi: 1.04,
            log: false,
        },
        series,
        refs: Vec::new(),
        marker_label: Some("interior optimum".into()),
        width: 720,
        height: 420,
    };
    export::write_scene(&ctx.dir.join(file), &line_plot(&plot))?;
    let r3 = crate::analysis::ridge(e, Axis::new(0.3, 0.3, 1, false), k_axis.lo, k_axis.hi)?[0];
    Ok(Drawn {
        caption: format!(
            "η against κ for λ = 0, 0.1, 0.3, 0.5, 1, interior optima marked (sections of the paper's Fig. 15): at λ = 0.3 the optimum stands {:.3} above the plateau 4λ/(1+λ)² ({:.1} % of its height); at λ = 1/2 and 1 there is none",
            claims::prominence(&r3),
            100.0 * claims::prominence(&r3) / r3.eta_max
        ),
        claims: vec![claims::monotone_at_lambda_one(k_axis)],
    })
}

fn fig_ridge(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let lc = ctx.marks.lambda_c;
    let inner: Vec<(f64, f64)> = ctx
        .rows
        .iter()
        .filter(|r| r.interior)
        .map(|r| (r.lambda, r.kappa_opt))
        .collect();
    let (klo, khi) = auto_range(inner.iter().map(|p| p.1), true, None);
    let mut refs = vec![RefLine {
        vertical: true,
        value: lc,
        label: format!("λ_{{c}} = {lc:.6} (κ ≤ {:e})", ctx.kappa_max),
    }];
    if let Some(&(k, l)) = ctx.marks.kappa_edges.first() {
        refs.push(RefLine {
            vertical: false,
            value: k,
            label: format!("κ = {k}, an assumed end of Fig. 15's axis (reached at λ = {l:.3})"),
        });
    }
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
            points: inner,
            marker: None,
        }],
        refs,
        marker_label: None,
        width: 720,
        height: 420,
    };
    export::write_scene(&ctx.dir.join(file), &line_plot(&plot))?;
    Ok(Drawn {
        caption: format!(
            "The optimum ridge κ*(λ) for κ up to {:e} and the critical ratio λ_c (the ridge of the paper's Fig. 15, which the paper does not draw)",
            ctx.kappa_max
        ),
        claims: vec![
            claims::optimum_small_lambda(&ctx.rows, ctx.kappa_max),
            claims::critical_ratio(&ctx.rows, &ctx.marks),
        ],
    })
}

fn fig_prominence(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let e = ctx.engine;
    let inner: Vec<&RidgeRow> = ctx
        .rows
        .iter()
        .filter(|r| r.interior && r.lambda < 0.5)
        .collect();
    let prom: Vec<(f64, f64)> = inner
        .iter()
        .map(|r| (r.lambda, claims::prominence(r)))
        .filter(|p| p.1 > 0.0)
        .collect();
    let ratio: Vec<(f64, f64)> = inner
        .iter()
        .map(|r| {
            let c = crate::model::closed_form(r.kappa_opt, r.lambda);
            (r.lambda, c.eta_rad / c.eta_frag)
        })
        .filter(|p| p.1 > 0.0)
        .collect();
    let m = &ctx.marks;
    let plot = LinePlot {
        title: "How visible the optimum is, and what it is made of".into(),
        x: PlotAxis {
            label: figure::LAMBDA_LABEL.into(),
            lo: 0.0,
            hi: 0.5,
            log: false,
        },
        y: PlotAxis {
            label: "energy fraction or ratio".into(),
            lo: 1e-4,
            hi: 1e2,
            log: true,
        },
        series: vec![
            Series {
                label: "prominence η_{max} − 4λ/(1+λ)^{2}".into(),
                points: prom,
                marker: None,
            },
            Series {
                label: "η_{rad}/η_{frag} at the optimum".into(),
                points: ratio,
                marker: None,
            },
        ],
        refs: vec![
            RefLine {
                vertical: false,
                value: 0.01,
                label: "0.01".into(),
            },
            RefLine {
                vertical: false,
                value: 0.1,
                label: "0.1".into(),
            },
            RefLine {
                vertical: true,
                value: m.prominence_abs,
                label: format!("λ = {:.3}", m.prominence_abs),
            },
        ],
        marker_label: None,
        width: 720,
        height: 420,
    };
    export::write_scene(&ctx.dir.join(file), &line_plot(&plot))?;
    Ok(Drawn {
        caption: format!(
            "Along the ridge of the paper's Fig. 15: the optimum's height over the stiff plateau, {:.3} at λ = 0.3 ({:.1} % of η_max) and below 0.01 from λ = {:.3} on, bumps a surface plot hardly shows (how the optimum seems to vanish near the paper's λ* = 0.3); and the radiated over the fragmentation energy at the optimum, below 0.1 only for λ < {:.3}",
            m.prominence_paper,
            100.0 * m.prominence_paper / m.eta_max_paper,
            m.prominence_abs,
            m.radiation_tenth
        ),
        claims: vec![claims::radiation_small(e, m)?],
    })
}

fn fig_lambda_critical(ctx: &Ctx, file: &str) -> Result<Drawn> {
    // (Up to 1e8: see analysis::ridge on the precision of lambda_critical.)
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
            points: lcs,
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
    export::write_scene(&ctx.dir.join(file), &line_plot(&plot))?;
    Ok(Drawn {
        caption: "λ_c, above which η has no interior maximum below κ_max, against κ_max: it tends to 1/2, not to the 0.3 read off the paper's Fig. 15".into(),
        claims: Vec::new(),
    })
}

/// The objective (docs/model.md §6): the ridges of eta and of eta_frag side by side.
fn fig_objectives(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let (lines, _) = objective_figure(ctx.engine, ctx.dir, file, &ctx.rows, ctx.marks.lambda_c)?;
    Ok(Drawn {
        caption: format!(
            "The optimum ridge κ*(λ) and the maximum of each objective, η and η_frag (none of the paper's figures shows η_frag, docs/model.md §6): κ* = 1/(1+λ) and η_frag,max = 4/(e²(1+λ)) for every λ, so η_frag has no critical ratio. {}",
            lines.get(1).map(String::as_str).unwrap_or("")
        ),
        claims: Vec::new(),
    })
}

fn objective_figure(
    e: &dyn Engine,
    dir: &Path,
    file: &str,
    rows: &[crate::analysis::RidgeRow],
    lc: f64,
) -> Result<(Vec<String>, serde_json::Value)> {
    use crate::model::objective::eta_frag_optimum;
    use crate::model::Objective;
    let lambdas = Axis::new(0.0, 1.0, rows.len(), false);
    let frag = crate::analysis::ridge::ridge_of(
        e,
        lambdas,
        1e-6,
        1e6,
        &Model::default(),
        Objective::EtaFrag,
    )?;
    let (mut dk, mut dm) = (0.0f64, 0.0f64);
    for r in &frag {
        let (k, m) = eta_frag_optimum(r.lambda);
        dk = dk.max((r.kappa_opt / k - 1.0).abs());
        dm = dm.max((r.eta_max / m - 1.0).abs());
    }
    let all_interior = frag.iter().all(|r| r.interior);
    let eta_inner: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.interior)
        .map(|r| (r.lambda, r.kappa_opt))
        .collect();
    let frag_k: Vec<(f64, f64)> = frag.iter().map(|r| (r.lambda, r.kappa_opt)).collect();
    let (klo, khi) = auto_range(eta_inner.iter().chain(&frag_k).map(|p| p.1), true, None);
    let x = PlotAxis {
        label: figure::LAMBDA_LABEL.into(),
        lo: 0.0,
        hi: 1.0,
        log: false,
    };
    let critical = RefLine {
        vertical: true,
        value: lc,
        label: format!("λ_{{c}} of η = {lc:.4}"),
    };
    let top = LinePlot {
        title: "Optimum ridge κ^{*}(λ) of each objective".into(),
        x: x.clone(),
        y: PlotAxis {
            label: "optimal stiffness κ^{*}".into(),
            lo: klo,
            hi: khi,
            log: true,
        },
        series: vec![
            Series {
                label: "η (interior optima)".into(),
                points: eta_inner,
                marker: None,
            },
            Series {
                label: "η_{frag}: 1/(1+λ)".into(),
                points: frag_k,
                marker: None,
            },
        ],
        refs: vec![critical.clone()],
        marker_label: None,
        width: 720,
        height: 360,
    };
    let eta_max: Vec<(f64, f64)> = rows.iter().map(|r| (r.lambda, r.eta_max)).collect();
    let frag_max: Vec<(f64, f64)> = frag.iter().map(|r| (r.lambda, r.eta_max)).collect();
    let (ylo, yhi) = auto_range(
        eta_max.iter().chain(&frag_max).map(|p| p.1),
        false,
        Some(0.0),
    );
    let bottom = LinePlot {
        title: "Largest efficiency over κ (κ ≤ 10^{6})".into(),
        x,
        y: PlotAxis {
            label: "maximum over κ".into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series: vec![
            Series {
                label: "η_{max}".into(),
                points: eta_max,
                marker: None,
            },
            Series {
                label: "η_{frag,max}: 4/(e^{2}(1+λ))".into(),
                points: frag_max,
                marker: None,
            },
        ],
        refs: vec![critical],
        marker_label: None,
        width: 720,
        height: 300,
    };
    let scene = crate::figures::mc::stacked(vec![
        (top, Default::default()),
        (bottom, Default::default()),
    ]);
    export::write_scene(&dir.join(file), &scene)?;
    let lines = vec![
        format!(
            "With η_frag, the interface's loop alone, as the objective (docs/model.md §6), the closed form gives η_frag = g(a)/(1+λ) with a = κ(1+λ) and g(a) = 4 a^(-(a+1)/(a-1)), largest at a = 1: κ* = 1/(1+λ) and η_frag,max = 4/(e²(1+λ)) for every λ. There is no critical impedance ratio for η_frag (η's is λ_c = {lc:.6} below κ = 10^6)."
        ),
        format!(
            "Computed here over λ in [0, 1] ({} rows): every optimum interior: {}; largest relative deviation of κ* from 1/(1+λ): {dk:.1e}; of the maximum from 4/(e²(1+λ)): {dm:.1e} (the search's tolerance on κ is {:.0e}).",
            frag.len(),
            if all_interior { "yes" } else { "no" },
            crate::analysis::ridge::KAPPA_RTOL
        ),
    ];
    let j = json!({
        "critical_ratio": crate::analysis::report::NO_CRITICAL_RATIO,
        "all_interior": all_interior,
        "kappa_opt_max_rel_error": dk,
        "max_rel_error": dm,
    });
    Ok((lines, j))
}

/// Columns of the profile figure.
const PROFILE_COLUMNS: usize = 3;
/// Rows of lambda on which each profile's ridge is found.
const PROFILE_RIDGE_ROWS: usize = 80;

fn fig_profiles(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let e = ctx.engine;
    let profiles = profiles();
    let (kappa, lambda) = (
        Axis::new(1e-2, 1e3, ctx.nk / 2, true),
        Axis::new(0.0, 1.0, ctx.nl / 2, false),
    );
    // The time-stepped solver runs on the CPU engine where the selected engine has no kernel
    // for it (said on stderr).
    let on_engine = |p: &Profile, batch: &Batch| match e.evaluate(batch) {
        Err(crate::engine::EngineError::Unsupported(why)) => {
            errln!("paper: {why}; profile {} on the CPU engine", p.name);
            CpuEngine.evaluate(batch)
        }
        r => r,
    };
    let maps: Vec<Vec<f32>> = profiles
        .iter()
        .map(|p| on_engine(p, &p.batch(kappa, lambda, Quantity::Eta)))
        .collect::<std::result::Result<_, _>>()?;
    let all: Vec<f32> = maps.iter().flatten().copied().collect();
    let style = MapFigureStyle::default();
    let scale = style.scale(&all)?;
    let lut = ctx.colormap.lut();
    let mut panels = Vec::new();
    let mut edge = false;
    for (p, v) in profiles.iter().zip(&maps) {
        let g = figures::map::Grid {
            values: v,
            kappa,
            lambda,
            quantity: Quantity::Eta,
            model: &Model::default(),
        };
        let model = p.model();
        // Each panel's own ridge, from its own model.
        let ridge_engine: &dyn Engine = if model.closed_form_applies() {
            e
        } else {
            &CpuEngine
        };
        let ridge = figures::map::ridge_lines_with(
            ridge_engine,
            &kappa,
            &lambda,
            &model,
            PROFILE_RIDGE_ROWS,
        )?;
        let px = render::heatmap(v, kappa.n, lambda.n, &lut, scale);
        let mut panel = figures::map::panel(
            e,
            &g,
            figures::map::raster(px, kappa.n, lambda.n),
            &MapFigureStyle {
                ridge: None,
                ..MapFigureStyle::default()
            },
            p.label.into(),
        )?;
        panel.ridge = ridge;
        // A largest value on the edge of the range is no maximum: no marker.
        if figures::map::maximum_on_edge(&g) {
            panel.maximum = None;
            edge = true;
        }
        panels.push(panel);
    }
    let (colorbar, mut legend) = figures::map::colorbar_and_legend(Quantity::Eta, lut, scale);
    legend.ridge = "optimum κ^{*}(λ) of η for the panel's profile".into();
    legend.marker = Some("interior maximum of η".into());
    let (pw, ph) = (400, 250);
    let scene = figure::map_figure_grid(
        &panels,
        &colorbar,
        &legend,
        Some("Transmission efficiency η by impact profile"),
        pw,
        ph,
        PROFILE_COLUMNS,
    );
    export::write_scene(&ctx.dir.join(file), &scene)?;
    Ok(Drawn {
        caption: format!(
            "η over (κ, λ) for five impact profiles on one colour scale, each with its own optimum ridge (the paper's Fig. 15 for other hammers; the FE load of its Sec. 4.2 is texp){}",
            if edge {
                "; in every panel whose largest value lies on the range's edge no maximum is marked"
            } else {
                ""
            }
        ),
        claims: Vec::new(),
    })
}

fn fig_eq16(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let lambda = 0.13;
    let claim = claims::eq16_bias(lambda);
    let coefficient = claim.value("bias_coefficient").unwrap_or(f64::NAN);
    let ks = Axis::new(1.0, 1e3, 31, true);
    let est = claims::eq16_estimates(lambda, &ks.values());
    let first: Vec<(f64, f64)> = ks
        .values()
        .into_iter()
        .filter(|k| *k >= 10.0)
        .map(|k| (k, lambda + coefficient / k))
        .collect();
    let (lo, hi) = auto_range(est.iter().map(|p| p.1).chain([lambda]), true, None);
    let plot = LinePlot {
        title: "Eq. 16 on the model's own waves, λ = 0.13, FE load".into(),
        x: kappa_axis_of(&ks),
        y: PlotAxis {
            label: "estimated impedance ratio".into(),
            lo,
            hi,
            log: true,
        },
        series: vec![
            Series {
                label: "Eq. 16 estimate".into(),
                points: est,
                marker: None,
            },
            Series {
                label: format!("λ + {coefficient:.2}/κ (first order)"),
                points: first,
                marker: None,
            },
        ],
        refs: vec![RefLine {
            vertical: false,
            value: lambda,
            label: "true λ = 0.13".into(),
        }],
        marker_label: None,
        width: 720,
        height: 420,
    };
    export::write_scene(&ctx.dir.join(file), &line_plot(&plot))?;
    Ok(Drawn {
        caption: format!(
            "Redoes the paper's Eq. 16 (its Sec. 4.1, which has no figure of it) on waves the model generates at λ = 0.13 under the FE load: biased upwards by about {coefficient:.2}/κ, within 10 % of λ only for κ > {:.0}",
            claim.value("kappa_10pc").unwrap_or(f64::NAN)
        ),
        claims: vec![claim],
    })
}

fn fig_fe_load(ctx: &Ctx, file: &str) -> Result<Drawn> {
    let fe = claims::TABLE1;
    let model = Model {
        pulse: Pulse::Texp,
        steps: Steps::Auto { tol: PROFILE_TOL },
        ..Model::default()
    };
    let ks = Axis::new(1e-2, claims::FE_KAPPA_MAX, 301, true);
    let column = fe.mappings(true)[0].lambda;
    let mut series = Vec::new();
    for (l, name) in [
        (0.05, "λ = 0.05".to_string()),
        (0.1, "λ = 0.1 (the paper's bound)".to_string()),
        (
            column,
            format!("λ = {column:.2} (Table 1, bit-area column)"),
        ),
    ] {
        let b = Batch::grid(ks, Axis::new(l, l, 1, false), Quantity::Eta).with_model(model.clone());
        let v = CpuEngine.evaluate(&b)?;
        let r = crate::analysis::ridge::ridge_with(
            &CpuEngine,
            Axis::new(l, l, 1, false),
            ks.lo,
            ks.hi,
            &model,
        )?[0];
        series.push(Series {
            label: name,
            points: ks
                .values()
                .into_iter()
                .zip(v.into_iter().map(f64::from))
                .collect(),
            marker: r.interior.then_some((r.kappa_opt, r.eta_max)),
        });
    }
    let third = fe.third_body_stiffness(true) * fe.physical(true, 1.0, 1.0).scaled().kappa;
    let plot = LinePlot {
        title: "The FE load −τ e^{−τ} (T^{*} = 2·10^{−5} s) in the model".into(),
        x: kappa_axis_of(&ks),
        y: PlotAxis {
            label: "transmission efficiency η".into(),
            lo: 0.0,
            hi: 1.04,
            log: false,
        },
        series,
        refs: vec![RefLine {
            vertical: true,
            value: third,
            label: format!("Table 1 third body, κ = {third:.0}"),
        }],
        marker_label: Some("interior optimum".into()),
        width: 720,
        height: 420,
    };
    export::write_scene(&ctx.dir.join(file), &line_plot(&plot))?;
    Ok(Drawn {
        caption: "η against κ under the paper's FE load (cf. the paper's Fig. 18, whose axes carry no numbers in the text): a sweet spot at the paper's λ ≤ 0.1, none at the λ that Table 1 gives through a rock column under the bit".into(),
        claims: vec![claims::fe_sweet_spot(&fe)?],
    })
}

/// Everything the report shows.
pub struct Report<'a> {
    pub claims: &'a [(Claim, Option<&'a str>)],
    pub checks: &'a [Check],
    pub table: &'a [RidgeLine],
    pub marks: &'a RidgeMarks,
    pub figs: &'a [(&'a str, String)],
    pub engine: &'a str,
}

pub fn write_reports(dir: &Path, r: &Report) -> Result<()> {
    use std::io::Write;
    let md = report_markdown(r);
    let html = report_html(r);
    output::write_atomic(&dir.join("report.md"), |w| w.write_all(md.as_bytes()))?;
    output::write_atomic(&dir.join("report.html"), |w| w.write_all(html.as_bytes()))?;
    Ok(())
}

const INTRO: &str = "This report sets each quantitative claim of Song, Aamo, Kane & Detournay's paper on weight-on-bit and percussive drilling against numbers computed, at the time of writing, by this program's own model (docs/model.md): the closed form of the rigid hammer in f64, the time-stepped solver for other loads, and the engine's maps for the figures. A verdict says whether the numbers agree (holds), disagree (contradicted), or whether the paper gives nothing to compare with (not checkable here).";

fn verdict_counts(r: &Report) -> String {
    let n = |v: Verdict| r.claims.iter().filter(|(c, _)| c.verdict == v).count();
    format!(
        "{} claims: {} hold, {} contradicted, {} not checkable here.",
        r.claims.len(),
        n(Verdict::Holds),
        n(Verdict::Contradicted),
        n(Verdict::NotCheckable)
    )
}

/// The rows of the ridge table as text cells.
fn ridge_cells(l: &RidgeLine) -> [String; 7] {
    let f = |v: f64| format!("{v:.4}");
    [
        format!("{}", l.lambda),
        if l.interior {
            format!("{:.4}", l.kappa_opt)
        } else {
            "none".into()
        },
        f(l.eta_max),
        f(l.plateau),
        format!("{:.2e}", l.prominence),
        f(l.eta_frag),
        format!("{:.3}", l.eta_rad / l.eta_frag),
    ]
}

const RIDGE_HEAD: [&str; 7] = [
    "λ",
    "κ*",
    "η_max",
    "plateau 4λ/(1+λ)²",
    "prominence",
    "η_frag",
    "η_rad/η_frag",
];

fn report_markdown(r: &Report) -> String {
    let plain = |s: &str| render::text::plain(s);
    // A '|' inside a cell would end it.
    let cell = |s: &str| s.replace('|', "\\|");
    let mut md = String::new();
    md.push_str("# A referee's check of the paper's claims\n\n");
    md.push_str(&format!(
        "{INTRO}\n\nGenerated by sweetspot {} (`sweetspot paper`), engine: {}, κ up to {:e} in the ridge searches.\n\n**{}**\n\n",
        env!("CARGO_PKG_VERSION"),
        r.engine,
        r.marks.kappa_max,
        verdict_counts(r)
    ));
    md.push_str("## Claims\n\n| claim | paper | ours | verdict | explanation | figure |\n|---|---|---|---|---|---|\n");
    for (c, f) in r.claims {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            cell(&c.claim),
            cell(&c.paper),
            cell(&c.ours),
            c.verdict.label(),
            cell(&c.note),
            f.map(|f| format!("[{f}]({f})")).unwrap_or_default()
        ));
    }
    md.push_str("\n## The ridge, the plateau and the energy split\n\n");
    md.push_str("The optimum κ*(λ) of the rigid-hammer model, its height η_max, the stiff plateau it must rise above, their difference (the prominence: how much a plot can show), and how the transmitted energy at the optimum splits between the interface (fragmentation) and the rock (radiation).\n\n");
    md.push_str(&format!(
        "| {} |\n|{}\n",
        RIDGE_HEAD.join(" | "),
        "---|".repeat(7)
    ));
    for l in r.table {
        md.push_str(&format!("| {} |\n", ridge_cells(l).join(" | ")));
    }
    md.push_str("\n## The FE model of Table 1 through the rock mappings\n\n");
    md.push_str("W read as a radius (see the fe-lambda row); the effective area A_eff gives Z_r = A_eff sqrt(E_r ρ_r).\n\n| mapping | A_eff (m²) | λ |\n|---|---|---|\n");
    for m in claims::TABLE1.mappings(true) {
        md.push_str(&format!(
            "| {} | {:.4e} | {:.4} |\n",
            m.contact, m.area, m.lambda
        ));
    }
    md.push_str("\n## Self-checks of the model\n\n| check | computed | criterion | met |\n|---|---|---|---|\n");
    for c in r.checks {
        md.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            cell(c.statement),
            cell(&c.computed),
            cell(&c.criterion),
            if c.holds { "yes" } else { "**no**" }
        ));
    }
    md.push_str("\n## Figures\n\n");
    for (file, caption) in r.figs {
        let cap = plain(caption);
        md.push_str(&format!("### {file}\n\n![{cap}]({file})\n\n{cap}.\n\n"));
    }
    md
}

fn report_html(r: &Report) -> String {
    let plain = |s: &str| render::text::plain(s);
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"/><title>sweetspot: a referee's check of the paper</title>\n<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}table{border-collapse:collapse;margin-bottom:1em}td,th{border:1px solid #bbb;padding:4px 8px;vertical-align:top}.contradicted{color:#b00;font-weight:bold}.no{color:#b00;font-weight:bold}img{max-width:100%}</style></head><body>\n");
    html.push_str("<h1>A referee's check of the paper's claims</h1>\n");
    html.push_str(&format!(
        "<p>{}</p>\n<p>Generated by sweetspot {} (<code>sweetspot paper</code>), engine: {}, κ up to {:e} in the ridge searches.</p>\n<p><b>{}</b></p>\n",
        esc(INTRO),
        env!("CARGO_PKG_VERSION"),
        esc(r.engine),
        r.marks.kappa_max,
        verdict_counts(r)
    ));
    html.push_str("<h2>Claims</h2>\n<table><tr><th>claim</th><th>paper</th><th>ours</th><th>verdict</th><th>explanation</th><th>figure</th></tr>\n");
    for (c, f) in r.claims {
        let class = match c.verdict {
            Verdict::Contradicted => " class=\"contradicted\"",
            _ => "",
        };
        html.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td{class}>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(&c.claim),
            esc(&c.paper),
            esc(&c.ours),
            c.verdict.label(),
            esc(&c.note),
            f.map(|f| format!("<a href=\"{f}\">{f}</a>"))
                .unwrap_or_default()
        ));
    }
    html.push_str("</table>\n<h2>The ridge, the plateau and the energy split</h2>\n<table><tr>");
    for h in RIDGE_HEAD {
        html.push_str(&format!("<th>{}</th>", esc(h)));
    }
    html.push_str("</tr>\n");
    for l in r.table {
        html.push_str("<tr>");
        for c in ridge_cells(l) {
            html.push_str(&format!("<td>{}</td>", esc(&c)));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n<h2>The FE model of Table 1 through the rock mappings</h2>\n<table><tr><th>mapping</th><th>A_eff (m²)</th><th>λ</th></tr>\n");
    for m in claims::TABLE1.mappings(true) {
        html.push_str(&format!(
            "<tr><td>{}</td><td>{:.4e}</td><td>{:.4}</td></tr>\n",
            esc(&m.contact),
            m.area,
            m.lambda
        ));
    }
    html.push_str("</table>\n<h2>Self-checks of the model</h2>\n<table><tr><th>check</th><th>computed</th><th>criterion</th><th>met</th></tr>\n");
    for c in r.checks {
        html.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td{}>{}</td></tr>\n",
            esc(c.statement),
            esc(&c.computed),
            esc(&c.criterion),
            if c.holds { "" } else { " class=\"no\"" },
            if c.holds { "yes" } else { "no" }
        ));
    }
    html.push_str("</table>\n<h2>Figures</h2>\n");
    for (file, caption) in r.figs {
        let cap = esc(&plain(caption));
        html.push_str(&format!(
            "<figure><a href=\"{file}\"><img src=\"{file}\" alt=\"{cap}\"/></a><figcaption>{cap}</figcaption></figure>\n"
        ));
    }
    html.push_str("</body></html>\n");
    html
}

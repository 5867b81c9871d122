//! The figures of `identify`: the fitted waves with their residual, and the misfit landscape
//! of the brute force.

use crate::render::figure::{self, ColorBar, MapLegend, MapPanel};
use crate::render::plot::{auto_range, Band, Layers, LinePlot, PlotAxis, Series};
use crate::render::scene::{Rgba, Scene};
use crate::render::text::format_number;
use crate::render::{heatmap, ColorScale, Colormap};
use crate::sample::Axis;

/// The units the figures show: SI (ms, kN) where the input was SI, else T* and F*.
#[derive(Debug, Clone, Copy, Default)]
pub struct Units {
    /// T* in seconds when the time column was in seconds.
    pub time_s: Option<f64>,
    /// F* in newtons when the force columns were in newtons.
    pub force_n: Option<f64>,
}

/// The waves of a fit, in units of T* and F* (NaN where undefined).
pub struct Waves<'a> {
    pub t: &'a [f64],
    pub incident: &'a [f64],
    pub measured: &'a [f64],
    pub model: &'a [f64],
    /// The compared time window, T*.
    pub window: (f64, f64),
}

const INCIDENT: Rgba = Rgba::rgb(150, 150, 150);
const MEASURED: Rgba = Rgba::rgb(31, 119, 180);
const MODEL: Rgba = Rgba::rgb(214, 39, 40);
const WINDOW: Rgba = Rgba([120, 120, 200, 36]);

/// The figure of `--plot`: above, the incident, measured reflected (thin) and fitted
/// reflected waves with the fitted window shaded; below, the residual (fit minus measured)
/// on its own scale, the two plots sharing the time axis.
pub fn waves_scene(w: &Waves, units: Units, (kappa, lambda): (f64, f64)) -> Scene {
    let (tk, tlabel) = match units.time_s {
        Some(s) => (s * 1e3, "time t (ms)"),
        None => (1.0, "time τ (T^{*})"),
    };
    let (fk, flabel, rlabel) = match units.force_n {
        Some(n) => (n * 1e-3, "force (kN)", "residual (kN)"),
        None => (1.0, "force (F^{*})", "residual (F^{*})"),
    };
    let pts = |f: &[f64]| -> Vec<(f64, f64)> {
        w.t.iter()
            .zip(f)
            .filter(|(_, v)| v.is_finite())
            .map(|(&t, &v)| (t * tk, v * fk))
            .collect()
    };
    let residual: Vec<f64> = w.model.iter().zip(w.measured).map(|(m, r)| m - r).collect();
    let (t0, t1) = match (w.t.first(), w.t.last()) {
        (Some(&a), Some(&b)) if b > a => (a * tk, b * tk),
        _ => (0.0, tk),
    };
    let x = PlotAxis {
        label: tlabel.into(),
        lo: t0,
        hi: t1,
        log: false,
    };
    let finite = |f: &[f64]| {
        f.iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect::<Vec<_>>()
    };
    let all: Vec<f64> = [w.incident, w.measured, w.model]
        .iter()
        .flat_map(|f| finite(f))
        .chain([0.0])
        .map(|v| v * fk)
        .collect();
    let (ylo, yhi) = auto_range(all.into_iter(), false, None);
    let window = |lo: f64, hi: f64| Band {
        label: "fitted window".into(),
        xs: vec![w.window.0 * tk, w.window.1 * tk],
        lo: vec![lo, lo],
        hi: vec![hi, hi],
        color: WINDOW,
    };
    let top = LinePlot {
        title: format!(
            "Measured and fitted waves: κ = {}, λ = {}",
            format_number(kappa, 4),
            format_number(lambda, 4)
        ),
        x: x.clone(),
        y: PlotAxis {
            label: flabel.into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series: vec![
            Series {
                label: "incident f_{i}".into(),
                points: pts(w.incident),
                marker: None,
            },
            Series {
                label: "measured reflected f_{r}".into(),
                points: pts(w.measured),
                marker: None,
            },
            Series {
                label: "fitted reflected".into(),
                points: pts(w.model),
                marker: None,
            },
        ],
        refs: Vec::new(),
        marker_label: None,
        width: 760,
        height: 360,
    };
    let top_layers = Layers {
        bands: vec![window(ylo, yhi)],
        colors: vec![INCIDENT, MEASURED, MODEL],
        widths: vec![1.5, 1.0, 2.0],
        ..Layers::default()
    };
    let (rlo, rhi) = auto_range(
        finite(&residual).into_iter().chain([0.0]).map(|v| v * fk),
        false,
        None,
    );
    let bottom = LinePlot {
        title: "Residual, fitted minus measured".into(),
        x,
        y: PlotAxis {
            label: rlabel.into(),
            lo: rlo,
            hi: rhi,
            log: false,
        },
        series: vec![Series {
            label: "residual".into(),
            points: pts(&residual),
            marker: None,
        }],
        refs: Vec::new(),
        marker_label: None,
        width: 760,
        height: 180,
    };
    let bottom_layers = Layers {
        bands: vec![window(rlo, rhi)],
        colors: vec![Rgba::rgb(60, 60, 60)],
        widths: vec![1.0],
        ..Layers::default()
    };
    crate::figures::mc::stacked(vec![(top, top_layers), (bottom, bottom_layers)])
}

/// The figure of `--landscape`: the brute force's misfit over (kappa, lambda) on a log colour
/// scale (magma, dark is small) with a colorbar named "misfit", the fit marked.
pub fn landscape_scene(
    kappa: &Axis,
    lambda: &Axis,
    misfit: &[f32],
    (k, l): (f64, f64),
    residual: f64,
) -> Scene {
    let lut = Colormap::Magma.lut();
    let scale = ColorScale::fit(misfit, true);
    let px = heatmap(misfit, kappa.n, lambda.n, &lut, scale);
    let panel = MapPanel {
        raster: super::map::raster(px, kappa.n, lambda.n),
        kappa: *kappa,
        lambda: *lambda,
        title: "Misfit of the brute force".into(),
        ridge: Vec::new(),
        contours: Vec::new(),
        maximum: Some((k, l, residual)),
    };
    let colorbar = ColorBar {
        lut,
        scale,
        label: ("misfit".into(), "misfit".into()),
    };
    let legend = MapLegend {
        ridge: String::new(),
        quantity_symbol: "misfit".into(),
        marker: Some(format!(
            "fit κ = {}, λ = {} (RMS residual {} F^{{*}})",
            format_number(k, 4),
            format_number(l, 4),
            format_number(residual, 3)
        )),
    };
    let (pw, ph) = super::map::plot_size(kappa.n, lambda.n);
    figure::map_figure(&[panel], &colorbar, &legend, None, pw, ph)
}

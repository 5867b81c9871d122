//! The map figure built from a grid passed in as data: its maximum, ridge and contour lines,
//! the heatmap raster, the plot-area size, and the annotated scene by a [`MapFigureStyle`]
//! (colour scale, legend, panels).

use std::sync::Arc;

use super::capitalise;
use crate::analysis::ridge::ridge_of;
use crate::engine::{CpuEngine, Engine, EngineError, Model, Quantity};
use crate::model::Objective;
use crate::render::contour::contour;
use crate::render::figure::{self, axis_at, ColorBar, Contour, MapLegend, MapPanel};
use crate::render::scene::{Raster, Scene};
use crate::render::ColorScale;
use crate::sample::Axis;
use crate::InputError;

/// Rows of the ridge drawn over a map at most (closed form).
const RIDGE_ROWS: usize = 160;
/// Rows of the ridge of a time-stepped model (each row is a scan and a refinement on the
/// solver).
const STEPPED_RIDGE_ROWS: usize = 40;

/// A computed grid: `values[row * kappa.n + col]`, row = lambda index.
pub struct Grid<'a> {
    pub values: &'a [f32],
    pub kappa: Axis,
    pub lambda: Axis,
    pub quantity: Quantity,
    /// The model the values were computed with (its ridge is the one drawn).
    pub model: &'a Model,
}

/// The grid's maximum (NaNs ignored; the first one in row-major order): (kappa, lambda, value).
pub fn maximum(g: &Grid) -> Option<(f64, f64, f64)> {
    use crate::render::extremes;
    let (_, hi) = extremes::finite_range(g.values, false);
    if !hi.is_finite() {
        return None;
    }
    let i = extremes::first_index_of(g.values, hi)?;
    Some((
        g.kappa.value(i % g.kappa.n),
        g.lambda.value(i / g.kappa.n),
        hi as f64,
    ))
}

/// Whether the grid's maximum lies on the edge of the grid (then it is the largest value in
/// the plotted range, not a maximum of the surface).
pub fn maximum_on_edge(g: &Grid) -> bool {
    use crate::render::extremes;
    let (_, hi) = extremes::finite_range(g.values, false);
    let Some(i) = extremes::first_index_of(g.values, hi) else {
        return false;
    };
    let (col, row) = (i % g.kappa.n, i / g.kappa.n);
    let rows = g.values.len() / g.kappa.n.max(1);
    col == 0 || col + 1 == g.kappa.n || (rows > 1 && (row == 0 || row + 1 == rows))
}

/// The legend text of a maximum on the edge of the plotted range.
pub fn edge_marker_text(symbol: &str, (k, l, v): (f64, f64, f64)) -> String {
    use crate::render::text::format_number;
    format!(
        "largest {symbol} in the plotted range = {} at κ = {}, λ = {}: on its edge, not an interior maximum",
        format_number(v, 4),
        format_number(k, 3),
        format_number(l, 3)
    )
}

/// The optimum ridge of eta under the paper's model over the range, as polylines.
pub fn ridge_lines(
    engine: &dyn Engine,
    kappa: &Axis,
    lambda: &Axis,
) -> Result<Vec<Vec<(f64, f64)>>, EngineError> {
    ridge_lines_with(engine, kappa, lambda, &Model::default(), RIDGE_ROWS)
}

/// [`ridge_lines`] under any model (impact profile), on `rows` rows of lambda.
pub fn ridge_lines_with(
    engine: &dyn Engine,
    kappa: &Axis,
    lambda: &Axis,
    model: &Model,
    rows: usize,
) -> Result<Vec<Vec<(f64, f64)>>, EngineError> {
    ridge_lines_of(engine, kappa, lambda, model, Objective::Eta, rows)
}

/// The ridge a map of `model` shows: its own model's and objective's, on the closed form's
/// rows or fewer for the time-stepped solver (scanned on the CPU, in f64, like the paper's
/// profile panels); none for multiple reflections or a swept pulse (whose rows are not lambda).
pub fn model_ridge_lines(
    engine: &dyn Engine,
    kappa: &Axis,
    lambda: &Axis,
    model: &Model,
    objective: Objective,
) -> Result<Vec<Vec<(f64, f64)>>, EngineError> {
    if model.bit.is_some() || model.pulse_axis.is_some() {
        return Ok(Vec::new());
    }
    if model.uses_closed_form() {
        ridge_lines_of(engine, kappa, lambda, model, objective, RIDGE_ROWS)
    } else {
        ridge_lines_of(
            &CpuEngine,
            kappa,
            lambda,
            model,
            objective,
            STEPPED_RIDGE_ROWS,
        )
    }
}

/// The optimum ridge of `objective` under `model`, on `rows` rows of lambda, as polylines of
/// (kappa, lambda) (rows whose maximum is not interior break the line).
pub fn ridge_lines_of(
    engine: &dyn Engine,
    kappa: &Axis,
    lambda: &Axis,
    model: &Model,
    objective: Objective,
    rows: usize,
) -> Result<Vec<Vec<(f64, f64)>>, EngineError> {
    if kappa.n < 2 || kappa.hi <= kappa.lo {
        return Ok(Vec::new());
    }
    // The ridge is a smooth curve of the model, drawn at its own resolution, not the grid's.
    let n = if lambda.n > 1 { rows.max(2) } else { 1 };
    let rows = Axis::new(lambda.lo, lambda.hi, n, lambda.log);
    let ridge = ridge_of(engine, rows, kappa.lo, kappa.hi, model, objective)?;
    let mut lines: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur = Vec::new();
    for r in ridge {
        if r.interior && r.kappa_opt > kappa.lo {
            cur.push((r.kappa_opt, r.lambda));
        } else if !cur.is_empty() {
            lines.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    Ok(lines.into_iter().filter(|l| l.len() >= 2).collect())
}

/// Contours of the grid at `levels`, in (kappa, lambda).
pub fn contour_lines(g: &Grid, levels: &[f64]) -> Vec<Contour> {
    levels
        .iter()
        .map(|&level| {
            let lines = contour(g.values, g.kappa.n, g.lambda.n, level)
                .into_iter()
                .map(|l| {
                    l.into_iter()
                        .map(|(c, r)| (axis_at(&g.kappa, c), axis_at(&g.lambda, r)))
                        .collect()
                })
                .collect();
            (level, lines)
        })
        .collect()
}

/// The raster of a heatmap as a figure's image.
pub fn raster(rgba: Vec<u8>, cols: usize, rows: usize) -> Raster {
    Raster {
        width: cols as u32,
        height: rows as u32,
        rgba: Arc::new(rgba),
    }
}

/// Plot-area size for a grid of `cols x rows` cases.
pub fn plot_size(cols: usize, rows: usize) -> (u32, u32) {
    (
        figure::plot_len(cols, 480, 1200),
        figure::plot_len(rows, 300, 800),
    )
}

/// How an annotated map is drawn (what `map`'s style flags say, as plain data).
#[derive(Debug, Clone, PartialEq)]
pub struct MapFigureStyle {
    /// The plain grid (one pixel per case) without axes or annotations.
    pub bare: bool,
    /// Contour levels.
    pub contours: Option<Vec<f64>>,
    /// Fixed colour limits; None: the map's min and max.
    pub range: Option<(f64, f64)>,
    /// Logarithmic colour scale.
    pub log_color: bool,
    /// The objective whose optimum ridge is drawn (docs/model.md §6); None: no ridge.
    pub ridge: Option<Objective>,
    /// Title of the figure; None: the quantity's name.
    pub title: Option<String>,
}

impl Default for MapFigureStyle {
    /// The map as drawn with no style given: coloured from min to max, the ridge of eta.
    fn default() -> Self {
        MapFigureStyle {
            bare: false,
            contours: None,
            range: None,
            log_color: false,
            ridge: Some(Objective::Eta),
            title: None,
        }
    }
}

impl MapFigureStyle {
    /// Checks the style's parts against each other before any work.
    pub fn check(&self) -> Result<(), InputError> {
        if let Some((lo, hi)) = self.range {
            if self.log_color && lo <= 0.0 {
                return Err(InputError::new(
                    "--range",
                    format!("{lo}:{hi}"),
                    "--log-color needs LO > 0",
                ));
            }
        }
        Ok(())
    }

    /// The colour scale for `values`, checked against the style.
    pub fn scale(&self, values: &[f32]) -> Result<ColorScale, InputError> {
        match self.range {
            Some((lo, hi)) => {
                self.check()?;
                Ok(ColorScale {
                    lo: lo as f32,
                    hi: hi as f32,
                    log: self.log_color,
                })
            }
            None => {
                let s = ColorScale::fit(values, self.log_color);
                if self.log_color && !values.iter().any(|v| *v > 0.0) {
                    return Err(InputError::new(
                        "--log-color",
                        "",
                        "the map has no positive value to scale logarithmically",
                    ));
                }
                Ok(s)
            }
        }
    }
}

/// One annotated panel of `g`, its heatmap `image` framed (ridge computed on `engine`).
pub fn panel(
    engine: &dyn Engine,
    g: &Grid,
    image: Raster,
    style: &MapFigureStyle,
    title: String,
) -> Result<MapPanel, EngineError> {
    let ridge = match style.ridge {
        None => Vec::new(),
        Some(objective) => model_ridge_lines(engine, &g.kappa, &g.lambda, g.model, objective)?,
    };
    let contours = style
        .contours
        .as_ref()
        .map(|l| contour_lines(g, l))
        .unwrap_or_default();
    Ok(MapPanel {
        raster: image,
        kappa: g.kappa,
        lambda: g.lambda,
        title,
        ridge,
        contours,
        maximum: maximum(g),
    })
}

/// The colorbar and legend labels for `q`.
pub fn colorbar_and_legend(
    q: Quantity,
    lut: Vec<[u8; 4]>,
    scale: ColorScale,
) -> (ColorBar, MapLegend) {
    let (long, short) = figure::quantity_label(q);
    (
        ColorBar {
            lut,
            scale,
            label: (long.to_string(), short.to_string()),
        },
        MapLegend {
            ridge: "optimum κ^{*}(λ) of η".into(),
            quantity_symbol: short.to_string(),
            marker: None,
        },
    )
}

/// The whole annotated map of one grid, its heatmap `image` given.
pub fn map_scene(
    engine: &dyn Engine,
    g: &Grid,
    image: Raster,
    style: &MapFigureStyle,
    lut: Vec<[u8; 4]>,
    scale: ColorScale,
) -> Result<Scene, EngineError> {
    let (long, _) = figure::quantity_label(g.quantity);
    let title = style.title.clone().unwrap_or_else(|| capitalise(long));
    let p = panel(engine, g, image, style, title)?;
    let (colorbar, mut legend) = colorbar_and_legend(g.quantity, lut, scale);
    if style.ridge == Some(Objective::EtaFrag) {
        legend.ridge = "optimum κ^{*}(λ) of η_{frag}".into();
    }
    if let (true, Some(m)) = (maximum_on_edge(g), p.maximum) {
        legend.marker = Some(edge_marker_text(&legend.quantity_symbol, m));
    }
    let (pw, ph) = plot_size(g.kappa.n, g.lambda.n);
    Ok(figure::map_figure(&[p], &colorbar, &legend, None, pw, ph))
}

/// The annotated figure of a computed grid, as `map -o` draws it: the heatmap coloured on
/// `engine` at the plot's resolution, framed with axes, colorbar, ridge and contours.
pub fn figure(
    engine: &dyn Engine,
    g: &Grid,
    style: &MapFigureStyle,
    lut: Vec<[u8; 4]>,
    scale: ColorScale,
) -> Result<Scene, EngineError> {
    // Rows of the values (a swept pulse's rows are its parameter, not g.lambda's points).
    let (nk, nl) = (g.kappa.n, g.values.len() / g.kappa.n.max(1));
    // The figure shows at most plot-size pixels of the grid: colour only those.
    let (pw, ph) = plot_size(nk, nl);
    let shown = figure::fit_values(g.values, nk, nl, pw, ph);
    let (v, cols, rows) = match &shown {
        Some((v, c, r)) => (v.as_slice(), *c, *r),
        None => (g.values, nk, nl),
    };
    let px = engine.render_heatmap(v, cols, rows, &lut, scale)?;
    map_scene(engine, g, raster(px, cols, rows), style, lut, scale)
}

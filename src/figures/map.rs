//! The map figure's pieces computed from a grid passed in as data: its maximum, ridge and
//! contour lines, the heatmap raster and the plot-area size.

use std::sync::Arc;

use crate::analysis::ridge::ridge_of;
use crate::engine::{CpuEngine, Engine, Model, Quantity};
use crate::model::Objective;
use crate::render::contour::contour;
use crate::render::figure::{self, axis_at, Contour};
use crate::render::scene::Raster;
use crate::sample::Axis;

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
) -> Result<Vec<Vec<(f64, f64)>>, crate::engine::EngineError> {
    ridge_lines_with(engine, kappa, lambda, &Model::default(), RIDGE_ROWS)
}

/// [`ridge_lines`] under any model (impact profile), on `rows` rows of lambda.
pub fn ridge_lines_with(
    engine: &dyn Engine,
    kappa: &Axis,
    lambda: &Axis,
    model: &Model,
    rows: usize,
) -> Result<Vec<Vec<(f64, f64)>>, crate::engine::EngineError> {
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
) -> Result<Vec<Vec<(f64, f64)>>, crate::engine::EngineError> {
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
) -> Result<Vec<Vec<(f64, f64)>>, crate::engine::EngineError> {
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

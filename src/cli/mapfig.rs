//! Flags of annotated maps (shared by `map` and `paper`) and the glue that turns a computed
//! grid and its heatmap raster into a figure by those flags: colour scale, legend, panels
//! (the maximum, ridge and contour lines are figures::map's).

use clap::Args;

use crate::engine::{Engine, Quantity};
use crate::model::Objective;
use crate::render::figure::{self, ColorBar, MapLegend, MapPanel};
use crate::render::scene::{Raster, Scene};
use crate::render::ColorScale;
use crate::InputError;

pub use crate::figures::map::{
    contour_lines, edge_marker_text, maximum, maximum_on_edge, model_ridge_lines, plot_size,
    raster, ridge_lines, ridge_lines_of, ridge_lines_with, Grid,
};

/// Contour levels (`0.3,0.5,0.6`).
#[derive(Debug, Clone, PartialEq)]
pub struct Levels(pub Vec<f64>);

/// Parses comma-separated finite numbers.
pub fn levels(s: &str) -> Result<Levels, String> {
    let mut v = Vec::new();
    for part in s.split(',') {
        let x: f64 = part
            .trim()
            .parse()
            .map_err(|_| format!("'{part}' is not a number (expected V1,V2,...)"))?;
        if !x.is_finite() {
            return Err(format!("'{part}' is not finite"));
        }
        v.push(x);
    }
    if v.len() > 32 {
        return Err("at most 32 levels".into());
    }
    Ok(Levels(v))
}

/// Colour limits `LO:HI`.
pub fn color_range(s: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = s
        .split_once(':')
        .ok_or_else(|| "expected LO:HI".to_string())?;
    let num = |t: &str| -> Result<f64, String> {
        match t.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(format!("'{t}' is not finite")),
            Err(_) => Err(format!("'{t}' is not a number (expected LO:HI)")),
        }
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if hi <= lo {
        return Err("HI must be above LO".into());
    }
    Ok((lo, hi))
}

/// How an annotated map is drawn.
#[derive(Debug, Clone, Args, Default)]
pub struct MapStyle {
    /// Write the plain grid (PNG, one pixel per case) without axes or annotations.
    #[arg(long)]
    pub bare: bool,
    /// Contour levels, comma-separated (e.g. 0.3,0.5,0.6).
    #[arg(long, value_parser = levels, value_name = "V1,V2,...")]
    pub contours: Option<Levels>,
    /// Fixed colour limits (same colours across maps); default: the map's min and max.
    #[arg(long, value_parser = color_range, value_name = "LO:HI", allow_hyphen_values = true)]
    pub range: Option<(f64, f64)>,
    /// Logarithmic colour scale (needs positive values; non-positive ones take the lowest colour).
    #[arg(long)]
    pub log_color: bool,
    /// Leave out the optimum ridge kappa*(lambda) (drawn for one-pass models; a bit's multiple
    /// reflections or a swept pulse draw none).
    #[arg(long)]
    pub no_ridge: bool,
    /// The objective whose optimum ridge is drawn (docs/model.md §6).
    #[arg(long, value_enum, default_value = "eta")]
    pub objective: Objective,
    /// Title of the figure (default: the quantity's name).
    #[arg(long)]
    pub title: Option<String>,
}

impl MapStyle {
    /// Checks the flags against each other before any work.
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

    /// The colour scale for `values`, checked against the flags.
    pub fn scale(&self, values: &[f32]) -> Result<ColorScale, InputError> {
        match self.range {
            Some((lo, hi)) => {
                if self.log_color && lo <= 0.0 {
                    return Err(InputError::new(
                        "--range",
                        format!("{lo}:{hi}"),
                        "--log-color needs LO > 0",
                    ));
                }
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
    style: &MapStyle,
    title: String,
) -> Result<MapPanel, crate::engine::EngineError> {
    let ridge = if style.no_ridge {
        Vec::new()
    } else {
        model_ridge_lines(engine, &g.kappa, &g.lambda, g.model, style.objective)?
    };
    let contours = style
        .contours
        .as_ref()
        .map(|l| contour_lines(g, &l.0))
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

/// The whole annotated map of one grid.
pub fn map_scene(
    engine: &dyn Engine,
    g: &Grid,
    image: Raster,
    style: &MapStyle,
    lut: Vec<[u8; 4]>,
    scale: ColorScale,
) -> Result<Scene, crate::engine::EngineError> {
    let (long, _) = figure::quantity_label(g.quantity);
    let title = style.title.clone().unwrap_or_else(|| capitalise(long));
    let p = panel(engine, g, image, style, title)?;
    let (colorbar, mut legend) = colorbar_and_legend(g.quantity, lut, scale);
    if style.objective == Objective::EtaFrag {
        legend.ridge = "optimum κ^{*}(λ) of η_{frag}".into();
    }
    if let (true, Some(m)) = (maximum_on_edge(g), p.maximum) {
        legend.marker = Some(edge_marker_text(&legend.quantity_symbol, m));
    }
    let (pw, ph) = plot_size(g.kappa.n, g.lambda.n);
    Ok(figure::map_figure(&[p], &colorbar, &legend, None, pw, ph))
}

/// First letter upper-case.
pub use crate::figures::capitalise;

/// The annotated figure of a computed grid, as `map -o` draws it: the heatmap coloured on
/// `engine` at the plot's resolution, framed with axes, colorbar, ridge and contours.
pub fn figure(
    engine: &dyn Engine,
    g: &Grid,
    style: &MapStyle,
    lut: Vec<[u8; 4]>,
    scale: ColorScale,
) -> Result<Scene, crate::engine::EngineError> {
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

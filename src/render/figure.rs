//! Annotated maps: the heatmap raster (from render::heatmap or a GPU renderer) framed by axes
//! with ticks (kappa in decades), a title, a colorbar named for the quantity, the optimum
//! ridge, contours, a marker at the maximum and a legend. One or several panels side by side
//! share one colour scale and one colorbar.

use std::sync::Arc;

use super::axes::{
    self, Scale, Side, GAP, LABEL_GAP, LABEL_SIZE, PAD, TICK_LEN, TICK_SIZE, TITLE_SIZE,
};
use super::colormap::LUT_SIZE;
use super::heatmap::ColorScale;
use super::scene::{Anchor, Item, Raster, Rect, Rgba, Scene, Text, VAlign};
use super::text::format_number;
use super::ticks::Tick;
use crate::model::Quantity;
use crate::sample::Axis;

/// Axis labels of the (kappa, lambda) plane.
pub const KAPPA_LABEL: &str = "scaled interface stiffness κ";
pub const LAMBDA_LABEL: &str = "impedance ratio λ = Z/Z_{r}";

/// A quantity's name for figures: long form, and the symbol alone where space is short.
pub fn quantity_label(q: Quantity) -> (&'static str, &'static str) {
    match q {
        Quantity::Eta => ("transmission efficiency η", "η"),
        Quantity::EtaFrag => ("fragmentation efficiency η_{frag}", "η_{frag}"),
        Quantity::EtaRad => ("radiation efficiency η_{rad}", "η_{rad}"),
        Quantity::EtaRefl => ("reflected fraction η_{refl}", "η_{refl}"),
        Quantity::FtMax => ("peak force |f_{t,max}| / F^{*}", "|f_{t,max}|"),
        Quantity::TauP => ("peak time τ_{p} / T^{*}", "τ_{p}"),
    }
}

/// The value of an axis at fractional index `f` (inverse of `Axis::position`).
pub fn axis_at(a: &Axis, f: f64) -> f64 {
    if a.n <= 1 || a.hi == a.lo {
        return a.lo;
    }
    let t = f / (a.n - 1) as f64;
    if a.log {
        (a.lo.ln() + t * (a.hi.ln() - a.lo.ln())).exp()
    } else {
        a.lo + t * (a.hi - a.lo)
    }
}

/// The pixel scale of a sampled axis over a plot side of `len` pixels: cell i covers
/// [i, i+1) len/n, so the sample points sit at cell centres and edges are at index -1/2 and
/// n - 1/2.
pub fn axis_scale(a: &Axis, len: f32, flip: bool) -> Scale {
    let (lo, hi) = (axis_at(a, -0.5), axis_at(a, a.n as f64 - 0.5));
    let (p0, p1) = if flip { (len, 0.0) } else { (0.0, len) };
    let (lo, hi) = if a.n <= 1 || a.hi == a.lo {
        (a.lo, a.lo)
    } else {
        (lo, hi)
    };
    Scale {
        lo,
        hi,
        log: a.log,
        p0,
        p1,
    }
}

/// A polyline in data coordinates (kappa, lambda).
pub type DataLine = Vec<(f64, f64)>;
/// A contour level and its polylines.
pub type Contour = (f64, Vec<DataLine>);

/// One map of the figure.
#[derive(Debug, Clone)]
pub struct MapPanel {
    /// The heatmap, one pixel per grid cell, top row = largest lambda.
    pub raster: Raster,
    pub kappa: Axis,
    pub lambda: Axis,
    /// Panel title (the figure title when there is one panel).
    pub title: String,
    /// The optimum ridge kappa*(lambda) as polylines of (kappa, lambda).
    pub ridge: Vec<Vec<(f64, f64)>>,
    /// Contours: the level and its polylines of (kappa, lambda).
    pub contours: Vec<Contour>,
    /// The maximum of the grid: (kappa, lambda, value).
    pub maximum: Option<(f64, f64, f64)>,
}

/// The colour scale of a figure and the name of what it shows.
#[derive(Debug, Clone)]
pub struct ColorBar {
    pub lut: Vec<[u8; 4]>,
    pub scale: ColorScale,
    /// Long label and short one (used when the long one is taller than the bar).
    pub label: (String, String),
}

/// Labels of the legend's entries.
#[derive(Debug, Clone)]
pub struct MapLegend {
    pub ridge: String,
    pub quantity_symbol: String,
    /// Legend text of the marker of a single panel (None: "maximum η = v at κ = .., λ = ..").
    pub marker: Option<String>,
}

const RIDGE: Rgba = Rgba::rgb(255, 255, 255);
const RIDGE_DASH: Rgba = Rgba::rgb(215, 25, 28);
const CONTOUR: Rgba = Rgba([255, 255, 255, 220]);
/// Width of the colorbar.
const COLORBAR_W: f32 = 20.0;

/// Pixel size of the plot side for `n` cells: whole multiples of n up to about `min`, n itself
/// up to `max`, `max` above (nearest-neighbour downsampling).
pub fn plot_len(n: usize, min: usize, max: usize) -> u32 {
    let n = n.max(1);
    if n < min {
        (n * min.div_ceil(n)).min(max.max(n)) as u32
    } else {
        n.min(max) as u32
    }
}

/// The source index of output index `i` of `n_out` in a nearest-neighbour reduction of `n_in`
/// (the centre of output cell `i` lands in source cell `(2i+1) n_in / (2 n_out)`).
fn nearest(i: usize, n_out: usize, n_in: usize) -> usize {
    ((2 * i + 1) * n_in / (2 * n_out)).min(n_in - 1)
}

/// The raster to embed for a plot side of `w x h`: the heatmap itself when it is not larger,
/// else a nearest-neighbour reduction (a 16k x 16k map does not go into a figure as is).
pub fn fit_raster(r: &Raster, w: u32, h: u32) -> Raster {
    if r.width <= w && r.height <= h {
        return r.clone();
    }
    let (nw, nh) = (r.width.min(w) as usize, r.height.min(h) as usize);
    let (sw, sh) = (r.width as usize, r.height as usize);
    let mut px = vec![0u8; nw * nh * 4];
    for y in 0..nh {
        let sy = nearest(y, nh, sh);
        for x in 0..nw {
            let sx = nearest(x, nw, sw);
            px[(y * nw + x) * 4..][..4].copy_from_slice(&r.rgba[(sy * sw + sx) * 4..][..4]);
        }
    }
    Raster {
        width: nw as u32,
        height: nh as u32,
        rgba: Arc::new(px),
    }
}

/// The grid values `fit_raster` would show for a `cols x rows` grid (row 0 at the bottom, as
/// the heatmap reads it) on a plot side of `w x h`, before colouring: colouring is per value,
/// so colouring these gives exactly `fit_raster` of the whole grid's heatmap, for a fraction
/// of the work. `None` when the grid fits as it is.
pub fn fit_values(
    values: &[f32],
    cols: usize,
    rows: usize,
    w: u32,
    h: u32,
) -> Option<(Vec<f32>, usize, usize)> {
    use rayon::prelude::*;
    if cols <= w as usize && rows <= h as usize || cols == 0 || rows == 0 {
        return None;
    }
    let (nw, nh) = (cols.min(w as usize), rows.min(h as usize));
    let xs: Vec<usize> = (0..nw).map(|x| nearest(x, nw, cols)).collect();
    let mut out = vec![0f32; nw * nh];
    // Output row r (from the bottom) is image row y = nh-1-r, which shows source image row
    // nearest(y), i.e. grid row rows-1-nearest(y).
    out.par_chunks_mut(nw).enumerate().for_each(|(r, line)| {
        let src = rows - 1 - nearest(nh - 1 - r, nh, rows);
        let row = &values[src * cols..][..cols];
        for (o, &x) in line.iter_mut().zip(&xs) {
            *o = row[x];
        }
    });
    Some((out, nw, nh))
}

/// The figure of `panels` side by side, of plot size `pw x ph` each, sharing `colorbar`.
pub fn map_figure(
    panels: &[MapPanel],
    colorbar: &ColorBar,
    legend: &MapLegend,
    title: Option<&str>,
    pw: u32,
    ph: u32,
) -> Scene {
    map_figure_grid(panels, colorbar, legend, title, pw, ph, panels.len())
}

/// The figure of `panels` in rows of at most `cols`, of plot size `pw x ph` each, sharing
/// `colorbar` (which spans all rows).
pub fn map_figure_grid(
    panels: &[MapPanel],
    colorbar: &ColorBar,
    legend: &MapLegend,
    title: Option<&str>,
    pw: u32,
    ph: u32,
    cols: usize,
) -> Scene {
    let entries = legend_entries(panels, legend);
    let l = MapLayout::new(panels, colorbar, &entries, title, pw, ph, cols);
    let mut scene = Scene::new(l.width as u32, l.height as u32);
    if l.has_title {
        draw_title(&mut scene, &l, panels, title);
    }
    draw_panels(&mut scene, &l, panels);
    draw_colorbar(&mut scene, &l, colorbar);
    draw_legend(&mut scene, &l, &entries);
    scene
}

/// Where the parts of a map figure go: the panels' scales and ticks, the margins, the
/// colorbar's scale and label, the legend's rows and the figure's size.
struct MapLayout {
    pw: f32,
    ph: f32,
    cols: usize,
    nrows: usize,
    /// Each panel's scales and ticks in local plot coordinates (x from 0, y from 0 at the top).
    xs: Vec<Scale>,
    ys: Vec<Scale>,
    xt: Vec<Vec<Tick>>,
    yt: Vec<Vec<Tick>>,
    xtick_h: f32,
    /// Below each plot: its ticks and the kappa label.
    xaxis_h: f32,
    /// Distance between the tops of two rows of panels.
    row_pitch: f32,
    /// The colorbar's height (all rows), its scale (top = high), ticks and tick-label width.
    colorbar_h: f32,
    cscale: Scale,
    ct: Vec<Tick>,
    ctick_w: f32,
    /// The colorbar's label: the long one when it fits, else the short one.
    colorbar_label: String,
    left: f32,
    between: f32,
    colorbar_x: f32,
    width: f32,
    has_title: bool,
    top: f32,
    /// Legend entries flowed into rows: (entry index, entry width).
    legend_rows: Vec<Vec<(usize, f32)>>,
    row_h: f32,
    height: f32,
}

impl MapLayout {
    fn new(
        panels: &[MapPanel],
        colorbar: &ColorBar,
        entries: &[(LegendMark, String)],
        title: Option<&str>,
        pw: u32,
        ph: u32,
        cols: usize,
    ) -> MapLayout {
        let (pw, ph) = (pw as f32, ph as f32);
        let cols = cols.clamp(1, panels.len().max(1));
        let nrows = panels.len().div_ceil(cols).max(1);
        let xs: Vec<Scale> = panels
            .iter()
            .map(|p| axis_scale(&p.kappa, pw, false))
            .collect();
        let ys: Vec<Scale> = panels
            .iter()
            .map(|p| axis_scale(&p.lambda, ph, true))
            .collect();
        let xt: Vec<_> = xs.iter().map(|s| axes::choose(s, Side::Bottom)).collect();
        let yt: Vec<_> = ys.iter().map(|s| axes::choose(s, Side::Left)).collect();
        let ytick_w = ys
            .iter()
            .zip(&yt)
            .map(|(s, t)| axes::label_extent(s, t, Side::Left))
            .fold(0.0, f32::max);
        let xtick_h = xs
            .iter()
            .zip(&xt)
            .map(|(s, t)| axes::label_extent(s, t, Side::Bottom))
            .fold(0.0, f32::max);
        let label_h = Text::new(0.0, 0.0, "κλ", LABEL_SIZE).bounds().h;
        let ptitle_h = if panels.len() > 1 {
            Text::new(0.0, 0.0, "Tη", LABEL_SIZE).bounds().h + GAP
        } else {
            0.0
        };
        let xaxis_h = TICK_LEN + GAP + xtick_h + LABEL_GAP + label_h;
        let row_pitch = ph + xaxis_h + 2.0 * LABEL_GAP + ptitle_h;
        let colorbar_h = ph + (nrows - 1) as f32 * row_pitch;
        let cscale = Scale {
            lo: colorbar.scale.lo as f64,
            hi: colorbar.scale.hi as f64,
            log: colorbar.scale.log,
            p0: colorbar_h,
            p1: 0.0,
        };
        let ct = axes::choose(&cscale, Side::Right);
        let ctick_w = axes::label_extent(&cscale, &ct, Side::Right);
        let colorbar_label = {
            let long = Text::new(0.0, 0.0, colorbar.label.0.clone(), LABEL_SIZE).vertical();
            if long.bounds().h <= colorbar_h {
                colorbar.label.0.clone()
            } else {
                colorbar.label.1.clone()
            }
        };
        let title_h = Text::new(0.0, 0.0, "Tη", TITLE_SIZE).bounds().h;

        // Horizontal layout: left margin, panels with gaps, colorbar, its labels.
        let left = PAD + label_h + LABEL_GAP + ytick_w + TICK_LEN + GAP;
        let between = ytick_w + TICK_LEN + GAP + 2.0 * PAD;
        let panels_w = pw * cols as f32 + between * (cols as f32 - 1.0);
        let colorbar_x = left + panels_w + 2.0 * PAD;
        let right_w = 2.0 * PAD + COLORBAR_W + TICK_LEN + GAP + ctick_w + LABEL_GAP + label_h + PAD;
        let width = (left + panels_w + right_w).ceil();
        let has_title = title.is_some() && panels.len() > 1 || panels.len() == 1;
        let top = PAD + if has_title { title_h + LABEL_GAP } else { 0.0 } + ptitle_h;

        // Legend entries, flowed into rows below the x label.
        let legend_rows = flow(entries, width - 2.0 * PAD);
        let row_h = Text::new(0.0, 0.0, "Tη", TICK_SIZE).bounds().h.max(14.0) + GAP;
        let bottom = TICK_LEN
            + GAP
            + xtick_h
            + LABEL_GAP
            + label_h
            + if legend_rows.is_empty() {
                0.0
            } else {
                LABEL_GAP + row_h * legend_rows.len() as f32
            }
            + PAD;
        let height = (top + colorbar_h + bottom).ceil();
        MapLayout {
            pw,
            ph,
            cols,
            nrows,
            xs,
            ys,
            xt,
            yt,
            xtick_h,
            xaxis_h,
            row_pitch,
            colorbar_h,
            cscale,
            ct,
            ctick_w,
            colorbar_label,
            left,
            between,
            colorbar_x,
            width,
            has_title,
            top,
            legend_rows,
            row_h,
            height,
        }
    }
}

/// The figure's title: the given one, else a single panel's own.
fn draw_title(scene: &mut Scene, l: &MapLayout, panels: &[MapPanel], title: Option<&str>) {
    let t = if panels.len() == 1 {
        title.unwrap_or(&panels[0].title).to_string()
    } else {
        title.unwrap_or_default().to_string()
    };
    scene.text(Text::new(l.width / 2.0, PAD, t, TITLE_SIZE).anchor(Anchor::Middle, VAlign::Top));
}

/// Each panel (heatmap, overlays, frame, axes, its title when there are several, the kappa
/// label), then the lambda label left of the first panel of each row.
fn draw_panels(scene: &mut Scene, l: &MapLayout, panels: &[MapPanel]) {
    let (pw, ph) = (l.pw, l.ph);
    for (i, p) in panels.iter().enumerate() {
        let (r, c) = (i / l.cols, i % l.cols);
        let px = (l.left + c as f32 * (pw + l.between)).round();
        let py = (l.top + r as f32 * l.row_pitch).round();
        let plot = Rect::new(px, py, pw, ph);
        let (sx, sy) = (l.xs[i].shifted(px), l.ys[i].shifted(py));
        scene.push(Item::Image {
            rect: plot,
            raster: fit_raster(&p.raster, pw as u32, ph as u32),
        });
        draw_overlays(scene, p, plot, &sx, &sy);
        axes::frame(scene, plot);
        axes::draw(scene, &sx, &l.xt[i], Side::Bottom, plot.bottom());
        axes::draw(scene, &sy, &l.yt[i], Side::Left, plot.x);
        if panels.len() > 1 {
            scene.text(
                Text::new(px + pw / 2.0, py - GAP, p.title.clone(), LABEL_SIZE)
                    .anchor(Anchor::Middle, VAlign::Bottom),
            );
        }
        let xl_y = plot.bottom() + TICK_LEN + GAP + l.xtick_h + LABEL_GAP;
        scene.text(
            Text::new(px + pw / 2.0, xl_y, KAPPA_LABEL, LABEL_SIZE)
                .anchor(Anchor::Middle, VAlign::Top),
        );
    }
    for r in 0..l.nrows {
        scene.text(
            Text::new(
                PAD,
                l.top + r as f32 * l.row_pitch + ph / 2.0,
                LAMBDA_LABEL,
                LABEL_SIZE,
            )
            .anchor(Anchor::Middle, VAlign::Top)
            .vertical(),
        );
    }
}

/// The colorbar: a 1 x 256 raster of the table (top = high), framed, its ticks and label.
fn draw_colorbar(scene: &mut Scene, l: &MapLayout, colorbar: &ColorBar) {
    let rect = Rect::new(
        l.colorbar_x.round(),
        l.top.round(),
        COLORBAR_W,
        l.colorbar_h,
    );
    let lut_px: Vec<u8> = colorbar.lut.iter().rev().flat_map(|c| *c).collect();
    scene.push(Item::Image {
        rect,
        raster: Raster {
            width: 1,
            height: LUT_SIZE as u32,
            rgba: Arc::new(lut_px),
        },
    });
    axes::frame(scene, rect);
    axes::draw(
        scene,
        &l.cscale.shifted(rect.y),
        &l.ct,
        Side::Right,
        rect.right(),
    );
    scene.text(
        Text::new(
            rect.right() + TICK_LEN + GAP + l.ctick_w + LABEL_GAP,
            rect.y + l.colorbar_h / 2.0,
            l.colorbar_label.clone(),
            LABEL_SIZE,
        )
        .anchor(Anchor::Middle, VAlign::Top)
        .vertical(),
    );
}

/// The legend's rows, each centred, below the kappa labels of the last row.
fn draw_legend(scene: &mut Scene, l: &MapLayout, entries: &[(LegendMark, String)]) {
    let row_h = l.row_h;
    let mut y = l.top + l.colorbar_h + l.xaxis_h + LABEL_GAP;
    for row in &l.legend_rows {
        let total: f32 =
            row.iter().map(|&(_, w)| w).sum::<f32>() + ENTRY_GAP * (row.len() as f32 - 1.0);
        let mut x = (l.width - total) / 2.0;
        for &(i, w) in row {
            let (mark, text) = &entries[i];
            let cy = y + row_h / 2.0 - GAP / 2.0;
            match mark {
                LegendMark::Ridge => {
                    scene.fill(Rect::new(x, cy - 7.0, SWATCH, 14.0), Rgba::rgb(90, 90, 90));
                    scene.line(vec![(x + 3.0, cy), (x + SWATCH - 3.0, cy)], RIDGE, 3.5);
                    scene.push(Item::Line {
                        points: vec![(x + 3.0, cy), (x + SWATCH - 3.0, cy)],
                        color: RIDGE_DASH,
                        width: 2.0,
                        dash: Some((7.0, 4.0)),
                        clip: None,
                    });
                }
                LegendMark::Contour => {
                    scene.fill(Rect::new(x, cy - 7.0, SWATCH, 14.0), Rgba::rgb(90, 90, 90));
                    scene.line(vec![(x + 3.0, cy), (x + SWATCH - 3.0, cy)], CONTOUR, 1.3);
                }
                LegendMark::Max => max_marker(scene, x + SWATCH / 2.0, cy),
            }
            scene.text(
                Text::new(x + SWATCH + GAP, cy, text.clone(), TICK_SIZE)
                    .anchor(Anchor::Start, VAlign::Middle),
            );
            x += w + ENTRY_GAP;
        }
        y += row_h;
    }
}

/// The legend's entries of a map figure: the ridge, the contour levels and the maximum, for
/// those the panels draw.
fn legend_entries(panels: &[MapPanel], legend: &MapLegend) -> Vec<(LegendMark, String)> {
    let mut entries: Vec<(LegendMark, String)> = Vec::new();
    if panels.iter().any(|p| !p.ridge.is_empty()) {
        entries.push((LegendMark::Ridge, legend.ridge.clone()));
    }
    if panels.iter().any(|p| !p.contours.is_empty()) {
        let levels: Vec<String> = panels[0]
            .contours
            .iter()
            .map(|(l, _)| format_number(*l, 3))
            .collect();
        entries.push((
            LegendMark::Contour,
            format!(
                "contours of {} at {}",
                legend.quantity_symbol,
                levels.join(", ")
            ),
        ));
    }
    if panels.len() == 1 {
        if let Some((k, l, v)) = panels[0].maximum {
            entries.push((
                LegendMark::Max,
                legend.marker.clone().unwrap_or_else(|| {
                    format!(
                        "maximum {} = {} at κ = {}, λ = {}",
                        legend.quantity_symbol,
                        format_number(v, 4),
                        format_number(k, 3),
                        format_number(l, 3)
                    )
                }),
            ));
        }
    } else if panels.iter().any(|p| p.maximum.is_some()) {
        entries.push((
            LegendMark::Max,
            legend
                .marker
                .clone()
                .unwrap_or_else(|| format!("maximum of {} in each panel", legend.quantity_symbol)),
        ));
    }
    entries
}

/// The contours (each long piece labelled with its level), the ridge and the maximum of one
/// panel over its plot rectangle.
fn draw_overlays(scene: &mut Scene, p: &MapPanel, plot: Rect, sx: &Scale, sy: &Scale) {
    let mut labels: Vec<Rect> = Vec::new();
    for (level, lines) in &p.contours {
        for line in lines {
            let pts: Vec<(f32, f32)> = line.iter().map(|&(k, l)| (sx.px(k), sy.px(l))).collect();
            // Every piece long enough to carry it gets the level's value at its middle.
            let len: f32 = pts
                .windows(2)
                .map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt())
                .sum();
            let mid = pts.get(pts.len() / 2).copied();
            scene.push(Item::Line {
                points: pts,
                color: CONTOUR,
                width: 1.3,
                dash: None,
                clip: Some(plot),
            });
            if let (true, Some((x, y))) = (len > 90.0, mid) {
                let r = contour_label(scene, x, y, &format_number(*level, 3), plot, &labels);
                labels.extend(r);
            }
        }
    }
    for line in &p.ridge {
        let pts: Vec<(f32, f32)> = line.iter().map(|&(k, l)| (sx.px(k), sy.px(l))).collect();
        scene.push(Item::Line {
            points: pts.clone(),
            color: RIDGE,
            width: 3.5,
            dash: None,
            clip: Some(plot),
        });
        scene.push(Item::Line {
            points: pts,
            color: RIDGE_DASH,
            width: 2.0,
            dash: Some((7.0, 4.0)),
            clip: Some(plot),
        });
    }
    if let Some((k, l, _)) = p.maximum {
        max_marker(scene, sx.px(k), sy.px(l));
    }
}

#[derive(Debug, Clone, Copy)]
enum LegendMark {
    Ridge,
    Contour,
    Max,
}

const SWATCH: f32 = 30.0;
const ENTRY_GAP: f32 = 24.0;

/// Legend entries in rows no wider than `max_w`: (entry index, entry width).
fn flow(entries: &[(LegendMark, String)], max_w: f32) -> Vec<Vec<(usize, f32)>> {
    let mut rows: Vec<Vec<(usize, f32)>> = Vec::new();
    let mut used = 0.0;
    for (i, (_, text)) in entries.iter().enumerate() {
        let w = SWATCH + GAP + Text::new(0.0, 0.0, text.clone(), TICK_SIZE).bounds().w;
        match rows.last_mut() {
            Some(row) if used + ENTRY_GAP + w <= max_w => {
                row.push((i, w));
                used += ENTRY_GAP + w;
            }
            _ => {
                rows.push(vec![(i, w)]);
                used = w;
            }
        }
    }
    rows
}

/// A white ring with a black outline and a black dot: visible on every colormap.
fn max_marker(scene: &mut Scene, x: f32, y: f32) {
    scene.push(Item::Circle {
        cx: x,
        cy: y,
        r: 6.5,
        fill: None,
        stroke: Some((Rgba::BLACK, 4.5)),
    });
    scene.push(Item::Circle {
        cx: x,
        cy: y,
        r: 6.5,
        fill: None,
        stroke: Some((Rgba::WHITE, 2.0)),
    });
    scene.push(Item::Circle {
        cx: x,
        cy: y,
        r: 1.8,
        fill: Some(Rgba::BLACK),
        stroke: None,
    });
}

/// The level's value on a translucent plate, kept inside the plot and off the labels already
/// placed (`taken`); returns where it went, or None when there was no room.
fn contour_label(
    scene: &mut Scene,
    x: f32,
    y: f32,
    text: &str,
    plot: Rect,
    taken: &[Rect],
) -> Option<Rect> {
    let t = Text::new(x, y, text, TICK_SIZE - 2.0).anchor(Anchor::Middle, VAlign::Middle);
    let b = t.bounds();
    let dx =
        (plot.x + 2.0 - (b.x - 3.0)).max(0.0) - ((b.right() + 3.0) - (plot.right() - 2.0)).max(0.0);
    let dy = (plot.y + 2.0 - (b.y - 2.0)).max(0.0)
        - ((b.bottom() + 2.0) - (plot.bottom() - 2.0)).max(0.0);
    let t = Text {
        x: x + dx,
        y: y + dy,
        ..t
    };
    let b = t.bounds();
    let plate = Rect::new(b.x - 3.0, b.y - 1.0, b.w + 6.0, b.h + 2.0);
    if taken.iter().any(|r| r.overlaps(&plate)) {
        return None;
    }
    scene.fill(plate, Rgba([255, 255, 255, 200]));
    scene.text(t);
    Some(plate)
}

/// Positions of a colour scale's ticks for tests: (value, y offset from the bar top).
pub fn colorbar_ticks(scale: ColorScale, ph: f32) -> Vec<(f64, f32)> {
    let s = Scale {
        lo: scale.lo as f64,
        hi: scale.hi as f64,
        log: scale.log,
        p0: ph,
        p1: 0.0,
    };
    axes::choose(&s, Side::Right)
        .into_iter()
        .map(|t| (t.value, s.px(t.value)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::colormap::Colormap;
    use crate::render::heatmap::heatmap;

    #[test]
    fn colouring_the_fitted_values_is_fitting_the_coloured_raster() {
        // A grid larger than the plot in both directions, with odd sizes and a NaN, distinct
        // values everywhere: both routes must give the same pixels.
        let (cols, rows, w, h) = (53usize, 37usize, 20u32, 11u32);
        let mut values: Vec<f32> = (0..cols * rows).map(|i| i as f32 / 1000.0).collect();
        values[7 * cols + 3] = f32::NAN;
        let lut = Colormap::Viridis.lut();
        let scale = ColorScale::fit(&values, false);
        let whole = Raster {
            width: cols as u32,
            height: rows as u32,
            rgba: Arc::new(heatmap(&values, cols, rows, &lut, scale)),
        };
        let want = fit_raster(&whole, w, h);
        let (v, c, r) = fit_values(&values, cols, rows, w, h).expect("the grid is larger");
        assert_eq!((c as u32, r as u32), (want.width, want.height));
        assert_eq!(heatmap(&v, c, r, &lut, scale), *want.rgba);
        // A grid that fits is left alone.
        assert!(fit_values(&values, cols, rows, 60, 40).is_none());
    }
}

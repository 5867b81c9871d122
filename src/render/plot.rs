//! Line plots: one or more series against a linear or log x axis, a legend on the right,
//! markers (optima) and labelled reference lines; with `Layers`, shaded bands, histogram bins
//! and vertical marks named in the legend.

use super::axes::{
    self, Scale, Side, GAP, LABEL_GAP, LABEL_SIZE, PAD, TICK_LEN, TICK_SIZE, TITLE_SIZE,
};
use super::scene::{Anchor, Item, Rect, Rgba, Scene, Text, VAlign};

/// Colours of the series, in order (Tableau 10).
pub fn series_color(i: usize) -> Rgba {
    let c = colorous::TABLEAU10[i % colorous::TABLEAU10.len()];
    Rgba::rgb(c.r, c.g, c.b)
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlotAxis {
    pub label: String,
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// A point to mark on the curve (its optimum).
    pub marker: Option<(f64, f64)>,
}

/// A horizontal (value on y) or vertical (value on x) reference line with a label.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    pub vertical: bool,
    pub value: f64,
    pub label: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    pub title: String,
    pub x: PlotAxis,
    pub y: PlotAxis,
    pub series: Vec<Series>,
    pub refs: Vec<RefLine>,
    /// What the markers show, for the legend ("optimum"); None: no legend entry.
    pub marker_label: Option<String>,
    /// Size of the plot area, pixels.
    pub width: u32,
    pub height: u32,
}

/// A range covering `values` with 4 % to spare on each side (a log range by factors);
/// `floor` keeps the low end at that value when all values are above it (0 for efficiencies).
pub fn auto_range(values: impl Iterator<Item = f64>, log: bool, floor: Option<f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let r = if hi > lo { (hi / lo).powf(0.04) } else { 2.0 };
        (lo / r, hi * r)
    } else {
        let d = if hi > lo {
            0.04 * (hi - lo)
        } else {
            0.5 * hi.abs().max(1.0)
        };
        let lo = match floor {
            Some(f) if lo >= f => f,
            _ => lo - d,
        };
        (lo, hi + d)
    }
}

/// A shaded band between two curves over `xs` (P10 to P90).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub label: String,
    pub xs: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub color: Rgba,
}

/// A histogram's bins, filled from 0: `edges` has one more entry than `heights`. Drawn as one
/// filled outline (no seams between neighbouring bins).
#[derive(Debug, Clone, PartialEq)]
pub struct Bins {
    /// Legend entry; None: none.
    pub label: Option<String>,
    pub edges: Vec<f64>,
    pub heights: Vec<f64>,
    pub color: Rgba,
}

/// A vertical line at `value` across the plot, named in the legend (a statistic).
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    pub label: String,
    pub value: f64,
    pub color: Rgba,
    pub dashed: bool,
}

/// Measured points drawn as dots, named in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Dots {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: Rgba,
}

/// What a plot draws besides its series and reference lines.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layers {
    pub bands: Vec<Band>,
    /// Drawn over the series.
    pub dots: Vec<Dots>,
    pub bins: Vec<Bins>,
    pub marks: Vec<Mark>,
    /// Colours of the series in order (empty: `series_color`).
    pub colors: Vec<Rgba>,
    /// Line widths of the series in order (missing: 2 px); a thin line for dense measured data.
    pub widths: Vec<f32>,
    /// The plot area starts at least this far from the left edge (to align stacked plots).
    pub min_left: f32,
}

/// What a legend entry shows.
#[derive(Debug, Clone, Copy)]
enum Swatch {
    Line(Rgba, bool, f32),
    Marker(Rgba),
    Dot(Rgba),
    Fill(Rgba),
}

const SWATCH: f32 = 28.0;

/// The scene of a line plot.
pub fn line_plot(p: &LinePlot) -> Scene {
    line_plot_with(p, &Layers::default())
}

/// Where `line_plot_with` puts the plot area's left edge.
pub fn plot_left(p: &LinePlot, layers: &Layers) -> f32 {
    let sy = Scale {
        lo: p.y.lo,
        hi: p.y.hi,
        log: p.y.log,
        p0: p.height as f32,
        p1: 0.0,
    };
    let yt = axes::choose(&sy, Side::Left);
    let ytick_w = axes::label_extent(&sy, &yt, Side::Left);
    let label_h = Text::new(0.0, 0.0, "κλη", LABEL_SIZE).bounds().h;
    (PAD + label_h + LABEL_GAP + ytick_w + TICK_LEN + GAP)
        .round()
        .max(layers.min_left.round())
}

/// The scene of a line plot with extra layers.
pub fn line_plot_with(p: &LinePlot, layers: &Layers) -> Scene {
    let color = |i: usize| layers.colors.get(i).copied().unwrap_or(series_color(i));
    let width_of = |i: usize| layers.widths.get(i).copied().unwrap_or(2.0);
    let (pw, ph) = (p.width as f32, p.height as f32);
    let sx = Scale {
        lo: p.x.lo,
        hi: p.x.hi,
        log: p.x.log,
        p0: 0.0,
        p1: pw,
    };
    let sy = Scale {
        lo: p.y.lo,
        hi: p.y.hi,
        log: p.y.log,
        p0: ph,
        p1: 0.0,
    };
    let xt = axes::choose(&sx, Side::Bottom);
    let yt = axes::choose(&sy, Side::Left);
    let ytick_w = axes::label_extent(&sy, &yt, Side::Left);
    let xtick_h = axes::label_extent(&sx, &xt, Side::Bottom);
    let label_h = Text::new(0.0, 0.0, "κλη", LABEL_SIZE).bounds().h;
    let title_h = Text::new(0.0, 0.0, p.title.clone(), TITLE_SIZE).bounds().h;

    let mut legend: Vec<(Swatch, String)> = p
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| (Swatch::Line(color(i), false, width_of(i)), s.label.clone()))
        .collect();
    for b in &layers.bands {
        legend.push((Swatch::Fill(b.color), b.label.clone()));
    }
    for d in &layers.dots {
        legend.push((Swatch::Dot(d.color), d.label.clone()));
    }
    for b in layers.bins.iter() {
        if let Some(l) = &b.label {
            legend.push((Swatch::Fill(b.color), l.clone()));
        }
    }
    if let Some(m) = &p.marker_label {
        if p.series.iter().any(|s| s.marker.is_some()) {
            legend.push((Swatch::Marker(Rgba::rgb(80, 80, 80)), m.clone()));
        }
    }
    for m in &layers.marks {
        legend.push((Swatch::Line(m.color, m.dashed, 2.0), m.label.clone()));
    }
    let legend_w = legend
        .iter()
        .map(|(_, t)| Text::new(0.0, 0.0, t.clone(), TICK_SIZE).bounds().w)
        .fold(0.0, f32::max)
        + SWATCH
        + GAP;
    let row_h = Text::new(0.0, 0.0, "Tη", TICK_SIZE).bounds().h + GAP + 2.0;

    let left = (PAD + label_h + LABEL_GAP + ytick_w + TICK_LEN + GAP)
        .round()
        .max(layers.min_left.round());
    let top = (PAD + title_h + LABEL_GAP).round();
    let right = if legend.is_empty() {
        PAD
    } else {
        2.0 * PAD + legend_w + PAD
    };
    let width = (left + pw + right).ceil();
    let plot_bottom = top + ph;
    let height = (plot_bottom + TICK_LEN + GAP + xtick_h + LABEL_GAP + label_h + PAD)
        .ceil()
        .max(top + row_h * legend.len() as f32 + PAD);
    let mut scene = Scene::new(width as u32, height as u32);
    let plot = Rect::new(left, top, pw, ph);
    let (sx, sy) = (sx.shifted(left), sy.shifted(top));

    scene.text(
        Text::new(width / 2.0, PAD, p.title.clone(), TITLE_SIZE)
            .anchor(Anchor::Middle, VAlign::Top),
    );
    // Light grid at the labelled ticks.
    let grid = Rgba::rgb(228, 228, 228);
    for t in xt.iter().filter(|t| t.label.is_some()) {
        let x = sx.px(t.value);
        scene.line(vec![(x, plot.y), (x, plot.bottom())], grid, 1.0);
    }
    for t in yt.iter().filter(|t| t.label.is_some()) {
        let y = sy.px(t.value);
        scene.line(vec![(plot.x, y), (plot.right(), y)], grid, 1.0);
    }
    for b in &layers.bins {
        // The outline of the bins: up and across each bin, back along the base.
        let base = sy.px(if p.y.log { p.y.lo } else { 0.0 });
        let mut pts = Vec::with_capacity(2 * b.heights.len() + 2);
        for (i, &h) in b.heights.iter().enumerate() {
            let (x0, x1) = (sx.px(b.edges[i]), sx.px(b.edges[i + 1]));
            let y = if h.is_finite() { sy.px(h) } else { base };
            if i == 0 {
                pts.push((x0, base));
            }
            pts.push((x0, y));
            pts.push((x1, y));
        }
        if let Some(&(x, _)) = pts.last() {
            pts.push((x, base));
        }
        scene.push(Item::Polygon {
            points: pts.clone(),
            fill: b.color,
            clip: Some(plot),
        });
        scene.push(Item::Line {
            points: pts,
            color: darker(b.color),
            width: 1.0,
            dash: None,
            clip: Some(plot),
        });
    }
    for b in &layers.bands {
        let mut pts: Vec<(f32, f32)> = Vec::new();
        let ok = |x: f64, y: f64| x.is_finite() && y.is_finite() && (!p.y.log || y > 0.0);
        for (i, &x) in b.xs.iter().enumerate() {
            if ok(x, b.hi[i]) && ok(x, b.lo[i]) {
                pts.push((sx.px(x), sy.px(b.hi[i])));
            }
        }
        for (i, &x) in b.xs.iter().enumerate().rev() {
            if ok(x, b.hi[i]) && ok(x, b.lo[i]) {
                pts.push((sx.px(x), sy.px(b.lo[i])));
            }
        }
        scene.push(Item::Polygon {
            points: pts,
            fill: b.color,
            clip: Some(plot),
        });
    }
    for m in &layers.marks {
        let x = sx.px(m.value);
        scene.push(Item::Line {
            points: vec![(x, plot.y), (x, plot.bottom())],
            color: m.color,
            width: 1.6,
            dash: m.dashed.then_some((6.0, 4.0)),
            clip: Some(plot),
        });
    }
    for r in &p.refs {
        // Vertical lines are labelled at the foot, horizontal ones above the line (below it
        // when the line runs close to the top).
        let (pts, at) = if r.vertical {
            let x = sx.px(r.value);
            (
                vec![(x, plot.y), (x, plot.bottom())],
                (x + GAP, plot.bottom() - GAP),
            )
        } else {
            let y = sy.px(r.value);
            (
                vec![(plot.x, y), (plot.right(), y)],
                (plot.x + GAP, y - GAP),
            )
        };
        let near_top = !r.vertical && at.1 - 24.0 < plot.y;
        scene.push(Item::Line {
            points: pts,
            color: Rgba::rgb(90, 90, 90),
            width: 1.2,
            dash: Some((5.0, 4.0)),
            clip: Some(plot),
        });
        let t = if near_top {
            Text::new(at.0, at.1 + 2.0 * GAP, r.label.clone(), TICK_SIZE)
                .anchor(Anchor::Start, VAlign::Top)
        } else {
            Text::new(at.0, at.1, r.label.clone(), TICK_SIZE).anchor(Anchor::Start, VAlign::Bottom)
        };
        // Keep the label inside the plot (a label near the right edge goes on the left).
        let b = t.bounds();
        let t = if b.right() > plot.right() - GAP {
            Text {
                x: t.x - b.w - 2.0 * GAP,
                ..t
            }
        } else {
            t
        };
        scene.text(t.color(Rgba::rgb(60, 60, 60)));
    }
    for (i, s) in p.series.iter().enumerate() {
        let pts: Vec<(f32, f32)> = s
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && (!p.y.log || *y > 0.0))
            .map(|&(x, y)| (sx.px(x), sy.px(y)))
            .collect();
        scene.push(Item::Line {
            points: pts,
            color: color(i),
            width: width_of(i),
            dash: None,
            clip: Some(plot),
        });
    }
    for d in &layers.dots {
        let inside = |x: f64, y: f64| {
            x.is_finite() && y.is_finite() && (!p.y.log || y > 0.0) && (!p.x.log || x > 0.0)
        };
        for &(x, y) in d.points.iter().filter(|(x, y)| inside(*x, *y)) {
            dot(&mut scene, sx.px(x), sy.px(y), d.color);
        }
    }
    for (i, s) in p.series.iter().enumerate() {
        if let Some((x, y)) = s.marker {
            marker(&mut scene, sx.px(x), sy.px(y), color(i));
        }
    }
    axes::frame(&mut scene, plot);
    axes::draw(&mut scene, &sx, &xt, Side::Bottom, plot.bottom());
    axes::draw(&mut scene, &sy, &yt, Side::Left, plot.x);
    scene.text(
        Text::new(
            plot.x + pw / 2.0,
            plot.bottom() + TICK_LEN + GAP + xtick_h + LABEL_GAP,
            p.x.label.clone(),
            LABEL_SIZE,
        )
        .anchor(Anchor::Middle, VAlign::Top),
    );
    scene.text(
        Text::new(PAD, plot.y + ph / 2.0, p.y.label.clone(), LABEL_SIZE)
            .anchor(Anchor::Middle, VAlign::Top)
            .vertical(),
    );
    let lx = plot.right() + 2.0 * PAD;
    for (row, (swatch, text)) in legend.iter().enumerate() {
        let cy = plot.y + row_h * (row as f32 + 0.5);
        match *swatch {
            Swatch::Line(c, dashed, w) => scene.push(Item::Line {
                points: vec![(lx, cy), (lx + SWATCH, cy)],
                color: c,
                width: w.max(1.5),
                dash: dashed.then_some((6.0, 4.0)),
                clip: None,
            }),
            Swatch::Marker(c) => marker(&mut scene, lx + SWATCH / 2.0, cy, c),
            Swatch::Dot(c) => dot(&mut scene, lx + SWATCH / 2.0, cy, c),
            Swatch::Fill(c) => {
                let r = Rect::new(lx, cy - 6.0, SWATCH, 12.0);
                scene.fill(r, c);
                scene.push(Item::Rect {
                    rect: r,
                    fill: None,
                    stroke: Some((darker(c), 1.0)),
                });
            }
        }
        scene.text(
            Text::new(lx + SWATCH + GAP, cy, text.clone(), TICK_SIZE)
                .anchor(Anchor::Start, VAlign::Middle),
        );
    }
    scene
}

/// An opaque, darker shade of `c` (outlines of fills).
pub fn darker(c: Rgba) -> Rgba {
    let d = |v: u8| (v as f32 * 0.6) as u8;
    Rgba::rgb(d(c.0[0]), d(c.0[1]), d(c.0[2]))
}

/// A small filled circle with a dark rim (a measured point).
fn dot(scene: &mut Scene, x: f32, y: f32, c: Rgba) {
    scene.push(Item::Circle {
        cx: x,
        cy: y,
        r: 3.2,
        fill: Some(c),
        stroke: Some((darker(c), 1.0)),
    });
}

/// A filled circle in the series colour with a white rim.
fn marker(scene: &mut Scene, x: f32, y: f32, c: Rgba) {
    scene.push(Item::Circle {
        cx: x,
        cy: y,
        r: 5.0,
        fill: Some(c),
        stroke: Some((Rgba::WHITE, 1.5)),
    });
}

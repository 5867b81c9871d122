//! Bar charts over categories: groups of bars side by side in each category, optional
//! interval whiskers, category names under the axis (turned a quarter when they do not fit
//! side by side), a legend on the right.

use super::axes::{
    self, Scale, Side, FRAME, GAP, LABEL_GAP, LABEL_SIZE, PAD, TICK_LEN, TICK_SIZE, TITLE_SIZE,
};
use super::plot::{darker, PlotAxis};
use super::scene::{Anchor, Item, Rect, Rgba, Scene, Text, VAlign};

/// One kind of bar: a value per category and optionally an interval [lo, hi] per category.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    pub label: String,
    pub values: Vec<f64>,
    pub intervals: Option<Vec<[f64; 2]>>,
    pub color: Rgba,
}

#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    pub title: String,
    /// Name of the category axis (under the category names).
    pub x_label: String,
    pub categories: Vec<String>,
    pub groups: Vec<BarGroup>,
    /// The value axis (its label and range; `log` is ignored: bars start at 0).
    pub y: PlotAxis,
    /// Legend entry of the whiskers; None: none.
    pub interval_label: Option<String>,
    /// Size of the plot area, pixels.
    pub width: u32,
    pub height: u32,
}

const SWATCH: f32 = 28.0;
const WHISKER: Rgba = Rgba::rgb(30, 30, 30);

/// Whether the category names fit side by side in cells of `cell` pixels.
fn names_fit(names: &[String], cell: f32) -> bool {
    names
        .iter()
        .all(|n| Text::new(0.0, 0.0, n.clone(), TICK_SIZE).bounds().w + 2.0 * GAP <= cell)
}

/// The scene of a bar chart.
pub fn bar_chart(c: &BarChart) -> Scene {
    let (pw, ph) = (c.width as f32, c.height as f32);
    let n = c.categories.len().max(1);
    let cell = pw / n as f32;
    let sy = Scale {
        lo: c.y.lo,
        hi: c.y.hi,
        log: false,
        p0: ph,
        p1: 0.0,
    };
    let yt = axes::choose(&sy, Side::Left);
    let ytick_w = axes::label_extent(&sy, &yt, Side::Left);
    let flat = names_fit(&c.categories, cell);
    let names: Vec<Text> = c
        .categories
        .iter()
        .map(|s| {
            let t = Text::new(0.0, 0.0, s.clone(), TICK_SIZE);
            if flat {
                t.anchor(Anchor::Middle, VAlign::Top)
            } else {
                t.anchor(Anchor::End, VAlign::Middle).vertical()
            }
        })
        .collect();
    let names_h = names.iter().map(|t| t.bounds().h).fold(0.0, f32::max);
    let label_h = Text::new(0.0, 0.0, "κλη", LABEL_SIZE).bounds().h;
    let title_h = Text::new(0.0, 0.0, c.title.clone(), TITLE_SIZE).bounds().h;

    let mut legend: Vec<(Option<Rgba>, String)> = c
        .groups
        .iter()
        .map(|g| (Some(g.color), g.label.clone()))
        .collect();
    if let Some(l) = &c.interval_label {
        if c.groups.iter().any(|g| g.intervals.is_some()) {
            legend.push((None, l.clone()));
        }
    }
    let legend_w = legend
        .iter()
        .map(|(_, t)| Text::new(0.0, 0.0, t.clone(), TICK_SIZE).bounds().w)
        .fold(0.0, f32::max)
        + SWATCH
        + GAP;
    let row_h = Text::new(0.0, 0.0, "Tη", TICK_SIZE).bounds().h + GAP + 2.0;

    let left = (PAD + label_h + LABEL_GAP + ytick_w + TICK_LEN + GAP).round();
    let top = (PAD + title_h + LABEL_GAP).round();
    let right = if legend.is_empty() {
        PAD
    } else {
        3.0 * PAD + legend_w
    };
    let width = (left + pw + right).ceil();
    let names_y = top + ph + TICK_LEN + GAP;
    let height = (names_y + names_h + LABEL_GAP + label_h + PAD)
        .ceil()
        .max(top + row_h * legend.len() as f32 + PAD);
    let title_w = Text::new(0.0, 0.0, c.title.clone(), TITLE_SIZE).bounds().w;
    let width = width.max((title_w + 2.0 * PAD).ceil());
    let mut scene = Scene::new(width as u32, height as u32);
    let plot = Rect::new(left, top, pw, ph);
    let sy = sy.shifted(top);

    scene.text(
        Text::new(width / 2.0, PAD, c.title.clone(), TITLE_SIZE)
            .anchor(Anchor::Middle, VAlign::Top),
    );
    let grid = Rgba::rgb(228, 228, 228);
    for t in yt.iter().filter(|t| t.label.is_some()) {
        let y = sy.px(t.value);
        scene.line(vec![(plot.x, y), (plot.right(), y)], grid, 1.0);
    }
    if c.y.lo < 0.0 && c.y.hi > 0.0 {
        let y = sy.px(0.0);
        scene.line(vec![(plot.x, y), (plot.right(), y)], FRAME, 1.0);
    }
    // Bars: the groups share 70 % of each cell, 2 px apart.
    let ng = c.groups.len().max(1) as f32;
    let bw = (0.7 * cell - 2.0 * (ng - 1.0)) / ng;
    let base = sy.px(0.0_f64.clamp(c.y.lo, c.y.hi));
    for (k, _) in c.categories.iter().enumerate() {
        let cx = left + (k as f32 + 0.5) * cell;
        for (g, group) in c.groups.iter().enumerate() {
            let x0 = cx - 0.35 * cell + g as f32 * (bw + 2.0);
            let bar_cx = x0 + bw / 2.0;
            if let Some(&v) = group.values.get(k).filter(|v| v.is_finite()) {
                let y = sy.px(v.clamp(c.y.lo, c.y.hi));
                let r = Rect::new(x0, y.min(base), bw, (y - base).abs());
                scene.fill(r, group.color);
                scene.push(Item::Rect {
                    rect: r,
                    fill: None,
                    stroke: Some((darker(group.color), 1.0)),
                });
            }
            if let Some([lo, hi]) = group.intervals.as_ref().and_then(|i| i.get(k)) {
                if lo.is_finite() && hi.is_finite() {
                    whisker(&mut scene, bar_cx, sy.px(*lo), sy.px(*hi), plot);
                }
            }
        }
        scene.line(
            vec![(cx, plot.bottom()), (cx, plot.bottom() + TICK_LEN)],
            FRAME,
            1.0,
        );
        let t = &names[k];
        scene.text(Text {
            x: cx,
            y: names_y,
            ..t.clone()
        });
    }
    axes::frame(&mut scene, plot);
    axes::draw(&mut scene, &sy, &yt, Side::Left, plot.x);
    scene.text(
        Text::new(
            plot.x + pw / 2.0,
            names_y + names_h + LABEL_GAP,
            c.x_label.clone(),
            LABEL_SIZE,
        )
        .anchor(Anchor::Middle, VAlign::Top),
    );
    scene.text(
        Text::new(PAD, plot.y + ph / 2.0, c.y.label.clone(), LABEL_SIZE)
            .anchor(Anchor::Middle, VAlign::Top)
            .vertical(),
    );
    let lx = plot.right() + 2.0 * PAD;
    for (row, (fill, text)) in legend.iter().enumerate() {
        let cy = plot.y + row_h * (row as f32 + 0.5);
        match fill {
            Some(col) => {
                let r = Rect::new(lx, cy - 6.0, SWATCH, 12.0);
                scene.fill(r, *col);
                scene.push(Item::Rect {
                    rect: r,
                    fill: None,
                    stroke: Some((darker(*col), 1.0)),
                });
            }
            None => whisker(
                &mut scene,
                lx + SWATCH / 2.0,
                cy + 7.0,
                cy - 7.0,
                Rect::new(lx, cy - 10.0, SWATCH, 20.0),
            ),
        }
        scene.text(
            Text::new(lx + SWATCH + GAP, cy, text.clone(), TICK_SIZE)
                .anchor(Anchor::Start, VAlign::Middle),
        );
    }
    scene
}

/// An interval: a vertical line from y0 to y1 with caps, clipped to `clip`.
fn whisker(scene: &mut Scene, x: f32, y0: f32, y1: f32, clip: Rect) {
    for pts in [
        vec![(x, y0), (x, y1)],
        vec![(x - 5.0, y0), (x + 5.0, y0)],
        vec![(x - 5.0, y1), (x + 5.0, y1)],
    ] {
        scene.push(Item::Line {
            points: pts,
            color: WHISKER,
            width: 1.5,
            dash: None,
            clip: Some(clip),
        });
    }
}

//! Axes shared by maps and line plots: the data-to-pixel scale, tick choice without
//! overlapping labels, and drawing ticks, labels and frames into a Scene.

use super::scene::{Anchor, Rect, Rgba, Scene, Text, VAlign};
use super::ticks::{self, Tick};

/// Font sizes (ab_glyph pixel scale) and lengths of a figure, in pixels.
pub const TITLE_SIZE: f32 = 19.0;
pub const LABEL_SIZE: f32 = 16.0;
pub const TICK_SIZE: f32 = 14.0;
pub const TICK_LEN: f32 = 6.0;
pub const MINOR_LEN: f32 = 3.5;
/// Space between a tick and its label, and between labels of one axis.
pub const GAP: f32 = 5.0;
pub const LABEL_GAP: f32 = 10.0;
pub const PAD: f32 = 14.0;
pub const FRAME: Rgba = Rgba::rgb(40, 40, 40);

/// Maps data to pixels along one direction: affine in the value, or in its logarithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Data at p0 and p1.
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
    pub p0: f32,
    pub p1: f32,
}

impl Scale {
    /// Fraction of the way from lo to hi (0.5 for an empty range).
    pub fn frac(&self, v: f64) -> f64 {
        let (a, b, x) = if self.log {
            (self.lo.ln(), self.hi.ln(), v.ln())
        } else {
            (self.lo, self.hi, v)
        };
        if b != a {
            (x - a) / (b - a)
        } else {
            0.5
        }
    }
    pub fn px(&self, v: f64) -> f32 {
        self.p0 + (self.p1 - self.p0) * self.frac(v) as f32
    }
    pub fn contains(&self, v: f64) -> bool {
        let f = self.frac(v);
        (-1e-9..=1.0 + 1e-9).contains(&f)
    }
    pub fn shifted(&self, d: f32) -> Scale {
        Scale {
            p0: self.p0 + d,
            p1: self.p1 + d,
            ..*self
        }
    }
}

/// Which side of the plot an axis is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Bottom,
    Left,
    Right,
}

/// The label of tick `t` on `side` of an axis line at `at` (y for Bottom, x for Left/Right).
fn tick_text(s: &Scale, t: &Tick, side: Side, at: f32) -> Option<Text> {
    let label = t.label.as_ref()?;
    let p = s.px(t.value);
    let d = TICK_LEN + GAP;
    Some(match side {
        Side::Bottom => {
            Text::new(p, at + d, label.clone(), TICK_SIZE).anchor(Anchor::Middle, VAlign::Top)
        }
        Side::Left => {
            Text::new(at - d, p, label.clone(), TICK_SIZE).anchor(Anchor::End, VAlign::Middle)
        }
        Side::Right => {
            Text::new(at + d, p, label.clone(), TICK_SIZE).anchor(Anchor::Start, VAlign::Middle)
        }
    })
}

/// Whether labels leave at least `GAP` between neighbours along the axis.
fn labels_fit(texts: &[Text], side: Side) -> bool {
    let mut boxes: Vec<Rect> = texts.iter().map(|t| t.bounds()).collect();
    if side == Side::Bottom {
        boxes.sort_by(|a, b| a.x.total_cmp(&b.x));
        boxes.windows(2).all(|w| w[0].right() + 2.0 * GAP <= w[1].x)
    } else {
        boxes.sort_by(|a, b| a.y.total_cmp(&b.y));
        boxes.windows(2).all(|w| w[0].bottom() + GAP <= w[1].y)
    }
}

/// The ticks of `s` whose labels do not overlap: decades labelled every 1, 2, 3, 4, 5, 10
/// decades on log scales, 1-2-5 steps from dense to sparse on linear ones.
pub fn choose(s: &Scale, side: Side) -> Vec<Tick> {
    let len = (s.p1 - s.p0).abs();
    let (lo, hi) = if s.lo <= s.hi {
        (s.lo, s.hi)
    } else {
        (s.hi, s.lo)
    };
    let candidates: Vec<Vec<Tick>> = if s.log {
        [1, 2, 3, 4, 5, 10, 20]
            .into_iter()
            .map(|k| ticks::log(lo, hi, k, (len / 40.0) as f64))
            .collect()
    } else {
        let most = ((len / 45.0) as usize).clamp(2, 12);
        (1..=most).rev().map(|n| ticks::linear(lo, hi, n)).collect()
    };
    let inside = |v: &Vec<Tick>| -> Vec<Tick> {
        v.iter().filter(|t| s.contains(t.value)).cloned().collect()
    };
    let last = inside(candidates.last().expect("candidates"));
    for c in &candidates {
        let c = inside(c);
        let texts: Vec<Text> = c
            .iter()
            .filter_map(|t| tick_text(s, t, side, 0.0))
            .collect();
        if !texts.is_empty() && labels_fit(&texts, side) {
            return c;
        }
    }
    last
}

/// The extent of the tick labels away from the axis line (height for Bottom, width else).
pub fn label_extent(s: &Scale, ticks: &[Tick], side: Side) -> f32 {
    ticks
        .iter()
        .filter_map(|t| tick_text(s, t, side, 0.0))
        .map(|t| {
            let b = t.bounds();
            if side == Side::Bottom {
                b.h
            } else {
                b.w
            }
        })
        .fold(0.0, f32::max)
}

/// Draws ticks (outwards) and their labels for an axis line at `at`.
pub fn draw(scene: &mut Scene, s: &Scale, ticks: &[Tick], side: Side, at: f32) {
    for t in ticks {
        let p = s.px(t.value);
        let len = if t.label.is_some() || !s.log {
            TICK_LEN
        } else {
            MINOR_LEN
        };
        let pts = match side {
            Side::Bottom => vec![(p, at), (p, at + len)],
            Side::Left => vec![(at, p), (at - len, p)],
            Side::Right => vec![(at, p), (at + len, p)],
        };
        scene.line(pts, FRAME, 1.0);
        if let Some(text) = tick_text(s, t, side, at) {
            scene.text(text);
        }
    }
}

/// A frame around `r`.
pub fn frame(scene: &mut Scene, r: Rect) {
    scene.push(super::scene::Item::Rect {
        rect: r,
        fill: None,
        stroke: Some((FRAME, 1.0)),
    });
}

/// Height of a line of text of `size` (for layout: capitals to descenders).
pub fn line_height(size: f32) -> f32 {
    let f = super::text::typeface();
    (f.cap + f.desc) * size + 0.25 * size
}

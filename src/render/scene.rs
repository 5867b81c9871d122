//! A figure as a list of drawing items in pixel coordinates (origin top left, y down), drawn
//! the same way to a PNG raster (render::raster) and to SVG (render::svg).

use std::sync::Arc;

/// sRGB colour with alpha, 0..255.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgba(pub [u8; 4]);

impl Rgba {
    pub const BLACK: Rgba = Rgba([0, 0, 0, 255]);
    pub const WHITE: Rgba = Rgba([255, 255, 255, 255]);
    pub const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
        Rgba([r, g, b, 255])
    }
    pub const fn with_alpha(self, a: u8) -> Rgba {
        Rgba([self.0[0], self.0[1], self.0[2], a])
    }
}

/// An axis-aligned rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

impl Rect {
    pub fn new(x: f32, y: f32, w: f32, h: f32) -> Rect {
        Rect { x, y, w, h }
    }
    pub fn right(&self) -> f32 {
        self.x + self.w
    }
    pub fn bottom(&self) -> f32 {
        self.y + self.h
    }
    /// Whether two rectangles overlap (touching edges do not).
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x < o.right() && o.x < self.right() && self.y < o.bottom() && o.y < self.bottom()
    }
    pub fn contains(&self, o: &Rect) -> bool {
        o.x >= self.x && o.y >= self.y && o.right() <= self.right() && o.bottom() <= self.bottom()
    }
}

/// Horizontal placement of a text relative to its anchor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

/// Vertical placement of a text relative to its anchor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VAlign {
    /// The anchor is on the baseline.
    Baseline,
    /// The anchor is at half the capital height.
    Middle,
    /// The anchor is at the top of the text (capitals and raised runs).
    Top,
    /// The anchor is at the bottom of the text (descenders).
    Bottom,
}

/// A line of text (markup of render::text).
#[derive(Debug, Clone, PartialEq)]
pub struct Text {
    pub x: f32,
    pub y: f32,
    pub text: String,
    pub size: f32,
    pub anchor: Anchor,
    pub valign: VAlign,
    /// Rotated a quarter turn anticlockwise (reads bottom to top).
    pub vertical: bool,
    pub color: Rgba,
}

impl Text {
    pub fn new(x: f32, y: f32, text: impl Into<String>, size: f32) -> Text {
        Text {
            x,
            y,
            text: text.into(),
            size,
            anchor: Anchor::Start,
            valign: VAlign::Baseline,
            vertical: false,
            color: Rgba::BLACK,
        }
    }
    pub fn anchor(mut self, a: Anchor, v: VAlign) -> Text {
        self.anchor = a;
        self.valign = v;
        self
    }
    pub fn vertical(mut self) -> Text {
        self.vertical = true;
        self
    }
    pub fn color(mut self, c: Rgba) -> Text {
        self.color = c;
        self
    }

    /// The layout and where its baseline starts, in the text's own frame (u along the reading
    /// direction, v down across it), relative to the anchor.
    pub fn place(&self) -> (super::text::Layout, f32, f32) {
        let face = super::text::typeface();
        let l = face.layout(&self.text, self.size);
        let u = match self.anchor {
            Anchor::Start => 0.0,
            Anchor::Middle => -l.width / 2.0,
            Anchor::End => -l.width,
        };
        let v = match self.valign {
            VAlign::Baseline => 0.0,
            VAlign::Middle => face.cap * self.size / 2.0,
            VAlign::Top => l.above,
            VAlign::Bottom => -l.below,
        };
        (l, u, v)
    }

    /// Maps a point of the text's frame (relative to the anchor) to the figure.
    pub fn to_figure(&self, u: f32, v: f32) -> (f32, f32) {
        if self.vertical {
            (self.x + v, self.y - u)
        } else {
            (self.x + u, self.y + v)
        }
    }

    /// The box the text occupies in the figure (from the font's metrics, not the ink).
    pub fn bounds(&self) -> Rect {
        let (l, u, v) = self.place();
        let (u0, u1) = (u, u + l.width);
        let (v0, v1) = (v - l.above, v + l.below);
        let (a, b) = (self.to_figure(u0, v0), self.to_figure(u1, v1));
        Rect::new(
            a.0.min(b.0),
            a.1.min(b.1),
            (a.0 - b.0).abs(),
            (a.1 - b.1).abs(),
        )
    }
}

/// An RGBA8 raster (row-major, top row first), shared without copying.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    pub width: u32,
    pub height: u32,
    pub rgba: Arc<Vec<u8>>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    Rect {
        rect: Rect,
        fill: Option<Rgba>,
        stroke: Option<(Rgba, f32)>,
    },
    /// A polyline, optionally dashed (dash, gap) and clipped to a rectangle.
    Line {
        points: Vec<(f32, f32)>,
        color: Rgba,
        width: f32,
        dash: Option<(f32, f32)>,
        clip: Option<Rect>,
    },
    Circle {
        cx: f32,
        cy: f32,
        r: f32,
        fill: Option<Rgba>,
        stroke: Option<(Rgba, f32)>,
    },
    Text(Text),
    /// A raster stretched over `rect` (integer pixel edges), nearest-neighbour.
    Image {
        rect: Rect,
        raster: Raster,
    },
    /// A closed polygon filled by the even-odd rule, optionally clipped to a rectangle.
    Polygon {
        points: Vec<(f32, f32)>,
        fill: Rgba,
        clip: Option<Rect>,
    },
}

impl Item {
    /// The item moved by (dx, dy).
    pub fn translated(&self, dx: f32, dy: f32) -> Item {
        let mv = |r: &Rect| Rect::new(r.x + dx, r.y + dy, r.w, r.h);
        let pts = |p: &[(f32, f32)]| p.iter().map(|&(x, y)| (x + dx, y + dy)).collect();
        match self {
            Item::Rect { rect, fill, stroke } => Item::Rect {
                rect: mv(rect),
                fill: *fill,
                stroke: *stroke,
            },
            Item::Line {
                points,
                color,
                width,
                dash,
                clip,
            } => Item::Line {
                points: pts(points),
                color: *color,
                width: *width,
                dash: *dash,
                clip: clip.as_ref().map(mv),
            },
            Item::Circle {
                cx,
                cy,
                r,
                fill,
                stroke,
            } => Item::Circle {
                cx: cx + dx,
                cy: cy + dy,
                r: *r,
                fill: *fill,
                stroke: *stroke,
            },
            Item::Text(t) => Item::Text(Text {
                x: t.x + dx,
                y: t.y + dy,
                ..t.clone()
            }),
            Item::Image { rect, raster } => Item::Image {
                rect: mv(rect),
                raster: raster.clone(),
            },
            Item::Polygon { points, fill, clip } => Item::Polygon {
                points: pts(points),
                fill: *fill,
                clip: clip.as_ref().map(mv),
            },
        }
    }
}

/// A figure: size in pixels, white background, items drawn in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub width: u32,
    pub height: u32,
    pub items: Vec<Item>,
}

impl Scene {
    pub fn new(width: u32, height: u32) -> Scene {
        Scene {
            width,
            height,
            items: Vec::new(),
        }
    }
    pub fn push(&mut self, item: Item) {
        self.items.push(item);
    }
    pub fn text(&mut self, t: Text) {
        self.items.push(Item::Text(t));
    }
    pub fn line(&mut self, points: Vec<(f32, f32)>, color: Rgba, width: f32) {
        self.items.push(Item::Line {
            points,
            color,
            width,
            dash: None,
            clip: None,
        });
    }
    pub fn fill(&mut self, rect: Rect, color: Rgba) {
        self.items.push(Item::Rect {
            rect,
            fill: Some(color),
            stroke: None,
        });
    }
    /// Figures one above the other, left edges aligned, as wide as the widest.
    pub fn stack(scenes: &[Scene]) -> Scene {
        let width = scenes.iter().map(|s| s.width).max().unwrap_or(0);
        let mut out = Scene::new(width, scenes.iter().map(|s| s.height).sum());
        let mut y = 0.0;
        for s in scenes {
            out.items
                .extend(s.items.iter().map(|i| i.translated(0.0, y)));
            y += s.height as f32;
        }
        out
    }
    /// The texts of the figure (for layout checks and tests).
    pub fn texts(&self) -> impl Iterator<Item = &Text> {
        self.items.iter().filter_map(|i| match i {
            Item::Text(t) => Some(t),
            _ => None,
        })
    }
}

//! A small raster plotter for line, band and bar charts: axes with numeric tick labels (a
//! built-in 3x5 digit font), lines, shaded bands, bars with whiskers and markers. Kept in this
//! one module so that a fuller figure toolkit can replace it behind `render`.

/// RGBA colour.
pub type Rgba = [u8; 4];

pub const BLUE: Rgba = [31, 119, 180, 255];
pub const ORANGE: Rgba = [255, 127, 14, 255];
pub const RED: Rgba = [214, 39, 40, 255];
pub const GREY: Rgba = [150, 150, 150, 255];
pub const LIGHT_BLUE: Rgba = [174, 199, 232, 255];
const BLACK: Rgba = [0, 0, 0, 255];
const GRID: Rgba = [232, 232, 232, 255];

/// Something drawn in a panel, in data coordinates.
#[derive(Debug, Clone)]
pub enum Item {
    Line {
        xs: Vec<f64>,
        ys: Vec<f64>,
        color: Rgba,
        width: u32,
    },
    /// The area between `lo` and `hi` over `xs`.
    Band {
        xs: Vec<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
        color: Rgba,
    },
    /// Bars from 0 to `height` over [left, right].
    Bars {
        left: Vec<f64>,
        right: Vec<f64>,
        height: Vec<f64>,
        color: Rgba,
    },
    /// Vertical whiskers from lo to hi at x.
    Whiskers {
        x: Vec<f64>,
        lo: Vec<f64>,
        hi: Vec<f64>,
        color: Rgba,
    },
    VLine {
        x: f64,
        color: Rgba,
    },
    Dot {
        x: f64,
        y: f64,
        color: Rgba,
    },
}

/// One chart: its ranges and items.
#[derive(Debug, Clone)]
pub struct Panel {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub log_x: bool,
    pub items: Vec<Item>,
}

impl Panel {
    pub fn new(x: (f64, f64), y: (f64, f64), log_x: bool) -> Panel {
        let y = if y.1 > y.0 { y } else { (y.0 - 0.5, y.0 + 0.5) };
        let x = if x.1 > x.0 {
            x
        } else {
            (x.0 * 0.9 - 0.5, x.0 * 1.1 + 0.5)
        };
        Panel {
            x,
            y,
            log_x: log_x && x.0 > 0.0,
            items: Vec::new(),
        }
    }

    pub fn with(mut self, item: Item) -> Panel {
        self.items.push(item);
        self
    }
}

struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn set(&mut self, x: i64, y: i64, c: Rgba) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 4;
            self.px[i..i + 4].copy_from_slice(&c);
        }
    }
    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgba) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.set(x, y, c);
            }
        }
    }
    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: Rgba, width: u32) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).clamp(1, 100_000);
        let r = width as i64 / 2;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (
                (x0 + t * (x1 - x0)).round() as i64,
                (y0 + t * (y1 - y0)).round() as i64,
            );
            self.rect(
                x - r,
                y - r,
                x + r - 1 + width as i64 % 2,
                y + r - 1 + width as i64 % 2,
                c,
            );
        }
    }
    /// Text in the 3x5 font at scale `s`, anchored at its top-left.
    fn text(&mut self, x: i64, y: i64, s: &str, scale: i64) {
        for (k, ch) in s.chars().enumerate() {
            let rows = glyph(ch);
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        let (gx, gy) = (x + (k as i64 * 4 + col) * scale, y + r as i64 * scale);
                        self.rect(gx, gy, gx + scale - 1, gy + scale - 1, BLACK);
                    }
                }
            }
        }
    }
}

/// 3x5 glyphs (rows top to bottom, bit 2 = left column) for tick labels.
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        'e' => [0, 7, 7, 4, 7],
        _ => [0; 5],
    }
}

/// A short label for a tick value.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    }
}

/// Round tick positions inside [lo, hi]: 1-2-5 steps (linear) or 1-2-5 per decade (log).
pub fn ticks(lo: f64, hi: f64, log: bool) -> Vec<f64> {
    if log && hi / lo > 3.0 {
        let mut out = Vec::new();
        let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        let steps: &[f64] = if d1 - d0 > 4 {
            &[1.0]
        } else {
            &[1.0, 2.0, 5.0]
        };
        for d in d0..=d1 {
            for &m in steps {
                let v = m * 10f64.powi(d);
                if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                    out.push(v);
                }
            }
        }
        return out;
    }
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + 1e-9 * step {
        out.push(if v.abs() < 1e-12 * step { 0.0 } else { v });
        v += step;
    }
    out
}

/// Renders panels stacked top to bottom into `width x height` RGBA pixels.
pub fn render(panels: &[Panel], width: u32, height: u32) -> Vec<u8> {
    let (w, h) = (width as usize, height as usize);
    let mut cv = Canvas {
        w,
        h,
        px: vec![255u8; w * h * 4],
    };
    let ph = h / panels.len().max(1);
    for (k, p) in panels.iter().enumerate() {
        let (left, right) = (80.0, w as f64 - 20.0);
        let (top, bottom) = ((k * ph) as f64 + 15.0, ((k + 1) * ph) as f64 - 35.0);
        let fx = |x: f64| {
            let t = if p.log_x {
                (x.ln() - p.x.0.ln()) / (p.x.1.ln() - p.x.0.ln())
            } else {
                (x - p.x.0) / (p.x.1 - p.x.0)
            };
            left + t * (right - left)
        };
        let fy = |y: f64| bottom - (y - p.y.0) / (p.y.1 - p.y.0) * (bottom - top);
        // Grid and tick labels.
        for t in ticks(p.x.0, p.x.1, p.log_x) {
            let x = fx(t).round() as i64;
            cv.rect(x, top as i64, x, bottom as i64, GRID);
            let label = tick_label(t);
            cv.text(
                x - (label.len() as i64 * 8) / 2,
                bottom as i64 + 8,
                &label,
                2,
            );
        }
        for t in ticks(p.y.0, p.y.1, false) {
            let y = fy(t).round() as i64;
            cv.rect(left as i64, y, right as i64, y, GRID);
            let label = tick_label(t);
            cv.text(left as i64 - 8 - label.len() as i64 * 8, y - 5, &label, 2);
        }
        let clip = |y: f64| y.clamp(top, bottom);
        for item in &p.items {
            match item {
                Item::Band { xs, lo, hi, color } => {
                    for i in 1..xs.len() {
                        let (x0, x1) = (fx(xs[i - 1]), fx(xs[i]));
                        for x in x0.round() as i64..=x1.round() as i64 {
                            let t = if x1 > x0 {
                                ((x as f64 - x0) / (x1 - x0)).clamp(0.0, 1.0)
                            } else {
                                0.0
                            };
                            let a = clip(fy(lo[i - 1] + t * (lo[i] - lo[i - 1])));
                            let b = clip(fy(hi[i - 1] + t * (hi[i] - hi[i - 1])));
                            cv.rect(x, a.round() as i64, x, b.round() as i64, *color);
                        }
                    }
                }
                Item::Bars {
                    left: l,
                    right: r,
                    height,
                    color,
                } => {
                    for i in 0..l.len() {
                        let (x0, x1) = (fx(l[i]).round() as i64, fx(r[i]).round() as i64);
                        let y = clip(fy(height[i])).round() as i64;
                        cv.rect(
                            x0,
                            y,
                            (x1 - 1).max(x0),
                            clip(fy(0.0)).round() as i64,
                            *color,
                        );
                    }
                }
                Item::Line {
                    xs,
                    ys,
                    color,
                    width,
                } => {
                    for i in 1..xs.len() {
                        if ys[i - 1].is_finite() && ys[i].is_finite() {
                            cv.line(
                                (fx(xs[i - 1]), clip(fy(ys[i - 1]))),
                                (fx(xs[i]), clip(fy(ys[i]))),
                                *color,
                                *width,
                            );
                        }
                    }
                }
                Item::Whiskers { x, lo, hi, color } => {
                    for i in 0..x.len() {
                        let xp = fx(x[i]);
                        cv.line((xp, clip(fy(lo[i]))), (xp, clip(fy(hi[i]))), *color, 2);
                        for y in [lo[i], hi[i]] {
                            cv.line((xp - 4.0, clip(fy(y))), (xp + 4.0, clip(fy(y))), *color, 2);
                        }
                    }
                }
                Item::VLine { x, color } => {
                    let xp = fx(*x);
                    cv.line((xp, top), (xp, bottom), *color, 2);
                }
                Item::Dot { x, y, color } => {
                    let (xp, yp) = (fx(*x).round() as i64, clip(fy(*y)).round() as i64);
                    cv.rect(xp - 4, yp - 4, xp + 4, yp + 4, *color);
                }
            }
        }
        // Frame.
        let (l, r, t, b) = (left as i64, right as i64, top as i64, bottom as i64);
        cv.rect(l, t, r, t, BLACK);
        cv.rect(l, b, r, b, BLACK);
        cv.rect(l, t, l, b, BLACK);
        cv.rect(r, t, r, b, BLACK);
    }
    cv.px
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        assert_eq!(
            ticks(0.0, 1.0, false),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert_eq!(ticks(2e3, 4e4, true), vec![2e3, 5e3, 1e4, 2e4]);
        assert_eq!(tick_label(20000.0), "20000");
        assert_eq!(tick_label(2e5), "2e5");
        assert_eq!(tick_label(0.25), "0.25");
    }

    #[test]
    fn a_line_lands_on_its_pixels() {
        let p = Panel::new((0.0, 1.0), (0.0, 1.0), false).with(Item::Line {
            xs: vec![0.0, 1.0],
            ys: vec![0.5, 0.5],
            color: RED,
            width: 1,
        });
        let px = render(&[p], 200, 100);
        // y = 0.5 lies halfway between top (15) and bottom (65): row 40; x from 80 to 180.
        let at = |x: usize, y: usize| &px[(y * 200 + x) * 4..][..4];
        assert_eq!(at(130, 40), &RED);
        assert_eq!(at(130, 30), &[255, 255, 255, 255]);
    }
}

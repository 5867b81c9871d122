//! Text for figures: the embedded DejaVu Sans (assets/fonts, Bitstream Vera licence), laid out
//! with ab_glyph. Nothing depends on the fonts of the machine.
//!
//! Labels take a tiny markup: `^{..}` raises a run (superscript), `_{..}` lowers it
//! (subscript); a `-` inside a number is drawn as the minus sign U+2212 by the callers.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, GlyphId, OutlineCurve, PxScale, ScaleFont};

/// DejaVu Sans, compiled into the binary.
pub static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Size of raised and lowered runs relative to the text size.
const SCRIPT_SIZE: f32 = 0.7;
/// Shift of a superscript's baseline (up) and a subscript's (down), in units of the text size.
const SUP_RAISE: f32 = 0.36;
const SUB_DROP: f32 = 0.14;

/// The embedded font and the metrics figures align on.
pub struct Typeface {
    font: FontRef<'static>,
    /// Height of the capitals above the baseline per unit of size ('H').
    pub cap: f32,
    /// Depth of descenders below the baseline per unit of size ('g', 'y').
    pub desc: f32,
}

/// The font, parsed once.
pub fn typeface() -> &'static Typeface {
    static FACE: OnceLock<Typeface> = OnceLock::new();
    FACE.get_or_init(|| {
        let font = FontRef::try_from_slice(FONT_BYTES).expect("the embedded font parses");
        let ink = |c: char| {
            let s = font.as_scaled(PxScale::from(1000.0));
            s.outline_glyph(s.scaled_glyph(c))
                .map(|g| g.px_bounds())
                .expect("the embedded font has H and g")
        };
        let cap = -ink('H').min.y / 1000.0;
        let desc = ink('g').max.y / 1000.0;
        Typeface { font, cap, desc }
    })
}

/// One run of the markup.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub text: String,
    /// 0: normal, 1: superscript, -1: subscript.
    pub shift: i8,
}

/// Splits markup into runs: `a^{b}c_{d}`.
pub fn parse_markup(s: &str) -> Vec<Run> {
    let mut runs = Vec::new();
    let mut cur = String::new();
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        if (c == '^' || c == '_') && chars.peek() == Some(&'{') {
            chars.next();
            if !cur.is_empty() {
                runs.push(Run {
                    text: std::mem::take(&mut cur),
                    shift: 0,
                });
            }
            let mut inner = String::new();
            for d in chars.by_ref() {
                if d == '}' {
                    break;
                }
                inner.push(d);
            }
            runs.push(Run {
                text: inner,
                shift: if c == '^' { 1 } else { -1 },
            });
        } else {
            cur.push(c);
        }
    }
    if !cur.is_empty() {
        runs.push(Run {
            text: cur,
            shift: 0,
        });
    }
    runs
}

/// Markup with the markers removed: what a reader sees, as one string.
pub fn plain(s: &str) -> String {
    parse_markup(s).into_iter().map(|r| r.text).collect()
}

/// A glyph placed relative to the start of the text's baseline.
#[derive(Debug, Clone, Copy)]
pub struct Placed {
    pub id: GlyphId,
    pub x: f32,
    /// Baseline offset (positive down).
    pub y: f32,
    pub size: f32,
}

/// Text laid out on one line.
#[derive(Debug, Clone)]
pub struct Layout {
    pub glyphs: Vec<Placed>,
    pub width: f32,
    /// Extent above the baseline (capitals and raised runs).
    pub above: f32,
    /// Extent below the baseline (descenders and lowered runs).
    pub below: f32,
}

impl Typeface {
    /// Lays out `markup` at `size` (ab_glyph's pixel scale).
    pub fn layout(&self, markup: &str, size: f32) -> Layout {
        let mut glyphs = Vec::new();
        let mut x = 0.0f32;
        let (mut above, mut below) = (self.cap * size, self.desc * size);
        for run in parse_markup(markup) {
            let (s, dy) = match run.shift {
                1 => (size * SCRIPT_SIZE, -SUP_RAISE * size),
                -1 => (size * SCRIPT_SIZE, SUB_DROP * size),
                _ => (size, 0.0),
            };
            above = above.max(self.cap * s - dy);
            below = below.max(self.desc * s + dy);
            let scaled = self.font.as_scaled(PxScale::from(s));
            let mut prev: Option<GlyphId> = None;
            for c in run.text.chars() {
                let id = self.font.glyph_id(c);
                if let Some(p) = prev {
                    x += scaled.kern(p, id);
                }
                glyphs.push(Placed {
                    id,
                    x,
                    y: dy,
                    size: s,
                });
                x += scaled.h_advance(id);
                prev = Some(id);
            }
        }
        Layout {
            glyphs,
            width: x,
            above,
            below,
        }
    }

    /// Coverage mask of a layout, `w x h` with the baseline start at (`ox`, `oy`) in the mask.
    pub fn rasterise(&self, layout: &Layout) -> Mask {
        let pad = 2.0;
        let w = (layout.width + 2.0 * pad).ceil() as usize;
        let h = (layout.above + layout.below + 2.0 * pad).ceil() as usize;
        let (ox, oy) = (pad, pad + layout.above);
        let mut cov = vec![0f32; w * h];
        for g in &layout.glyphs {
            let glyph =
                g.id.with_scale_and_position(g.size, ab_glyph::point(ox + g.x, oy + g.y));
            if let Some(o) = self.font.outline_glyph(glyph) {
                let b = o.px_bounds();
                o.draw(|x, y, c| {
                    let (px, py) = (b.min.x as i64 + x as i64, b.min.y as i64 + y as i64);
                    if px >= 0 && py >= 0 && (px as usize) < w && (py as usize) < h {
                        let i = py as usize * w + px as usize;
                        cov[i] = (cov[i] + c).min(1.0);
                    }
                });
            }
        }
        Mask { w, h, ox, oy, cov }
    }

    /// SVG path data of a layout, in coordinates mapped by `to(x, y)` from the layout's frame
    /// (origin at the baseline start, y down).
    pub fn svg_path(&self, layout: &Layout, to: impl Fn(f32, f32) -> (f32, f32)) -> String {
        use std::fmt::Write;
        let mut d = String::new();
        for g in &layout.glyphs {
            let Some(outline) = self.font.outline(g.id) else {
                continue;
            };
            let scaled = self.font.as_scaled(PxScale::from(g.size));
            let (hs, vs) = (scaled.h_scale_factor(), scaled.v_scale_factor());
            let p = |q: ab_glyph::Point| {
                let (x, y) = to(g.x + q.x * hs, g.y - q.y * vs);
                format!("{x:.2} {y:.2}")
            };
            let mut end: Option<ab_glyph::Point> = None;
            for c in &outline.curves {
                let start = match c {
                    OutlineCurve::Line(a, _)
                    | OutlineCurve::Quad(a, _, _)
                    | OutlineCurve::Cubic(a, _, _, _) => *a,
                };
                if end != Some(start) {
                    if end.is_some() {
                        d.push('Z');
                    }
                    let _ = write!(d, "M{}", p(start));
                }
                end = Some(match c {
                    OutlineCurve::Line(_, b) => {
                        let _ = write!(d, "L{}", p(*b));
                        *b
                    }
                    OutlineCurve::Quad(_, b, e) => {
                        let _ = write!(d, "Q{} {}", p(*b), p(*e));
                        *e
                    }
                    OutlineCurve::Cubic(_, b, c2, e) => {
                        let _ = write!(d, "C{} {} {}", p(*b), p(*c2), p(*e));
                        *e
                    }
                });
            }
            if end.is_some() {
                d.push('Z');
            }
        }
        d
    }
}

/// A text's coverage, with the baseline start at (ox, oy).
pub struct Mask {
    pub w: usize,
    pub h: usize,
    pub ox: f32,
    pub oy: f32,
    pub cov: Vec<f32>,
}

/// A number for a label: up to `digits` significant digits, no trailing zeros, U+2212 minus.
pub fn format_number(v: f64, digits: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    let s = if !(-3..5).contains(&mag) {
        let m = v / 10f64.powi(mag);
        let ms = trim(format!("{:.*}", digits.saturating_sub(1), m));
        if ms == "1" {
            format!("10^{{{mag}}}")
        } else {
            format!("{ms}×10^{{{mag}}}")
        }
    } else {
        let dec = (digits as i32 - 1 - mag).max(0) as usize;
        trim(format!("{v:.dec$}"))
    };
    s.replace('-', "\u{2212}")
}

fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_splits_runs() {
        let r = parse_markup("10^{-2} x_{opt}");
        assert_eq!(r.len(), 4);
        assert_eq!(
            r[1],
            Run {
                text: "-2".into(),
                shift: 1
            }
        );
        assert_eq!(
            r[3],
            Run {
                text: "opt".into(),
                shift: -1
            }
        );
        assert_eq!(plain("κ^{*}(λ)"), "κ*(λ)");
    }

    #[test]
    fn numbers_format_for_labels() {
        assert_eq!(format_number(0.5, 3), "0.5");
        assert_eq!(format_number(-0.25, 3), "\u{2212}0.25");
        assert_eq!(format_number(1e-4, 3), "10^{\u{2212}4}");
        assert_eq!(format_number(2.5e6, 3), "2.5×10^{6}");
        assert_eq!(format_number(100.0, 3), "100");
    }

    #[test]
    fn metrics_are_those_of_a_latin_sans() {
        // DejaVu Sans: cap height 0.729 em, descender of g ~0.23 em, em = size/1.164.
        let t = typeface();
        assert!((t.cap - 0.729 / 1.164).abs() < 0.02, "{}", t.cap);
        assert!(t.desc > 0.1 && t.desc < 0.3);
        // Advances add up: "HH" is twice "H" (no kerning between H's).
        let one = t.layout("H", 20.0).width;
        let two = t.layout("HH", 20.0).width;
        assert!((two - 2.0 * one).abs() < 1e-3);
    }

    #[test]
    fn rasterised_ink_matches_the_glyph_area() {
        // An 'l' is a vertical bar: its ink is its stem width times the ascender height.
        let t = typeface();
        let l = t.layout("l", 100.0);
        let m = t.rasterise(&l);
        let ink: f32 = m.cov.iter().sum();
        // DejaVu Sans 'l': stem 184/2048 = 0.09 em wide, 1556/2048 = 0.76 em tall; em = 100/1.164 px.
        let em = 100.0 / 1.164;
        let expected = 0.09 * em * 0.76 * em;
        assert!((ink / expected - 1.0).abs() < 0.15, "{ink} vs {expected}");
    }
}

//! Draws a Scene into RGBA8 pixels: anti-aliased by pixel coverage, blended source-over.

use super::scene::{Item, Raster, Rect, Rgba, Scene, Text};
use super::text::typeface;

/// An RGBA8 canvas, row-major, top row first, opaque white to start with.
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub px: Vec<u8>,
}

impl Canvas {
    pub fn new(width: usize, height: usize) -> Canvas {
        Canvas {
            width,
            height,
            px: vec![255; width * height * 4],
        }
    }

    /// Blends `c` over pixel (x, y) with coverage `cov` in [0, 1].
    #[inline]
    pub fn blend(&mut self, x: i64, y: i64, c: Rgba, cov: f32) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return;
        }
        let i = (y as usize * self.width + x as usize) * 4;
        blend_px(&mut self.px[i..i + 4], c, cov);
    }

    pub fn get(&self, x: usize, y: usize) -> [u8; 4] {
        let i = (y * self.width + x) * 4;
        [self.px[i], self.px[i + 1], self.px[i + 2], self.px[i + 3]]
    }

    /// Fills a rectangle; edge pixels get the fraction of their area inside it.
    pub fn fill_rect(&mut self, r: Rect, c: Rgba) {
        let (x0, x1) = (r.x.max(0.0), r.right().min(self.width as f32));
        let (y0, y1) = (r.y.max(0.0), r.bottom().min(self.height as f32));
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        for y in y0.floor() as i64..y1.ceil() as i64 {
            let oy = (y1.min(y as f32 + 1.0) - y0.max(y as f32)).max(0.0);
            for x in x0.floor() as i64..x1.ceil() as i64 {
                let ox = (x1.min(x as f32 + 1.0) - x0.max(x as f32)).max(0.0);
                self.blend(x, y, c, ox * oy);
            }
        }
    }

    /// A polyline of width `w`: each pixel takes the largest coverage over the segments
    /// (`w/2 + 1/2 - distance` clamped to [0, 1], the area of a unit pixel inside a thick
    /// straight edge), so joints are not blended twice.
    pub fn polyline(&mut self, pts: &[(f32, f32)], c: Rgba, w: f32, clip: Option<Rect>) {
        if pts.is_empty() {
            return;
        }
        let reach = w / 2.0 + 1.0;
        let (mut bx0, mut by0, mut bx1, mut by1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for &(x, y) in pts {
            bx0 = bx0.min(x - reach);
            by0 = by0.min(y - reach);
            bx1 = bx1.max(x + reach);
            by1 = by1.max(y + reach);
        }
        let mut lim = Rect::new(0.0, 0.0, self.width as f32, self.height as f32);
        if let Some(cr) = clip {
            lim = Rect::new(
                lim.x.max(cr.x),
                lim.y.max(cr.y),
                lim.right().min(cr.right()) - lim.x.max(cr.x),
                lim.bottom().min(cr.bottom()) - lim.y.max(cr.y),
            );
        }
        let x0 = bx0.max(lim.x).floor() as i64;
        let y0 = by0.max(lim.y).floor() as i64;
        let x1 = bx1.min(lim.right()).ceil() as i64;
        let y1 = by1.min(lim.bottom()).ceil() as i64;
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        let (mw, mh) = ((x1 - x0) as usize, (y1 - y0) as usize);
        let mut mask = vec![0f32; mw * mh];
        let segs: Vec<((f32, f32), (f32, f32))> = if pts.len() == 1 {
            vec![(pts[0], pts[0])]
        } else {
            pts.windows(2).map(|s| (s[0], s[1])).collect()
        };
        for (a, b) in segs {
            let sx0 = ((a.0.min(b.0) - reach).floor() as i64).max(x0);
            let sx1 = ((a.0.max(b.0) + reach).ceil() as i64).min(x1);
            let sy0 = ((a.1.min(b.1) - reach).floor() as i64).max(y0);
            let sy1 = ((a.1.max(b.1) + reach).ceil() as i64).min(y1);
            for y in sy0..sy1 {
                for x in sx0..sx1 {
                    let d = seg_distance((x as f32 + 0.5, y as f32 + 0.5), a, b);
                    let cov = (w / 2.0 + 0.5 - d).clamp(0.0, 1.0);
                    let m = &mut mask[(y - y0) as usize * mw + (x - x0) as usize];
                    *m = m.max(cov);
                }
            }
        }
        for y in 0..mh {
            for x in 0..mw {
                let m = mask[y * mw + x];
                if m > 0.0 {
                    self.blend(x0 + x as i64, y0 + y as i64, c, m);
                }
            }
        }
    }

    /// A polygon filled by the even-odd rule: each pixel row is cut by 4 scanlines through
    /// the centres of its sub-rows, and each scanline adds the exact horizontal overlap of its
    /// inside spans with the pixel, a quarter each (so coverage is exact for vertical edges
    /// and within 1/8 of a pixel row elsewhere).
    pub fn polygon(&mut self, pts: &[(f32, f32)], c: Rgba, clip: Option<Rect>) {
        const S: usize = 4;
        if pts.len() < 3 {
            return;
        }
        let mut lim = Rect::new(0.0, 0.0, self.width as f32, self.height as f32);
        if let Some(cr) = clip {
            let (x0, y0) = (lim.x.max(cr.x), lim.y.max(cr.y));
            lim = Rect::new(
                x0,
                y0,
                lim.right().min(cr.right()) - x0,
                lim.bottom().min(cr.bottom()) - y0,
            );
        }
        let (mut bx0, mut by0, mut bx1, mut by1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for &(x, y) in pts {
            bx0 = bx0.min(x);
            by0 = by0.min(y);
            bx1 = bx1.max(x);
            by1 = by1.max(y);
        }
        let (lx0, lx1) = (bx0.max(lim.x), bx1.min(lim.right()));
        let (ly0, ly1) = (by0.max(lim.y), by1.min(lim.bottom()));
        if lx1 <= lx0 || ly1 <= ly0 {
            return;
        }
        let x0 = lx0.floor() as i64;
        let w = (lx1.ceil() as i64 - x0) as usize;
        let mut cov = vec![0f32; w];
        let mut xs: Vec<f32> = Vec::new();
        for y in ly0.floor() as i64..ly1.ceil() as i64 {
            cov.fill(0.0);
            for s in 0..S {
                let sy = y as f32 + (s as f32 + 0.5) / S as f32;
                if sy < ly0 || sy > ly1 {
                    continue;
                }
                xs.clear();
                for k in 0..pts.len() {
                    let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                    if (a.1 <= sy) != (b.1 <= sy) {
                        xs.push(a.0 + (sy - a.1) / (b.1 - a.1) * (b.0 - a.0));
                    }
                }
                xs.sort_by(f32::total_cmp);
                for span in xs.chunks_exact(2) {
                    let (sa, sb) = (span[0].max(lx0), span[1].min(lx1));
                    if sb <= sa {
                        continue;
                    }
                    for px in sa.floor() as i64..sb.ceil() as i64 {
                        let o = (sb.min(px as f32 + 1.0) - sa.max(px as f32)).max(0.0);
                        cov[(px - x0) as usize] += o / S as f32;
                    }
                }
            }
            for (i, &cv) in cov.iter().enumerate() {
                if cv > 0.0 {
                    self.blend(x0 + i as i64, y, c, cv);
                }
            }
        }
    }

    /// A disc (fill) or ring (stroke) by distance to the centre.
    pub fn circle(
        &mut self,
        cx: f32,
        cy: f32,
        r: f32,
        fill: Option<Rgba>,
        stroke: Option<(Rgba, f32)>,
    ) {
        let reach = r + stroke.map_or(0.0, |s| s.1 / 2.0) + 1.0;
        for y in (cy - reach).floor() as i64..(cy + reach).ceil() as i64 {
            for x in (cx - reach).floor() as i64..(cx + reach).ceil() as i64 {
                let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
                if let Some(f) = fill {
                    self.blend(x, y, f, r + 0.5 - d);
                }
                if let Some((s, w)) = stroke {
                    self.blend(x, y, s, w / 2.0 + 0.5 - (d - r).abs());
                }
            }
        }
    }

    /// A raster stretched over `rect` by nearest neighbour: destination pixel x takes source
    /// column `floor((x - rect.x + 1/2) * src_w / rect.w)`.
    /// Draws `src` into `rect`, nearest-neighbour resampled; opaque source pixels are copied
    /// (what blending them at full coverage gives), others blended. Rows in parallel.
    pub fn image(&mut self, rect: Rect, src: &Raster) {
        use rayon::prelude::*;
        let (rx, ry) = (rect.x.round() as i64, rect.y.round() as i64);
        let (rw, rh) = (rect.w.round() as i64, rect.h.round() as i64);
        let (sw, sh) = (src.width as i64, src.height as i64);
        if rw <= 0 || rh <= 0 || sw == 0 || sh == 0 {
            return;
        }
        let (w, h) = (self.width as i64, self.height as i64);
        // The destination columns inside the canvas and the source column of each.
        let cols: Vec<(usize, usize)> = (0..rw)
            .filter(|dx| (0..w).contains(&(rx + dx)))
            .map(|dx| {
                let sx = ((2 * dx + 1) * sw / (2 * rw)).min(sw - 1);
                ((rx + dx) as usize, sx as usize)
            })
            .collect();
        let (y0, y1) = (ry.max(0), (ry + rh).min(h));
        if y0 >= y1 || cols.is_empty() {
            return;
        }
        let stride = self.width * 4;
        let rgba = &src.rgba;
        self.px[y0 as usize * stride..y1 as usize * stride]
            .par_chunks_exact_mut(stride)
            .enumerate()
            .for_each(|(j, line)| {
                let dy = y0 + j as i64 - ry;
                let sy = ((2 * dy + 1) * sh / (2 * rh)).min(sh - 1);
                let row = &rgba[(sy * sw * 4) as usize..][..(sw * 4) as usize];
                for &(x, sx) in &cols {
                    let p = &row[sx * 4..sx * 4 + 4];
                    let d = &mut line[x * 4..x * 4 + 4];
                    if p[3] == 255 {
                        d.copy_from_slice(p);
                    } else {
                        blend_px(d, Rgba([p[0], p[1], p[2], p[3]]), 1.0);
                    }
                }
            });
    }

    pub fn text(&mut self, t: &Text) {
        let face = typeface();
        let (layout, u, v) = t.place();
        let m = face.rasterise(&layout);
        // Mask pixel (i, j) sits at (u + i - ox, v + j - oy) in the text's frame.
        let (bx, by) = t.to_figure(u - m.ox, v - m.oy);
        let (bx, by) = (bx.round() as i64, by.round() as i64);
        for j in 0..m.h {
            for i in 0..m.w {
                let c = m.cov[j * m.w + i];
                if c <= 0.0 {
                    continue;
                }
                let (x, y) = if t.vertical {
                    // (u, v) -> (x + v, y - u): mask column i runs up the figure.
                    (bx + j as i64, by - i as i64 - 1)
                } else {
                    (bx + i as i64, by + j as i64)
                };
                self.blend(x, y, t.color, c);
            }
        }
    }
}

/// Source-over of `c` at coverage `cov` onto one RGBA8 pixel `d`.
#[inline]
fn blend_px(d: &mut [u8], c: Rgba, cov: f32) {
    let a = (cov.clamp(0.0, 1.0) * c.0[3] as f32 / 255.0).clamp(0.0, 1.0);
    if a <= 0.0 {
        return;
    }
    // Values stay in [0, 255], so adding 0.5 and truncating rounds (half up).
    let mix = |d: u8, c: u8| (d as f32 + (c as f32 - d as f32) * a + 0.5) as u8;
    for (d, &c) in d.iter_mut().zip(&c.0[..3]) {
        *d = mix(*d, c);
    }
    d[3] = mix(d[3], 255);
}

/// Distance from `p` to the segment a-b.
fn seg_distance(p: (f32, f32), a: (f32, f32), b: (f32, f32)) -> f32 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a.0 + t * dx - p.0, a.1 + t * dy - p.1);
    (qx * qx + qy * qy).sqrt()
}

/// Splits a polyline into its dashes (`on`, `off` lengths along it).
pub fn dashes(pts: &[(f32, f32)], on: f32, off: f32) -> Vec<Vec<(f32, f32)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f32, f32)> = Vec::new();
    let (mut drawing, mut left) = (true, on);
    if let Some(&p) = pts.first() {
        cur.push(p);
    }
    for s in pts.windows(2) {
        let (mut a, b) = (s[0], s[1]);
        let mut len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        while len > left {
            let t = left / len;
            let m = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            if drawing {
                cur.push(m);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![m];
            }
            drawing = !drawing;
            len -= left;
            left = if drawing { on } else { off };
            a = m;
        }
        left -= len;
        if drawing {
            cur.push(b);
        }
    }
    if drawing && cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Draws every item of `scene`.
pub fn rasterise(scene: &Scene) -> Canvas {
    let mut c = Canvas::new(scene.width as usize, scene.height as usize);
    for item in &scene.items {
        match item {
            Item::Rect { rect, fill, stroke } => {
                if let Some(f) = fill {
                    c.fill_rect(*rect, *f);
                }
                if let Some((s, w)) = stroke {
                    let h = w / 2.0;
                    let r = rect;
                    c.fill_rect(Rect::new(r.x - h, r.y - h, r.w + *w, *w), *s);
                    c.fill_rect(Rect::new(r.x - h, r.bottom() - h, r.w + *w, *w), *s);
                    c.fill_rect(Rect::new(r.x - h, r.y + h, *w, r.h - *w), *s);
                    c.fill_rect(Rect::new(r.right() - h, r.y + h, *w, r.h - *w), *s);
                }
            }
            Item::Line {
                points,
                color,
                width,
                dash,
                clip,
            } => match dash {
                None => c.polyline(points, *color, *width, *clip),
                Some((on, off)) => {
                    for d in dashes(points, *on, *off) {
                        c.polyline(&d, *color, *width, *clip);
                    }
                }
            },
            Item::Circle {
                cx,
                cy,
                r,
                fill,
                stroke,
            } => c.circle(*cx, *cy, *r, *fill, *stroke),
            Item::Text(t) => c.text(t),
            Item::Image { rect, raster } => c.image(*rect, raster),
            Item::Polygon { points, fill, clip } => c.polygon(points, *fill, *clip),
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filled_rect_covers_its_area() {
        // A rectangle at fractional edges: the summed coverage is its area.
        let mut c = Canvas::new(20, 20);
        c.fill_rect(Rect::new(2.25, 3.5, 7.5, 4.25), Rgba::BLACK);
        let ink: f64 = c.px.chunks(4).map(|p| (255 - p[0]) as f64 / 255.0).sum();
        assert!((ink - 7.5 * 4.25).abs() < 0.05, "{ink}");
    }

    #[test]
    fn horizontal_line_covers_width_times_length() {
        // A line of width 2 centred on y = 10 (pixel edges 9 and 11) from x = 2 to 18: rows 9
        // and 10 are covered fully between the caps; nothing else in the middle columns.
        let mut c = Canvas::new(20, 20);
        c.polyline(&[(2.0, 10.0), (18.0, 10.0)], Rgba::BLACK, 2.0, None);
        for x in 4..16 {
            assert_eq!(c.get(x, 9)[0], 0);
            assert_eq!(c.get(x, 10)[0], 0);
            assert_eq!(c.get(x, 8)[0], 255);
            assert_eq!(c.get(x, 11)[0], 255);
        }
    }

    #[test]
    fn disc_area_is_pi_r_squared() {
        let mut c = Canvas::new(40, 40);
        c.circle(20.0, 20.0, 10.0, Some(Rgba::BLACK), None);
        let ink: f64 = c.px.chunks(4).map(|p| (255 - p[0]) as f64 / 255.0).sum();
        let area = std::f64::consts::PI * 100.0;
        assert!((ink / area - 1.0).abs() < 0.01, "{ink} vs {area}");
    }

    #[test]
    fn polygon_ink_is_its_area() {
        // A triangle (2.3, 3.1), (17.6, 5.4), (8.2, 16.7): area |cross|/2 by the shoelace
        // formula; a sheared quadrilateral clipped to a rectangle keeps only the clip's area
        // where it covers the clip entirely.
        let tri: [(f32, f32); 3] = [(2.3, 3.1), (17.6, 5.4), (8.2, 16.7)];
        let area = 0.5
            * ((tri[1].0 - tri[0].0) * (tri[2].1 - tri[0].1)
                - (tri[2].0 - tri[0].0) * (tri[1].1 - tri[0].1))
                .abs();
        let mut c = Canvas::new(20, 20);
        c.polygon(&tri, Rgba::BLACK, None);
        let ink: f32 = c.px.chunks(4).map(|p| (255 - p[0]) as f32 / 255.0).sum();
        assert!((ink / area - 1.0).abs() < 0.01, "{ink} vs {area}");
        let mut c = Canvas::new(20, 20);
        let quad = [(-5.0, -5.0), (25.0, -3.0), (26.0, 25.0), (-4.0, 24.0)];
        c.polygon(&quad, Rgba::BLACK, Some(Rect::new(3.5, 4.0, 10.25, 6.0)));
        let ink: f32 = c.px.chunks(4).map(|p| (255 - p[0]) as f32 / 255.0).sum();
        assert!((ink - 10.25 * 6.0).abs() < 0.05, "{ink}");
    }

    #[test]
    fn dashes_alternate_by_length() {
        // A 10 px line with dash 3, gap 2: dashes [0,3], [5,8]; the last from 10 is empty.
        let d = dashes(&[(0.0, 0.0), (10.0, 0.0)], 3.0, 2.0);
        assert_eq!(d.len(), 2);
        assert!((d[0][0].0 - 0.0).abs() < 1e-6 && (d[0].last().unwrap().0 - 3.0).abs() < 1e-6);
        assert!((d[1][0].0 - 5.0).abs() < 1e-6 && (d[1].last().unwrap().0 - 8.0).abs() < 1e-6);
    }

    #[test]
    fn vertical_text_is_the_horizontal_one_turned() {
        // The ink of a vertical text is the ink of the same text, a quarter turn anticlockwise.
        let h = Text::new(30.0, 60.0, "Ly", 20.0);
        let v = h.clone().vertical();
        let (mut a, mut b) = (Canvas::new(100, 100), Canvas::new(100, 100));
        a.text(&h);
        b.text(&v);
        let mut same = 0;
        let mut total = 0;
        for y in 0..100i64 {
            for x in 0..100i64 {
                let pa = a.get(x as usize, y as usize)[0];
                if pa < 255 {
                    total += 1;
                    // (x, y) -> anchor + rot(x - ax, y - ay): (ax + (y - ay), ay - (x - ax) - 1).
                    let (bx, by) = (30 + (y - 60), 60 - (x - 30) - 1);
                    if (0..100).contains(&bx) && (0..100).contains(&by) {
                        let pb = b.get(bx as usize, by as usize)[0];
                        if pa.abs_diff(pb) <= 1 {
                            same += 1;
                        }
                    }
                }
            }
        }
        assert!(total > 50);
        assert_eq!(same, total);
    }
}

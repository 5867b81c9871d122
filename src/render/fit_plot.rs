//! The two figures of `identify`, kept small and self-contained: the measured and fitted waves,
//! and the misfit landscape of the brute force with the fit marked. Plain rasters, no text
//! (the colours are listed in the command's output).

use std::path::Path;

use super::output::{write_png, OutputError};
use super::{heatmap, ColorScale, Colormap};
use crate::engine::Grid;

/// An RGBA canvas.
struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn new(w: usize, h: usize, bg: [u8; 4]) -> Self {
        let mut px = vec![0u8; w * h * 4];
        for p in px.chunks_exact_mut(4) {
            p.copy_from_slice(&bg);
        }
        Canvas { w, h, px }
    }

    fn set(&mut self, x: i64, y: i64, c: [u8; 4]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 4;
            self.px[i..i + 4].copy_from_slice(&c);
        }
    }

    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 4]) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.set(x, y, c);
            }
        }
    }

    /// A segment `r` pixels thick (a square brush stepped along it).
    fn line(&mut self, a: (f64, f64), b: (f64, f64), r: i64, c: [u8; 4]) {
        let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
        for s in 0..=steps {
            let w = s as f64 / steps as f64;
            let (x, y) = (a.0 + w * (b.0 - a.0), a.1 + w * (b.1 - a.1));
            let (x, y) = (x.round() as i64, y.round() as i64);
            self.rect(x - r / 2, y - r / 2, x + (r - 1) / 2, y + (r - 1) / 2, c);
        }
    }
}

pub const INCIDENT_COLOR: [u8; 4] = [150, 150, 150, 255];
pub const MEASURED_COLOR: [u8; 4] = [31, 119, 180, 255];
pub const MODEL_COLOR: [u8; 4] = [214, 39, 40, 255];

/// Incident (grey line), measured reflected (blue dots) and model reflected (red line) waves
/// against time; the fitted window shaded, the zero line drawn. NaN values are left out.
pub fn waves_png(
    path: &Path,
    t: &[f64],
    incident: &[f64],
    measured: &[f64],
    model: &[f64],
    window: (f64, f64),
) -> Result<(), OutputError> {
    let (w, h, pad) = (1000usize, 500usize, 20.0);
    let mut cv = Canvas::new(w, h, [255, 255, 255, 255]);
    let (t0, t1) = (t[0], t[t.len() - 1].max(t[0] + 1e-300));
    let (mut lo, mut hi) = (0f64, 0f64);
    for v in incident.iter().chain(measured).chain(model) {
        if v.is_finite() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if hi - lo <= 0.0 {
        hi = lo + 1.0;
    }
    let m = 0.05 * (hi - lo);
    let (lo, hi) = (lo - m, hi + m);
    let x = |tv: f64| pad + (tv - t0) / (t1 - t0) * (w as f64 - 2.0 * pad);
    let y = |v: f64| pad + (hi - v) / (hi - lo) * (h as f64 - 2.0 * pad);
    cv.rect(
        x(window.0) as i64,
        pad as i64,
        x(window.1) as i64,
        (h as f64 - pad) as i64,
        [240, 240, 248, 255],
    );
    cv.line(
        (pad, y(0.0)),
        (w as f64 - pad, y(0.0)),
        1,
        [60, 60, 60, 255],
    );
    let series = |cv: &mut Canvas, f: &[f64], r: i64, c: [u8; 4]| {
        for k in 1..t.len() {
            if f[k - 1].is_finite() && f[k].is_finite() {
                cv.line((x(t[k - 1]), y(f[k - 1])), (x(t[k]), y(f[k])), r, c);
            }
        }
    };
    series(&mut cv, incident, 2, INCIDENT_COLOR);
    for k in 0..t.len() {
        if measured[k].is_finite() {
            let (px, py) = (x(t[k]).round() as i64, y(measured[k]).round() as i64);
            cv.rect(px - 1, py - 1, px + 1, py + 1, MEASURED_COLOR);
        }
    }
    series(&mut cv, model, 2, MODEL_COLOR);
    write_png(path, &cv.px, w as u32, h as u32)
}

/// Pixel (column, row from the top) of a (kappa, lambda) point on the grid's raster.
pub fn grid_pixel(grid: &Grid, kappa: f64, lambda: f64) -> (f64, f64) {
    let pos = |a: &crate::sample::Axis, v: f64| {
        if a.n < 2 || a.hi == a.lo {
            return 0.0;
        }
        let u = if a.log {
            (v.ln() - a.lo.ln()) / (a.hi.ln() - a.lo.ln())
        } else {
            (v - a.lo) / (a.hi - a.lo)
        };
        u * (a.n - 1) as f64
    };
    let col = pos(&grid.kappa, kappa);
    let row = pos(&grid.lambda, lambda);
    (col, (grid.lambda.n - 1) as f64 - row)
}

/// The misfit over the grid (kappa right on its axis, lambda up; log colour scale, magma:
/// dark is small), the fit marked by a white cross with a black edge.
pub fn landscape_png(
    path: &Path,
    grid: &Grid,
    misfit: &[f32],
    fit: (f64, f64),
) -> Result<(), OutputError> {
    let (nk, nl) = (grid.kappa.n, grid.lambda.n);
    let lut = Colormap::Magma.lut();
    let mut px = heatmap(misfit, nk, nl, &lut, ColorScale::fit(misfit, true));
    let mut cv = Canvas {
        w: nk,
        h: nl,
        px: std::mem::take(&mut px),
    };
    let (cx, cy) = grid_pixel(grid, fit.0, fit.1);
    let (cx, cy) = (cx.round() as i64, cy.round() as i64);
    let arm = (nk.min(nl) as i64 / 40).max(4);
    for (r, c) in [(5, [0, 0, 0, 255]), (2, [255, 255, 255, 255])] {
        cv.line(
            ((cx - arm) as f64, cy as f64),
            ((cx + arm) as f64, cy as f64),
            r,
            c,
        );
        cv.line(
            (cx as f64, (cy - arm) as f64),
            (cx as f64, (cy + arm) as f64),
            r,
            c,
        );
    }
    write_png(path, &cv.px, nk as u32, nl as u32)
}

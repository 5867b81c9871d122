//! The heatmap raster: one pixel per grid cell, lambda up, kappa right.
//! CPU twin of the GPU render pass of shaders/heatmap.wgsl.

use rayon::prelude::*;

use super::colormap::{lut_index, NAN_COLOR};

/// How values map to [0, 1] before the lookup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColorScale {
    pub lo: f32,
    pub hi: f32,
    /// Logarithmic colour scale (needs lo > 0).
    pub log: bool,
}

impl ColorScale {
    /// Normalised position of `v`; NaN stays NaN.
    pub fn normalise(&self, v: f32) -> f32 {
        if self.log {
            let (l, h) = (self.lo.ln(), self.hi.ln());
            if h > l {
                (v.max(self.lo).ln() - l) / (h - l)
            } else {
                0.5
            }
        } else if self.hi > self.lo {
            (v - self.lo) / (self.hi - self.lo)
        } else {
            0.5
        }
    }

    /// The finite min and max of `values` (0..1 when there is none).
    pub fn fit(values: &[f32], log: bool) -> ColorScale {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for &v in values {
            if v.is_finite() && (!log || v > 0.0) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if lo > hi {
            (lo, hi) = (if log { 1e-3 } else { 0.0 }, 1.0);
        }
        ColorScale { lo, hi, log }
    }
}

/// RGBA8 pixels (row-major, top row first) of a `cols x rows` grid stored with row 0 at the
/// bottom (lambda ascending), coloured through `lut`.
pub fn heatmap(
    values: &[f32],
    cols: usize,
    rows: usize,
    lut: &[[u8; 4]],
    scale: ColorScale,
) -> Vec<u8> {
    let mut px = vec![0u8; cols * rows * 4];
    px.par_chunks_exact_mut(cols * 4)
        .enumerate()
        .for_each(|(y, line)| {
            let src = &values[(rows - 1 - y) * cols..][..cols];
            for (p, &v) in line.chunks_exact_mut(4).zip(src) {
                let t = scale.normalise(v);
                let c = if t.is_nan() {
                    NAN_COLOR
                } else {
                    lut[lut_index(t)]
                };
                p.copy_from_slice(&c);
            }
        });
    px
}

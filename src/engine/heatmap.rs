//! The heatmap raster: one pixel per grid cell, lambda up, kappa right.
//! CPU twin of the GPU render pass of shaders/heatmap.wgsl (engine::gpu::render), with the
//! colour scale and lookup rule both share; render::colormap makes the tables.

use rayon::prelude::*;

use crate::numeric::extremes::finite_range;

/// Number of entries of a lookup table.
pub const LUT_SIZE: usize = 256;

/// Index into a table for a normalised value `t` (clamped to [0, 1]): `min(floor(256 t), 255)`.
/// shaders/heatmap.wgsl uses the same rule.
pub fn lut_index(t: f32) -> usize {
    let t = t.clamp(0.0, 1.0);
    ((t * LUT_SIZE as f32) as usize).min(LUT_SIZE - 1)
}

/// The colour of cells that hold no number.
pub const NAN_COLOR: [u8; 4] = [128, 128, 128, 255];

/// How values map to [0, 1] before the lookup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColorScale {
    pub lo: f32,
    pub hi: f32,
    /// Logarithmic colour scale (needs lo > 0).
    pub log: bool,
}

impl ColorScale {
    /// `(offset, inv)` of the affine step shared with shaders/heatmap.wgsl:
    /// `t = (v - offset) inv` (linear, offset = lo) or `t = (ln(max(v, lo)) - offset) inv`
    /// (log, offset = ln lo); `inv = 0` for an empty range, where `t = 0.5`.
    /// A multiply by a reciprocal computed once (not a division per value), so that the GPU,
    /// whose division is not correctly rounded, gets the same bits.
    pub fn coefficients(&self) -> (f32, f32) {
        let (offset, width) = if self.log {
            let l = self.lo.ln();
            (l, self.hi.ln() - l)
        } else {
            (self.lo, self.hi - self.lo)
        };
        let inv = 1.0 / width;
        if width > 0.0 && inv.is_finite() {
            (offset, inv)
        } else {
            (offset, 0.0)
        }
    }

    /// Normalised position of `v`; NaN stays NaN.
    pub fn normalise(&self, v: f32) -> f32 {
        self.normalise_with(self.coefficients(), v)
    }

    fn normalise_with(&self, (offset, inv): (f32, f32), v: f32) -> f32 {
        if v.is_nan() {
            f32::NAN
        } else if inv == 0.0 {
            0.5
        } else if self.log {
            (v.max(self.lo).ln() - offset) * inv
        } else {
            (v - offset) * inv
        }
    }

    /// The finite min and max of `values` (positive ones for a log scale; 0..1 when there is
    /// none).
    pub fn fit(values: &[f32], log: bool) -> ColorScale {
        let (lo, hi) = finite_range(values, log);
        if lo > hi {
            let lo = if log { 1e-3 } else { 0.0 };
            return ColorScale { lo, hi: 1.0, log };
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
    let coef = scale.coefficients();
    let (offset, inv) = coef;
    let mut px = vec![0u8; cols * rows * 4];
    px.par_chunks_exact_mut(4 * cols.max(1))
        .enumerate()
        .for_each(|(y, line)| {
            let src = &values[(rows - 1 - y) * cols..][..cols];
            // The common linear scale without the per-value branches of `normalise_with`
            // (the same arithmetic: t = (v - offset) inv).
            if !scale.log && inv != 0.0 {
                for (p, &v) in line.chunks_exact_mut(4).zip(src) {
                    let t = (v - offset) * inv;
                    p.copy_from_slice(if t.is_nan() {
                        &NAN_COLOR
                    } else {
                        &lut[lut_index(t)]
                    });
                }
            } else {
                for (p, &v) in line.chunks_exact_mut(4).zip(src) {
                    let t = scale.normalise_with(coef, v);
                    p.copy_from_slice(if t.is_nan() {
                        &NAN_COLOR
                    } else {
                        &lut[lut_index(t)]
                    });
                }
            }
        });
    px
}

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

/// The lookup-table index of every value, in the values' own order: `heatmap`'s rule
/// (normalise, then `lut_index`) without the table, so that `heatmap` colours a value with
/// `lut[index]`. This is what the explorer sends to the page (a byte per cell instead of four).
/// NaN cells get index 0; `nan_mask` tells them apart.
pub fn lut_indices(values: &[f32], scale: ColorScale) -> Vec<u8> {
    let (offset, inv) = scale.coefficients();
    if inv == 0.0 {
        // An empty range: t = 0.5 for every number.
        return values
            .iter()
            .map(|v| if v.is_nan() { 0 } else { lut_index(0.5) as u8 })
            .collect();
    }
    // lut_index(t) = min(floor(256 clamp(t, 0, 1)), 255) = floor(clamp(256 t, 0, 255)) (256 t is
    // exact), and a float-to-integer cast truncates (the floor of a non-negative number) and
    // takes NaN to 0: no branch per value, so the linear loop vectorises (262144 values in a
    // fraction of a millisecond on one core, less than waking other threads would take).
    let index = |t: f32| (t * LUT_SIZE as f32).clamp(0.0, (LUT_SIZE - 1) as f32) as u8;
    if scale.log {
        // A logarithm per value: chunks in parallel.
        let mut out = vec![0u8; values.len()];
        out.par_chunks_mut(1 << 16)
            .zip(values.par_chunks(1 << 16))
            .for_each(|(dst, src)| {
                for (d, &v) in dst.iter_mut().zip(src) {
                    *d = index((v.max(scale.lo).ln() - offset) * inv);
                }
            });
        out
    } else {
        values.iter().map(|&v| index((v - offset) * inv)).collect()
    }
}

/// Which values are NaN, as bits (value k is bit `k % 8` of byte `k / 8`); None when none is.
pub fn nan_mask(values: &[f32]) -> Option<Vec<u8>> {
    // A fold without an early exit vectorises; NaNs are rare.
    if !values.iter().fold(false, |any, v| any | v.is_nan()) {
        return None;
    }
    let mut mask = vec![0u8; values.len().div_ceil(8)];
    for (k, v) in values.iter().enumerate() {
        if v.is_nan() {
            mask[k / 8] |= 1 << (k % 8);
        }
    }
    Some(mask)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_split_the_scale_into_256_equal_bins() {
        // Bin k holds lo + (k, k+1)/256 (hi - lo); its centre maps to k, lo to 0 and hi (and
        // beyond) to 255, below lo to 0.
        let s = ColorScale {
            lo: 2.0,
            hi: 6.0,
            log: false,
        };
        let centres: Vec<f32> = (0..256)
            .map(|k| 2.0 + 4.0 * (k as f32 + 0.5) / 256.0)
            .collect();
        let idx = lut_indices(&centres, s);
        assert!(idx.iter().enumerate().all(|(k, &i)| i as usize == k));
        assert_eq!(lut_indices(&[2.0, 6.0, 1.0, 9.0], s), [0, 255, 0, 255]);
        // Log scale: the bins are equal in ln v; 10^(-3 + 4 (k + 0.5)/256) is bin k of 1e-3..10.
        let s = ColorScale {
            lo: 1e-3,
            hi: 10.0,
            log: true,
        };
        for k in [0usize, 1, 127, 128, 254, 255] {
            let v = 10f32.powf(-3.0 + 4.0 * (k as f32 + 0.5) / 256.0);
            assert_eq!(lut_indices(&[v], s)[0] as usize, k, "{v}");
        }
        // An empty range puts everything in the middle bin (t = 0.5).
        let flat = ColorScale {
            lo: 1.0,
            hi: 1.0,
            log: false,
        };
        assert_eq!(lut_indices(&[1.0, 5.0], flat), [128, 128]);
    }

    #[test]
    fn heatmap_colours_each_value_with_the_table_entry_of_its_index() {
        let (cols, rows) = (37, 11);
        let mut values: Vec<f32> = (0..cols * rows)
            .map(|k| ((k as f32) * 0.37).sin() * 3.0 + (k % 5) as f32)
            .collect();
        values[17] = f32::NAN;
        values[200] = f32::INFINITY;
        values[201] = f32::NEG_INFINITY;
        // 256 distinct colours (the first two channels alone tell the entries apart).
        let lut: Vec<[u8; 4]> = (0..=255u8).map(|i| [i, 255 - i, i / 3, 255]).collect();
        for log in [false, true] {
            let s = ColorScale::fit(&values, log);
            let px = heatmap(&values, cols, rows, &lut, s);
            let idx = lut_indices(&values, s);
            let mask = nan_mask(&values).expect("one NaN");
            for r in 0..rows {
                for c in 0..cols {
                    let k = r * cols + c;
                    // heatmap's rows run top first; the values' row 0 is the bottom one.
                    let p = &px[4 * ((rows - 1 - r) * cols + c)..][..4];
                    let nan = mask[k / 8] >> (k % 8) & 1 == 1;
                    assert_eq!(nan, values[k].is_nan(), "{k}");
                    let want = if nan { NAN_COLOR } else { lut[idx[k] as usize] };
                    assert_eq!(p, want, "log {log}, cell {k}, value {}", values[k]);
                }
            }
        }
        assert_eq!(nan_mask(&[1.0, 2.0]), None);
    }
}

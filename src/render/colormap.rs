//! Perceptually uniform colormaps (from `colorous`) as 256-entry lookup tables: the same table
//! feeds the CPU renderer and the GPU's lookup texture.

/// A colormap by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Colormap {
    Viridis,
    Magma,
    Cividis,
    /// Diverging red-white-blue, for signed quantities.
    Rdbu,
}

/// Number of entries of a lookup table.
pub const LUT_SIZE: usize = 256;

impl Colormap {
    fn gradient(self) -> colorous::Gradient {
        match self {
            Colormap::Viridis => colorous::VIRIDIS,
            Colormap::Magma => colorous::MAGMA,
            Colormap::Cividis => colorous::CIVIDIS,
            Colormap::Rdbu => colorous::RED_BLUE,
        }
    }

    /// RGBA lookup table; entry i is the colour at (i + 0.5)/256.
    pub fn lut(self) -> Vec<[u8; 4]> {
        let g = self.gradient();
        (0..LUT_SIZE)
            .map(|i| {
                let c = g.eval_continuous((i as f64 + 0.5) / LUT_SIZE as f64);
                [c.r, c.g, c.b, 255]
            })
            .collect()
    }
}

/// Index into a table for a normalised value `t` (clamped to [0, 1]): `min(floor(256 t), 255)`.
/// shaders/heatmap.wgsl uses the same rule.
pub fn lut_index(t: f32) -> usize {
    let t = t.clamp(0.0, 1.0);
    ((t * LUT_SIZE as f32) as usize).min(LUT_SIZE - 1)
}

/// The colour of cells that hold no number.
pub const NAN_COLOR: [u8; 4] = [128, 128, 128, 255];

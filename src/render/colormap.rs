//! Perceptually uniform colormaps (from `colorous`) as 256-entry lookup tables: the same table
//! feeds the CPU renderer and the GPU's lookup texture.

pub use crate::engine::heatmap::{lut_index, LUT_SIZE, NAN_COLOR};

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

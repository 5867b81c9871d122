//! The map figure's pieces: the heatmap raster and the plot-area size of a grid.

use std::sync::Arc;

use crate::render::figure;
use crate::render::scene::Raster;

/// The raster of a heatmap as a figure's image.
pub fn raster(rgba: Vec<u8>, cols: usize, rows: usize) -> Raster {
    Raster {
        width: cols as u32,
        height: rows as u32,
        rgba: Arc::new(rgba),
    }
}

/// Plot-area size for a grid of `cols x rows` cases.
pub fn plot_size(cols: usize, rows: usize) -> (u32, u32) {
    (
        figure::plot_len(cols, 480, 1200),
        figure::plot_len(rows, 300, 800),
    )
}

//! Colormaps, heatmap rasterising, and the writers for PNG, NPY, CSV and JSON.

pub mod colormap;
pub mod heatmap;
pub mod output;
pub mod plot;

pub use colormap::Colormap;
pub use heatmap::{heatmap, ColorScale};

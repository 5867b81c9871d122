//! Colormaps, heatmap rasterising, and the writers for PNG, NPY, CSV and JSON.

pub mod colormap;
pub mod fit_plot;
pub mod heatmap;
pub mod output;

pub use colormap::Colormap;
pub use heatmap::{heatmap, ColorScale};

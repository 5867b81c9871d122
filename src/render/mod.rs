//! Colormaps, heatmap rasterising, annotated figures and plots, and the writers for PNG, SVG,
//! NPY, CSV and JSON.

pub mod axes;
pub mod bar_chart;
pub mod colormap;
pub mod contour;
pub mod export;
pub mod extremes;
pub mod figure;
pub use crate::engine::heatmap;
pub mod output;
pub mod plot;
pub mod raster;
pub mod scene;
pub mod svg;
pub mod text;
pub mod ticks;

pub use colormap::Colormap;
pub use heatmap::{heatmap, ColorScale};

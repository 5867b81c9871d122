//! Writes a Scene to a file by its extension: `.png` (rasterised) or `.svg`.

use std::io::Write;
use std::path::Path;

use super::output::{self, OutputError};
use super::scene::Scene;

/// Extensions a figure can be written as.
pub const FIGURE_EXTS: [&str; 2] = ["png", "svg"];

/// Whether `path` names an SVG file.
pub fn is_svg(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
}

/// Writes `scene` as PNG or SVG (atomically, like every output).
pub fn write_scene(path: &Path, scene: &Scene) -> Result<(), OutputError> {
    if is_svg(path) {
        let svg = super::svg::to_svg(scene);
        output::write_atomic(path, |w| w.write_all(svg.as_bytes()))
    } else {
        let c = super::raster::rasterise(scene);
        output::write_png(path, &c.px, c.width as u32, c.height as u32)
    }
}

//! Writers that never leave a half-written file: each writes to a temporary file beside the
//! target and renames it into place.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

#[derive(Debug, Error)]
pub enum OutputError {
    /// An output path the user gave that cannot be used (exit code 2).
    #[error("{flag} {path}: {reason}")]
    BadPath {
        flag: String,
        path: String,
        reason: String,
    },
    #[error("writing {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl OutputError {
    pub fn is_input(&self) -> bool {
        matches!(self, OutputError::BadPath { .. })
    }
}

/// Checks, before any work, that `path` for `flag` has one of `exts` and that its folder exists
/// and can be written to.
pub fn check_output(flag: &str, path: &Path, exts: &[&str]) -> Result<(), OutputError> {
    let bad = |reason: String| OutputError::BadPath {
        flag: flag.into(),
        path: path.display().to_string(),
        reason,
    };
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !exts.iter().any(|e| e.eq_ignore_ascii_case(ext)) {
        return Err(bad(format!("the file must end in .{}", exts.join(" or ."))));
    }
    if path.is_dir() {
        return Err(bad("is a folder, not a file".into()));
    }
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(bad(format!("the folder {} does not exist", dir.display())));
    }
    tempfile::NamedTempFile::new_in(&dir).map_err(|e| {
        bad(format!(
            "the folder {} cannot be written to ({e})",
            dir.display()
        ))
    })?;
    Ok(())
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Writes through `fill` into a temporary file beside `path`, then renames it into place.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let io = |source| OutputError::Io {
        path: path.display().to_string(),
        source,
    };
    let mut tmp = tempfile::NamedTempFile::new_in(parent_dir(path)).map_err(io)?;
    {
        let mut w = BufWriter::with_capacity(1 << 20, tmp.as_file_mut());
        fill(&mut w).map_err(io)?;
        w.flush().map_err(io)?;
    }
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// RGBA8 pixels as PNG (fast compression: maps are large and mostly smooth).
pub fn write_png(path: &Path, rgba: &[u8], width: u32, height: u32) -> Result<(), OutputError> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    write_atomic(path, |w| {
        PngEncoder::new_with_quality(w, CompressionType::Fast, FilterType::Adaptive)
            .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
            .map_err(std::io::Error::other)
    })
}

/// float32 array of `shape`, C order.
pub fn write_npy(path: &Path, values: &[f32], shape: &[u64]) -> Result<(), OutputError> {
    use npyz::WriterBuilder;
    write_atomic(path, |w| {
        let mut npy = npyz::WriteOptions::new()
            .default_dtype()
            .shape(shape)
            .writer(w)
            .begin_nd()?;
        npy.extend(values.iter().copied())?;
        npy.finish()
    })
}

/// Pretty JSON.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), OutputError> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        writeln!(w)
    })
}

/// `path` with its extension replaced (`x.npy` -> `x.json`).
pub fn sibling(path: &Path, ext: &str) -> PathBuf {
    path.with_extension(ext)
}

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

/// A temporary file in the folder of `path`, created with the mode an ordinary file gets
/// (0666 less the umask) rather than tempfile's private 0600, since it becomes the output.
fn temp_beside(path: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let mut b = tempfile::Builder::new();
    b.prefix(".sweetspot-").suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(parent_dir(path))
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
    let mut tmp = temp_beside(path).map_err(io)?;
    {
        let mut w = BufWriter::with_capacity(1 << 20, tmp.as_file_mut());
        fill(&mut w).map_err(io)?;
        w.flush().map_err(io)?;
    }
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// RGBA8 pixels as PNG. Maps are opaque, so the alpha channel is dropped (RGB8), and rows are
/// filtered with Sub and compressed fast: large smooth maps encode in a fraction of the time
/// of adaptive filtering at a similar size.
pub fn write_png(path: &Path, rgba: &[u8], width: u32, height: u32) -> Result<(), OutputError> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    use rayon::prelude::*;
    const ROWS: usize = 64;
    let px = 4 * (width as usize).max(1);
    let opaque = rgba
        .par_chunks(px * ROWS)
        .all(|c| c.chunks_exact(4).all(|p| p[3] == 255));
    let (data, color) = if opaque {
        let mut rgb = vec![0u8; rgba.len() / 4 * 3];
        rgb.par_chunks_mut(px / 4 * 3 * ROWS)
            .zip(rgba.par_chunks(px * ROWS))
            .for_each(|(o, i)| {
                for (o, p) in o.chunks_exact_mut(3).zip(i.chunks_exact(4)) {
                    o.copy_from_slice(&p[..3]);
                }
            });
        (std::borrow::Cow::Owned(rgb), image::ExtendedColorType::Rgb8)
    } else {
        (
            std::borrow::Cow::Borrowed(rgba),
            image::ExtendedColorType::Rgba8,
        )
    };
    write_atomic(path, |w| {
        PngEncoder::new_with_quality(w, CompressionType::Fast, FilterType::Sub)
            .write_image(&data, width, height, color)
            .map_err(std::io::Error::other)
    })
}

/// The NPY (format 1.0) header for little-endian float32 of `shape`, C order, padded so the
/// data starts on a 64-byte boundary.
pub(crate) fn npy_header(shape: &[u64]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape_text}, }}");
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    dict.push('\n');
    let mut h = b"\x93NUMPY\x01\x00".to_vec();
    h.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h
}

/// float32 array of `shape`, C order (written in bulk: the values are already little-endian
/// f32 in memory on every target we build for).
pub fn write_npy(path: &Path, values: &[f32], shape: &[u64]) -> Result<(), OutputError> {
    write_atomic(path, |w| {
        w.write_all(&npy_header(shape))?;
        if cfg!(target_endian = "little") {
            w.write_all(bytemuck::cast_slice(values))
        } else {
            values
                .iter()
                .try_for_each(|v| w.write_all(&v.to_le_bytes()))
        }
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

//! Writers that never leave a half-written file: each writes to a temporary file beside the
//! target (named `.sweetspot-*.tmp`) and renames it into place.
//!
//! Groups. The files one command writes together (an .npy and its .json sidecar, a map's
//! image and data, the paper's folder, identify's plots) are staged inside [`group`]: every
//! file goes to its temporary first, and only when the command has written all of them are
//! they renamed, in the order they were written but JSON sidecars after the rest; the last
//! one (the sidecar, or the report: the group's marker) is renamed last and its old copy removed before the first
//! rename. So a reader that takes the marker as proof sees either the whole new group or no
//! group: the marker is never newer or older than the files it describes. On an error
//! nothing is renamed and the temporaries are removed; on SIGINT/SIGTERM/SIGHUP the
//! temporaries are removed (crate::process); after kill -9 only `.sweetspot-*.tmp` files
//! can remain. A target that is one of the command's inputs is refused.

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
    /// An output that would overwrite one of the command's inputs (exit code 2).
    #[error("{path}: is one of this command's inputs ({input}); give another output path")]
    OverInput { path: String, input: String },
    #[error("writing {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl OutputError {
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            OutputError::BadPath { .. } | OutputError::OverInput { .. }
        )
    }

    /// Whether this is a write to a closed pipe (stdout gone: a quiet end, not an error).
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, OutputError::Io { source, .. } if source.kind() == std::io::ErrorKind::BrokenPipe)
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
    if let Some(input) = crate::inputs::input_at(path) {
        return Err(bad(format!(
            "is one of this command's inputs ({}); give another output path",
            input.display()
        )));
    }
    crate::inputs::note_output(flag, path);
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(bad(format!("the folder {} does not exist", dir.display())));
    }
    writable_dir(&dir).map_err(|e| {
        bad(format!(
            "the folder {} cannot be written to ({e})",
            dir.display()
        ))
    })?;
    Ok(())
}

/// Whether files can be created in `dir`, asked without creating one.
fn writable_dir(dir: &Path) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::ffi::OsStrExt;
        let c = std::ffi::CString::new(dir.as_os_str().as_bytes())
            .map_err(|_| std::io::Error::other("the path holds a NUL byte"))?;
        // SAFETY: access() reads a NUL-terminated path and touches nothing else.
        if unsafe { libc::access(c.as_ptr(), libc::W_OK | libc::X_OK) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(())
    }
    #[cfg(not(target_os = "linux"))]
    {
        tempfile::NamedTempFile::new_in(dir).map(drop)
    }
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

/// A temporary written in full and its target, waiting for the group's commit.
struct Staged {
    tmp: tempfile::TempPath,
    target: PathBuf,
}

/// Removes staged temporaries (dropping a TempPath deletes its file).
fn discard(staged: Vec<Staged>) {
    for s in staged {
        crate::process::forget_temp(&s.tmp);
    }
}

/// The group being staged (None: each file is renamed into place when written).
static GROUP: std::sync::Mutex<Option<Vec<Staged>>> = std::sync::Mutex::new(None);

fn group_slot() -> std::sync::MutexGuard<'static, Option<Vec<Staged>>> {
    GROUP.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `write` (a command's writes) as one group (see the module's doc): nothing appears
/// unless `write` succeeds, then every file appears, the last one written last. Nested
/// groups join the outer one.
pub fn group<T, E: From<OutputError>>(write: impl FnOnce() -> Result<T, E>) -> Result<T, E> {
    {
        let mut slot = group_slot();
        if slot.is_some() {
            drop(slot);
            return write();
        }
        *slot = Some(Vec::new());
    }
    // Clears the slot (and removes the staged temporaries) on an error or a panic.
    struct Reset;
    impl Drop for Reset {
        fn drop(&mut self) {
            let staged = group_slot().take();
            discard(staged.unwrap_or_default());
        }
    }
    let reset = Reset;
    let value = write()?;
    let staged = group_slot().take().unwrap_or_default();
    drop(reset);
    commit(staged)?;
    Ok(value)
}

/// Renames staged files into place in order, the marker (last) last, with signals held off.
fn commit(mut staged: Vec<Staged>) -> Result<(), OutputError> {
    // JSON sidecars last (stable: the rest keep their write order).
    staged.sort_by_key(|s| {
        s.target
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    });
    crate::process::with_temps_held(|temps| {
        if staged.len() > 1 {
            if let Some(last) = staged.last() {
                // The old marker goes first: a stop part-way then leaves no marker at all.
                let _ = std::fs::remove_file(&last.target);
            }
        }
        let mut rest = staged.into_iter();
        for Staged { tmp, target } in rest.by_ref() {
            let path = tmp.to_path_buf();
            let r = tmp.persist(&target);
            temps.retain(|p| p != &path);
            if let Err(e) = r {
                let _ = std::fs::remove_file(&path);
                for s in rest {
                    temps.retain(|p| p != &*s.tmp);
                }
                return Err(OutputError::Io {
                    path: target.display().to_string(),
                    source: e.error,
                });
            }
        }
        Ok(())
    })?;
    Ok(())
}

/// Writes through `fill` into a temporary file beside `path`, then renames it into place
/// (inside a [`group`]: when the group commits).
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let io = |source| OutputError::Io {
        path: path.display().to_string(),
        source,
    };
    if let Some(input) = crate::inputs::input_at(path) {
        return Err(OutputError::OverInput {
            path: path.display().to_string(),
            input: input.display().to_string(),
        });
    }
    // Created and noted under one lock, so that a signal removes it or comes after it.
    let mut tmp = crate::process::with_temps_held(|temps| {
        let t = temp_beside(path)?;
        temps.push(t.path().to_path_buf());
        std::io::Result::Ok(t)
    })
    .map_err(io)?;
    let staged = Staged {
        target: path.to_path_buf(),
        tmp: {
            let filled = {
                let mut w = BufWriter::with_capacity(1 << 20, tmp.as_file_mut());
                fill(&mut w).and_then(|()| w.flush())
            };
            let tmp = tmp.into_temp_path();
            if let Err(e) = filled {
                crate::process::forget_temp(&tmp);
                return Err(io(e));
            }
            tmp
        },
    };
    let mut slot = group_slot();
    match slot.as_mut() {
        Some(list) => {
            list.push(staged);
            Ok(())
        }
        None => {
            drop(slot);
            commit(vec![staged])
        }
    }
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

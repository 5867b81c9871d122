//! The files a command reads, noted as they are opened, so that no output can overwrite one
//! of them (render::output refuses such a target before anything is written).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

static INPUTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Output paths already checked (render::output::check_output), with their flags.
static OUTPUTS: Mutex<Vec<(String, PathBuf)>> = Mutex::new(Vec::new());

/// Notes `path` as an input of this run; an error when it is one of the outputs already
/// given (the message names the output's flag).
pub fn note(path: &Path) -> std::io::Result<()> {
    let outputs = OUTPUTS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((flag, _)) = outputs.iter().find(|(_, o)| same_file(o, path)) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("it is also the output {flag}; give another output path"),
        ));
    }
    let mut list = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    if !list.iter().any(|p| p == path) {
        list.push(path.to_path_buf());
    }
    Ok(())
}

/// Notes `path` as the output of `flag` (checked against the inputs read after it).
pub fn note_output(flag: &str, path: &Path) {
    let mut list = OUTPUTS.lock().unwrap_or_else(|e| e.into_inner());
    list.push((flag.to_string(), path.to_path_buf()));
}

/// Reads an input file as text, noting it.
pub fn read_to_string(path: &Path) -> std::io::Result<String> {
    note(path)?;
    std::fs::read_to_string(path)
}

/// Opens an input file, noting it.
pub fn open(path: &Path) -> std::io::Result<std::fs::File> {
    note(path)?;
    std::fs::File::open(path)
}

/// The noted input that `path` names (the same file, whatever the spelling), if any.
pub fn input_at(path: &Path) -> Option<PathBuf> {
    let list = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    list.iter().find(|p| same_file(p, path)).cloned()
}

/// Whether two paths name one existing file (device and inode on unix).
pub fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        match (a.canonicalize(), b.canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

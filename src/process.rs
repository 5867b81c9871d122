//! What the process does at its edges: lines on stdout and stderr that never panic, and the
//! temporary files it has not yet renamed into place, removed on SIGINT, SIGTERM and SIGHUP
//! and on a quiet exit.
//!
//! Closed stdout (`sweetspot ... | head -1`): the first line that cannot be written ends the
//! process quietly with status 0 after removing its temporaries, as ripgrep does; nothing is
//! printed and no output file of the command appears. A closed stderr is ignored (there is
//! nowhere left to report to).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporaries written but not yet renamed into place.
static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn temps() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    TEMPS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Forgets a temporary (renamed into place or removed).
pub fn forget_temp(path: &Path) {
    temps().retain(|p| p != path);
}

/// Runs `f` (renames of temporaries into place) on the list of temporaries while no signal
/// can remove them, so that a group of renames completes before the process stops.
pub fn with_temps_held<T>(f: impl FnOnce(&mut Vec<PathBuf>) -> T) -> T {
    let mut held = temps();
    f(&mut held)
}

/// Removes the temporaries; the returned guard keeps new ones from being noted (hold it
/// until the process ends).
fn remove_temps() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    let mut list = temps();
    for p in list.drain(..) {
        let _ = std::fs::remove_file(p);
    }
    list
}

/// Ends the process with `code` after removing its temporaries.
pub fn exit_clean(code: i32) -> ! {
    let _held = remove_temps();
    std::process::exit(code)
}

/// One formatted piece on stdout; a closed pipe ends the process quietly (status 0), any
/// other write error with status 1.
pub fn stdout_fmt(args: std::fmt::Arguments, newline: bool) {
    let mut out = std::io::stdout().lock();
    let r = out.write_fmt(args).and_then(|()| {
        if newline {
            out.write_all(b"\n")
        } else {
            Ok(())
        }
    });
    if let Err(e) = r {
        stdout_failed(&e);
    }
}

/// What a failed write to stdout does: quiet status 0 for a closed pipe, else status 1.
pub fn stdout_failed(e: &std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        exit_clean(0);
    }
    let _ = writeln!(std::io::stderr(), "error: writing to stdout: {e}");
    exit_clean(1)
}

/// One formatted piece on stderr; errors are ignored.
pub fn stderr_fmt(args: std::fmt::Arguments, newline: bool) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_fmt(args).and_then(|()| {
        if newline {
            err.write_all(b"\n")
        } else {
            Ok(())
        }
    });
}

/// A line on stdout (as `println!`, without its panic on a closed pipe).
#[macro_export]
macro_rules! outln {
    () => { $crate::process::stdout_fmt(format_args!(""), true) };
    ($($t:tt)*) => { $crate::process::stdout_fmt(format_args!($($t)*), true) };
}

/// Text on stdout (as `print!`, without its panic on a closed pipe).
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => { $crate::process::stdout_fmt(format_args!($($t)*), false) };
}

/// A line on stderr (as `eprintln!`, without its panic on a closed pipe).
#[macro_export]
macro_rules! errln {
    () => { $crate::process::stderr_fmt(format_args!(""), true) };
    ($($t:tt)*) => { $crate::process::stderr_fmt(format_args!($($t)*), true) };
}

/// Text on stderr (as `eprint!`).
#[macro_export]
macro_rules! err {
    ($($t:tt)*) => { $crate::process::stderr_fmt(format_args!($($t)*), false) };
}

/// SIGINT, SIGTERM and SIGHUP remove the temporaries and then end the process by the same
/// signal (its default action). Call first in `main`, before any thread starts: the signals
/// are blocked in every thread and taken by one that waits for them.
pub fn install_signal_cleanup() {
    #[cfg(target_os = "linux")]
    // SAFETY: plain libc calls on a local signal set; the mask is changed before any other
    // thread exists, and the waiting thread only calls async-signal-free code after sigwait.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::sigaddset(&mut set, s);
        }
        if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
            return;
        }
        let waiter = std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || {
                let mut sig: libc::c_int = 0;
                while libc::sigwait(&set, &mut sig) != 0 {}
                let _held = remove_temps();
                // The default action of the signal, so the parent sees how it ended.
                libc::signal(sig, libc::SIG_DFL);
                let mut one: libc::sigset_t = std::mem::zeroed();
                libc::sigemptyset(&mut one);
                libc::sigaddset(&mut one, sig);
                libc::pthread_sigmask(libc::SIG_UNBLOCK, &one, std::ptr::null_mut());
                libc::raise(sig);
                std::process::exit(128 + sig);
            });
        if waiter.is_err() {
            libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
        }
    }
}

//! Progress on stderr for long work: drawn only when stderr is a terminal and the command
//! is not printing JSON, and only once the work has taken more than about a second.

use std::io::IsTerminal;
use std::sync::mpsc;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How long work runs before its progress is shown.
const DELAY: Duration = Duration::from_millis(900);

/// Whether progress may be drawn: stderr is a terminal and stdout is not JSON.
pub fn allowed(json: bool) -> bool {
    !json && std::io::stderr().is_terminal()
}

/// A progress bar (or spinner, for work of unknown length) that appears after `DELAY`.
pub struct Progress {
    indicator: ProgressBar,
    stop: Option<(mpsc::Sender<()>, std::thread::JoinHandle<()>)>,
}

impl Progress {
    /// Steps of known number (`len`), or a spinner when `len` is None.
    pub fn new(len: Option<u64>, message: &str, allowed: bool) -> Progress {
        let indicator = match len {
            Some(n) => ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::hidden())
                .with_style(
                    ProgressStyle::with_template(
                        "{msg:30} [{bar:30}] {pos}/{len} {elapsed}, about {eta} left",
                    )
                    .expect("template")
                    .progress_chars("=> "),
                ),
            None => ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden()).with_style(
                ProgressStyle::with_template("{spinner} {msg} {elapsed}").expect("template"),
            ),
        };
        indicator.set_message(message.to_string());
        if !allowed {
            return Progress {
                indicator,
                stop: None,
            };
        }
        let (tx, rx) = mpsc::channel::<()>();
        let shown = indicator.clone();
        let handle = std::thread::spawn(move || {
            if rx.recv_timeout(DELAY) == Err(mpsc::RecvTimeoutError::Timeout) {
                shown.set_draw_target(ProgressDrawTarget::stderr());
                shown.enable_steady_tick(Duration::from_millis(120));
            }
        });
        Progress {
            indicator,
            stop: Some((tx, handle)),
        }
    }

    pub fn inc(&self) {
        self.indicator.inc(1);
    }

    /// Runs `work` while the bar follows `done` (steps done so far, read every 200 ms).
    pub fn following<T: Send>(
        &self,
        done: &std::sync::atomic::AtomicUsize,
        work: impl FnOnce() -> T + Send,
    ) -> T {
        use std::sync::atomic::{AtomicBool, Ordering};
        // Not drawn: nothing to follow.
        if self.stop.is_none() {
            return work();
        }
        let finished = AtomicBool::new(false);
        std::thread::scope(|sc| {
            let watcher = sc.spawn(|| {
                while !finished.load(Ordering::Relaxed) {
                    self.indicator
                        .set_position(done.load(Ordering::Relaxed) as u64);
                    std::thread::park_timeout(Duration::from_millis(200));
                }
            });
            let out = work();
            finished.store(true, Ordering::Relaxed);
            watcher.thread().unpark();
            out
        })
    }

    pub fn message(&self, m: &str) {
        self.indicator.set_message(m.to_string());
    }

    /// Removes the progress bar from the terminal.
    pub fn finish(mut self) {
        self.close();
    }

    fn close(&mut self) {
        if let Some((tx, h)) = self.stop.take() {
            let _ = tx.send(());
            let _ = h.join();
        }
        self.indicator.finish_and_clear();
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.close();
    }
}

//! The progress of a long command on stderr: a spinner on a terminal, else a line every few
//! seconds.

use crate::report::{eprint_line, Log};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// The progress of a long command on stderr (not with `--quiet`): a spinner naming the phase
/// when stderr is a terminal; otherwise (a pipe, a log file) one line
/// `vcvt COMMAND: PHASE, T s` every [`progress_interval`] (2 s; the environment variable
/// `VCVT_PROGRESS_INTERVAL` sets it in seconds), from a thread of its own, so that a long
/// clip or a long optimisation is never silent. Stopped (and the spinner cleared) when dropped.
pub(crate) struct Progress {
    bar: Option<ProgressBar>,
    lines: Option<Ticker>,
}

/// The interval of the progress lines: `VCVT_PROGRESS_INTERVAL` seconds (a number above 0),
/// else 2 s.
pub(crate) fn progress_interval() -> Duration {
    std::env::var("VCVT_PROGRESS_INTERVAL")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s > 0.0 && *s < 1e6)
        .map_or(Duration::from_secs(2), Duration::from_secs_f64)
}

/// The state the progress lines are printed from.
pub(crate) struct TickState {
    /// The current phase.
    msg: String,
    /// Set when the command is done.
    done: bool,
}

/// The thread of the progress lines.
pub(crate) struct Ticker {
    shared: std::sync::Arc<(std::sync::Mutex<TickState>, std::sync::Condvar)>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Ticker {
    pub(crate) fn start(command: &'static str) -> Option<Ticker> {
        let shared = std::sync::Arc::new((
            std::sync::Mutex::new(TickState {
                msg: String::new(),
                done: false,
            }),
            std::sync::Condvar::new(),
        ));
        let state = shared.clone();
        let interval = progress_interval();
        let t0 = Instant::now();
        let thread = std::thread::Builder::new()
            .name("vcvt-progress".into())
            .spawn(move || {
                let (lock, cv) = &*state;
                let Ok(mut st) = lock.lock() else { return };
                let mut next = t0 + interval;
                while !st.done {
                    let now = Instant::now();
                    if now < next {
                        match cv.wait_timeout(st, next - now) {
                            Ok((g, _)) => st = g,
                            Err(_) => return,
                        }
                        continue;
                    }
                    if !st.msg.is_empty() {
                        let secs = t0.elapsed().as_secs_f64();
                        eprint_line(&format!("vcvt {command}: {}, {secs:.1} s", st.msg));
                    }
                    next = now + interval;
                }
            })
            .ok()?;
        Some(Ticker {
            shared,
            thread: Some(thread),
        })
    }

    pub(crate) fn set(&self, msg: String) {
        if let Ok(mut st) = self.shared.0.lock() {
            st.msg = msg;
        }
    }

    /// Runs `f` with the lines held back (no line in the middle of its output).
    pub(crate) fn hold<R>(&self, f: impl FnOnce() -> R) -> R {
        let _guard = self.shared.0.lock();
        f()
    }
}

impl Drop for Ticker {
    fn drop(&mut self) {
        if let Ok(mut st) = self.shared.0.lock() {
            st.done = true;
        }
        self.shared.1.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Progress {
    /// The progress of `log`'s command (nothing with `--quiet`).
    pub(crate) fn new(log: &Log) -> Progress {
        if log.quiet {
            return Progress::silent();
        }
        if !std::io::stderr().is_terminal() {
            return Progress {
                bar: None,
                lines: Ticker::start(log.command),
            };
        }
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} [{elapsed}]") {
            bar.set_style(style);
        }
        bar.enable_steady_tick(Duration::from_millis(120));
        Progress {
            bar: Some(bar),
            lines: None,
        }
    }

    /// No progress at all.
    pub(crate) fn silent() -> Progress {
        Progress {
            bar: None,
            lines: None,
        }
    }

    /// Shows `msg` as the current phase.
    pub(crate) fn phase(&self, msg: String) {
        if let Some(bar) = &self.bar {
            bar.set_message(msg);
        } else if let Some(t) = &self.lines {
            t.set(msg);
        }
    }

    /// Runs `f` (which prints to stderr) with the spinner hidden.
    pub(crate) fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        match (&self.bar, &self.lines) {
            (Some(bar), _) => bar.suspend(f),
            (None, Some(t)) => t.hold(f),
            (None, None) => f(),
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

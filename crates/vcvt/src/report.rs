//! How a command reports: its failure (and exit status), log lines, the JSON summary.

use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// How a command failed.
pub(crate) enum Failure {
    /// Bad input: exit status 2.
    Input(String),
    /// Anything else: exit status 1.
    Other(String),
    /// Stdout was closed by its reader (`vcvt sample ... | head -1`): exit status 0 without a
    /// message, like other Unix tools.
    BrokenPipe,
}

/// The failure of a write to stdout: [`Failure::BrokenPipe`] when the reader went away.
pub(crate) fn stdout_failure(e: &std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Failure::BrokenPipe
    } else {
        Failure::Other(format!("cannot write to stdout: {}", mesh_io::io_reason(e)))
    }
}

/// Writes one line to stderr, ignoring a closed stderr (never panics).
pub(crate) fn eprint_line(msg: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{msg}");
}

pub(crate) struct Log {
    pub(crate) quiet: bool,
    /// The subcommand (`cvt`, `clip`, ...), for the progress lines.
    pub(crate) command: &'static str,
}

impl Log {
    pub(crate) fn info(&self, msg: &str) {
        if !self.quiet {
            eprint_line(&format!("vcvt: {msg}"));
        }
    }
    pub(crate) fn warn(&self, msg: &str) {
        if !self.quiet {
            eprint_line(&format!("vcvt: warning: {msg}"));
        }
    }
}

/// Prints one JSON object on one line to stdout.
pub(crate) fn print_json(value: &impl Serialize) -> Result<(), Failure> {
    let line =
        serde_json::to_string(value).map_err(|e| Failure::Other(format!("cannot encode: {e}")))?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}")
        .and_then(|()| out.flush())
        .map_err(|e| stdout_failure(&e))
}

pub(crate) fn write_failure(path: &Path, e: &std::io::Error) -> Failure {
    Failure::Other(format!(
        "cannot write {}: {}",
        path.display(),
        mesh_io::io_reason(e)
    ))
}

//! `vcvt cvt --trace F.csv`: the optimisation's convergence, one CSV line per iteration.

use crate::report::{write_failure, Failure};
use cvt_opt::Progress as Step;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The trace's header: iteration and clips count from the run's start (across the levels of
/// a hierarchical run), seconds since the run's start, then the iterate's energy, Gmean and
/// `||g|| / ||X||`.
pub(crate) const HEADER: &str = "iteration,clips,seconds,energy,g_mean,grad_rel";

/// An open trace file.
pub(crate) struct Trace {
    path: PathBuf,
    out: BufWriter<File>,
    start: Instant,
    /// The level of the last line and its step's counts (the next level's counts add to them).
    last: Option<(Option<usize>, usize, usize)>,
    /// Iterations and clips of the levels before the current one.
    before: (usize, usize),
    /// The first write error, reported by [`Trace::finish`].
    failed: Option<std::io::Error>,
}

impl Trace {
    /// Creates `path` and writes the header (a bad path fails before the work starts);
    /// `start`: the run's start.
    pub(crate) fn create(path: &Path, start: Instant) -> Result<Trace, Failure> {
        let file = File::create(path).map_err(|e| write_failure(path, &e))?;
        let mut out = BufWriter::new(file);
        writeln!(out, "{HEADER}").map_err(|e| write_failure(path, &e))?;
        Ok(Trace {
            path: path.to_path_buf(),
            out,
            start,
            last: None,
            before: (0, 0),
            failed: None,
        })
    }

    /// One line for the step `p` of `level` (`None`: a single-level run).
    pub(crate) fn record(&mut self, level: Option<usize>, p: &Step) {
        if let Some((l, iters, clips)) = self.last {
            if l != level {
                self.before = (self.before.0 + iters, self.before.1 + clips);
            }
        }
        self.last = Some((level, p.iter, p.evals));
        if self.failed.is_some() {
            return;
        }
        let written = writeln!(
            self.out,
            "{},{},{:.6},{:e},{:e},{:e}",
            self.before.0 + p.iter,
            self.before.1 + p.evals,
            self.start.elapsed().as_secs_f64(),
            p.energy,
            p.g_mean,
            p.grad_rel
        );
        self.failed = written.err();
    }

    /// Flushes the file; the first write error, as a failure naming the file.
    pub(crate) fn finish(mut self) -> Result<(), Failure> {
        if let Some(e) = self.failed.take() {
            return Err(write_failure(&self.path, &e));
        }
        self.out.flush().map_err(|e| write_failure(&self.path, &e))
    }
}

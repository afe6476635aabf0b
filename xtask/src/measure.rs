//! Running a child process while recording its peak resident memory (`ru_maxrss` via `wait4`).

use std::io::{self, BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Command, Stdio};
use std::thread;
use std::time::{Duration, Instant};

/// What a measured child did.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Exit code, `None` when killed by a signal (or by our timeout).
    pub code: Option<i32>,
    /// The signal that ended it, if any.
    pub signal: Option<i32>,
    /// Whether we killed it for running past the timeout.
    pub timed_out: bool,
    /// Everything it wrote to stdout.
    pub stdout: String,
    /// Everything it wrote to stderr.
    pub stderr: String,
    /// Peak resident set size of the child, bytes (Linux reports `ru_maxrss` in KiB).
    pub maxrss_bytes: u64,
    /// Wall time from spawn to reap, seconds (includes start-up and input parsing).
    pub wall_s: f64,
}

impl Measured {
    /// Exited normally with status 0.
    pub fn success(&self) -> bool {
        self.code == Some(0)
    }

    /// A one-line account of how it ended.
    pub fn describe_exit(&self) -> String {
        match (self.timed_out, self.code, self.signal) {
            (true, _, _) => "killed after the timeout".to_string(),
            (_, Some(c), _) => format!("exit code {c}"),
            (_, None, Some(s)) => format!("killed by signal {s}"),
            _ => "unknown exit".to_string(),
        }
    }
}

fn pump<R: Read + Send + 'static>(
    r: R,
    prefix: Option<&'static str>,
) -> thread::JoinHandle<String> {
    thread::spawn(move || {
        let mut all = String::new();
        let mut reader = BufReader::new(r);
        let mut line = Vec::new();
        loop {
            line.clear();
            match reader.read_until(b'\n', &mut line) {
                Ok(0) | Err(_) => break,
                Ok(_) => {
                    let s = String::from_utf8_lossy(&line);
                    if let Some(p) = prefix {
                        eprint!("{p}{s}");
                        if !s.ends_with('\n') {
                            eprintln!();
                        }
                    }
                    all.push_str(&s);
                }
            }
        }
        all
    })
}

/// Runs `prog args...` in `cwd`, echoing its output (prefixed) to stderr when `echo` is set,
/// killing it after `timeout`, and returns its output, exit status and peak RSS.
pub fn run(
    prog: &Path,
    args: &[String],
    cwd: &Path,
    timeout: Duration,
    echo: bool,
) -> io::Result<Measured> {
    let start = Instant::now();
    let mut child = Command::new(prog)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    let out = pump(
        child.stdout.take().expect("piped"),
        echo.then_some("    | "),
    );
    let err = pump(
        child.stderr.take().expect("piped"),
        echo.then_some("    ! "),
    );
    let pid = child.id() as libc::pid_t;

    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain old data; all-zero is a valid value.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let mut timed_out = false;
    loop {
        // SAFETY: `pid` is our own unreaped child (std never waits on it: we do not call
        // `child.wait()`), and both out-pointers are valid for the duration of the call.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut ru) };
        if r == pid {
            break;
        }
        if r == -1 {
            let e = io::Error::last_os_error();
            if e.kind() == io::ErrorKind::Interrupted {
                continue;
            }
            return Err(e);
        }
        if !timed_out && start.elapsed() > timeout {
            timed_out = true;
            // SAFETY: the child is not yet reaped, so `pid` still names it.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
        thread::sleep(Duration::from_millis(10));
    }
    let wall_s = start.elapsed().as_secs_f64();
    drop(child); // already reaped by wait4; dropping a Child neither waits nor kills
    let stdout = out.join().unwrap_or_default();
    let stderr = err.join().unwrap_or_default();
    let (code, signal) = if libc::WIFEXITED(status) {
        (Some(libc::WEXITSTATUS(status)), None)
    } else if libc::WIFSIGNALED(status) {
        (None, Some(libc::WTERMSIG(status)))
    } else {
        (None, None)
    };
    Ok(Measured {
        code,
        signal,
        timed_out,
        stdout,
        stderr,
        maxrss_bytes: ru.ru_maxrss.max(0) as u64 * 1024,
        wall_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn captures_output_status_and_memory() {
        let sh = Path::new("/bin/sh");
        let cwd = std::env::temp_dir();
        let args = vec![
            "-c".to_string(),
            "echo hello; echo oops >&2; exit 3".to_string(),
        ];
        let m = run(sh, &args, &cwd, Duration::from_secs(30), false).unwrap();
        assert_eq!(m.code, Some(3));
        assert!(!m.success());
        assert_eq!(m.stdout, "hello\n");
        assert_eq!(m.stderr, "oops\n");
        assert!(m.maxrss_bytes > 0);
    }

    #[test]
    fn kills_after_the_timeout() {
        let sh = Path::new("/bin/sh");
        let cwd = std::env::temp_dir();
        let args = vec!["-c".to_string(), "exec sleep 30".to_string()];
        let m = run(sh, &args, &cwd, Duration::from_millis(200), false).unwrap();
        assert!(m.timed_out);
        assert_eq!(m.signal, Some(libc::SIGKILL));
        assert!(m.wall_s < 10.0);
    }
}

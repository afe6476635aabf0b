//! Helpers shared by the benchmarks: paths, the quiet-machine wait, medians and ratios,
//! PASS/FAIL targets and the markdown table.

use std::cell::RefCell;
use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::Serialize;

use crate::measure::Measured;

/// The error type of the benchmark drivers: any error, shown with `Display`.
pub type Result<T> = std::result::Result<T, Box<dyn Error>>;

/// The workspace root (the folder above `xtask/`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

/// `dir` made absolute against the workspace root `root` (an absolute `dir` is kept).
pub fn under_root(root: &Path, dir: &Path) -> PathBuf {
    if dir.is_absolute() {
        dir.to_path_buf()
    } else {
        root.join(dir)
    }
}

/// The cargo that runs us (`$CARGO`), else `cargo` from the `PATH`.
pub fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string())
}

/// The workspace's target directory (`$CARGO_TARGET_DIR`, relative to `root`, else `root/target`).
pub fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| under_root(root, &p))
        .unwrap_or_else(|| root.join("target"))
}

/// Is `src` newer than `bin` (both exist and `src`'s modification time is later)? Decides
/// whether a peer program must be rebuilt.
pub fn newer(src: &Path, bin: &Path) -> bool {
    let m = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    matches!((m(src), m(bin)), (Some(s), Some(b)) if s > b)
}

/// Runs the compiler command `cc`, which writes the peer program built from `src` to `tmp`,
/// and moves `tmp` to `bin` (so that an interrupted build never leaves a half-written `bin`).
/// A failed build is an error naming `src`, the exit status, the first five error lines and
/// `hint` (what to install), and leaves no `tmp` behind.
pub fn compile_peer(
    cc: &mut Command,
    src: &Path,
    tmp: &Path,
    bin: &Path,
    hint: &str,
) -> Result<()> {
    let out = cc.output()?;
    if !out.status.success() {
        let _ = std::fs::remove_file(tmp);
        return Err(format!(
            "building {} failed ({}): {}\n({hint})",
            src.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .filter(|l| l.contains("error"))
                .take(5)
                .collect::<Vec<_>>()
                .join("\n")
        )
        .into());
    }
    std::fs::rename(tmp, bin)?;
    Ok(())
}

/// Is the Debian package `pkg` installed (`dpkg -s` succeeds)?
pub fn dpkg_has(sh: &xshell::Shell, pkg: &str) -> bool {
    xshell::cmd!(sh, "dpkg -s {pkg}")
        .quiet()
        .ignore_stdout()
        .ignore_stderr()
        .run()
        .is_ok()
}

/// `1M`, `250k` or the plain number: the short size in the names of the point sets.
pub fn human(n: usize) -> String {
    if n % 1_000_000 == 0 {
        format!("{}M", n / 1_000_000)
    } else if n % 1000 == 0 {
        format!("{}k", n / 1000)
    } else {
        n.to_string()
    }
}

/// The number in `s` right after the first `key` (digits, `.`, `-` and `e`), parsed.
pub fn num_after<T: std::str::FromStr>(s: &str, key: &str) -> Option<T> {
    let i = s.find(key)? + key.len();
    let rest = &s[i..];
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .unwrap_or(rest.len());
    rest[..end].parse().ok()
}

/// Median (upper median for even counts, as the CGAL program does).
pub fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    Some(s[s.len() / 2])
}

/// Seconds with three decimals, `n/a` for `None`.
pub fn fmt_s(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".to_string(), |x| format!("{x:.3}"))
}

/// A ratio as `0.76x`, `n/a` for `None`.
pub fn fmt_ratio(v: Option<f64>) -> String {
    v.map_or_else(|| "n/a".to_string(), |x| format!("{x:.2}x"))
}

/// `a / b` when both exist and `b > 0`.
pub fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    }
}

/// Two decimals from 0.1 up, three significant digits down to 1e-4, else scientific.
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (0.1..1e9).contains(&a) {
        format!("{v:.2}")
    } else if a >= 1e-4 {
        let decimals = (2.0 - a.log10().floor()) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.2e}")
    }
}

/// The first non-blank line of `s`, trimmed and cut at 160 characters.
pub fn first_line(s: &str) -> String {
    let l = s
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .trim();
    if l.chars().count() > 160 {
        format!("{}...", l.chars().take(160).collect::<String>())
    } else {
        l.to_string()
    }
}

/// `what: exit code 3 (first line of its stderr)` for a failed child.
pub fn failure_note(m: &Measured, what: &str) -> String {
    let why = first_line(&m.stderr);
    if why.is_empty() {
        format!("{what}: {}", m.describe_exit())
    } else {
        format!("{what}: {} ({why})", m.describe_exit())
    }
}

/// Set in the release child that a debug xtask starts (stops a loop if that is a debug build).
const RELEASE_CHILD_ENV: &str = "XTASK_BENCH_RELEASE_CHILD";

/// Re-runs this command from a release build of xtask, when this one is a debug build.
pub fn rerun_in_release(root: &Path) -> Result<()> {
    if std::env::var_os(RELEASE_CHILD_ENV).is_some() {
        return Err(
            "xtask is still a debug build in the release child (is debug-assertions set \
                    for the release profile?): refusing to time"
                .into(),
        );
    }
    let cargo = cargo();
    eprintln!(
        "xtask is a debug build: the timings need release; re-running as \
         `{cargo} run --release -p xtask -- ...`"
    );
    let st = Command::new(&cargo)
        .current_dir(root)
        .args(["run", "--release", "-p", "xtask", "--"])
        .args(std::env::args_os().skip(1))
        .env(RELEASE_CHILD_ENV, "1")
        .status()?;
    if st.success() {
        Ok(())
    } else {
        Err(format!("the release run failed ({st})").into())
    }
}

/// One target's verdict, as printed and as written to the JSON report.
#[derive(Debug, Clone, Serialize)]
pub struct TargetResult {
    /// What is required, in words (the comparison is part of the words).
    pub target: String,
    /// The measured value (`None`: not measured).
    pub value: Option<f64>,
    /// The bound the value is held to.
    pub limit: f64,
    /// `PASS`, `FAIL` or `n/a`.
    pub status: &'static str,
}

fn verdict(
    target: String,
    value: Option<f64>,
    limit: f64,
    ok: fn(f64, f64) -> bool,
) -> TargetResult {
    let status = match value {
        None => "n/a",
        Some(v) if ok(v, limit) => "PASS",
        Some(_) => "FAIL",
    };
    TargetResult {
        target,
        value,
        limit,
        status,
    }
}

/// PASS when `value <= limit`.
pub fn target(name: String, value: Option<f64>, limit: f64) -> TargetResult {
    verdict(name, value, limit, |v, l| v <= l)
}

/// PASS when `value < limit` (strictly).
pub fn target_below(name: String, value: Option<f64>, limit: f64) -> TargetResult {
    verdict(name, value, limit, |v, l| v < l)
}

/// PASS when `value >= limit`.
pub fn target_at_least(name: String, value: Option<f64>, limit: f64) -> TargetResult {
    verdict(name, value, limit, |v, l| v >= l)
}

/// The `targets:` block: one `  PASS  name  (value v, limit l)` line per target.
pub fn format_targets(targets: &[TargetResult]) -> String {
    let mut s = String::from("\ntargets:\n");
    for t in targets {
        let v = t.value.map_or_else(|| "n/a".to_string(), fmt_num);
        let limit = if t.limit != 0.0 && t.limit.abs() < 1e-4 {
            format!("{:e}", t.limit)
        } else {
            t.limit.to_string()
        };
        let _ = writeln!(
            s,
            "  {:<4}  {}  (value {v}, limit {limit})",
            t.status, t.target
        );
    }
    s
}

/// A markdown table: the first column left-aligned, the others right-aligned, padded to the
/// widest cell. Rows shorter than the header are padded with empty cells.
pub fn markdown_table(header: &[String], rows: &[Vec<String>]) -> String {
    let n = header.len();
    let mut w = vec![0usize; n];
    for row in std::iter::once(header).chain(rows.iter().map(Vec::as_slice)) {
        for (i, c) in row.iter().take(n).enumerate() {
            w[i] = w[i].max(c.len());
        }
    }
    let mut s = String::new();
    let line = |s: &mut String, row: &[String]| {
        let cells: Vec<String> = (0..n)
            .map(|i| {
                let c = row.get(i).map_or("", String::as_str);
                if i == 0 {
                    format!("{c:<width$}", width = w[i])
                } else {
                    format!("{c:>width$}", width = w[i])
                }
            })
            .collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    };
    line(&mut s, header);
    let _ = writeln!(
        s,
        "|{}|",
        w.iter()
            .enumerate()
            .map(|(i, &x)| if i == 0 {
                format!(":{}", "-".repeat(x + 1))
            } else {
                format!("{}:", "-".repeat(x + 1))
            })
            .collect::<Vec<_>>()
            .join("|")
    );
    for r in rows {
        line(&mut s, r);
    }
    s
}

/// Waits for an idle machine before a timing with `../shared/anchors/waitquiet.sh`, and
/// remembers the waits that gave up on a busy machine.
#[derive(Debug)]
pub struct QuietWait {
    script: PathBuf,
    enabled: bool,
    busy: RefCell<Vec<String>>,
}

impl QuietWait {
    /// The wait of the workspace at `root`; `enabled: false` (`--no-wait`) never waits.
    pub fn new(root: &Path, enabled: bool) -> Self {
        Self {
            script: root.join("../shared/anchors/waitquiet.sh"),
            enabled,
            busy: RefCell::default(),
        }
    }

    /// Waits (up to 60 s) until the machine is at least 90 % idle, when the script exists;
    /// remembers it when the machine stayed busy. `before` names what is timed next.
    pub fn wait(&self, before: &str) {
        if !self.enabled || !self.script.exists() {
            return;
        }
        let Ok(out) = Command::new("bash").arg(&self.script).arg("60").output() else {
            return;
        };
        let text = String::from_utf8_lossy(&out.stdout);
        let line = text.trim();
        eprintln!("  {line}");
        if let Some(idle) = num_after::<u32>(line, "idle=") {
            if idle < 90 {
                self.busy
                    .borrow_mut()
                    .push(format!("machine busy before {before}: {line}"));
            }
        }
    }

    /// The busy-machine notes since the last call (and forgets them).
    pub fn take_busy(&self) -> Vec<String> {
        std::mem::take(&mut *self.busy.borrow_mut())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_targets() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[]), None);
        assert_eq!(target("t".into(), Some(0.5), 0.6).status, "PASS");
        assert_eq!(target("t".into(), Some(0.6), 0.6).status, "PASS");
        assert_eq!(target("t".into(), Some(0.7), 0.6).status, "FAIL");
        assert_eq!(target("t".into(), None, 0.6).status, "n/a");
        assert_eq!(target_below("t".into(), Some(0.6), 0.6).status, "FAIL");
        assert_eq!(target_below("t".into(), Some(0.5), 0.6).status, "PASS");
        assert_eq!(
            target_at_least("t".into(), Some(100.0), 100.0).status,
            "PASS"
        );
        assert_eq!(
            target_at_least("t".into(), Some(99.0), 100.0).status,
            "FAIL"
        );
        assert_eq!(target_at_least("t".into(), None, 100.0).status, "n/a");
        assert_eq!(ratio(Some(1.0), None), None);
        assert_eq!(ratio(Some(1.0), Some(0.0)), None);
        assert_eq!(ratio(Some(1.0), Some(2.0)), Some(0.5));
    }

    #[test]
    fn numbers_and_tables() {
        assert_eq!(fmt_num(0.76), "0.76");
        assert_eq!(fmt_num(250.0), "250.00");
        assert_eq!(fmt_num(0.0043), "0.00430");
        assert_eq!(fmt_num(0.0)[..1], *"0");
        assert_eq!(fmt_num(3.2e-14), "3.20e-14");
        assert_eq!(num_after::<u32>("idle=97% after", "idle="), Some(97));
        assert_eq!(num_after::<f64>("median=0.25 x", "median="), Some(0.25));
        assert_eq!(num_after::<f64>("nothing", "median="), None);
        let t = markdown_table(
            &["a".to_string(), "bb".to_string()],
            &[
                vec!["xyz".to_string(), "1".to_string()],
                vec!["q".to_string()],
            ],
        );
        assert_eq!(
            t,
            "| a   | bb |\n|:----|---:|\n| xyz |  1 |\n| q   |    |\n"
        );
        let s = format_targets(&[target_below("e".into(), Some(1e-12), 1e-9)]);
        assert!(s.contains("PASS  e  (value 1.00e-12, limit 1e-9)"), "{s}");
    }

    #[test]
    fn quiet_wait_disabled_does_nothing() {
        let q = QuietWait::new(Path::new("/nonexistent"), false);
        q.wait("x");
        assert!(q.take_busy().is_empty());
    }
}

//! Memory estimates, checked before the work (issue 16): a command whose size is set by a count
//! (`--sites N`, `--n N`) or by a file of points is refused with exit status 2, naming the
//! estimate and the memory available, when it would need more than the machine has, instead
//! of growing until the operating system's out-of-memory killer ends it.
//!
//! The estimate is `BASE + n * bytes per site` with the bytes per site measured as the peak
//! resident set size (`VmHWM`, `/usr/bin/time -v`) of the release build at 1e5 and 1e6 sites
//! in the unit cube (`fixtures/cube.obj`; the slope between the two, rounded up):
//!
//! | work | bytes per site (point) |
//! |---|---|
//! | `vcvt cvt` (3D, L-BFGS: sites, history, the clip of each evaluation) | [`CVT3`] |
//! | `vcvt cvt --polygon` | [`CVT2`] |
//! | `vcvt clip` (3D) | [`CLIP3`] |
//! | `vcvt clip --polygon` | [`CLIP2`] |
//! | `vcvt delaunay` | [`DELAUNAY`] |
//! | `vcvt sample` | [`SAMPLE`] |
//!
//! The memory available is `MemAvailable` of `/proc/meminfo` (Linux); where that cannot be
//! read, the bound is the user address space of a 64-bit process, 2^47 bytes (so only absurd
//! sizes are refused).

use crate::Failure;

/// Bytes per site of `vcvt cvt` in 3D.
pub const CVT3: f64 = 1800.0;
/// Bytes per site of `vcvt cvt --polygon`.
pub const CVT2: f64 = 1100.0;
/// Bytes per site of `vcvt clip` in 3D.
pub const CLIP3: f64 = 1250.0;
/// Bytes per site of `vcvt clip --polygon`.
pub const CLIP2: f64 = 700.0;
/// Bytes per point of `vcvt delaunay` (points, tetrahedra, the sort).
pub const DELAUNAY: f64 = 280.0;
/// Bytes per point of `vcvt sample` (the points and their text).
pub const SAMPLE: f64 = 60.0;
/// What every command needs besides (the program, a mesh, the thread stacks).
pub const BASE: f64 = 64e6;
/// The bound where `/proc/meminfo` cannot be read: the 47-bit user address space.
pub const FALLBACK: f64 = 140_737_488_355_328.0;

/// What a command is about to do with `n` sites or points.
#[derive(Copy, Clone, Debug)]
pub enum Work {
    /// `vcvt cvt` in dimension `dim`.
    Cvt {
        /// 2 or 3.
        dim: u32,
    },
    /// `vcvt clip` in dimension `dim`.
    Clip {
        /// 2 or 3.
        dim: u32,
    },
    /// `vcvt delaunay`.
    Delaunay,
    /// `vcvt sample`.
    Sample,
}

impl Work {
    /// Bytes per site or point.
    pub fn bytes_per_site(self) -> f64 {
        match self {
            Work::Cvt { dim: 2 } => CVT2,
            Work::Cvt { .. } => CVT3,
            Work::Clip { dim: 2 } => CLIP2,
            Work::Clip { .. } => CLIP3,
            Work::Delaunay => DELAUNAY,
            Work::Sample => SAMPLE,
        }
    }

    /// What is counted, for messages.
    fn what(self) -> &'static str {
        match self {
            Work::Cvt { .. } | Work::Clip { .. } => "sites",
            Work::Delaunay | Work::Sample => "points",
        }
    }
}

/// The estimate in bytes for `n` sites.
pub fn estimate(n: usize, work: Work) -> f64 {
    BASE + n as f64 * work.bytes_per_site()
}

/// The memory available in bytes and where the figure comes from.
pub fn available() -> (f64, &'static str) {
    match std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| mem_available(&t))
    {
        Some(b) => (b, "MemAvailable in /proc/meminfo"),
        None => (
            FALLBACK,
            "the 64-bit address space; /proc/meminfo is not readable",
        ),
    }
}

/// `MemAvailable` of a `/proc/meminfo` text, in bytes.
fn mem_available(meminfo: &str) -> Option<f64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// `bytes` in the largest unit that keeps it at least 1 (`1.2 TB`).
pub fn human(bytes: f64) -> String {
    const UNITS: [&str; 6] = ["bytes", "kB", "MB", "GB", "TB", "PB"];
    let mut v = bytes;
    let mut k = 0;
    while v >= 1000.0 && k + 1 < UNITS.len() {
        v /= 1000.0;
        k += 1;
    }
    if k == 0 {
        format!("{v:.0} bytes")
    } else {
        format!("{v:.1} {}", UNITS[k])
    }
}

/// Bad input (exit status 2) when `n` sites of `work` need more memory than is available;
/// `command` names the subcommand in the message.
pub fn check(command: &str, n: usize, work: Work) -> Result<(), Failure> {
    let need = estimate(n, work);
    let (have, source) = available();
    if need <= have {
        return Ok(());
    }
    Err(Failure::Input(format!(
        "vcvt {command}: {n} {} need about {} of memory ({:.0} bytes a {}, measured), but only \
         {} is available ({source}): use fewer {}",
        work.what(),
        human(need),
        work.bytes_per_site(),
        &work.what()[..work.what().len() - 1],
        human(have),
        work.what()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meminfo_and_units() {
        let t = "MemTotal:       24000000 kB\nMemFree:  100 kB\nMemAvailable:   2000000 kB\n";
        assert_eq!(mem_available(t), Some(2_048_000_000.0));
        assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
        assert_eq!(human(999.0), "999 bytes");
        assert_eq!(human(1.25e12), "1.2 TB");
        assert!(check("cvt", 1_000_000_000_000, Work::Cvt { dim: 3 }).is_err());
        assert!(check("cvt", 10, Work::Cvt { dim: 3 }).is_ok());
    }
}

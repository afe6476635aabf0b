//! geogram as a peer run side by side (issue 20, item 1): its library built from
//! `../shared/anchors/geogram` (cached under `bench-out/geogram-build`), the driver
//! [`SOURCE`] built against it, one run of its volumetric CVT with every iterate recorded, and
//! the reader of that record.
//!
//! The driver writes, little-endian, a header `u64 n` and then per iterate `u64 iteration`,
//! `f64 seconds` (since the start of the sampling, the recording excluded) and `3 n f64`
//! sites; on stdout one JSON line `{"tets":..,"sites":..,"iterates":..,"seconds":..}`.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::harness::{newer, Result};

/// The driver's source, relative to the workspace root.
pub const SOURCE: &str = "xtask/cpp/geogram_cvt.cpp";
/// geogram's source, relative to the workspace root.
pub const GEOGRAM_SRC: &str = "../shared/anchors/geogram";
/// Where the library is built (relative to the workspace root; ignored by git).
pub const BUILD_DIR: &str = "bench-out/geogram-build";
/// What building needs on Debian.
pub const INSTALL_HINT: &str = "apt-get install -y cmake libtbb-dev g++";

/// One recorded iterate of geogram's CVT.
#[derive(Debug, Clone, PartialEq)]
pub struct Iterate {
    /// 0 for the initial sampling, then one per Lloyd / Newton iteration.
    pub iteration: u64,
    /// Seconds since the start of the sampling (the recording excluded).
    pub seconds: f64,
    /// `3 n` coordinates.
    pub sites: Vec<f64>,
}

/// A finished run: geogram's own summary and every iterate.
#[derive(Debug, Clone)]
pub struct Run {
    /// Tetrahedra of geogram's tetrahedralisation of the surface.
    pub tets: usize,
    /// Total seconds of sampling + iterations (geogram's clock, recording excluded).
    pub seconds: f64,
    /// Every iterate, the initial sampling first.
    pub iterates: Vec<Iterate>,
}

/// The cmake configuration of the anchors README (library only, no graphics).
const CMAKE_ARGS: [&str; 6] = [
    "-DCMAKE_BUILD_TYPE=Release",
    "-DVORPALINE_PLATFORM=Linux64-gcc-dynamic",
    "-DGEOGRAM_WITH_GRAPHICS=OFF",
    "-DGEOGRAM_LIB_ONLY=ON",
    "-DGEOGRAM_WITH_EXPLORAGRAM=OFF",
    "-DGEOGRAM_WITH_LEGACY_NUMERICS=OFF",
];

/// `libgeogram.so` under [`BUILD_DIR`], built by cmake + make (6-15 minutes on 2 cores) when
/// missing. Errors name what is missing (cmake, the source, the build's failing step).
pub fn ensure_library(root: &Path) -> Result<PathBuf> {
    let build = root.join(BUILD_DIR);
    let lib = build.join("lib/libgeogram.so");
    if lib.exists() {
        return Ok(build);
    }
    let src = root.join(GEOGRAM_SRC);
    if !src.join("CMakeLists.txt").exists() {
        return Err(format!("{}: geogram's source not found", src.display()).into());
    }
    if Command::new("cmake").arg("--version").output().is_err() {
        return Err(format!("cmake not found: {INSTALL_HINT}").into());
    }
    fs::create_dir_all(&build)?;
    eprintln!(
        "building geogram in {} (cmake + make -j2, 6-15 min) ...",
        build.display()
    );
    let step = |cmd: &mut Command, what: &str| -> Result<()> {
        let out = cmd.current_dir(&build).output()?;
        if out.status.success() {
            return Ok(());
        }
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(8).collect();
        Err(format!(
            "geogram {what} failed ({}): {}\n({INSTALL_HINT})",
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join("\n")
        )
        .into())
    };
    step(Command::new("cmake").arg(&src).args(CMAKE_ARGS), "cmake")?;
    step(Command::new("make").args(["-j2", "geogram"]), "make")?;
    if !lib.exists() {
        return Err(format!("geogram built but {} is missing", lib.display()).into());
    }
    Ok(build)
}

/// The driver `bench-out/geogram_cvt`, compiled from [`SOURCE`] against the library when it is
/// missing or older than the source (the library built first, see [`ensure_library`]).
pub fn ensure_driver(root: &Path) -> Result<PathBuf> {
    ensure_program(root, SOURCE, "geogram_cvt")
}

/// The program `bench-out/NAME`, compiled from `source` (relative to the workspace root)
/// against the geogram library when it is missing or older than its source: every driver of
/// geogram (the CVT's, the Poisson reconstruction's) shares these flags.
pub fn ensure_program(root: &Path, source: &str, name: &str) -> Result<PathBuf> {
    let build = ensure_library(root)?;
    let src = root.join(source);
    let bin = root.join("bench-out").join(name);
    if bin.exists() && !newer(&src, &bin) {
        return Ok(bin);
    }
    let include = root.join(GEOGRAM_SRC).join("src/lib");
    let tmp = bin.with_extension(format!("tmp{}", std::process::id()));
    eprintln!("building {} ...", bin.display());
    let mut cc = Command::new("g++");
    cc.args([
        "-O3",
        "-DNDEBUG",
        "-std=c++17",
        "-fopenmp",
        "-frounding-math",
    ])
    .arg(format!("-I{}", include.display()))
    .arg(format!("-I{}", build.join("src/lib").display()))
    .arg(&src)
    .arg(format!("-L{}", build.join("lib").display()))
    .args(["-lgeogram", "-lpthread"])
    .arg(format!("-Wl,-rpath,{}", build.join("lib").display()))
    .arg("-o")
    .arg(&tmp);
    crate::harness::compile_peer(&mut cc, &src, &tmp, &bin, INSTALL_HINT)?;
    Ok(bin)
}

/// What one run of the driver is asked to do.
#[derive(Debug, Clone, Copy)]
pub struct Job<'a> {
    /// The closed surface (any format geogram reads: OBJ, OFF, PLY, ...).
    pub mesh: &'a Path,
    /// Sites.
    pub n: usize,
    /// geogram's random seed.
    pub seed: u32,
    /// Lloyd iterations first.
    pub lloyd: usize,
    /// Then L-BFGS ("Newton") iterations.
    pub newton: usize,
    /// Threads geogram may use.
    pub threads: usize,
}

/// Runs the driver `bin` on `job`, recording to `record` (kept), and reads the record back.
pub fn run(bin: &Path, job: Job<'_>, record: &Path) -> Result<Run> {
    let out = Command::new(bin)
        .arg(job.mesh)
        .args([job.n, job.seed as usize, job.lloyd, job.newton].map(|v| v.to_string()))
        .arg(record)
        .arg(job.threads.to_string())
        .output()?;
    if !out.status.success() {
        return Err(format!(
            "{} {}: {} ({})",
            bin.display(),
            job.mesh.display(),
            String::from_utf8_lossy(&out.stderr).trim(),
            out.status
        )
        .into());
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    // geogram logs a line or two before the logger goes quiet: the summary is the last line
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or("");
    let summary: serde_json::Value = serde_json::from_str(line.trim())
        .map_err(|e| format!("{}: summary line {:?}: {e}", bin.display(), line.trim()))?;
    let num = |k: &str| {
        summary[k]
            .as_f64()
            .ok_or_else(|| format!("{}: summary without {k:?}: {}", bin.display(), line.trim()))
    };
    let (tets, seconds) = (num("tets")? as usize, num("seconds")?);
    let iterates =
        read_record(&fs::read(record)?).map_err(|e| format!("{}: {e}", record.display()))?;
    if iterates.len() as f64 != num("iterates")? {
        return Err(format!(
            "{}: {} iterates recorded, the summary says {}",
            record.display(),
            iterates.len(),
            num("iterates")?
        )
        .into());
    }
    Ok(Run {
        tets,
        seconds,
        iterates,
    })
}

/// Parses a record (see the module docs). Errors say at which byte and iterate it breaks.
pub fn read_record(bytes: &[u8]) -> std::result::Result<Vec<Iterate>, String> {
    let word = |at: usize| -> std::result::Result<[u8; 8], String> {
        bytes
            .get(at..at + 8)
            .map(|b| b.try_into().expect("8 bytes"))
            .ok_or_else(|| format!("truncated at byte {at} of {}", bytes.len()))
    };
    let n = u64::from_le_bytes(word(0)?);
    if n == 0 || n > (bytes.len() as u64) / 24 {
        return Err(format!("header n = {n} does not fit {} bytes", bytes.len()));
    }
    let n = n as usize;
    let stride = 16 + 24 * n;
    if (bytes.len() - 8) % stride != 0 {
        return Err(format!(
            "{} bytes after the header are not a whole number of {stride}-byte iterates \
             (truncated in iterate {})",
            bytes.len() - 8,
            (bytes.len() - 8) / stride
        ));
    }
    let mut out = Vec::with_capacity((bytes.len() - 8) / stride);
    for (k, at) in (8..bytes.len()).step_by(stride).enumerate() {
        let iteration = u64::from_le_bytes(word(at)?);
        let seconds = f64::from_le_bytes(word(at + 8)?);
        let sites: Vec<f64> = (0..3 * n)
            .map(|i| word(at + 16 + 8 * i).map(f64::from_le_bytes))
            .collect::<std::result::Result<_, _>>()?;
        if !seconds.is_finite() || sites.iter().any(|v| !v.is_finite()) {
            return Err(format!("iterate {k} has a non-finite value"));
        }
        if iteration != k as u64 {
            return Err(format!("iterate {k} is numbered {iteration}"));
        }
        out.push(Iterate {
            iteration,
            seconds,
            sites,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(n: u64, iterates: &[(u64, f64, Vec<f64>)]) -> Vec<u8> {
        let mut b = n.to_le_bytes().to_vec();
        for (it, s, x) in iterates {
            b.extend(it.to_le_bytes());
            b.extend(s.to_le_bytes());
            x.iter().for_each(|v| b.extend(v.to_le_bytes()));
        }
        b
    }

    #[test]
    fn reads_what_the_driver_writes() {
        let a = (0, 0.5, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let b = (1, 0.75, vec![-1.0, 0.0, 1.0, 2.0, 3.0, 4.0]);
        let got = read_record(&record(2, &[a.clone(), b.clone()])).unwrap();
        assert_eq!(got.len(), 2);
        assert_eq!(got[1].iteration, 1);
        assert_eq!(got[1].seconds, 0.75);
        assert_eq!(got[1].sites, b.2);
        assert_eq!(got[0].sites, a.2);
    }

    #[test]
    fn rejects_broken_records() {
        let ok = record(1, &[(0, 0.1, vec![0.0; 3])]);
        let e = read_record(&ok[..ok.len() - 1]).unwrap_err();
        assert!(e.contains("not a whole number"), "{e}");
        let e = read_record(&record(1, &[(3, 0.1, vec![0.0; 3])])).unwrap_err();
        assert!(e.contains("numbered 3"), "{e}");
        let e = read_record(&record(1, &[(0, f64::NAN, vec![0.0; 3])])).unwrap_err();
        assert!(e.contains("non-finite"), "{e}");
        let e = read_record(&record(0, &[])).unwrap_err();
        assert!(e.contains("header"), "{e}");
        assert!(read_record(&[1, 2]).unwrap_err().contains("truncated"));
    }

    /// The driver on the anchors' icosphere, 50 sites, 2 Lloyd + 3 Newton iterations:
    /// 6 iterates, every site inside the unit ball. Runs where geogram is already built
    /// (building it takes 6-15 minutes, which CI does not spend); skips with a note otherwise.
    #[test]
    fn driver_records_every_iterate() {
        let root = crate::harness::workspace_root();
        let mesh = root.join("../shared/anchors/ball-icosphere4.obj");
        if !mesh.exists() {
            return test_skip::skip_or_fail("shared", &format!("{} missing", mesh.display()));
        }
        if !root.join(BUILD_DIR).join("lib/libgeogram.so").exists() {
            return test_skip::skip_or_fail(
                "geogram",
                &format!("geogram not built in {BUILD_DIR} (cargo xtask bench cvt builds it)"),
            );
        }
        let bin = ensure_driver(&root).unwrap();
        let dir = std::env::temp_dir().join(format!("geogram-test-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let job = Job {
            mesh: &mesh,
            n: 50,
            seed: 1,
            lloyd: 2,
            newton: 3,
            threads: 1,
        };
        let r = run(&bin, job, &dir.join("r.bin")).unwrap();
        assert!(r.tets > 1000, "{} tets", r.tets);
        assert!(r.iterates.len() >= 4, "{} iterates", r.iterates.len());
        for it in &r.iterates {
            assert!(it
                .sites
                .chunks(3)
                .all(|p| p.iter().map(|v| v * v).sum::<f64>() < 1.0));
        }
        assert!(r.iterates.windows(2).all(|w| w[0].seconds <= w[1].seconds));
        let _ = fs::remove_dir_all(&dir);
    }
}

//! The commands of `vcvt` (but `cvt`, in module `cvt`), one module each, and what they share:
//! the argument parsers, loading a shape, writing points, the thread pool.

pub(crate) mod animate;
pub(crate) mod clip;
pub(crate) mod clip_outputs;
pub(crate) mod delaunay;
pub(crate) mod morph;
pub(crate) mod regularity;
pub(crate) mod sample;
pub(crate) mod simulate;
pub(crate) mod sites;

use crate::mesh_input;
use crate::progress::Progress;
use crate::report::{Failure, Log};
use std::path::{Path, PathBuf};
use voronoi_clip::clip2::Polygon;
use voronoi_clip::mesh::{MeshReport, TriMesh};

/// A count: a non-negative integer, also in exponent form when that is a whole number
/// (`1000`, `1e6`, `2.5e3`); at most `2^53` (counts beyond are not sizes any machine holds,
/// and the memory check refuses far smaller ones).
pub(crate) fn parse_count(s: &str) -> Result<usize, String> {
    let t = s.trim();
    if let Ok(n) = t.parse::<usize>() {
        return Ok(n);
    }
    let bad = || format!("'{s}' is not a count");
    if !t.contains(['e', 'E']) {
        return Err(bad());
    }
    let x: f64 = t.parse().map_err(|_| bad())?;
    if x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= 9_007_199_254_740_992.0 {
        Ok(x as usize)
    } else {
        Err(bad())
    }
}

/// `--shrink`: a number in `(0, 1]`.
pub(crate) fn parse_shrink(s: &str) -> Result<f64, String> {
    let f: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if f > 0.0 && f <= 1.0 {
        Ok(f)
    } else {
        Err(format!("{s} is not in (0, 1] (1 = no shrink)"))
    }
}

/// Loads a polygon file; errors name the file (and the line).
pub(crate) fn load_polygon(path: &Path) -> Result<Polygon, Failure> {
    Polygon::load(path).map_err(|e| Failure::Input(e.to_string()))
}

/// Writes points as lines of `D` coordinates (shortest round-trip formatting): mesh-io's.
pub(crate) use mesh_io::write::write_points;

/// Opens `--out` before the work, so that a bad path fails at once.
pub(crate) fn create_out(out: &Option<PathBuf>) -> Result<Option<std::fs::File>, Failure> {
    match out {
        Some(path) => Ok(Some(
            std::fs::File::create(path).map_err(|e| crate::report::write_failure(path, &e))?,
        )),
        None => Ok(None),
    }
}

/// The error of a command given no shape or both (clap's argument groups prevent it).
pub(crate) fn one_shape() -> Failure {
    Failure::Input(
        "give exactly one shape: --mesh FILE, --polygon FILE, --implicit SPEC, --sdf-mesh FILE \
         or --points FILE"
            .to_string(),
    )
}

/// Loads and validates a closed triangle mesh (`--mesh`; an inward mesh is flipped; a
/// self-intersecting one is refused): [`mesh_input::load_mesh_with`] with every check.
pub(crate) fn load_mesh(
    path: &Path,
    progress: &Progress,
    log: &Log,
) -> Result<(TriMesh, MeshReport), Failure> {
    mesh_input::load_mesh_with(path, Default::default(), progress, log)
}

/// Loads a polygon file (`--polygon`), showing the phase and logging its size. Errors name
/// the file and the line (bad input).
pub(crate) fn load_polygon_logged(
    path: &Path,
    progress: &Progress,
    log: &Log,
) -> Result<Polygon, Failure> {
    progress.phase(format!("loading {}", path.display()));
    let polygon = load_polygon(path)?;
    progress.suspend(|| {
        log.info(&format!(
            "read {}: {} vertices, area {:e}",
            path.display(),
            polygon.vertices.len(),
            polygon.area()
        ))
    });
    Ok(polygon)
}

/// Runs `work` in a rayon pool of `threads` threads (`None` or 0: the global pool, all
/// cores), passing it the count asked for (0 for all cores).
pub(crate) fn with_threads<T: Send>(
    threads: Option<u32>,
    work: impl FnOnce(usize) -> Result<T, Failure> + Send,
) -> Result<T, Failure> {
    match threads {
        None | Some(0) => work(0),
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k as usize)
            .thread_name(|i| format!("vcvt-{i}"))
            .build()
            .map_err(|e| Failure::Other(format!("cannot start {k} threads: {e}")))?
            .install(|| work(k as usize)),
    }
}

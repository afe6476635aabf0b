//! `vcvt delaunay`: the 3D Delaunay triangulation of a points file, summarised as JSON.

use super::with_threads;
use crate::report::{print_json, Failure, Log};
use crate::{io, memory};
use clap::Args;
use delaunay3::{BuildError, BuildOptions, Triangulation};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  vcvt delaunay fixtures/bcc-2x10.xyz --threads 2
      the exact Delaunay triangulation of a 2000-point BCC lattice (every cell co-spherical
      with its neighbours): prints {\"points\":2000,\"distinct\":2000,\"tets\":...}")]
pub(crate) struct DelaunayArgs {
    /// Points file: one `x y z` point a line, `#` comments.
    pub(crate) points: PathBuf,
    /// Threads (default: all cores; 0 = all cores).
    #[arg(long, short = 'j', value_parser = clap::value_parser!(u32).range(0..=4096))]
    pub(crate) threads: Option<u32>,
    /// Seed of the random insertion order.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
}

#[derive(Serialize)]
pub(crate) struct DelaunaySummary {
    pub(crate) points: usize,
    pub(crate) distinct: usize,
    pub(crate) tets: usize,
    pub(crate) seconds: f64,
    pub(crate) duplicates: usize,
    pub(crate) threads: usize,
}

/// The message for a triangulation error of the points of `path`.
pub(crate) fn build_error_message(path: &Path, e: &BuildError) -> String {
    let file = path.display();
    match e {
        BuildError::InvalidCoordinate { index, axis, error } => {
            let axis = ["x", "y", "z"].get(*axis).copied().unwrap_or("a");
            match io::point_line(path, *index) {
                Some(line) => format!("{file}:{line}: {axis} {error}"),
                None => format!("{file}: point {index}: {axis} {error}"),
            }
        }
        BuildError::AllCoplanar => format!(
            "{file}: all points are coplanar: a 3D triangulation needs points that span a volume"
        ),
        BuildError::AllCollinear => format!(
            "{file}: all points are collinear: a 3D triangulation needs points that span a volume"
        ),
        e => format!("{file}: {e}"),
    }
}

pub(crate) fn delaunay(args: &DelaunayArgs, log: &Log) -> Result<(), Failure> {
    // Everything runs in the pool of the requested size: the (parallel) parse, and every
    // parallel part of the build (input checks, sorting, insertion).
    let work = |threads: usize| {
        let t_read = Instant::now();
        let points = io::read_points3(&args.points).map_err(|e| Failure::Input(e.to_string()))?;
        memory::check("delaunay", points.len(), memory::Work::Delaunay)?;
        log.info(&format!(
            "read {} points from {} in {:.3} s",
            points.len(),
            args.points.display(),
            t_read.elapsed().as_secs_f64()
        ));
        let opts = BuildOptions {
            threads,
            seed: args.seed,
        };
        // `points` is moved into the triangulation (no copy); the file text is already freed.
        let t0 = Instant::now();
        let t = Triangulation::build(points, &opts)
            .map_err(|e| Failure::Input(build_error_message(&args.points, &e)))?;
        Ok((t, t0.elapsed().as_secs_f64(), rayon::current_num_threads()))
    };
    let (t, seconds, threads) = with_threads(args.threads, work)?;
    log.info(&format!(
        "{} distinct points, {} tetrahedra in {seconds:.3} s on {threads} threads",
        t.num_distinct(),
        t.num_finite_tets()
    ));
    print_json(&DelaunaySummary {
        points: t.num_points(),
        distinct: t.num_distinct(),
        tets: t.num_finite_tets(),
        seconds,
        duplicates: t.duplicates().len(),
        threads,
    })
}

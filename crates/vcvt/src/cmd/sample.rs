//! `vcvt sample`: uniform random points inside a mesh, a polygon or an implicit shape.

use super::{create_out, load_mesh, load_polygon_logged, one_shape, parse_count, write_points};
use crate::progress::Progress;
use crate::report::{eprint_line, print_json, stdout_failure, Failure, Log};
use crate::{implicit, memory};
use clap::{ArgGroup, Args};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args, Debug)]
#[command(group(ArgGroup::new("shape").required(true).args(["mesh", "polygon", "implicit", "sdf_mesh", "points"])))]
#[command(after_help = "\
Example:
  vcvt sample --mesh fixtures/cube.obj --n 1000 -o sites.xyz
      1000 uniform random points in the unit cube (seed 0), for `vcvt clip --sites sites.xyz`;
      without -o the points go to stdout (`vcvt sample ... | head`)")]
pub(crate) struct SampleArgs {
    /// Closed triangle mesh bounding the volume: .obj, .gltf, .glb, .off or .ply.
    #[arg(long, value_name = "FILE")]
    pub(crate) mesh: Option<PathBuf>,
    /// Simple polygon (2D): one `x y` vertex a line; the points are then `x y` lines.
    #[arg(long, value_name = "FILE")]
    pub(crate) polygon: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) shape: implicit::ImplicitArgs,
    /// Number of points (`1e6` is accepted).
    #[arg(long = "n", short = 'n', value_name = "N", value_parser = parse_count)]
    pub(crate) n: usize,
    /// Seed of the random points (the same seed gives the same points).
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Output points file (default: stdout, with the JSON summary on stderr).
    #[arg(long = "out", short = 'o', value_name = "OUT.xyz")]
    pub(crate) out: Option<PathBuf>,
}

#[derive(Serialize)]
pub(crate) struct SampleSummary {
    pub(crate) points: usize,
    pub(crate) seconds: f64,
    pub(crate) seed: u64,
    pub(crate) volume: f64,
}

/// The common tail of `vcvt sample`: checks that all points were found, then writes them to
/// `--out` (JSON summary on stdout) or to stdout (JSON summary on stderr).
pub(crate) fn finish_sample<const D: usize>(
    args: &SampleArgs,
    shape: &Path,
    file: Option<std::fs::File>,
    points: &[[f64; D]],
    seconds: f64,
    volume: f64,
    log: &Log,
) -> Result<(), Failure> {
    if points.len() < args.n {
        return Err(Failure::Other(format!(
            "{}: found only {} of {} points inside",
            shape.display(),
            points.len(),
            args.n
        )));
    }
    log.info(&format!("{} points in {seconds:.3} s", points.len()));
    let summary = SampleSummary {
        points: points.len(),
        seconds,
        seed: args.seed,
        volume,
    };
    match (file, &args.out) {
        (Some(f), Some(path)) => {
            write_points(f, points.iter().copied()).map_err(|e| {
                Failure::Other(format!(
                    "cannot write {}: {}",
                    path.display(),
                    mesh_io::io_reason(&e)
                ))
            })?;
            print_json(&summary)
        }
        _ => {
            write_points(std::io::stdout().lock(), points.iter().copied())
                .map_err(|e| stdout_failure(&e))?;
            let line = serde_json::to_string(&summary)
                .map_err(|e| Failure::Other(format!("cannot encode: {e}")))?;
            eprint_line(&line);
            Ok(())
        }
    }
}

/// `vcvt sample --polygon`: uniform points in a simple polygon.
pub(crate) fn sample_polygon(args: &SampleArgs, path: &Path, log: &Log) -> Result<(), Failure> {
    let polygon = load_polygon_logged(path, &Progress::silent(), log)?;
    let area = polygon.area().abs();
    let file = create_out(&args.out)?;
    let t0 = Instant::now();
    let points: Vec<[f64; 2]> = polygon
        .sample(args.n, args.seed)
        .iter()
        .map(|p| p.to_array())
        .collect();
    let seconds = t0.elapsed().as_secs_f64();
    finish_sample(args, path, file, &points, seconds, area, log)
}

pub(crate) fn sample(args: &SampleArgs, log: &Log) -> Result<(), Failure> {
    memory::check("sample", args.n, memory::Work::Sample)?;
    if let Some(shape) = implicit::load(&args.shape, &Progress::silent(), log)? {
        let file = create_out(&args.out)?;
        let t0 = Instant::now();
        let points = implicit::sample(&shape, args.n, args.seed)?;
        let seconds = t0.elapsed().as_secs_f64();
        let volume = shape.exact_volume().unwrap_or(f64::NAN);
        return finish_sample(
            args,
            Path::new(&shape.name),
            file,
            &points,
            seconds,
            volume,
            log,
        );
    }
    let mesh_path = match (&args.mesh, &args.polygon) {
        (None, Some(p)) => {
            implicit::refuse_implicit_options(&args.shape, "--polygon")?;
            return sample_polygon(args, p, log);
        }
        (Some(m), None) => {
            implicit::refuse_implicit_options(&args.shape, "--mesh")?;
            m
        }
        // clap's argument group makes this unreachable.
        _ => return Err(one_shape()),
    };
    let (mesh, report) = load_mesh(mesh_path, &Progress::silent(), log)?;
    let file = create_out(&args.out)?;
    let t0 = Instant::now();
    let points: Vec<[f64; 3]> = voronoi_clip::mesh::sample_inside(&mesh, args.n, args.seed)
        .iter()
        .map(|p| p.to_array())
        .collect();
    let seconds = t0.elapsed().as_secs_f64();
    finish_sample(args, mesh_path, file, &points, seconds, report.volume, log)
}

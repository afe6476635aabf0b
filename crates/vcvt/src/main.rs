//! `vcvt`: volumetric centroidal Voronoi tessellations from the command line.
//!
//! ```text
//! vcvt delaunay POINTS.xyz [--threads N] [--seed S] [--quiet]
//! vcvt sample (--mesh MESH | --polygon POLY) --n N [--seed S] [-o OUT.xyz] [--quiet]
//! vcvt clip (--mesh MESH | --polygon POLY) --sites S.xyz [--out cells.csv] [--vtu F.vtu]
//!           [--obj F.obj [--shrink f]] [--threads N] [--quiet]
//! vcvt regularity CELLS.csv [--png HIST.png] [--dim 2|3] [--quiet]
//! vcvt cvt (--mesh MESH | --polygon POLY) --sites N [--init random|hammersley|lattice]
//!          [--hierarchical [--levels s]] [--method lloyd|lbfgs|montecarlo] [--iters K]
//!          [--perturbations K] [--rel-error e] [--seed S] [--out cells.csv] [--sites-out X.xyz] [--vtu F.vtu]
//!          [--png F.png] [--threads N] [--quiet]
//! ```
//!
//! `delaunay` triangulates the points of a `.xyz` file (one `x y z` point a line, `#` starts a
//! comment, blank lines are ignored) and prints one JSON line to stdout, e.g.
//! `{"points":1000000,"distinct":1000000,"tets":6756270,"seconds":0.61,"duplicates":0,"threads":16}`:
//! input points, distinct points (vertices), finite tetrahedra, the wall time of the
//! triangulation alone (reading the file excluded), the number of duplicate points and the
//! threads used. `--threads N` runs on N threads (default: all cores), `--seed S` seeds the
//! insertion order (default 0; the triangulation itself does not depend on it). Logs go to
//! stderr (none with `--quiet`).
//!
//! `sample` loads and validates a closed triangle mesh (OBJ, glTF/GLB, OFF, PLY; an inward
//! mesh is flipped, with a warning) and draws N uniform random points inside it (exact inside
//! test, reproducible for a seed, independent of the number of threads). The points are written
//! as `x y z` lines with shortest round-trip `f64` formatting, to `-o OUT.xyz` (then the JSON
//! line `{"points":N,"seconds":...,"seed":S,"volume":V}` goes to stdout) or, without `-o`, to
//! stdout (then the JSON line goes to stderr, as its last line, so that stdout stays a valid
//! points file). `seconds` is the sampling alone (loading and writing excluded).
//!
//! `clip` computes the clipped Voronoi tessellation of the sites (`x y z` lines; `x y` with
//! `--polygon`) in the volume bounded by a closed triangle mesh, or in a simple polygon, and
//! prints one JSON line, e.g. `{"cells":64,"boundary_cells":56,"volume":1.0,
//! "domain_volume":1.0,"g_mean":0.0833,"seconds":0.002,"dimension":3,"empty_cells":0,
//! "duplicate_sites":0,"g_max":0.0833,"exact_tests":0,"threads":16}`: `cells` one per input
//! site (empty ones included), `boundary_cells` those that meet the shape's boundary, `volume`
//! the sum of the cell volumes (areas in 2D), `domain_volume` the volume of the shape itself
//! (the mesh's, or the polygon's area), `g_mean` / `g_max` the mean / largest G (eq. 3.4,
//! m = 3 or 2) over the non-empty cells (`null` when all are empty), `seconds` the clipping
//! alone (reading and writing excluded; it includes building the cell boundaries that `--vtu`
//! and `--obj` need), `empty_cells` the cells of zero volume (sites outside the shape whose
//! cell misses it, duplicates), `duplicate_sites` sites equal to an earlier one,
//! `exact_tests` (3D only) side tests decided by exact arithmetic, `threads` the threads used.
//! `--out` writes the per-cell CSV (`index,volume,cx,cy,cz,boundary,g`, one row per site in
//! input order, round-trip floats, `nan` for the G of an empty cell), `--vtu` the cells as VTK
//! polyhedra (polygons in 2D) for ParaView, `--obj` the cells as OBJ groups shrunk towards
//! their centroids by `--shrink f` (default 0.9, in `(0, 1]`); see module `output`. A spinner
//! on stderr shows the phases when stderr is a terminal (not with `--quiet`).
//!
//! `regularity` reads a per-cell CSV (as `clip --out` writes it; see module `cells` for what is
//! accepted: a header naming at least `boundary` and `g`, in any order, every row as many
//! fields as the header) and prints the regularity criteria of thesis 3.3 as one JSON line, e.g.
//! `{"cells":1000,"g_max":0.2095,"g_mean":0.0981,"g_median":0.0950,"g_rmse":0.0237,
//! "g_std":0.0133,"dimension":3,"g_optimal":0.0785,"g_min":0.0805,"empty_cells":0,
//! "boundary_cells":456,"interior":{"cells":544,"g_max":0.1537,"g_mean":0.0951,...},
//! "histogram":{"lo":0.0765,"hi":0.1005,"counts":[0,0,...,24],"below":0,"above":799}}` (1000
//! random sites in `fixtures/cube.obj`): `cells` every row (empty cells included, as in `clip`), the
//! criteria (crate `regularity`, module `criteria`) over the non-empty cells (`null` when all
//! are empty) — `g_rmse` the RMS distance to `G_m` as printed in 3.3, `g_std` the standard
//! deviation about the mean (what the thesis's tables report) — `g_optimal` the `G_m` of the
//! dimension, `empty_cells` the rows with a non-finite g (`nan`), `boundary_cells` the rows with
//! boundary 1, `interior` the same criteria over the non-empty cells with boundary 0 (where
//! Gersho's conjecture applies; `null` when there are none), `histogram` the counts of the
//! workspace's fixed bins. The dimension is `--dim`, else detected from the `cz` column: 2 when
//! every row has `cz == 0` exactly (every 2D file does), else 3; a 3D tessellation whose
//! centroids all lie exactly in the plane `z = 0` (a contrived case, e.g. one cell of a shape
//! symmetric about it) is taken for 2D, so scripts that know the dimension should pass
//! `--dim`; the detection is noted on stderr and `dimension` is in the JSON; without a `cz`
//! column `--dim` is required. The fixed-bin text histogram goes to stderr with a title line
//! (not with `--quiet`); `--png F` draws it as a PNG (module `plot`: bars coloured by the
//! workspace's colour map, a line at `G_m`, the criteria in the title).
//!
//! `cvt` computes a centroidal Voronoi tessellation of N sites (`--sites N` or `--n N`,
//! default 1000) in a closed triangle mesh or a polygon (module `cvt`, crate `cvt-opt`; without
//! a shape, in the built-in unit ball, drawn to `cvt.png` unless `--png` says otherwise): N
//! initial sites (`--init random`, the default:
//! uniform random points, those `sample` draws for the same `--seed`), then L-BFGS
//! (`--method lbfgs`, the default) or Lloyd (`--method lloyd`) iterations on the CVT energy
//! until the gradient rule (always on; `--grad-rule scaled`, the default: the dimensionless
//! `||g|| / (2 sqrt(n) (V/n)^((m+1)/m)) < 1e-7`, the same at any scale of the shape;
//! `--grad-rule thesis`: the thesis's `||g|| / ||X|| < 1e-10`, which grows with the cube of the
//! shape's size; `--grad-tol e` the threshold), `--iters K` iterations (default 1000; 0 only
//! evaluates the initial sites) or, with `--rel-error e`, `(E - E_m) / E_m <= e` (Algorithm 1),
//! whichever comes first. It prints one JSON line, e.g. `{"sites":300,"iterations":177,
//! "energy":5.4408e-4,"optimal_energy":5.3458e-4,"rel_error":0.01776,"g_max":0.08873,
//! "g_mean":0.08141,"g_median":0.08110,"g_rmse":0.00167,"g_std":0.00114,"seconds":0.085,
//! "stop":"gradient","clips":183,"dimension":2,"boundary_cells":63,"empty_cells":0,
//! "interior":{"cells":237,"g_max":0.08293,"g_mean":0.08097,...},"g_min":0.08007,
//! "g_optimal":0.08019,"grad_rel":7.5e-11,"method":"lbfgs","init":"random","seed":0,
//! "domain_volume":1.0,"threads":2}` (300 sites in the unit square): `iterations` done,
//! `energy` E(X) (eq. 2.12) at the final sites, `optimal_energy` E_m (eq. 3.5) of N cells of
//! the shape's volume, `rel_error` exactly `(energy - optimal_energy) / optimal_energy`, the
//! criteria of thesis 3.3 over the non-empty cells (`null` when all are empty) and `interior`
//! the same over the cells off the boundary (as `regularity` reports them), `seconds` the
//! initial sites and the optimisation (loading and writing excluded), `stop` the rule that
//! stopped it (`gradient`, `max_iters`, `rel_error`, or `no_decrease` when the line search
//! finds no lower energy: converged to rounding), `clips` the energy evaluations (one clip
//! each), `grad_rel` the final `||g|| / ||X||`, `grad_scaled` the final dimensionless
//! gradient, `grad_rule` the rule in force, `empty_cells` the cells of zero volume.
//! `--sites-out` writes the final sites (as `sample` writes points), `--out` and `--vtu` the
//! final tessellation as `clip` does (clipped once more, same code), `--png` a picture of it
//! coloured by G (module `render`: the cells in 2D; in 3D the cells whose centroid lies below
//! the plane through the middle of the bounding box, seen obliquely from above). A spinner on
//! stderr shows the iteration, E, the scaled gradient and Gmean when stderr is a terminal;
//! otherwise a line `vcvt cvt: ..., T s` every 2 s (`VCVT_PROGRESS_INTERVAL` seconds; not with
//! `--quiet`, as for every command). `--init hammersley` searches the Hammersley point count of the bounding box
//! that puts exactly N points inside (thesis 4.2.3); `--init lattice` bisects the spacing of a
//! hexagonal (2D) or BCC (3D) lattice for N points inside, or the nearest reachable count: then
//! `sites` is the count used and `sites_requested` N, with a warning. `--method montecarlo` is
//! the global Monte Carlo of Lu et al. 2012 (`--perturbations K` rounds, 200 by default;
//! `iterations` counts the rounds). `--hierarchical` is accepted but not available yet (crate
//! `hier-cvt`, issue 6): it exits with status 2 saying so.
//!
//! Exit status: 0 on success; 2 on bad input (unreadable file, malformed line, degenerate point
//! set; the message names the file and, where it applies, the line); 1 on any other failure.
//! The full interface is documented in `docs/vcvt-cli.md`.

mod cells;
mod cvt;
mod implicit;
mod io;
mod memory;
mod mesh_input;
mod output;

use clap::{ArgGroup, Args, Parser, Subcommand};
use cvt_render::histogram as plot;
use cvt_render::tessellation as render;
use delaunay3::{BuildError, BuildOptions, Triangulation};
use glam::{DVec2, DVec3};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use output::CellRow;
use regularity::criteria::{Criteria, Dim, Histogram};
use serde::Serialize;
use std::fs::File;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};
use voronoi_clip::clip2::{Clip2Error, Polygon};
use voronoi_clip::mesh::{MeshReport, TriMesh};
use voronoi_clip::{ClipError, ClipOptions};

/// Volumetric centroidal Voronoi tessellations.
#[derive(Parser, Debug)]
#[command(name = "vcvt", version, about, propagate_version = true)]
struct Cli {
    /// No progress or log messages on stderr.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Delaunay-triangulate a 3D points file and print a JSON summary.
    Delaunay(DelaunayArgs),
    /// Draw N uniform random points inside a closed triangle mesh.
    ///
    /// The points are written as `x y z` lines (full f64 precision) to -o OUT.xyz, and the
    /// one-line JSON summary {"points", "seconds", "seed", "volume"} to stdout. Without -o the
    /// points go to stdout and the JSON summary to stderr (its last line, also with --quiet),
    /// so that stdout stays a valid points file. Warnings (e.g. an inward mesh flipped) go to
    /// stderr unless --quiet. Exit status 2 when the mesh cannot be read or bounds no volume.
    Sample(SampleArgs),
    /// Clip the Voronoi cells of sites to a closed mesh (or a polygon) and print a JSON summary.
    ///
    /// One cell per site: the part of its Voronoi cell inside the shape (empty for a site
    /// outside whose cell misses the shape, and for a repeated site). The one-line JSON summary
    /// {"cells", "boundary_cells", "volume", "domain_volume", "g_mean", "seconds",
    /// "dimension", "empty_cells", "duplicate_sites", "g_max", "exact_tests" (3D), "threads"}
    /// goes to stdout; "seconds" is the clipping alone. Exit status 2 when the shape or the
    /// sites cannot be read or are invalid (the message names the file and line).
    Clip(ClipArgs),
    /// The regularity criteria of a per-cell CSV (as `vcvt clip --out` writes it).
    ///
    /// Reads the CSV (a header naming at least the columns `boundary` and `g`; the contract's
    /// is `index,volume,cx,cy,cz,boundary,g`), prints the one-line JSON summary {"cells",
    /// "g_max", "g_mean", "g_median", "g_rmse", "g_std", "dimension", "g_optimal", "g_min",
    /// "empty_cells", "boundary_cells", "interior", "histogram"} to stdout (the criteria over
    /// the non-empty cells; "interior" the same over the non-empty cells with boundary 0, null
    /// when there are none) and the fixed-bin histogram of G to stderr (not with --quiet).
    /// The dimension is --dim, else 2 when every row has cz = 0 exactly, else 3. Exit status 2
    /// when the file cannot be read or a line is malformed (the message names the file and
    /// line).
    Regularity(RegularityArgs),
    /// A centroidal Voronoi tessellation (CVT) of a mesh or polygon by optimisation.
    ///
    /// N initial sites (--sites N or --n N, default 1000; --init: uniform random for a seed),
    /// then Lloyd or L-BFGS (--method) until the gradient rule (--grad-rule: by default the
    /// dimensionless ||g|| / (2 sqrt(n) (V/n)^((m+1)/m)) < 1e-7; `thesis`: ||g||/||X|| <
    /// 1e-10), --iters K iterations (default 1000), or, with --rel-error e,
    /// (E - E_m)/E_m <= e (Algorithm 1). The one-line JSON summary {"sites", "iterations",
    /// "energy", "optimal_energy", "rel_error", "g_max", "g_mean", "g_median", "g_rmse",
    /// "g_std", "seconds", "stop", "clips", "dimension", "boundary_cells", "interior", ...}
    /// goes to stdout; --sites-out writes the final sites, --out / --vtu / --png the final
    /// tessellation (per-cell CSV, VTK, a picture coloured by G). Exit status 2 when the
    /// shape cannot be read, an option is invalid or not available yet, or the sites would
    /// not fit in memory. Without a shape: the built-in unit ball, the picture to cvt.png.
    Cvt(cvt::CvtArgs),
}

#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  vcvt delaunay fixtures/bcc-2x10.xyz --threads 2
      the exact Delaunay triangulation of a 2000-point BCC lattice (every cell co-spherical
      with its neighbours): prints {\"points\":2000,\"distinct\":2000,\"tets\":...}")]
struct DelaunayArgs {
    /// Points file: one `x y z` point a line, `#` comments.
    points: PathBuf,
    /// Threads (default: all cores; 0 = all cores).
    #[arg(long, short = 'j', value_parser = clap::value_parser!(u32).range(0..=4096))]
    threads: Option<u32>,
    /// Seed of the random insertion order.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[derive(Args, Debug)]
#[command(group(ArgGroup::new("shape").required(true).args(["mesh", "polygon", "implicit", "sdf_mesh", "points"])))]
#[command(after_help = "\
Example:
  vcvt sample --mesh fixtures/cube.obj --n 1000 -o sites.xyz
      1000 uniform random points in the unit cube (seed 0), for `vcvt clip --sites sites.xyz`;
      without -o the points go to stdout (`vcvt sample ... | head`)")]
struct SampleArgs {
    /// Closed triangle mesh bounding the volume: .obj, .gltf, .glb, .off or .ply.
    #[arg(long, value_name = "FILE")]
    mesh: Option<PathBuf>,
    /// Simple polygon (2D): one `x y` vertex a line; the points are then `x y` lines.
    #[arg(long, value_name = "FILE")]
    polygon: Option<PathBuf>,
    #[command(flatten)]
    shape: implicit::ImplicitArgs,
    /// Number of points (`1e6` is accepted).
    #[arg(long = "n", short = 'n', value_name = "N", value_parser = parse_count)]
    n: usize,
    /// Seed of the random points (the same seed gives the same points).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output points file (default: stdout, with the JSON summary on stderr).
    #[arg(long = "out", short = 'o', value_name = "OUT.xyz")]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
#[command(group(ArgGroup::new("shape").required(true).args(["mesh", "polygon", "implicit", "sdf_mesh", "points"])))]
#[command(after_help = "\
Example:
  vcvt sample --mesh fixtures/cube.obj --n 1000 -o sites.xyz
  vcvt clip --mesh fixtures/cube.obj --sites sites.xyz --out cells.csv --vtu cells.vtu
      the clipped Voronoi cells of those sites in the cube: one CSV row per cell (for
      `vcvt regularity cells.csv`) and the cells for ParaView")]
struct ClipArgs {
    /// Closed triangle mesh bounding the volume: .obj, .gltf, .glb, .off or .ply.
    #[arg(long, value_name = "FILE")]
    mesh: Option<PathBuf>,
    /// Simple polygon (2D): one `x y` vertex a line, either orientation; the sites are then
    /// `x y` lines too.
    #[arg(long, value_name = "FILE")]
    polygon: Option<PathBuf>,
    #[command(flatten)]
    shape: implicit::ImplicitArgs,
    /// Sites: one `x y z` point a line (`x y` with --polygon), `#` comments.
    #[arg(long, value_name = "S.xyz")]
    sites: PathBuf,
    /// Per-cell CSV `index,volume,cx,cy,cz,boundary,g`, one row per site in input order.
    #[arg(long = "out", short = 'o', value_name = "cells.csv")]
    out: Option<PathBuf>,
    /// The cells as VTK polyhedra (polygons in 2D), ASCII VTK XML, for ParaView.
    #[arg(long, value_name = "F.vtu")]
    vtu: Option<PathBuf>,
    /// The cells as Wavefront OBJ, one group `cell_<site>` each, shrunk by --shrink.
    #[arg(long, value_name = "F.obj")]
    obj: Option<PathBuf>,
    /// Shrink factor of the OBJ cells towards their centroids, in (0, 1]; 1 = no shrink.
    #[arg(long, value_name = "f", default_value_t = 0.9, requires = "obj", value_parser = parse_shrink)]
    shrink: f64,
    /// Threads (default: all cores; 0 = all cores). The result does not depend on it (bitwise).
    #[arg(long, short = 'j', value_parser = clap::value_parser!(u32).range(0..=4096))]
    threads: Option<u32>,
}

#[derive(Args, Debug)]
#[command(after_help = "\
Example:
  vcvt clip --mesh fixtures/cube.obj --sites sites.xyz --out cells.csv
  vcvt regularity cells.csv --png hist.png
      the criteria of thesis 3.3 (Gmax, Gmean, Gmedian, Grmse, Gstd) of those cells as JSON,
      their histogram of G on stderr and as a picture")]
struct RegularityArgs {
    /// Per-cell CSV: header `index,volume,cx,cy,cz,boundary,g` (at least `boundary` and `g`,
    /// any order), one row per cell; `nan` as g marks an empty cell.
    cells: PathBuf,
    /// Draw the histogram of G as a PNG picture.
    #[arg(long, value_name = "HIST.png")]
    png: Option<PathBuf>,
    /// Dimension of the tessellation, 2 or 3 (default: 2 when every row has cz = 0 exactly,
    /// else 3; required when the file has no cz column).
    #[arg(long, value_name = "2|3", value_parser = clap::value_parser!(u32).range(2..=3))]
    dim: Option<u32>,
}

/// A count: a non-negative integer, also in exponent form when that is a whole number
/// (`1000`, `1e6`, `2.5e3`); at most `2^53` (counts beyond are not sizes any machine holds,
/// and the memory check refuses far smaller ones).
fn parse_count(s: &str) -> Result<usize, String> {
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
fn parse_shrink(s: &str) -> Result<f64, String> {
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

/// How a command failed.
enum Failure {
    /// Bad input: exit status 2.
    Input(String),
    /// Anything else: exit status 1.
    Other(String),
    /// Stdout was closed by its reader (`vcvt sample ... | head -1`): exit status 0 without a
    /// message, like other Unix tools.
    BrokenPipe,
}

/// The failure of a write to stdout: [`Failure::BrokenPipe`] when the reader went away.
fn stdout_failure(e: &std::io::Error) -> Failure {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Failure::BrokenPipe
    } else {
        Failure::Other(format!("cannot write to stdout: {}", io::io_reason(e)))
    }
}

/// Writes one line to stderr, ignoring a closed stderr (never panics).
fn eprint_line(msg: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{msg}");
}

struct Log {
    quiet: bool,
    /// The subcommand (`cvt`, `clip`, ...), for the progress lines.
    command: &'static str,
}

impl Log {
    fn info(&self, msg: &str) {
        if !self.quiet {
            eprint_line(&format!("vcvt: {msg}"));
        }
    }
    fn warn(&self, msg: &str) {
        if !self.quiet {
            eprint_line(&format!("vcvt: warning: {msg}"));
        }
    }
}

/// Prints one JSON object on one line to stdout.
fn print_json(value: &impl Serialize) -> Result<(), Failure> {
    let line =
        serde_json::to_string(value).map_err(|e| Failure::Other(format!("cannot encode: {e}")))?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}")
        .and_then(|()| out.flush())
        .map_err(|e| stdout_failure(&e))
}

#[derive(Serialize)]
struct DelaunaySummary {
    points: usize,
    distinct: usize,
    tets: usize,
    seconds: f64,
    duplicates: usize,
    threads: usize,
}

/// The message for a triangulation error of the points of `path`.
fn build_error_message(path: &Path, e: &BuildError) -> String {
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

fn delaunay(args: &DelaunayArgs, log: &Log) -> Result<(), Failure> {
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

#[derive(Serialize)]
struct SampleSummary {
    points: usize,
    seconds: f64,
    seed: u64,
    volume: f64,
}

/// Loads a polygon file; errors name the file (and the line).
fn load_polygon(path: &Path) -> Result<Polygon, Failure> {
    Polygon::load(path).map_err(|e| {
        Failure::Input(match e {
            Clip2Error::Io { path, message } => {
                let reason = match message.rfind(" (os error ") {
                    Some(k) if message.ends_with(')') => &message[..k],
                    _ => &message,
                };
                format!("cannot read {}: {reason}", path.display())
            }
            e => e.to_string(),
        })
    })
}

/// Writes points as lines of `D` coordinates (shortest round-trip formatting).
fn write_points<const D: usize>(
    out: impl Write,
    points: impl Iterator<Item = [f64; D]>,
) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
    for p in points {
        for (k, x) in p.iter().enumerate() {
            if k > 0 {
                write!(w, " ")?;
            }
            write!(w, "{x:?}")?;
        }
        writeln!(w)?;
    }
    w.flush()
}

/// The common tail of `vcvt sample`: checks that all points were found, then writes them to
/// `--out` (JSON summary on stdout) or to stdout (JSON summary on stderr).
fn finish_sample<const D: usize>(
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
                    io::io_reason(&e)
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

/// Opens `--out` before the work, so that a bad path fails at once.
fn create_out(out: &Option<PathBuf>) -> Result<Option<std::fs::File>, Failure> {
    match out {
        Some(path) => Ok(Some(std::fs::File::create(path).map_err(|e| {
            Failure::Other(format!(
                "cannot write {}: {}",
                path.display(),
                io::io_reason(&e)
            ))
        })?)),
        None => Ok(None),
    }
}

/// `vcvt sample --polygon`: uniform points in a simple polygon.
fn sample_polygon(args: &SampleArgs, path: &Path, log: &Log) -> Result<(), Failure> {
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

fn sample(args: &SampleArgs, log: &Log) -> Result<(), Failure> {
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

/// The error of a command given no shape or both (clap's argument groups prevent it).
fn one_shape() -> Failure {
    Failure::Input(
        "give exactly one shape: --mesh FILE, --polygon FILE, --implicit SPEC, --sdf-mesh FILE \
         or --points FILE"
            .to_string(),
    )
}

/// Loads and validates a closed triangle mesh (`--mesh`; an inward mesh is flipped; a
/// self-intersecting one is refused): [`mesh_input::load_mesh_with`] with every check.
fn load_mesh(
    path: &Path,
    progress: &Progress,
    log: &Log,
) -> Result<(TriMesh, MeshReport), Failure> {
    mesh_input::load_mesh_with(path, Default::default(), progress, log)
}

/// Loads a polygon file (`--polygon`), showing the phase and logging its size. Errors name
/// the file and the line (bad input).
fn load_polygon_logged(path: &Path, progress: &Progress, log: &Log) -> Result<Polygon, Failure> {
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
fn with_threads<T: Send>(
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

/// The progress of a long command on stderr (not with `--quiet`): a spinner naming the phase
/// when stderr is a terminal; otherwise (a pipe, a log file) one line
/// `vcvt COMMAND: PHASE, T s` every [`progress_interval`] (2 s; the environment variable
/// `VCVT_PROGRESS_INTERVAL` sets it in seconds), from a thread of its own, so that a long
/// clip or a long optimisation is never silent. Stopped (and the spinner cleared) when dropped.
struct Progress {
    bar: Option<ProgressBar>,
    lines: Option<Ticker>,
}

/// The interval of the progress lines: `VCVT_PROGRESS_INTERVAL` seconds (a number above 0),
/// else 2 s.
fn progress_interval() -> Duration {
    std::env::var("VCVT_PROGRESS_INTERVAL")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s > 0.0 && *s < 1e6)
        .map_or(Duration::from_secs(2), Duration::from_secs_f64)
}

/// The state the progress lines are printed from.
struct TickState {
    /// The current phase.
    msg: String,
    /// Set when the command is done.
    done: bool,
}

/// The thread of the progress lines.
struct Ticker {
    shared: std::sync::Arc<(std::sync::Mutex<TickState>, std::sync::Condvar)>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Ticker {
    fn start(command: &'static str) -> Option<Ticker> {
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

    fn set(&self, msg: String) {
        if let Ok(mut st) = self.shared.0.lock() {
            st.msg = msg;
        }
    }

    /// Runs `f` with the lines held back (no line in the middle of its output).
    fn hold<R>(&self, f: impl FnOnce() -> R) -> R {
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
    fn new(log: &Log) -> Progress {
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
    fn silent() -> Progress {
        Progress {
            bar: None,
            lines: None,
        }
    }

    /// Shows `msg` as the current phase.
    fn phase(&self, msg: String) {
        if let Some(bar) = &self.bar {
            bar.set_message(msg);
        } else if let Some(t) = &self.lines {
            t.set(msg);
        }
    }

    /// Runs `f` (which prints to stderr) with the spinner hidden.
    fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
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

#[derive(Serialize)]
struct ClipSummary {
    cells: usize,
    boundary_cells: usize,
    volume: f64,
    domain_volume: f64,
    g_mean: Option<f64>,
    seconds: f64,
    dimension: u8,
    empty_cells: usize,
    duplicate_sites: usize,
    g_max: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    exact_tests: Option<usize>,
    threads: usize,
}

impl ClipSummary {
    /// The cell counts and statistics of `rows`; the other fields are zero.
    fn of(rows: impl Iterator<Item = CellRow>, dimension: u8) -> ClipSummary {
        let (mut cells, mut boundary_cells, mut empty_cells) = (0, 0, 0);
        let mut volume = regularity::CompensatedSum::ZERO;
        let (mut g_sum, mut g_count, mut g_max) = (0.0, 0usize, f64::NEG_INFINITY);
        for r in rows {
            cells += 1;
            boundary_cells += usize::from(r.boundary);
            volume.add(r.volume);
            // Empty: volume 0 (the library's empty cells have G NaN).
            if r.volume > 0.0 {
                if r.g.is_finite() {
                    g_sum += r.g;
                    g_count += 1;
                    g_max = g_max.max(r.g);
                }
            } else {
                empty_cells += 1;
            }
        }
        ClipSummary {
            cells,
            boundary_cells,
            volume: volume.value(),
            domain_volume: 0.0,
            g_mean: (g_count > 0).then(|| g_sum / g_count as f64),
            seconds: 0.0,
            dimension,
            empty_cells,
            duplicate_sites: 0,
            g_max: (g_count > 0).then_some(g_max),
            exact_tests: None,
            threads: rayon::current_num_threads(),
        }
    }
}

/// The output files of `clip` (and of `cvt`'s final tessellation), created before the
/// clipping so that a bad path fails early.
struct ClipOutputs {
    csv: Option<(File, PathBuf)>,
    vtu: Option<(File, PathBuf)>,
    obj: Option<(File, PathBuf)>,
    png: Option<(File, PathBuf)>,
}

fn write_failure(path: &Path, e: &std::io::Error) -> Failure {
    Failure::Other(format!(
        "cannot write {}: {}",
        path.display(),
        io::io_reason(e)
    ))
}

impl ClipOutputs {
    /// Creates the files given (per-cell CSV, VTU, OBJ, PNG picture).
    fn create(
        csv: &Option<PathBuf>,
        vtu: &Option<PathBuf>,
        obj: &Option<PathBuf>,
        png: &Option<PathBuf>,
    ) -> Result<ClipOutputs, Failure> {
        let open = |p: &Option<PathBuf>| -> Result<Option<(File, PathBuf)>, Failure> {
            match p {
                Some(path) => File::create(path)
                    .map(|f| Some((f, path.clone())))
                    .map_err(|e| write_failure(path, &e)),
                None => Ok(None),
            }
        };
        Ok(ClipOutputs {
            csv: open(csv)?,
            vtu: open(vtu)?,
            obj: open(obj)?,
            png: open(png)?,
        })
    }

    /// Do the outputs need the cells' boundaries?
    fn need_geometry(&self) -> bool {
        self.vtu.is_some() || self.obj.is_some() || self.png.is_some()
    }

    /// Is there any output at all?
    fn any(&self) -> bool {
        self.csv.is_some() || self.need_geometry()
    }
}

/// Writes one output file with `write`, showing the phase and logging the count it returns.
fn write_output(
    out: Option<(File, PathBuf)>,
    what: &str,
    progress: &Progress,
    log: &Log,
    write: impl FnOnce(File) -> std::io::Result<usize>,
) -> Result<(), Failure> {
    let Some((file, path)) = out else {
        return Ok(());
    };
    progress.phase(format!("writing {}", path.display()));
    let t = Instant::now();
    let n = write(file).map_err(|e| write_failure(&path, &e))?;
    progress.suspend(|| {
        log.info(&format!(
            "wrote {n} {what} to {} in {:.3} s",
            path.display(),
            t.elapsed().as_secs_f64()
        ))
    });
    Ok(())
}

/// Checks that every site is admissible for the exact predicates, naming the line of the
/// first that is not.
fn check_sites<P: Copy>(
    path: &Path,
    sites: &[P],
    check: impl Fn(P) -> Result<(), (usize, geom_predicates::InputError)>,
) -> Result<(), Failure> {
    if sites.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no sites (the file holds no point)",
            path.display()
        )));
    }
    for (index, &p) in sites.iter().enumerate() {
        if let Err((axis, e)) = check(p) {
            return Err(Failure::Input(site_message(
                path,
                index,
                &format!("{} {e}", ["x", "y", "z"].get(axis).copied().unwrap_or("a")),
            )));
        }
    }
    Ok(())
}

/// `file:line: message` for the site `index` of a sites file (`file: site index: message`
/// when the line cannot be found).
fn site_message(path: &Path, index: usize, message: &str) -> String {
    match io::point_line(path, index) {
        Some(line) => format!("{}:{line}: {message}", path.display()),
        None => format!("{}: site {index}: {message}", path.display()),
    }
}

/// Where the sites of a clip come from, for its error messages.
#[derive(Copy, Clone)]
enum SitesFrom<'a> {
    /// A sites file: a bad site is bad input, named by its line.
    File(&'a Path),
    /// Computed (the sites of `vcvt cvt`): a bad site is a failure.
    Computed,
}

impl SitesFrom<'_> {
    /// The failure of site `index`, `message` saying what is wrong with it.
    fn site(self, index: usize, message: &str) -> Failure {
        match self {
            SitesFrom::File(path) => Failure::Input(site_message(path, index, message)),
            SitesFrom::Computed => Failure::Other(format!("computed site {index}: {message}")),
        }
    }

    /// The failure of the sites as a whole.
    fn all(self, message: &str) -> Failure {
        match self {
            SitesFrom::File(path) => Failure::Input(format!("{}: {message}", path.display())),
            SitesFrom::Computed => Failure::Other(format!("computed sites: {message}")),
        }
    }
}

fn clip(args: &ClipArgs, log: &Log) -> Result<(), Failure> {
    // Everything runs in the pool of the requested size (the parallel parse, the clipping).
    let summary = with_threads(args.threads, |threads| {
        let progress = Progress::new(log);
        if let Some(shape) = implicit::load(&args.shape, &progress, log)? {
            progress.phase(format!("reading {}", args.sites.display()));
            let sites = implicit::read_sites(&args.sites)?;
            memory::check("clip", sites.len(), memory::Work::Clip { dim: 3 })?;
            let outputs = ClipOutputs::create(&args.out, &args.vtu, &args.obj, &None)?;
            let opts = shape.options(&args.shape, sites.len(), threads);
            return implicit::clip_write(
                &shape,
                &opts,
                &sites,
                SitesFrom::File(&args.sites),
                outputs,
                args.shrink,
                &progress,
                log,
            );
        }
        match (&args.mesh, &args.polygon) {
            (Some(mesh), None) => {
                implicit::refuse_implicit_options(&args.shape, "--mesh")?;
                clip3(args, mesh, threads, &progress, log)
            }
            (None, Some(polygon)) => {
                implicit::refuse_implicit_options(&args.shape, "--polygon")?;
                clip2(args, polygon, &progress, log)
            }
            // clap's argument group makes this unreachable.
            _ => Err(one_shape()),
        }
    })?;
    print_json(&summary)
}

fn clip3(
    args: &ClipArgs,
    mesh_path: &Path,
    threads: usize,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let (mesh, report) = load_mesh(mesh_path, progress, log)?;
    progress.phase(format!("reading {}", args.sites.display()));
    let sites = io::read_points3(&args.sites).map_err(|e| Failure::Input(e.to_string()))?;
    check_sites(&args.sites, &sites, geom_predicates::check_point3)?;
    memory::check("clip", sites.len(), memory::Work::Clip { dim: 3 })?;
    let outputs = ClipOutputs::create(&args.out, &args.vtu, &args.obj, &None)?;
    let shape = MeshShape {
        path: mesh_path,
        mesh: &mesh,
        volume: report.volume,
    };
    clip3_write(
        &shape,
        &sites,
        SitesFrom::File(&args.sites),
        outputs,
        args.shrink,
        threads,
        progress,
        log,
    )
}

/// The closed mesh of a 3D clip.
struct MeshShape<'a> {
    /// Its file (for messages).
    path: &'a Path,
    /// The validated mesh.
    mesh: &'a TriMesh,
    /// Its volume.
    volume: f64,
}

/// Clips the Voronoi cells of `sites` to a mesh and writes `outputs` (OBJ cells shrunk by
/// `shrink`): the common part of `vcvt clip` and of `vcvt cvt`'s final tessellation.
fn clip3_write(
    shape: &MeshShape<'_>,
    sites: &[DVec3],
    from: SitesFrom<'_>,
    outputs: ClipOutputs,
    shrink: f64,
    threads: usize,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let info = |msg: String| progress.suspend(|| log.info(&msg));
    let opts = ClipOptions {
        threads,
        meshes: outputs.need_geometry(),
    };
    progress.phase(format!("clipping {} cells", sites.len()));
    let t0 = Instant::now();
    let clipped = voronoi_clip::clip(shape.mesh, sites, &opts).map_err(|e| {
        let msg = e.to_string();
        match e {
            ClipError::InvalidSite { index, message } => from.site(index, &message),
            ClipError::NoSites => from.all(&msg),
            ClipError::InvalidMesh { .. } | ClipError::NotClosed { .. } => {
                Failure::Input(format!("{}: {msg}", shape.path.display()))
            }
        }
    })?;
    let seconds = t0.elapsed().as_secs_f64();
    mesh_input::check_cells(&clipped.cells, shape.volume)
        .map_err(|m| Failure::Input(format!("{}: {m}", shape.path.display())))?;
    let mut summary = ClipSummary::of(clipped.cells.iter().map(CellRow::from), 3);
    summary.domain_volume = shape.volume;
    summary.seconds = seconds;
    summary.duplicate_sites = clipped.stats.duplicate_sites;
    summary.exact_tests = Some(clipped.stats.exact_tests);
    info(format!(
        "{} cells ({} on the boundary, {} empty) in {seconds:.3} s on {} threads",
        summary.cells, summary.boundary_cells, summary.empty_cells, summary.threads
    ));
    write_cells3(
        outputs,
        &clipped.cells,
        &clipped.meshes,
        shrink,
        progress,
        log,
    )?;
    Ok(summary)
}

/// Writes the 3D outputs (CSV, VTU, OBJ shrunk by `shrink`, PNG) of clipped cells: the mesh
/// clip's and the implicit clip's (`implicit::clip_write`).
fn write_cells3(
    outputs: ClipOutputs,
    cells: &[voronoi_clip::Cell],
    meshes: &[voronoi_clip::CellMesh],
    shrink: f64,
    progress: &Progress,
    log: &Log,
) -> Result<(), Failure> {
    let ClipOutputs { csv, vtu, obj, png } = outputs;
    write_output(csv, "cells", progress, log, |f| {
        output::write_csv(f, cells.iter().map(CellRow::from)).map(|()| cells.len())
    })?;
    write_output(vtu, "polyhedra", progress, log, |f| {
        output::write_vtu3(f, cells, meshes)
    })?;
    write_output(obj, "cells", progress, log, |f| {
        output::write_obj3(f, cells, meshes, shrink)
    })?;
    write_output(png, "cells in a picture", progress, log, |f| {
        render::png3(f, cells, meshes)
    })
}

/// Sites equal to an earlier one (`-0.0 == 0.0`).
fn duplicates2(sites: &[DVec2]) -> usize {
    let mut keys: Vec<(u64, u64)> = sites
        .iter()
        .map(|p| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits()))
        .collect();
    keys.sort_unstable();
    keys.windows(2).filter(|w| w[0] == w[1]).count()
}

fn clip2(
    args: &ClipArgs,
    polygon_path: &Path,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let polygon = load_polygon_logged(polygon_path, progress, log)?;
    progress.phase(format!("reading {}", args.sites.display()));
    let sites = io::read_points2(&args.sites).map_err(|e| Failure::Input(e.to_string()))?;
    check_sites(&args.sites, &sites, geom_predicates::check_point2)?;
    memory::check("clip", sites.len(), memory::Work::Clip { dim: 2 })?;
    let outputs = ClipOutputs::create(&args.out, &args.vtu, &args.obj, &None)?;
    clip2_write(
        polygon_path,
        &polygon,
        &sites,
        SitesFrom::File(&args.sites),
        outputs,
        args.shrink,
        progress,
        log,
    )
}

/// Clips the Voronoi cells of `sites` to a polygon (read from `polygon_path`) and writes
/// `outputs` (OBJ cells shrunk by `shrink`): the common part of `vcvt clip --polygon` and of
/// `vcvt cvt --polygon`'s final tessellation.
fn clip2_write(
    polygon_path: &Path,
    polygon: &Polygon,
    sites: &[DVec2],
    from: SitesFrom<'_>,
    outputs: ClipOutputs,
    shrink: f64,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let info = |msg: String| progress.suspend(|| log.info(&msg));
    progress.phase(format!("clipping {} cells", sites.len()));
    let t0 = Instant::now();
    let cells = voronoi_clip::clip2::clip_voronoi_2d(polygon, sites).map_err(|e| match e {
        Clip2Error::BadSite {
            index,
            axis,
            problem,
        } => from.site(
            index,
            &format!("{} {problem}", ["x", "y"].get(axis).copied().unwrap_or("a")),
        ),
        Clip2Error::Internal { .. } => Failure::Other(e.to_string()),
        Clip2Error::BadParameter { .. } => from.all(&e.to_string()),
        e => Failure::Input(format!("{}: {e}", polygon_path.display())),
    })?;
    let seconds = t0.elapsed().as_secs_f64();
    let mut summary = ClipSummary::of(cells.iter().map(CellRow::from), 2);
    summary.domain_volume = polygon.area();
    summary.seconds = seconds;
    summary.duplicate_sites = duplicates2(sites);
    info(format!(
        "{} cells ({} on the boundary, {} empty) in {seconds:.3} s on {} threads",
        summary.cells, summary.boundary_cells, summary.empty_cells, summary.threads
    ));
    let ClipOutputs { csv, vtu, obj, png } = outputs;
    let cells = &cells;
    write_output(csv, "cells", progress, log, |f| {
        output::write_csv(f, cells.iter().map(CellRow::from)).map(|()| cells.len())
    })?;
    write_output(vtu, "polygons", progress, log, |f| {
        output::write_vtu2(f, cells)
    })?;
    write_output(obj, "cells", progress, log, |f| {
        output::write_obj2(f, cells, shrink)
    })?;
    write_output(png, "cells in a picture", progress, log, |f| {
        render::png2(f, cells, polygon)
    })?;
    Ok(summary)
}

/// The criteria of a set of cells in the JSON summary of `vcvt regularity`.
#[derive(Serialize)]
struct CriteriaSummary {
    cells: usize,
    g_max: f64,
    g_mean: f64,
    g_median: f64,
    g_rmse: f64,
    g_std: f64,
    g_min: f64,
}

impl From<&Criteria> for CriteriaSummary {
    fn from(c: &Criteria) -> CriteriaSummary {
        CriteriaSummary {
            cells: c.cells,
            g_max: c.g_max,
            g_mean: c.g_mean,
            g_median: c.g_median,
            g_rmse: c.g_rmse,
            g_std: c.g_std,
            g_min: c.g_min,
        }
    }
}

/// The fixed-bin histogram in the JSON summary of `vcvt regularity`.
#[derive(Serialize)]
struct HistogramSummary {
    lo: f64,
    hi: f64,
    counts: Vec<u64>,
    below: u64,
    above: u64,
}

#[derive(Serialize)]
struct RegularitySummary {
    cells: usize,
    g_max: Option<f64>,
    g_mean: Option<f64>,
    g_median: Option<f64>,
    g_rmse: Option<f64>,
    g_std: Option<f64>,
    dimension: u32,
    g_optimal: f64,
    g_min: Option<f64>,
    empty_cells: usize,
    boundary_cells: usize,
    interior: Option<CriteriaSummary>,
    histogram: HistogramSummary,
}

/// The dimension of `vcvt regularity`: `--dim`, else detected from the `cz` column (with a
/// note on stderr).
fn regularity_dim(args: &RegularityArgs, cz: cells::Cz, log: &Log) -> Result<Dim, Failure> {
    let file = args.cells.display();
    if let Some(m) = args.dim {
        let dim = Dim::from_m(m)
            .ok_or_else(|| Failure::Input(format!("--dim {m}: the dimension is 2 or 3")))?;
        if let (Dim::Two, cells::Cz::NonZero { line, value }) = (dim, cz) {
            log.warn(&format!(
                "{file}:{line}: cz = {value:?} is not 0, but --dim 2 treats the cells as 2D"
            ));
        }
        return Ok(dim);
    }
    match cz {
        cells::Cz::Missing => Err(Failure::Input(format!(
            "{file}:1: no column `cz` to detect the dimension from: give --dim 2 or --dim 3"
        ))),
        cells::Cz::AllZero => {
            log.info(&format!(
                "{file}: dimension 2 (every cz is 0; --dim 3 for 3D cells whose centroids \
                 all lie in the plane z = 0)"
            ));
            Ok(Dim::Two)
        }
        cells::Cz::NonZero { line, .. } => {
            log.info(&format!("{file}: dimension 3 (line {line} has cz != 0)"));
            Ok(Dim::Three)
        }
    }
}

fn regularity_command(args: &RegularityArgs, log: &Log) -> Result<(), Failure> {
    let csv = cells::read_cells_csv(&args.cells).map_err(|e| Failure::Input(e.to_string()))?;
    let dim = regularity_dim(args, csv.cz, log)?;
    let all = Criteria::of(&csv.g, dim);
    let interior = Criteria::of_interior(&csv.g, &csv.boundary, dim);
    let hist = Histogram::fixed(dim).filled(&csv.g);
    let cells = csv.g.len();
    let empty_cells = csv.g.iter().filter(|g| !g.is_finite()).count();
    let boundary_cells = csv.boundary.iter().filter(|&&b| b).count();
    if !log.quiet {
        let mut text = format!(
            "G of {} non-empty cells of {} (dimension {}, G{} = {:.7}; {} empty), fixed bins of \
             {:.4}:\n",
            cells - empty_cells,
            args.cells.display(),
            dim.m(),
            dim.m(),
            dim.g_optimal(),
            empty_cells,
            hist.bin_width()
        );
        text.push_str(&hist.to_text(50));
        let _ = std::io::stderr().lock().write_all(text.as_bytes());
    }
    if let Some(path) = &args.png {
        let rgb = plot::render(&plot::HistogramPlot {
            hist: &hist,
            dim,
            cells,
            empty_cells,
            boundary_cells,
            all: all.as_ref(),
            interior: interior.as_ref(),
        })
        .map_err(Failure::Other)?;
        File::create(path)
            .and_then(|f| plot::write_png(f, &rgb, plot::WIDTH, plot::HEIGHT))
            .map_err(|e| write_failure(path, &e))?;
        log.info(&format!("wrote the histogram to {}", path.display()));
    }
    print_json(&RegularitySummary {
        cells,
        g_max: all.map(|c| c.g_max),
        g_mean: all.map(|c| c.g_mean),
        g_median: all.map(|c| c.g_median),
        g_rmse: all.map(|c| c.g_rmse),
        g_std: all.map(|c| c.g_std),
        dimension: dim.m(),
        g_optimal: dim.g_optimal(),
        g_min: all.map(|c| c.g_min),
        empty_cells,
        boundary_cells,
        interior: interior.as_ref().map(CriteriaSummary::from),
        histogram: HistogramSummary {
            lo: hist.lo,
            hi: hist.hi,
            counts: hist.counts.clone(),
            below: hist.below,
            above: hist.above,
        },
    })
}

fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Usage errors: status 2 on stderr; --help / --version: status 0 on stdout.
            let _ = e.print();
            return ExitCode::from(e.exit_code().clamp(0, 255) as u8);
        }
    };
    let log = Log {
        quiet: cli.quiet,
        command: match &cli.command {
            Command::Delaunay(_) => "delaunay",
            Command::Sample(_) => "sample",
            Command::Clip(_) => "clip",
            Command::Regularity(_) => "regularity",
            Command::Cvt(_) => "cvt",
        },
    };
    let result = match &cli.command {
        Command::Delaunay(args) => delaunay(args, &log),
        Command::Sample(args) => sample(args, &log),
        Command::Clip(args) => clip(args, &log),
        Command::Regularity(args) => regularity_command(args, &log),
        Command::Cvt(args) => cvt::cvt(args, &log),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprint_line(&format!("error: {msg}"));
            ExitCode::from(2)
        }
        Err(Failure::Other(msg)) => {
            eprint_line(&format!("error: {msg}"));
            ExitCode::from(1)
        }
        Err(Failure::BrokenPipe) => ExitCode::SUCCESS,
    }
}

fn main() -> ExitCode {
    // Last resort: every input case is handled explicitly, a panic is a bug.
    std::panic::set_hook(Box::new(|info| {
        eprint_line(&format!("error: internal error: {info}"));
    }));
    std::panic::catch_unwind(run).unwrap_or(ExitCode::from(1))
}

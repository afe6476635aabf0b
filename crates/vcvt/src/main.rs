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
//! vcvt animate track --gltf F.glb [--animation NAME] [--fps 30] [--frames A:B] [--cells N]
//!          [--patches K] [--window W] [--iters I] [--template-iters J] [--points-noise s]
//!          [--surface-points M] [--seed S] [--threads N] --out DIR [--quiet]
//! ```
//!
//! `animate track` (module `cmd::animate`, crate `animate`, thesis 6.2.3-6.2.5): see
//! `vcvt animate track --help`; besides the contract's files it writes `DIR/errors.csv` (per
//! frame: `frame,surface_error_mean,surface_error_max,point_error_mean,decompose_seconds,
//! observe_seconds,track_seconds`) and adds `observe_seconds_per_frame`, `template_seconds`,
//! `h`, `animation`, `first_frame`, `last_frame`, `boundary_cells` and `seed` to the JSON line.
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
//! their centroids by `--shrink f` (default 0.9, in `(0, 1]`); see `mesh_io::write`. A spinner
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

mod cmd;
mod cvt;
mod implicit;
mod memory;
mod mesh_input;
mod progress;
mod report;
mod trace;

use clap::{Parser, Subcommand};
use cmd::{clip::ClipArgs, delaunay::DelaunayArgs, regularity::RegularityArgs, sample::SampleArgs};
use mesh_io::{cells_csv as cells, xyz as io};
use report::{eprint_line, Failure, Log};
use std::process::ExitCode;

// The commands' shared items at the crate root, where `cvt`, `implicit`, `memory` and
// `mesh_input` name them (`crate::Failure`, `crate::Progress`, ...).
use cmd::clip::{clip2_write, clip3_write, MeshShape};
use cmd::clip_outputs::{write_cells3, ClipOutputs, ClipSummary};
use cmd::regularity::CriteriaSummary;
use cmd::sites::{check_sites, SitesFrom};
use cmd::{
    create_out, load_mesh, load_polygon_logged, one_shape, parse_count, with_threads, write_points,
};
use progress::Progress;
use report::{print_json, write_failure};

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
    /// CVT-based shape animation (thesis 6.2): `vcvt animate track`.
    #[command(subcommand)]
    Animate(cmd::animate::AnimateCommand),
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
            Command::Animate(_) => "animate",
        },
    };
    let result = match &cli.command {
        Command::Delaunay(args) => cmd::delaunay::delaunay(args, &log),
        Command::Sample(args) => cmd::sample::sample(args, &log),
        Command::Clip(args) => cmd::clip::clip(args, &log),
        Command::Regularity(args) => cmd::regularity::regularity_command(args, &log),
        Command::Cvt(args) => cvt::cvt(args, &log),
        Command::Animate(cmd) => cmd::animate::animate(cmd, &log),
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

//! `vcvt`: volumetric centroidal Voronoi tessellations from the command line.
//!
//! ```text
//! vcvt delaunay POINTS.xyz [--threads N] [--seed S] [--quiet]
//! vcvt sample --mesh MESH --n N [--seed S] [-o OUT.xyz] [--quiet]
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
//! Exit status: 0 on success; 2 on bad input (unreadable file, malformed line, degenerate point
//! set; the message names the file and, where it applies, the line); 1 on any other failure.
//! The full interface is documented in `docs/vcvt-cli.md`.

mod io;

use clap::{Args, Parser, Subcommand};
use delaunay3::{BuildError, BuildOptions, Triangulation};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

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
}

#[derive(Args, Debug)]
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
struct SampleArgs {
    /// Closed triangle mesh bounding the volume: .obj, .gltf, .glb, .off or .ply.
    #[arg(long, value_name = "FILE")]
    mesh: PathBuf,
    /// Number of points.
    #[arg(long = "n", short = 'n', value_name = "N")]
    n: usize,
    /// Seed of the random points (the same seed gives the same points).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output points file (default: stdout, with the JSON summary on stderr).
    #[arg(long = "out", short = 'o', value_name = "OUT.xyz")]
    out: Option<PathBuf>,
}

/// How a command failed.
enum Failure {
    /// Bad input: exit status 2.
    Input(String),
    /// Anything else: exit status 1.
    Other(String),
}

/// Writes one line to stderr, ignoring a closed stderr (never panics).
fn eprint_line(msg: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{msg}");
}

struct Log {
    quiet: bool,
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
        .map_err(|e| Failure::Other(format!("cannot write to stdout: {e}")))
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
    let (t, seconds, threads) = match args.threads {
        None | Some(0) => work(0)?,
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k as usize)
            .thread_name(|i| format!("vcvt-{i}"))
            .build()
            .map_err(|e| Failure::Other(format!("cannot start {k} threads: {e}")))?
            .install(|| work(k as usize))?,
    };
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

/// Writes points as `x y z` lines (shortest round-trip formatting).
fn write_points(out: impl Write, points: &[glam::DVec3]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
    for p in points {
        writeln!(w, "{:?} {:?} {:?}", p.x, p.y, p.z)?;
    }
    w.flush()
}

fn sample(args: &SampleArgs, log: &Log) -> Result<(), Failure> {
    let t_load = Instant::now();
    let (mesh, report) = voronoi_clip::mesh::load_validated(&args.mesh)
        .map_err(|e| Failure::Input(e.to_string()))?;
    log.info(&format!(
        "read {}: {} vertices, {} triangles, {} component{}, volume {:e} in {:.3} s",
        args.mesh.display(),
        mesh.vertices.len(),
        mesh.triangles.len(),
        report.components,
        if report.components == 1 { "" } else { "s" },
        report.volume,
        t_load.elapsed().as_secs_f64()
    ));
    for w in &report.warnings {
        log.warn(&format!("{}: {w}", args.mesh.display()));
    }
    // Open the output before the work, so that a bad path fails at once.
    let file = match &args.out {
        Some(path) => Some(std::fs::File::create(path).map_err(|e| {
            Failure::Other(format!(
                "cannot write {}: {}",
                path.display(),
                io::io_reason(&e)
            ))
        })?),
        None => None,
    };
    let t0 = Instant::now();
    let points = voronoi_clip::mesh::sample_inside(&mesh, args.n, args.seed);
    let seconds = t0.elapsed().as_secs_f64();
    if points.len() < args.n {
        return Err(Failure::Other(format!(
            "{}: found only {} of {} points inside",
            args.mesh.display(),
            points.len(),
            args.n
        )));
    }
    log.info(&format!("{} points in {seconds:.3} s", points.len()));
    let summary = SampleSummary {
        points: points.len(),
        seconds,
        seed: args.seed,
        volume: report.volume,
    };
    match (file, &args.out) {
        (Some(f), Some(path)) => {
            write_points(f, &points).map_err(|e| {
                Failure::Other(format!(
                    "cannot write {}: {}",
                    path.display(),
                    io::io_reason(&e)
                ))
            })?;
            print_json(&summary)
        }
        _ => {
            write_points(std::io::stdout().lock(), &points).map_err(|e| {
                Failure::Other(format!("cannot write to stdout: {}", io::io_reason(&e)))
            })?;
            let line = serde_json::to_string(&summary)
                .map_err(|e| Failure::Other(format!("cannot encode: {e}")))?;
            eprint_line(&line);
            Ok(())
        }
    }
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
    let log = Log { quiet: cli.quiet };
    let result = match &cli.command {
        Command::Delaunay(args) => delaunay(args, &log),
        Command::Sample(args) => sample(args, &log),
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
    }
}

fn main() -> ExitCode {
    // Last resort: every input case is handled explicitly, a panic is a bug.
    std::panic::set_hook(Box::new(|info| {
        eprint_line(&format!("error: internal error: {info}"));
    }));
    std::panic::catch_unwind(run).unwrap_or(ExitCode::from(1))
}

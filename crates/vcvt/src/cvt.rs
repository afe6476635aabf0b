//! `vcvt cvt`: a centroidal Voronoi tessellation of a mesh or a polygon by optimisation
//! (crate `cvt-opt`).
//!
//! The steps: load and validate the shape (as `vcvt clip` does; without a shape the built-in
//! ball of [`builtin_ball`], with a picture `cvt.png`), check that the sites fit in memory
//! (module `memory`), draw the initial sites ([`initial_sites`]), minimise the CVT energy with
//! the method of `--method` ([`optimiser`]) under the stop rules of [`cvt_opt::Stop`] — a
//! gradient rule always (`--grad-rule`: by default the dimensionless
//! `||g|| / (2 sqrt(n) (V/n)^((m+1)/m)) < 1e-7` of [`cvt_opt::GradStop::Scaled`], the same for
//! a shape at any scale; `--grad-rule thesis` the thesis's `||g|| / ||X|| < 1e-10`, Quinn et
//! al. 2012, whose ratio grows with the cube of the shape's size), at most `--iters`
//! iterations, and with `--rel-error e` the relative error `(E - E_m) / E_m <= e` of
//! Algorithm 1 — then print the JSON summary and write the outputs: the final sites
//! (`--sites-out`, the writer of `vcvt sample`) and the final tessellation (`--out`, `--vtu`,
//! `--png`), clipped once more through `vcvt clip`'s code path.
//!
//! `--init hammersley|lattice` come from `cvt_opt::initial_sites` (a lattice may hold only a
//! nearby count of sites: the count obtained is used, reported in `sites` beside
//! `sites_requested`, and logged); `--method montecarlo` is `cvt_opt::monte_carlo` (Lu et al.
//! 2012: `--perturbations K` rounds, 200 by default as in the thesis, each local minimisation
//! under the stop rules above). `--hierarchical [--levels s]` is the hierarchical CVT of crate
//! `hier-cvt` (thesis chapter 4: `s` subdivisions, capped at `floor(log_a n)`, default the cap;
//! `--init random|lattice` starts the coarse CVT; updates by L-BFGS, every level to the stop
//! rules), with each level in the JSON's `levels` ([`hierarchical`]).

use crate::trace::Trace;
use crate::{
    clip2_write, clip3_write, create_out, load_mesh, load_polygon_logged, one_shape, print_json,
    with_threads, write_failure, write_points, ClipOutputs, CriteriaSummary, Failure, Log,
    MeshShape, Progress, SitesFrom,
};
use clap::{ArgGroup, Args, ValueEnum};
use cvt_opt::{CvtError, Domain, GradStop, Outcome, Stop, StopReason, Tessellated};
use glam::{DVec2, DVec3};
use regularity::criteria::{optimal_energy, relative_error, Criteria};
use serde::Serialize;
use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tessellation::Tessellator;
use voronoi_clip::{MeshDomain, PolygonDomain};

/// What one iteration reports (`cvt_opt::Progress`; renamed beside the spinner `Progress`).
type Step = cvt_opt::Progress;

/// `--grad-rule`: which gradient rule stops the iterations (always on).
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum GradRule {
    /// `||g|| / (2 sqrt(n) (V/n)^((m+1)/m)) < e` (default e = 1e-7): the RMS distance of the
    /// sites to their centroids in units of the mean spacing; the same for any scale.
    Scaled,
    /// The thesis's `||g|| / ||X|| < e` (default e = 1e-10; Quinn et al. 2012): depends on the
    /// shape's size (the ratio grows with its cube) and position.
    Thesis,
}

/// The number of sites when `--sites` is not given.
pub const DEFAULT_SITES: usize = 1000;

/// The picture the built-in default (no shape given) writes when `--png` is not given.
pub const DEFAULT_PNG: &str = "cvt.png";

/// What `vcvt cvt --help` shows after the options.
pub const EXAMPLES: &str = "\
Examples:
  vcvt cvt
      a CVT of 1000 sites in the built-in unit ball; prints the JSON summary with the
      criteria and draws the cells to cvt.png
  vcvt cvt --mesh fixtures/cube.obj --n 1000 --out cells.csv --png cvt.png
      1000 sites in a mesh (L-BFGS from random sites to the scaled gradient rule); the cells
      as CSV (for `vcvt regularity`) and a picture coloured by G
  vcvt cvt --implicit 'torus(1,0.3)' --n 2000 --init lattice --rel-error 0.05
      a BCC start in an implicit torus, stopped by Algorithm 1 at 5 % above E_m";

/// `--init`: how the initial sites are placed.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Init {
    /// Uniform random points inside the shape (reproducible for `--seed`).
    Random,
    /// The Hammersley points of the bounding box that fall inside, their count searched so
    /// that exactly N do (Quinn et al. 2012; thesis 4.2.3).
    Hammersley,
    /// A hexagonal (2D) or BCC (3D) lattice, its spacing bisected so that N points fall
    /// inside, or the nearest reachable count.
    Lattice,
}

/// `--method`: the optimiser.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Lloyd's algorithm: every site moves to its cell's centroid.
    Lloyd,
    /// L-BFGS on the CVT energy (Liu et al. 2009).
    Lbfgs,
    /// Global Monte Carlo (Lu et al. 2012): L-BFGS, then `--perturbations` rounds of perturb
    /// and re-minimise, keeping the lower energy.
    Montecarlo,
}

/// The name of a `clap` value as it is typed on the command line.
fn value_name(v: impl ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

/// The arguments of `vcvt cvt`.
#[derive(Args, Debug)]
#[command(group(ArgGroup::new("shape").required(false).args(["mesh", "polygon", "implicit", "sdf_mesh", "points"])))]
#[command(after_help = EXAMPLES)]
pub struct CvtArgs {
    /// Closed triangle mesh bounding the volume: .obj, .gltf, .glb, .off or .ply.
    #[arg(long, value_name = "FILE")]
    mesh: Option<PathBuf>,
    /// Simple polygon (2D): one `x y` vertex a line, either orientation.
    #[arg(long, value_name = "FILE")]
    polygon: Option<PathBuf>,
    #[command(flatten)]
    shape: crate::implicit::ImplicitArgs,
    /// Number of sites (at least 1; `1e6` is accepted); `--n N` is the same.
    #[arg(long = "sites", visible_alias = "n", short = 'n', value_name = "N",
          value_parser = parse_sites, default_value_t = DEFAULT_SITES)]
    sites: usize,
    /// Initial sites.
    #[arg(long, value_enum, default_value_t = Init::Random)]
    init: Init,
    /// Hierarchical CVT (thesis chapter 4, crate hier-cvt): subdivide a coarse CVT at its
    /// Delaunay edges' midpoints, level by level.
    #[arg(long)]
    hierarchical: bool,
    /// Subdivisions of the hierarchy (with --hierarchical; default and cap floor(log_a N),
    /// a = 4 in 2D, 8 in 3D).
    #[arg(long, value_name = "s", requires = "hierarchical",
          value_parser = clap::value_parser!(u32).range(1..))]
    levels: Option<u32>,
    /// Optimiser.
    #[arg(long, value_enum, default_value_t = Method::Lbfgs)]
    method: Method,
    /// At most K iterations (0: evaluate the initial sites only).
    #[arg(long, value_name = "K", default_value_t = 1000)]
    iters: usize,
    /// The gradient stop rule: `scaled` (dimensionless, the default) or `thesis`
    /// (||g||/||X||, depends on the shape's size).
    #[arg(long = "grad-rule", value_enum, default_value_t = GradRule::Scaled)]
    grad_rule: GradRule,
    /// The gradient rule's threshold (default 1e-7 for `scaled`, 1e-10 for `thesis`; 0
    /// turns the gradient rule off).
    #[arg(long = "grad-tol", value_name = "e", value_parser = parse_grad_tol)]
    grad_tol: Option<f64>,
    /// Also stop when the relative error (E - E_m)/E_m to the optimal energy is at most e
    /// (Algorithm 1); e > 0.
    #[arg(long = "rel-error", value_name = "e", value_parser = parse_rel_error,
          allow_negative_numbers = true)]
    rel_error: Option<f64>,
    /// Seed of the initial sites and the Monte Carlo perturbations (the same seed gives the
    /// same CVT).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Monte Carlo rounds K, at least 1 (with --method montecarlo; default 200).
    #[arg(long, value_name = "K")]
    perturbations: Option<usize>,
    /// Per-cell CSV of the final tessellation `index,volume,cx,cy,cz,boundary,g`.
    #[arg(long = "out", short = 'o', value_name = "cells.csv")]
    out: Option<PathBuf>,
    /// The final sites, one `x y z` line each (`x y` with --polygon).
    #[arg(long = "sites-out", value_name = "X.xyz")]
    sites_out: Option<PathBuf>,
    /// The final cells as VTK polyhedra (polygons in 2D), for ParaView.
    #[arg(long, value_name = "F.vtu")]
    vtu: Option<PathBuf>,
    /// A picture of the final cells coloured by G (in 3D the half behind a cut plane).
    #[arg(long, value_name = "F.png")]
    png: Option<PathBuf>,
    /// Threads (default: all cores; 0 = all cores).
    #[arg(long, short = 'j', value_parser = clap::value_parser!(u32).range(0..=4096))]
    threads: Option<u32>,
    /// The convergence, one CSV line per iteration:
    /// `iteration,clips,seconds,energy,g_mean,grad_rel` (counts and seconds from the run's
    /// start, across the levels of a hierarchical run).
    #[arg(long, value_name = "F.csv")]
    trace: Option<PathBuf>,
    /// Also stop once an iterate's Gmean is at most g (not with --hierarchical, whose coarse
    /// levels would meet it early); the JSON's `stop` is then `target_gmean`.
    #[arg(long = "target-gmean", value_name = "g", value_parser = parse_target_gmean,
          allow_negative_numbers = true,
          conflicts_with = "hierarchical")]
    target_gmean: Option<f64>,
}

/// `--target-gmean`: a positive finite number.
fn parse_target_gmean(s: &str) -> Result<f64, String> {
    let g: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if g.is_finite() && g > 0.0 {
        Ok(g)
    } else {
        Err(format!("{s} is not a positive Gmean"))
    }
}

/// `--sites`: a count of at least 1 (see [`crate::parse_count`]).
fn parse_sites(s: &str) -> Result<usize, String> {
    let n = crate::parse_count(s).map_err(|e| format!("{e} (a count of sites)"))?;
    if n == 0 {
        return Err("a CVT needs at least one site".to_string());
    }
    Ok(n)
}

/// `--grad-tol`: a finite number, at least 0.
fn parse_grad_tol(s: &str) -> Result<f64, String> {
    let e: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if e.is_finite() && e >= 0.0 {
        Ok(e)
    } else {
        Err(format!("{s} is not a threshold of at least 0"))
    }
}

/// The stop rules of `--iters`, `--grad-rule`, `--grad-tol` and `--rel-error`.
fn stop_rules(args: &CvtArgs) -> Stop {
    Stop {
        max_iters: args.iters,
        grad: grad_stop(args),
        rel_error: args.rel_error,
    }
}

/// The gradient rule of `--grad-rule` and `--grad-tol`.
fn grad_stop(args: &CvtArgs) -> GradStop {
    match (args.grad_rule, args.grad_tol) {
        (_, Some(0.0)) => GradStop::Off,
        (GradRule::Scaled, e) => GradStop::Scaled(e.unwrap_or(cvt_opt::SCALED_TOL)),
        (GradRule::Thesis, e) => GradStop::Thesis(e.unwrap_or(cvt_opt::THESIS_TOL)),
    }
}

/// `--perturbations`: only with `--method montecarlo`, and at least one round (0 rounds would
/// be `--method lbfgs` reported as Monte Carlo).
fn perturbations(args: &CvtArgs) -> Result<usize, Failure> {
    match (args.method, args.perturbations) {
        (Method::Montecarlo, None) => Ok(200),
        (Method::Montecarlo, Some(0)) => Err(Failure::Input(
            "--perturbations 0: Monte Carlo needs at least 1 round (the local minimisation \
             alone is --method lbfgs)"
                .into(),
        )),
        (Method::Montecarlo, Some(k)) => Ok(k),
        (m, Some(k)) => Err(Failure::Input(format!(
            "--perturbations {k} applies to --method montecarlo only, not --method {}",
            value_name(m)
        ))),
        (_, None) => Ok(0),
    }
}

/// `--rel-error`: a finite number above 0.
fn parse_rel_error(s: &str) -> Result<f64, String> {
    let e: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if e.is_finite() && e > 0.0 {
        Ok(e)
    } else {
        Err(format!("{s} is not a relative error above 0"))
    }
}

/// One level of `--hierarchical` in the JSON summary (thesis Table 4.1 and the update).
#[derive(Serialize)]
struct LevelSummary {
    level: usize,
    target: usize,
    subdivided: usize,
    added: usize,
    dropped: usize,
    outside: usize,
    iterations: usize,
    clips: usize,
    energy: f64,
    rel_error: f64,
    g_mean: Option<f64>,
    seconds: f64,
}

/// The coarse CVT's start of `--hierarchical` (`None` without it); bad input when the other
/// options do not apply to a hierarchy. Checked before any output file is created.
fn hier_start(args: &CvtArgs) -> Result<Option<hier_cvt::Start>, Failure> {
    if !args.hierarchical {
        return Ok(None);
    }
    if args.method != Method::Lbfgs {
        return Err(Failure::Input(format!(
            "--hierarchical updates every level with L-BFGS (thesis 4.1.3): --method {} does not apply",
            value_name(args.method)
        )));
    }
    match args.init {
        Init::Random => Ok(Some(hier_cvt::Start::Random)),
        Init::Lattice => Ok(Some(hier_cvt::Start::Lattice)),
        Init::Hammersley => Err(Failure::Input(
            "--hierarchical starts from --init random or --init lattice (thesis 4.1.4)".into(),
        )),
    }
}

/// A hierarchy's final outcome, its levels and the subdivisions used.
type HierRun = (Outcome, Vec<LevelSummary>, u32);

/// `--hierarchical [--levels s]`: the hierarchical CVT of `hier-cvt` (L-BFGS updates; the
/// coarse CVT from `--init random` or `--init lattice`), or `None` without `--hierarchical`.
fn hierarchical(
    args: &CvtArgs,
    domain: &dyn Domain,
    stop: Stop,
    report: &mut dyn FnMut(usize, &Step) -> bool,
) -> Option<Result<HierRun, Failure>> {
    if !args.hierarchical {
        return None;
    }
    let start = match hier_start(args) {
        Ok(s) => s?,
        Err(e) => return Some(Err(e)),
    };
    let opts = hier_cvt::HierOptions {
        subdivisions: args.levels.unwrap_or(u32::MAX),
        start,
        seed: args.seed,
        coarse: Stop {
            max_iters: stop.max_iters,
            grad: stop.grad,
            rel_error: None,
        },
        last: stop,
        top_up: hier_cvt::TopUp::Largest,
    };
    Some(
        hier_cvt::hierarchical(domain, args.sites, opts, report)
            .map(|h| {
                let levels = h
                    .levels
                    .iter()
                    .map(|l| LevelSummary {
                        level: l.level,
                        target: l.target,
                        subdivided: l.subdivided,
                        added: l.added,
                        dropped: l.dropped,
                        outside: l.outside,
                        iterations: l.iterations,
                        clips: l.clips,
                        energy: l.energy,
                        rel_error: l.rel_error,
                        g_mean: l.criteria.map(|c| c.g_mean),
                        seconds: l.seconds,
                    })
                    .collect();
                let mut out = h.outcome;
                out.progress.evals = h.clips;
                (out, levels, h.subdivisions)
            })
            .map_err(|e| Failure::Other(format!("hierarchical: {e}"))),
    )
}

/// The initial sites of `--init` in `domain` (flat, `m` coordinates a site), reproducible
/// for `seed`, with what `cvt_opt::initial_sites` says of them. A lattice may hold only a
/// nearby count: the sites returned are then fewer or more than `n`.
pub fn initial_sites(
    domain: &dyn Domain,
    n: usize,
    init: Init,
    seed: u64,
) -> Result<cvt_opt::InitResult, Failure> {
    let how = match init {
        Init::Random => cvt_opt::Init::Random,
        Init::Hammersley => cvt_opt::Init::Hammersley,
        Init::Lattice => cvt_opt::Init::Lattice,
    };
    let r = cvt_opt::initial_sites(domain, n, how, seed).map_err(|e| match e {
        CvtError::BadParameter { .. } | CvtError::BadSites { .. } => {
            Failure::Input(format!("--init {}: {e}", value_name(init)))
        }
        CvtError::Clip(_) | CvtError::Triangulation(_) => {
            Failure::Other(format!("--init {}: {e}", value_name(init)))
        }
    })?;
    let m = domain.dim().m() as usize;
    if r.sites.is_empty() || r.sites.len() != r.n_obtained * m {
        return Err(Failure::Other(format!(
            "--init {}: found {} of {n} initial sites inside the shape ({})",
            value_name(init),
            r.sites.len() / m,
            r.detail
        )));
    }
    Ok(r)
}

/// An optimiser: from the initial sites to a CVT under the stop rules, each iteration
/// reported to the callback (which returns `false` to stop).
pub type Optimiser<'a> = Box<
    dyn Fn(&dyn Domain, &[f64], Stop, &mut dyn FnMut(&Step) -> bool) -> Result<Outcome, CvtError>
        + 'a,
>;

/// The optimiser of `--method` (`seed` and `perturbations` for Monte Carlo).
pub fn optimiser<'a>(method: Method, seed: u64, perturbations: usize) -> Optimiser<'a> {
    match method {
        Method::Lloyd => Box::new(|d, x, stop, f| cvt_opt::lloyd(d, x, stop, f)),
        Method::Lbfgs => Box::new(|d, x, stop, f| cvt_opt::lbfgs(d, x, stop, f)),
        Method::Montecarlo => Box::new(move |d, x, stop, f| {
            let opts = cvt_opt::MonteCarlo {
                perturbations,
                seed,
                local: stop,
                ..cvt_opt::MonteCarlo::default()
            };
            let mut stopped = false;
            let mut last = None;
            let out = cvt_opt::monte_carlo(d, x, opts, |s| {
                last = Some(s.local);
                let go = f(&s.local);
                stopped |= !go;
                go
            })?;
            let n = x.len() / d.dim().m() as usize;
            let e_m = optimal_energy(d.dim(), n, d.volume());
            let gn = out.eval.grad_norm();
            let progress = Step {
                iter: out.rounds,
                evals: out.evals,
                energy: out.eval.energy,
                grad_norm: gn,
                grad_rel: cvt_opt::grad_rel(d, &out.sites, gn),
                grad_scaled: cvt_opt::grad_scaled(d, n, gn),
                rel_error: relative_error(out.eval.energy, e_m),
                g_mean: out.eval.g_mean(d.dim()),
                seconds: last.map_or(0.0, |p: Step| p.seconds),
            };
            Ok(Outcome {
                sites: out.sites,
                eval: out.eval,
                progress,
                reason: if stopped {
                    StopReason::Callback
                } else {
                    StopReason::MaxIters
                },
            })
        }),
    }
}

/// The name of a stop reason in the JSON summary.
fn stop_name(reason: StopReason) -> &'static str {
    match reason {
        StopReason::Gradient => "gradient",
        StopReason::MaxIters => "max_iters",
        StopReason::RelError => "rel_error",
        StopReason::NoDecrease => "no_decrease",
        StopReason::Callback => "interrupted",
    }
}

/// The JSON summary of `vcvt cvt`.
#[derive(Serialize)]
struct CvtSummary {
    sites: usize,
    sites_requested: usize,
    /// With `--hierarchical`: every level (thesis Table 4.1).
    #[serde(skip_serializing_if = "Option::is_none")]
    levels: Option<Vec<LevelSummary>>,
    iterations: usize,
    energy: f64,
    optimal_energy: f64,
    rel_error: f64,
    g_max: Option<f64>,
    g_mean: Option<f64>,
    g_median: Option<f64>,
    g_rmse: Option<f64>,
    g_std: Option<f64>,
    seconds: f64,
    stop: &'static str,
    clips: usize,
    dimension: u32,
    boundary_cells: usize,
    empty_cells: usize,
    interior: Option<CriteriaSummary>,
    g_min: Option<f64>,
    g_optimal: f64,
    grad_rel: f64,
    grad_scaled: f64,
    grad_rule: &'static str,
    method: String,
    init: String,
    seed: u64,
    domain_volume: f64,
    threads: usize,
    /// Seconds of the point cloud's reconstruction (`--points`).
    #[serde(skip_serializing_if = "Option::is_none")]
    reconstruct_seconds: Option<f64>,
}

/// The built-in default shape of `vcvt cvt` without one: the unit ball as the closed
/// triangle mesh of a 3-times subdivided icosahedron (642 vertices, 1280 triangles, volume
/// 4.1527, 0.9 % below the sphere's 4.1888), validated like a `--mesh`.
pub fn builtin_ball(
) -> Result<(voronoi_clip::mesh::TriMesh, voronoi_clip::mesh::MeshReport), Failure> {
    voronoi_clip::mesh::validate(voronoi_clip::mesh::TriMesh::icosphere(3, 1.0))
        .map_err(|e| Failure::Other(format!("{BUILTIN_BALL}: {e}")))
}

/// The name of [`builtin_ball`] in messages.
pub const BUILTIN_BALL: &str = "built-in unit ball";

/// `vcvt cvt`.
pub fn cvt(args: &CvtArgs, log: &Log) -> Result<(), Failure> {
    let dim = if args.polygon.is_some() { 2 } else { 3 };
    crate::memory::check("cvt", args.sites, crate::memory::Work::Cvt { dim })?;
    let summary = with_threads(args.threads, |threads| {
        let progress = Progress::new(log);
        if let Some(shape) = crate::implicit::load(&args.shape, &progress, log)? {
            let opts = shape.options(&args.shape, args.sites, threads);
            progress.phase(format!("measuring the volume of {}", shape.name));
            let domain = implicit_clip::ImplicitDomain::new(
                shape.shape.clone(),
                opts.clone(),
                shape.exact_volume(),
            )
            .map_err(|e| Failure::Input(format!("{}: {e}", shape.name)))?;
            let summary = run(
                args,
                domain,
                &args.png,
                &progress,
                log,
                |_, sites, outputs| {
                    let sites: Vec<DVec3> = sites
                        .chunks_exact(3)
                        .map(|c| DVec3::new(c[0], c[1], c[2]))
                        .collect();
                    crate::implicit::clip_write(
                        &shape,
                        &opts,
                        &sites,
                        SitesFrom::Computed,
                        outputs,
                        1.0,
                        &progress,
                        log,
                    )
                    .map(|_| ())
                },
            );
            return summary.map(|mut s| {
                s.reconstruct_seconds = shape.reconstruct_seconds;
                s
            });
        }
        match (&args.mesh, &args.polygon) {
            (Some(path), None) => {
                crate::implicit::refuse_implicit_options(&args.shape, "--mesh")?;
                let (mesh, report) = load_mesh(path, &progress, log)?;
                cvt_mesh(args, path, mesh, report, &args.png, threads, &progress, log)
            }
            (None, Some(path)) => {
                crate::implicit::refuse_implicit_options(&args.shape, "--polygon")?;
                let polygon = load_polygon_logged(path, &progress, log)?;
                run(
                    args,
                    PolygonDomain::new(polygon),
                    &args.png,
                    &progress,
                    log,
                    |domain, sites, outputs| {
                        let sites: Vec<DVec2> = sites
                            .chunks_exact(2)
                            .map(|c| DVec2::new(c[0], c[1]))
                            .collect();
                        clip2_write(
                            path,
                            domain.polygon(),
                            &sites,
                            SitesFrom::Computed,
                            outputs,
                            1.0,
                            &progress,
                            log,
                        )
                        .map(|_| ())
                    },
                )
            }
            (None, None) => {
                crate::implicit::refuse_implicit_options(&args.shape, "the built-in ball")?;
                let (mesh, report) = builtin_ball()?;
                let png = Some(
                    args.png
                        .clone()
                        .unwrap_or_else(|| PathBuf::from(DEFAULT_PNG)),
                );
                progress.suspend(|| {
                    log.info(&format!(
                        "no shape given: {} sites in the {BUILTIN_BALL} ({} triangles, volume \
                         {:.4}); the cells go to {} (--mesh, --polygon or --implicit for \
                         another shape, --help for examples)",
                        args.sites,
                        mesh.triangles.len(),
                        report.volume,
                        png.as_ref()
                            .map_or(String::new(), |p| p.display().to_string()),
                    ))
                });
                let path = Path::new(BUILTIN_BALL);
                cvt_mesh(args, path, mesh, report, &png, threads, &progress, log)
            }
            _ => Err(one_shape()),
        }
    })?;
    print_json(&summary)
}

/// The CVT of a validated mesh (`--mesh`, or the built-in ball), the picture to `png`.
fn cvt_mesh(
    args: &CvtArgs,
    path: &Path,
    mesh: voronoi_clip::mesh::TriMesh,
    report: voronoi_clip::mesh::MeshReport,
    png: &Option<PathBuf>,
    threads: usize,
    progress: &Progress,
    log: &Log,
) -> Result<CvtSummary, Failure> {
    let domain = MeshDomain::new(mesh, threads);
    run(
        args,
        domain,
        png,
        progress,
        log,
        |domain, sites, outputs| {
            let sites: Vec<DVec3> = sites
                .chunks_exact(3)
                .map(|c| DVec3::new(c[0], c[1], c[2]))
                .collect();
            let shape = MeshShape {
                path,
                mesh: domain.mesh(),
                volume: report.volume,
            };
            clip3_write(
                &shape,
                &sites,
                SitesFrom::Computed,
                outputs,
                1.0,
                threads,
                progress,
                log,
            )
            .map(|_| ())
        },
    )
}

/// Writes flat sites of `m` coordinates each as a points file.
fn write_sites(path: &Path, file: std::fs::File, sites: &[f64], m: usize) -> Result<(), Failure> {
    let written = if m == 2 {
        write_points(file, sites.chunks_exact(2).map(|c| [c[0], c[1]]))
    } else {
        write_points(file, sites.chunks_exact(3).map(|c| [c[0], c[1], c[2]]))
    };
    written.map_err(|e| write_failure(path, &e))
}

/// The CVT in the tessellator picked by [`cvt`] (once, from the shape options: everything
/// from here on is generic in it, with no second look at the shape); `final_clip` clips the
/// final sites once more and writes the tessellation outputs.
///
/// The tessellator is owned by one [`Tessellated`] for the whole run (every level of a
/// hierarchy, every Monte Carlo round): its state, the last tessellation today, is where a
/// warm start from the previous sites will live.
fn run<T: Tessellator + Send>(
    args: &CvtArgs,
    tessellator: T,
    png: &Option<PathBuf>,
    progress: &Progress,
    log: &Log,
    final_clip: impl FnOnce(&T, &[f64], ClipOutputs) -> Result<(), Failure>,
) -> Result<CvtSummary, Failure> {
    let tessellated = Tessellated::new(tessellator);
    let domain: &dyn Domain = &tessellated;
    let info = |msg: String| progress.suspend(|| log.info(&msg));
    let dim = domain.dim();
    let m = dim.m() as usize;
    let t0 = Instant::now();
    let stop = stop_rules(args);
    let method = value_name(args.method);
    hier_start(args)?;
    let rounds = perturbations(args)?;
    // Output files are created before the work, so that a bad path fails at once.
    let sites_file = create_out(&args.sites_out)?;
    let outputs = ClipOutputs::create(&args.out, &args.vtu, &None, png)?;
    let trace = match &args.trace {
        Some(path) => Some(RefCell::new(Trace::create(path, t0)?)),
        None => None,
    };
    let reached = Cell::new(false);
    let report = |level: Option<usize>, p: &Step| {
        let lv = level.map_or(String::new(), |l| format!("level {l}, "));
        progress.phase(format!(
            "{lv}{method} iteration {}/{}: E {:.6e}, scaled |g| {:.2e}, Gmean {:.5}",
            p.iter, args.iters, p.energy, p.grad_scaled, p.g_mean
        ));
        if let Some(t) = &trace {
            t.borrow_mut().record(level, p);
        }
        let done = args.target_gmean.is_some_and(|g| p.g_mean <= g);
        reached.set(reached.get() || done);
        !done
    };
    let (outcome, levels, n) = match hierarchical(args, domain, stop, &mut |l, p| {
        report(Some(l), p)
    }) {
        Some(h) => {
            let (out, levels, s) = h?;
            info(format!(
                "hierarchical CVT: {s} subdivisions, {} levels",
                levels.len()
            ));
            (out, Some(levels), args.sites)
        }
        None => {
            progress.phase(format!("placing {} initial sites", args.sites));
            let init = initial_sites(domain, args.sites, args.init, args.seed)?;
            let n = init.n_obtained;
            if n != args.sites {
                progress.suspend(|| {
                    log.warn(&format!(
                        "--init {}: {n} sites instead of {} ({})",
                        value_name(args.init),
                        args.sites,
                        init.detail
                    ))
                });
            }
            let t_init = t0.elapsed().as_secs_f64();
            info(format!(
                "{n} {} initial sites (seed {}) in {t_init:.3} s; {method} for at most {} iterations",
                value_name(args.init),
                args.seed,
                args.iters
            ));
            let optimise = optimiser(args.method, args.seed, rounds);
            let out = optimise(domain, &init.sites, stop, &mut |p| report(None, p))
                .map_err(|e| Failure::Other(format!("{method}: {e}")))?;
            (out, None, n)
        }
    };
    let seconds = t0.elapsed().as_secs_f64();
    if let Some(t) = trace {
        t.into_inner().finish()?;
    }
    let p = outcome.progress;
    let e_m = optimal_energy(dim, n, domain.volume());
    let energy = outcome.eval.energy;
    let gs: Vec<f64> = outcome.eval.cells.iter().map(|c| c.g).collect();
    let boundary: Vec<bool> = outcome.eval.cells.iter().map(|c| c.boundary).collect();
    let all = Criteria::of(&gs, dim);
    let interior = Criteria::of_interior(&gs, &boundary, dim);
    let summary = CvtSummary {
        sites: n,
        sites_requested: args.sites,
        levels,
        iterations: p.iter,
        energy,
        optimal_energy: e_m,
        rel_error: relative_error(energy, e_m),
        g_max: all.map(|c| c.g_max),
        g_mean: all.map(|c| c.g_mean),
        g_median: all.map(|c| c.g_median),
        g_rmse: all.map(|c| c.g_rmse),
        g_std: all.map(|c| c.g_std),
        seconds,
        stop: if reached.get() && matches!(outcome.reason, StopReason::Callback) {
            "target_gmean"
        } else {
            stop_name(outcome.reason)
        },
        clips: p.evals,
        dimension: dim.m(),
        boundary_cells: boundary.iter().filter(|&&b| b).count(),
        empty_cells: outcome.eval.cells.iter().filter(|c| c.mass <= 0.0).count(),
        interior: interior.as_ref().map(CriteriaSummary::from),
        g_min: all.map(|c| c.g_min),
        g_optimal: dim.g_optimal(),
        grad_rel: p.grad_rel,
        grad_scaled: p.grad_scaled,
        grad_rule: match args.grad_rule {
            GradRule::Scaled => "scaled",
            GradRule::Thesis => "thesis",
        },
        method,
        init: value_name(args.init),
        seed: args.seed,
        domain_volume: domain.volume(),
        threads: rayon::current_num_threads(),
        reconstruct_seconds: None,
    };
    info(format!(
        "{} iterations, {} clips in {seconds:.3} s, stop: {}; E {energy:.9e} ({:+.3e} from E_m), \
         scaled |g| {:.2e} (|g|/|X| {:.2e}), Gmean {:.6}",
        summary.iterations,
        summary.clips,
        summary.stop,
        summary.rel_error,
        summary.grad_scaled,
        summary.grad_rel,
        summary.g_mean.unwrap_or(f64::NAN)
    ));
    if let (Some(file), Some(path)) = (sites_file, &args.sites_out) {
        progress.phase(format!("writing {}", path.display()));
        write_sites(path, file, &outcome.sites, m)?;
        info(format!("wrote {n} sites to {}", path.display()));
    }
    if outputs.any() {
        final_clip(&tessellated.lock(), &outcome.sites, outputs)?;
    }
    Ok(summary)
}

//! Implicit shapes on the command line (`--implicit SPEC`, `--sdf-mesh FILE`, `--points FILE`)
//! for `vcvt sample`, `vcvt clip` and `vcvt cvt`, through crate `implicit-clip` (thesis 5.2).
//!
//! - `--implicit SPEC`: an analytic shape of `implicit_clip::spec` (`sphere(r)`, `torus(R,r)`,
//!   `box(hx,hy,hz)`, `capsule(h,r)`, `gyroid(period,t,radius)`, `union(A,B)`,
//!   `intersection(A,B)`, `difference(A,B)`), all centred at the origin;
//! - `--sdf-mesh FILE`: the signed distance to a closed triangle mesh (sign by fast generalised
//!   winding numbers, so small holes and flipped triangles are tolerated);
//! - `--points FILE`: the implicit surface of an oriented point cloud (`.ply` with normals, or
//!   `.xyz` lines `x y z nx ny nz`), reconstructed by `--reconstruct poisson` (the default:
//!   screened Poisson, crate `poisson`, at `--poisson-depth`, default 8; watertight, as in the
//!   thesis) or `--reconstruct imls` (implicit moving least squares,
//!   `implicit_clip::points::ImlsSurface`); its time goes to the JSON line as
//!   `reconstruct_seconds`.
//!
//! Clipping options: `--clip-method cvt1|cvt2` (thesis 5.2.2 b / c), `--root` (the root finder
//! on the cell edges), `--tolerance t` (absolute, in the shape's units; default 1e-6 of the
//! bounding box's diagonal), `--features` (the sharp-feature points of an analytic shape, about
//! one cell size apart, thesis 5.2.2.3).

use crate::mesh_input::load_mesh_with;
use crate::{ClipOutputs, ClipSummary, Failure, Log, Progress, SitesFrom};
use clap::{Args, ValueEnum};
use glam::DVec3;
use implicit_clip::spec::SPEC_CHARS;
use implicit_clip::{
    clip_implicit, AnalyticShape, ClipError, ClipOptions, Implicit, ImplicitClip, Method,
    RootFinder,
};
use mesh_io::write::CellRow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use voronoi_clip::mesh::Checks;

/// The implicit-shape arguments shared by `sample`, `clip` and `cvt`.
#[derive(Args, Debug, Clone)]
pub struct ImplicitArgs {
    /// An analytic implicit shape, e.g. `sphere(1)`, `torus(1,0.3)`, `box(1,0.5,0.5)`,
    /// `difference(box(1,1,1),sphere(1.2))`.
    #[arg(long, value_name = "SPEC")]
    pub implicit: Option<String>,
    /// The signed distance to this closed triangle mesh as the implicit shape (.obj, .gltf,
    /// .glb, .off, .ply).
    #[arg(long = "sdf-mesh", value_name = "FILE")]
    pub sdf_mesh: Option<PathBuf>,
    /// The implicit surface reconstructed from this oriented point cloud (.ply with normals,
    /// or .xyz with `x y z nx ny nz` lines), by --reconstruct.
    #[arg(long, value_name = "FILE")]
    pub points: Option<PathBuf>,
    /// How --points becomes a surface: poisson (screened Poisson, Kazhdan and Hoppe 2013; the
    /// default, watertight) or imls (implicit moving least squares).
    #[arg(long, value_enum, requires = "points")]
    pub reconstruct: Option<Reconstruct>,
    /// Octree depth of --reconstruct poisson (1 to 10; default 8, Kazhdan's).
    #[arg(long = "poisson-depth", value_name = "D", requires = "points")]
    pub poisson_depth: Option<u32>,
    /// Implicit clipping: cvt1 (hull of the inside vertices and the edge crossings; the
    /// default) or cvt2 (plus the points where rays along the boundary facets' normals meet
    /// the surface). Implicit shapes only.
    #[arg(long = "clip-method", value_enum)]
    pub clip_method: Option<ClipMethod>,
    /// Root finder on the cell edges (implicit shapes only; default bisection).
    #[arg(long, value_enum)]
    pub root: Option<Root>,
    /// Absolute tolerance of the edge crossings (implicit shapes; default 1e-6 of the
    /// bounding box's diagonal).
    #[arg(long, value_name = "t")]
    pub tolerance: Option<f64>,
    /// Add the sharp-feature points of an analytic shape (the box's edges and corners) to the
    /// cells that contain them (thesis 5.2.2.3). With --implicit only.
    #[arg(long)]
    pub features: bool,
}

/// `--reconstruct`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Reconstruct {
    /// Screened Poisson (Kazhdan and Hoppe 2013; crate `poisson`): watertight.
    Poisson,
    /// Implicit moving least squares (Kolluri 2008): local, no linear solve.
    Imls,
}

/// `--clip-method`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum ClipMethod {
    /// Thesis 5.2.2 b.
    Cvt1,
    /// Thesis 5.2.2 c.
    Cvt2,
}

/// `--root`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Root {
    /// Bisection (the thesis's choice).
    Bisection,
    /// False position (Illinois).
    FalsePosition,
    /// Cubic Hermite with the gradient, where the shape has one.
    Hermite,
    /// Bisection to 1/16 of the edge, then Hermite.
    BisectionHermite,
}

/// A loaded implicit shape.
pub struct ImplicitShape {
    /// The function.
    pub shape: Arc<dyn Implicit>,
    /// The analytic shape, for its exact volume and sharp features.
    pub analytic: Option<Arc<dyn AnalyticShape>>,
    /// What it is, for messages (`sphere(1)`, the file name).
    pub name: String,
    /// Seconds of a point cloud's reconstruction (`--points`), for the JSON line.
    pub reconstruct_seconds: Option<f64>,
}

impl ImplicitShape {
    /// The exact volume where known (analytic shapes in closed form).
    pub fn exact_volume(&self) -> Option<f64> {
        self.analytic.as_ref().and_then(|a| a.exact_volume())
    }

    /// The clip options of `args` for `n` sites (the feature spacing is the mean cell size).
    pub fn options(&self, args: &ImplicitArgs, n: usize, threads: usize) -> ClipOptions {
        let (lo, hi) = self.shape.bbox();
        let diag = (hi - lo).length();
        let mut o = ClipOptions {
            method: match args.clip_method.unwrap_or(ClipMethod::Cvt1) {
                ClipMethod::Cvt1 => Method::Cvt1,
                ClipMethod::Cvt2 => Method::Cvt2,
            },
            root: match args.root.unwrap_or(Root::Bisection) {
                Root::Bisection => RootFinder::Bisection,
                Root::FalsePosition => RootFinder::FalsePosition,
                Root::Hermite => RootFinder::Hermite,
                Root::BisectionHermite => RootFinder::BisectionThenHermite,
            },
            tolerance: args.tolerance.unwrap_or(1e-6 * diag),
            threads,
            ..ClipOptions::default()
        };
        if args.features {
            if let Some(a) = &self.analytic {
                let v = self.exact_volume().unwrap_or((hi - lo).element_product());
                let spacing = (v / n.max(1) as f64).cbrt();
                o.features = a.feature_points(spacing);
            }
        }
        o
    }
}

/// Refuses the implicit-only options of `args` when the shape is not implicit (`shape` names
/// it, e.g. `--mesh`): they would be ignored, and a silently ignored option is a wrong result.
pub fn refuse_implicit_options(args: &ImplicitArgs, shape: &str) -> Result<(), Failure> {
    let given: Vec<&str> = [
        (args.clip_method.is_some(), "--clip-method"),
        (args.root.is_some(), "--root"),
        (args.tolerance.is_some(), "--tolerance"),
        (args.features, "--features"),
    ]
    .iter()
    .filter(|(on, _)| *on)
    .map(|(_, name)| *name)
    .collect();
    if given.is_empty() {
        return Ok(());
    }
    let shapes = if given == ["--features"] {
        "analytic implicit shapes (--implicit)"
    } else {
        "implicit shapes (--implicit, --sdf-mesh, --points)"
    };
    Err(Failure::Input(format!(
        "{} only appl{} to {shapes}, not to {shape}, which is clipped exactly",
        given.join(", "),
        if given.len() == 1 { "ies" } else { "y" }
    )))
}

/// Loads the implicit shape of `args` (`None` when none was given). Errors name the spec's
/// column or the file and its line or element (bad input). `--features` is refused with
/// `--sdf-mesh` and `--points` (their shapes have no sharp-feature points).
pub fn load(
    args: &ImplicitArgs,
    progress: &Progress,
    log: &Log,
) -> Result<Option<ImplicitShape>, Failure> {
    if let Some(t) = args.tolerance {
        if !(t.is_finite() && t >= 0.0) {
            return Err(Failure::Input(format!(
                "--tolerance {t}: must be finite and >= 0"
            )));
        }
    }
    if let Some(spec) = &args.implicit {
        let shape: Arc<dyn AnalyticShape> = Arc::from(implicit_clip::parse(spec).map_err(|e| {
            let shown = implicit_clip::spec::excerpt(spec, e.column, SPEC_CHARS);
            Failure::Input(format!("--implicit {shown:?}: {e}"))
        })?);
        let as_implicit: Arc<dyn Implicit> = Arc::new(Analytic(shape.clone()));
        return Ok(Some(ImplicitShape {
            shape: as_implicit,
            analytic: Some(shape),
            name: spec.clone(),
            reconstruct_seconds: None,
        }));
    }
    if args.features
        && args.implicit.is_none()
        && (args.sdf_mesh.is_some() || args.points.is_some())
    {
        return Err(Failure::Input(
            "--features adds the sharp-feature points of an analytic shape: it applies to \
             --implicit only, not to --sdf-mesh or --points"
                .into(),
        ));
    }
    if let Some(path) = &args.sdf_mesh {
        // The winding number defines an inside also for a self-intersecting surface.
        let checks = Checks {
            self_intersections: false,
        };
        let (mesh, _) = load_mesh_with(path, checks, progress, log)?;
        progress.phase(format!(
            "building the signed distance of {}",
            path.display()
        ));
        let sdf = implicit_clip::mesh_sdf::MeshSdf::new(&mesh.vertices, &mesh.triangles)
            .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
        return Ok(Some(ImplicitShape {
            shape: Arc::new(sdf),
            analytic: None,
            name: path.display().to_string(),
            reconstruct_seconds: None,
        }));
    }
    if let Some(path) = &args.points {
        return point_cloud(args, path, progress, log).map(Some);
    }
    Ok(None)
}

/// `--points FILE` reconstructed by `--reconstruct` (see the module docs).
fn point_cloud(
    args: &ImplicitArgs,
    path: &Path,
    progress: &Progress,
    log: &Log,
) -> Result<ImplicitShape, Failure> {
    progress.phase(format!("reading {}", path.display()));
    let cloud =
        implicit_clip::points::read_points(path).map_err(|e| Failure::Input(e.to_string()))?;
    let how = args.reconstruct.unwrap_or(Reconstruct::Poisson);
    if how == Reconstruct::Imls && args.poisson_depth.is_some() {
        return Err(Failure::Input(
            "--poisson-depth applies to --reconstruct poisson, not to --reconstruct imls".into(),
        ));
    }
    progress.phase(format!("reconstructing the surface of {}", path.display()));
    let t0 = Instant::now();
    let bad = |e: &dyn std::fmt::Display| Failure::Input(format!("{}: {e}", path.display()));
    let (shape, what): (Arc<dyn Implicit>, String) = match how {
        Reconstruct::Imls => (
            Arc::new(implicit_clip::points::ImlsSurface::new(&cloud).map_err(|e| bad(&e))?),
            "IMLS".into(),
        ),
        Reconstruct::Poisson => {
            let params = poisson::PoissonParams {
                depth: args.poisson_depth.unwrap_or(8),
                ..poisson::PoissonParams::default()
            };
            let s = poisson::PoissonSurface::new(&cloud.points, &cloud.normals, &params)
                .map_err(|e| bad(&e))?;
            (
                Arc::new(s),
                format!("screened Poisson, depth {}", params.depth),
            )
        }
    };
    let seconds = t0.elapsed().as_secs_f64();
    progress.suspend(|| {
        log.info(&format!(
            "read {}: {} oriented points, {what} surface built in {seconds:.3} s",
            path.display(),
            cloud.points.len(),
        ))
    });
    Ok(ImplicitShape {
        shape,
        analytic: None,
        name: path.display().to_string(),
        reconstruct_seconds: Some(seconds),
    })
}

/// An analytic shape seen as a plain [`Implicit`] (a trait object cannot be upcast on the
/// supported toolchain).
struct Analytic(Arc<dyn AnalyticShape>);

impl Implicit for Analytic {
    fn value(&self, p: DVec3) -> f64 {
        self.0.value(p)
    }
    fn gradient(&self, p: DVec3) -> Option<DVec3> {
        self.0.gradient(p)
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        self.0.bbox()
    }
}

/// `n` uniform random points inside the shape (rejection in its bounding box); an error when
/// the shape is empty or far smaller than its box.
pub fn sample(shape: &ImplicitShape, n: usize, seed: u64) -> Result<Vec<[f64; 3]>, Failure> {
    let pts = implicit_clip::sample_inside(shape.shape.as_ref(), n, seed, n.max(1000) * 10_000);
    if pts.len() < n {
        return Err(Failure::Input(format!(
            "{}: only {} of {n} random points fell inside the shape (is it empty?)",
            shape.name,
            pts.len()
        )));
    }
    Ok(pts.iter().map(|p| p.to_array()).collect())
}

/// The volume of the shape for the summary: exact where known, else the clipped volume.
pub fn domain_volume(shape: &ImplicitShape, clipped: &ImplicitClip) -> f64 {
    shape.exact_volume().unwrap_or_else(|| clipped.volume())
}

/// Clips `sites` to the implicit shape and writes `outputs`: `vcvt clip --implicit ...` and
/// the final tessellation of `vcvt cvt --implicit ...`.
pub fn clip_write(
    shape: &ImplicitShape,
    options: &ClipOptions,
    sites: &[DVec3],
    from: SitesFrom<'_>,
    outputs: ClipOutputs,
    shrink: f64,
    progress: &Progress,
    log: &Log,
) -> Result<ClipSummary, Failure> {
    let info = |msg: String| progress.suspend(|| log.info(&msg));
    progress.phase(format!("clipping {} cells to {}", sites.len(), shape.name));
    let mut opts = options.clone();
    opts.meshes = outputs.need_geometry();
    let t0 = Instant::now();
    let clipped = clip_implicit(shape.shape.as_ref(), sites, &opts).map_err(|e| match e {
        ClipError::InvalidSite { index, axis, error } => from.site(
            index,
            &format!(
                "{} {error}",
                ["x", "y", "z"].get(axis).copied().unwrap_or("a")
            ),
        ),
        ClipError::NoSites | ClipError::Delaunay(_) => from.all(&e.to_string()),
        e => Failure::Input(format!("{}: {e}", shape.name)),
    })?;
    let seconds = t0.elapsed().as_secs_f64();
    // cells that cover too little of an analytic shape are not its tessellation: an error,
    // never a file of empty cells with exit 0
    if let Some(exact) = shape.exact_volume() {
        implicit_clip::check_coverage(clipped.volume(), exact)
            .map_err(|e| Failure::Other(format!("{}: {e}", shape.name)))?;
    }
    let cells = &clipped.cells;
    let meshes = &clipped.meshes;
    let mut summary = ClipSummary::of(cells.iter().map(CellRow::from), 3);
    summary.domain_volume = domain_volume(shape, &clipped);
    summary.seconds = seconds;
    summary.reconstruct_seconds = shape.reconstruct_seconds;
    info(format!(
        "{} cells ({} on the boundary, {} empty) in {seconds:.3} s",
        summary.cells, summary.boundary_cells, summary.empty_cells
    ));
    crate::write_cells3(outputs, cells, meshes, shrink, progress, log)?;
    Ok(summary)
}

/// Reads and checks a sites file for `vcvt clip --implicit`.
pub fn read_sites(path: &Path) -> Result<Vec<DVec3>, Failure> {
    let sites = crate::io::read_points3(path).map_err(|e| Failure::Input(e.to_string()))?;
    crate::check_sites(path, &sites, geom_predicates::check_point3)?;
    Ok(sites)
}

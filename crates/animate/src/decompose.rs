//! Each frame's own CVT (thesis 6.2.4, 6.2.7): `n` sites from a uniform random start,
//! a fixed number of L-BFGS iterations (`cvt-opt`, eq. 2.12) on the frame's volume, then one
//! final clip of the optimised sites giving the cells, their adjacency and, when asked, their
//! boundary triangulations (the template's surface pieces are the triangles of
//! [`tessellation::Support::Surface`]).
//!
//! Two routes, the same [`FrameCvt`]:
//!
//! - [`decompose`] and [`decompose_overlapping`] (a surface that intersects itself, counted
//!   with its winding number): a closed triangle mesh (the skinned surface of a frame), clipped exactly by
//!   `voronoi_clip::clip` through `voronoi_clip::MeshDomain`, which keeps its last
//!   tessellation: without meshes, the cells of the optimiser's last evaluation, at the final
//!   sites ([`voronoi_clip::MeshDomain::into_last_at`]), are the result, and no clip is
//!   repeated; the adjacency is the clipper's (the sites' Delaunay neighbour graph, see
//!   [`tessellation::Adjacency`]).
//! - [`decompose_points`]: an oriented point cloud (captured data), through its implicit
//!   surface (`implicit_clip::points::ImlsSurface`) and `implicit_clip::ImplicitDomain`. The
//!   implicit clipper reports no adjacency ([`tessellation::Tessellation::adjacency`] is
//!   `None`), so the final clip keeps the cells' meshes and the adjacency is built from their
//!   bisector triangles ([`tessellation::Adjacency::from_meshes`]), made symmetric: `i` and `j`
//!   are neighbours when either cell has a boundary triangle on their bisector. These are the
//!   pairs sharing a face inside the volume (fewer than the Delaunay graph's pairs).
//!
//! The implicit route ([`decompose_points`]) runs Lloyd iterations, not L-BFGS (see
//! `Method::Lloyd` for why: its CVT1 clip lets L-BFGS lose cells).
//!
//! The thesis runs 10 iterations a frame and 50 for the template, with 5000 cells
//! ([`FRAME_ITERATIONS`], [`TEMPLATE_ITERATIONS`], [`CELLS`]): a fixed budget, not a
//! convergence test, so every frame costs the same.

use cvt_opt::{initial_sites, lbfgs, lloyd, CvtError, Init, Stop, Tessellated};
use glam::DVec3;
use implicit_clip::points::{ImlsSurface, OrientedPoints, PointsError};
use implicit_clip::{Implicit, ImplicitDomain};
use std::sync::Arc;
use std::time::Instant;
use tessellation::{flat3, sites3, Adjacency, Cell, CellMesh, Tessellation, Tessellator};
use voronoi_clip::{ClipOptions, ClipTimes, MeshDomain};

/// Cells per frame in the thesis (6.2.7).
pub const CELLS: usize = 5000;
/// L-BFGS iterations per frame in the thesis (6.2.7).
pub const FRAME_ITERATIONS: usize = 10;
/// L-BFGS iterations of the template in the thesis (6.2.7).
pub const TEMPLATE_ITERATIONS: usize = 50;

/// What [`decompose`] and [`decompose_points`] compute.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DecomposeOptions {
    /// Sites (cells), at least 4 (a Delaunay triangulation needs them).
    pub cells: usize,
    /// L-BFGS iterations (0: the random start's cells).
    pub iterations: usize,
    /// Seed of the random start.
    pub seed: u64,
    /// Threads (0: rayon's current pool; otherwise a pool of that many for the whole call).
    /// The result does not depend on it.
    pub threads: usize,
    /// Keep each cell's boundary triangulation ([`FrameCvt::meshes`]).
    pub meshes: bool,
}

impl Default for DecomposeOptions {
    /// A frame of the thesis: [`CELLS`] cells, [`FRAME_ITERATIONS`] iterations, seed 0, all
    /// threads, no meshes.
    fn default() -> Self {
        DecomposeOptions {
            cells: CELLS,
            iterations: FRAME_ITERATIONS,
            seed: 0,
            threads: 0,
            meshes: false,
        }
    }
}

/// Wall seconds of the phases of one decomposition.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecomposeTimes {
    /// Building the domain (the mesh's inside test, or the implicit surface and its volume).
    pub domain: f64,
    /// The random start.
    pub init: f64,
    /// The L-BFGS iterations (all their clips).
    pub optimise: f64,
    /// The final clip (cells, adjacency, meshes); about zero on the mesh route without meshes,
    /// which keeps the optimiser's last clip when it was at the final sites.
    pub final_clip: f64,
    /// The phases of the clip the cells come from (mesh route only; zero for the points
    /// route).
    pub final_clip_phases: ClipTimes,
    /// The phases of the optimiser's clips, summed (mesh route only; zero for the points
    /// route). `optimise` minus their total is the optimiser's own time.
    pub optimiser_clip_phases: ClipTimes,
}

/// One frame's CVT.
#[derive(Clone, Debug)]
pub struct FrameCvt {
    /// The optimised sites.
    pub sites: Vec<DVec3>,
    /// Their clipped cells, in site order.
    pub cells: Vec<Cell>,
    /// Each cell's boundary triangulation with [`DecomposeOptions::meshes`], else empty.
    pub meshes: Vec<CellMesh>,
    /// The cell adjacency (see the [module docs](self) for which pairs each route gives).
    pub adjacency: Adjacency,
    /// The CVT energy of the sites (eq. 2.12).
    pub energy: f64,
    /// L-BFGS iterations run (fewer than asked when the line search found no decrease).
    pub iterations: usize,
    /// Energy evaluations (clips) of the optimisation, the random start's included.
    pub evaluations: usize,
    /// Wall seconds of the whole call.
    pub seconds: f64,
    /// Wall seconds by phase.
    pub times: DecomposeTimes,
}

impl FrameCvt {
    /// The sum of the cell volumes.
    pub fn volume(&self) -> f64 {
        let mut s = geometry::CompensatedSum::default();
        for c in &self.cells {
            s.add(c.volume);
        }
        s.value()
    }
}

/// Why a decomposition failed.
#[derive(Clone, Debug)]
pub enum DecomposeError {
    /// An option is out of range.
    BadOption {
        /// The option.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// The point cloud is not admissible (also the source).
    Points(PointsError),
    /// The implicit domain could not be built (also the source).
    Domain(implicit_clip::DomainError),
    /// The random start or the optimiser failed (also the source).
    Optimiser(CvtError),
    /// The final clip of the mesh failed (also the source).
    Clip(voronoi_clip::ClipError),
    /// The final clip of the implicit surface failed (also the source).
    ImplicitClip(implicit_clip::ClipError),
    /// The thread pool could not be built.
    Threads(String),
}

impl std::fmt::Display for DecomposeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DecomposeError::BadOption { name, problem } => write!(f, "{name}: {problem}"),
            DecomposeError::Points(e) => write!(f, "point cloud: {e}"),
            DecomposeError::Domain(e) => write!(f, "implicit domain: {e}"),
            DecomposeError::Optimiser(e) => write!(f, "CVT optimisation: {e}"),
            DecomposeError::Clip(e) => write!(f, "final clip: {e}"),
            DecomposeError::ImplicitClip(e) => write!(f, "final implicit clip: {e}"),
            DecomposeError::Threads(e) => write!(f, "thread pool: {e}"),
        }
    }
}

impl std::error::Error for DecomposeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            DecomposeError::Points(e) => Some(e),
            DecomposeError::Domain(e) => Some(e),
            DecomposeError::Optimiser(e) => Some(e),
            DecomposeError::Clip(e) => Some(e),
            DecomposeError::ImplicitClip(e) => Some(e),
            DecomposeError::BadOption { .. } | DecomposeError::Threads(_) => None,
        }
    }
}

/// Runs `f` on a pool of `threads` threads (rayon's current pool for 0).
fn on_pool<T: Send>(
    threads: usize,
    f: impl FnOnce() -> Result<T, DecomposeError> + Send,
) -> Result<T, DecomposeError> {
    if threads == 0 {
        return f();
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| DecomposeError::Threads(e.to_string()))?
        .install(f)
}

fn check_options(opts: &DecomposeOptions) -> Result<(), DecomposeError> {
    if opts.cells < 4 {
        return Err(DecomposeError::BadOption {
            name: "cells",
            problem: format!("{} cells: at least 4 are needed", opts.cells),
        });
    }
    Ok(())
}

/// The final tessellation of the mesh route: the optimiser's last clip or a clip of its own.
struct Kept {
    cells: Vec<Cell>,
    meshes: Vec<CellMesh>,
    adjacency: Adjacency,
    /// The phases of the final clip (zero when it was the optimiser's last).
    times: ClipTimes,
}

/// The mesh domain's last tessellation as the final one.
fn kept_clip(t: Tessellation) -> Option<Kept> {
    match (t.cells, t.adjacency) {
        (tessellation::Cells::Three(cells), Some(adjacency)) => Some(Kept {
            cells,
            meshes: t.meshes,
            adjacency,
            times: ClipTimes::default(),
        }),
        _ => None,
    }
}

/// The clock readings of a decomposition.
struct Stamps {
    /// The frame's start.
    t0: Instant,
    /// Seconds to build the domain.
    domain: f64,
    /// Seconds of the final clip.
    final_clip: f64,
    /// The optimiser's clips' phases (the mesh route's; zero for the implicit routes).
    optimiser_phases: ClipTimes,
}

/// The result of either route: the optimised sites, the final tessellation, the times.
fn frame_cvt(o: Optimised, c: Kept, s: Stamps) -> FrameCvt {
    FrameCvt {
        sites: o.sites,
        cells: c.cells,
        meshes: c.meshes,
        adjacency: c.adjacency,
        energy: o.energy,
        iterations: o.iterations,
        evaluations: o.evaluations,
        seconds: s.t0.elapsed().as_secs_f64(),
        times: DecomposeTimes {
            domain: s.domain,
            init: o.init,
            optimise: o.optimise,
            final_clip: s.final_clip,
            final_clip_phases: c.times,
            optimiser_clip_phases: s.optimiser_phases,
        },
    }
}

/// What the optimisation phase hands to the final clip.
struct Optimised {
    sites: Vec<DVec3>,
    energy: f64,
    iterations: usize,
    evaluations: usize,
    init: f64,
    optimise: f64,
}

/// The random start and the L-BFGS iterations on `domain` (any tessellator), which is handed
/// back.
/// The optimiser of a route.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Method {
    /// L-BFGS (thesis 6.2.7): the mesh route.
    Lbfgs,
    /// Lloyd: the implicit route. Its CVT1 clip leaves a cell without an inside Voronoi
    /// vertex empty, so a site that leaves the shape takes its cell's energy with it, and
    /// L-BFGS's line search accepts such steps: measured on the Fox's `Run` frame 0 (winding
    /// number route), 1000 cells and 50 iterations ended with every cell empty. A Lloyd step
    /// moves each site to its cell's centroid, inside the shape, and never loses a cell.
    Lloyd,
}

fn optimise<T>(
    domain: T,
    opts: &DecomposeOptions,
    method: Method,
) -> Result<(Optimised, T), DecomposeError>
where
    T: Tessellator + Send,
{
    let domain = Tessellated::new(domain);
    let t0 = Instant::now();
    let start = initial_sites(&domain, opts.cells, Init::Random, opts.seed)
        .map_err(DecomposeError::Optimiser)?;
    let init = t0.elapsed().as_secs_f64();
    let stop = Stop::iterations(opts.iterations);
    let out = match method {
        Method::Lbfgs => lbfgs(&domain, &start.sites, stop, |_| true),
        Method::Lloyd => lloyd(&domain, &start.sites, stop, |_| true),
    }
    .map_err(DecomposeError::Optimiser)?;
    let o = Optimised {
        sites: sites3(&out.sites),
        energy: out.progress.energy,
        iterations: out.progress.iter,
        evaluations: out.progress.evals,
        init,
        optimise: t0.elapsed().as_secs_f64() - init,
    };
    Ok((o, domain.into_inner()))
}

/// The CVT of the volume bounded by the closed, outward-oriented triangle mesh `mesh` (validate
/// it first, e.g. with `geometry::mesh::validate`): [`DecomposeOptions::cells`] sites from a
/// uniform random start in the volume (seeded), [`DecomposeOptions::iterations`] L-BFGS
/// iterations of the energy of eq. 2.12, then the clip of the optimised sites.
///
/// Errors: fewer than 4 cells ([`DecomposeError::BadOption`]); a mesh the clipper refuses (not
/// closed, non-finite: [`DecomposeError::Optimiser`] from the first clip).
pub fn decompose(
    mesh: &geometry::TriMesh,
    opts: &DecomposeOptions,
) -> Result<FrameCvt, DecomposeError> {
    decompose_mesh(mesh, opts, false)
}

/// The CVT of the volume of a closed triangle mesh that intersects itself (a linear blend
/// skinned frame), as [`decompose`] with the exact clipper's winding-number semantics
/// (`voronoi_clip::ClipOptions::winding`): where the surface overlaps itself, the volume counts
/// once per layer, so the cells' volumes add up to the mesh's signed volume, and every cell's
/// surface pieces are pieces of the frame's own triangles. The Fox's posed frames overlap by
/// at most 0.6 % of their volume (decision 0016).
///
/// Errors: as [`decompose`]; a surface wound more than 64 times is refused as not closed.
pub fn decompose_overlapping(
    mesh: &geometry::TriMesh,
    opts: &DecomposeOptions,
) -> Result<FrameCvt, DecomposeError> {
    decompose_mesh(mesh, opts, true)
}

/// [`decompose`] (`winding` false) and [`decompose_overlapping`] (true).
fn decompose_mesh(
    mesh: &geometry::TriMesh,
    opts: &DecomposeOptions,
    winding: bool,
) -> Result<FrameCvt, DecomposeError> {
    check_options(opts)?;
    on_pool(opts.threads, || {
        let t0 = Instant::now();
        let mut domain = MeshDomain::new(mesh.clone(), opts.threads);
        if winding {
            domain = domain.with_winding();
        }
        let t_domain = t0.elapsed().as_secs_f64();
        let (o, domain) = optimise(domain, opts, Method::Lbfgs)?;
        let t1 = Instant::now();
        let phases = domain.clip_times().clone();
        // the optimiser's last clip is of the final sites unless the line search gave up
        let last = if opts.meshes {
            None
        } else {
            domain.into_last_at(&flat3(&o.sites))
        };
        let c = match last.and_then(kept_clip) {
            Some(c) => c,
            None => {
                let clip_opts = ClipOptions {
                    threads: opts.threads,
                    meshes: opts.meshes,
                    winding,
                };
                let c =
                    voronoi_clip::clip(mesh, &o.sites, &clip_opts).map_err(DecomposeError::Clip)?;
                Kept {
                    cells: c.cells,
                    meshes: c.meshes,
                    adjacency: c.adjacency,
                    times: c.times,
                }
            }
        };
        let stamps = Stamps {
            t0,
            domain: t_domain,
            final_clip: t1.elapsed().as_secs_f64(),
            optimiser_phases: phases,
        };
        Ok(frame_cvt(o, c, stamps))
    })
}

/// The implicit clip options of the points route: CVT1, bisection to `1e-6` of the bounding
/// box's diagonal (the `vcvt --points` default).
fn implicit_options(shape: &dyn Implicit, threads: usize) -> implicit_clip::ClipOptions {
    let (lo, hi) = shape.bbox();
    implicit_clip::ClipOptions {
        tolerance: 1e-6 * (hi - lo).length(),
        threads,
        ..implicit_clip::ClipOptions::default()
    }
}

/// The reference volume of the implicit domain: the clipped volume of the random start (the
/// same sites the optimisation starts from; one clip of `n` sites instead of the domain's
/// default 20000-site reference clip). It scales the optimiser's first step and `E_m` only.
fn start_volume(
    shape: &Arc<dyn Implicit>,
    options: &implicit_clip::ClipOptions,
    opts: &DecomposeOptions,
) -> Result<f64, DecomposeError> {
    let probe = ImplicitDomain::new(shape.clone(), options.clone(), Some(1.0))
        .map_err(DecomposeError::Domain)?;
    let start = initial_sites(
        &Tessellated::new(probe),
        opts.cells,
        Init::Random,
        opts.seed,
    )
    .map_err(DecomposeError::Optimiser)?;
    let c = implicit_clip::clip_implicit(shape.as_ref(), &sites3(&start.sites), options)
        .map_err(DecomposeError::ImplicitClip)?;
    Ok(c.volume())
}

/// The symmetric adjacency of cells whose boundary meshes have a triangle on their bisector:
/// the pairs of cells that share a face inside the volume (the Delaunay graph also joins cells
/// across the outside, e.g. of two legs).
pub(crate) fn symmetric_from_meshes(meshes: &[CellMesh]) -> Adjacency {
    let one_sided = Adjacency::from_meshes(meshes);
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); meshes.len()];
    for i in 0..one_sided.len() as u32 {
        for &j in one_sided.of(i) {
            if (j as usize) < lists.len() && j != i {
                lists[i as usize].push(j);
                lists[j as usize].push(i);
            }
        }
    }
    Adjacency::from_lists(lists)
}

/// The CVT of the volume inside the oriented point cloud (`points`, outward `normals`, one
/// each): its implicit surface (IMLS, `implicit_clip::points`), then as [`decompose`] with
/// `implicit_clip::ImplicitDomain` (CVT1 clipping). The adjacency is built from the cells'
/// bisector triangles (see the [module docs](self)); the meshes are returned only with
/// [`DecomposeOptions::meshes`].
///
/// Errors: fewer than 4 cells; an empty cloud, different numbers of points and normals, a
/// non-finite or zero normal ([`DecomposeError::Points`]); a clip failure.
pub fn decompose_points(
    points: &[DVec3],
    normals: &[DVec3],
    opts: &DecomposeOptions,
) -> Result<FrameCvt, DecomposeError> {
    check_options(opts)?;
    let t0 = Instant::now();
    let cloud = OrientedPoints {
        points: points.to_vec(),
        normals: normals.to_vec(),
    };
    let shape: Arc<dyn Implicit> =
        Arc::new(ImlsSurface::new(&cloud).map_err(DecomposeError::Points)?);
    decompose_implicit(shape, opts, t0)
}

/// [`decompose_points`] after its shape: the CVT of an implicit
/// shape with `implicit_clip::ImplicitDomain` (CVT1), `t0` the start of the frame's clock.
fn decompose_implicit(
    shape: Arc<dyn Implicit>,
    opts: &DecomposeOptions,
    t0: Instant,
) -> Result<FrameCvt, DecomposeError> {
    on_pool(opts.threads, || {
        let options = implicit_options(shape.as_ref(), opts.threads);
        let volume = start_volume(&shape, &options, opts)?;
        let domain = ImplicitDomain::new(shape.clone(), options.clone(), Some(volume))
            .map_err(DecomposeError::Domain)?;
        let t_domain = t0.elapsed().as_secs_f64();
        let (o, _) = optimise(domain, opts, Method::Lloyd)?;
        let t1 = Instant::now();
        let final_opts = implicit_clip::ClipOptions {
            meshes: true,
            ..options
        };
        let c = implicit_clip::clip_implicit(shape.as_ref(), &o.sites, &final_opts)
            .map_err(DecomposeError::ImplicitClip)?;
        let kept = Kept {
            adjacency: symmetric_from_meshes(&c.meshes),
            cells: c.cells,
            meshes: if opts.meshes { c.meshes } else { Vec::new() },
            times: ClipTimes::default(),
        };
        let stamps = Stamps {
            t0,
            domain: t_domain,
            final_clip: t1.elapsed().as_secs_f64(),
            optimiser_phases: ClipTimes::default(),
        };
        Ok(frame_cvt(o, kept, stamps))
    })
}

//! The clipped Voronoi tessellation of an implicit shape (thesis 5.2.2, Figure 5.1).
//!
//! 1. Delaunay triangulation of the sites (`delaunay3`); each Voronoi cell is read off it
//!    (vertices = circumcentres, one face per Delaunay neighbour).
//! 2. Cells whose vertices are all inside (`f < 0`) and that are bounded are *interior*: the
//!    whole Voronoi cell. Cells with at least one inside vertex (and at least one outside
//!    vertex, or unbounded) are *boundary* cells; cells without an inside vertex are empty.
//! 3. Boundary cells (5.2.2.1): on every cell edge with a sign change the surface point is found
//!    by the chosen [`RootFinder`]. Unbounded edges (rays, dual to Delaunay hull triangles) are
//!    cut at a far point outside the shape's bounding box grown by its diagonal, where `f > 0`
//!    by the [`Implicit::bbox`] contract: this closes unbounded cells exactly as clipping them
//!    by a far box would for everything inside the box, without building the box faces
//!    (they are outside `V` and never reach the clipped cell).
//! 4. CVT1 (5.2.2.2): the clipped cell is the [`crate::hull`] convex hull of the inside vertices
//!    and the edge points (Figure 5.1, Clipping (1)). CVT2: then a ray from the centroid of the
//!    cell's surface facets (or of each surface facet, [`Cvt2Rays`]) along their normal meets
//!    `S` at a point that is added before the hull is rebuilt (Figure 5.1, Clipping (2)-(3)).
//!    Sharp features (5.2.2.3, Figure 5.3): each feature point inside or on the shape is given
//!    to its nearest site(s) and added to that cell's hull (a point falling in a cell without
//!    an inside Voronoi vertex is lost with that cell).
//!
//! A hull triangle is on a bisector when its three vertices lie on one common Voronoi face
//! (a combinatorial test on the points' face memberships), otherwise on `S`.
//!
//! **Consistency**: the point on an edge is computed from the edge's endpoints in a canonical
//! order (lexicographic order of their coordinates), and circumcentres from the sorted vertex
//! indices of their tetrahedron, so all cells around an edge get the same bits, and the
//! result does not depend on the number of threads or on the triangulation's tetrahedron
//! numbering. [`boundary_surface`] merges the shared points by these keys.
//!
//! **Limitations (as in the thesis)**: a cell that meets `V` only through the interior of a
//! face or edge (no vertex inside, e.g. a thin part of `V` crossing a cell) is empty; a part of
//! `S` crossing one edge twice is missed (only sign changes are seen); the clipped cell is
//! convex, so a concave piece of `S` inside one cell is replaced by its hull (CVT2 points on
//! concave parts fall inside the hull and change nothing).

mod cell;

use crate::hull::HullBuilder;
use crate::Implicit;
use delaunay3::{circumcenter_accurate, BuildError, BuildOptions, Triangulation, INF};
use geom_predicates::{check_point3, insphere, orient3d, InputError};
use geometry::Moments3;
use glam::{DMat3, DVec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::fmt;
use std::sync::Mutex;

/// CVT1 or CVT2 (thesis 5.3, "CVT1", "CVT2").
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Hull of the inside vertices and the edge intersection points (thesis 5.2.2 b).
    #[default]
    Cvt1,
    /// CVT1 plus the points where rays along the boundary facets' normals meet `S`
    /// (thesis 5.2.2 c, Figure 5.1 Clipping (2)-(3)).
    Cvt2,
}

/// Where CVT2 shoots its rays.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum Cvt2Rays {
    /// One ray per boundary cell, from the area-weighted centroid of its surface facets along
    /// their area-weighted normal (the thesis' "ray along the normal to `Ω'_j`").
    #[default]
    PerCell,
    /// One ray per surface facet, from its centroid along its normal.
    PerFacet,
}

/// The root finder on cell edges (thesis 5.2.2.1).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum RootFinder {
    /// Halves the bracket (robust, one evaluation a bit; the thesis' choice for its
    /// comparisons).
    #[default]
    Bisection,
    /// Linear interpolation of `f` in the bracket (Illinois variant of regula falsi).
    FalsePosition,
    /// Root of the cubic Hermite interpolant of `f` and its gradient along the edge (Fuhrmann et
    /// al. 2015), falling back to false position where the shape gives no gradient, and to a
    /// bisection step when a step shrinks the bracket by less than half.
    Hermite,
    /// Four bisection steps (bracket / 16), then [`RootFinder::Hermite`].
    BisectionThenHermite,
}

/// Options of [`clip_implicit`].
#[derive(Clone, Debug)]
pub struct ClipOptions {
    /// CVT1 or CVT2.
    pub method: Method,
    /// Where CVT2 shoots its rays.
    pub cvt2_rays: Cvt2Rays,
    /// Root finder on the edges.
    pub root: RootFinder,
    /// Absolute tolerance, in the units of the coordinates: a root search stops as soon as
    /// `|f(x)| <= tolerance` at an evaluated point, or when the bracket is at most `tolerance`
    /// long; it then returns the evaluated bracket end with the smallest `|f|`. For a signed
    /// distance function both mean a point within `tolerance` of `S`; for an indicator function
    /// (`|f| = 0.5` everywhere) only the bracket length applies. Must be `>= 0` (0: until the
    /// bracket cannot shrink in `f64`).
    pub tolerance: f64,
    /// Most evaluations of `f` per root.
    pub max_iterations: usize,
    /// Sharp feature points (thesis 5.2.2.3), e.g. from
    /// [`crate::shapes::AnalyticShape::feature_points`]. Points with `f > tolerance` are ignored.
    /// A point within `1e-12` (relative) of a bisector is added to all tied cells, as a point
    /// of their common face.
    pub features: Vec<DVec3>,
    /// Threads: 0 = rayon's current pool, otherwise a pool of that many. The result does not
    /// depend on it.
    pub threads: usize,
    /// Keep each cell's triangulated boundary ([`ImplicitClip::meshes`]; needed by
    /// [`boundary_surface`]).
    pub meshes: bool,
}

impl Default for ClipOptions {
    fn default() -> Self {
        ClipOptions {
            method: Method::Cvt1,
            cvt2_rays: Cvt2Rays::PerCell,
            root: RootFinder::Bisection,
            tolerance: 1e-10,
            max_iterations: 200,
            features: Vec::new(),
            threads: 0,
            meshes: false,
        }
    }
}

/// Why a clip failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ClipError {
    /// No sites.
    NoSites,
    /// Site `index` has a coordinate the exact predicates do not accept.
    InvalidSite {
        /// Index of the site.
        index: usize,
        /// Axis (0 = x).
        axis: usize,
        /// What is wrong.
        error: InputError,
    },
    /// Feature point `index` is not finite.
    InvalidFeature {
        /// Index of the feature point.
        index: usize,
    },
    /// The tolerance is negative or not finite.
    BadTolerance(f64),
    /// The shape's bounding box is not finite or is empty.
    BadBox {
        /// Low corner.
        lo: DVec3,
        /// High corner.
        hi: DVec3,
    },
    /// The sites have no 3D Delaunay triangulation (fewer than 4 distinct, coplanar, ...).
    Delaunay(BuildError),
    /// The thread pool could not be built.
    ThreadPool(String),
    /// The cells cover less than [`MIN_COVERAGE`] of the shape's volume ([`check_coverage`]):
    /// not a tessellation of the shape.
    LostVolume {
        /// The cells' total volume.
        covered: f64,
        /// The shape's volume (exact, or the reference of an `ImplicitDomain`).
        reference: f64,
    },
}

/// The least fraction of the shape's volume the cells of a clip must cover. CVT1 (thesis 5.2)
/// underestimates a convex shape by `O(h^2)` (about 0.3 % for a sphere at 20k sites, 15 % at 50
/// sites): below half, the cells no longer represent the shape (a few large cells whose
/// Voronoi vertices all lie outside, or sites an optimiser pushed out of the shape, where the
/// energy of the empty cells is 0).
pub const MIN_COVERAGE: f64 = 0.5;

/// `Err(LostVolume)` when cells of total volume `covered` cover less than [`MIN_COVERAGE`] of
/// `reference` (also for a non-finite `covered`).
pub fn check_coverage(covered: f64, reference: f64) -> Result<(), ClipError> {
    if covered >= MIN_COVERAGE * reference {
        return Ok(());
    }
    Err(ClipError::LostVolume { covered, reference })
}

impl fmt::Display for ClipError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClipError::NoSites => write!(f, "no sites"),
            ClipError::InvalidSite { index, axis, error } => {
                write!(
                    f,
                    "site {index}: {} coordinate: {error}",
                    ["x", "y", "z"][*axis]
                )
            }
            ClipError::InvalidFeature { index } => {
                write!(f, "feature point {index} is not finite")
            }
            ClipError::BadTolerance(t) => write!(f, "tolerance {t} must be finite and >= 0"),
            ClipError::BadBox { lo, hi } => write!(f, "shape bounding box {lo} .. {hi} is invalid"),
            ClipError::Delaunay(e) => write!(f, "Delaunay triangulation of the sites: {e}"),
            ClipError::ThreadPool(m) => write!(f, "thread pool: {m}"),
            ClipError::LostVolume { covered, reference } => write!(
                f,
                "the clipped cells cover {:.1} % of the shape's volume {reference:.6} (at least \
                 {:.0} % needed): CVT1 cells (the hull of a cell's inside Voronoi vertices and \
                 edge crossings, thesis 5.2) miss the surface between crossings when cells are \
                 large against the shape or sites lie outside it; use more sites, or the CVT2 \
                 clip",
                100.0 * covered / reference,
                100.0 * MIN_COVERAGE
            ),
        }
    }
}

impl std::error::Error for ClipError {}

/// One clipped cell: the workspace's one cell type (volume, centroid, second moment about the
/// centroid, area on `S`, faces, boundary flag, G), computed with `geometry`'s moments, so
/// that every consumer of a mesh clip (writers, pictures, `cvt-opt`) takes implicit cells
/// unchanged.
pub use tessellation::Cell;

/// What a triangle of a cell's boundary lies on.
pub use tessellation::Support;

/// Identity of a cell-boundary vertex, shared by all cells that have it.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum VertexKey {
    /// A Voronoi vertex (circumcentre), by the sorted vertex indices of its tetrahedron (the
    /// representative of its group of tetrahedra with exactly the same circumsphere).
    Voronoi([u32; 4]),
    /// The surface point on a Voronoi edge, by the bit patterns of the edge's endpoints in
    /// canonical order (the far point for a ray).
    Edge([u64; 3], [u64; 3]),
    /// Sharp feature point `index` of [`ClipOptions::features`].
    Feature(u32),
    /// CVT2 point `k` of cell `site`.
    Cvt2 {
        /// The cell's site.
        site: u32,
        /// The point's number in the cell.
        k: u32,
    },
}

/// A cell's boundary as one cell's step builds it: the [`tessellation::CellMesh`] and its
/// vertex identities, split by [`clip_implicit`] into [`ImplicitClip::meshes`] and
/// [`ImplicitClip::keys`].
#[derive(Clone, Debug, Default, PartialEq)]
struct KeyedMesh {
    vertices: Vec<DVec3>,
    keys: Vec<VertexKey>,
    triangles: Vec<[u32; 3]>,
    support: Vec<Support>,
}

/// The name the cell step builds its boundary under.
type CellMesh = KeyedMesh;

impl KeyedMesh {
    /// The mesh and the keys, moved (no copy).
    fn split(self) -> (tessellation::CellMesh, Vec<VertexKey>) {
        let mesh = tessellation::CellMesh {
            vertices: self.vertices,
            triangles: self.triangles,
            support: self.support,
        };
        (mesh, self.keys)
    }
}

/// Counters of one clip.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ClipStats {
    /// Cells entirely inside.
    pub interior_cells: usize,
    /// Cells clipped by hulls.
    pub boundary_cells: usize,
    /// Cells without an inside vertex (or flat hulls), duplicates included.
    pub empty_cells: usize,
    /// Boundary cells whose hull was flat (volume 0).
    pub flat_hulls: usize,
    /// Edge crossings met (counted once per cell).
    pub crossings: usize,
    /// Evaluations of `f` by the root finders (an edge's root is found once for all the cells
    /// that share it, and counted once).
    pub evaluations: usize,
    /// CVT2 points added.
    pub cvt2_points: usize,
    /// Feature points added to cells (a point tied between cells counts in each).
    pub feature_points: usize,
    /// Duplicate sites (empty cells): sites equal to an earlier one, and sites merged into an
    /// earlier one by the near-duplicate rule ([`merge_near_duplicates`]).
    pub duplicate_sites: usize,
    /// Of those, the sites that were not equal but within [`NEAR_DUPLICATE_REL`] of the box's
    /// diagonal of an earlier site ([`merge_near_duplicates`]).
    pub near_duplicate_sites: usize,
}

impl ClipStats {
    fn add(&mut self, o: &ClipStats) {
        self.interior_cells += o.interior_cells;
        self.boundary_cells += o.boundary_cells;
        self.empty_cells += o.empty_cells;
        self.flat_hulls += o.flat_hulls;
        self.crossings += o.crossings;
        self.evaluations += o.evaluations;
        self.cvt2_points += o.cvt2_points;
        self.feature_points += o.feature_points;
        self.duplicate_sites += o.duplicate_sites;
        self.near_duplicate_sites += o.near_duplicate_sites;
    }
}

/// The clipped tessellation.
#[derive(Clone, Debug)]
pub struct ImplicitClip {
    /// One cell per input site, in input order.
    pub cells: Vec<Cell>,
    /// Each cell's boundary, when [`ClipOptions::meshes`] (otherwise empty).
    pub meshes: Vec<tessellation::CellMesh>,
    /// The identities of each mesh's vertices (parallel to [`ImplicitClip::meshes`] and to
    /// each mesh's vertices), shared by all cells that have the vertex.
    pub keys: Vec<Vec<VertexKey>>,
    /// Counters.
    pub stats: ClipStats,
}

impl ImplicitClip {
    /// The sum of the cell volumes.
    pub fn volume(&self) -> f64 {
        let mut s = geometry::CompensatedSum::default();
        for c in &self.cells {
            s.add(c.volume);
        }
        s.value()
    }

    /// The triangles on `S` of all cells, with shared points merged by their
    /// [`VertexKey`]: a closed triangle mesh of the reconstructed surface. Empty unless the
    /// clip kept its meshes.
    pub fn boundary_surface(&self) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut map: HashMap<VertexKey, u32> = HashMap::new();
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for (m, keys) in self.meshes.iter().zip(&self.keys) {
            for (t, s) in m.triangles.iter().zip(&m.support) {
                if *s != Support::Surface {
                    continue;
                }
                tris.push(t.map(|v| {
                    *map.entry(keys[v as usize]).or_insert_with(|| {
                        verts.push(m.vertices[v as usize]);
                        (verts.len() - 1) as u32
                    })
                }));
            }
        }
        (verts, tris)
    }
}

/// The reconstructed surface of `shape` sampled by the cells of `sites`: the facets on `S` of
/// all clipped cells, with points shared by neighbouring cells merged. With a fine enough
/// sampling it is a closed 2-manifold with one component per component of `S`.
pub fn boundary_surface(
    shape: &dyn Implicit,
    sites: &[DVec3],
    opts: &ClipOptions,
) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), ClipError> {
    let mut o = opts.clone();
    o.meshes = true;
    Ok(clip_implicit(shape, sites, &o)?.boundary_surface())
}

/// Clips the Voronoi tessellation of `sites` by `shape` (see the module docs).
pub fn clip_implicit(
    shape: &dyn Implicit,
    sites: &[DVec3],
    opts: &ClipOptions,
) -> Result<ImplicitClip, ClipError> {
    if sites.is_empty() {
        return Err(ClipError::NoSites);
    }
    for (index, &p) in sites.iter().enumerate() {
        check_point3(p).map_err(|(axis, error)| ClipError::InvalidSite { index, axis, error })?;
    }
    for (index, p) in opts.features.iter().enumerate() {
        if !p.is_finite() {
            return Err(ClipError::InvalidFeature { index });
        }
    }
    if !(opts.tolerance >= 0.0 && opts.tolerance.is_finite()) {
        return Err(ClipError::BadTolerance(opts.tolerance));
    }
    let (lo, hi) = shape.bbox();
    if !(lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() && (hi - lo).length().is_finite()) {
        return Err(ClipError::BadBox { lo, hi });
    }
    let run = || -> Result<ImplicitClip, ClipError> {
        let build = BuildOptions {
            threads: 0,
            seed: 0,
        };
        let mut tri = Triangulation::from_slice(sites, &build).map_err(ClipError::Delaunay)?;
        let merged = merge_near_duplicates(&tri, NEAR_DUPLICATE_REL * (hi - lo).length());
        if let Some((snapped, _)) = &merged {
            tri.rebuild(snapped).map_err(ClipError::Delaunay)?;
        }
        let ctx = Ctx::new(shape, &tri, opts, lo, hi);
        let n = sites.len();
        let outs: Vec<(Cell, CellMesh, ClipStats)> = (0..n as u32)
            .into_par_iter()
            .map_init(HullBuilder::default, |hb, i| ctx.cell(i, hb))
            .collect();
        let mut stats = ClipStats::default();
        let mut cells = Vec::with_capacity(n);
        let mut meshes = Vec::new();
        let mut keys = Vec::new();
        for (c, m, s) in outs {
            stats.add(&s);
            cells.push(c);
            if opts.meshes {
                let (m, k) = m.split();
                meshes.push(m);
                keys.push(k);
            }
        }
        if let Some((_, count)) = merged {
            stats.near_duplicate_sites = count;
            // a merged site's empty cell sits at the site as given, not at its cluster's
            for (c, &p) in cells.iter_mut().zip(sites) {
                if c.volume == 0.0 {
                    c.centroid = p;
                }
            }
        }
        Ok(ImplicitClip {
            cells,
            meshes,
            keys,
            stats,
        })
    };
    if opts.threads == 0 {
        run()
    } else {
        rayon::ThreadPoolBuilder::new()
            .num_threads(opts.threads)
            .build()
            .map_err(|e| ClipError::ThreadPool(e.to_string()))?
            .install(run)
    }
}

/// Sites closer than this fraction of the diagonal of the shape's box are one site
/// ([`merge_near_duplicates`]).
pub const NEAR_DUPLICATE_REL: f64 = 1e-12;

/// The near-duplicate rule: sites whose computed (`f64`) distance is at most `tol`
/// ([`clip_implicit`] passes [`NEAR_DUPLICATE_REL`] times the diagonal of the shape's box) are
/// one site. The clusters are the connected components of the graph of
/// such pairs (single linkage); each cluster is represented by its lowest input index, and the
/// others are moved onto it, so that the triangulation merges them as equal points (their cells
/// are empty, counted in [`ClipStats::duplicate_sites`]).
///
/// Why: sites a few ulps apart on `S` (projections of points on one ray) have Voronoi edges
/// and roots that agree up to rounding but not exactly, which left the merged boundary surface
/// open (decision 0009); at 1e-12 of the box, the cells of such sites are far below the root
/// tolerance's resolution. The pairs are found among the Delaunay edges: the Euclidean minimum
/// spanning tree is a subgraph of the Delaunay graph, and its path between two sites has no
/// edge longer than their distance, so the Delaunay edges of length `<= tol` connect every
/// cluster (exact duplicates, which are not vertices, join their vertex). Returns the moved
/// sites and the number merged, or `None` when none is (`tol = 0` merges only equal sites,
/// which the triangulation does already).
pub fn merge_near_duplicates(tri: &Triangulation, tol: f64) -> Option<(Vec<DVec3>, usize)> {
    if tol <= 0.0 {
        return None;
    }
    let pts = tri.points();
    let mut parent: Vec<u32> = (0..pts.len() as u32).collect();
    fn root(parent: &mut [u32], mut a: u32) -> u32 {
        while parent[a as usize] != a {
            let up = parent[parent[a as usize] as usize];
            parent[a as usize] = up;
            a = up;
        }
        a
    }
    // exact duplicates are not vertices: join each to its vertex first
    for d in tri.duplicates() {
        parent[d.index as usize] = d.of;
    }
    let mut any = false;
    for [a, b] in tri.edges() {
        if pts[a as usize].distance(pts[b as usize]) <= tol {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            // the lower index is the root, so a cluster's root is its lowest index
            parent[ra.max(rb) as usize] = ra.min(rb);
            any = true;
        }
    }
    if !any {
        return None;
    }
    let mut snapped = pts.to_vec();
    let mut count = 0;
    for i in 0..pts.len() as u32 {
        let r = root(&mut parent, i);
        if r != i && pts[i as usize] != pts[r as usize] {
            snapped[i as usize] = pts[r as usize];
            count += 1;
        }
    }
    Some((snapped, count))
}

/// What the cells share.
struct Ctx<'a> {
    shape: &'a dyn Implicit,
    tri: &'a Triangulation,
    opts: &'a ClipOptions,
    /// Centre and radius of a ball holding the grown box.
    center: DVec3,
    radius: f64,
    /// Per site: feature points `(index, tied neighbour sites)`.
    features: Vec<Vec<(u32, Vec<u32>)>>,
    /// Per tetrahedron, the representative of its group (see [`canonical_reps`]).
    rep: Vec<u32>,
    /// Per tetrahedron, the circumcentre of its representative ([`circumcenter_accurate`] of the
    /// sorted vertices); `NaN` for an infinite one.
    cc: Vec<DVec3>,
    /// Per tetrahedron, `f` at [`Self::cc`] (`NaN` for an infinite one).
    fv: Vec<f64>,
    /// The roots found so far, by edge key (a Voronoi edge belongs to three cells, and each
    /// root costs tens of evaluations of `f`), in shards to keep the locks short.
    roots: Vec<Mutex<HashMap<VertexKey, DVec3>>>,
}

/// Shards of [`Ctx::roots`].
const ROOT_SHARDS: usize = 64;

/// The vertex ids of tetrahedron `t` sorted increasingly, [`INF`] last.
fn sorted_tet(tri: &Triangulation, t: u32) -> [u32; 4] {
    let mut q = tri.tet(t);
    q.sort_unstable();
    q
}

/// Groups the tetrahedra that stand for one geometric element of the Voronoi diagram, and
/// returns for each tetrahedron its group's representative (the member with the smallest
/// sorted vertex ids):
/// - finite tetrahedra with exactly the same circumsphere (adjacent ones whose opposite vertex
///   lies exactly on it, chained): one Voronoi vertex of degree above 4, split by the
///   symbolic perturbation into several tetrahedra whose `f64` circumcentres differ in the
///   last bits;
/// - infinite tetrahedra whose finite facets lie exactly in one plane (adjacent ones, chained):
///   one direction of the Voronoi rays of a flat piece of the convex hull.
///
/// Every cell then computes such a vertex (and a ray's origin and direction) from the same
/// representative, so neighbouring cells agree bit for bit on the points they share. Without
/// it, each cell saw its own copies of a degenerate vertex, a cell's exact hull could keep a
/// copy that its neighbour's dropped as not extreme, and the merged boundary surface had open
/// edges. Measured on the projections of a 14^3 grid onto a sphere (2736 sites on `S`): 1414
/// open edges before, 656 with the representatives, 18 with [`circumcenter_stable`] as well,
/// all around sites a few ulps apart (none once those are removed; decision 0009). Exact
/// predicates decide membership (`insphere`, `orient3d` equal to zero).
fn canonical_reps(tri: &Triangulation) -> Vec<u32> {
    let m = tri.num_tets();
    let pts = tri.points();
    let pairs: Vec<(u32, u32)> = (0..m as u32)
        .into_par_iter()
        .flat_map_iter(|t| {
            let q = tri.tet(t);
            let inf_t = q.contains(&INF);
            (0..4).filter_map(move |f| {
                let nb = tri.neighbor(t, f);
                if nb <= t || inf_t != tri.is_infinite(nb) {
                    return None;
                }
                let opp = tri.tet(nb)[tri.neighbor_face(t, f)];
                if opp == INF {
                    return None;
                }
                let e = pts[opp as usize];
                let same = if inf_t {
                    let mut tr = q.into_iter().filter(|&v| v != INF).map(|v| pts[v as usize]);
                    let (a, b, c) = (tr.next()?, tr.next()?, tr.next()?);
                    orient3d(a, b, c, e).is_zero()
                } else {
                    let [a, b, c, d] = q.map(|v| pts[v as usize]);
                    insphere(a, b, c, d, e).is_zero()
                };
                same.then_some((t, nb))
            })
        })
        .collect();
    let mut parent: Vec<u32> = (0..m as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[parent[x as usize] as usize];
            parent[x as usize] = p;
            x = p;
        }
        x
    }
    for &(a, b) in &pairs {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            // the root is the member with the smaller sorted key
            if sorted_tet(tri, ra) < sorted_tet(tri, rb) {
                parent[rb as usize] = ra;
            } else {
                parent[ra as usize] = rb;
            }
        }
    }
    (0..m as u32).map(|t| find(&mut parent, t)).collect()
}

impl<'a> Ctx<'a> {
    fn new(
        shape: &'a dyn Implicit,
        tri: &'a Triangulation,
        opts: &'a ClipOptions,
        lo: DVec3,
        hi: DVec3,
    ) -> Ctx<'a> {
        let diag = (hi - lo).length().max(f64::MIN_POSITIVE);
        let (glo, ghi) = (lo - DVec3::splat(diag), hi + DVec3::splat(diag));
        let center = (glo + ghi) * 0.5;
        let radius = (ghi - glo).length() * 0.5;
        let mut ctx = Ctx {
            shape,
            tri,
            opts,
            center,
            radius,
            features: vec![Vec::new(); tri.num_points()],
            rep: Vec::new(),
            cc: Vec::new(),
            fv: Vec::new(),
            roots: (0..ROOT_SHARDS)
                .map(|_| Mutex::new(HashMap::new()))
                .collect(),
        };
        ctx.assign_features();
        ctx.rep = canonical_reps(tri);
        // each finite tetrahedron's circumcentre once (not once per incident cell), from its
        // group's representative
        let pts = tri.points();
        let own: Vec<DVec3> = (0..tri.num_tets() as u32)
            .into_par_iter()
            .map(|t| {
                let q = sorted_tet(tri, t);
                if q[3] == INF {
                    DVec3::NAN
                } else {
                    circumcenter_accurate(q.map(|k| pts[k as usize]))
                }
            })
            .collect();
        ctx.cc = ctx.rep.par_iter().map(|&r| own[r as usize]).collect();
        // and `f` there, once per tetrahedron (a Voronoi vertex belongs to four cells)
        ctx.fv = ctx
            .cc
            .par_iter()
            .map(|&c| if c.is_nan() { f64::NAN } else { shape.value(c) })
            .collect();
        ctx
    }

    /// Gives each feature point inside or on `V` to its nearest site (a greedy walk on the
    /// Delaunay graph, which ends at the nearest site), and to the neighbours tied with it.
    fn assign_features(&mut self) {
        if self.opts.features.is_empty() {
            return;
        }
        let adj = self.tri.adjacency();
        let pts = self.tri.points();
        let Some(mut cur) = (0..pts.len() as u32).find(|&v| self.tri.is_vertex(v)) else {
            return;
        };
        for (fi, &x) in self.opts.features.iter().enumerate() {
            // NaN values are not inside either
            let fx = self.shape.value(x);
            if fx.is_nan() || fx > self.opts.tolerance {
                continue;
            }
            let d2 = |v: u32| (x - pts[v as usize]).length_squared();
            loop {
                let mut best = (d2(cur), cur);
                for &w in adj.of(cur) {
                    let d = d2(w);
                    if d < best.0 || (d == best.0 && w < best.1) {
                        best = (d, w);
                    }
                }
                if best.1 == cur {
                    break;
                }
                cur = best.1;
            }
            let dc = d2(cur);
            let tied: Vec<u32> = adj
                .of(cur)
                .iter()
                .copied()
                .filter(|&w| {
                    let e = (pts[w as usize] - pts[cur as usize]).length_squared();
                    d2(w) - dc <= 2e-12 * e
                })
                .collect();
            for &w in &tied {
                let others: Vec<u32> = tied
                    .iter()
                    .copied()
                    .filter(|&u| u != w)
                    .chain(std::iter::once(cur))
                    .collect();
                self.features[w as usize].push((fi as u32, others));
            }
            self.features[cur as usize].push((fi as u32, tied));
        }
    }

    fn f(&self, p: DVec3) -> f64 {
        self.shape.value(p)
    }

    fn empty(&self, i: u32) -> Cell {
        Cell {
            site: i,
            volume: 0.0,
            centroid: self.tri.points()[i as usize],
            second: DMat3::ZERO,
            surface_area: 0.0,
            faces: 0,
            boundary: false,
            g: f64::NAN,
        }
    }

    fn finish(&self, i: u32, m: &Moments3, surface_area: f64, faces: u32, boundary: bool) -> Cell {
        let s = self.tri.points()[i as usize];
        if m.volume <= 0.0 {
            let mut c = self.empty(i);
            c.boundary = boundary;
            return c;
        }
        Cell {
            site: i,
            volume: m.volume,
            centroid: s + m.centroid(),
            second: m.central_second(),
            surface_area,
            faces,
            boundary,
            g: m.g(),
        }
    }

    /// A root of `f` on the segment `x0 x1` (`f0`, `f1` of opposite signs in the sense
    /// `f < 0` vs `f >= 0`); returns the point and the evaluations used.
    fn root(&self, x0: DVec3, f0: f64, x1: DVec3, f1: f64) -> (DVec3, usize) {
        let tol = self.opts.tolerance;
        let d = x1 - x0;
        let len = d.length();
        let at = |t: f64| x0 + d * t;
        let (mut ta, mut fa, mut tb, mut fb) = (0.0f64, f0, 1.0f64, f1);
        let grad_t = |t: f64| self.shape.gradient(at(t)).map(|g| g.dot(d));
        let use_hermite = matches!(
            self.opts.root,
            RootFinder::Hermite | RootFinder::BisectionThenHermite
        );
        let (mut ga, mut gb) = if use_hermite {
            (grad_t(0.0), grad_t(1.0))
        } else {
            (None, None)
        };
        let mut evals = 0usize;
        let mut illinois_side = 0i8;
        let mut force_bisect = false;
        while evals < self.opts.max_iterations.max(1) {
            if fa.abs() <= tol || fb.abs() <= tol || (tb - ta) * len <= tol {
                break;
            }
            let bisect = match self.opts.root {
                RootFinder::Bisection => true,
                RootFinder::BisectionThenHermite => evals < 4 || force_bisect,
                RootFinder::Hermite => force_bisect,
                RootFinder::FalsePosition => false,
            };
            let mut tm = if bisect {
                0.5 * (ta + tb)
            } else if let (true, Some(da), Some(db)) = (use_hermite, ga, gb) {
                hermite_root(ta, fa, da, tb, fb, db)
            } else {
                ta - fa * (tb - ta) / (fb - fa)
            };
            if !(tm > ta && tm < tb) {
                tm = 0.5 * (ta + tb);
                if !(tm > ta && tm < tb) {
                    break;
                }
            }
            let fm = self.f(at(tm));
            evals += 1;
            let old = tb - ta;
            let gm = if use_hermite { grad_t(tm) } else { None };
            if (fm < 0.0) == (fa < 0.0) {
                ta = tm;
                fa = fm;
                ga = gm;
                if self.opts.root == RootFinder::FalsePosition {
                    if illinois_side == -1 {
                        fb *= 0.5;
                    }
                    illinois_side = -1;
                }
            } else {
                tb = tm;
                fb = fm;
                gb = gm;
                if self.opts.root == RootFinder::FalsePosition {
                    if illinois_side == 1 {
                        fa *= 0.5;
                    }
                    illinois_side = 1;
                }
            }
            force_bisect = !bisect && (tb - ta) > 0.5 * old;
            if fm.abs() <= tol {
                return (at(tm), evals);
            }
        }
        // Illinois may have scaled fa / fb: re-derive the better end from fresh values only
        // when needed (the ends were evaluated, so compare the true values)
        let (va, vb) = if self.opts.root == RootFinder::FalsePosition {
            (self.f(at(ta)).abs(), self.f(at(tb)).abs())
        } else {
            (fa.abs(), fb.abs())
        };
        (if va <= vb { at(ta) } else { at(tb) }, evals)
    }

    /// The point where the ray `o + s n` first meets `S` within `reach`, searched in the
    /// direction where `f` changes sign (`n` if `f(o) < 0`, `-n` otherwise).
    fn ray_hit(&self, o: DVec3, n: DVec3, reach: f64) -> Option<(DVec3, usize)> {
        let fo = self.f(o);
        let dir = if fo < 0.0 { n } else { -n };
        let steps = 8;
        let mut prev = (o, fo);
        let mut evals = 1;
        for k in 1..=steps {
            let x = o + dir * (reach * k as f64 / steps as f64);
            let fx = self.f(x);
            evals += 1;
            if (fx < 0.0) != (prev.1 < 0.0) {
                let (p, e) = self.root(prev.0, prev.1, x, fx);
                return Some((p, evals + e));
            }
            prev = (x, fx);
        }
        None
    }
}

/// The root in `(ta, tb)` of the cubic Hermite interpolant of `(fa, da)`, `(fb, db)`
/// (derivatives with respect to `t`), by bisection on the cubic (no evaluation of `f`).
fn hermite_root(ta: f64, fa: f64, da: f64, tb: f64, fb: f64, db: f64) -> f64 {
    let h = tb - ta;
    let p = |s: f64| {
        let s2 = s * s;
        let s3 = s2 * s;
        (2.0 * s3 - 3.0 * s2 + 1.0) * fa
            + (s3 - 2.0 * s2 + s) * h * da
            + (-2.0 * s3 + 3.0 * s2) * fb
            + (s3 - s2) * h * db
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let neg_lo = fa < 0.0;
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if (p(mid) < 0.0) == neg_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    ta + 0.5 * (lo + hi) * h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::Sphere;

    /// A chain of sites 1e-14 apart (its ends 2e-14 apart) after an exact duplicate of its
    /// middle, a pair 1e-11 apart and others: one cluster with the lowest index, the pair kept.
    #[test]
    fn near_duplicates_merge_by_single_linkage_to_the_lowest_index() {
        let p = DVec3::new(0.25, 0.5, 0.125);
        let d = DVec3::new(1e-14, 0.0, 0.0);
        let q = DVec3::new(-0.5, 0.25, 0.5);
        let pts = vec![
            DVec3::new(0.9, 0.1, 0.2),
            p + d, // 1: duplicated by 3
            q,
            p + d,
            p + 2.0 * d,
            p,
            q + DVec3::new(0.0, 1e-11, 0.0),
            DVec3::new(-0.3, -0.6, 0.1),
        ];
        let tri = Triangulation::from_slice(&pts, &BuildOptions::default()).unwrap();
        assert!(merge_near_duplicates(&tri, 0.0).is_none());
        assert!(merge_near_duplicates(&tri, 1e-16).is_none());
        let (snapped, n) = merge_near_duplicates(&tri, 1.5e-14).unwrap();
        assert_eq!(n, 2, "4 and 5 moved (3 is equal to 1 already)");
        for i in [1, 3, 4, 5] {
            assert_eq!(snapped[i], pts[1], "site {i}");
        }
        for i in [0, 2, 6, 7] {
            assert_eq!(snapped[i], pts[i], "site {i}");
        }
        // the clip reports them, and their empty cells sit at the sites as given
        // (the rule's distance: 1e-12 of the box's diagonal 2 sqrt(3))
        let shape = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let c = clip_implicit(&shape, &pts, &ClipOptions::default()).unwrap();
        assert_eq!(c.stats.near_duplicate_sites, 2);
        assert_eq!(c.stats.duplicate_sites, 3);
        for i in [3, 4, 5] {
            assert_eq!(c.cells[i].volume, 0.0);
            assert_eq!(c.cells[i].centroid, pts[i]);
        }
        assert!(c.cells[6].volume > 0.0);
    }

    fn sites(n: usize, seed: u64, half: f64) -> Vec<DVec3> {
        let mut r = crate::SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                DVec3::new(
                    r.range(-half, half),
                    r.range(-half, half),
                    r.range(-half, half),
                )
            })
            .collect()
    }

    #[test]
    fn root_finders_agree() {
        let s = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let sites = sites(300, 7, 1.2);
        let mut vols = Vec::new();
        for root in [
            RootFinder::Bisection,
            RootFinder::FalsePosition,
            RootFinder::Hermite,
            RootFinder::BisectionThenHermite,
        ] {
            let c = clip_implicit(
                &s,
                &sites,
                &ClipOptions {
                    root,
                    tolerance: 1e-12,
                    ..Default::default()
                },
            )
            .expect("clip");
            vols.push((root, c.volume(), c.stats.evaluations));
        }
        for w in &vols {
            assert!((w.1 - vols[0].1).abs() < 1e-9, "{vols:?}");
        }
        // Hermite needs far fewer evaluations than bisection on a distance function
        assert!(vols[2].2 * 2 < vols[0].2, "{vols:?}");
    }

    #[test]
    fn errors() {
        let s = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let o = ClipOptions::default();
        assert_eq!(clip_implicit(&s, &[], &o).err(), Some(ClipError::NoSites));
        let mut p = sites(10, 1, 1.0);
        p[3].y = f64::NAN;
        assert!(matches!(
            clip_implicit(&s, &p, &o),
            Err(ClipError::InvalidSite {
                index: 3,
                axis: 1,
                ..
            })
        ));
        assert!(matches!(
            clip_implicit(&s, &[DVec3::ZERO, DVec3::X, DVec3::Y], &o),
            Err(ClipError::Delaunay(_))
        ));
        let bad = ClipOptions {
            tolerance: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            clip_implicit(&s, &sites(10, 1, 1.0), &bad),
            Err(ClipError::BadTolerance(_))
        ));
    }

    #[test]
    fn thread_count_does_not_change_the_result() {
        let s = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let p = sites(500, 3, 1.1);
        let a = clip_implicit(
            &s,
            &p,
            &ClipOptions {
                threads: 1,
                method: Method::Cvt2,
                ..Default::default()
            },
        )
        .expect("1");
        let b = clip_implicit(
            &s,
            &p,
            &ClipOptions {
                threads: 2,
                method: Method::Cvt2,
                ..Default::default()
            },
        )
        .expect("2");
        // Debug text compares NaN (empty cells' G) as equal, and every f64 bit for bit
        assert!(format!("{:?}", a.cells) == format!("{:?}", b.cells));
    }
}

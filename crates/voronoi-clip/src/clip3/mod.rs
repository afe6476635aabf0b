//! Clipped Voronoi cells of a closed triangle mesh (thesis section 6.1, eq. 2.10), exact in
//! every combinatorial decision and without a tetrahedral mesh of the volume.
//!
//! # Method
//! The boundary of `Omega_i ∩ V` consists of the pieces of the surface `S` inside the convex
//! cell `Omega_i`, and of the pieces of the cell's faces (on bisector planes) inside `V`. Its
//! moments are sums of signed tetrahedra with apex at the site (divergence theorem,
//! [`geometry::Moments3`]), so neither part has to be triangulated:
//! 1. **Surface pass** (parallel over mesh triangles): each triangle starts at the cell of the
//!    site nearest to its first corner (greedy walk on the Delaunay graph) and floods over the
//!    cells it meets, crossing to neighbour `j` only where its clipped polygon has an edge on the
//!    bisector of `j`. Each (triangle, cell) pair is clipped Sutherland-Hodgman style against the
//!    cell's bisector half-spaces, with symbolic vertices and exact, perturbed side tests
//!    (module `pred`). A piece adds the cones over its fan triangles, and the cones over its cut
//!    edges on bisector `j` reversed (they bound the face `(i, j)` inside `V`). Where a Voronoi
//!    edge pierces the triangle, the crossing is recorded with its direction (entering or leaving
//!    `V`, exact).
//! 2. **Inside flags of Voronoi vertices** (the circumcentres of the Delaunay tetrahedra):
//!    eight far *ghost sites* around everything make every real cell bounded and give seeds that
//!    are certainly outside `V`; a breadth-first pass over the cells copies the flag of a cell
//!    that meets no triangle to all its vertices, and carries the flag along the Voronoi edges
//!    of a boundary cell, toggling it at each recorded crossing.
//! 3. **Faces** (parallel over cells): along each edge `A -> B` of the face `(i, j)`, the part
//!    inside `V` is `chi(A) [A, B] + sum_c jump_c [c, B]` as a 1-chain; the cones over the
//!    triangles `(o_ij, p, q)` of these segments (`o_ij` the midpoint of the two sites, on the
//!    bisector) complete the closed boundary. A cell that meets no triangle is the whole
//!    Voronoi cell or empty.
//!
//! The ghost sites sit at `c' + e (±1, ±1, ±1)`, with `c` and `r` the centre and half-diagonal
//! of the bounding box of the mesh and the sites, `e >= 8r` a power of two and `c'` the centre
//! rounded to a multiple of `e`: every axis offset from `c` is at least `e/2 >= 4r`, so a point
//! of `V` (within `2r` of every site, within `r` of `c`) is more than `4 sqrt(3) r - r > 2r` from
//! every ghost, and no ghost changes a cell inside `V`.

mod cells;
mod flags;
pub mod output;
mod surface;
mod triangle;
/// The exact side tests of the surface clip (moved to `geom-predicates`; re-exported here).
pub use geom_predicates::surface_clip as pred;

use delaunay3::{Adjacency, BuildError, BuildOptions, Triangulation};
use geometry::Moments3;
use glam::DVec3;
use output::VKey;
pub use output::{CellMesh, Support, ON_SURFACE};
use pred::{Ap, Kind, Plane};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Options of [`clip_mesh`].
#[derive(Clone, Debug, Default)]
pub struct ClipOptions {
    /// Threads for the Delaunay triangulation (0 = all cores); the clipping itself runs on
    /// rayon's current pool. The result does not depend on it.
    pub threads: usize,
    /// Also build each cell's closed boundary triangulation ([`Clipped::meshes`]).
    pub meshes: bool,
    /// Accept a closed surface that intersects itself, and clip the volume counted with the
    /// surface's winding number as its multiplicity: each cell's moments are those of
    /// `∫_{Omega_i} w(x) (1, x, x x^T) dx`, `w` the winding number (exactly the divergence
    /// theorem's sums over the surface pieces, so the cell volumes add up to the mesh's signed
    /// volume). Where the surface does not intersect itself, `w` is 0 or 1 and the result is
    /// the same bit for bit. Without it (the default), a flag outside `{0, 1}` is refused as
    /// [`ClipError::NotClosed`]. A linear blend skinned frame overlaps itself at its joints by
    /// a fraction of a percent of its volume; the overlap then counts twice (see `animate`'s
    /// decision 0016). Cell meshes ([`ClipOptions::meshes`]) keep every surface piece, the
    /// pieces inside the overlaps included, and the parts of the faces where `w > 0`.
    pub winding: bool,
}

/// One clipped cell `Omega_i ∩ V` (the workspace's one 3D cell type, from `tessellation`).
pub use tessellation::Cell;

/// Counters of one clip.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ClipStats {
    /// Cells that meet the surface.
    pub boundary_cells: usize,
    /// (triangle, cell) pieces.
    pub pieces: usize,
    /// Voronoi edges piercing the surface (counted once per cell).
    pub crossings: usize,
    /// Side tests the floating-point filter could not decide (exact rationals used).
    pub exact_tests: usize,
    /// Input sites that duplicate an earlier one (their cells are empty).
    pub duplicate_sites: usize,
    /// The warm start kept the previous triangulation, as it was or repaired by flips
    /// ([`clip_mesh_warm`]).
    pub kept_triangulation: bool,
}

/// The state a sequence of clips of moving sites carries from one clip to the next (issue 20:
/// a CVT's sites move by a fraction of a cell an iteration and the Delaunay combinatorics
/// hardly change): the last triangulation and its internal numbering. See [`clip_mesh_warm`].
#[derive(Default)]
pub struct WarmStart {
    tri: Option<Triangulation>,
    /// Input index of each internal site id of `tri`.
    order: Vec<u32>,
    /// Clips that kept the previous triangulation as it was.
    pub kept: usize,
    /// Clips that kept it after flips.
    pub repaired: usize,
    /// Clips that triangulated afresh.
    pub rebuilt: usize,
}

impl std::fmt::Debug for WarmStart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WarmStart")
            .field("sites", &self.order.len())
            .field("kept", &self.kept)
            .field("repaired", &self.repaired)
            .field("rebuilt", &self.rebuilt)
            .finish()
    }
}

/// The clipped tessellation.
#[derive(Clone, Debug)]
pub struct Clipped {
    /// One cell per input site, in input order.
    pub cells: Vec<Cell>,
    /// With [`ClipOptions::meshes`]: each cell's boundary triangulation, in input order (empty
    /// meshes for empty cells); else empty.
    pub meshes: Vec<CellMesh>,
    /// The Delaunay neighbour graph of the sites, in input order (the ghost sites left out; a
    /// duplicate site has no neighbours): every pair of cells sharing a face is in it.
    pub adjacency: tessellation::Adjacency,
    /// Counters.
    pub stats: ClipStats,
    /// Wall time of the phases.
    pub times: ClipTimes,
}

/// Wall seconds of the phases of one clip.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClipTimes {
    /// Delaunay triangulation (with the ghost sites), stars and adjacency.
    pub delaunay: f64,
    /// Of which the triangulation alone (a build, or the warm start's test and repair).
    pub triangulate: f64,
    /// Surface pass (triangle floods, summing the pieces by cell) and circumcentres.
    pub surface: f64,
    /// Inside flags of the Voronoi vertices.
    pub flags: f64,
    /// Cell moments (and the triangulated cells when asked for) and the reordering.
    pub cells: f64,
}

impl ClipTimes {
    /// Adds `other`'s phases to these (the time of several clips).
    pub fn add(&mut self, other: &ClipTimes) {
        self.delaunay += other.delaunay;
        self.triangulate += other.triangulate;
        self.surface += other.surface;
        self.flags += other.flags;
        self.cells += other.cells;
    }
}

/// Why a clip failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ClipError {
    /// A site has an inadmissible coordinate.
    InvalidSite {
        /// Index of the site.
        index: usize,
        /// The problem.
        message: String,
    },
    /// A mesh vertex has an inadmissible coordinate, or a triangle an index out of range.
    InvalidMesh {
        /// What is wrong, naming the element.
        message: String,
    },
    /// No sites.
    NoSites,
    /// The surface is not closed or consistently oriented, so the inside of a cell is
    /// ill-defined (validate the mesh first); names the cell where it showed.
    NotClosed {
        /// The cell.
        site: u32,
    },
}

impl std::fmt::Display for ClipError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ClipError::InvalidSite { index, message } => write!(f, "site {index}: {message}"),
            ClipError::InvalidMesh { message } => write!(f, "mesh: {message}"),
            ClipError::NoSites => write!(f, "no sites"),
            ClipError::NotClosed { site } => write!(
                f,
                "the surface is not a closed, consistently oriented mesh (seen at the cell of site {site})"
            ),
        }
    }
}

impl std::error::Error for ClipError {}

/// A polygon edge's support: a triangle edge (from corner `e` to `e + 1 mod 3`) or a bisector
/// (index in the cell's plane list).
#[derive(Copy, Clone, Debug, PartialEq)]
enum Sup {
    Edge(u8),
    Bis(u16),
}

/// A clipped-polygon vertex.
#[derive(Copy, Clone, Debug)]
struct PV {
    kind: Kind,
    /// Unnormalised barycentric weights (see `pred`).
    lam: [Ap; 3],
    p: DVec3,
    /// Support of the edge to the next vertex.
    out: Sup,
}

/// A piercing of a Voronoi edge `(i; j, k)`, `j < k` (site ids), through the surface.
#[derive(Copy, Clone, Debug)]
struct Crossing {
    cell: u32,
    /// The pierced triangle.
    tri: u32,
    j: u32,
    k: u32,
    p: DVec3,
    /// +1 when moving along `(x_j - x_i) x (x_k - x_i)` enters `V` here, -1 when it leaves.
    jump: i8,
}

/// One (triangle, cell) piece's contribution.
#[derive(Copy, Clone, Debug)]
struct Piece {
    cell: u32,
    m: Moments3,
    area: f64,
}

/// The cell's planes: one per Delaunay neighbour.
#[derive(Clone)]
struct CellCtx {
    site: u32,
    xi: DVec3,
    planes: Vec<Plane>,
}

impl CellCtx {
    fn new(site: u32, pts: &[DVec3], adj: &Adjacency) -> CellCtx {
        let xi = pts[site as usize];
        let planes = adj
            .of(site)
            .iter()
            .map(|&k| Plane::new(xi, k, pts[k as usize]))
            .collect();
        CellCtx { site, xi, planes }
    }
}

/// A piece's polygon, kept for the triangulated output: the points, and for each edge
/// `k -> k + 1` the bisector's site it lies on (`u32::MAX`: a triangle edge).
#[derive(Clone, Debug)]
struct PiecePoly {
    cell: u32,
    tri: u32,
    pts: Vec<DVec3>,
    keys: Vec<VKey>,
    out: Vec<u32>,
}

/// The planes of recently visited cells (consecutive triangles of a mesh are close, so they
/// meet the same cells): a small round-robin cache.
#[derive(Default)]
struct CtxCache {
    slots: Vec<CellCtx>,
    next: usize,
}

impl CtxCache {
    const SIZE: usize = 32;
    fn get(&mut self, c: u32, pts: &[DVec3], adj: &Adjacency) -> &CellCtx {
        if let Some(k) = self.slots.iter().position(|x| x.site == c) {
            return &self.slots[k];
        }
        let ctx = CellCtx::new(c, pts, adj);
        let k = if self.slots.len() < Self::SIZE {
            self.slots.push(ctx);
            self.slots.len() - 1
        } else {
            let k = self.next;
            self.slots[k] = ctx;
            self.next = (k + 1) % Self::SIZE;
            k
        };
        &self.slots[k]
    }
}

/// The Voronoi edges of cell `i`, one per (tetrahedron of the star, other vertex `j`):
/// `(t, next, j, k)` is the edge of the face of `(i, j)` from the circumcentre of `t` to that
/// of `next` (counter-clockwise seen from `j`), dual to the triangle `(i, j, k)`.
#[derive(Default)]
struct Star {
    edges: Vec<(u32, u32, u32, u32)>,
    met: Vec<u32>,
    local: Vec<u32>,
    off: Vec<i32>,
    /// Edges with crossings of a boundary cell: (edge key, jump sum).
    pairs: Vec<(u64, i32)>,
    /// `seen[j] == i + 1`: site `j` already met while listing the neighbours of cell `i`.
    seen: Vec<u32>,
}

impl Star {
    /// The edges of cell `i`, tetrahedron by tetrahedron in id order (the three edges of each
    /// together). With `canonical`, each tetrahedron's edges are ordered by `j`: the order then
    /// depends only on the triangulation (its tetrahedra are renumbered canonically, see
    /// [`Triangulation::sort_tets`]), not on the vertex rotation that the parallel insertion's
    /// schedule left in each tetrahedron, so the summation order, and the result, is bitwise
    /// reproducible.
    fn build(&mut self, tri: &Triangulation, stars: &Adjacency, i: u32, canonical: bool) {
        self.edges.clear();
        for &t in stars.of(i) {
            let mut e = tri.around_edges(t, i);
            if canonical {
                e.sort_unstable_by_key(|x| x.0);
            }
            for (j, nt, k) in e {
                self.edges.push((t, nt, j, k));
            }
        }
    }
}

/// Crossings of one cell on the Voronoi edge `(j, k)` (any order), as (point, jump along the
/// traversal from the tetrahedron before the shared triangle `(i, j, k)` to the one after it,
/// in the ring of face `j`).
fn crossings_on<'a>(cr: &'a [Crossing], j: u32, k: u32) -> impl Iterator<Item = (DVec3, i8)> + 'a {
    let (a, b) = if j < k { (j, k) } else { (k, j) };
    let dir: i8 = if j < k { 1 } else { -1 };
    let start = cr.partition_point(|c| (c.j, c.k) < (a, b));
    cr[start..]
        .iter()
        .take_while(move |c| c.j == a && c.k == b)
        .map(move |c| (c.p, c.jump * dir))
}

/// Clipped Voronoi tessellation of the volume bounded by a closed, outward-oriented triangle
/// mesh (`vertices`, `triangles`): one [`Cell`] per site, in input order.
///
/// The mesh must be closed and consistently oriented (validate it first, see the `mesh`
/// module); sites may lie anywhere, also outside the volume or on the surface.
pub fn clip_mesh(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    sites: &[DVec3],
    opts: &ClipOptions,
) -> Result<Clipped, ClipError> {
    clip_mesh_warm(vertices, triangles, sites, opts, &mut WarmStart::default())
}

/// [`clip_mesh`] warm-started from the previous clip in `warm` (of the same mesh): the previous
/// Delaunay triangulation, renamed to this clip's numbering, is kept when the moved sites leave
/// it Delaunay (exact test, [`Triangulation::update`]) and rebuilt otherwise. The result equals
/// [`clip_mesh`]'s bit for bit: the kept triangulation has the same tetrahedra, put in the same
/// canonical order, and everything after it depends on that order only.
pub fn clip_mesh_warm(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    sites: &[DVec3],
    opts: &ClipOptions,
    warm: &mut WarmStart,
) -> Result<Clipped, ClipError> {
    check_input(vertices, triangles, sites)?;
    // Internally the sites are numbered along a Hilbert curve: input order can be spatially
    // random, and then every access to a neighbour's point or a star's tetrahedra would be a
    // cache miss. Results are mapped back to input order at the end.
    let hilbert = Hilbert::new(sites);
    let (order, site_keys) = spatial_order(&hilbert, sites);
    let mut pts: Vec<DVec3> = order.iter().map(|&i| sites[i as usize]).collect();
    pts.extend(ghost_sites(sites, vertices));
    let t_start = std::time::Instant::now();
    let d = Diagram::new(pts, hilbert, order, site_keys, opts, warm)?;
    let t_delaunay = t_start.elapsed().as_secs_f64();
    // --- 1. surface pass
    let s = surface::surface_pass(&d, vertices, triangles, opts.meshes)?;
    let cc = circumcentres(&d.tri);
    let t_surface = t_start.elapsed().as_secs_f64();
    // --- 2. inside flags of the Voronoi vertices
    let f = flags::inside_flags(&d, &s, opts.winding)?;
    let t_flags = t_start.elapsed().as_secs_f64();
    // --- 3. cells
    let passes = cells::Passes {
        d: &d,
        s: &s,
        f: &f,
        cc: &cc,
    };
    let meshes = if opts.meshes {
        passes.meshes()
    } else {
        Vec::new()
    };
    let cells = passes.cells();
    let (cells, meshes) = to_input_order(&d.slot, &cells, meshes);
    let adjacency = d.input_adjacency();
    let t_end = t_start.elapsed().as_secs_f64();
    let times = ClipTimes {
        delaunay: t_delaunay,
        triangulate: d.triangulate,
        surface: t_surface - t_delaunay,
        flags: t_flags - t_surface,
        cells: t_end - t_flags,
    };
    let stats = ClipStats {
        boundary_cells: s.boundary.iter().filter(|&&b| b).count(),
        pieces: s.n_pieces,
        crossings: s.crossings.len(),
        exact_tests: s.exact,
        duplicate_sites: d.tri.duplicates().len(),
        kept_triangulation: d.kept,
    };
    EXACT_TESTS.fetch_add(s.exact, Ordering::Relaxed);
    warm.order = d.order;
    warm.tri = Some(d.tri);
    Ok(Clipped {
        cells,
        meshes,
        adjacency,
        stats,
        times,
    })
}

/// The admissibility of the input: finite coordinates in range, triangle indices in range,
/// at least one site.
fn check_input(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    sites: &[DVec3],
) -> Result<(), ClipError> {
    if sites.is_empty() {
        return Err(ClipError::NoSites);
    }
    for (index, &p) in sites.iter().enumerate() {
        if let Err((axis, e)) = geom_predicates::check_point3(p) {
            return Err(ClipError::InvalidSite {
                index,
                message: format!("coordinate {axis}: {e:?}"),
            });
        }
    }
    for (index, &p) in vertices.iter().enumerate() {
        if let Err((axis, e)) = geom_predicates::check_point3(p) {
            return Err(ClipError::InvalidMesh {
                message: format!("vertex {index}, coordinate {axis}: {e:?}"),
            });
        }
    }
    for (t, tr) in triangles.iter().enumerate() {
        if let Some(&v) = tr.iter().find(|&&v| v as usize >= vertices.len()) {
            return Err(ClipError::InvalidMesh {
                message: format!("triangle {t} references vertex {v} of {}", vertices.len()),
            });
        }
    }
    Ok(())
}

/// The eight ghost sites (see the module documentation). They sit on the grid of multiples of
/// a power of two `e >= 8r`: centre rounded to that grid, plus or minus `e` on each axis. Each
/// axis offset from `c` is then at least `e/2 >= 4r`, and lattice input stays a lattice (the
/// triangulation keeps its exact integer fast path instead of falling back to expansions on
/// every co-spherical test).
fn ghost_sites(sites: &[DVec3], vertices: &[DVec3]) -> [DVec3; 8] {
    let (mut lo, mut hi) = (sites[0], sites[0]);
    for &p in sites.iter().chain(vertices.iter()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let c = (lo + hi) * 0.5;
    let r = ((hi - lo) * 0.5).length().max(1e-300);
    let e = 2f64.powi((8.0 * r).log2().ceil() as i32);
    let cg = (c / e).round() * e;
    std::array::from_fn(|g| {
        let s = DVec3::new(
            if g & 1 == 0 { -1.0 } else { 1.0 },
            if g & 2 == 0 { -1.0 } else { 1.0 },
            if g & 4 == 0 { -1.0 } else { 1.0 },
        );
        cg + s * e
    })
}

/// The Delaunay side of a clip: the triangulation of the sites (internal ids in Hilbert order,
/// then the ghosts), its stars and adjacency, and the way back to input indices.
struct Diagram {
    tri: Triangulation,
    stars: Adjacency,
    adj: Adjacency,
    hilbert: Hilbert,
    /// Input index of each internal site id.
    order: Vec<u32>,
    /// Internal id of each input site (the inverse of `order`).
    slot: Vec<u32>,
    /// The sites' Hilbert keys, sorted (by internal id).
    site_keys: Vec<u32>,
    /// The vertex each site is (itself, or the site it duplicates): walks never start at a
    /// duplicate, which has no neighbours.
    canon: Vec<u32>,
    /// Number of real (input) sites; ids from here on are ghosts.
    n_real: u32,
    /// The triangulation is the warm start's, kept.
    kept: bool,
    /// Seconds of the triangulation alone.
    triangulate: f64,
}

impl Diagram {
    /// Triangulates `pts` (the sites in Hilbert order `order`, then the ghosts), from the warm
    /// start's triangulation when it has one of as many sites.
    fn new(
        pts: Vec<DVec3>,
        hilbert: Hilbert,
        order: Vec<u32>,
        site_keys: Vec<u32>,
        opts: &ClipOptions,
        warm: &mut WarmStart,
    ) -> Result<Diagram, ClipError> {
        let n_real = order.len() as u32;
        let mut slot = vec![0u32; order.len()];
        for (k, &i) in order.iter().enumerate() {
            slot[i as usize] = k as u32;
        }
        let t0 = std::time::Instant::now();
        let (mut tri, kept) = Self::triangulate(pts, &slot, opts, warm).map_err(|e| match e {
            BuildError::InvalidCoordinate { index, axis, error } => ClipError::InvalidSite {
                index: order.get(index).map_or(index, |&i| i as usize),
                message: format!("coordinate {axis}: {error:?}"),
            },
            other => ClipError::InvalidSite {
                index: 0,
                message: format!("{other:?}"),
            },
        })?;
        // canonical tetrahedron ids (reproducible sums), and tetrahedra of nearby sites close
        // in memory (the sites are in Hilbert order): the stars are walked with far fewer
        // cache misses
        let triangulate = t0.elapsed().as_secs_f64();
        tri.sort_tets();
        let stars = tri.stars();
        let adj = tri.adjacency_from_stars(&stars);
        let mut canon: Vec<u32> = (0..tri.points().len() as u32).collect();
        for x in tri.duplicates() {
            canon[x.index as usize] = x.of;
        }
        Ok(Diagram {
            tri,
            stars,
            adj,
            hilbert,
            order,
            slot,
            site_keys,
            canon,
            n_real,
            kept,
            triangulate,
        })
    }

    /// The triangulation of `pts` (`slot`: the internal id of each input site): the warm
    /// start's, renamed, if still Delaunay or repaired, else a fresh one; `true` when kept.
    fn triangulate(
        pts: Vec<DVec3>,
        slot: &[u32],
        opts: &ClipOptions,
        warm: &mut WarmStart,
    ) -> Result<(Triangulation, bool), BuildError> {
        let build = BuildOptions {
            threads: opts.threads,
            seed: 0,
        };
        let Some(mut tri) = warm.tri.take().filter(|_| warm.order.len() == slot.len()) else {
            warm.rebuilt += 1;
            return Ok((Triangulation::build(pts, &build)?, false));
        };
        // old internal id -> input index -> new internal id; the ghosts keep theirs
        let relabel: Vec<u32> = (0..pts.len())
            .map(|k| match warm.order.get(k) {
                Some(&i) => slot[i as usize],
                None => k as u32,
            })
            .collect();
        let how = tri.update(&pts, &relabel)?;
        match how {
            delaunay3::Update::Kept => warm.kept += 1,
            delaunay3::Update::Repaired => warm.repaired += 1,
            delaunay3::Update::Rebuilt => warm.rebuilt += 1,
        }
        let kept = how != delaunay3::Update::Rebuilt;
        Ok((tri, kept))
    }

    fn pts(&self) -> &[DVec3] {
        self.tri.points()
    }

    fn is_dup(&self, i: u32) -> bool {
        self.canon[i as usize] != i
    }

    /// The Delaunay graph of the sites in input order, the ghosts left out (a duplicate site
    /// has no neighbours).
    fn input_adjacency(&self) -> tessellation::Adjacency {
        tessellation::Adjacency::from_fn(self.order.len(), |i, out| {
            let real = self
                .adj
                .of(self.slot[i as usize])
                .iter()
                .filter(|&&w| w < self.n_real);
            out.extend(real.map(|&w| self.order[w as usize]));
        })
    }

    /// An error that names a site by its internal id, naming it by its input index instead.
    fn input_error(&self, e: ClipError) -> ClipError {
        match e {
            ClipError::NotClosed { site } if site < self.n_real => ClipError::NotClosed {
                site: self.order[site as usize],
            },
            e => e,
        }
    }
}

/// The surface pass's results, by cell (internal ids).
struct Surface {
    /// Each cell's surface moments, surface area and number of pieces, summed in the order
    /// the pieces were produced (a function of the input only).
    surf: Vec<(Moments3, f64, u32)>,
    /// Number of (triangle, cell) pieces.
    n_pieces: usize,
    /// The crossings grouped by cell, each cell's sorted by (j, k, position).
    crossings: Vec<Crossing>,
    /// Each cell's range in `crossings`.
    cross_range: Vec<std::ops::Range<usize>>,
    /// The pieces' polygons (only for triangulated output), sorted by (cell, triangle).
    polys: Vec<PiecePoly>,
    /// Each cell's range in `polys`.
    poly_range: Vec<std::ops::Range<usize>>,
    /// The cell meets the surface.
    boundary: Vec<bool>,
    /// Side tests that needed exact arithmetic.
    exact: usize,
}

impl Surface {
    /// The crossings of cell `i`.
    fn crossings_of(&self, i: u32) -> &[Crossing] {
        &self.crossings[self.cross_range[i as usize].clone()]
    }
}

/// The inside flags (winding numbers, 0 or 1 for a surface that does not intersect itself): of
/// the Voronoi vertices (by tetrahedron; [`flags::UNSET`] unknown), of the cells that meet no
/// triangle (by site), and which cells the flood has reached.
struct Flags {
    chi: Vec<i8>,
    cell_chi: Vec<i8>,
    processed: Vec<bool>,
}

/// Circumcentres of all finite tetrahedra (`NaN` for the infinite ones).
fn circumcentres(tri: &Triangulation) -> Vec<DVec3> {
    let pts = tri.points();
    (0..tri.num_tets() as u32)
        .into_par_iter()
        .map(|t| {
            if tri.is_infinite(t) {
                DVec3::NAN
            } else {
                // from the vertices in id order: a tetrahedron's vertex rotation depends on the
                // insertion schedule, and the rounding of the formula on the rotation; accurate
                // to rounding also for slivers and sites a few ulps apart (exact fallback)
                let mut v = tri.tet(t);
                v.sort_unstable();
                delaunay3::circumcenter_accurate(v.map(|v| pts[v as usize]))
            }
        })
        .collect()
}

/// The cells (and meshes, if any) from internal order back to input order, each cell naming
/// its input index (`slot`: the internal id of each input site, [`Diagram::slot`]).
fn to_input_order(
    slot: &[u32],
    cells: &[Cell],
    meshes: Vec<CellMesh>,
) -> (Vec<Cell>, Vec<CellMesh>) {
    let cells: Vec<Cell> = slot
        .par_iter()
        .enumerate()
        .map(|(input, &k)| Cell {
            site: input as u32,
            ..cells[k as usize].clone()
        })
        .collect();
    let meshes: Vec<CellMesh> = if meshes.is_empty() {
        meshes
    } else {
        slot.par_iter()
            .map(|&k| meshes[k as usize].clone())
            .collect()
    };
    (cells, meshes)
}

/// A Hilbert curve over a box (2^10 cells an axis), for spatial orders and start hints.
#[derive(Copy, Clone, Debug)]
struct Hilbert {
    lo: DVec3,
    scale: DVec3,
}

impl Hilbert {
    fn new(pts: &[DVec3]) -> Hilbert {
        let (mut lo, mut hi) = (pts[0], pts[0]);
        for &p in pts {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let ext = (hi - lo).max(DVec3::splat(1e-300));
        Hilbert {
            lo,
            scale: DVec3::splat(1023.0) / ext,
        }
    }
    fn key(&self, p: DVec3) -> u32 {
        let q = ((p - self.lo) * self.scale).clamp(DVec3::ZERO, DVec3::splat(1023.0));
        delaunay3::sort::hilbert3([q.x as u32, q.y as u32, q.z as u32], 10) as u32
    }
}

/// Indices of `pts` sorted by Hilbert key, and the sorted keys.
fn spatial_order(h: &Hilbert, pts: &[DVec3]) -> (Vec<u32>, Vec<u32>) {
    let mut keyed: Vec<u64> = pts
        .par_iter()
        .enumerate()
        .map(|(i, &p)| ((h.key(p) as u64) << 32) | i as u64)
        .collect();
    keyed.par_sort_unstable();
    (
        keyed.iter().map(|&k| k as u32).collect(),
        keyed.iter().map(|&k| (k >> 32) as u32).collect(),
    )
}

/// Total exact side tests since the start of the process (for benchmarks).
pub static EXACT_TESTS: AtomicUsize = AtomicUsize::new(0);

/// The items grouped by cell (ids below `n`), stable (each cell's items keep their order in
/// `items`): a counting sort, two passes and no comparisons. Returns the items and each cell's
/// index range.
fn bucket_by_cell<'a, T: Copy + 'a, I>(
    n: usize,
    items: I,
    cell: impl Fn(&T) -> u32,
) -> (Vec<T>, Vec<std::ops::Range<usize>>)
where
    I: Iterator<Item = &'a T> + Clone,
{
    let mut start = vec![0usize; n + 1];
    for it in items.clone() {
        start[cell(it) as usize + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    let ranges: Vec<_> = (0..n).map(|c| start[c]..start[c + 1]).collect();
    let mut out: Vec<Option<T>> = vec![None; start[n]];
    for it in items {
        let f = &mut start[cell(it) as usize];
        out[*f] = Some(*it);
        *f += 1;
    }
    (
        out.into_iter()
            .map(|x| x.expect("every slot filled"))
            .collect(),
        ranges,
    )
}

/// For keys sorted increasingly (cell ids below `n`), the index range of each cell.
fn ranges(n: usize, keys: impl Iterator<Item = u32>) -> Vec<std::ops::Range<usize>> {
    let mut r = vec![0..0; n];
    let mut pos = 0;
    let mut cur = u32::MAX;
    let mut start = 0;
    for k in keys {
        if k != cur {
            if cur != u32::MAX {
                r[cur as usize] = start..pos;
            }
            cur = k;
            start = pos;
        }
        pos += 1;
    }
    if cur != u32::MAX {
        r[cur as usize] = start..pos;
    }
    r
}

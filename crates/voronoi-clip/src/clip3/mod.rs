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

pub mod output;
/// The exact side tests of the surface clip (moved to `geom-predicates`; re-exported here).
pub use geom_predicates::surface_clip as pred;

use delaunay3::{Adjacency, BuildError, BuildOptions, Triangulation};
use geom_predicates::Sign;
use geometry::Moments3;
use glam::{DMat3, DVec3};
pub use output::{CellMesh, Support, ON_SURFACE};
use output::{MeshBuilder, VKey};
use pred::{Ap, Exact, Kind, Plane};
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
}

/// The clipped tessellation.
#[derive(Clone, Debug)]
pub struct Clipped {
    /// One cell per input site, in input order.
    pub cells: Vec<Cell>,
    /// With [`ClipOptions::meshes`]: each cell's boundary triangulation, in input order (empty
    /// meshes for empty cells); else empty.
    pub meshes: Vec<CellMesh>,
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
    /// Surface pass (triangle floods, summing the pieces by cell) and circumcentres.
    pub surface: f64,
    /// Inside flags of the Voronoi vertices.
    pub flags: f64,
    /// Cell moments (and the triangulated cells when asked for) and the reordering.
    pub cells: f64,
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

/// Scratch of one thread of the surface pass.
#[derive(Default)]
struct SurfOut {
    pieces: Vec<Piece>,
    crossings: Vec<Crossing>,
    polys: Vec<PiecePoly>,
    meshes: bool,
    exact: usize,
}

fn side_of(
    v: &PV,
    fl: &[Ap; 3],
    cs: &[i8; 3],
    l: usize,
    ctx: &CellCtx,
    corners: &[DVec3; 3],
    exact: &mut usize,
) -> i8 {
    let norm = match v.kind {
        Kind::Corner(m) => return cs[m as usize],
        Kind::Edge { .. } => 1,
        Kind::Interior { norm, .. } => norm,
    };
    let val = fl[0]
        .times(v.lam[0])
        .plus(fl[1].times(v.lam[1]))
        .plus(fl[2].times(v.lam[2]));
    match val.sign() {
        Some(s) => s as i8 * norm,
        None => {
            *exact += 1;
            Exact::new(ctx.xi, *corners, &ctx.planes).side(v.kind, l) as i8
        }
    }
}

/// Clips triangle `corners` (mesh vertex ids `ids`) against the cell; returns the polygon
/// (empty if the triangle misses the cell).
fn clip_triangle(
    ctx: &CellCtx,
    corners: &[DVec3; 3],
    ids: &[u32; 3],
    poly: &mut Vec<PV>,
    tmp: &mut Vec<PV>,
    sides: &mut Vec<i8>,
    exact: &mut usize,
) {
    poly.clear();
    for m in 0..3u8 {
        let mut lam = [Ap::ZERO; 3];
        lam[m as usize] = Ap::exact(1.0);
        poly.push(PV {
            kind: Kind::Corner(m),
            lam,
            p: corners[m as usize],
            out: Sup::Edge(m),
        });
    }
    let ex = || Exact::new(ctx.xi, *corners, &ctx.planes);
    // a ball around the triangle for the planes' cheap pre-test
    let centre = (corners[0] + corners[1] + corners[2]) / 3.0;
    let rho = corners
        .iter()
        .map(|&m| m.distance(centre))
        .fold(0.0, f64::max)
        * (1.0 + 1e-12);
    for (l, pl) in ctx.planes.iter().enumerate() {
        match pl.ball_side(centre, rho) {
            Some(Sign::Negative) => continue,
            Some(_) => {
                poly.clear();
                return;
            }
            None => {}
        }
        let fl = corners.map(|m| pl.f(m));
        let mut cs = [0i8; 3];
        for m in 0..3 {
            cs[m] = match fl[m].sign() {
                Some(s) => s as i8,
                None => {
                    *exact += 1;
                    ex().side(Kind::Corner(m as u8), l) as i8
                }
            };
        }
        if cs == [-1, -1, -1] {
            continue;
        }
        if cs == [1, 1, 1] {
            poly.clear();
            return;
        }
        // side of every polygon vertex
        let n = poly.len();
        sides.clear();
        let mut any_out = false;
        let mut any_in = false;
        for v in poly.iter() {
            let s = side_of(v, &fl, &cs, l, ctx, corners, exact);
            any_out |= s > 0;
            any_in |= s < 0;
            sides.push(s);
        }
        if !any_out {
            continue;
        }
        if !any_in {
            poly.clear();
            return;
        }
        tmp.clear();
        for a in 0..n {
            let b = (a + 1) % n;
            let (pa, pb) = (poly[a], poly[b]);
            let (sa, sb) = (sides[a], sides[b]);
            if sa < 0 {
                tmp.push(pa);
            }
            if sa != sb {
                // the crossing point on edge a -> b
                let nv = match pa.out {
                    Sup::Edge(e) => {
                        let (c0, c1) = (e as usize, (e as usize + 1) % 3);
                        let (ia, ib) = if cs[c0] < 0 { (c0, c1) } else { (c1, c0) };
                        debug_assert!(cs[ia] < 0 && cs[ib] > 0);
                        let mut lam = [Ap::ZERO; 3];
                        lam[ia] = fl[ib];
                        lam[ib] = fl[ia].negated();
                        // position computed from the lower mesh vertex id, so that the two
                        // triangles of the edge construct the same point
                        let (u, w) = if ids[c0] < ids[c1] {
                            (c0, c1)
                        } else {
                            (c1, c0)
                        };
                        let p = edge_point(&fl, u, w, corners, || edge_point_exact(&ex(), l, u, w));
                        PV {
                            kind: Kind::Edge {
                                a: ia as u8,
                                b: ib as u8,
                                j: l as u16,
                            },
                            lam,
                            p,
                            out: pa.out,
                        }
                    }
                    Sup::Bis(j) => {
                        let fj = corners.map(|m| ctx.planes[j as usize].f(m));
                        let lam = [
                            fj[1].times(fl[2]).minus(fj[2].times(fl[1])),
                            fj[2].times(fl[0]).minus(fj[0].times(fl[2])),
                            fj[0].times(fl[1]).minus(fj[1].times(fl[0])),
                        ];
                        let sum = lam[0].plus(lam[1]).plus(lam[2]);
                        let norm = match sum.sign() {
                            Some(s) => s as i8,
                            None => {
                                *exact += 1;
                                ex().norm(j as usize, l) as i8
                            }
                        };
                        debug_assert!(norm != 0, "Voronoi edge parallel to the triangle");
                        let norm = if norm == 0 { 1 } else { norm };
                        let (pj, pl) = (&ctx.planes[j as usize], &ctx.planes[l]);
                        let p = pierce_point(
                            [(ctx.site, ctx.xi), (pj.site, pj.x), (pl.site, pl.x)],
                            corners,
                        );
                        PV {
                            kind: Kind::Interior {
                                j,
                                k: l as u16,
                                norm,
                            },
                            lam,
                            p,
                            out: pa.out,
                        }
                    }
                };
                let mut nv = nv;
                if sa < 0 {
                    // leaving: the edge from the new vertex runs along plane l
                    nv.out = Sup::Bis(l as u16);
                } else {
                    nv.out = pa.out;
                }
                tmp.push(nv);
            }
            let _ = pb;
        }
        std::mem::swap(poly, tmp);
    }
}

/// Where the triangle's edge from corner `u` to `w` crosses the bisector whose values at the
/// corners are `fl`: `u + (w - u) F(u) / (F(u) - F(w))` in `f64` where the values' error
/// bounds certify the quotient to 1e-13, else `exact` (the exact point rounded once). The `f64`
/// values are certain in sign when this runs, but near-duplicate sites or tiny meshes can leave
/// them nearly equal, with a quotient that is all rounding (infinite, measured: a fuzz input
/// with an octahedron of radius 2^-20).
fn edge_point(
    fl: &[Ap; 3],
    u: usize,
    w: usize,
    corners: &[DVec3; 3],
    exact: impl FnOnce() -> Option<DVec3>,
) -> DVec3 {
    let diff = fl[u].v - fl[w].v;
    let t = fl[u].v / diff;
    if (fl[u].e + fl[w].e) <= 1e-13 * diff.abs() && t.is_finite() {
        return corners[u] + (corners[w] - corners[u]) * t;
    }
    exact().unwrap_or(corners[u] + (corners[w] - corners[u]) * t)
}

/// The point where the triangle's edge from corner `u` to corner `w` crosses the bisector of
/// plane `l`, exactly (`t = F_l(u) / (F_l(u) - F_l(w))`, from the side tests' exact rows) and
/// rounded once; `None` when the edge is parallel to the bisector (then it has no crossing,
/// perturbed or not).
fn edge_point_exact(ex: &Exact<'_>, l: usize, u: usize, w: usize) -> Option<DVec3> {
    let f = ex.exact_row(l);
    let den = &f[u] - &f[w];
    if num_traits::Zero::is_zero(&den) {
        return None;
    }
    let (cu, cw) = (ex.corners[u], ex.corners[w]);
    let c = |k: usize| {
        let num = ex.int(cw[k]) * &f[u] - ex.int(cu[k]) * &f[w];
        delaunay3::construct::round_quotient(&num, &den, ex.scale().scale)
    };
    Some(DVec3::new(c(0), c(1), c(2)))
}

/// Where the Voronoi edge of the sites `s` (three (id, position) pairs, any order) pierces the
/// plane of the triangle `corners`: the intersection of that plane with the bisectors of the
/// two shortest of the three sites' edges (a construction in `f64`; the decisions about the
/// point are the exact tests of `pred`).
///
/// The three cells that share the Voronoi edge construct the point identically: the sites are
/// taken in id order, the triangle's corners in mesh order. Two bisectors through the site of
/// the cell, as the side tests use them, would meet at a grazing angle when the other two
/// sites nearly coincide: their normals `x_j - x_i` and `x_k - x_i` are then nearly equal, and
/// the intersection's rounding error is of order `ulp / |x_j - x_k|` (1e-5 for sites 1e-11
/// apart, issue 16). The shortest two edges always include the close pair, whose difference
/// is a single, exact subtraction (Sterbenz), as in [`delaunay3::circumcenter_stable`].
fn pierce_point(mut s: [(u32, DVec3); 3], corners: &[DVec3; 3]) -> DVec3 {
    use delaunay3::construct::{bisector_row, edge_plane_exact, solve_rows, Row, FILTER_REL};
    s.sort_unstable_by_key(|x| x.0);
    let x = s.map(|x| x.1);
    const EDGES: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];
    let len = EDGES.map(|(a, b)| (x[b] - x[a]).length_squared());
    // drop the longest edge (the first of equal longest ones)
    let mut drop = 0;
    for e in 1..3 {
        if len[e] > len[drop] {
            drop = e;
        }
    }
    let o = corners[0];
    let (e0, e1) = (corners[1] - o, corners[2] - o);
    let n = e0.cross(e1);
    // the triangle's plane about its own corner: d = 0 exactly
    let mut rows = [Row {
        n,
        nmag: e0.length() * e1.length(),
        d: 0.0,
        dmag: 0.0,
    }; 3];
    let mut k = 1;
    for (e, &(a, b)) in EDGES.iter().enumerate() {
        if e != drop {
            rows[k] = bisector_row(x[a], x[b], o);
            k += 1;
        }
    }
    let (p, err) = solve_rows(o, rows);
    let size = corners
        .iter()
        .chain(x.iter())
        .map(|q| q.distance(o))
        .fold(p.distance(o), f64::max);
    if err <= FILTER_REL * size {
        return p;
    }
    edge_plane_exact(x, *corners).unwrap_or(p)
}

/// The nearest site to `p` by a greedy walk on the Delaunay graph from `start`.
fn nearest_site(p: DVec3, start: u32, pts: &[DVec3], adj: &Adjacency) -> u32 {
    let mut s = start;
    let mut best = pts[s as usize].distance_squared(p);
    loop {
        let mut next = s;
        for &k in adj.of(s) {
            let d = pts[k as usize].distance_squared(p);
            if d < best {
                best = d;
                next = k;
            }
        }
        if next == s {
            return s;
        }
        s = next;
    }
}

/// Clips one triangle against every cell it meets, flooding from the cell nearest to its first
/// corner. Returns the start hint for the next triangle.
#[allow(clippy::too_many_arguments)]
fn flood_triangle(
    t: u32,
    corners: [DVec3; 3],
    ids: [u32; 3],
    hint: u32,
    n_real: u32,
    pts: &[DVec3],
    adj: &Adjacency,
    out: &mut SurfOut,
    visited: &mut Vec<u32>,
    queue: &mut Vec<u32>,
    poly: &mut Vec<PV>,
    tmp: &mut Vec<PV>,
    sides: &mut Vec<i8>,
    cache: &mut CtxCache,
) -> Result<u32, ClipError> {
    let s0 = nearest_site(corners[0], hint, pts, adj);
    visited.clear();
    queue.clear();
    queue.push(s0);
    visited.push(s0);
    let mut head = 0;
    let mut found = false;
    // before the first non-empty piece, the queue searches around s0 (a corner exactly on a
    // bisector may belong to a neighbour under the perturbation)
    while head < queue.len() {
        let c = queue[head];
        head += 1;
        if c >= n_real {
            continue;
        }
        let ctx = cache.get(c, pts, adj);
        clip_triangle(ctx, &corners, &ids, poly, tmp, sides, &mut out.exact);
        if poly.is_empty() {
            if !found {
                if visited.len() > 256 {
                    return Err(ClipError::InvalidMesh {
                        message: format!("triangle {t}: no cell meets it"),
                    });
                }
                for &k in adj.of(c) {
                    if !visited.contains(&k) {
                        visited.push(k);
                        queue.push(k);
                    }
                }
            }
            continue;
        }
        if !found {
            // restart the flood from this cell only
            found = true;
            visited.clear();
            visited.push(c);
            queue.clear();
            queue.push(c);
            head = 1;
        }
        emit_piece(t, &ids, ctx, poly, out);
        for v in poly.iter() {
            if let Sup::Bis(j) = v.out {
                let k = ctx.planes[j as usize].site;
                if !visited.contains(&k) {
                    visited.push(k);
                    queue.push(k);
                }
            }
        }
    }
    Ok(s0)
}

/// The moments of the surface piece and of its cut edges (reversed, as parts of the faces'
/// boundaries), and the crossings.
fn emit_piece(t: u32, ids: &[u32; 3], ctx: &CellCtx, poly: &[PV], out: &mut SurfOut) {
    let xi = ctx.xi;
    let mut m = Moments3::ZERO;
    let n = poly.len();
    let p0 = poly[0].p - xi;
    let mut area2 = DVec3::ZERO;
    for k in 1..n - 1 {
        let (a, b) = (poly[k].p - xi, poly[k + 1].p - xi);
        m.add_tet(p0, a, b);
        area2 += (a - p0).cross(b - p0);
    }
    for k in 0..n {
        if let Sup::Bis(j) = poly[k].out {
            let pl = &ctx.planes[j as usize];
            let o = (xi + pl.x) * 0.5;
            let q = poly[(k + 1) % n].p;
            m.add_tet(o - xi, q - xi, poly[k].p - xi);
        }
        if let Kind::Interior { j, k: kk, norm } = poly[k].kind {
            let (sj, sk) = (ctx.planes[j as usize].site, ctx.planes[kk as usize].site);
            // det[1; F_j; F_k] has the sign of ((x_j - x_i) x (x_k - x_i)) . n_T: moving along
            // that direction enters V iff it is negative
            let (a, b, s) = if sj < sk {
                (sj, sk, norm)
            } else {
                (sk, sj, -norm)
            };
            out.crossings.push(Crossing {
                cell: ctx.site,
                tri: t,
                j: a,
                k: b,
                p: poly[k].p,
                jump: -s,
            });
        }
    }
    out.pieces.push(Piece {
        cell: ctx.site,
        m,
        area: 0.5 * area2.length(),
    });
    if out.meshes {
        out.polys.push(PiecePoly {
            cell: ctx.site,
            tri: t,
            pts: poly.iter().map(|v| v.p).collect(),
            keys: poly
                .iter()
                .map(|v| match v.kind {
                    Kind::Corner(m) => VKey::Mesh(ids[m as usize]),
                    Kind::Edge { a, b, j } => {
                        let (x, y) = (ids[a as usize], ids[b as usize]);
                        VKey::EdgeX(x.min(y), x.max(y), ctx.planes[j as usize].site)
                    }
                    Kind::Interior { j, k, .. } => {
                        let (x, y) = (ctx.planes[j as usize].site, ctx.planes[k as usize].site);
                        VKey::Pierce(t, x.min(y), x.max(y))
                    }
                })
                .collect(),
            out: poly
                .iter()
                .map(|v| match v.out {
                    Sup::Bis(j) => ctx.planes[j as usize].site,
                    Sup::Edge(_) => u32::MAX,
                })
                .collect(),
        });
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
    let n = sites.len();
    let n_real = n as u32;
    // ghost sites
    let (mut lo, mut hi) = (sites[0], sites[0]);
    for &p in sites.iter().chain(vertices.iter()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let c = (lo + hi) * 0.5;
    let r = ((hi - lo) * 0.5).length().max(1e-300);
    // Internally the sites are numbered along a Hilbert curve: input order can be spatially
    // random, and then every access to a neighbour's point or a star's tetrahedra would be a
    // cache miss. Results are mapped back to input order at the end.
    let hilbert = Hilbert::new(sites);
    let (order, site_keys) = spatial_order(&hilbert, sites);
    let mut pts: Vec<DVec3> = order.iter().map(|&i| sites[i as usize]).collect();
    // The ghosts sit on the grid of multiples of a power of two `e >= 8r`: centre rounded to
    // that grid, plus or minus `e` on each axis. Each axis offset from `c` is then at least
    // `e/2 >= 4r`, and lattice input stays a lattice (the triangulation keeps its exact
    // integer fast path instead of falling back to expansions on every co-spherical test).
    let e = 2f64.powi((8.0 * r).log2().ceil() as i32);
    let cg = (c / e).round() * e;
    for g in 0..8 {
        let s = DVec3::new(
            if g & 1 == 0 { -1.0 } else { 1.0 },
            if g & 2 == 0 { -1.0 } else { 1.0 },
            if g & 4 == 0 { -1.0 } else { 1.0 },
        );
        pts.push(cg + s * e);
    }
    let t_start = std::time::Instant::now();
    let mut tri = Triangulation::build(
        pts,
        &BuildOptions {
            threads: opts.threads,
            seed: 0,
        },
    )
    .map_err(|e| match e {
        BuildError::InvalidCoordinate { index, axis, error } => ClipError::InvalidSite {
            index: order.get(index).map_or(index, |&i| i as usize),
            message: format!("coordinate {axis}: {error:?}"),
        },
        other => ClipError::InvalidSite {
            index: 0,
            message: format!("{other:?}"),
        },
    })?;
    // canonical tetrahedron ids (reproducible sums), and tetrahedra of nearby sites close in
    // memory (the sites are in Hilbert order): the stars below are walked with far fewer
    // cache misses
    tri.sort_tets();
    let tri = tri;
    let pts = tri.points();
    let stars = tri.stars();
    let adj = tri.adjacency_from_stars(&stars);
    // the vertex each site is (itself, or the site it duplicates): walks never start at a
    // duplicate, which has no neighbours
    let canon: Vec<u32> = {
        let mut c: Vec<u32> = (0..pts.len() as u32).collect();
        for x in tri.duplicates() {
            c[x.index as usize] = x.of;
        }
        c
    };
    let is_dup = |i: u32| canon[i as usize] != i;

    let t_delaunay = t_start.elapsed().as_secs_f64();
    // --- 1. surface pass
    // Triangles in Hilbert order of their centroids: consecutive triangles then meet the same
    // cells, and each chunk starts its nearest-site walk at a site with a nearby key.
    let centroids: Vec<DVec3> = triangles
        .par_iter()
        .map(|t| {
            (vertices[t[0] as usize] + vertices[t[1] as usize] + vertices[t[2] as usize]) / 3.0
        })
        .collect();
    let (tri_order, tri_keys) = spatial_order(&hilbert, &centroids);
    // small chunks: a few large triangles (a box) may each meet thousands of cells. The
    // chunking depends on the mesh only, not on the thread count: the pieces then come out in
    // an order that is a function of the input, and a stable bucketing by cell (below) gives
    // each cell's sum a reproducible order without sorting the pieces.
    let chunk = (triangles.len() / 32).clamp(1, 256);
    let outs: Vec<Result<SurfOut, ClipError>> = tri_order
        .par_chunks(chunk)
        .enumerate()
        .map(|(ci, tris)| {
            let mut out = SurfOut {
                meshes: opts.meshes,
                ..SurfOut::default()
            };
            let (mut visited, mut queue) = (Vec::new(), Vec::new());
            let (mut poly, mut tmp, mut sides) = (Vec::new(), Vec::new(), Vec::new());
            let mut cache = CtxCache::default();
            let key = tri_keys[ci * chunk];
            let mut hint =
                canon[(site_keys.partition_point(|&k| k < key) as u32).min(n_real - 1) as usize];
            for &t in tris {
                let tr = triangles[t as usize];
                let corners = tr.map(|v| vertices[v as usize]);
                hint = flood_triangle(
                    t,
                    corners,
                    tr,
                    hint,
                    n_real,
                    pts,
                    &adj,
                    &mut out,
                    &mut visited,
                    &mut queue,
                    &mut poly,
                    &mut tmp,
                    &mut sides,
                    &mut cache,
                )?;
            }
            Ok(out)
        })
        .collect();
    let outs: Vec<SurfOut> = outs.into_iter().collect::<Result<_, _>>()?;
    let exact: usize = outs.iter().map(|o| o.exact).sum();
    // each cell's surface moments, summed in the order the pieces were produced (a function of
    // the input only, see the chunking above)
    let mut surf = vec![(Moments3::ZERO, 0.0f64, 0u32); n];
    for p in outs.iter().flat_map(|o| &o.pieces) {
        let s = &mut surf[p.cell as usize];
        s.0.add(&p.m);
        s.1 += p.area;
        s.2 += 1;
    }
    let n_pieces: usize = outs.iter().map(|o| o.pieces.len()).sum();
    let (mut crossings, cross_range) =
        bucket_by_cell(n, outs.iter().flat_map(|o| &o.crossings), |c| c.cell);
    // each cell's crossings by (j, k, position): `crossings_on` looks them up by edge
    for r in &cross_range {
        crossings[r.clone()].sort_unstable_by(|a, b| {
            (a.j, a.k)
                .cmp(&(b.j, b.k))
                .then(a.p.x.total_cmp(&b.p.x))
                .then(a.p.y.total_cmp(&b.p.y))
                .then(a.p.z.total_cmp(&b.p.z))
        });
    }
    let mut polys: Vec<PiecePoly> = outs.into_iter().flat_map(|o| o.polys).collect();
    polys.par_sort_unstable_by_key(|p| (p.cell, p.tri));
    let poly_range = ranges(n, polys.iter().map(|p| p.cell));
    let boundary: Vec<bool> = surf.iter().map(|s| s.2 > 0).collect();

    // circumcentres of all finite tetrahedra
    let cc: Vec<DVec3> = (0..tri.num_tets() as u32)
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
        .collect();

    let t_surface = t_start.elapsed().as_secs_f64();
    // --- 2. inside flags of the Voronoi vertices. Breadth-first over the cells from the
    // ghosts (outside V): a cell that meets no triangle has one flag for all its vertices (its
    // neighbours' if they also meet none, else read off a shared vertex); a boundary cell
    // carries the flags around its faces from the vertices it shares with processed cells.
    let mut chi = vec![-1i8; tri.num_tets()];
    let mut cell_chi = vec![-1i8; pts.len()];
    let mut processed = vec![false; pts.len()];
    let mut queue: Vec<u32> = Vec::new();
    for g in n_real..pts.len() as u32 {
        if tri.is_vertex(g) {
            processed[g as usize] = true;
            cell_chi[g as usize] = 0;
            queue.push(g);
        }
    }
    // errors name the input index of the site
    let ext_err = |e: ClipError| match e {
        ClipError::NotClosed { site } if site < n_real => ClipError::NotClosed {
            site: order[site as usize],
        },
        e => e,
    };
    // the expensive part (stars and crossing lookups) in parallel, per boundary cell
    let rel: Vec<Relative> = (0..n_real)
        .into_par_iter()
        .with_min_len(256)
        .map_init(Star::default, |star, c| {
            if !boundary[c as usize] {
                return Ok(Relative::default());
            }
            let cr = &crossings[cross_range[c as usize].clone()];
            relative_flags(star, &tri, &stars, c, cr).map_err(|_| ClipError::NotClosed { site: c })
        })
        .collect::<Result<_, _>>()
        .map_err(ext_err)?;
    let mut head = 0;
    while head < queue.len() {
        let c = queue[head];
        head += 1;
        if boundary.get(c as usize).copied().unwrap_or(false) {
            continue; // its neighbours were handled when it was processed
        }
        for &nb in adj.of(c) {
            if processed[nb as usize] || nb >= n_real {
                continue;
            }
            if !boundary[nb as usize] {
                cell_chi[nb as usize] = cell_chi[c as usize];
                processed[nb as usize] = true;
                queue.push(nb);
                continue;
            }
            process_boundary(
                nb,
                &rel,
                &boundary,
                &mut chi,
                &mut cell_chi,
                &mut processed,
                &mut queue,
                n_real,
            )
            .map_err(ext_err)?;
        }
    }

    let t_flags = t_start.elapsed().as_secs_f64();
    // --- 3. cells
    // cells in Hilbert order of their sites: the stars of consecutive cells then share cache
    // lines (input order can be spatially random, a cache miss per tetrahedron)
    let meshes: Vec<CellMesh> = if opts.meshes {
        (0..n_real)
            .into_par_iter()
            .map_init(Star::default, |star, i| {
                let live = !is_dup(i)
                    && processed[i as usize]
                    && (boundary[i as usize] || cell_chi[i as usize] == 1);
                if !live {
                    return CellMesh::default();
                }
                let mut b = MeshBuilder::default();
                let xi = pts[i as usize];
                let ext = |j: u32| {
                    Support::Bisector(if j < n_real {
                        order[j as usize]
                    } else {
                        u32::MAX - 1
                    })
                };
                let mut segs: Vec<(u32, VKey, DVec3, VKey, DVec3)> = Vec::new();
                for pp in &polys[poly_range[i as usize].clone()] {
                    let m = pp.pts.len();
                    for k in 1..m - 1 {
                        b.triangle(
                            [pp.keys[0], pp.keys[k], pp.keys[k + 1]],
                            [pp.pts[0], pp.pts[k], pp.pts[k + 1]],
                            ON_SURFACE,
                        );
                    }
                    for k in 0..m {
                        if pp.out[k] != u32::MAX {
                            let q = (k + 1) % m;
                            segs.push((pp.out[k], pp.keys[q], pp.pts[q], pp.keys[k], pp.pts[k]));
                        }
                    }
                }
                let cr = &crossings[cross_range[i as usize].clone()];
                let bnd = boundary[i as usize];
                star.build(&tri, &stars, i, true);
                let mut along: Vec<(f64, i8, VKey, DVec3)> = Vec::new();
                for &(ta, tb, j, k) in &star.edges {
                    let (a, bb) = (cc[ta as usize], cc[tb as usize]);
                    let (ka, kb) = (VKey::Tet(ta), VKey::Tet(tb));
                    if !bnd {
                        segs.push((j, ka, a, kb, bb));
                        continue;
                    }
                    along.clear();
                    let (lo, hi) = (j.min(k), j.max(k));
                    along.extend(cr.iter().filter(|c| c.j == lo && c.k == hi).map(|c| {
                        let s = if j < k { c.jump } else { -c.jump };
                        ((c.p - a).dot(bb - a), s, VKey::Pierce(c.tri, lo, hi), c.p)
                    }));
                    along.sort_by(|x, y| x.0.total_cmp(&y.0));
                    // events closer than the rounding of their constructed positions (sites a
                    // few ulps apart pierce nearby triangles at points that agree to rounding)
                    // count as simultaneous: their order comes from the exact jumps. The
                    // rounding is absolute (coordinates' magnitude, the cell's size), not
                    // relative to this edge, which can be a rounding-length edge itself.
                    let reach = along.iter().map(|x| x.3.distance(a)).fold(0.0, f64::max);
                    let scale = reach + a.distance(xi) + a.abs().max_element();
                    let tol = 1e-12 * bb.distance(a) * scale;
                    let mut start = (chi[ta as usize] == 1).then_some((ka, a));
                    let mut e = 0;
                    while e < along.len() {
                        // among events at the same position, take the one the state allows
                        let want: i8 = if start.is_some() { -1 } else { 1 };
                        if along[e].1 != want {
                            if let Some(f) = (e + 1..along.len())
                                .take_while(|&f| along[f].0 - along[e].0 <= tol)
                                .find(|&f| along[f].1 == want)
                            {
                                along.swap(e, f);
                            }
                        }
                        let (_, s, kc, p) = along[e];
                        if s > 0 {
                            start = Some((kc, p));
                        } else if let Some((kq, q)) = start.take() {
                            segs.push((j, kq, q, kc, p));
                        }
                        e += 1;
                    }
                    if let Some((kq, q)) = start {
                        segs.push((j, kq, q, kb, bb));
                    }
                }
                segs.sort_by_key(|s| s.0);
                let mut lo = 0;
                while lo < segs.len() {
                    let j = segs[lo].0;
                    let hi = lo + segs[lo..].partition_point(|s| s.0 == j);
                    let face: Vec<(VKey, DVec3, VKey, DVec3)> =
                        segs[lo..hi].iter().map(|s| (s.1, s.2, s.3, s.4)).collect();
                    b.planar_region(&face, pts[j as usize] - xi, ext(j));
                    lo = hi;
                }
                b.finish()
            })
            .collect()
    } else {
        Vec::new()
    };
    let cells: Vec<Cell> = (0..n_real)
        .into_par_iter()
        .map_init(Star::default, |star, i| {
            let xi = pts[i as usize];
            let empty = Cell {
                site: i,
                volume: 0.0,
                centroid: xi,
                second: DMat3::ZERO,
                surface_area: 0.0,
                faces: 0,
                boundary: boundary[i as usize],
                g: f64::NAN,
            };
            if is_dup(i) || !processed[i as usize] {
                return empty;
            }
            if !boundary[i as usize] && cell_chi[i as usize] != 1 {
                return empty;
            }
            let bnd = boundary[i as usize];
            let (mut m, area, _) = surf[i as usize];
            if !bnd {
                // a cell that meets no triangle and is inside: the whole Voronoi cell, as the
                // cones from the site over the fans (o_ij, c_t, c_next) of its faces; the same
                // edges in the same order as `Star::build` gives them (canonical)
                for &t in stars.of(i) {
                    let a = cc[t as usize] - xi;
                    let mut e = tri.around_edges(t, i);
                    e.sort_unstable_by_key(|x| x.0);
                    for (j, nt, _) in e {
                        let o = (pts[j as usize] - xi) * 0.5;
                        m.add_tet(o, a, cc[nt as usize] - xi);
                    }
                }
                let c = m.centroid();
                return Cell {
                    site: i,
                    volume: m.volume,
                    centroid: xi + c,
                    second: m.central_second(),
                    surface_area: area,
                    faces: adj.of(i).len() as u32,
                    boundary: false,
                    g: m.g(),
                };
            }
            let cr = &crossings[cross_range[i as usize].clone()];
            star.build(&tri, &stars, i, true);
            star.met.clear();
            for &(ta, tb, j, k) in &star.edges {
                let o = (xi + pts[j as usize]) * 0.5 - xi;
                let (a, b) = (cc[ta as usize] - xi, cc[tb as usize] - xi);
                // chi(A) [A, B] + sum_c jump_c [c, B], rewritten about a reference point R on
                // the edge that is never a vertex outside V (those can be far away, towards
                // the ghosts, and would only add cancellation):
                // = chi(A) [A, B] + sum_c jump_c [c, R] + (chi(B) - chi(A)) [R, B]
                let (ca, cb) = (chi[ta as usize], chi[tb as usize]);
                let mut cross = crossings_on(cr, j, k).peekable();
                let r = match (ca, cb) {
                    (1, 1) => {
                        m.add_tet(o, a, b);
                        star.met.push(j);
                        b
                    }
                    (1, _) => a,
                    (_, 1) => b,
                    _ => match cross.peek() {
                        Some(&(p, _)) => p - xi,
                        None => continue,
                    },
                };
                for (p, jump) in cross {
                    let p = p - xi;
                    if jump > 0 {
                        m.add_tet(o, p, r);
                    } else {
                        m.add_tet(o, r, p);
                    }
                    star.met.push(j);
                }
            }
            star.met.sort_unstable();
            star.met.dedup();
            let c = m.centroid();
            Cell {
                site: i,
                volume: m.volume,
                centroid: xi + c,
                second: m.central_second(),
                surface_area: area,
                faces: star.met.len() as u32,
                boundary: true,
                g: m.g(),
            }
        })
        .collect();
    // back to input order
    let mut slot = vec![0u32; n];
    for (k, &i) in order.iter().enumerate() {
        slot[i as usize] = k as u32;
    }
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
    let t_end = t_start.elapsed().as_secs_f64();
    let times = ClipTimes {
        delaunay: t_delaunay,
        surface: t_surface - t_delaunay,
        flags: t_flags - t_surface,
        cells: t_end - t_flags,
    };
    let stats = ClipStats {
        boundary_cells: boundary.iter().filter(|&&b| b).count(),
        pieces: n_pieces,
        crossings: crossings.len(),
        exact_tests: exact,
        duplicate_sites: tri.duplicates().len(),
    };
    EXACT_TESTS.fetch_add(exact, Ordering::Relaxed);
    Ok(Clipped {
        cells,
        meshes,
        stats,
        times,
    })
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

/// The inside flags of one boundary cell's vertices relative to one of them, computed
/// independently of every other cell (so in parallel): `offs` holds each tetrahedron of the
/// star with the sum of the crossing jumps from the reference to it, and `nbr` one tetrahedron
/// of the star containing each Delaunay neighbour.
#[derive(Clone, Debug, Default)]
struct Relative {
    offs: Vec<(u32, i32)>,
    nbr: Vec<(u32, u32)>,
}

impl Relative {
    /// `offs` is sorted by tetrahedron id.
    fn off(&self, t: u32) -> Option<i32> {
        self.offs
            .binary_search_by_key(&t, |x| x.0)
            .ok()
            .map(|k| self.offs[k].1)
    }
}

/// [`Relative`] of boundary cell `c`; `Err` when two paths around the cell disagree (the
/// surface is not closed).
fn relative_flags(
    star: &mut Star,
    tri: &Triangulation,
    stars: &Adjacency,
    c: u32,
    cr: &[Crossing],
) -> Result<Relative, ()> {
    star.build(tri, stars, c, false);
    let tets = stars.of(c); // sorted
    let local = |t: u32| tets.binary_search(&t).expect("edge ends are in the star") as u32;
    // the jump sums of the edges that have crossings, by edge key (`cr` is sorted by edge)
    let pairs = &mut star.pairs;
    pairs.clear();
    for x in cr {
        let key = (x.j as u64) << 32 | x.k as u64;
        match pairs.last_mut() {
            Some(l) if l.0 == key => l.1 += x.jump as i32,
            _ => pairs.push((key, x.jump as i32)),
        }
    }
    // Built without the canonical order, the star lists the three edges of each tetrahedron
    // together, in the order of `tets`: edges `3a..3a + 3` leave local tetrahedron `a`. Every
    // Voronoi edge is listed once in each direction (in the rings of its two faces), so the
    // edges leaving the tetrahedra reach the whole star: a breadth-first pass sets each offset
    // once and checks every edge once.
    debug_assert_eq!(star.edges.len(), 3 * tets.len());
    const UNSET: i32 = i32::MIN;
    let off = &mut star.off;
    off.clear();
    off.resize(tets.len(), UNSET);
    let order = &mut star.local;
    order.clear();
    if !tets.is_empty() {
        off[0] = 0;
        order.push(0);
    }
    let mut head = 0;
    while head < order.len() {
        let a = order[head] as usize;
        head += 1;
        for &(_, nt, j, k) in &star.edges[3 * a..3 * a + 3] {
            // the jump sum along the edge, in the direction of the face of `j`
            let jumps = if pairs.is_empty() {
                0
            } else {
                let key = (j.min(k) as u64) << 32 | j.max(k) as u64;
                let s = pairs.iter().find(|p| p.0 == key).map_or(0, |p| p.1);
                if j < k {
                    s
                } else {
                    -s
                }
            };
            let b = local(nt) as usize;
            let want = off[a] + jumps;
            if off[b] == UNSET {
                off[b] = want;
                order.push(b as u32);
            } else if off[b] != want {
                return Err(());
            }
        }
    }
    if order.len() != tets.len() {
        return Err(());
    }
    let mut rel = Relative {
        offs: tets.iter().copied().zip(off.iter().copied()).collect(),
        nbr: Vec::with_capacity(20),
    };
    // one tetrahedron of the star for each neighbour (first seen), by a stamp per site
    let seen = &mut star.seen;
    if seen.len() < tri.num_points() {
        seen.resize(tri.num_points(), 0);
    }
    for &(t, _, j, _) in &star.edges {
        if seen[j as usize] != c + 1 {
            seen[j as usize] = c + 1;
            rel.nbr.push((j, t));
        }
    }
    Ok(rel)
}

/// Processes boundary cell `b` from its precomputed relative flags: the absolute flags come
/// from one vertex shared with a processed cell (or with a settled neighbour that meets no
/// triangle); then its unprocessed neighbours are settled (those that meet no triangle, from a
/// shared vertex) or processed the same way, depth first.
#[allow(clippy::too_many_arguments)]
fn process_boundary(
    b: u32,
    rel: &[Relative],
    boundary: &[bool],
    chi: &mut [i8],
    cell_chi: &mut [i8],
    processed: &mut [bool],
    queue: &mut Vec<u32>,
    n_real: u32,
) -> Result<(), ClipError> {
    let mut stack = vec![b];
    processed[b as usize] = true;
    while let Some(c) = stack.pop() {
        let r = &rel[c as usize];
        let err = || ClipError::NotClosed { site: c };
        let settled = |j: u32, processed: &[bool]| {
            processed[j as usize] && (j >= n_real || !boundary[j as usize])
        };
        // the base: a vertex whose flag is known
        let mut base = None;
        for &(t, off) in &r.offs {
            if chi[t as usize] >= 0 {
                base = Some(chi[t as usize] as i32 - off);
                break;
            }
        }
        if base.is_none() {
            for &(j, t) in &r.nbr {
                if settled(j, processed) && cell_chi[j as usize] >= 0 {
                    base = Some(cell_chi[j as usize] as i32 - r.off(t).ok_or_else(err)?);
                    break;
                }
            }
        }
        let base = base.ok_or_else(err)?;
        for &(t, off) in &r.offs {
            let v = base + off;
            if !(0..=1).contains(&v) {
                return Err(err());
            }
            let y = &mut chi[t as usize];
            if *y >= 0 && *y as i32 != v {
                return Err(err());
            }
            *y = v as i8;
        }
        queue.push(c);
        for &(j, t) in &r.nbr {
            if settled(j, processed) {
                if cell_chi[j as usize] >= 0 && cell_chi[j as usize] != chi[t as usize] {
                    return Err(err());
                }
                continue;
            }
            if processed[j as usize] || j >= n_real {
                continue;
            }
            processed[j as usize] = true;
            if boundary[j as usize] {
                stack.push(j);
            } else {
                cell_chi[j as usize] = chi[t as usize];
                queue.push(j);
            }
        }
    }
    Ok(())
}

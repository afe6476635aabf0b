//! Clipped Voronoi tessellation of a simple polygon (thesis section 6.1 in 2D, eq. 2.10): the
//! cells `Ω_i = {x ∈ P : |x - x_i| <= |x - x_j| ∀ j}` of sites `x_i` inside a simple, possibly
//! non-convex polygon `P` (the thesis's 2D experiments use a square and a five-branch star,
//! section 4.2), with their area, centroid (eq. 2.11), second moment and `G` (eq. 3.4, m = 2).
//!
//! # Algorithm
//!
//! 1. The Delaunay triangulation of the distinct sites (spade, exact orientation and in-circle
//!    predicates); each Voronoi cell `C_i` is the intersection of the half-planes of `i`'s
//!    Delaunay neighbours, its boundary the duals of the edges around `i` (a Voronoi edge runs
//!    from the circumcentre of the triangle right of `i -> j` to that of the triangle left of
//!    it, or from/to infinity on the hull).
//! 2. **Boundary walk.** The polygon boundary, oriented counter-clockwise, is walked edge by edge
//!    from cell to cell: the first vertex is located by greedy descent on the Delaunay graph;
//!    inside cell `i`, the edge `p -> q` leaves through the neighbour `j` with `q` beyond the
//!    bisector of `(i, j)` whose crossing parameter is smallest. This yields the crossings of
//!    `∂P` with the Voronoi edges, in boundary order; the boundary pieces between consecutive
//!    crossings lie in one cell each. Cost: `O(m + k)` steps for `m` polygon vertices and `k`
//!    crossings (each step looks at the ~6 neighbours of a cell).
//! 3. The crossings on each Voronoi edge are sorted along it (exactly).
//! 4. **Per cell** (in parallel, rayon; the result does not depend on the number of threads):
//!    the boundary of `C_i ∩ P`, counter-clockwise, alternates between pieces of `∂P` inside
//!    `C_i` (entering crossing -> polygon vertices -> exiting crossing) and pieces of `C_i`'s
//!    Voronoi edges inside `P`: from an exiting crossing, the edge is followed
//!    counter-clockwise around `x_i` to the next crossing on it (where `∂P` re-enters `C_i`),
//!    or through the Voronoi vertex to the next edge, and so on. Each component of `C_i ∩ P`
//!    gives one loop (a component is simply connected: `P` is simple and `C_i` convex). A
//!    cell that `∂P` does not meet is either entirely inside `P` (its loop is its unclipped
//!    Voronoi polygon) or outside: the inside status of every Voronoi vertex is propagated
//!    from infinity (outside) across the Voronoi edges by the parity of their crossings.
//! 5. Moments by Green's theorem: `geometry::Moments2::add_tri` over the oriented loop
//!    segments with the site as apex (near the cell, see `geometry::moments`' "Accuracy").
//!
//! Unbounded cells need no bounding box or ghost sites: a Voronoi ray is never followed to
//! infinity, because the walk along a cell boundary inside `P` always meets a crossing before
//! leaving `P`, and infinity is outside.
//!
//! # Exactness and the perturbation scheme
//!
//! Every combinatorial decision is the exact sign of a polynomial in the input coordinates
//! (module `exact`: floating-point filter with a forward error bound, then dyadic big-integer
//! arithmetic): the side of a bisector a polygon vertex lies on (degree 2), which of two
//! bisectors a polygon edge crosses first (degree 4), the order of two crossings along a
//! Voronoi edge (degree 4); the Delaunay triangulation itself is spade's (exact orientation and
//! in-circle tests). Constructions (crossing points, circumcentres, moments) are in `f64`.
//!
//! Degenerate input is resolved by **Simulation of Simplicity with a translation**: the polygon
//! is moved by `(ε, ε²)` for an infinitesimal `ε > 0` (sites stay put), and every zero sign is
//! replaced by the sign of the first non-zero coefficient of the predicate's polynomial in `ε`.
//! This is a genuine (infinitesimal) rigid motion, so all answers are consistent with one
//! configuration in general position: no polygon vertex on a bisector, no polygon edge along a
//! bisector or through a Voronoi vertex. The constructed geometry is the limit `ε -> 0`, so
//! areas and moments are those of the unperturbed input. Consequences to know:
//! - a polygon vertex exactly on a bisector belongs to the cell on the side of larger `x` (then
//!   larger `y`); a polygon edge along a Voronoi edge belongs to the cell on that side;
//! - a cell that meets `∂P` only along a Voronoi edge or in a point may therefore be reported
//!   with `boundary == true` and a loop of zero area (the limit of a sliver), e.g. the cell just
//!   outside a square whose side lies on a bisector; its `area` is then 0 up to rounding.
//! - sites on the polygon boundary or at its vertices, co-circular sites (Voronoi vertices of
//!   degree 4, dual to a zero-length Voronoi edge, which the loops skip) and collinear sites
//!   (no triangle at all: strip and half-plane cells) need no special case.
//!
//! Duplicate sites: the first copy (in input order) owns the cell; every later copy gets an
//! empty cell (`area == 0`, no loops, `g` NaN, centroid = the site).

use geom_predicates::polygon_clip as exact;
mod tess;

use geom_predicates::{check_point2, orient2d, InputError, Sign};
use geometry::CompensatedSum;
use geometry::MeshError;
use glam::DVec2;
use std::fmt;
use std::path::{Path, PathBuf};

/// Why a polygon, a site set or a polygon file was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum Clip2Error {
    /// The polygon has fewer than 3 vertices.
    TooFewVertices {
        /// The number of vertices given.
        count: usize,
    },
    /// A polygon vertex coordinate is not admissible (NaN, infinite, or outside the range of
    /// the exact predicates, see [`geom_predicates::check_coord`]).
    BadVertex {
        /// Index of the vertex (input order).
        index: usize,
        /// 0 for x, 1 for y.
        axis: usize,
        /// What is wrong with it.
        problem: InputError,
    },
    /// Two consecutive vertices are equal (a zero-length edge).
    RepeatedVertex {
        /// Index of the first vertex (input order).
        index: usize,
        /// Index of the next vertex, equal to it (`(index + 1) % n`).
        next: usize,
    },
    /// Two polygon edges intersect (cross, touch, or overlap); edge `k` runs from vertex `k` to
    /// vertex `(k + 1) % n` (input order).
    SelfIntersection {
        /// The first edge.
        edge_a: usize,
        /// The second edge (`edge_a < edge_b`).
        edge_b: usize,
    },
    /// The polygon encloses no area.
    ZeroArea,
    /// A site coordinate is not admissible.
    BadSite {
        /// Index of the site.
        index: usize,
        /// 0 for x, 1 for y.
        axis: usize,
        /// What is wrong with it.
        problem: InputError,
    },
    /// A parameter of a built-in shape is invalid.
    BadParameter {
        /// The parameter's name.
        name: &'static str,
        /// Why.
        problem: String,
    },
    /// A polygon file could not be read ([`MeshError::Io`], displayed `cannot read PATH:
    /// REASON`) or a line of it is not `x y` ([`MeshError::Parse`], `PATH:LINE: problem`):
    /// the error of [`mesh_io::read_polygon`].
    Read(MeshError),
    /// A polygon read from a file is invalid; `line` is the (1-based) line of the first vertex
    /// the inner error names (0 when it names none).
    InFile {
        /// The file.
        path: PathBuf,
        /// 1-based line number of the offending vertex.
        line: usize,
        /// The geometric error, with vertex/edge indices counting vertex lines from 0.
        error: Box<Clip2Error>,
    },
    /// An internal consistency check failed (a bug: please report the input).
    Internal {
        /// What was inconsistent.
        message: String,
    },
}

impl fmt::Display for Clip2Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Clip2Error::TooFewVertices { count } => {
                write!(f, "polygon has {count} vertices, at least 3 are needed")
            }
            Clip2Error::BadVertex {
                index,
                axis,
                problem,
            } => write!(
                f,
                "polygon vertex {index}: {} {problem}",
                ["x", "y"][(*axis).min(1)]
            ),
            Clip2Error::RepeatedVertex { index, next } => write!(
                f,
                "polygon vertices {index} and {next} are equal (zero-length edge {index})"
            ),
            Clip2Error::SelfIntersection { edge_a, edge_b } => write!(
                f,
                "polygon edges {edge_a} and {edge_b} intersect (the polygon is not simple)"
            ),
            Clip2Error::ZeroArea => write!(f, "polygon has zero area"),
            Clip2Error::BadSite {
                index,
                axis,
                problem,
            } => write!(f, "site {index}: {} {problem}", ["x", "y"][(*axis).min(1)]),
            Clip2Error::BadParameter { name, problem } => {
                write!(f, "parameter `{name}`: {problem}")
            }
            Clip2Error::Read(e) => write!(f, "{e}"),
            Clip2Error::InFile { path, line, error } => {
                write!(f, "{}:{line}: {error}", path.display())
            }
            Clip2Error::Internal { message } => {
                write!(f, "internal error in clip_voronoi_2d: {message}")
            }
        }
    }
}

impl std::error::Error for Clip2Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Clip2Error::Read(e) => Some(e),
            Clip2Error::InFile { error, .. } => Some(error.as_ref()),
            _ => None,
        }
    }
}

/// A simple closed polygon: vertices in order, the closing edge implicit (no repeated first
/// vertex). [`Polygon::new`] validates and stores it counter-clockwise.
///
/// The field is public; a `Polygon` built by hand is validated again (and oriented) by
/// [`clip_voronoi_2d`], so an invalid one gives an error there, never a wrong answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// The vertices, counter-clockwise after [`Polygon::new`].
    pub vertices: Vec<DVec2>,
}

impl Polygon {
    /// Validates a simple polygon given in either orientation and stores it counter-clockwise
    /// (reversing the order when needed; vertex `k` of the input is then vertex `n - 1 - k`).
    ///
    /// Checks, all exact: at least 3 vertices; admissible coordinates
    /// ([`geom_predicates::check_point2`]); no vertex equal to the next; no two edges
    /// intersecting (non-adjacent edges must be disjoint, adjacent ones must not fold back
    /// onto each other), by exact orientation tests; non-zero area. Errors name the input
    /// vertex or edge indices. Cost: a sweep over the edges sorted by `x`, `O(m log m)` for
    /// typical shapes (`O(m^2)` when many edges overlap in `x`).
    pub fn new(vertices: Vec<DVec2>) -> Result<Polygon, Clip2Error> {
        let n = vertices.len();
        if n < 3 {
            return Err(Clip2Error::TooFewVertices { count: n });
        }
        for (index, &v) in vertices.iter().enumerate() {
            check_point2(v).map_err(|(axis, problem)| Clip2Error::BadVertex {
                index,
                axis,
                problem,
            })?;
        }
        for i in 0..n {
            if vertices[i] == vertices[(i + 1) % n] {
                return Err(Clip2Error::RepeatedVertex {
                    index: i,
                    next: (i + 1) % n,
                });
            }
        }
        check_simple(&vertices)?;
        // orientation at the lexicographically smallest vertex (a convex corner)
        let lo = (0..n)
            .min_by(|&a, &b| {
                // partial_cmp: -0.0 == 0.0 (all coordinates are finite here)
                let (p, q) = (vertices[a], vertices[b]);
                let c = |u: f64, v: f64| u.partial_cmp(&v).unwrap_or(std::cmp::Ordering::Equal);
                c(p.x, q.x).then(c(p.y, q.y))
            })
            .unwrap_or(0);
        let o = orient2d(
            vertices[(lo + n - 1) % n],
            vertices[lo],
            vertices[(lo + 1) % n],
        );
        let mut vertices = vertices;
        match o {
            Sign::Positive => {}
            Sign::Negative => vertices.reverse(),
            Sign::Zero => return Err(Clip2Error::ZeroArea),
        }
        Ok(Polygon { vertices })
    }

    /// The square `[-side/2, side/2]^2`, counter-clockwise. An invalid `side` (zero, NaN,
    /// infinite) gives a polygon that [`Polygon::new`] and [`clip_voronoi_2d`] reject with a
    /// typed error; [`Polygon::try_square`] reports it directly.
    pub fn square(side: f64) -> Polygon {
        let h = side.abs() / 2.0;
        Polygon {
            vertices: vec![
                DVec2::new(-h, -h),
                DVec2::new(h, -h),
                DVec2::new(h, h),
                DVec2::new(-h, h),
            ],
        }
    }

    /// [`Polygon::square`], validated.
    pub fn try_square(side: f64) -> Result<Polygon, Clip2Error> {
        if !(side.is_finite() && side != 0.0) {
            return Err(Clip2Error::BadParameter {
                name: "side",
                problem: format!("{side} is not a finite non-zero length"),
            });
        }
        Polygon::new(Polygon::square(side).vertices)
    }

    /// A star with `branches` tips at radius `r_outer` and notches at radius `r_inner`,
    /// counter-clockwise, the first tip on the positive y axis. The thesis's five-branch star
    /// (section 4.2.3, Fig. 4.6) is `star(5, 1.0, 0.382)` (`0.382 ≈ 1/φ²`, the pentagram's
    /// notch radius). Invalid parameters give a polygon that [`Polygon::new`] and
    /// [`clip_voronoi_2d`] reject; [`Polygon::try_star`] reports them directly.
    pub fn star(branches: usize, r_outer: f64, r_inner: f64) -> Polygon {
        let k = branches;
        let vertices = (0..2 * k)
            .map(|i| {
                let a = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / k as f64;
                let r = if i % 2 == 0 { r_outer } else { r_inner };
                DVec2::new(a.cos(), a.sin()) * r
            })
            .collect();
        Polygon { vertices }
    }

    /// [`Polygon::star`], validated: `branches >= 2`, `0 < r_inner` and `0 < r_outer`, finite.
    pub fn try_star(branches: usize, r_outer: f64, r_inner: f64) -> Result<Polygon, Clip2Error> {
        if branches < 2 {
            return Err(Clip2Error::BadParameter {
                name: "branches",
                problem: format!("{branches} < 2"),
            });
        }
        for (name, r) in [("r_outer", r_outer), ("r_inner", r_inner)] {
            if !(r.is_finite() && r > 0.0) {
                return Err(Clip2Error::BadParameter {
                    name,
                    problem: format!("{r} is not a finite positive radius"),
                });
            }
        }
        Polygon::new(Polygon::star(branches, r_outer, r_inner).vertices)
    }

    /// The enclosed area (shoelace formula about the first vertex, compensated sum; positive
    /// for a counter-clockwise polygon, negative for a clockwise one).
    pub fn area(&self) -> f64 {
        let v = &self.vertices;
        if v.len() < 3 {
            return 0.0;
        }
        let o = v[0];
        let s: CompensatedSum = (1..v.len() - 1)
            .map(|i| (v[i] - o).perp_dot(v[i + 1] - o) / 2.0)
            .collect();
        s.value()
    }

    /// Reads a polygon file (`docs/vcvt-cli.md`; [`mesh_io::read_polygon`]): one `x y` vertex
    /// per line (whitespace separated), `#` starts a comment, blank lines are skipped; either
    /// orientation. Errors name the file and the line ([`Clip2Error::Read`], else
    /// [`Clip2Error::InFile`] with the error of [`Polygon::new`]).
    pub fn load(path: &Path) -> Result<Polygon, Clip2Error> {
        let mesh_io::PolygonFile { vertices, lines } =
            mesh_io::read_polygon(path).map_err(Clip2Error::Read)?;
        Polygon::new(vertices).map_err(|e| {
            let first = match &e {
                Clip2Error::BadVertex { index, .. } | Clip2Error::RepeatedVertex { index, .. } => {
                    Some(*index)
                }
                Clip2Error::SelfIntersection { edge_a, .. } => Some(*edge_a),
                _ => None,
            };
            Clip2Error::InFile {
                path: path.to_path_buf(),
                line: first.and_then(|i| lines.get(i).copied()).unwrap_or(0),
                error: Box::new(e),
            }
        })
    }

    /// `n` independent uniform random points inside the polygon: rejection sampling in its
    /// bounding box with the exact [`Self::contains`], with the same seeded, thread-independent
    /// block streams as the 3D sampler ([`crate::mesh::sample_inside`]). Empty for `n == 0` or
    /// a polygon of zero area.
    pub fn sample(&self, n: usize, seed: u64) -> Vec<DVec2> {
        let area = self.area().abs();
        if n == 0 || self.vertices.len() < 3 || area.is_nan() || area <= 0.0 {
            return Vec::new();
        }
        let (mut lo, mut hi) = (self.vertices[0], self.vertices[0]);
        for &v in &self.vertices {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let size = hi - lo;
        let box_area = size.x * size.y;
        if !(box_area > 0.0 && box_area.is_finite()) {
            return Vec::new();
        }
        crate::mesh::rejection_sample(n, area / box_area, seed, |state| {
            let u = DVec2::new(crate::mesh::unit_f64(state), crate::mesh::unit_f64(state));
            let p = lo + size * u;
            self.contains(p).then_some(p)
        })
    }

    /// Exactly: is `p` inside the polygon or on its boundary? (Crossing number with the
    /// half-open rule and exact orientation tests; on-boundary points are detected exactly.)
    pub fn contains(&self, p: DVec2) -> bool {
        let v = &self.vertices;
        let n = v.len();
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            let o = orient2d(a, b, p);
            if o.is_zero() && in_box(a, b, p) {
                return true;
            }
            if (a.y > p.y) != (b.y > p.y) {
                // the edge spans the horizontal line through p; it crosses the ray to +x iff
                // p is left of the upward-directed edge
                let up = b.y > a.y;
                if (up && o.is_positive()) || (!up && o.is_negative()) {
                    inside = !inside;
                }
            }
        }
        inside
    }
}

/// The vertices (for consumers that need only the outline, e.g. `cvt-render`).
impl AsRef<[DVec2]> for Polygon {
    fn as_ref(&self) -> &[DVec2] {
        &self.vertices
    }
}

/// Is `p` (collinear with `a`, `b`) within the closed bounding box of `a`, `b`? Exact.
fn in_box(a: DVec2, b: DVec2, p: DVec2) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Exact closed-segment intersection test.
fn segments_intersect(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let o1 = orient2d(a, b, c);
    let o2 = orient2d(a, b, d);
    let o3 = orient2d(c, d, a);
    let o4 = orient2d(c, d, b);
    if o1.as_i32() * o2.as_i32() < 0 && o3.as_i32() * o4.as_i32() < 0 {
        return true;
    }
    (o1.is_zero() && in_box(a, b, c))
        || (o2.is_zero() && in_box(a, b, d))
        || (o3.is_zero() && in_box(c, d, a))
        || (o4.is_zero() && in_box(c, d, b))
}

/// Do the adjacent edges `a -> b -> c` overlap beyond `b` (collinear, folding back)? Exact:
/// with `a, b, c` collinear, they fold back iff `a` and `c` lie on the same side of `b` in
/// every coordinate.
fn folds_back(a: DVec2, b: DVec2, c: DVec2) -> bool {
    orient2d(a, b, c).is_zero()
        && a.x.partial_cmp(&b.x) == c.x.partial_cmp(&b.x)
        && a.y.partial_cmp(&b.y) == c.y.partial_cmp(&b.y)
}

/// Rejects self-intersecting polygons (all inputs already admissible, no repeated consecutive
/// vertex).
fn check_simple(v: &[DVec2]) -> Result<(), Clip2Error> {
    let n = v.len();
    for i in 0..n {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        if folds_back(a, b, c) {
            let (e1, e2) = (i, (i + 1) % n);
            return Err(Clip2Error::SelfIntersection {
                edge_a: e1.min(e2),
                edge_b: e1.max(e2),
            });
        }
    }
    // sweep over x: edges sorted by their smallest x
    let mut order: Vec<usize> = (0..n).collect();
    let xmin = |e: usize| v[e].x.min(v[(e + 1) % n].x);
    let xmax = |e: usize| v[e].x.max(v[(e + 1) % n].x);
    order.sort_by(|&a, &b| xmin(a).total_cmp(&xmin(b)).then(a.cmp(&b)));
    let mut err: Option<(usize, usize)> = None;
    for (k, &e) in order.iter().enumerate() {
        let (a, b) = (v[e], v[(e + 1) % n]);
        let (ylo, yhi) = (a.y.min(b.y), a.y.max(b.y));
        let hi = xmax(e);
        for &f in &order[k + 1..] {
            if xmin(f) > hi {
                break;
            }
            let adjacent = (e + 1) % n == f || (f + 1) % n == e;
            if adjacent {
                continue;
            }
            let (c, d) = (v[f], v[(f + 1) % n]);
            if c.y.max(d.y) < ylo || c.y.min(d.y) > yhi {
                continue;
            }
            if segments_intersect(a, b, c, d) {
                let pair = (e.min(f), e.max(f));
                if err.is_none_or(|p| pair < p) {
                    err = Some(pair);
                }
            }
        }
    }
    match err {
        Some((edge_a, edge_b)) => Err(Clip2Error::SelfIntersection { edge_a, edge_b }),
        None => Ok(()),
    }
}

use tessellation::Adjacency;
/// One clipped Voronoi cell `Ω_i = C_i ∩ P` (eq. 2.10) with its moments (the workspace's one
/// 2D cell type, from `tessellation`).
pub use tessellation::Cell2;

/// The clipped Voronoi tessellation of `poly` by `sites` (thesis section 6.1 in 2D, eq. 2.10):
/// one [`Cell2`] per input site, in input order. Sites may lie outside `poly` (their clipped
/// cell may be empty, area 0); a repeated site gets an empty cell for every copy after the
/// first. See the module doc for the algorithm and the perturbation scheme.
///
/// Errors: an invalid polygon (as [`Polygon::new`]), a site with an inadmissible coordinate
/// ([`Clip2Error::BadSite`] naming its index).
pub fn clip_voronoi_2d(poly: &Polygon, sites: &[DVec2]) -> Result<Vec<Cell2>, Clip2Error> {
    clip_voronoi_2d_with_adjacency(poly, sites).map(|(cells, _)| cells)
}

/// [`clip_voronoi_2d`] and the Delaunay neighbour graph of the sites, in input order (a
/// repeated site after the first has no neighbours): every pair of cells sharing an edge is
/// in it.
pub fn clip_voronoi_2d_with_adjacency(
    poly: &Polygon,
    sites: &[DVec2],
) -> Result<(Vec<Cell2>, Adjacency), Clip2Error> {
    let poly = Polygon::new(poly.vertices.clone())?;
    for (index, &s) in sites.iter().enumerate() {
        check_point2(s).map_err(|(axis, problem)| Clip2Error::BadSite {
            index,
            axis,
            problem,
        })?;
    }
    if sites.len() > u32::MAX as usize / 8 {
        return Err(Clip2Error::BadParameter {
            name: "sites",
            problem: format!("{} sites, at most {}", sites.len(), u32::MAX / 8),
        });
    }
    tess::clip(&poly.vertices, sites)
}

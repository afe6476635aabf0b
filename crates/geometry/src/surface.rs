//! Surfaces for closest-point queries and regularly distributed evaluation points (the
//! machinery of the accuracy metrics of thesis 5.3.3, which live in `regularity::surface`): a
//! triangle mesh ([`TriSurface`], closest points through a BVH and
//! [`closest_point_on_triangle`]) and an implicit surface ([`ImplicitSurface`], Newton
//! projection), both behind the [`Surface`] trait.
//!
//! # Closest points
//!
//! The thesis searches "for the closest point on the other shape in the facet normal
//! directions", i.e. along the normal line through the evaluation point. We take the *true*
//! closest point instead (the foot of the unsigned distance): it always exists (a normal line
//! may miss the other surface near its boundary, thin parts or strong curvature, and a search
//! along it needs a range and a rule for several hits), it makes the maximum a one-sided
//! Hausdorff distance, and for two nearby smooth surfaces the two agree to second order (the
//! normal-line distance is `d / cos(theta)` with `theta` the angle between the normal and the
//! closest-point direction). For [`ImplicitSurface`] the closest point is the Newton foot,
//! exact for a signed distance function and an approximation otherwise.
//!
//! # Evaluation points
//!
//! The thesis regularises evaluation points by 2D CVTs on the mesh and by a particle system on
//! the implicit surface (Berger et al. 2013). Here both surfaces first get `5 n` candidates
//! distributed uniformly with respect to area (area-weighted random points on a mesh; the
//! intersections of isotropic random lines with an implicit surface, which are area-uniform by
//! Crofton's formula), then Yuksel's weighted sample elimination (2015) thins them to `n`
//! blue-noise points with the same density everywhere, deterministic for a seed,
//! single-threaded (so independent of thread count) and without a relaxation schedule to
//! tune. Measured in `regularity/tests/surface.rs` (2000 points on the unit sphere, `a = sqrt(A / n)`):
//! smallest pairwise distance `0.74 a` and largest hole (farthest surface point from every
//! sample) `1.0 a` to `1.1 a`, for both the mesh and the implicit sampler, against `0.004 a`
//! to `0.02 a` and `1.6 a` to `1.9 a` for plain random points.

use crate::bvh::Bvh;
use glam::DVec3;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::fmt;

/// Candidates drawn per requested evaluation point before sample elimination (Yuksel 2015
/// recommends 3 to 5 times the target count), thesis 5.3.3.
pub const CANDIDATES_PER_SAMPLE: usize = 5;

/// The largest sample count [`Surface::sample`] accepts (the candidate indices are `u32`).
pub const MAX_SAMPLES: usize = (u32::MAX as usize) / (2 * CANDIDATES_PER_SAMPLE);

/// A point on a surface with the unit outward normal there (thesis 5.3.3).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The position.
    pub point: DVec3,
    /// The unit outward normal at [`SurfacePoint::point`].
    pub normal: DVec3,
}

/// What went wrong, naming the element or the point concerned.
#[derive(Clone, Debug, PartialEq)]
pub enum SurfaceError {
    /// A mesh vertex has a NaN or infinite coordinate.
    NonFiniteVertex {
        /// Index of the vertex.
        vertex: usize,
        /// Its coordinates.
        position: DVec3,
    },
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// Index of the triangle.
        triangle: usize,
        /// Which of its three corners (0, 1, 2).
        corner: usize,
        /// The offending vertex index.
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A triangle's normal or area overflows (coordinates too large for `f64` products).
    TriangleOverflow {
        /// Index of the triangle.
        triangle: usize,
    },
    /// The mesh has no triangle of non-zero area (`triangles` in all, all degenerate).
    NoArea {
        /// Number of triangles given.
        triangles: usize,
    },
    /// The bounding box of an implicit surface is not finite or not of positive extent.
    InvalidBox {
        /// Lower corner.
        lo: DVec3,
        /// Upper corner.
        hi: DVec3,
    },
    /// A parameter (radius, tolerance, resolution) is not finite or out of its range.
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A closest-point query at a point with a NaN or infinite coordinate.
    NonFiniteQuery {
        /// The query point.
        point: DVec3,
    },
    /// The Newton projection onto an implicit surface did not converge from this point (zero,
    /// NaN or infinite gradient, or the residual stopped decreasing above the tolerance).
    ProjectionFailed {
        /// The query point.
        point: DVec3,
    },
    /// Fewer surface points than requested could be found.
    SamplingFailed {
        /// Points requested.
        wanted: usize,
        /// Points found.
        found: usize,
    },
    /// More evaluation points requested than [`MAX_SAMPLES`].
    TooManySamples {
        /// Points requested.
        wanted: usize,
    },
    /// The accuracy metrics (`regularity::surface::accuracy`) were asked for zero evaluation
    /// points.
    NoSamples,
}

impl fmt::Display for SurfaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SurfaceError::NonFiniteVertex { vertex, position } => {
                write!(f, "vertex {vertex} has a non-finite coordinate: {position}")
            }
            SurfaceError::IndexOutOfRange {
                triangle,
                corner,
                index,
                vertices,
            } => write!(
                f,
                "triangle {triangle}, corner {corner}: vertex index {index} out of range \
                 ({vertices} vertices)"
            ),
            SurfaceError::TriangleOverflow { triangle } => {
                write!(f, "triangle {triangle}: normal or area overflows f64")
            }
            SurfaceError::NoArea { triangles } => {
                write!(f, "no triangle of non-zero area among {triangles}")
            }
            SurfaceError::InvalidBox { lo, hi } => {
                write!(
                    f,
                    "invalid bounding box [{lo}, {hi}] (finite, lo < hi needed)"
                )
            }
            SurfaceError::InvalidParameter { name, value } => {
                write!(f, "invalid {name}: {value}")
            }
            SurfaceError::NonFiniteQuery { point } => {
                write!(f, "closest-point query at a non-finite point {point}")
            }
            SurfaceError::ProjectionFailed { point } => {
                write!(f, "Newton projection onto the surface failed from {point}")
            }
            SurfaceError::SamplingFailed { wanted, found } => {
                write!(f, "found {found} surface points of {wanted} requested")
            }
            SurfaceError::TooManySamples { wanted } => {
                write!(f, "{wanted} samples requested, at most {MAX_SAMPLES}")
            }
            SurfaceError::NoSamples => write!(f, "zero evaluation points requested"),
        }
    }
}

impl std::error::Error for SurfaceError {}

/// What the accuracy metrics need of a surface (thesis 5.3.3).
pub trait Surface {
    /// The point of the surface closest to `p`, with the unit outward normal there.
    ///
    /// Errors: [`SurfaceError::NonFiniteQuery`] for a non-finite `p`; for an implicit surface
    /// also [`SurfaceError::ProjectionFailed`].
    fn closest(&self, p: DVec3) -> Result<SurfacePoint, SurfaceError>;

    /// `n` evaluation points regularly distributed over the surface (uniform density with
    /// respect to area, blue noise), with their normals; the same for the same `(n, seed)`.
    fn sample(&self, n: usize, seed: u64) -> Result<Vec<SurfacePoint>, SurfaceError>;
}

// ---------------------------------------------------------------------------------------------
// closest point on a triangle

/// Closest point to `p` on the segment `[a, b]` (`a` when `a == b`).
#[inline]
fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2.is_nan() || l2 <= 0.0 {
        return a;
    }
    let t = ((p - a).dot(ab) / l2).clamp(0.0, 1.0);
    a + ab * t
}

/// Ericson's region method (Real-Time Collision Detection, section 5.1.5) with every division
/// guarded; `None` when the interior branch is reached with a non-positive denominator (a
/// degenerate triangle).
#[inline]
fn ericson(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<DVec3> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return Some(a); // vertex region A
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return Some(b); // vertex region B
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        // edge region AB; d1 - d3 = |ab|^2 >= d1 >= 0
        let den = d1 - d3;
        let v = if den > 0.0 {
            (d1 / den).clamp(0.0, 1.0)
        } else {
            0.0
        };
        return Some(a + ab * v);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return Some(c); // vertex region C
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        // edge region AC
        let den = d2 - d6;
        let w = if den > 0.0 {
            (d2 / den).clamp(0.0, 1.0)
        } else {
            0.0
        };
        return Some(a + ac * w);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        // edge region BC
        let den = (d4 - d3) + (d5 - d6);
        let w = if den > 0.0 {
            ((d4 - d3) / den).clamp(0.0, 1.0)
        } else {
            0.0
        };
        return Some(b + (c - b) * w);
    }
    // face region: barycentrics (u, v, w) = (va, vb, vc) / (va + vb + vc)
    let den = va + vb + vc;
    if !(den > 0.0 && den.is_finite()) {
        return None;
    }
    let v = (vb / den).max(0.0);
    let w = (vc / den).max(0.0);
    let s = v + w;
    let (v, w) = if s > 1.0 { (v / s, w / s) } else { (v, w) };
    Some(a + ab * v + ac * w)
}

/// The point of the triangle `(a, b, c)` closest to `p`: Ericson's region method (Real-Time
/// Collision Detection, 5.1.5), which is exact for the seven Voronoi regions of the triangle
/// (three vertices, three edges, the face) up to rounding; used by the closest-point queries
/// of the accuracy metrics, thesis 5.3.3.
///
/// Degenerate and thin triangles: when the angle at `a` has `sin^2 < 1e-6` (collinear or
/// coincident corners included) the result is the nearest of the region method's answer and
/// the closest points on the three edges, so a zero-area triangle (a segment or a point) gives
/// the exact closest point of that segment or point. Every division is guarded: the result is
/// finite for finite input, and always a convex combination of the corners (up to rounding).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let n2 = ab.cross(ac).length_squared();
    let q = ericson(p, a, b, c);
    let well_shaped = n2.partial_cmp(&(1e-6 * ab.length_squared() * ac.length_squared()));
    let thin = well_shaped != Some(Ordering::Greater);
    if !thin {
        if let Some(q) = q {
            return q;
        }
    }
    let mut best = closest_on_segment(p, a, b);
    let mut bd = (best - p).length_squared();
    let mut consider = |x: DVec3| {
        let d = (x - p).length_squared();
        if d < bd {
            bd = d;
            best = x;
        }
    };
    consider(closest_on_segment(p, b, c));
    consider(closest_on_segment(p, c, a));
    if let Some(q) = q {
        consider(q);
    }
    best
}

// ---------------------------------------------------------------------------------------------
// random numbers, grid, sample elimination

/// The generator of the evaluation points.
type Rng = crate::rng::SplitMix64;

/// A uniform hash grid over points, cells of side `h`.
struct Grid {
    origin: DVec3,
    inv_h: f64,
    cells: HashMap<[i64; 3], Vec<u32>>,
}

impl Grid {
    fn new(points: &[SurfacePoint], h: f64) -> Grid {
        let origin = points
            .iter()
            .fold(DVec3::splat(f64::INFINITY), |m, p| m.min(p.point));
        let mut g = Grid {
            origin,
            inv_h: 1.0 / h,
            cells: HashMap::new(),
        };
        for (i, p) in points.iter().enumerate() {
            let k = g.key(p.point);
            g.cells.entry(k).or_default().push(i as u32);
        }
        g
    }
    #[inline]
    fn key(&self, p: DVec3) -> [i64; 3] {
        let c = ((p - self.origin) * self.inv_h).floor();
        // `as` saturates: no overflow for far points
        [c.x as i64, c.y as i64, c.z as i64]
    }
    /// Calls `f(j)` for the points in the 27 cells around `p`'s cell, in a fixed order (so
    /// every sum over neighbours is deterministic).
    #[inline]
    fn around(&self, p: DVec3, mut f: impl FnMut(u32)) {
        let [x, y, z] = self.key(p);
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                for dz in -1..=1i64 {
                    let k = [
                        x.saturating_add(dx),
                        y.saturating_add(dy),
                        z.saturating_add(dz),
                    ];
                    if let Some(v) = self.cells.get(&k) {
                        for &j in v {
                            f(j);
                        }
                    }
                }
            }
        }
    }
}

/// Heap entry of the elimination: weight then index, total order.
#[derive(Copy, Clone, Debug)]
struct Entry(f64, u32);
impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0).then(self.1.cmp(&o.1))
    }
}

/// Yuksel's weighted sample elimination (Yuksel 2015, "Sample Elimination for Generating
/// Poisson Disk Sample Sets", 2D parameters): `r_max = sqrt(A / (2 sqrt(3) n))` (the radius of
/// `n` hexagonally packed disks on area `A`), weights `w_ij = (1 - d̂_ij / 2 r_max)^8` for
/// `d_ij < 2 r_max` with `d̂ = max(d, 2 r_min)`, `r_min = 0.65 r_max (1 - (n / M)^1.5)`
/// (weight limiting); the candidate of the largest total weight is removed and its neighbours'
/// weights updated until `n` are left. Distances are Euclidean in 3D. The survivors are
/// returned in candidate order. Evaluation points for thesis 5.3.3.
fn eliminate(cands: Vec<SurfacePoint>, n: usize, area: f64) -> Vec<SurfacePoint> {
    let m = cands.len();
    if m <= n {
        return cands;
    }
    let r_max = (area / (2.0 * 3f64.sqrt() * n as f64)).sqrt();
    if !(r_max > 0.0 && r_max.is_finite()) {
        return cands.into_iter().take(n).collect();
    }
    let r_min = 0.65 * r_max * (1.0 - (n as f64 / m as f64).powf(1.5));
    let two_rmax = 2.0 * r_max;
    let two_rmin = 2.0 * r_min;
    let grid = Grid::new(&cands, two_rmax);
    let weight = |i: usize, j: usize| -> f64 {
        let d = (cands[i].point - cands[j].point).length();
        if d < two_rmax {
            (1.0 - d.max(two_rmin) / two_rmax).powi(8)
        } else {
            0.0
        }
    };
    let mut w = vec![0.0f64; m];
    for i in 0..m {
        let mut s = 0.0;
        grid.around(cands[i].point, |j| {
            if j as usize != i {
                s += weight(i, j as usize);
            }
        });
        w[i] = s;
    }
    let mut heap: BinaryHeap<Entry> = (0..m).map(|i| Entry(w[i], i as u32)).collect();
    let mut removed = vec![false; m];
    let mut left = m;
    while left > n {
        let Some(Entry(wi, i)) = heap.pop() else {
            break;
        };
        let i = i as usize;
        if removed[i] || wi.to_bits() != w[i].to_bits() {
            continue; // stale entry
        }
        removed[i] = true;
        left -= 1;
        grid.around(cands[i].point, |j| {
            let j = j as usize;
            if !removed[j] {
                let wij = weight(i, j);
                if wij > 0.0 {
                    w[j] -= wij;
                    heap.push(Entry(w[j], j as u32));
                }
            }
        });
    }
    cands
        .into_iter()
        .zip(removed)
        .filter_map(|(c, r)| (!r).then_some(c))
        .collect()
}

/// Checks a requested sample count.
fn check_count(n: usize) -> Result<(), SurfaceError> {
    if n > MAX_SAMPLES {
        Err(SurfaceError::TooManySamples { wanted: n })
    } else {
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// triangle meshes

/// A triangle mesh as a [`Surface`] (thesis 5.3.3): validated vertices and triangles, a
/// bounding-volume hierarchy ([`crate::bvh::Bvh`]) over the triangles of non-zero area for
/// exact closest-point queries ([`closest_point_on_triangle`]), face normals
/// `(b - a) x (c - a)` normalised (outward for a mesh counter-clockwise seen from outside).
///
/// Triangles of zero area (coincident or collinear corners, or a cross product that
/// underflows to zero) are left out of the queries and of the sampling: they have no area and
/// no normal, and in a closed mesh their points lie on the edges of their neighbours.
#[derive(Clone, Debug)]
pub struct TriSurface {
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    /// Triangle index of each face (the triangles of non-zero area); items of the BVH.
    faces: Vec<u32>,
    corners: Vec<[DVec3; 3]>,
    normals: Vec<DVec3>,
    /// Prefix sums of the face areas (`cumulative[k]` = area of faces `0..=k`).
    cumulative: Vec<f64>,
    degenerate: Vec<u32>,
    bvh: Bvh,
}

impl TriSurface {
    /// Validates and indexes a mesh: every vertex finite ([`SurfaceError::NonFiniteVertex`]),
    /// every index in range ([`SurfaceError::IndexOutOfRange`]), products finite
    /// ([`SurfaceError::TriangleOverflow`]), at least one triangle of non-zero area
    /// ([`SurfaceError::NoArea`]). Builds the BVH in `O(T log T)`. Thesis 5.3.3.
    pub fn new(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<TriSurface, SurfaceError> {
        if let Some((vertex, &position)) = vertices.iter().enumerate().find(|(_, v)| !v.is_finite())
        {
            return Err(SurfaceError::NonFiniteVertex { vertex, position });
        }
        for (t, tri) in triangles.iter().enumerate() {
            for (corner, &index) in tri.iter().enumerate() {
                if index as usize >= vertices.len() {
                    return Err(SurfaceError::IndexOutOfRange {
                        triangle: t,
                        corner,
                        index,
                        vertices: vertices.len(),
                    });
                }
            }
        }
        let mut faces = Vec::with_capacity(triangles.len());
        let mut corners = Vec::with_capacity(triangles.len());
        let mut normals = Vec::with_capacity(triangles.len());
        let mut cumulative = Vec::with_capacity(triangles.len());
        let mut degenerate = Vec::new();
        let mut total = 0.0f64;
        for (t, tri) in triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|i| vertices[i as usize]);
            let n = (b - a).cross(c - a);
            let len = n.length();
            if !(n.is_finite() && len.is_finite()) {
                return Err(SurfaceError::TriangleOverflow { triangle: t });
            }
            if len == 0.0 {
                degenerate.push(t as u32);
                continue;
            }
            total += 0.5 * len;
            if !total.is_finite() {
                return Err(SurfaceError::TriangleOverflow { triangle: t });
            }
            faces.push(t as u32);
            corners.push([a, b, c]);
            normals.push(n / len);
            cumulative.push(total);
        }
        if faces.is_empty() {
            return Err(SurfaceError::NoArea {
                triangles: triangles.len(),
            });
        }
        let boxes: Vec<(DVec3, DVec3)> = corners
            .iter()
            .map(|[a, b, c]| (a.min(*b).min(*c), a.max(*b).max(*c)))
            .collect();
        let bvh = Bvh::build(&boxes, [true; 3]);
        Ok(TriSurface {
            vertices,
            triangles,
            faces,
            corners,
            normals,
            cumulative,
            degenerate,
            bvh,
        })
    }

    /// The vertices.
    pub fn vertices(&self) -> &[DVec3] {
        &self.vertices
    }

    /// The triangles (all of them, degenerate ones included).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Indices of the triangles of zero area, left out of queries and sampling.
    pub fn degenerate_triangles(&self) -> &[u32] {
        &self.degenerate
    }

    /// Total area.
    pub fn area(&self) -> f64 {
        *self.cumulative.last().unwrap_or(&0.0)
    }

    /// The unit normal of triangle `t`; `None` for a degenerate or nonexistent triangle.
    pub fn face_normal(&self, t: u32) -> Option<DVec3> {
        self.faces.binary_search(&t).ok().map(|k| self.normals[k])
    }

    /// The triangle holding the point of the mesh closest to `p`, and that point: exact
    /// ([`closest_point_on_triangle`] over the BVH, [`Bvh::nearest`]); of several triangles at
    /// the same distance (`p` nearest to an edge or a vertex), the one of the smallest index.
    /// Thesis 5.3.3.
    pub fn closest_face(&self, p: DVec3) -> Result<(u32, DVec3), SurfaceError> {
        let (k, q) = self.nearest_face(p)?;
        Ok((self.faces[k], q))
    }

    /// [`TriSurface::closest_face`] with the face's position in `faces`.
    fn nearest_face(&self, p: DVec3) -> Result<(usize, DVec3), SurfaceError> {
        if !p.is_finite() {
            return Err(SurfaceError::NonFiniteQuery { point: p });
        }
        match crate::closest_on_triangles(&self.bvh, &self.corners, p) {
            Some((k, q, _)) => Ok((k as usize, q)),
            // finite p and at least one face: unreachable, but no panic
            None => Err(SurfaceError::NonFiniteQuery { point: p }),
        }
    }

    /// `m` area-uniform random points with their face normals.
    fn random_points(&self, m: usize, rng: &mut Rng) -> Vec<SurfacePoint> {
        let total = self.area();
        (0..m)
            .map(|_| {
                let u = rng.f64() * total;
                let k = self
                    .cumulative
                    .partition_point(|&c| c <= u)
                    .min(self.faces.len() - 1);
                let [a, b, c] = self.corners[k];
                let s = rng.f64().sqrt();
                let r = rng.f64();
                SurfacePoint {
                    point: a + (b - a) * (s * (1.0 - r)) + (c - a) * (s * r),
                    normal: self.normals[k],
                }
            })
            .collect()
    }
}

impl Surface for TriSurface {
    /// The exact closest point ([`TriSurface::closest_face`]) with the normal of the face
    /// holding it (for a point on an edge or a vertex, the face found). Thesis 5.3.3.
    fn closest(&self, p: DVec3) -> Result<SurfacePoint, SurfaceError> {
        let (k, point) = self.nearest_face(p)?;
        Ok(SurfacePoint {
            point,
            normal: self.normals[k],
        })
    }

    /// `5 n` area-weighted random points (uniform on each face), thinned to `n` by weighted
    /// sample elimination (Yuksel 2015); normals are face normals. Stands in for the 2D CVTs of
    /// thesis 5.3.3.
    fn sample(&self, n: usize, seed: u64) -> Result<Vec<SurfacePoint>, SurfaceError> {
        check_count(n)?;
        if n == 0 {
            return Ok(Vec::new());
        }
        let mut rng = Rng::new(seed);
        let cands = self.random_points(CANDIDATES_PER_SAMPLE * n, &mut rng);
        Ok(eliminate(cands, n, self.area()))
    }
}

// ---------------------------------------------------------------------------------------------
// implicit surfaces

/// A scalar function of space.
pub type ScalarFn = Box<dyn Fn(DVec3) -> f64 + Send + Sync>;
/// A vector function of space (a gradient).
pub type VectorFn = Box<dyn Fn(DVec3) -> DVec3 + Send + Sync>;

/// Iterations of the Newton projection at most.
const NEWTON_ITERATIONS: usize = 100;

/// An implicit surface `f(x) = 0`, `f < 0` inside, with its gradient and a bounding box that
/// contains it, as a [`Surface`] (the reference shapes of thesis 5.3.3).
///
/// - Closest point ([`ImplicitSurface::project`]): Newton projection
///   `x <- x - f(x) grad f(x) / |grad f(x)|^2` from the query point, iterated until the
///   residual step `|f| / |grad f|` is below the tolerance or stops decreasing; the normal is
///   the normalised gradient at the foot. For a signed distance function (`|grad f| = 1`,
///   like [`ImplicitSurface::sphere`] and [`ImplicitSurface::torus`]) the first step lands on
///   the exact closest point; otherwise the foot is a nearby surface point, not in general the
///   closest one (its error grows with the distance and with how far `|grad f|` varies).
///   Where the iteration fails (a reconstruction whose gradient turns or vanishes away from
///   the surface), the nearest sign change along the gradient line and the axis lines through
///   the query point is bisected and polished instead (the thesis's search along the normal).
/// - Evaluation points ([`Surface::sample`]): isotropic uniform random lines through the
///   bounding ball of the box are clipped to the box and marched in steps of
///   `diagonal / resolution`; every sign change of `f` is bisected to a root and polished by
///   the projection. By Crofton's formula these intersections are uniform with respect to area
///   (a line meets a surface element `dA` with probability `dA / (2 pi R^2)`, `R` the ball
///   radius), which also estimates the area ([`ImplicitSurface::estimate_area`]) for the
///   following weighted sample elimination (Yuksel 2015) from `5 n` intersections to `n`
///   points. This replaces the particle system of Berger et al. 2013 used in the thesis (same
///   goal, a regular set with uniform density, without its relaxation schedule). Parts of the
///   surface thinner than a step (two roots in one step) can be missed.
pub struct ImplicitSurface {
    f: ScalarFn,
    grad: VectorFn,
    lo: DVec3,
    hi: DVec3,
    tolerance: f64,
    resolution: usize,
}

impl fmt::Debug for ImplicitSurface {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ImplicitSurface")
            .field("lo", &self.lo)
            .field("hi", &self.hi)
            .field("tolerance", &self.tolerance)
            .field("resolution", &self.resolution)
            .finish_non_exhaustive()
    }
}

impl ImplicitSurface {
    /// Default marching steps per box diagonal of the sampler.
    pub const DEFAULT_RESOLUTION: usize = 256;
    /// Default Newton tolerance on `|f| / |grad f|`, relative to the box diagonal.
    pub const DEFAULT_RELATIVE_TOLERANCE: f64 = 1e-14;
    /// A Newton projection whose residual stagnates above this (relative to the box diagonal)
    /// fails.
    pub const ACCEPT_RELATIVE_TOLERANCE: f64 = 1e-8;

    /// The surface `f = 0` with gradient `grad` inside the box `[lo, hi]`, which must hold the
    /// whole surface ([`SurfaceError::InvalidBox`] unless finite with `lo < hi`). Thesis 5.3.3.
    pub fn new(
        f: impl Fn(DVec3) -> f64 + Send + Sync + 'static,
        grad: impl Fn(DVec3) -> DVec3 + Send + Sync + 'static,
        lo: DVec3,
        hi: DVec3,
    ) -> Result<ImplicitSurface, SurfaceError> {
        if !(lo.is_finite()
            && hi.is_finite()
            && lo.cmplt(hi).all()
            && (hi - lo).length().is_finite())
        {
            return Err(SurfaceError::InvalidBox { lo, hi });
        }
        let diag = (hi - lo).length();
        Ok(ImplicitSurface {
            f: Box::new(f),
            grad: Box::new(grad),
            lo,
            hi,
            tolerance: Self::DEFAULT_RELATIVE_TOLERANCE * diag,
            resolution: Self::DEFAULT_RESOLUTION,
        })
    }

    /// The sphere of centre `c` and radius `r > 0`, `f(x) = |x - c| - r` (a signed distance
    /// function), box `c ± 1.25 r`.
    pub fn sphere(c: DVec3, r: f64) -> Result<ImplicitSurface, SurfaceError> {
        if !(r > 0.0 && r.is_finite()) {
            return Err(SurfaceError::InvalidParameter {
                name: "sphere radius",
                value: r,
            });
        }
        if !c.is_finite() {
            return Err(SurfaceError::InvalidBox { lo: c, hi: c });
        }
        let h = DVec3::splat(1.25 * r);
        ImplicitSurface::new(
            move |x| (x - c).length() - r,
            move |x| (x - c) / (x - c).length(),
            c - h,
            c + h,
        )
    }

    /// The torus of centre `c` around the `z` axis, major radius `major` (centre to tube
    /// centre) and minor radius `minor` (`0 < minor < major`):
    /// `f(x) = sqrt((sqrt(x^2 + y^2) - major)^2 + z^2) - minor` (a signed distance function;
    /// its gradient is undefined on the axis and on the core circle, where projections fail).
    pub fn torus(c: DVec3, major: f64, minor: f64) -> Result<ImplicitSurface, SurfaceError> {
        if !(major > 0.0 && major.is_finite()) {
            return Err(SurfaceError::InvalidParameter {
                name: "torus major radius",
                value: major,
            });
        }
        if !(minor > 0.0 && minor < major) {
            return Err(SurfaceError::InvalidParameter {
                name: "torus minor radius",
                value: minor,
            });
        }
        if !c.is_finite() {
            return Err(SurfaceError::InvalidBox { lo: c, hi: c });
        }
        let m = 1.25 * minor;
        let h = DVec3::new(major + m, major + m, m);
        ImplicitSurface::new(
            move |x| {
                let q = x - c;
                let w = (q.x * q.x + q.y * q.y).sqrt() - major;
                (w * w + q.z * q.z).sqrt() - minor
            },
            move |x| {
                let q = x - c;
                let rho = (q.x * q.x + q.y * q.y).sqrt();
                let w = rho - major;
                let len = (w * w + q.z * q.z).sqrt();
                DVec3::new(w * q.x / (rho * len), w * q.y / (rho * len), q.z / len)
            },
            c - h,
            c + h,
        )
    }

    /// Sets the Newton tolerance on the step `|f| / |grad f|` (absolute, `> 0`).
    pub fn with_tolerance(mut self, tolerance: f64) -> Result<ImplicitSurface, SurfaceError> {
        if !(tolerance > 0.0 && tolerance.is_finite()) {
            return Err(SurfaceError::InvalidParameter {
                name: "tolerance",
                value: tolerance,
            });
        }
        self.tolerance = tolerance;
        Ok(self)
    }

    /// Sets the sampler's marching steps per box diagonal (`>= 2`; default
    /// [`ImplicitSurface::DEFAULT_RESOLUTION`]).
    pub fn with_resolution(mut self, steps: usize) -> Result<ImplicitSurface, SurfaceError> {
        if steps < 2 {
            return Err(SurfaceError::InvalidParameter {
                name: "resolution",
                value: steps as f64,
            });
        }
        self.resolution = steps;
        Ok(self)
    }

    /// `f(x)`.
    pub fn value(&self, x: DVec3) -> f64 {
        (self.f)(x)
    }

    /// `grad f(x)`.
    pub fn gradient(&self, x: DVec3) -> DVec3 {
        (self.grad)(x)
    }

    /// The bounding box `(lo, hi)`.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        (self.lo, self.hi)
    }

    fn diagonal(&self) -> f64 {
        (self.hi - self.lo).length()
    }

    /// Newton projection of `p` onto the surface (see [`ImplicitSurface`]): the foot and the
    /// unit gradient there. Thesis 5.3.3.
    pub fn project(&self, p: DVec3) -> Result<SurfacePoint, SurfaceError> {
        if !p.is_finite() {
            return Err(SurfaceError::NonFiniteQuery { point: p });
        }
        let accept = self
            .tolerance
            .max(Self::ACCEPT_RELATIVE_TOLERANCE * self.diagonal());
        let mut x = p;
        let mut best: Option<(f64, DVec3, DVec3)> = None;
        for _ in 0..NEWTON_ITERATIONS {
            let fx = (self.f)(x);
            let g = (self.grad)(x);
            let g2 = g.length_squared();
            if !(fx.is_finite() && g.is_finite() && g2 > 0.0 && g2.is_finite()) {
                break;
            }
            let step = fx.abs() / g2.sqrt();
            if best.is_some_and(|b| step >= b.0) {
                break; // stopped decreasing
            }
            best = Some((step, x, g));
            if step <= self.tolerance {
                break;
            }
            x -= g * (fx / g2);
        }
        match best {
            Some((step, x, g)) if step <= accept => Ok(SurfacePoint {
                point: x,
                normal: g.normalize(),
            }),
            _ => self
                .bracket(p, accept)
                .ok_or(SurfaceError::ProjectionFailed { point: p }),
        }
    }

    /// The fallback of [`ImplicitSurface::project`] where Newton's iteration fails (a field
    /// that is not a distance, e.g. a reconstruction whose gradient turns or vanishes away
    /// from the surface): the nearest sign change of `f` along the lines through `p` in the
    /// direction of the gradient at `p` (the thesis's search along the normal, 5.3.3) and the
    /// three axes, marched both ways in steps of `diagonal / resolution` up to a tenth of the
    /// diagonal, bisected to a root, polished by Newton steps while they shrink the residual;
    /// where `f` jumps across zero (no small residual), the bisected jump itself. `None` when
    /// no line changes sign.
    fn bracket(&self, p: DVec3, accept: f64) -> Option<SurfacePoint> {
        let f0 = (self.f)(p);
        if !f0.is_finite() {
            return None;
        }
        let inside = f0 < 0.0;
        let h = self.diagonal() / self.resolution as f64;
        let reach = 0.1 * self.diagonal();
        let g = (self.grad)(p);
        let mut dirs = vec![DVec3::X, DVec3::Y, DVec3::Z];
        if g.is_finite() && g.length_squared() > 0.0 {
            dirs.insert(0, g.normalize());
        }
        let mut found: Option<(f64, DVec3)> = None;
        for d in dirs {
            for u in [d, -d] {
                let limit = found.map_or(reach, |(t, _)| t);
                let mut ta = 0.0;
                let mut t = h.min(limit);
                while t <= limit {
                    let v = (self.f)(p + u * t);
                    if v.is_finite() && (v < 0.0) != inside {
                        let (mut l, mut r) = (ta, t);
                        for _ in 0..200 {
                            let mid = 0.5 * (l + r);
                            if !(mid > l && mid < r) {
                                break;
                            }
                            let fm = (self.f)(p + u * mid);
                            if fm.is_finite() && (fm < 0.0) == inside {
                                l = mid;
                            } else {
                                r = mid;
                            }
                        }
                        found = Some((0.5 * (l + r), p + u * (0.5 * (l + r))));
                        break;
                    }
                    ta = t;
                    t += h;
                }
            }
        }
        let (_, root) = found?;
        let mut x = root;
        // polish: Newton steps while the residual shrinks
        let mut res = f64::INFINITY;
        let mut normal = DVec3::ZERO;
        for _ in 0..NEWTON_ITERATIONS {
            let (fx, gx) = ((self.f)(x), (self.grad)(x));
            let g2 = gx.length_squared();
            if !(fx.is_finite() && gx.is_finite() && g2 > 0.0) {
                break;
            }
            let step = fx.abs() / g2.sqrt();
            if step >= res {
                break;
            }
            res = step;
            normal = gx / g2.sqrt();
            if step <= self.tolerance {
                break;
            }
            let next = x - gx * (fx / g2);
            if (next - x).length() > h {
                break; // a wild step: keep the bisected root
            }
            x = next;
        }
        if res <= accept.max(h * 1e-6) && normal != DVec3::ZERO {
            return Some(SurfacePoint { point: x, normal });
        }
        // a jump of f (a field that is not continuous, e.g. a reconstruction switching to a
        // fallback away from its data): the bisected sign change is the surface point, with the
        // gradient's direction there
        let g = (self.grad)(root);
        (g.is_finite() && g.length_squared() > 0.0).then(|| SurfacePoint {
            point: root,
            normal: g.normalize(),
        })
    }

    /// Draws one isotropic uniform random line through the bounding ball of the box and calls
    /// `root(x)` at every sign change of `f` along its part in the box (bisected to a root).
    fn line_roots(&self, rng: &mut Rng, mut root: impl FnMut(DVec3)) {
        let centre = (self.lo + self.hi) * 0.5;
        let radius = 0.5 * self.diagonal();
        let u = rng.direction();
        let (e1, e2) = u.any_orthonormal_pair();
        let rho = radius * rng.f64().sqrt();
        let psi = std::f64::consts::TAU * rng.f64();
        let o = centre + (e1 * psi.cos() + e2 * psi.sin()) * rho;
        // clip o + t u to the box (slabs)
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for a in 0..3 {
            if u[a] == 0.0 {
                if o[a] < self.lo[a] || o[a] > self.hi[a] {
                    return;
                }
            } else {
                let ta = (self.lo[a] - o[a]) / u[a];
                let tb = (self.hi[a] - o[a]) / u[a];
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t0.partial_cmp(&t1) != Some(Ordering::Less) {
            return;
        }
        let h = self.diagonal() / self.resolution as f64;
        let steps = (((t1 - t0) / h).ceil() as usize).max(1);
        let at = |t: f64| o + u * t;
        let class = |v: f64| if v.is_nan() { None } else { Some(v < 0.0) };
        let mut ta = t0;
        let mut ca = class((self.f)(at(ta)));
        for k in 1..=steps {
            let tb = if k == steps {
                t1
            } else {
                t0 + (t1 - t0) * (k as f64 / steps as f64)
            };
            let cb = class((self.f)(at(tb)));
            if let (Some(a), Some(b)) = (ca, cb) {
                if a != b {
                    let (mut l, mut r) = (ta, tb);
                    for _ in 0..200 {
                        let mid = 0.5 * (l + r);
                        if !(mid > l && mid < r) {
                            break;
                        }
                        match class((self.f)(at(mid))) {
                            Some(c) if c == a => l = mid,
                            Some(_) => r = mid,
                            None => break,
                        }
                    }
                    root(at(0.5 * (l + r)));
                }
            }
            ta = tb;
            ca = cb;
        }
    }

    /// Crofton estimate of the area from `lines` random lines: `2 pi R^2` times the mean
    /// number of intersections per line, `R` the radius of the ball around the box (relative
    /// standard deviation about `1 / sqrt(intersections)`). Thesis 5.3.3 (sampling).
    pub fn estimate_area(&self, lines: usize, seed: u64) -> f64 {
        let mut rng = Rng::new(seed);
        let mut hits = 0usize;
        for _ in 0..lines {
            self.line_roots(&mut rng, |_| hits += 1);
        }
        let radius = 0.5 * self.diagonal();
        std::f64::consts::TAU * radius * radius * hits as f64 / lines.max(1) as f64
    }
}

impl Surface for ImplicitSurface {
    /// [`ImplicitSurface::project`]: exact for a signed distance function.
    fn closest(&self, p: DVec3) -> Result<SurfacePoint, SurfaceError> {
        self.project(p)
    }

    /// Crofton line intersections (uniform in area) thinned by weighted sample elimination;
    /// see [`ImplicitSurface`]. [`SurfaceError::SamplingFailed`] when fewer than `n` points are
    /// found after `50 * 5 n + 1000` lines (no surface in the box, or a box far too large).
    fn sample(&self, n: usize, seed: u64) -> Result<Vec<SurfacePoint>, SurfaceError> {
        check_count(n)?;
        if n == 0 {
            return Ok(Vec::new());
        }
        let want = CANDIDATES_PER_SAMPLE * n;
        let max_lines = 50 * want + 1000;
        let mut rng = Rng::new(seed);
        let mut cands: Vec<SurfacePoint> = Vec::with_capacity(want + 16);
        let mut hits = 0usize;
        let mut lines = 0usize;
        while cands.len() < want && lines < max_lines {
            lines += 1;
            self.line_roots(&mut rng, |x| {
                hits += 1;
                if let Ok(s) = self.project(x) {
                    cands.push(s);
                }
            });
        }
        if cands.len() < n {
            return Err(SurfaceError::SamplingFailed {
                wanted: n,
                found: cands.len(),
            });
        }
        let radius = 0.5 * self.diagonal();
        let area = std::f64::consts::TAU * radius * radius * hits as f64 / lines as f64;
        Ok(eliminate(cands, n, area))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_falls_back_to_a_bracketed_root_where_newton_fails() {
        // a unit sphere whose gradient vanishes away from the surface: Newton cannot start
        let s = ImplicitSurface::new(
            |x: DVec3| x.length() - 1.0,
            |x: DVec3| {
                if (x.length() - 1.0).abs() < 0.05 {
                    x.normalize()
                } else {
                    DVec3::ZERO
                }
            },
            DVec3::splat(-2.0),
            DVec3::splat(2.0),
        )
        .unwrap();
        let q = s.project(DVec3::new(1.3, 0.0, 0.0)).unwrap();
        assert!((q.point - DVec3::X).length() < 1e-9, "{}", q.point);
        assert!((q.normal - DVec3::X).length() < 1e-9);
        let q = s.project(DVec3::new(0.0, -0.5, 0.0)).unwrap();
        assert!((q.point + DVec3::Y).length() < 1e-9, "{}", q.point);
        // an indicator-like field (a jump across zero, no small residual anywhere): the
        // bisected jump
        let jump = ImplicitSurface::new(
            |x: DVec3| if x.length() < 1.0 { -1.0 } else { 1.0 },
            |x: DVec3| x.normalize_or_zero(),
            DVec3::splat(-2.0),
            DVec3::splat(2.0),
        )
        .unwrap();
        let q = jump.project(DVec3::new(0.0, 0.0, 1.2)).unwrap();
        assert!((q.point - DVec3::Z).length() < 1e-9, "{}", q.point);
        assert!((q.normal - DVec3::Z).length() < 1e-9);
        // no sign change within reach: still an error
        let far = ImplicitSurface::new(
            |_: DVec3| 1.0,
            |_: DVec3| DVec3::ZERO,
            DVec3::splat(-1.0),
            DVec3::splat(1.0),
        )
        .unwrap();
        assert!(matches!(
            far.project(DVec3::ZERO),
            Err(SurfaceError::ProjectionFailed { .. })
        ));
    }

    fn tri() -> [DVec3; 3] {
        [DVec3::ZERO, DVec3::X, DVec3::Y]
    }

    #[test]
    fn seven_regions() {
        let [a, b, c] = tri();
        let z = DVec3::Z * 0.7;
        let cases = [
            (DVec3::new(-1.0, -1.0, 0.0), a),
            (DVec3::new(2.0, -0.5, 0.0), b),
            (DVec3::new(-0.5, 2.0, 0.0), c),
            (DVec3::new(0.5, -1.0, 0.0), DVec3::new(0.5, 0.0, 0.0)),
            (DVec3::new(-1.0, 0.25, 0.0), DVec3::new(0.0, 0.25, 0.0)),
            (DVec3::new(1.0, 0.8, 0.0), DVec3::new(0.6, 0.4, 0.0)),
            (DVec3::new(0.2, 0.3, 0.0), DVec3::new(0.2, 0.3, 0.0)),
        ];
        // every order of the corners: the region branches see each region from each vertex
        let perms = [
            [0, 1, 2],
            [1, 2, 0],
            [2, 0, 1],
            [0, 2, 1],
            [2, 1, 0],
            [1, 0, 2],
        ];
        for (p, want) in cases {
            for perm in perms {
                let v = [a, b, c];
                let (x, y, w) = (v[perm[0]], v[perm[1]], v[perm[2]]);
                for off in [DVec3::ZERO, z, -z] {
                    let got = closest_point_on_triangle(p + off, x, y, w);
                    assert!(
                        (got - want).length() < 1e-15,
                        "p = {p}, perm {perm:?}: {got} != {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn degenerate_triangles_are_finite_and_right() {
        let p = DVec3::new(0.3, 2.0, -1.0);
        // collinear: the segment [0, 2x]
        let (a, b, c) = (DVec3::ZERO, DVec3::X * 2.0, DVec3::X);
        for (x, y, w) in [(a, b, c), (c, a, b), (b, c, a), (a, c, b)] {
            let q = closest_point_on_triangle(p, x, y, w);
            assert!((q - DVec3::new(0.3, 0.0, 0.0)).length() < 1e-15, "{q}");
        }
        // two coincident corners
        let q = closest_point_on_triangle(p, a, a, b);
        assert!((q - DVec3::new(0.3, 0.0, 0.0)).length() < 1e-15, "{q}");
        // a point triangle
        let q = closest_point_on_triangle(p, c, c, c);
        assert_eq!(q, c);
        // beyond the ends
        let q = closest_point_on_triangle(DVec3::new(5.0, 1.0, 0.0), a, c, b);
        assert_eq!(q, b);
    }

    #[test]
    fn elimination_keeps_n_and_is_deterministic() {
        let s = TriSurface::new(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)],
            vec![[0, 1, 3], [0, 3, 2]],
        )
        .unwrap();
        let a = s.sample(300, 5).unwrap();
        let b = s.sample(300, 5).unwrap();
        let c = s.sample(300, 6).unwrap();
        assert_eq!(a.len(), 300);
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().all(|p| p.normal == DVec3::Z));
    }
}

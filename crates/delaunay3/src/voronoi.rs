//! Voronoi cells as convex polyhedra, read off the Delaunay triangulation (duality, thesis
//! 2.4.1): the vertices of the cell of site `v` are the circumcentres of the tetrahedra incident
//! to `v`, and it has one face per Delaunay edge `(v, w)`, on the bisector of `v` and `w`, whose
//! vertices are the circumcentres of the tetrahedra around the edge, in cyclic order.

use crate::Triangulation;
use crate::INF;
use glam::DVec3;

/// Circumcentre of a tetrahedron (a construction in f64, no exactness claimed; for a flat
/// tetrahedron the result is not finite).
#[inline]
pub fn circumcenter(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> DVec3 {
    let (ba, ca, da) = (b - a, c - a, d - a);
    let den = 2.0 * ba.dot(ca.cross(da));
    let num = ba.length_squared() * ca.cross(da)
        + ca.length_squared() * da.cross(ba)
        + da.length_squared() * ba.cross(ca);
    a + num / den
}

/// [`circumcenter`] computed from an end of the tetrahedron's shortest edge (the first of the
/// shortest edges in the order `(0,1), (0,2), (0,3), (1,2), (1,3), (2,3)`), with the other
/// corners in their given order: a function of the four points in the given order only.
///
/// With two nearly coincident corners `p`, `q`, the circumcentre lies on their bisector, whose
/// orientation is the direction `q - p`. From another base corner that direction is the
/// difference of two long edge vectors, already rounded, and its relative error (and so the
/// circumcentre's) can be of order one. From `p`, `q - p` is a single subtraction, exact when
/// `p` and `q` agree to within a factor of two in every coordinate (Sterbenz). Measured once on
/// 100,000 random tetrahedra with one pair one ulp apart: [`circumcenter`] from the first
/// corner gave non-finite centres, this one centres equidistant from the four corners to
/// 2e-14 relative (the test `stable_circumcentre_and_cells_with_given_centres` asserts 1e-12). In `implicit-clip`, sites a few ulps
/// apart on a sphere left 656 open edges in the boundary surface with the plain formula, 18
/// with this one (decision 0009).
pub fn circumcenter_stable(p: [DVec3; 4]) -> DVec3 {
    let mut best = (f64::INFINITY, 0, 1);
    for i in 0..4 {
        for j in i + 1..4 {
            let l = (p[j] - p[i]).length_squared();
            if l < best.0 {
                best = (l, i, j);
            }
        }
    }
    let (i, j) = (best.1, best.2);
    let mut rest = (0..4).filter(|&k| k != i && k != j);
    let (k, l) = (rest.next().unwrap_or(0), rest.next().unwrap_or(0));
    circumcenter(p[i], p[j], p[k], p[l])
}

/// One face of a Voronoi cell: the part of the bisector of the site and `neighbor`.
#[derive(Clone, Debug, PartialEq)]
pub struct VoronoiFace {
    /// The Delaunay neighbour across this face.
    pub neighbor: u32,
    /// Indices into [`VoronoiCell::vertices`], counter-clockwise seen from outside the cell
    /// (the right-hand normal points from the site to `neighbor`). For an unbounded face, the
    /// finite vertices in that order, as an open chain from one unbounded end to the other.
    pub vertices: Vec<u32>,
    /// `false` when the face extends to infinity.
    pub bounded: bool,
}

/// The Voronoi cell of one site.
#[derive(Clone, Debug, PartialEq)]
pub struct VoronoiCell {
    /// The site.
    pub site: u32,
    /// Circumcentres of the finite tetrahedra incident to the site.
    pub vertices: Vec<DVec3>,
    /// The tetrahedron each vertex is the circumcentre of.
    pub tets: Vec<u32>,
    /// One face per Delaunay neighbour.
    pub faces: Vec<VoronoiFace>,
    /// `false` for a site on the convex hull: its cell is unbounded.
    pub bounded: bool,
}

impl Triangulation {
    /// The Voronoi cell of vertex `v` (`None` for a duplicate point).
    pub fn voronoi_cell(&self, v: u32) -> Option<VoronoiCell> {
        let pts = self.points();
        self.voronoi_cell_impl(v, |t| {
            let q = self.tet(t);
            let p = |i: usize| pts[q[i] as usize];
            circumcenter(p(0), p(1), p(2), p(3))
        })
    }

    /// [`Self::voronoi_cell`] with the vertex of each finite tetrahedron `t` taken from
    /// `centres[t]` (e.g. circumcentres computed once for all cells, or canonical ones) instead
    /// of being computed here.
    pub fn voronoi_cell_with(&self, v: u32, centres: &[DVec3]) -> Option<VoronoiCell> {
        assert_eq!(centres.len(), self.num_tets(), "one centre per tetrahedron");
        self.voronoi_cell_impl(v, |t| centres[t as usize])
    }

    /// The cell, with `centre(t)` the vertex of finite tetrahedron `t`.
    fn voronoi_cell_impl(&self, v: u32, centre: impl Fn(u32) -> DVec3) -> Option<VoronoiCell> {
        self.vertex_tet(v)?;
        let mut tets = Vec::with_capacity(32);
        self.incident_tets(v, &mut tets);
        let mut local = Vec::with_capacity(tets.len());
        let mut vertices = Vec::with_capacity(tets.len());
        let mut vt = Vec::with_capacity(tets.len());
        for &t in &tets {
            let q = self.tet(t);
            if q.contains(&INF) {
                local.push(u32::MAX);
            } else {
                local.push(vertices.len() as u32);
                vertices.push(centre(t));
                vt.push(t);
            }
        }
        let index_of = |t: u32| local[tets.iter().position(|&x| x == t).expect("incident")];
        let bounded = !local.contains(&u32::MAX);
        // neighbours, each with one tetrahedron containing the edge
        let mut nbrs: Vec<(u32, u32)> = Vec::new();
        for &t in &tets {
            for &w in &self.tet(t) {
                if w != INF && w != v && !nbrs.iter().any(|&(x, _)| x == w) {
                    nbrs.push((w, t));
                }
            }
        }
        let mut faces = Vec::with_capacity(nbrs.len());
        for (w, t0) in nbrs {
            let mut ring = Vec::new();
            let mut t = t0;
            loop {
                ring.push(t);
                t = self.next_around_edge(t, v, w);
                if t == t0 {
                    break;
                }
            }
            let face_bounded = ring.iter().all(|&t| !self.is_infinite(t));
            let vertices = if face_bounded {
                ring.iter().map(|&t| index_of(t)).collect()
            } else {
                // rotate so the chain starts right after an infinite tetrahedron
                let k = ring.iter().position(|&t| self.is_infinite(t)).unwrap();
                let m = ring.len();
                (1..m)
                    .map(|s| ring[(k + s) % m])
                    .filter(|&t| !self.is_infinite(t))
                    .map(index_of)
                    .collect()
            };
            faces.push(VoronoiFace {
                neighbor: w,
                vertices,
                bounded: face_bounded,
            });
        }
        Some(VoronoiCell {
            site: v,
            vertices,
            tets: vt,
            faces,
            bounded,
        })
    }

    /// The next tetrahedron around edge `(v, w)` after `t` (which must contain both),
    /// counter-clockwise about the direction `w - v`. Consecutive tetrahedra share the triangle
    /// `(v, w, k)`; the circumcentres in this order run counter-clockwise around the Voronoi face
    /// of `(v, w)` seen from `w`.
    pub fn next_around_edge(&self, t: u32, v: u32, w: u32) -> u32 {
        let q = self.tet(t);
        let iv = q.iter().position(|&x| x == v).unwrap();
        let iw = q.iter().position(|&x| x == w).unwrap();
        let mut rest = (0..4).filter(|&i| i != iv && i != iw);
        let (mut ia, mut ib) = (rest.next().unwrap(), rest.next().unwrap());
        if perm_parity([iv, iw, ia, ib]) == 1 {
            std::mem::swap(&mut ia, &mut ib);
        }
        // (v, w, a, b) positive: rotating from a to b is counter-clockwise about w - v, so the
        // next tetrahedron is across the face (v, w, b), opposite a.
        let _ = ib;
        self.neighbor(t, ia)
    }
}

/// `AROUND[i][j] = (a, b)`: for positions `i != j` of a tetrahedron, the other two positions
/// ordered so that `(i, j, a, b)` is an even permutation.
const AROUND: [[(u8, u8); 4]; 4] = [
    [(0, 0), (2, 3), (3, 1), (1, 2)],
    [(3, 2), (0, 0), (0, 3), (2, 0)],
    [(1, 3), (3, 0), (0, 0), (0, 1)],
    [(2, 1), (0, 2), (1, 0), (0, 0)],
];

impl Triangulation {
    /// For tetrahedron `t` incident to vertex `v`: for each of its three other vertices `w`,
    /// `(w, next, k)` with `next` = [`Self::next_around_edge`]`(t, v, w)` and `k` the third
    /// vertex of the triangle `(v, w, k)` that `t` and `next` share. One record load; the
    /// building block of Voronoi faces (`t -> next` is one edge of the face of `(v, w)`, from
    /// the circumcentre of `t` to that of `next`, counter-clockwise seen from `w`).
    #[inline]
    pub fn around_edges(&self, t: u32, v: u32) -> [(u32, u32, u32); 3] {
        let tv = self.tet(t);
        let pv = tv.iter().position(|&x| x == v).expect("t is incident to v");
        let mut out = [(0, 0, 0); 3];
        let mut k = 0;
        for pw in 0..4 {
            if pw == pv {
                continue;
            }
            let (a, b) = AROUND[pv][pw];
            out[k] = (tv[pw], self.neighbor(t, a as usize), tv[b as usize]);
            k += 1;
        }
        out
    }
}

fn perm_parity(p: [usize; 4]) -> usize {
    let mut inv = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            if p[i] > p[j] {
                inv += 1;
            }
        }
    }
    inv % 2
}

//! Voronoi cells as convex polyhedra, read off the Delaunay triangulation (duality, thesis
//! 2.4.1): the vertices of the cell of site `v` are the circumcentres of the tetrahedra incident
//! to `v`, and it has one face per Delaunay edge `(v, w)`, on the bisector of `v` and `w`, whose
//! vertices are the circumcentres of the tetrahedra around the edge, in cyclic order.

use crate::construct;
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

/// Circumcentre of a tetrahedron from the bisectors of its shortest spanning tree: accurate
/// also when corners nearly coincide, singly or in clusters.
///
/// The circumcentre `x` is the intersection of the bisector planes `n_e . (x - o) = n_e . (m_e -
/// o)` (`n_e = q - p`, `m_e` the midpoint) of any three edges `e = (p, q)` that span the four
/// corners. This takes the three edges of the minimum spanning tree (Kruskal over the six
/// edges by squared length, ties by the order `(0,1), (0,2), (0,3), (1,2), (1,3), (2,3)`) and
/// `o` the first end of the shortest edge, and solves the system by Cramer's rule. Its
/// determinant `n_1 . (n_2 x n_3)` is `±6` times the tetrahedron's volume (a spanning tree's
/// edge vectors are a unimodular basis of the corners' differences).
///
/// Why the tree: where corners `p`, `q` nearly coincide, the centre lies on their bisector,
/// oriented by `q - p`. From another base corner that direction is the difference of two long
/// edge vectors, already rounded, and its relative error (and the centre's) can be of order
/// one; `q - p` itself is a single subtraction, exact when `p` and `q` agree to within a factor
/// of two in every coordinate (Sterbenz). The shortest spanning tree takes every short
/// difference that way, also for three or four nearly equal corners or two separate close
/// pairs, where one base corner cannot. Measured once on 100,000 random tetrahedra with one
/// pair one ulp apart: [`circumcenter`] from the first corner gave non-finite centres, this
/// one centres equidistant from the four corners to 2e-14 relative (the test
/// `stable_circumcentre_and_cells_with_given_centres` asserts 1e-12, also for clusters). In
/// `implicit-clip`, sites a few ulps apart on a sphere left 656 open edges in the boundary
/// surface with the plain formula, 18 from the shortest edge alone (decision 0009). In
/// `voronoi-clip`, clusters of sites a few ulps apart gave NaN cells with the plain formula
/// (issue 16). A function of the four points in the given order only; for a flat tetrahedron
/// the result is not finite.
pub fn circumcenter_stable(p: [DVec3; 4]) -> DVec3 {
    circumcenter_filtered(p).0
}

/// [`circumcenter_stable`] with a bound on its error (see [`construct::solve_rows`]).
pub fn circumcenter_filtered(p: [DVec3; 4]) -> (DVec3, f64) {
    let tree = shortest_tree(&p);
    let o = p[tree[0].0];
    let rows = tree.map(|(i, j)| construct::bisector_row(p[i], p[j], o));
    construct::solve_rows(o, rows)
}

/// The circumcentre accurate to rounding for any four points that are not coplanar:
/// [`circumcenter_stable`] where its error bound certifies [`construct::FILTER_REL`] of the
/// tetrahedron's size (its largest distance from the base corner, or the centre's if larger),
/// else the exact centre rounded ([`construct::circumcenter_exact`]). Slivers need the exact
/// path: four sites on a rectangle and a fifth a few ulps from a corner make a tetrahedron
/// whose `f64` centre was 0.07 off the line it must lie on (issue 16). A flat tetrahedron gives
/// [`circumcenter_stable`]'s non-finite result.
pub fn circumcenter_accurate(p: [DVec3; 4]) -> DVec3 {
    circumcenter_certified(p)
        .or_else(|| construct::circumcenter_exact(p))
        .unwrap_or_else(|| circumcenter_stable(p))
}

/// [`circumcenter_stable`] when its error bound certifies [`construct::FILTER_REL`] of the
/// tetrahedron's size (see [`circumcenter_accurate`]), else `None`.
pub fn circumcenter_certified(p: [DVec3; 4]) -> Option<DVec3> {
    let (x, err) = circumcenter_filtered(p);
    let o = p[shortest_tree(&p)[0].0];
    let size = p
        .iter()
        .map(|q| q.distance(o))
        .fold(x.distance(o), f64::max);
    (err <= construct::FILTER_REL * size).then_some(x)
}

/// The three edges of the minimum spanning tree of the four corners (Kruskal by squared
/// length, ties in the order `(0,1), (0,2), (0,3), (1,2), (1,3), (2,3)`), shortest first.
fn shortest_tree(p: &[DVec3; 4]) -> [(usize, usize); 3] {
    const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    let len = EDGES.map(|(i, j)| (p[j] - p[i]).length_squared());
    let mut order = [0usize, 1, 2, 3, 4, 5];
    // stable: ties keep the edge order
    order.sort_by(|&a, &b| len[a].total_cmp(&len[b]));
    let mut comp = [0usize, 1, 2, 3];
    let mut tree = [(0usize, 0usize); 3];
    let mut k = 0;
    for &e in &order {
        let (i, j) = EDGES[e];
        let (ci, cj) = (comp[i], comp[j]);
        if ci == cj {
            continue;
        }
        for c in comp.iter_mut() {
            if *c == cj {
                *c = ci;
            }
        }
        tree[k] = (i, j);
        k += 1;
        if k == 3 {
            break;
        }
    }
    tree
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

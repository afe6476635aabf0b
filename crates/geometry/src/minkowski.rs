//! The Minkowski morph of two convex polyhedra (Kaul & Rossignac 1991/92):
//! `P(s) = (1 - s) hull(A) ⊕ s hull(B)`. For every `s` in `(0, 1)` its combinatorial type is
//! the same, the common refinement of the normal fans of `hull(A)` and `hull(B)`, and each
//! vertex is a pair `(i, j)` moving linearly from `a[i]` to `b[j]`; so one triangulation,
//! computed once, serves every `s` (a glTF mesh with one morph target).
//!
//! Construction ([`MorphBuilder::build`]), with no epsilon deciding any combinatorics:
//! 1. the exact hulls of `A` and of `B` (the triangles [`crate::hull::convex_hull`] gives:
//!    `orient3d` with Simulation of Simplicity, built by `WalkHull` from a spatial order);
//! 2. directly from them (`fan`): their true faces (adjacent triangles merged where exactly
//!    coplanar, the points inside an edge dropped), and the faces of the sum: each face of
//!    `A` plus the vertex, edge or (parallel, co-oriented) face of `B` extreme in its normal
//!    (a climb over `B`'s edges), the same for `B`, and the parallelograms `eA + eB` of the
//!    edge pairs whose Gaussian arcs cross, found across the edges the first faces leave
//!    open; every decision the exact sign of a determinant of three differences of input
//!    points (a filter, then the exact predicate on pair sums below). Where this does not
//!    apply (a hull with a zero-area triangle, from collinear points on it, or a vertex of
//!    the sum with more than 16 edges), the morph is built by steps 3 to 5 instead, with the
//!    hulls' vertices, neighbours and triangle normals:
//! 3. the candidate pairs: a pair `(i, j)` is a vertex of the sum iff the normal cones
//!    `N_A(i)` and `N_B(j)` share an interior direction. A breadth-first walk over the product
//!    of the two hull graphs from the pair of lexicographic maxima (a vertex) tests the pairs
//!    next to surviving ones; a pair is dropped only when a plane *certainly* separates the
//!    two cones (`separated`: an edge vector of one hull with a positive product, beyond a
//!    rigorous floating-point error bound, with every triangle normal of the other), so no
//!    vertex is ever dropped (a doubtful test keeps the pair); for cell-like inputs about as
//!    many pairs survive as the sum has vertices (101 of 729 for 27-point cells);
//! 4. the exact hull of the surviving pair sums `a[i] + b[j]` (`P(1/2)` scaled by 2) by
//!    `WalkHull`, each pair inserted after a neighbour on the product graph, whose faces give
//!    a visible face at once. Its predicates are exact on the *exact* sums, not on their
//!    rounded `f64` values (`SumGeom`: the structure of the pairs, a filter whose error bound
//!    includes the rounding of the sums, then integers), and visibility is strict: a pair on
//!    the current hull (inside a face or an edge, or coincident with a vertex) is never
//!    inserted, so no perturbation is needed and no face is ever degenerate;
//! 5. the hull vertices that lie on an edge of the exact hull (made collinear by a later
//!    point) are found exactly (`WalkHull::is_corner`: fewer than three distinct planes
//!    among their triangles) and dropped, and the hull is built again without them (inputs
//!    without such points skip this).
//!
//! So the pairs of the result are exactly the vertices of `P(s)` (pairs on a face or an edge
//! that are not vertices are *dropped*), every triangle lies in one face and has positive
//! area at `s = 1/2`, faces with more than three vertices are triangulated by diagonals
//! (valid for every `s` in `(0, 1)`, since the faces keep their combinatorial type), and the
//! result is a closed, outward-oriented 2-manifold of genus 0 whose positions at `s = 1/2`
//! are exactly the hull of all pair sums. Exactly parallel faces of `A` and `B` (two boxes,
//! a cube and its translate, a cell with itself) give the sum of the two faces, one face;
//! faces parallel only up to rounding (a cell and its rounded translate) give what the exact
//! sum has there: slivers of the size of the rounding, which move linearly like the rest. The
//! reference of the tests, the hull of the rounded sums, can differ from the result in pairs
//! within rounding of a face.
//!
//! Cost: the hulls of `A` and `B` and work linear in the output (a table of `|A| · |B|`
//! entries); where steps 3 to 5 run, also the walk over the pairs and a hull of the output's
//! size, each point located at once; the example `minkowski_speed` measures it against the
//! reference.

mod fan;

use crate::hull::HullError;
use geom_predicates::surface_clip::Ap;
use geom_predicates::{
    collinear3, lex_ranks, orient3d, orient3d_filtered, orient3d_sos, IntScale, Sign,
};
use glam::DVec3;

/// The morph `P(s) = (1 - s) hull(A) ⊕ s hull(B)` (Minkowski combination; Kaul & Rossignac
/// 1991/92), whose combinatorial type is the same for every s in (0, 1): the common refinement
/// of the two normal fans.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MinkowskiMorph {
    /// Each vertex of P(s): the pair (i, j) of input indices, at position
    /// `(1 - s) a[i] + s b[j]`.
    pub pairs: Vec<[u32; 2]>,
    /// Triangles over `pairs`, counter-clockwise seen from outside, a closed 2-manifold of
    /// genus 0 (faces with more than 3 vertices triangulated).
    pub triangles: Vec<[u32; 3]>,
}

impl MinkowskiMorph {
    /// The vertex positions of `P(s)`: `(1 - s) a[i] + s b[j]` for each pair, `a` and `b` the
    /// inputs of [`minkowski_morph`] (indices outside them give the origin instead of a panic).
    pub fn positions(&self, a: &[DVec3], b: &[DVec3], s: f64) -> Vec<DVec3> {
        self.pairs
            .iter()
            .map(|&[i, j]| {
                let pa = a.get(i as usize).copied().unwrap_or(DVec3::ZERO);
                let pb = b.get(j as usize).copied().unwrap_or(DVec3::ZERO);
                (1.0 - s) * pa + s * pb
            })
            .collect()
    }
}

/// The Minkowski morph of the convex hulls of `a` and `b` (see the module docs). Errors are
/// the hull's ([`HullError`]) for either input without a 3D interior or with coordinates the
/// exact predicates do not accept; never panics.
pub fn minkowski_morph(a: &[DVec3], b: &[DVec3]) -> Result<MinkowskiMorph, HullError> {
    MorphBuilder::default().build(a, b)
}

/// Reusable buffers for repeated morphs (one per worker thread): [`MorphBuilder::build`] is
/// [`minkowski_morph`] without its allocations.
#[derive(Default)]
pub struct MorphBuilder {
    tris: Vec<[u32; 3]>,
    ids: Vec<u32>,
    keys: Vec<(i32, f64, u32)>,
    pa: Local,
    pb: Local,
    sums: Vec<DVec3>,
    sum_pairs: Vec<[u32; 2]>,
    /// Local `(i, j)` of each candidate.
    cand: Vec<[u32; 2]>,
    /// Candidate index of each local pair `i * |B| + j` (`NONE`: untested, `PRUNED`).
    slot: Vec<u32>,
    /// Insertion order (distinct candidate points only) and each candidate's place in it (the
    /// same buffer gives the input hulls' places).
    order: Vec<u32>,
    place: Vec<u32>,
    walk: WalkHull,
    remap: Vec<u32>,
    /// The true faces of the two hulls and the direct construction ([`fan`]).
    fa: fan::Faces,
    fb: fan::Faces,
    asm: fan::Assembler,
    /// What [`MorphBuilder::candidates_len`] reports.
    last_candidates: usize,
}

impl MorphBuilder {
    /// The Minkowski morph of the hulls of `a` and `b` ([`minkowski_morph`]), reusing this
    /// builder's buffers.
    pub fn build(&mut self, a: &[DVec3], b: &[DVec3]) -> Result<MinkowskiMorph, HullError> {
        self.input_hull(a)?;
        let direct = self.fa.fill(a, &self.walk.faces);
        self.input_hull(b)?;
        let direct = direct && self.fb.fill(b, &self.walk.faces);
        let scale = IntScale::new(a.iter().chain(b).copied());
        if direct {
            let g = fan::PairGeom { a, b, scale };
            if let Some(m) = self.asm.build(&g, &self.fa, &self.fb) {
                self.last_candidates = m.pairs.len();
                return Ok(m);
            }
        }
        // the hulls again (the same triangles), for the walk over the pairs
        self.input_hull(a)?;
        self.pa.fill(a, &self.tris);
        self.input_hull(b)?;
        self.pb.fill(b, &self.tris);
        self.candidates(a, b);
        self.last_candidates = self.sums.len();
        let sums = std::mem::take(&mut self.sums);
        let pairs = std::mem::take(&mut self.sum_pairs);
        let g = SumGeom {
            a,
            b,
            pairs: &pairs,
            sums: &sums,
            scale,
        };
        let mut built = self.hull_of_candidates(&g);
        if built.is_ok() && self.drop_non_vertices(&g) {
            built = self.hull_of_candidates(&g);
        }
        self.sums = sums;
        self.sum_pairs = pairs;
        built?;
        Ok(self.assemble())
    }

    /// The hull of one input into `tris`: what [`crate::hull::convex_hull`] computes (the same
    /// errors, the same triangles), by [`WalkHull`] with the distinct points in an order
    /// around their centroid (latitude bands, longitude back and forth), each point hinted
    /// by the one before it.
    fn input_hull(&mut self, points: &[DVec3]) -> Result<(), HullError> {
        crate::hull::check_points(points)?;
        if points.len() > (PRUNED - 1) as usize {
            return Err(HullError::TooFewDistinct { distinct: 0 });
        }
        distinct_points(points, &mut self.ids);
        if self.ids.len() < 4 {
            return Err(HullError::TooFewDistinct {
                distinct: self.ids.len(),
            });
        }
        spatial_order(points, &mut self.ids, &mut self.keys);
        self.place.clear();
        self.place.resize(points.len(), NONE);
        for (k, &q) in self.ids.iter().enumerate() {
            self.place[q as usize] = k as u32;
        }
        let (ids, place) = (&self.ids, &self.place);
        self.walk
            .build(&PointGeom(points), points.len(), ids, |q, out| {
                let k = place[q as usize] as usize;
                out.extend(k.checked_sub(1).map(|k| ids[k]));
            })?;
        self.tris.clear();
        self.tris.extend(self.walk.triangles());
        Ok(())
    }

    /// How many pairs survived the pruning of the last [`MorphBuilder::build`] (the points the
    /// last exact hull was built on); where the direct construction (step 2 of the module
    /// docs) built it, the vertices of its result.
    pub fn candidates_len(&self) -> usize {
        self.last_candidates
    }

    /// The pairs that may be vertices of the sum, their sums and an insertion order: a
    /// breadth-first walk over the product of the two hulls' graphs (steps `(k, j)`, `(i, l)`
    /// and `(k, l)` for neighbours `k` of `i`, `l` of `j`) from the pair of the
    /// lexicographically largest points, a vertex of the sum, expanding only pairs that survive
    /// [`separated`]. It reaches every vertex: along each edge of the sum, the pairs at
    /// consecutive hull points of the two input edges have a common normal direction (that of
    /// the sum's edge), so no certain separation drops them. A candidate follows one of its
    /// neighbours on the sum, which [`WalkHull`] uses as its hint.
    fn candidates(&mut self, a: &[DVec3], b: &[DVec3]) {
        self.sums.clear();
        self.sum_pairs.clear();
        self.cand.clear();
        self.order.clear();
        self.slot.clear();
        self.slot
            .resize(self.pa.verts.len() * self.pb.verts.len(), NONE);
        let root = [self.pa.lex_max(a), self.pb.lex_max(b)];
        self.visit(a, b, root);
        let mut next = 0;
        while next < self.order.len() {
            let [i, j] = self.cand[self.order[next] as usize];
            next += 1;
            let (ra, rb) = (self.pa.range(i as usize), self.pb.range(j as usize));
            for x in ra.clone() {
                let k = self.pa.nbrs[x];
                self.visit(a, b, [k, j]);
                for y in rb.clone() {
                    self.visit(a, b, [k, self.pb.nbrs[y]]);
                }
            }
            for y in rb {
                self.visit(a, b, [i, self.pb.nbrs[y]]);
            }
        }
        self.place.clear();
        self.place.extend(0..self.order.len() as u32);
    }

    /// Tests the local pair `[i, j]` once: a survivor of [`separated`] becomes a candidate.
    fn visit(&mut self, a: &[DVec3], b: &[DVec3], [i, j]: [u32; 2]) {
        let s = i as usize * self.pb.verts.len() + j as usize;
        if self.slot[s] != NONE {
            return;
        }
        let (iu, ju) = (i as usize, j as usize);
        if separated(&self.pa, iu, &self.pb, ju) || separated(&self.pb, ju, &self.pa, iu) {
            self.slot[s] = PRUNED;
            return;
        }
        let c = self.sums.len() as u32;
        self.slot[s] = c;
        let (ia, jb) = (self.pa.verts[iu], self.pb.verts[ju]);
        self.sums.push(a[ia as usize] + b[jb as usize]);
        self.sum_pairs.push([ia, jb]);
        self.cand.push([i, j]);
        self.order.push(c);
    }

    /// The exact hull of the candidate sums, inserted in `order` with their already inserted
    /// product-graph neighbours as hints.
    fn hull_of_candidates(&mut self, g: &SumGeom<'_>) -> Result<(), HullError> {
        let (pa, pb, slot, cand, place) = (&self.pa, &self.pb, &self.slot, &self.cand, &self.place);
        self.walk.build(g, g.sums.len(), &self.order, |q, out| {
            let [i, j] = cand[q as usize];
            let before = |c: &u32| place[*c as usize] < place[q as usize];
            out.extend(product_neighbours(pa, pb, slot, i, j).filter(before));
        })
    }

    /// Removes from `order` the candidates that are not vertices of the exact hull: those
    /// the hull left out (inside or on it) and those it keeps on an edge of the exact hull
    /// (made collinear by a later point, [`WalkHull::is_corner`]); true when there were the
    /// latter, so that the hull is to be built again without them.
    fn drop_non_vertices(&mut self, g: &SumGeom<'_>) -> bool {
        let (walk, place) = (&self.walk, &mut self.place);
        let mut rebuild = false;
        for &c in &self.order {
            if !walk.on_hull(c) {
                place[c as usize] = NONE;
            } else if !walk.is_corner(g, c) {
                place[c as usize] = NONE;
                rebuild = true;
            }
        }
        self.order.retain(|&c| place[c as usize] != NONE);
        for (k, &c) in self.order.iter().enumerate() {
            place[c as usize] = k as u32;
        }
        rebuild
    }

    /// The hull of the sums as a morph over the pairs of its vertices.
    fn assemble(&mut self) -> MinkowskiMorph {
        self.remap.clear();
        self.remap.resize(self.sums.len(), u32::MAX);
        let mut pairs = Vec::new();
        let mut triangles = Vec::new();
        for t in self.walk.triangles() {
            triangles.push(t.map(|k| {
                let r = &mut self.remap[k as usize];
                if *r == u32::MAX {
                    *r = pairs.len() as u32;
                    pairs.push(self.sum_pairs[k as usize]);
                }
                *r
            }));
        }
        MinkowskiMorph { pairs, triangles }
    }
}

/// One input hull, seen from its vertices: for the `k`-th vertex, its edge vectors to its hull
/// neighbours and the normals of its hull triangles (`f64`, with the norms the error bound of
/// [`certainly_positive`] needs), in flat arrays indexed by `start[k]..start[k + 1]`.
#[derive(Default)]
struct Local {
    /// Input index of each hull vertex.
    verts: Vec<u32>,
    /// Local index of each input point (`u32::MAX` when not a hull vertex).
    local: Vec<u32>,
    start: Vec<u32>,
    /// Local index of each neighbour.
    nbrs: Vec<u32>,
    /// `(e, |e|_1)`: edge vectors from the vertex to its neighbours.
    edges: Vec<(DVec3, f64)>,
    /// `(m, |u|_1 |v|_1)` for the normal `m = u × v` of each incident triangle.
    normals: Vec<(DVec3, f64)>,
}

impl Local {
    /// Fills from the hull triangles `tris` of `points`.
    fn fill(&mut self, points: &[DVec3], tris: &[[u32; 3]]) {
        self.local.clear();
        self.local.resize(points.len(), u32::MAX);
        self.verts.clear();
        for &t in tris {
            for v in t {
                if self.local[v as usize] == u32::MAX {
                    self.local[v as usize] = self.verts.len() as u32;
                    self.verts.push(v);
                }
            }
        }
        // counting sort of the triangle corners by vertex: each corner gives one neighbour
        // (the next corner: every undirected edge is directed once from each end) and one
        // normal
        let n = self.verts.len();
        self.start.clear();
        self.start.resize(n + 1, 0);
        for &t in tris {
            for v in t {
                self.start[self.local[v as usize] as usize + 1] += 1;
            }
        }
        for k in 0..n {
            self.start[k + 1] += self.start[k];
        }
        let total = self.start[n] as usize;
        self.edges.clear();
        self.edges.resize(total, (DVec3::ZERO, 0.0));
        self.normals.clear();
        self.normals.resize(total, (DVec3::ZERO, 0.0));
        self.nbrs.clear();
        self.nbrs.resize(total, NONE);
        let mut fill = self.start.clone();
        for &t in tris {
            let [p, q, r] = t.map(|v| points[v as usize]);
            let (u, w) = (q - p, r - p);
            let normal = (u.cross(w), l1(u) * l1(w));
            for c in 0..3 {
                let k = self.local[t[c] as usize] as usize;
                let slot = fill[k] as usize;
                fill[k] += 1;
                let next = t[(c + 1) % 3];
                let e = points[next as usize] - points[t[c] as usize];
                self.edges[slot] = (e, l1(e));
                self.nbrs[slot] = self.local[next as usize];
                self.normals[slot] = normal;
            }
        }
    }

    /// The local index of the lexicographically largest hull vertex (a vertex of the hull).
    fn lex_max(&self, points: &[DVec3]) -> u32 {
        let mut best = 0;
        for (k, &v) in self.verts.iter().enumerate() {
            if geom_predicates::lex_less(points[self.verts[best] as usize], points[v as usize]) {
                best = k;
            }
        }
        best as u32
    }

    fn range(&self, k: usize) -> std::ops::Range<usize> {
        self.start[k] as usize..self.start[k + 1] as usize
    }
}

/// The candidates among the pairs next to the local pair `(i, j)`: `(k, j)` and `(i, l)` for
/// neighbours `k` of `i` and `l` of `j`.
fn product_neighbours<'a>(
    pa: &'a Local,
    pb: &'a Local,
    slot: &'a [u32],
    i: u32,
    j: u32,
) -> impl Iterator<Item = u32> + 'a {
    let nb = pb.verts.len();
    let at = move |k: u32, l: u32| slot[k as usize * nb + l as usize];
    let steps_a = pa.nbrs[pa.range(i as usize)].iter().map(move |&k| at(k, j));
    let steps_b = pb.nbrs[pb.range(j as usize)].iter().map(move |&l| at(i, l));
    steps_a.chain(steps_b).filter(|&c| c != NONE && c != PRUNED)
}

fn l1(v: DVec3) -> f64 {
    v.x.abs() + v.y.abs() + v.z.abs()
}

/// True when some edge vector `e` of `p` at its vertex `i` is certain to have `e · m > 0` for
/// every triangle normal `m` of `q` at its vertex `j`. Then every direction of `N_Q(j)` (the
/// cone of those normals) makes a positive product with `e`, every direction of `N_P(i)` a
/// non-positive one (`e` points into `P` from its vertex), so the cones share no interior
/// direction and the pair is not a vertex of the sum.
fn separated(p: &Local, i: usize, q: &Local, j: usize) -> bool {
    let normals = &q.normals[q.range(j)];
    p.edges[p.range(i)].iter().any(|&(e, en)| {
        normals
            .iter()
            .all(|&(m, mn)| certainly_positive(e.dot(m), en * mn))
    })
}

/// `x = e · (u × v)` computed in `f64` from rounded differences `e`, `u`, `v` of input points
/// is certainly positive for the exact differences when it exceeds its error bound. Each of
/// the six monomials of the triple product carries a relative error below `8 · 2^-53` (three
/// rounded differences, two products, the cross-product difference and the two sums of the
/// dot product), and their absolute values sum to at most `|e|_1 |u|_1 |v|_1 = norms`, so the
/// error is below `1e-15 · norms`; `1e-14` leaves a factor 10. Admissible coordinates
/// ([`geom_predicates::check_coord`]: zero or in `[2^-120, 2^120]`) keep every product far from
/// underflow and overflow. A degenerate (zero-area) triangle has `m ≈ 0` and never passes, so
/// such a doubtful pair is kept.
#[inline(always)]
fn certainly_positive(x: f64, norms: f64) -> bool {
    x > 1e-14 * norms + 1e-300
}

/// The indices of the distinct points of `points` (the smallest index of each) into `ids`.
fn distinct_points(points: &[DVec3], ids: &mut Vec<u32>) {
    ids.clear();
    ids.extend(0..points.len() as u32);
    // `+ 0.0` makes -0 and +0 one key
    let key = |c: u32| points[c as usize].to_array().map(|x| (x + 0.0).to_bits());
    ids.sort_unstable_by_key(|&c| (key(c), c));
    ids.dedup_by(|later, first| points[*later as usize] == points[*first as usize]);
}

/// Sorts `ids` by the direction of their points from the centroid: five bands of latitude,
/// each by longitude, alternately up and down, so that consecutive points are close (`keys`
/// a buffer).
fn spatial_order(points: &[DVec3], ids: &mut [u32], keys: &mut Vec<(i32, f64, u32)>) {
    let c = ids.iter().map(|&k| points[k as usize]).sum::<DVec3>() / ids.len() as f64;
    keys.clear();
    keys.extend(ids.iter().map(|&k| {
        let d = points[k as usize] - c;
        let band = ((d.z / d.length() + 1.0) * 2.5).clamp(0.0, 4.0) as i32;
        let lon = d.y.atan2(d.x);
        (band, if band % 2 == 0 { lon } else { -lon }, k)
    }));
    keys.sort_unstable_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)).then(p.2.cmp(&q.2)));
    for (id, key) in ids.iter_mut().zip(keys.iter()) {
        *id = key.2;
    }
}

/// No face / no point / an untested pair.
const NONE: u32 = u32::MAX;
/// A pair tested and pruned.
const PRUNED: u32 = u32::MAX - 1;

/// A triangle of [`WalkHull`]: `n[k]` is the face across the edge `(v[k], v[k + 1])`.
#[derive(Clone, Copy, Debug)]
struct Face {
    v: [u32; 3],
    n: [u32; 3],
    alive: bool,
}

/// An incremental convex hull with face adjacency, for points inserted in an order where each
/// new point usually has an already inserted hull neighbour (`hints`): a visible face is then
/// found among the faces around a hint, and the visible region is grown over the adjacency,
/// so an insertion costs the size of its visible region instead of a scan of all faces (the
/// scan remains the fallback, so the hint only affects the speed). The decisions are its
/// [`Geom`]'s: [`PointGeom`] (those of [`crate::hull`], whatever the insertion order) or
/// [`SumGeom`] (exact on the exact pair sums, strict visibility).
#[derive(Default)]
struct WalkHull {
    faces: Vec<Face>,
    free: Vec<u32>,
    /// A face incident to each point (possibly dead).
    corner: Vec<u32>,
    /// Per face: `2 * stamp` visible, `2 * stamp + 1` not visible from the current point.
    mark: Vec<u32>,
    stamp: u32,
    visible: Vec<u32>,
    horizon: Vec<[u32; 3]>,
    /// Per point: the new face whose horizon edge starts there.
    start_at: Vec<u32>,
}

/// The predicates [`WalkHull`] decides with, on points named by index.
trait Geom {
    /// Exact sign of `orient3d(t[0], t[1], t[2], d)`.
    fn orient(&self, t: [u32; 3], d: u32) -> Sign;
    /// The sign of [`Geom::orient`] where a floating-point filter certifies it, else `None`.
    fn orient_filtered(&self, t: [u32; 3], d: u32) -> Option<Sign>;
    /// Whether the face `t` is visible from `d` (the hull's decision).
    fn visible(&self, t: [u32; 3], d: u32) -> bool;
    /// Whether the three points are collinear (or two coincide); exact.
    fn collinear(&self, a: u32, b: u32, c: u32) -> bool;
    /// Whether two points differ; exact.
    fn distinct(&self, a: u32, b: u32) -> bool;
}

/// Input points, decided as [`crate::hull`] does: exact `orient3d`, and for an exact zero the
/// symbolic perturbation by lexicographic rank (which depends on the points only, so the hull
/// is that of the perturbed points whatever the insertion order). Points must be distinct.
struct PointGeom<'a>(&'a [DVec3]);

impl PointGeom<'_> {
    fn quad(&self, t: [u32; 3], d: u32) -> [DVec3; 4] {
        let p = |k: u32| self.0[k as usize];
        [p(t[0]), p(t[1]), p(t[2]), p(d)]
    }
}

impl Geom for PointGeom<'_> {
    fn orient(&self, t: [u32; 3], d: u32) -> Sign {
        let q = self.quad(t, d);
        orient3d(q[0], q[1], q[2], q[3])
    }
    fn orient_filtered(&self, t: [u32; 3], d: u32) -> Option<Sign> {
        let q = self.quad(t, d);
        orient3d_filtered(q[0], q[1], q[2], q[3])
    }
    fn visible(&self, t: [u32; 3], d: u32) -> bool {
        let q = self.quad(t, d);
        match orient3d(q[0], q[1], q[2], q[3]) {
            Sign::Zero => orient3d_sos(q, lex_ranks(&q)).is_positive(),
            s => s.is_positive(),
        }
    }
    fn collinear(&self, a: u32, b: u32, c: u32) -> bool {
        let p = |k: u32| self.0[k as usize];
        collinear3(p(a), p(b), p(c))
    }
    fn distinct(&self, a: u32, b: u32) -> bool {
        self.0[a as usize] != self.0[b as usize]
    }
}

/// The pair sums `a[i] + b[j]` of the candidates, decided *exactly* (not on their rounded
/// `f64` values), with strict visibility and no perturbation: a point on the current hull is
/// not inserted (the faces visible from a point outside a convex polytope form a disk, so
/// the horizon stays one cycle), so only vertices of the exact sum become hull vertices,
/// except points on an edge that a later point makes collinear, which
/// [`WalkHull::is_corner`] finds; no face is ever degenerate (a new face `(u, v, q)` with `q`
/// on the line `uv` would need a horizon edge `uv` whose two faces both contain `q`, so that
/// neither is visible). Exact signs come from the structure where it
/// decides them (four sums sharing `i` or `j` are a translate of four input points; the four
/// sums of `{i, k} × {j, l}` are a parallelogram), else from a floating-point filter with a
/// rigorous error bound (including the rounding of the sums), else from integers at
/// one power-of-two scale ([`IntScale`]).
struct SumGeom<'a> {
    a: &'a [DVec3],
    b: &'a [DVec3],
    /// Input indices of each point.
    pairs: &'a [[u32; 2]],
    /// The rounded sums.
    sums: &'a [DVec3],
    scale: IntScale,
}

impl SumGeom<'_> {
    /// The sign the pair structure alone decides exactly.
    fn structural(&self, q: [u32; 4]) -> Option<Sign> {
        let pr = q.map(|k| self.pairs[k as usize]);
        let pa = |k: usize| self.a[pr[k][0] as usize];
        let pb = |k: usize| self.b[pr[k][1] as usize];
        if pr.iter().all(|p| p[0] == pr[0][0]) {
            return Some(orient3d(pb(0), pb(1), pb(2), pb(3)));
        }
        if pr.iter().all(|p| p[1] == pr[0][1]) {
            return Some(orient3d(pa(0), pa(1), pa(2), pa(3)));
        }
        let other = |side: usize| pr.iter().map(|p| p[side]).find(|&x| x != pr[0][side]);
        let (i2, j2) = (other(0)?, other(1)?);
        let is_grid = pr
            .iter()
            .all(|p| (p[0] == pr[0][0] || p[0] == i2) && (p[1] == pr[0][1] || p[1] == j2));
        // four distinct pairs of {i, k} x {j, l}: all four, a parallelogram
        is_grid.then_some(Sign::Zero)
    }

    /// The sum `k` with its rounding bound.
    fn ap(&self, k: u32) -> [Ap; 3] {
        let s = self.sums[k as usize];
        [s.x, s.y, s.z].map(|v| Ap {
            v,
            e: 1.2e-16 * v.abs(),
        })
    }

    /// The sign of the determinant of the exact differences from `q[0]` where the `f64`
    /// evaluation on the rounded sums certifies it. The rounded sums `s` are within
    /// `2^-53 |s|` of the exact ones, so each rounded difference `d` is within
    /// `2^-53 (Δ + 2 S)` of the exact one (`Δ`, `S`: the largest `|d|`, `|s|`), which moves
    /// the determinant by at most `6 · 2^-53 (Δ + 2 S) Δ^2` (three columns, cofactors below
    /// `2 Δ^2`), below `1.4e-15 (Δ + S) Δ^2`; the evaluation itself errs by less than
    /// `5.2e-15 Δ^3` (the bound of [`orient3d_filtered`] with every axis at `Δ`). The bound
    /// used, `1e-14 (Δ + S) Δ^2`, covers both with room; outside the ranges where no product
    /// underflows or overflows, `None`.
    fn filtered(&self, q: [u32; 4]) -> Option<Sign> {
        let p = q.map(|k| self.sums[k as usize]);
        let (d1, d2, d3) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
        let delta = d1.abs().max(d2.abs()).max(d3.abs()).max_element();
        let big = p.iter().map(|x| x.abs().max_element()).fold(0.0, f64::max);
        if !(1e-90..=1e90).contains(&delta) || big > 1e90 {
            return None;
        }
        let det = d1.dot(d2.cross(d3));
        let bound = 1e-14 * (delta + big) * delta * delta;
        if det > bound {
            Some(Sign::Positive)
        } else if det < -bound {
            Some(Sign::Negative)
        } else {
            None
        }
    }

    /// Exact sign of the determinant, over integers at one power-of-two scale (the integer
    /// type is `IntScale`'s, used through inference only).
    fn exact_orient(&self, q: [u32; 4]) -> Sign {
        let e = |k: u32, c: usize| {
            let [i, j] = self.pairs[k as usize];
            self.scale.int(self.a[i as usize][c]) + self.scale.int(self.b[j as usize][c])
        };
        let d = |k: usize, c: usize| e(q[k], c) - e(q[0], c);
        let m =
            |r: usize, s: usize, c0: usize, c1: usize| d(r, c0) * d(s, c1) - d(r, c1) * d(s, c0);
        let det = d(1, 0) * m(2, 3, 1, 2) - d(1, 1) * m(2, 3, 0, 2) + d(1, 2) * m(2, 3, 0, 1);
        let zero = self.scale.int(0.0);
        match det.cmp(&zero) {
            std::cmp::Ordering::Greater => Sign::Positive,
            std::cmp::Ordering::Less => Sign::Negative,
            std::cmp::Ordering::Equal => Sign::Zero,
        }
    }

    /// Whether sums `a` and `b` are equal, exactly.
    fn exact_equal(&self, a: u32, b: u32) -> bool {
        let [ia, ja] = self.pairs[a as usize];
        let [ib, jb] = self.pairs[b as usize];
        let int = |x: f64| self.scale.int(x);
        (0..3).all(|x| {
            let (pa, pb) = (self.a[ia as usize][x], self.b[ja as usize][x]);
            let (qa, qb) = (self.a[ib as usize][x], self.b[jb as usize][x]);
            int(pa) + int(pb) == int(qa) + int(qb)
        })
    }

    /// Whether sums `a`, `b`, `c` are collinear (or two coincide), exactly.
    fn exact_collinear(&self, a: u32, b: u32, c: u32) -> bool {
        let e = |k: u32, x: usize| {
            let [i, j] = self.pairs[k as usize];
            self.scale.int(self.a[i as usize][x]) + self.scale.int(self.b[j as usize][x])
        };
        let d = |k: u32, x: usize| e(k, x) - e(a, x);
        let zero = self.scale.int(0.0);
        (0..3).all(|x| {
            let (y, z) = ((x + 1) % 3, (x + 2) % 3);
            d(b, y) * d(c, z) - d(b, z) * d(c, y) == zero
        })
    }
}

impl Geom for SumGeom<'_> {
    fn orient(&self, t: [u32; 3], d: u32) -> Sign {
        let q = [t[0], t[1], t[2], d];
        self.filtered(q)
            .or_else(|| self.structural(q))
            .unwrap_or_else(|| self.exact_orient(q))
    }
    fn orient_filtered(&self, t: [u32; 3], d: u32) -> Option<Sign> {
        let q = [t[0], t[1], t[2], d];
        self.filtered(q).or_else(|| self.structural(q))
    }
    fn visible(&self, t: [u32; 3], d: u32) -> bool {
        self.orient(t, d).is_positive()
    }
    fn collinear(&self, a: u32, b: u32, c: u32) -> bool {
        let (pa, pb, pc) = (self.ap(a), self.ap(b), self.ap(c));
        let d = |p: &[Ap; 3], x: usize| p[x].minus(pa[x]);
        let certainly_not = (0..3).any(|x| {
            let (y, z) = ((x + 1) % 3, (x + 2) % 3);
            let cross = d(&pb, y).times(d(&pc, z)).minus(d(&pb, z).times(d(&pc, y)));
            cross.sign().is_some()
        });
        !certainly_not && self.exact_collinear(a, b, c)
    }
    fn distinct(&self, a: u32, b: u32) -> bool {
        // equal exact sums round alike; different rounded sums are different points
        self.sums[a as usize] != self.sums[b as usize] || !self.exact_equal(a, b)
    }
}

impl WalkHull {
    /// The hull of the points `0..n` of `g` named in `order`, inserted in that order;
    /// `hints(q, out)` lists points inserted before `q` that are likely its neighbours on the
    /// hull.
    fn build<G: Geom>(
        &mut self,
        g: &G,
        n: usize,
        order: &[u32],
        mut hints: impl FnMut(u32, &mut Vec<u32>),
    ) -> Result<(), HullError> {
        self.faces.clear();
        self.free.clear();
        self.corner.clear();
        self.corner.resize(n, NONE);
        self.start_at.clear();
        self.start_at.resize(n, NONE);
        self.mark.clear();
        self.stamp = 0;
        let first = self.tetrahedron(g, order)?;
        let mut h = Vec::new();
        for &q in order {
            if first.contains(&q) {
                continue;
            }
            h.clear();
            hints(q, &mut h);
            self.insert(g, q, &h);
        }
        Ok(())
    }

    /// The live triangles.
    fn triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.faces.iter().filter(|f| f.alive).map(|f| f.v)
    }

    /// The first exactly non-degenerate tetrahedron of `order`, as four outward faces.
    fn tetrahedron<G: Geom>(&mut self, g: &G, order: &[u32]) -> Result<[u32; 4], HullError> {
        if order.len() < 4 {
            return Err(HullError::TooFewDistinct {
                distinct: order.len(),
            });
        }
        let i0 = order[0];
        let i1 = order[1..]
            .iter()
            .copied()
            .find(|&q| g.distinct(i0, q))
            .ok_or(HullError::TooFewDistinct { distinct: 1 })?;
        let i2 = order
            .iter()
            .copied()
            .find(|&q| !g.collinear(i0, i1, q))
            .ok_or(HullError::Collinear)?;
        let d = order
            .iter()
            .copied()
            .find(|&q| !g.orient([i0, i1, i2], q).is_zero())
            .ok_or(HullError::Coplanar)?;
        let (a, b, c) = if g.orient([i0, i1, i2], d).is_positive() {
            (i0, i2, i1)
        } else {
            (i0, i1, i2)
        };
        for v in [[a, b, c], [a, d, b], [b, d, c], [c, d, a]] {
            self.push(v, [NONE; 3]);
        }
        // link the four faces by their shared edges
        for f in 0..4 {
            for k in 0..3 {
                let (u, v) = (self.faces[f].v[k], self.faces[f].v[(k + 1) % 3]);
                self.faces[f].n[k] = (0..4)
                    .find(|&g| g != f && edge_index(&self.faces[g].v, v, u).is_some())
                    .map_or(NONE, |g| g as u32);
            }
        }
        Ok([i0, i1, i2, d])
    }

    /// Adds a live face (reusing a dead slot) and returns its index.
    fn push(&mut self, v: [u32; 3], n: [u32; 3]) -> u32 {
        let face = Face { v, n, alive: true };
        let f = match self.free.pop() {
            Some(f) => {
                self.faces[f as usize] = face;
                f
            }
            None => {
                self.faces.push(face);
                self.mark.push(0);
                self.faces.len() as u32 - 1
            }
        };
        for x in v {
            self.corner[x as usize] = f;
        }
        f
    }

    /// Whether face `f` is visible from point `q`, memoised for the current insertion.
    fn sees<G: Geom>(&mut self, g: &G, f: u32, q: u32) -> bool {
        let m = self.mark[f as usize];
        if m == 2 * self.stamp {
            return true;
        }
        if m == 2 * self.stamp + 1 {
            return false;
        }
        let s = g.visible(self.faces[f as usize].v, q);
        self.mark[f as usize] = 2 * self.stamp + u32::from(!s);
        s
    }

    /// Inserts `q` (nothing when it is inside the current hull).
    fn insert<G: Geom>(&mut self, g: &G, q: u32, hints: &[u32]) {
        self.stamp += 1;
        if self.stamp >= u32::MAX / 2 - 1 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 1;
        }
        let Some(f0) = self.visible_face(g, q, hints) else {
            return;
        };
        self.grow_visible(g, q, f0);
        self.cone(q);
    }

    /// A face visible from `q`: around a hint first, then by a scan of all faces.
    fn visible_face<G: Geom>(&mut self, g: &G, q: u32, hints: &[u32]) -> Option<u32> {
        for &h in hints {
            if let Some(f) = self.visible_around(g, q, h) {
                return Some(f);
            }
        }
        (0..self.faces.len() as u32).find(|&f| self.faces[f as usize].alive && self.sees(g, f, q))
    }

    /// A face around point `h` visible from `q`, if `h` is still a hull vertex.
    fn visible_around<G: Geom>(&mut self, g: &G, q: u32, h: u32) -> Option<u32> {
        let start = *self.corner.get(h as usize)?;
        if start == NONE || !self.faces[start as usize].alive {
            return None;
        }
        let mut f = start;
        for _ in 0..self.faces.len() {
            if self.sees(g, f, q) {
                return Some(f);
            }
            let face = self.faces[f as usize];
            let k = edge_index(&face.v, h, NONE)?;
            // the edge (v[k + 2], h) leads to the next face around h
            f = face.n[(k + 2) % 3];
            if f == start || f == NONE {
                return None;
            }
        }
        None
    }

    /// Whether point `v` is a vertex of the current hull.
    fn on_hull(&self, v: u32) -> bool {
        let f = self.corner.get(v as usize).copied().unwrap_or(NONE);
        f != NONE && self.faces[f as usize].alive
    }

    /// Whether point `v` is a vertex of the exact (unperturbed) hull: its non-degenerate
    /// triangles lie in at least three distinct planes (one for a point inside a face, two on
    /// an edge; every face through a vertex has a triangle at it). Exact `orient3d`, tried
    /// first with its floating-point filter alone (which can only undercount the planes).
    fn is_corner<G: Geom>(&self, g: &G, v: u32) -> bool {
        self.planes_at(g, v, false) >= 3 || self.planes_at(g, v, true) >= 3
    }

    /// The number of distinct planes (up to 3) of the non-degenerate triangles at `v`; with
    /// `exact` false, planes the filter cannot tell apart count as one.
    fn planes_at<G: Geom>(&self, g: &G, v: u32, exact: bool) -> usize {
        let Some(&start) = self.corner.get(v as usize) else {
            return 0;
        };
        if start == NONE || !self.faces[start as usize].alive {
            return 0;
        }
        let mut planes = [[NONE; 3]; 2];
        let mut count = 0;
        let mut f = start;
        for _ in 0..self.faces.len() {
            let face = self.faces[f as usize];
            let new = planes[..count]
                .iter()
                .all(|&q| !coplanar(g, q, face.v, exact));
            if new && !g.collinear(face.v[0], face.v[1], face.v[2]) {
                if count == 2 {
                    return 3;
                }
                planes[count] = face.v;
                count += 1;
            }
            let Some(k) = edge_index(&face.v, v, NONE) else {
                break;
            };
            f = face.n[(k + 2) % 3];
            if f == start || f == NONE {
                break;
            }
        }
        count
    }

    /// The faces visible from `q` (connected, containing `f0`) into `visible`, and the
    /// horizon edges `(u, v, outside face)` into `horizon`.
    fn grow_visible<G: Geom>(&mut self, g: &G, q: u32, f0: u32) {
        self.visible.clear();
        self.horizon.clear();
        self.visible.push(f0);
        let mut next = 0;
        while next < self.visible.len() {
            let f = self.visible[next];
            next += 1;
            let face = self.faces[f as usize];
            for k in 0..3 {
                let nb = face.n[k];
                if nb == NONE {
                    continue;
                }
                let seen_before = self.mark[nb as usize] == 2 * self.stamp;
                if self.sees(g, nb, q) {
                    if !seen_before {
                        self.visible.push(nb);
                    }
                } else {
                    self.horizon.push([face.v[k], face.v[(k + 1) % 3], nb]);
                }
            }
        }
    }

    /// Replaces the visible faces by the cone from `q` over the horizon.
    fn cone(&mut self, q: u32) {
        for &f in &self.visible {
            self.faces[f as usize].alive = false;
        }
        // the dead slots are reused only after the new faces are linked
        let dead = self.visible.len();
        let horizon = std::mem::take(&mut self.horizon);
        for &[u, v, g] in &horizon {
            let f = self.push([u, v, q], [g, NONE, NONE]);
            self.start_at[u as usize] = f;
            if let Some(k) = edge_index(&self.faces[g as usize].v, v, u) {
                self.faces[g as usize].n[k] = f;
            }
        }
        for &[u, v, _] in &horizon {
            let (f, g) = (self.start_at[u as usize], self.start_at[v as usize]);
            // the horizon is a simple cycle, so `g` exists; the test only keeps a broken
            // invariant from panicking
            if g != NONE {
                self.faces[f as usize].n[1] = g;
                self.faces[g as usize].n[2] = f;
            }
        }
        self.horizon = horizon;
        self.free.extend(self.visible.drain(..dead));
    }
}

/// Whether the triangle `t` lies in the plane of the (non-degenerate) triangle `q`: exactly,
/// or with `exact` false, unless the filter certifies a point off it.
fn coplanar<G: Geom>(g: &G, q: [u32; 3], t: [u32; 3], exact: bool) -> bool {
    t.iter().all(|&x| {
        q.contains(&x)
            || if exact {
                g.orient(q, x).is_zero()
            } else {
                g.orient_filtered(q, x).is_none_or(Sign::is_zero)
            }
    })
}

/// The `k` with `(v[k], v[k + 1]) = (a, b)`; with `b = NONE`, the `k` with `v[k] = a`.
#[inline]
fn edge_index(v: &[u32; 3], a: u32, b: u32) -> Option<usize> {
    (0..3).find(|&k| v[k] == a && (b == NONE || v[(k + 1) % 3] == b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hull::convex_hull;
    use crate::rng::SplitMix64;
    use proptest::prelude::*;
    use std::collections::{HashMap, HashSet};

    /// `n` points near a sphere of radius about 1 around `centre`: a cell-like polytope.
    fn cell(rng: &mut SplitMix64, n: usize, centre: DVec3) -> Vec<DVec3> {
        (0..n)
            .map(|_| centre + rng.direction() * rng.range(0.8, 1.2))
            .collect()
    }

    fn cube(lo: DVec3, size: DVec3) -> Vec<DVec3> {
        (0..8)
            .map(|k| {
                let c = DVec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64);
                lo + c * size
            })
            .collect()
    }

    /// Every directed edge once and its reverse once, Euler characteristic 2, every pair used.
    fn check_manifold(m: &MinkowskiMorph) {
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (u, v) = (t[k], t[(k + 1) % 3]);
                assert_ne!(u, v, "repeated vertex in {t:?}");
                *edges.entry((u, v)).or_default() += 1;
            }
        }
        for (&(u, v), &c) in &edges {
            assert_eq!(c, 1, "directed edge {u}->{v} used {c} times");
            assert_eq!(edges.get(&(v, u)), Some(&1), "edge {u}-{v} not closed");
        }
        let used: HashSet<u32> = m.triangles.iter().flatten().copied().collect();
        assert_eq!(used.len(), m.pairs.len(), "unused pairs");
        let (v, e, f) = (
            m.pairs.len() as i64,
            edges.len() as i64 / 2,
            m.triangles.len() as i64,
        );
        assert_eq!(v - e + f, 2, "Euler characteristic");
    }

    fn volume(points: &[DVec3], triangles: &[[u32; 3]]) -> f64 {
        let o = points.iter().copied().sum::<DVec3>() / points.len() as f64;
        crate::mesh_moments(points, triangles, o).volume
    }

    /// Whether `q` lies on the boundary of the closed convex mesh `(points, triangles)`, up
    /// to `1e-12` of its size: the largest signed distance to the triangles' planes is zero.
    /// (The reference is the hull of the *rounded* sums, the morph that of the exact sums, so
    /// a pair within rounding of a face can be a vertex of one and not of the other.)
    fn near_boundary(points: &[DVec3], triangles: &[[u32; 3]], q: DVec3) -> bool {
        let size = points
            .iter()
            .map(|p| p.abs().max_element())
            .fold(1e-300, f64::max);
        let mut far = f64::NEG_INFINITY;
        for t in triangles {
            let [a, b, c] = t.map(|k| points[k as usize]);
            let n = (b - a).cross(c - a);
            if n.length() > 1e-12 * size * size {
                far = far.max(n.normalize().dot(q - a));
            }
        }
        far.abs() <= 1e-12 * size
    }

    /// Every pair point `(1 - s) a[i] + s b[j]` inside or on `P(s)`, up to rounding of the
    /// positions (`tol` relative to the size).
    fn check_contains(m: &MinkowskiMorph, a: &[DVec3], b: &[DVec3], s: f64, tol: f64) {
        let pos = m.positions(a, b, s);
        let size = pos
            .iter()
            .map(|p| p.abs().max_element())
            .fold(1e-300, f64::max);
        for t in &m.triangles {
            let [p, q, r] = t.map(|k| pos[k as usize]);
            let n = (q - p).cross(r - p);
            for &x in a {
                for &y in b {
                    let z = (1.0 - s) * x + s * y;
                    let d = n.dot(z - p);
                    assert!(
                        d <= tol * size * size * size,
                        "pair point outside P({s}): {d}"
                    );
                }
            }
        }
    }

    /// The morph against the reference (the exact hull of all pair sums), and its other
    /// properties; `tol` as in [`check_contains`].
    fn check(a: &[DVec3], b: &[DVec3], tol: f64) -> MinkowskiMorph {
        let m = minkowski_morph(a, b).expect("morph");
        check_manifold(&m);
        let sums: Vec<DVec3> = a
            .iter()
            .flat_map(|&x| b.iter().map(move |&y| x + y))
            .collect();
        let r = convex_hull(&sums).expect("reference");
        let pair = |k: u32| [k / b.len() as u32, k % b.len() as u32];
        let sum = |[i, j]: [u32; 2]| a[i as usize] + b[j as usize];
        let ours: HashSet<[u32; 2]> = m.pairs.iter().copied().collect();
        let theirs: HashSet<[u32; 2]> = r.vertices.iter().map(|&k| pair(k)).collect();
        let our_sums: Vec<DVec3> = m.pairs.iter().map(|&p| sum(p)).collect();
        for &p in ours.difference(&theirs) {
            assert!(
                near_boundary(&sums, &r.triangles, sum(p)),
                "extra pair {p:?}"
            );
        }
        for &p in theirs.difference(&ours) {
            assert!(
                near_boundary(&our_sums, &m.triangles, sum(p)),
                "missing pair {p:?}"
            );
        }
        let (v, w) = (volume(&our_sums, &m.triangles), volume(&sums, &r.triangles));
        assert!(v > 0.0, "orientation");
        assert!((v - w).abs() <= 1e-12 * w, "volume {v} vs {w}");
        for s in [0.25, 0.5, 0.75] {
            check_contains(&m, a, b, s, tol);
        }
        check_ends(&m, a, b);
        m
    }

    /// At `s = 0` each position is a point on hull(A) (a vertex of it, or on its boundary),
    /// at `s = 1` on hull(B).
    fn check_ends(m: &MinkowskiMorph, a: &[DVec3], b: &[DVec3]) {
        for (pts, side) in [(a, 0), (b, 1)] {
            let h = convex_hull(pts).expect("input hull");
            for p in &m.pairs {
                let k = p[side];
                let q = pts[k as usize];
                let vertex =
                    h.vertices.contains(&k) || h.vertices.iter().any(|&v| pts[v as usize] == q);
                assert!(
                    vertex || near_boundary(pts, &h.triangles, q),
                    "pair {p:?} not on hull"
                );
            }
        }
    }

    #[test]
    fn random_cells_match_the_reference() {
        let mut rng = SplitMix64::new(3);
        for _ in 0..20 {
            let a = cell(&mut rng, 27, DVec3::ZERO);
            let b = cell(&mut rng, 27, DVec3::new(0.3, -0.2, 0.1));
            check(&a, &b, 1e-12);
        }
    }

    /// A Voronoi cell: the cell of the origin among 40 random sites, as the polar dual of the
    /// hull of the inverted sites `2 x / |x|^2` (one vertex `n / h` per hull triangle
    /// `n · x = h`): faces with many rounded, nearly coplanar vertices, as the clippers give.
    fn voronoi_cell(rng: &mut SplitMix64, centre: DVec3) -> Vec<DVec3> {
        loop {
            let q: Vec<DVec3> = (0..40)
                .map(|_| {
                    let x = rng.direction() * rng.range(0.6, 2.5);
                    2.0 * x / x.length_squared()
                })
                .collect();
            let Ok(h) = convex_hull(&q) else { continue };
            let cell: Vec<DVec3> = h
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|k| q[k as usize]);
                    let n = (b - a).cross(c - a);
                    centre + n / n.dot(a)
                })
                .collect();
            if cell
                .iter()
                .all(|v| v.is_finite() && (*v - centre).length() < 10.0)
            {
                return cell;
            }
        }
    }

    #[test]
    fn voronoi_cells_match_the_reference() {
        let mut rng = SplitMix64::new(11);
        for _ in 0..10 {
            let a = voronoi_cell(&mut rng, DVec3::ZERO);
            let b = voronoi_cell(&mut rng, DVec3::new(0.5, 0.25, -0.5));
            check(&a, &b, 1e-12);
            check(&a, &a, 1e-12);
        }
    }

    #[test]
    fn two_axis_aligned_boxes() {
        let a = cube(DVec3::ZERO, DVec3::ONE);
        let b = cube(DVec3::new(3.0, -1.0, 0.5), DVec3::new(2.0, 1.0, 0.25));
        let m = check(&a, &b, 0.0);
        // the sum of two boxes is a box: its 8 corners, pairs of equal corners
        let corners: HashSet<[u32; 2]> = (0..8).map(|k| [k, k]).collect();
        let ours: HashSet<[u32; 2]> = m.pairs.iter().copied().collect();
        assert!(corners.is_subset(&ours), "{ours:?}");
        let v = volume(&m.positions(&a, &b, 0.5), &m.triangles);
        assert!((v - 1.5 * 1.0 * 0.625).abs() < 1e-12, "{v}");
    }

    #[test]
    fn the_same_cell_twice() {
        let mut rng = SplitMix64::new(5);
        let a = cell(&mut rng, 27, DVec3::ZERO);
        let m = check(&a, &a, 1e-12);
        // P(s) is the cell itself for every s: each true vertex i as the pair (i, i)
        let h = convex_hull(&a).expect("hull");
        let ours: HashSet<[u32; 2]> = m.pairs.iter().copied().collect();
        for &i in &h.vertices {
            assert!(ours.contains(&[i, i]), "vertex {i} missing");
        }
        // and nothing else: the decisions are on the exact sums, where `a[i] + a[j]` is never
        // a vertex of `2A` (its rounded value may lie outside)
        assert!(m.pairs.iter().all(|p| p[0] == p[1]), "{:?}", m.pairs);
        let v = volume(&m.positions(&a, &a, 0.5), &m.triangles);
        let w = volume(&a, &h.triangles);
        assert!((v - w).abs() < 1e-12 * w);
    }

    #[test]
    fn a_voronoi_cell_and_its_rounded_translate() {
        // b = a + t rounded: faces parallel up to rounding, the rigid motion of a cell
        let mut rng = SplitMix64::new(13);
        for _ in 0..5 {
            let a = voronoi_cell(&mut rng, DVec3::ZERO);
            let t = rng.in_box(DVec3::splat(-3.0), DVec3::splat(3.0));
            let b: Vec<DVec3> = a.iter().map(|&p| p + t).collect();
            check(&a, &b, 1e-12);
        }
    }

    #[test]
    fn a_cube_and_the_same_cube_translated() {
        let a = cube(DVec3::ZERO, DVec3::ONE);
        let b = cube(DVec3::new(0.5, 0.25, -2.0), DVec3::ONE);
        check(&a, &b, 0.0);
        check(&b, &a, 0.0);
    }

    #[test]
    fn coplanar_duplicate_and_inside_points() {
        // the 27 points of a 3x3x3 grid (face centres, edge midpoints, the centre), doubled
        let mut grid: Vec<DVec3> = (0..27)
            .map(|k| DVec3::new((k % 3) as f64, ((k / 3) % 3) as f64, (k / 9) as f64) * 0.5)
            .collect();
        grid.extend_from_slice(&grid.clone());
        let oct = vec![
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
            DVec3::ZERO,
            DVec3::new(0.5, 0.0, 0.0),
        ];
        check(&grid, &oct, 0.0);
        check(&oct, &grid, 0.0);
        check(&grid, &grid, 0.0);
        let mut rng = SplitMix64::new(9);
        let c = cell(&mut rng, 20, DVec3::ZERO);
        check(&grid, &c, 1e-12);
    }

    #[test]
    fn inputs_without_interior_are_the_hull_errors() {
        let a = cube(DVec3::ZERO, DVec3::ONE);
        let flat: Vec<DVec3> = (0..9)
            .map(|i| DVec3::new((i % 3) as f64, (i / 3) as f64, 0.0))
            .collect();
        assert_eq!(minkowski_morph(&a, &flat), Err(HullError::Coplanar));
        assert_eq!(minkowski_morph(&flat, &a), Err(HullError::Coplanar));
        let line: Vec<DVec3> = (0..5).map(|i| DVec3::splat(i as f64)).collect();
        assert_eq!(minkowski_morph(&line, &a), Err(HullError::Collinear));
        assert_eq!(
            minkowski_morph(&a, &[DVec3::ZERO; 3]),
            Err(HullError::TooFewDistinct { distinct: 1 })
        );
        assert!(minkowski_morph(&[], &a).is_err());
        let mut bad = a.clone();
        bad[2].y = f64::NAN;
        assert!(matches!(
            minkowski_morph(&a, &bad),
            Err(HullError::InvalidPoint {
                index: 2,
                axis: 1,
                ..
            })
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_convex_sets(
            seed in any::<u64>(), na in 4usize..40, nb in 4usize..40, off in -2.0f64..2.0
        ) {
            let mut rng = SplitMix64::new(seed);
            let a = cell(&mut rng, na, DVec3::ZERO);
            let b = cell(&mut rng, nb, DVec3::new(off, 0.5 * off, 0.0));
            check(&a, &b, 1e-12);
        }

        #[test]
        fn lattice_sets(
            a in prop::collection::vec((0i32..3, 0i32..3, 0i32..3), 4..30),
            b in prop::collection::vec((0i32..3, 0i32..3, 0i32..3), 4..30)
        ) {
            // half-integer lattice points: coplanar, collinear, duplicate, parallel everything
            let to = |v: Vec<(i32, i32, i32)>| -> Vec<DVec3> {
                let p = |(x, y, z): (i32, i32, i32)| DVec3::new(x as f64, y as f64, z as f64);
                v.into_iter().map(|c| p(c) * 0.5).collect()
            };
            let (a, b) = (to(a), to(b));
            match (convex_hull(&a), convex_hull(&b)) {
                (Ok(_), Ok(_)) => { check(&a, &b, 0.0); }
                (Err(e), _) | (Ok(_), Err(e)) => {
                    prop_assert_eq!(minkowski_morph(&a, &b).err(), Some(e))
                }
            }
        }
    }
}

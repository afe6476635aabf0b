//! The faces of `A ⊕ B` assembled from the true faces of the two input hulls, without a hull
//! of the pair sums: (i) each face `f` of `A` plus the vertex, edge or face of `B` extreme in
//! its outward normal, (ii) the same for the faces of `B` (where that support is a face of
//! `A`, the parallel, co-oriented pair was already added by (i)), (iii) the parallelograms
//! `eA + eB` of the edges whose Gaussian arcs cross, found across the edges that (i) and (ii)
//! leave open: the face across an open edge `eA + s` (a translate of an edge of `A` by a
//! vertex `s` of `B`) is the parallelogram `eA + (s, l)` for the one edge `(s, l)` of `B`
//! whose local test holds, and symmetrically. Every decision is the sign of a determinant of
//! three differences of input points, one from each term of four pair sums ([`PairGeom`],
//! exact). Any input this does not handle (a degenerate hull triangle, an inconsistency)
//! returns `None`, and the caller builds the morph the other way.

use super::{l1, Face, Geom, MinkowskiMorph, SumGeom, NONE};
use geom_predicates::{collinear3, orient3d, IntScale, Sign};
use glam::DVec3;

/// The exact sign of `det(P1 - P0, P2 - P0, P3 - P0)` for pair sums `Pk = a[i] + b[j]`.
pub(super) struct PairGeom<'a> {
    pub(super) a: &'a [DVec3],
    pub(super) b: &'a [DVec3],
    pub(super) scale: IntScale,
}

impl PairGeom<'_> {
    /// The side of the sum vertex `r` of the plane through `base` spanned by the edge `e1`
    /// of A and the edge `e2` of B (`base[0] = (p, s)`, and `r` shares `p` or `s` with it):
    /// the filtered sign of `det(e1, e2, r - base[0])`, else [`PairGeom::orient`].
    fn edge_pair_side(&self, base: [[u32; 2]; 3], (e1, e2): (DVec3, DVec3), r: [u32; 2]) -> Sign {
        let [p, s] = base[0];
        let w = if r[0] == p {
            self.b[r[1] as usize] - self.b[s as usize]
        } else {
            self.a[r[0] as usize] - self.a[p as usize]
        };
        filtered(e1.cross(e2).dot(w), l1(e1) * l1(e2) * l1(w))
            .unwrap_or_else(|| self.orient([base[0], base[1], base[2], r]))
    }

    /// Where each `Pk - P0` is a difference of two points of one input (the other terms
    /// equal, as in every call here), first the filter of [`super::certainly_positive`] on
    /// the determinant of those rounded differences; else (or where it cannot tell) the
    /// exact predicate on the sums ([`SumGeom`]).
    fn orient(&self, q: [[u32; 2]; 4]) -> Sign {
        let [i0, j0] = q[0];
        let diff = |[i, j]: [u32; 2]| {
            if i == i0 {
                Some(self.b[j as usize] - self.b[j0 as usize])
            } else if j == j0 {
                Some(self.a[i as usize] - self.a[i0 as usize])
            } else {
                None
            }
        };
        if let (Some(d1), Some(d2), Some(d3)) = (diff(q[1]), diff(q[2]), diff(q[3])) {
            if let Some(s) = filtered(d1.dot(d2.cross(d3)), l1(d1) * l1(d2) * l1(d3)) {
                return s;
            }
        }
        let sums = q.map(|[i, j]| self.a[i as usize] + self.b[j as usize]);
        let g = SumGeom {
            a: self.a,
            b: self.b,
            pairs: &q,
            sums: &sums,
            scale: self.scale,
        };
        g.orient([0, 1, 2], 3)
    }
}

/// The true faces of one input hull: its hull triangles merged where coplanar, their
/// boundaries without the points inside an edge, as corner cycles counter-clockwise from
/// outside; the directed edges between consecutive corners, sorted by their ends.
#[derive(Default)]
pub(super) struct Faces {
    /// Corners (input indices) of face `f`: `corners[fstart[f]..fstart[f + 1]]`.
    fstart: Vec<u32>,
    corners: Vec<u32>,
    /// Directed edges `u -> v` (local ids; `u` at position `m` of face `f`, `v` next, `far`
    /// the input index of the corner after `v`), grouped by `u`: `vstart[u]..vstart[u + 1]`
    /// those from `u`.
    edges: Vec<Edge>,
    vstart: Vec<u32>,
    /// Input index of each local vertex (a corner), and the local id of each input point.
    verts: Vec<u32>,
    local: Vec<u32>,
    // scratch
    index: Vec<u32>,
    root: Vec<u32>,
    done: Vec<bool>,
    cycle: Vec<u32>,
}

#[derive(Clone, Copy, Default)]
struct Edge {
    v: u32,
    f: u32,
    m: u32,
    far: u32,
}

impl Faces {
    /// From the live triangles of `walk` over `points`; false where a triangle is degenerate
    /// or the boundaries are not simple cycles.
    pub(super) fn fill(&mut self, points: &[DVec3], faces: &[Face]) -> bool {
        if !self.group_coplanar(points, faces) || !self.boundary_cycles(points, faces) {
            return false;
        }
        self.index_edges(points.len());
        // (an edge without its reverse, from a broken invariant, makes `far` fail later)
        true
    }

    /// Groups the live triangles of `faces` into coplanar, edge-connected groups (union-find
    /// over `root`); afterwards `index[k]` is triangle `k`'s group (NONE for a dead one).
    /// False for a degenerate triangle or a broken adjacency.
    fn group_coplanar(&mut self, points: &[DVec3], faces: &[Face]) -> bool {
        let p = |k: u32| points[k as usize];
        // compact ids of the live triangles
        self.index.clear();
        let mut live = 0u32;
        for f in faces {
            self.index.push(if f.alive { live } else { NONE });
            live += u32::from(f.alive);
        }
        self.root.clear();
        self.root.extend(0..live);
        for (fi, f) in faces.iter().enumerate() {
            if !f.alive {
                continue;
            }
            if collinear3(p(f.v[0]), p(f.v[1]), p(f.v[2])) {
                return false;
            }
            for k in 0..3 {
                let g = f.n[k];
                if g == NONE || (g as usize) < fi || !faces[g as usize].alive {
                    continue;
                }
                let gv = faces[g as usize].v;
                let (u, v) = (f.v[k], f.v[(k + 1) % 3]);
                let Some(far) = gv.iter().copied().find(|&x| x != u && x != v) else {
                    return false;
                };
                if orient3d(p(f.v[0]), p(f.v[1]), p(f.v[2]), p(far)).is_zero() {
                    let (r1, r2) = (
                        find(&mut self.root, self.index[fi]),
                        find(&mut self.root, self.index[g as usize]),
                    );
                    self.root[r1.max(r2) as usize] = r1.min(r2);
                }
            }
        }
        // the group of each triangle (by its index among all faces, dead ones NONE)
        for k in 0..faces.len() {
            if self.index[k] != NONE {
                self.index[k] = find(&mut self.root, self.index[k]);
            }
        }
        true
    }

    /// Each group's boundary cycle, walked from its first boundary edge (from the edge
    /// (u, v) of triangle t, the next one starts at v, found by turning around v inside the
    /// group), its collinear corners dropped: the polygons `corners[fstart[f]..fstart[f + 1]]`.
    /// False where a boundary is not a simple cycle or a polygon has fewer than 3 corners.
    fn boundary_cycles(&mut self, points: &[DVec3], faces: &[Face]) -> bool {
        let p = |k: u32| points[k as usize];
        let live = self.root.len();
        let grp = &self.index;
        self.done.clear();
        self.done.resize(live, false);
        self.fstart.clear();
        self.corners.clear();
        self.fstart.push(0);
        for (fi, f) in faces.iter().enumerate() {
            if !f.alive {
                continue;
            }
            let r = grp[fi];
            if self.done[r as usize] {
                continue;
            }
            let Some(k0) = (0..3).find(|&k| {
                let g = f.n[k];
                g != NONE && faces[g as usize].alive && grp[g as usize] != r
            }) else {
                continue;
            };
            self.done[r as usize] = true;
            self.cycle.clear();
            let (mut t, mut k) = (fi as u32, k0);
            loop {
                let face = &faces[t as usize];
                self.cycle.push(face.v[k]);
                if self.cycle.len() > faces.len() {
                    return false;
                }
                let v = face.v[(k + 1) % 3];
                // the edge from v in t, then across interior edges around v
                let (mut tt, mut kk) = (t, (k + 1) % 3);
                let mut turns = 0;
                loop {
                    let g = faces[tt as usize].n[kk];
                    if g == NONE || !faces[g as usize].alive {
                        return false;
                    }
                    if grp[g as usize] != r {
                        break;
                    }
                    // across (v, w) into g, whose edge from v is the one after (w, v)
                    let gv = faces[g as usize].v;
                    let Some(j) = (0..3).find(|&j| gv[j] == v) else {
                        return false;
                    };
                    tt = g;
                    kk = j;
                    turns += 1;
                    if turns > faces.len() {
                        return false;
                    }
                }
                t = tt;
                k = kk;
                if t == fi as u32 && k == k0 {
                    break;
                }
            }
            let n = self.cycle.len();
            let before = self.corners.len();
            for k in 0..n {
                let (u, v, w) = (
                    self.cycle[(k + n - 1) % n],
                    self.cycle[k],
                    self.cycle[(k + 1) % n],
                );
                if !collinear3(p(u), p(v), p(w)) {
                    self.corners.push(v);
                }
            }
            if self.corners.len() - before < 3 {
                return false;
            }
            self.fstart.push(self.corners.len() as u32);
        }
        true
    }

    /// Local ids of the polygons' corners (`local`, `verts`) and their directed edges,
    /// grouped by their first end (`vstart`, `edges`); `n_points`: the points' count.
    fn index_edges(&mut self, n_points: usize) {
        self.local.clear();
        self.local.resize(n_points, NONE);
        self.verts.clear();
        for &c in &self.corners {
            if self.local[c as usize] == NONE {
                self.local[c as usize] = self.verts.len() as u32;
                self.verts.push(c);
            }
        }
        self.vstart.clear();
        self.vstart.resize(self.verts.len() + 1, 0);
        for &c in &self.corners {
            self.vstart[self.local[c as usize] as usize + 1] += 1;
        }
        for k in 0..self.verts.len() {
            self.vstart[k + 1] += self.vstart[k];
        }
        self.edges.clear();
        self.edges.resize(self.corners.len(), Edge::default());
        self.cycle.clear();
        self.cycle.extend_from_slice(&self.vstart);
        for f in 0..self.fstart.len() - 1 {
            let cs = &self.corners[self.fstart[f] as usize..self.fstart[f + 1] as usize];
            let n = cs.len();
            for m in 0..n {
                let u = self.local[cs[m] as usize];
                let slot = &mut self.cycle[u as usize];
                self.edges[*slot as usize] = Edge {
                    v: self.local[cs[(m + 1) % n] as usize],
                    f: f as u32,
                    m: m as u32,
                    far: cs[(m + 2) % n],
                };
                *slot += 1;
            }
        }
    }

    fn faces(&self) -> usize {
        self.fstart.len() - 1
    }

    fn corners(&self, f: usize) -> &[u32] {
        &self.corners[self.fstart[f] as usize..self.fstart[f + 1] as usize]
    }

    /// The directed edges from local vertex `u`.
    fn out(&self, u: u32) -> &[Edge] {
        &self.edges[self.vstart[u as usize] as usize..self.vstart[u as usize + 1] as usize]
    }

    /// The directed edge `u -> v` (local ids): its face and position.
    fn edge(&self, u: u32, v: u32) -> Option<(u32, u32)> {
        self.out(u).iter().find(|e| e.v == v).map(|e| (e.f, e.m))
    }

    /// The input index of the corner of the face left of `u -> v` (local ids) after `v`: off
    /// the line `uv`, below the other face at that edge.
    fn far(&self, u: u32, v: u32) -> Option<u32> {
        self.out(u).iter().find(|e| e.v == v).map(|e| e.far)
    }

    /// The local vertex `cur` maximising the linear function whose comparisons `cmp(k, l)`
    /// (the sign of `f(k) - f(l)`, input indices) gives, by a climb over the edges from
    /// `start`, and the support: its corners (input indices) into `out`, counter-clockwise
    /// for a face; true when the support is a face.
    fn support(
        &self,
        start: u32,
        cmp: impl Fn(u32, u32) -> Sign,
        out: &mut Vec<u32>,
    ) -> Option<(u32, bool)> {
        let mut cur = start;
        let mut ties = [NONE; 2];
        let mut steps = 0;
        'climb: loop {
            steps += 1;
            if steps > self.verts.len() + 1 {
                return None;
            }
            let mut nt = 0;
            for e in self.out(cur) {
                match cmp(self.verts[e.v as usize], self.verts[cur as usize]) {
                    Sign::Positive => {
                        cur = e.v;
                        continue 'climb;
                    }
                    Sign::Zero => {
                        if nt == 2 {
                            return None;
                        }
                        ties[nt] = e.v;
                        nt += 1;
                    }
                    Sign::Negative => {}
                }
            }
            out.clear();
            let vc = self.verts[cur as usize];
            match nt {
                0 => out.push(vc),
                1 => out.extend([vc, self.verts[ties[0] as usize]]),
                _ => {
                    // the face with both ties next to `cur`
                    let (l1, l2) = (ties[0], ties[1]);
                    let (f1, m1) = self.edge(cur, l1)?;
                    let cs = self.corners(f1 as usize);
                    let prev = cs[(m1 as usize + cs.len() - 1) % cs.len()];
                    let f = if prev == self.verts[l2 as usize] {
                        f1
                    } else {
                        let (f2, m2) = self.edge(cur, l2)?;
                        let cs = self.corners(f2 as usize);
                        let prev = cs[(m2 as usize + cs.len() - 1) % cs.len()];
                        if prev != self.verts[l1 as usize] {
                            return None;
                        }
                        f2
                    };
                    out.extend_from_slice(self.corners(f as usize));
                    return Some((cur, true));
                }
            }
            return Some((cur, false));
        }
    }
}

/// The sign of `x = e · (u × v)` from rounded differences `e`, `u`, `v` of input points
/// where [`super::certainly_positive`] certifies it (`norms = |e|_1 |u|_1 |v|_1`).
#[inline(always)]
fn filtered(x: f64, norms: f64) -> Option<Sign> {
    if super::certainly_positive(x, norms) {
        Some(Sign::Positive)
    } else if super::certainly_positive(-x, norms) {
        Some(Sign::Negative)
    } else {
        None
    }
}

fn find(root: &mut [u32], mut x: u32) -> u32 {
    while root[x as usize] != x {
        let up = root[root[x as usize] as usize];
        root[x as usize] = up;
        x = up;
    }
    x
}

/// The most edges at one vertex of the sum that [`Assembler`] handles.
const DEGREE: usize = 16;

/// The faces of the sum as polygons over pairs, and their directed edges.
#[derive(Default)]
pub(super) struct Assembler {
    /// Output vertex of each local pair `ia * |B| + jb` (`NONE`: none yet).
    vid: Vec<u32>,
    pairs: Vec<[u32; 2]>,
    /// Per output vertex, the heads of its outgoing edges (at most [`DEGREE`], else the
    /// caller falls back) and their number.
    adj: Vec<[u32; DEGREE]>,
    deg: Vec<u32>,
    /// Polygons: `fverts[fstart[k]..fstart[k + 1]]`.
    fstart: Vec<u32>,
    fverts: Vec<u32>,
    open: Vec<(u32, u32)>,
    poly: Vec<[u32; 2]>,
    q: Vec<u32>,
    tau: Vec<Sign>,
}

impl Assembler {
    fn vertex(&mut self, fa: &Faces, fb: &Faces, [i, j]: [u32; 2]) -> u32 {
        let (li, lj) = (fa.local[i as usize], fb.local[j as usize]);
        let s = li as usize * fb.verts.len() + lj as usize;
        if self.vid[s] == NONE {
            self.vid[s] = self.pairs.len() as u32;
            self.pairs.push([i, j]);
            self.adj.push([NONE; DEGREE]);
            self.deg.push(0);
        }
        self.vid[s]
    }

    fn has_edge(&self, u: u32, v: u32) -> bool {
        self.adj[u as usize][..self.deg[u as usize] as usize].contains(&v)
    }

    /// Adds the polygon in `poly`; false if one of its directed edges is already there.
    fn add_face(&mut self, fa: &Faces, fb: &Faces) -> bool {
        let n = self.poly.len();
        if n < 3 {
            return false;
        }
        let first = self.fverts.len();
        for k in 0..n {
            let v = self.vertex(fa, fb, self.poly[k]);
            self.fverts.push(v);
        }
        for k in 0..n {
            let (u, v) = (self.fverts[first + k], self.fverts[first + (k + 1) % n]);
            let d = self.deg[u as usize] as usize;
            if u == v || d == DEGREE || self.has_edge(u, v) {
                return false;
            }
            self.adj[u as usize][d] = v;
            self.deg[u as usize] += 1;
            if !self.has_edge(v, u) {
                self.open.push((u, v));
            }
        }
        self.fstart.push(self.fverts.len() as u32);
        true
    }

    /// The face `P + Q` into `poly`: `p` the corners of a face of one side (`swap`: of `B`),
    /// counter-clockwise, `x_in` a vertex of that side below it; `q` the support of the other
    /// side in its normal: one vertex, an edge, or a parallel face counter-clockwise.
    fn sum_face(&mut self, g: &PairGeom<'_>, p: &[u32], q: &[u32], x_in: u32, swap: bool) -> bool {
        let mk = |x: u32, y: u32| if swap { [y, x] } else { [x, y] };
        // the sign of n · (e × d) for the edge e = x0 -> x1 of P and d = y0 -> y1 of Q, with
        // n the outward normal of P: both in P's plane, so e × d is along n, and n · (x_in -
        // x0) < 0
        let cross = |x0: u32, x1: u32, y0: u32, y1: u32| {
            g.orient([mk(x0, y0), mk(x1, y0), mk(x0, y1), mk(x_in, y0)])
                .reversed()
        };
        let (m, k) = (p.len(), q.len());
        self.poly.clear();
        match k {
            1 => self.poly.extend(p.iter().map(|&c| mk(c, q[0]))),
            2 => {
                // the sign of w_e · (q1 - q0), w_e = e × n the outward normal of the edge e in
                // the plane: which end of the segment supports it
                self.tau.clear();
                for i in 0..m {
                    let t = cross(p[i], p[(i + 1) % m], q[0], q[1]).reversed();
                    self.tau.push(t);
                }
                for i in 0..m {
                    let (tp, tn) = (self.tau[(i + m - 1) % m], self.tau[i]);
                    let has0 = tp.is_negative() || tn.is_negative();
                    let has1 = tp.is_positive() || tn.is_positive();
                    match (has0, has1) {
                        (true, true) => {
                            let (s, t) = if tp.is_negative() {
                                (q[0], q[1])
                            } else {
                                (q[1], q[0])
                            };
                            self.poly.extend([mk(p[i], s), mk(p[i], t)]);
                        }
                        (true, false) => self.poly.push(mk(p[i], q[0])),
                        (false, true) => self.poly.push(mk(p[i], q[1])),
                        (false, false) => return false,
                    }
                }
            }
            _ => {
                // the merge of the edge sequences by direction, from the vertex of Q that
                // supports the outward normal of P's edge into p[0] (of two, the later)
                let (xa, xb) = (p[m - 1], p[0]);
                let mut best = 0;
                for j in 1..k {
                    match cross(xa, xb, q[best], q[j]).reversed() {
                        Sign::Positive => best = j,
                        // of two adjacent maxima, the later; a tie below the maximum
                        // (two vertices at one height, not adjacent) changes nothing
                        Sign::Zero => {
                            if j == (best + 1) % k {
                                best = j;
                            }
                        }
                        Sign::Negative => {}
                    }
                }
                let (mut i, mut j, mut pi, mut qj) = (0, best, 0, 0);
                self.poly.push(mk(p[0], q[best]));
                loop {
                    let (ap, aq) = if pi == m {
                        (false, true)
                    } else if qj == k {
                        (true, false)
                    } else {
                        match cross(p[i], p[(i + 1) % m], q[j], q[(j + 1) % k]) {
                            Sign::Positive => (true, false),
                            Sign::Negative => (false, true),
                            Sign::Zero => (true, true),
                        }
                    };
                    if ap {
                        i = (i + 1) % m;
                        pi += 1;
                    }
                    if aq {
                        j = (j + 1) % k;
                        qj += 1;
                    }
                    if pi == m && qj == k {
                        if i != 0 || j != best {
                            return false;
                        }
                        break;
                    }
                    if self.poly.len() > m + k {
                        return false;
                    }
                    self.poly.push(mk(p[i], q[j]));
                }
            }
        }
        true
    }

    /// The morph of `A` and `B` from their true faces, or `None` where this construction
    /// does not apply (the caller falls back).
    pub(super) fn build(
        &mut self,
        g: &PairGeom<'_>,
        fa: &Faces,
        fb: &Faces,
    ) -> Option<MinkowskiMorph> {
        self.vid.clear();
        self.vid.resize(fa.verts.len() * fb.verts.len(), NONE);
        self.pairs.clear();
        self.adj.clear();
        self.deg.clear();
        self.fstart.clear();
        self.fstart.push(0);
        self.fverts.clear();
        self.open.clear();
        let mut q = std::mem::take(&mut self.q);
        let ok = self.faces_of(g, fa, fb, false, &mut q) && self.faces_of(g, fb, fa, true, &mut q);
        self.q = q;
        if !ok || !self.parallelograms(g, fa, fb) {
            return None;
        }
        let mut triangles = Vec::with_capacity(2 * self.pairs.len());
        for f in 0..self.fstart.len() - 1 {
            let vs = &self.fverts[self.fstart[f] as usize..self.fstart[f + 1] as usize];
            for k in 1..vs.len() - 1 {
                triangles.push([vs[0], vs[k], vs[k + 1]]);
            }
        }
        Some(MinkowskiMorph {
            pairs: self.pairs.clone(),
            triangles,
        })
    }

    /// The faces `f + support` for the faces `f` of `fp` (`swap`: `fp` is `B`), skipping
    /// those whose support is a face when `swap` (added from the other side).
    fn faces_of(
        &mut self,
        g: &PairGeom<'_>,
        fp: &Faces,
        fq: &Faces,
        swap: bool,
        q: &mut Vec<u32>,
    ) -> bool {
        let (fa, fb) = if swap { (fq, fp) } else { (fp, fq) };
        let mk = |x: u32, y: u32| if swap { [y, x] } else { [x, y] };
        let (pp, pq) = if swap { (g.b, g.a) } else { (g.a, g.b) };
        for f in 0..fp.faces() {
            let cs = fp.corners(f);
            let (c0, c1, c2) = (cs[0], cs[1], cs[2]);
            // the climb starts at the rounded maximum (only its speed depends on that)
            let (x0, x1, x2) = (pp[c0 as usize], pp[c1 as usize], pp[c2 as usize]);
            let n = (x1 - x0).cross(x2 - x0);
            let mut start = 0;
            let mut top = f64::NEG_INFINITY;
            for (l, &y) in fq.verts.iter().enumerate() {
                let h = n.dot(pq[y as usize]);
                if h > top {
                    top = h;
                    start = l as u32;
                }
            }
            // n_f · (y_k - y_l) = det(c1 - c0, c2 - c0, y_k - y_l), filtered with the rounded
            // normal first
            let nn = l1(x1 - x0) * l1(x2 - x0);
            let cmp = |k: u32, l: u32| {
                let e = pq[k as usize] - pq[l as usize];
                filtered(e.dot(n), l1(e) * nn)
                    .unwrap_or_else(|| g.orient([mk(c0, l), mk(c1, l), mk(c2, l), mk(c0, k)]))
            };
            let Some((_, face)) = fq.support(start, cmp, q) else {
                return false;
            };
            if face && swap {
                continue;
            }
            let (l0, l1) = (fp.local[c0 as usize], fp.local[c1 as usize]);
            let Some(x_in) = fp.far(l1, l0) else {
                return false;
            };
            if !self.sum_face(g, cs, q, x_in, swap) || !self.add_face(fa, fb) {
                return false;
            }
        }
        true
    }

    /// Closes the open edges by the parallelograms across them.
    fn parallelograms(&mut self, g: &PairGeom<'_>, fa: &Faces, fb: &Faces) -> bool {
        while let Some((u, v)) = self.open.pop() {
            if self.has_edge(v, u) {
                continue;
            }
            let ([p, s], [q, t]) = (self.pairs[u as usize], self.pairs[v as usize]);
            let (lp, lq) = (fa.local[p as usize], fa.local[q as usize]);
            let (ls, lt) = (fb.local[s as usize], fb.local[t as usize]);
            let mut found = false;
            if s == t && p != q {
                // eA = p -> q, eB = s -> l: det(q - p, l - s, .) positive at the far vertices
                let (Some(x1), Some(x2)) = (fa.far(lp, lq), fa.far(lq, lp)) else {
                    return false;
                };
                for e in fb.out(ls) {
                    let l = fb.verts[e.v as usize];
                    let base = [[p, s], [q, s], [p, l]];
                    let (e1, e2) = (
                        g.a[q as usize] - g.a[p as usize],
                        g.b[l as usize] - g.b[s as usize],
                    );
                    let at = |r: [u32; 2]| g.edge_pair_side(base, (e1, e2), r);
                    // the far vertex across (l, s) only for a candidate that passed the rest
                    if at([x1, s]).is_positive()
                        && at([x2, s]).is_positive()
                        && at([p, e.far]).is_positive()
                    {
                        let Some(y2) = fb.far(e.v, ls) else {
                            return false;
                        };
                        if !at([p, y2]).is_positive() {
                            continue;
                        }
                        self.poly.clear();
                        self.poly.extend([[p, s], [p, l], [q, l], [q, s]]);
                        found = true;
                        break;
                    }
                }
            } else if p == q && s != t {
                // eA = p -> k, eB = s -> t: det(k - p, t - s, .) negative at the far vertices
                let (Some(y1), Some(y2)) = (fb.far(ls, lt), fb.far(lt, ls)) else {
                    return false;
                };
                for e in fa.out(lp) {
                    let k = fa.verts[e.v as usize];
                    let base = [[p, s], [k, s], [p, t]];
                    let (e1, e2) = (
                        g.a[k as usize] - g.a[p as usize],
                        g.b[t as usize] - g.b[s as usize],
                    );
                    let at = |r: [u32; 2]| g.edge_pair_side(base, (e1, e2), r);
                    if at([p, y1]).is_negative()
                        && at([p, y2]).is_negative()
                        && at([e.far, s]).is_negative()
                    {
                        let Some(x2) = fa.far(e.v, lp) else {
                            return false;
                        };
                        if !at([x2, s]).is_negative() {
                            continue;
                        }
                        self.poly.clear();
                        self.poly.extend([[p, s], [k, s], [k, t], [p, t]]);
                        found = true;
                        break;
                    }
                }
            }
            if !found || !self.add_face(fa, fb) {
                return false;
            }
        }
        true
    }
}

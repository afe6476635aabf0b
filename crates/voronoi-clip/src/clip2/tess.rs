//! The clipper proper (see the module doc of [`super`]): Delaunay triangulation, boundary
//! walk, crossing order, per-cell loop assembly and moments.

use super::exact::{closer_to_b, crossing_order, exits_before};
use super::{Cell2, Clip2Error};
use geom_predicates::{incircle, Sign};
use geometry::Moments2;
use glam::{DMat2, DVec2};
use rayon::prelude::*;
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};
use tessellation::Adjacency;

const NONE: u32 = u32::MAX;

/// A spade vertex: the site and its input index.
struct SiteV {
    p: Point2<f64>,
    idx: u32,
}

impl HasPosition for SiteV {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.p
    }
}

/// Compact half-edge view of the Delaunay triangulation (spade's indices).
struct Mesh {
    /// Per vertex: position.
    pos: Vec<DVec2>,
    /// Per vertex: one outgoing directed edge, `NONE` for an isolated vertex.
    out: Vec<u32>,
    /// Per directed edge: target vertex (the source is `to[d ^ 1]`).
    to: Vec<u32>,
    /// Per directed edge: the inner face to its left, `NONE` for the outer face.
    face: Vec<u32>,
    /// Per directed edge: the next edge counter-clockwise around its source.
    ccw: Vec<u32>,
    /// Per directed edge: the next edge of its left face.
    next: Vec<u32>,
    /// Per face index: circumcentre (the Voronoi vertex), NaN for the outer face.
    cc: Vec<DVec2>,
    /// Per face index: one of its directed edges.
    face_edge: Vec<u32>,
    /// Per undirected edge: its Voronoi edge has zero length (both faces inner and the four
    /// vertices exactly co-circular).
    zero_len: Vec<bool>,
}

fn internal(message: impl Into<String>) -> Clip2Error {
    Clip2Error::Internal {
        message: message.into(),
    }
}

fn p2(p: Point2<f64>) -> DVec2 {
    DVec2::new(p.x, p.y)
}

/// Circumcentre of a triangle, computed relative to its first vertex.
fn circumcentre(a: DVec2, b: DVec2, c: DVec2) -> DVec2 {
    let (b, c) = (b - a, c - a);
    let d = 2.0 * b.perp_dot(c);
    let (b2, c2) = (b.length_squared(), c.length_squared());
    a + DVec2::new(c.y * b2 - b.y * c2, b.x * c2 - c.x * b2) / d
}

impl Mesh {
    fn build(points: Vec<SiteV>) -> Result<(Mesh, Vec<u32>), Clip2Error> {
        let n = points.len();
        let dt: DelaunayTriangulation<SiteV> = DelaunayTriangulation::bulk_load(points)
            .map_err(|e| internal(format!("Delaunay triangulation failed: {e:?}")))?;
        if dt.num_vertices() != n {
            return Err(internal("the triangulation merged distinct sites"));
        }
        let mut pos = vec![DVec2::ZERO; n];
        let mut site = vec![0u32; n];
        let mut out = vec![NONE; n];
        for v in dt.vertices() {
            let i = v.fix().index();
            pos[i] = p2(v.position());
            site[i] = v.data().idx;
            out[i] = v.out_edge().map_or(NONE, |e| e.fix().index() as u32);
        }
        let ne = dt.num_directed_edges();
        let mut to = vec![NONE; ne];
        let mut face = vec![NONE; ne];
        let mut ccw = vec![NONE; ne];
        let mut next = vec![NONE; ne];
        for h in dt.directed_edges() {
            let d = h.fix().index();
            to[d] = h.to().fix().index() as u32;
            face[d] = h.face().as_inner().map_or(NONE, |f| f.fix().index() as u32);
            ccw[d] = h.ccw().fix().index() as u32;
            next[d] = h.next().fix().index() as u32;
        }
        let nf = dt.num_all_faces();
        let mut cc = vec![DVec2::NAN; nf];
        let mut face_edge = vec![NONE; nf];
        for f in dt.inner_faces() {
            let [a, b, c] = f.positions().map(p2);
            let i = f.fix().index();
            cc[i] = circumcentre(a, b, c);
            face_edge[i] = f.adjacent_edge().fix().index() as u32;
        }
        let nu = ne / 2;
        let mut zero_len = vec![false; nu];
        for u in 0..nu {
            let d = 2 * u;
            let (f, g) = (face[d], face[d ^ 1]);
            if f == NONE || g == NONE {
                continue;
            }
            // left face of a -> b is (a, b, c), counter-clockwise; e opposite across a -> b
            let a = pos[to[d ^ 1] as usize];
            let b = pos[to[d] as usize];
            let c = pos[to[next[d] as usize] as usize];
            let e = pos[to[next[d ^ 1] as usize] as usize];
            zero_len[u] = incircle(a, b, c, e) == Sign::Zero;
        }
        Ok((
            Mesh {
                pos,
                out,
                to,
                face,
                ccw,
                next,
                cc,
                face_edge,
                zero_len,
            },
            site,
        ))
    }

    #[inline]
    fn from(&self, d: u32) -> u32 {
        self.to[(d ^ 1) as usize]
    }

    /// The outgoing edges of `v`, counter-clockwise (at most `limit` of them).
    #[inline]
    fn out_edges(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        let first = self.out[v as usize];
        let mut cur = first;
        let mut done = first == NONE;
        let mut count = 0usize;
        std::iter::from_fn(move || {
            if done {
                return None;
            }
            let d = cur;
            cur = self.ccw[d as usize];
            count += 1;
            if cur == first || count > self.to.len() {
                done = true;
            }
            Some(d)
        })
    }

    /// The vertex nearest to the (translated) polygon vertex `p`: greedy descent on the
    /// Delaunay graph (a non-nearest vertex always has a strictly nearer neighbour).
    fn locate(&self, p: DVec2, start: u32) -> Result<u32, Clip2Error> {
        let mut cur = start;
        for _ in 0..=self.pos.len() {
            let a = self.pos[cur as usize];
            match self
                .out_edges(cur)
                .map(|d| self.to[d as usize])
                .find(|&j| closer_to_b(p, a, self.pos[j as usize]).is_positive())
            {
                Some(j) => cur = j,
                None => return Ok(cur),
            }
        }
        Err(internal("point location did not terminate"))
    }
}

/// A crossing of the polygon boundary with a Voronoi edge.
#[derive(Clone, Copy, Debug)]
struct Cross {
    /// Polygon edge (from vertex `pedge` to `pedge + 1`).
    pedge: u32,
    /// Directed Delaunay edge `i -> j`: the boundary passes from cell `i` into cell `j`.
    dedge: u32,
    /// The crossing point (constructed).
    point: DVec2,
}

/// Where the edge `p -> q` crosses the bisector of `(a, b)` (construction, `f64`).
fn crossing_point(p: DVec2, q: DVec2, a: DVec2, b: DVec2) -> DVec2 {
    let (u, m) = (b - a, (a + b) * 0.5);
    let fp = u.dot(p - m);
    let fq = u.dot(q - m);
    let mut t = fp / (fp - fq);
    if !t.is_finite() {
        t = 0.5;
    }
    p + (q - p) * t.clamp(0.0, 1.0)
}

/// Compressed lists: `ids[start[k]..start[k + 1]]` for key `k`.
struct Csr {
    start: Vec<u32>,
    ids: Vec<u32>,
    /// Per item: its position within its list.
    pos: Vec<u32>,
}

impl Csr {
    fn new(keys: usize, items: impl Iterator<Item = u32> + Clone) -> Csr {
        let mut start = vec![0u32; keys + 1];
        let mut n = 0;
        for k in items.clone() {
            start[k as usize + 1] += 1;
            n += 1;
        }
        for k in 0..keys {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut ids = vec![0u32; n];
        for (i, k) in items.enumerate() {
            ids[fill[k as usize] as usize] = i as u32;
            fill[k as usize] += 1;
        }
        Csr {
            start,
            ids,
            pos: vec![0; n],
        }
    }
    fn list(&self, k: u32) -> &[u32] {
        &self.ids[self.start[k as usize] as usize..self.start[k as usize + 1] as usize]
    }
    fn set_positions(&mut self) {
        for k in 0..self.start.len() - 1 {
            for p in self.start[k]..self.start[k + 1] {
                self.pos[self.ids[p as usize] as usize] = p - self.start[k];
            }
        }
    }
}

/// Everything the per-cell assembly reads.
struct Tess<'a> {
    poly: &'a [DVec2],
    mesh: Mesh,
    /// Vertex of the cell containing polygon vertex 0.
    start: u32,
    cross: Vec<Cross>,
    /// Crossings per undirected edge, sorted along the canonical direction `perp(to - from)`
    /// of its even directed edge.
    on_edge: Csr,
    /// Crossings per vertex `j` that enter the cell of `j`.
    entering: Csr,
    /// Per face: its Voronoi vertex lies inside the (translated) polygon.
    inside: Vec<bool>,
}

/// See [`super::clip_voronoi_2d`]; `poly` is validated and counter-clockwise, sites admissible.
pub(super) fn clip(poly: &[DVec2], sites: &[DVec2]) -> Result<(Vec<Cell2>, Adjacency), Clip2Error> {
    if sites.is_empty() {
        return Ok((Vec::new(), Adjacency::from_fn(0, |_, _| ())));
    }
    // distinct sites, the first copy of each kept (-0.0 and 0.0 are one coordinate)
    let mut order: Vec<(f64, f64, u32)> = sites
        .iter()
        .enumerate()
        .map(|(i, p)| (p.x + 0.0, p.y + 0.0, i as u32))
        .collect();
    order.par_sort_unstable_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(a.1.total_cmp(&b.1))
            .then(a.2.cmp(&b.2))
    });
    let mut keep = Vec::with_capacity(sites.len());
    for (k, &(x, y, i)) in order.iter().enumerate() {
        if k == 0 || (order[k - 1].0, order[k - 1].1) != (x, y) {
            keep.push(i);
        }
    }
    drop(order);
    keep.par_sort_unstable();
    let points: Vec<SiteV> = keep
        .iter()
        .map(|&i| SiteV {
            p: Point2::new(sites[i as usize].x, sites[i as usize].y),
            idx: i,
        })
        .collect();
    let (mesh, site_of) = Mesh::build(points)?;
    let t = Tess::new(poly, mesh)?;
    // cells in vertex order (memory locality of the triangulation), then in input order
    let mut by_vertex: Vec<Option<Cell2>> = (0..site_of.len() as u32)
        .into_par_iter()
        .map(|v| {
            let s = site_of[v as usize];
            t.cell(s, sites[s as usize], v).map(Some)
        })
        .collect::<Result<_, _>>()?;
    let mut vert_of = vec![NONE; sites.len()];
    for (v, &s) in site_of.iter().enumerate() {
        vert_of[s as usize] = v as u32;
    }
    let adjacency = Adjacency::from_fn(sites.len(), |s, out| {
        let v = vert_of[s as usize];
        if v != NONE {
            let to = &t.mesh.to;
            out.extend(
                t.mesh
                    .out_edges(v)
                    .map(|d| site_of[to[d as usize] as usize]),
            );
        }
    });
    let mut out = Vec::with_capacity(sites.len());
    for (s, &v) in vert_of.iter().enumerate() {
        let c = if v == NONE {
            None
        } else {
            by_vertex[v as usize].take()
        };
        out.push(match c {
            Some(c) => c,
            None => empty_cell(s as u32, sites[s]),
        });
    }
    Ok((out, adjacency))
}

/// The empty cell of site `s` at `x` (a later duplicate, or a cell outside the polygon).
fn empty_cell(s: u32, x: DVec2) -> Cell2 {
    Cell2 {
        site: s,
        area: 0.0,
        centroid: x,
        second: DMat2::ZERO,
        boundary: false,
        g: f64::NAN,
        loops: Vec::new(),
    }
}

impl<'a> Tess<'a> {
    fn new(poly: &'a [DVec2], mesh: Mesh) -> Result<Tess<'a>, Clip2Error> {
        let m = poly.len();
        let nv = mesh.pos.len();
        // 1. boundary walk
        let start = mesh.locate(poly[0], 0)?;
        let mut cross = Vec::new();
        let mut cur = start;
        for e in 0..m {
            let (p, q) = (poly[e], poly[(e + 1) % m]);
            let mut steps = 0;
            loop {
                let a = mesh.pos[cur as usize];
                let mut best = NONE;
                for d in mesh.out_edges(cur) {
                    let b = mesh.pos[mesh.to[d as usize] as usize];
                    if closer_to_b(q, a, b).is_positive()
                        && (best == NONE
                            || exits_before(a, b, mesh.pos[mesh.to[best as usize] as usize], p, q))
                    {
                        best = d;
                    }
                }
                if best == NONE {
                    break;
                }
                let j = mesh.to[best as usize];
                cross.push(Cross {
                    pedge: e as u32,
                    dedge: best,
                    point: crossing_point(p, q, a, mesh.pos[j as usize]),
                });
                cur = j;
                steps += 1;
                if steps > nv {
                    return Err(internal(format!("walk along polygon edge {e} did not end")));
                }
            }
        }
        if cur != start {
            return Err(internal(
                "the boundary walk did not return to its first cell",
            ));
        }
        if cross.len() == 1 || cross.len() >= NONE as usize {
            return Err(internal("inconsistent number of boundary crossings"));
        }
        // 2. crossings per Voronoi edge, sorted along it
        let nu = mesh.to.len() / 2;
        let mut on_edge = Csr::new(nu, cross.iter().map(|c| c.dedge >> 1));
        {
            let (mesh, cross, poly) = (&mesh, &cross, poly);
            let seg = |c: &Cross| {
                let e = c.pedge as usize;
                (poly[e], poly[(e + 1) % m])
            };
            let starts = on_edge.start.clone();
            for u in 0..nu {
                let (lo, hi) = (starts[u] as usize, starts[u + 1] as usize);
                if hi - lo < 2 {
                    continue;
                }
                let d = 2 * u;
                let a = mesh.pos[mesh.from(d as u32) as usize];
                let b = mesh.pos[mesh.to[d] as usize];
                on_edge.ids[lo..hi].sort_by(|&x, &y| {
                    let (cx, cy) = (&cross[x as usize], &cross[y as usize]);
                    match crossing_order(a, b, seg(cx), seg(cy)) {
                        Sign::Positive => std::cmp::Ordering::Less,
                        Sign::Negative => std::cmp::Ordering::Greater,
                        Sign::Zero => x.cmp(&y),
                    }
                });
            }
        }
        on_edge.set_positions();
        let mut entering = Csr::new(nv, cross.iter().map(|c| mesh.to[c.dedge as usize]));
        entering.set_positions();
        // 3. inside status of the Voronoi vertices: from infinity (outside) across the rays,
        // then across the Voronoi edges, flipping at each crossing
        let parity = |u: usize| (on_edge.start[u + 1] - on_edge.start[u]) & 1 == 1;
        let nf = mesh.cc.len();
        let mut state = vec![2u8; nf];
        let mut queue = Vec::new();
        for d in 0..mesh.to.len() {
            let f = mesh.face[d];
            if f != NONE && mesh.face[d ^ 1] == NONE && state[f as usize] == 2 {
                state[f as usize] = parity(d >> 1) as u8;
                queue.push(f);
            }
        }
        while let Some(f) = queue.pop() {
            let d0 = mesh.face_edge[f as usize];
            let mut d = d0;
            for _ in 0..3 {
                let g = mesh.face[(d ^ 1) as usize];
                if g != NONE {
                    let s = state[f as usize] ^ parity((d >> 1) as usize) as u8;
                    if state[g as usize] == 2 {
                        state[g as usize] = s;
                        queue.push(g);
                    } else if state[g as usize] != s {
                        return Err(internal("inconsistent inside/outside parity"));
                    }
                }
                d = mesh.next[d as usize];
            }
        }
        let inside = state.iter().map(|&s| s == 1).collect();
        Ok(Tess {
            poly,
            mesh,
            start,
            cross,
            on_edge,
            entering,
            inside,
        })
    }

    /// Next crossing on the Voronoi edge of the directed Delaunay edge `d` (followed in the
    /// direction `perp(to - from)`), after crossing `at` or from the edge's start.
    fn next_on_edge(&self, d: u32, at: Option<u32>) -> Option<u32> {
        let list = self.on_edge.list(d >> 1);
        let fwd = d & 1 == 0;
        match at {
            Some(c) => {
                let p = self.on_edge.pos[c as usize] as usize;
                if fwd {
                    list.get(p + 1).copied()
                } else if p > 0 {
                    Some(list[p - 1])
                } else {
                    None
                }
            }
            None => {
                if fwd {
                    list.first().copied()
                } else {
                    list.last().copied()
                }
            }
        }
    }

    /// The loops of the cell of vertex `vi`.
    fn loops(&self, vi: u32) -> Result<(Vec<Vec<DVec2>>, bool), Clip2Error> {
        let mesh = &self.mesh;
        let (poly, m) = (self.poly, self.poly.len());
        let k_total = self.cross.len();
        let entering = self.entering.list(vi);
        if k_total == 0 && vi == self.start {
            return Ok((vec![poly.to_vec()], true));
        }
        if entering.is_empty() {
            // ∂P misses the cell: all inside or all outside
            let inside = mesh
                .out_edges(vi)
                .map(|d| mesh.face[d as usize])
                .find(|&f| f != NONE)
                .is_some_and(|f| self.inside[f as usize]);
            if !inside {
                return Ok((Vec::new(), false));
            }
            let mut lp = Vec::new();
            for d in mesh.out_edges(vi) {
                let f = mesh.face[d as usize];
                if f == NONE {
                    return Err(internal("an unbounded cell is inside the polygon"));
                }
                if !mesh.zero_len[(d >> 1) as usize] {
                    lp.push(mesh.cc[f as usize]);
                }
            }
            return Ok((vec![lp], false));
        }
        let mut visited = vec![false; entering.len()];
        let mut loops = Vec::new();
        let guard = 2 * (k_total + mesh.to.len()) + m;
        for &k0 in entering {
            if visited[self.entering.pos[k0 as usize] as usize] {
                continue;
            }
            let mut lp = Vec::new();
            let mut k = k0;
            let mut steps = 0usize;
            loop {
                visited[self.entering.pos[k as usize] as usize] = true;
                let ck = self.cross[k as usize];
                lp.push(ck.point);
                let kn = (k as usize + 1) % k_total;
                let cn = self.cross[kn];
                let (e0, e1) = (ck.pedge as usize, cn.pedge as usize);
                let count = if kn == 0 { e1 + m - e0 } else { e1 - e0 };
                for s in 1..=count {
                    lp.push(poly[(e0 + s) % m]);
                }
                let mut d = cn.dedge;
                if mesh.from(d) != vi {
                    return Err(internal("a boundary piece leaves through another cell"));
                }
                lp.push(cn.point);
                let mut at = Some(kn as u32);
                let next = loop {
                    if let Some(c) = self.next_on_edge(d, at) {
                        break c;
                    }
                    let f = mesh.face[d as usize];
                    if f == NONE {
                        return Err(internal(
                            "a cell boundary inside the polygon ran to infinity",
                        ));
                    }
                    if !mesh.zero_len[(d >> 1) as usize] {
                        lp.push(mesh.cc[f as usize]);
                    }
                    d = mesh.ccw[d as usize];
                    at = None;
                    steps += 1;
                    if steps > guard {
                        return Err(internal("cell boundary traversal did not close"));
                    }
                };
                if mesh.to[self.cross[next as usize].dedge as usize] != vi {
                    return Err(internal("a Voronoi edge leaves the polygon the wrong way"));
                }
                k = next;
                if k == k0 {
                    break;
                }
                steps += 1;
                if steps > guard {
                    return Err(internal("cell boundary traversal did not close"));
                }
            }
            loops.push(lp);
        }
        Ok((loops, true))
    }

    /// The clipped cell of input site `s` at `x`, vertex `vi`.
    fn cell(&self, s: u32, x: DVec2, vi: u32) -> Result<Cell2, Clip2Error> {
        let (mut loops, boundary) = self.loops(vi)?;
        // drop repeated consecutive points (a crossing at a polygon vertex) and loops that
        // collapsed to fewer than three points (zero area)
        for lp in &mut loops {
            lp.dedup();
            while lp.len() > 1 && lp.first() == lp.last() {
                lp.pop();
            }
        }
        loops.retain(|lp| lp.len() >= 3);
        let mut mo = Moments2::ZERO;
        for lp in &loops {
            for i in 0..lp.len() {
                mo.add_tri(lp[i] - x, lp[(i + 1) % lp.len()] - x);
            }
        }
        if loops.is_empty() {
            return Ok(Cell2 {
                boundary,
                ..empty_cell(s, x)
            });
        }
        Ok(Cell2 {
            site: s,
            area: mo.area,
            centroid: x + mo.centroid(),
            second: mo.central_second(),
            boundary,
            g: mo.g(),
            loops,
        })
    }
}

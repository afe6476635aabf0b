//! [`self_intersections`]: exact triangle–triangle intersection tests.

use super::{MeshError, Origin, TriMesh, ERROR_EXAMPLES};
use crate::bvh::Bvh;
use geom_predicates::{collinear3, orient2d, orient3d, Sign};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};

/// Triangles tested per parallel round (the search stops after the round that reaches `max`).
const ROUND: usize = 1 << 14;

/// Up to `max` pairs `[i, j]` (`i < j`, sorted) of triangles of `mesh` that intersect, decided
/// with exact predicates. Triangles are closed sets, so touching counts; triangles that share
/// vertices (by index) count only when they meet beyond the shared part: sharing an edge, when
/// they are coplanar and on the same side of it (folded onto each other); sharing one vertex,
/// when they have another point in common; sharing all three (a duplicate triangle), always.
/// Zero-area triangles are not tested (they bound nothing), and two triangles that both share
/// an edge (by index) with the same zero-area triangle, or with the same edge-connected group of
/// them, are not tested against each other: such a sliver closes a T-junction (a vertex on
/// the other triangle's edge), where the two triangles touch along the sliver's line by
/// construction. (Their planes both contain that line, so apart from it they can only meet
/// when coplanar, folded onto each other there: that case is not detected.)
///
/// Candidate pairs come from a bounding-volume hierarchy (boxes that touch), tested in parallel;
/// the result is deterministic (the `max` smallest pairs in the order `(i, j)`).
///
/// # Panics
/// If a triangle has an index out of range (see [`TriMesh::volume`]).
pub fn self_intersections(mesh: &TriMesh, max: usize) -> Vec<[u32; 2]> {
    if max == 0 || mesh.triangles.len() < 2 {
        return Vec::new();
    }
    let v = &mesh.vertices;
    let tris = &mesh.triangles;
    let corners = |t: usize| tris[t].map(|i| v[i as usize]);
    let boxes: Vec<(DVec3, DVec3)> = (0..tris.len())
        .map(|t| {
            let [a, b, c] = corners(t);
            (a.min(b).min(c), a.max(b).max(c))
        })
        .collect();
    let degenerate: Vec<bool> = (0..tris.len())
        .into_par_iter()
        .map(|t| {
            let [a, b, c] = corners(t);
            collinear3(a, b, c)
        })
        .collect();
    let linked = sliver_links(tris, &degenerate);
    let bvh = Bvh::build(&boxes, [true; 3]);
    let mut out = Vec::new();
    let mut start = 0;
    while start < tris.len() && out.len() < max {
        let end = (start + ROUND).min(tris.len());
        let found: Vec<Vec<[u32; 2]>> = (start..end)
            .into_par_iter()
            .map(|i| {
                if degenerate[i] {
                    return Vec::new();
                }
                let (lo, hi) = boxes[i];
                let mut mine = Vec::new();
                bvh.visit(
                    |a, b| a.cmple(hi).all() && lo.cmple(b).all(),
                    |range| {
                        for &j in &bvh.order()[range] {
                            let j = j as usize;
                            if j <= i || degenerate[j] {
                                continue;
                            }
                            let (a, b) = boxes[j];
                            if !(a.cmple(hi).all() && lo.cmple(b).all()) {
                                continue;
                            }
                            let pair = (i as u32, j as u32);
                            if !linked.is_empty() && linked.contains(&pair) {
                                continue;
                            }
                            if pair_intersects(tris[i], tris[j], v) {
                                mine.push([pair.0, pair.1]);
                            }
                        }
                    },
                );
                mine.sort_unstable();
                mine
            })
            .collect();
        out.extend(found.into_iter().flatten());
        start = end;
    }
    out.truncate(max);
    out
}

/// The pairs `(i, j)`, `i < j`, of non-degenerate triangles that share an edge (by index)
/// with the same edge-connected group of `degenerate` triangles (empty without any).
fn sliver_links(tris: &[[u32; 3]], degenerate: &[bool]) -> HashSet<(u32, u32)> {
    let mut linked = HashSet::new();
    if !degenerate.contains(&true) {
        return linked;
    }
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let edges = |t: &[u32; 3]| [key(t[0], t[1]), key(t[1], t[2]), key(t[2], t[0])];
    // the edges of the degenerate triangles, each to its triangles
    let mut sliver_edges: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    for (d, t) in tris.iter().enumerate().filter(|&(d, _)| degenerate[d]) {
        for e in edges(t) {
            sliver_edges.entry(e).or_default().push(d as u32);
        }
    }
    // groups of degenerate triangles sharing edges
    let mut group: HashMap<u32, u32> = HashMap::new();
    let mut next = 0u32;
    for (d, _) in tris.iter().enumerate().filter(|&(d, _)| degenerate[d]) {
        if group.contains_key(&(d as u32)) {
            continue;
        }
        let mut stack = vec![d as u32];
        group.insert(d as u32, next);
        while let Some(x) = stack.pop() {
            for e in edges(&tris[x as usize]) {
                for &y in &sliver_edges[&e] {
                    if group.insert(y, next).is_none() {
                        stack.push(y);
                    }
                }
            }
        }
        next += 1;
    }
    // the non-degenerate neighbours of each group
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); next as usize];
    for (t, tri) in tris.iter().enumerate().filter(|&(t, _)| !degenerate[t]) {
        for e in edges(tri) {
            for &d in sliver_edges.get(&e).map_or(&[][..], Vec::as_slice) {
                around[group[&d] as usize].push(t as u32);
            }
        }
    }
    for mut near in around {
        near.sort_unstable();
        near.dedup();
        for (k, &a) in near.iter().enumerate() {
            for &b in &near[k + 1..] {
                linked.insert((a, b));
            }
        }
    }
    linked
}

/// [`self_intersections`] as a check: [`MeshError::SelfIntersection`] with the first
/// [`ERROR_EXAMPLES`] pairs when the surface intersects itself.
///
/// # Panics
/// If a triangle has an index out of range (see [`TriMesh::volume`]).
pub fn check_self_intersections(mesh: &TriMesh) -> Result<(), MeshError> {
    let pairs = self_intersections(mesh, ERROR_EXAMPLES);
    if pairs.is_empty() {
        Ok(())
    } else {
        let origin = Origin::of(pairs.iter().flatten().copied().collect());
        Err(MeshError::SelfIntersection {
            path: None,
            pairs,
            origin,
        })
    }
}

/// Do the (non-degenerate) triangles `s` and `t` intersect beyond their shared vertices?
fn pair_intersects(s: [u32; 3], t: [u32; 3], v: &[DVec3]) -> bool {
    let mut shared = [(0usize, 0usize); 3];
    let mut n = 0;
    for i in 0..3 {
        for j in 0..3 {
            if s[i] == t[j] && n < 3 {
                shared[n] = (i, j);
                n += 1;
            }
        }
    }
    let p = s.map(|i| v[i as usize]);
    let q = t.map(|i| v[i as usize]);
    match n {
        0 => triangles_intersect(p, q),
        1 => {
            // The triangles meet beyond the shared vertex iff the edge opposite to it in one
            // of them meets the other triangle (a ray from the shared vertex through a common
            // point leaves both triangles through their opposite edges; the nearer exit is
            // common).
            let (i, j) = shared[0];
            let (p1, p2) = (p[(i + 1) % 3], p[(i + 2) % 3]);
            let (q1, q2) = (q[(j + 1) % 3], q[(j + 2) % 3]);
            segment_triangle(p1, p2, q) || segment_triangle(q1, q2, p)
        }
        2 => {
            // Sharing the edge (u, w): they meet elsewhere iff coplanar and on the same side.
            let (i0, j0) = shared[0];
            let (i1, j1) = shared[1];
            let u = p[i0];
            let w = p[i1];
            let a = p[3 - i0 - i1];
            let b = q[3 - j0 - j1];
            if orient3d(u, w, a, b) != Sign::Zero {
                return false;
            }
            let proj = projection(u, w, a);
            let sa = orient2d(proj(u), proj(w), proj(a));
            let sb = orient2d(proj(u), proj(w), proj(b));
            sa == sb
        }
        _ => true, // the same three vertices
    }
}

/// A projection onto a coordinate plane in which the (non-degenerate) triangle `(a, b, c)`
/// stays non-degenerate.
fn projection(a: DVec3, b: DVec3, c: DVec3) -> fn(DVec3) -> DVec2 {
    let xy: fn(DVec3) -> DVec2 = |p| DVec2::new(p.x, p.y);
    let yz: fn(DVec3) -> DVec2 = |p| DVec2::new(p.y, p.z);
    let zx: fn(DVec3) -> DVec2 = |p| DVec2::new(p.z, p.x);
    for f in [xy, yz, zx] {
        if orient2d(f(a), f(b), f(c)) != Sign::Zero {
            return f;
        }
    }
    xy
}

/// Closed triangles `p` and `q` (non-degenerate) intersect: some edge of one meets the other.
fn triangles_intersect(p: [DVec3; 3], q: [DVec3; 3]) -> bool {
    // Quick exits: all of one triangle strictly on one side of the other's plane.
    let side = |t: [DVec3; 3], x: [DVec3; 3]| x.map(|x| orient3d(t[0], t[1], t[2], x));
    let sq = side(p, q);
    if sq.iter().all(|&s| s == Sign::Positive) || sq.iter().all(|&s| s == Sign::Negative) {
        return false;
    }
    let sp = side(q, p);
    if sp.iter().all(|&s| s == Sign::Positive) || sp.iter().all(|&s| s == Sign::Negative) {
        return false;
    }
    (0..3).any(|k| segment_triangle(p[k], p[(k + 1) % 3], q))
        || (0..3).any(|k| segment_triangle(q[k], q[(k + 1) % 3], p))
}

/// Does the closed segment `[s, t]` meet the closed non-degenerate triangle `tri`?
fn segment_triangle(s: DVec3, t: DVec3, tri: [DVec3; 3]) -> bool {
    let [a, b, c] = tri;
    let os = orient3d(a, b, c, s);
    let ot = orient3d(a, b, c, t);
    if os != Sign::Zero && os == ot {
        return false;
    }
    if os == Sign::Zero && ot == Sign::Zero {
        // coplanar: a 2D question
        let f = projection(a, b, c);
        let (s2, t2) = (f(s), f(t));
        let (a2, b2, c2) = (f(a), f(b), f(c));
        return point_in_triangle2(s2, a2, b2, c2)
            || point_in_triangle2(t2, a2, b2, c2)
            || segments_intersect2(s2, t2, a2, b2)
            || segments_intersect2(s2, t2, b2, c2)
            || segments_intersect2(s2, t2, c2, a2);
    }
    // The segment meets the plane in one point; it is in the triangle iff the line st passes
    // the three edges on one side (or on them).
    let e = [
        orient3d(s, t, a, b),
        orient3d(s, t, b, c),
        orient3d(s, t, c, a),
    ];
    !(e.contains(&Sign::Positive) && e.contains(&Sign::Negative))
}

/// `p` in the closed triangle `(a, b, c)` (non-degenerate).
fn point_in_triangle2(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    let e = [orient2d(a, b, p), orient2d(b, c, p), orient2d(c, a, p)];
    !(e.contains(&Sign::Positive) && e.contains(&Sign::Negative))
}

/// Closed segments `[a, b]` and `[c, d]` meet.
fn segments_intersect2(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let d1 = orient2d(a, b, c);
    let d2 = orient2d(a, b, d);
    let d3 = orient2d(c, d, a);
    let d4 = orient2d(c, d, b);
    if d1 != Sign::Zero && d1 == d2 {
        return false;
    }
    if d3 != Sign::Zero && d3 == d4 {
        return false;
    }
    if d1 == Sign::Zero && d2 == Sign::Zero {
        // collinear: overlapping extents along the line
        let on = |p: DVec2, q: DVec2, x: DVec2| {
            x.x >= p.x.min(q.x) && x.x <= p.x.max(q.x) && x.y >= p.y.min(q.y) && x.y <= p.y.max(q.y)
        };
        return on(a, b, c) || on(a, b, d) || on(c, d, a) || on(c, d, b);
    }
    true
}

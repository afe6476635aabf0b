//! One cell of the clip ([`Ctx::cell`], thesis 5.2.2): an interior cell is its whole Voronoi
//! cell; a boundary cell is the hull of its inside vertices, the roots on its edges with a sign
//! change (rays cut at a far point), its sharp feature points and, for CVT2, the points where
//! rays along its surface facets' normals meet `S`. Each step below is one of these.

use super::{sorted_tet, Ctx, Cvt2Rays, KeyedMesh as CellMesh, Method, VertexKey, ROOT_SHARDS};
use crate::hull::HullBuilder;
use delaunay3::{VoronoiCell, INF};
use geometry::{mesh_moments, Moments3};
use glam::DVec3;
use tessellation::{Cell, Support};

use super::ClipStats;

/// One point of a boundary cell's hull.
struct HullPoint {
    p: DVec3,
    key: VertexKey,
    /// Bit `k`: the point lies on face `k` of the cell (faces beyond 128 are not tracked).
    mask: u128,
}

fn bit(k: usize) -> u128 {
    if k < 128 {
        1u128 << k
    } else {
        0
    }
}

fn bits(p: DVec3) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

/// Lexicographic `a < b` on coordinates (finite values).
fn lex_lt(a: DVec3, b: DVec3) -> bool {
    a.to_array() < b.to_array()
}

/// A cell edge (or ray) with a sign change of `f`, seen from one face of the cell.
struct Crossing {
    key: VertexKey,
    /// Local vertex indices of the ends (`usize::MAX` for a ray's far point).
    ends: [usize; 2],
    a: DVec3,
    fa: f64,
    b: DVec3,
    fb: f64,
    face: usize,
}

/// A site's Voronoi cell with what every step reads of it: the canonical keys of its vertices
/// (the group representatives', see [`super::canonical_reps`]), `f` there and its sign.
struct CellView<'v> {
    i: u32,
    site: DVec3,
    vc: &'v VoronoiCell,
    quads: Vec<[u32; 4]>,
    fv: Vec<f64>,
    inside: Vec<bool>,
}

/// The positions of hull points.
fn positions(hp: &[HullPoint]) -> Vec<DVec3> {
    hp.iter().map(|h| h.p).collect()
}

/// Merges points of the same key (a vertex reached by several edges, or an inside vertex
/// within the tolerance of S): the first position, all faces.
fn merge_same_keys(hp: &mut Vec<HullPoint>) {
    hp.sort_by_key(|x| x.key);
    hp.dedup_by(|later, first| {
        if later.key == first.key {
            first.mask |= later.mask;
            true
        } else {
            false
        }
    });
}

/// The shard of [`Ctx::roots`] that holds the root of edge `key`.
fn shard(key: VertexKey) -> usize {
    match key {
        VertexKey::Edge(a, b) => {
            (a[0] ^ a[1].rotate_left(21) ^ b[0].rotate_left(42) ^ b[2]) as usize % ROOT_SHARDS
        }
        _ => 0,
    }
}

/// The surface area of a hull's triangles on `S` and the number of neighbours whose bisector
/// holds a triangle of positive area.
fn surface_area_and_faces(
    positions: &[DVec3],
    tris: &[[u32; 3]],
    support: &[Support],
) -> (f64, u32) {
    let mut area = 0.0;
    let mut used: Vec<u32> = Vec::new();
    for (t, s) in tris.iter().zip(support) {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let ar = 0.5 * (b - a).cross(c - a).length();
        match s {
            Support::Surface => area += ar,
            Support::Bisector(w) => {
                if ar > 0.0 && !used.contains(w) {
                    used.push(*w);
                }
            }
        }
    }
    (area, used.len() as u32)
}

impl Ctx<'_> {
    /// The clipped cell of site `i`, its boundary (when [`super::ClipOptions::meshes`]) and
    /// its counters.
    pub(super) fn cell(&self, i: u32, hb: &mut HullBuilder) -> (Cell, CellMesh, ClipStats) {
        let mut st = ClipStats::default();
        let Some(vc) = self.tri.voronoi_cell_with(i, &self.cc) else {
            st.empty_cells = 1;
            st.duplicate_sites = 1;
            return (self.empty(i), CellMesh::default(), st);
        };
        let v = self.view(i, &vc);
        if vc.bounded && v.inside.iter().all(|&b| b) {
            st.interior_cells = 1;
            let (c, m) = self.interior_cell(&v);
            return (c, m, st);
        }
        // A cell without an inside vertex is empty, even with feature points in it: their hull
        // would be a closed blob unconnected to the neighbours' surface (which passes the cell
        // by). Those feature points are lost (thesis limitation: the cell is missed).
        if !v.inside.iter().any(|&b| b) {
            st.empty_cells = 1;
            return (self.empty(i), CellMesh::default(), st);
        }
        let (c, m) = self.boundary_cell(&v, hb, &mut st);
        (c, m, st)
    }

    /// The cell's canonical vertex keys and `f` at its vertices.
    fn view<'v>(&self, i: u32, vc: &'v VoronoiCell) -> CellView<'v> {
        let quads: Vec<[u32; 4]> = vc
            .tets
            .iter()
            .map(|&t| sorted_tet(self.tri, self.rep[t as usize]))
            .collect();
        let fv: Vec<f64> = vc.tets.iter().map(|&t| self.fv[t as usize]).collect();
        let inside: Vec<bool> = fv.iter().map(|&x| x < 0.0).collect();
        CellView {
            i,
            site: self.tri.points()[i as usize],
            vc,
            quads,
            fv,
            inside,
        }
    }

    /// A bounded cell with all vertices inside: the whole Voronoi cell, coned from the site.
    fn interior_cell(&self, v: &CellView<'_>) -> (Cell, CellMesh) {
        let (vc, site, verts) = (v.vc, v.site, &v.vc.vertices);
        let mut m = Moments3::ZERO;
        let mut mesh = CellMesh::default();
        for face in &vc.faces {
            let l = &face.vertices;
            for k in 1..l.len().saturating_sub(1) {
                let (a, b, c) = (l[0] as usize, l[k] as usize, l[k + 1] as usize);
                m.add_tet(verts[a] - site, verts[b] - site, verts[c] - site);
                if self.opts.meshes {
                    mesh.triangles.push([l[0], l[k], l[k + 1]]);
                    mesh.support.push(Support::Bisector(face.neighbor));
                }
            }
        }
        if self.opts.meshes {
            mesh.vertices = verts.clone();
            mesh.keys = v.quads.iter().map(|&q| VertexKey::Voronoi(q)).collect();
        }
        let faces = vc.faces.len() as u32;
        (self.finish(v.i, &m, 0.0, faces, false), mesh)
    }

    /// A cell with inside and outside vertices: the hull of its points (module docs, 4.).
    fn boundary_cell(
        &self,
        v: &CellView<'_>,
        hb: &mut HullBuilder,
        st: &mut ClipStats,
    ) -> (Cell, CellMesh) {
        let vmask = vertex_masks(v.vc);
        let mut hp = inside_points(v, &vmask);
        let cr = self.crossings(v);
        self.add_edge_points(v, cr, &vmask, &mut hp, st);
        merge_same_keys(&mut hp);
        self.add_features(v, &mut hp, st);
        if hb.build(&positions(&hp)).is_err() {
            return self.flat_hull(v.i, st);
        }
        if self.opts.method == Method::Cvt2 {
            let added = self.add_cvt2_points(v, hb, &mut hp, st);
            if added > 0 {
                st.cvt2_points += added as usize;
                if hb.build(&positions(&hp)).is_err() {
                    return self.flat_hull(v.i, st);
                }
            }
        }
        st.boundary_cells = 1;
        self.hull_cell(v, hb, hp)
    }

    /// The empty boundary cell of a flat hull.
    fn flat_hull(&self, i: u32, st: &mut ClipStats) -> (Cell, CellMesh) {
        st.empty_cells = 1;
        st.flat_hulls = 1;
        let mut c = self.empty(i);
        c.boundary = true;
        (c, CellMesh::default())
    }

    /// The cell of the built hull of `hp`: moments, surface area, faces and mesh.
    fn hull_cell(
        &self,
        v: &CellView<'_>,
        hb: &HullBuilder,
        hp: Vec<HullPoint>,
    ) -> (Cell, CellMesh) {
        let tris: Vec<[u32; 3]> = hb.triangles().collect();
        let support: Vec<Support> = tris.iter().map(|&t| self.classify(v, &hp, t)).collect();
        let positions = positions(&hp);
        let m = mesh_moments(&positions, &tris, v.site);
        let (area, faces) = surface_area_and_faces(&positions, &tris, &support);
        let mesh = if self.opts.meshes {
            CellMesh {
                keys: hp.iter().map(|h| h.key).collect(),
                vertices: positions,
                triangles: tris,
                support,
            }
        } else {
            CellMesh::default()
        };
        (self.finish(v.i, &m, area, faces, true), mesh)
    }
}

/// Per local vertex, the faces of the cell it lies on ([`bit`]).
fn vertex_masks(vc: &VoronoiCell) -> Vec<u128> {
    let mut vmask = vec![0u128; vc.vertices.len()];
    for (fi, face) in vc.faces.iter().enumerate() {
        for &l in &face.vertices {
            vmask[l as usize] |= bit(fi);
        }
    }
    vmask
}

/// The inside Voronoi vertices, as hull points.
fn inside_points(v: &CellView<'_>, vmask: &[u128]) -> Vec<HullPoint> {
    let verts = &v.vc.vertices;
    let mut hp: Vec<HullPoint> = Vec::with_capacity(verts.len() * 2);
    for (l, &ins) in v.inside.iter().enumerate() {
        if ins {
            hp.push(HullPoint {
                p: verts[l],
                key: VertexKey::Voronoi(v.quads[l]),
                mask: vmask[l],
            });
        }
    }
    hp
}

/// The edge `a b` of face `face` if `f` changes sign on it, its ends in canonical order.
fn push_edge(v: &CellView<'_>, a: usize, b: usize, face: usize, cr: &mut Vec<Crossing>) {
    if v.inside[a] == v.inside[b] {
        return;
    }
    let verts = &v.vc.vertices;
    let (a, b) = if lex_lt(verts[b], verts[a]) {
        (b, a)
    } else {
        (a, b)
    };
    cr.push(Crossing {
        key: VertexKey::Edge(bits(verts[a]), bits(verts[b])),
        ends: [a, b],
        a: verts[a],
        fa: v.fv[a],
        b: verts[b],
        fb: v.fv[b],
        face,
    });
}

impl Ctx<'_> {
    /// The edges and rays of the cell with a sign change, face by face.
    fn crossings(&self, v: &CellView<'_>) -> Vec<Crossing> {
        let mut cr: Vec<Crossing> = Vec::new();
        for (fi, face) in v.vc.faces.iter().enumerate() {
            let l = &face.vertices;
            let m = l.len();
            if face.bounded {
                for k in 0..m {
                    push_edge(v, l[k] as usize, l[(k + 1) % m] as usize, fi, &mut cr);
                }
            } else {
                for k in 0..m.saturating_sub(1) {
                    push_edge(v, l[k] as usize, l[k + 1] as usize, fi, &mut cr);
                }
                self.ray_crossings(v, fi, &mut cr);
            }
        }
        cr
    }

    /// The rays of the unbounded face `fi` at both ends of its vertex chain that start inside,
    /// cut at a far point outside (module docs, 3.).
    fn ray_crossings(&self, v: &CellView<'_>, fi: usize, cr: &mut Vec<Crossing>) {
        let face = &v.vc.faces[fi];
        let l = &face.vertices;
        let m = l.len();
        let mut ends = vec![];
        if let Some(&e) = l.first() {
            ends.push(e as usize);
        }
        if m > 1 {
            ends.push(l[m - 1] as usize);
        }
        for e in ends {
            if !v.inside[e] {
                continue;
            }
            let t = v.vc.tets[e];
            let q = self.tri.tet(t);
            for f in 0..4 {
                let nb = self.tri.neighbor(t, f);
                if !self.tri.is_infinite(nb) {
                    continue;
                }
                let tr = [q[(f + 1) % 4], q[(f + 2) % 4], q[(f + 3) % 4]];
                if !(tr.contains(&v.i) && tr.contains(&face.neighbor)) {
                    continue;
                }
                let Some((n, nl)) = self.ray_direction(nb) else {
                    continue;
                };
                let o = v.vc.vertices[e];
                let far = o + n * ((self.radius * 1.01 + (o - self.center).length()) / nl);
                let ff = self.f(far);
                if ff < 0.0 {
                    continue;
                }
                cr.push(Crossing {
                    key: VertexKey::Edge(bits(o), bits(far)),
                    ends: [e, usize::MAX],
                    a: o,
                    fa: v.fv[e],
                    b: far,
                    fb: ff,
                    face: fi,
                });
            }
        }
    }

    /// The direction (not unit) and its length of the Voronoi rays dual to the hull facet of
    /// the infinite tetrahedron `nb`, from the representative of the flat piece of the hull
    /// that the facet belongs to (canonical, see [`super::canonical_reps`]); `None` when the
    /// length is zero or not finite.
    fn ray_direction(&self, nb: u32) -> Option<(DVec3, f64)> {
        let pts = self.tri.points();
        let r = self.rep[nb as usize];
        let rq = sorted_tet(self.tri, r);
        let [a, b, c] = [rq[0], rq[1], rq[2]].map(|k| pts[k as usize]);
        // inner side: the vertex of the representative's finite neighbour opposite its hull
        // facet
        let k = self.tri.tet(r).iter().position(|&v| v == INF).unwrap_or(0);
        let fin = self.tri.neighbor(r, k);
        let inner = self.tri.tet(fin)[self.tri.neighbor_face(r, k)];
        let mut n = (b - a).cross(c - a);
        if n.dot(pts[inner as usize] - a) > 0.0 {
            n = -n;
        }
        let nl = n.length();
        (nl > 0.0 && nl.is_finite()).then_some((n, nl))
    }

    /// The surface point of each crossed edge (once per edge, with the faces of all its
    /// crossings), or the Voronoi vertex the root landed on.
    fn add_edge_points(
        &self,
        v: &CellView<'_>,
        mut cr: Vec<Crossing>,
        vmask: &[u128],
        hp: &mut Vec<HullPoint>,
        st: &mut ClipStats,
    ) {
        cr.sort_by(|x, y| x.key.cmp(&y.key).then(x.face.cmp(&y.face)));
        let mut k = 0;
        while k < cr.len() {
            let mut mask = bit(cr[k].face);
            let mut j = k + 1;
            while j < cr.len() && cr[j].key == cr[k].key {
                mask |= bit(cr[j].face);
                j += 1;
            }
            let c = &cr[k];
            let p = self.shared_root(c, st);
            st.crossings += 1;
            // A root at an end of the edge (that Voronoi vertex is within the tolerance of
            // S) is that vertex: same key and faces in every cell, whichever of its edges
            // found it, so neighbouring cells keep agreeing on it.
            let at_end = if p == c.a {
                Some(c.ends[0])
            } else if p == c.b {
                Some(c.ends[1])
            } else {
                None
            };
            match at_end {
                Some(l) if l != usize::MAX => hp.push(HullPoint {
                    p,
                    key: VertexKey::Voronoi(v.quads[l]),
                    mask: vmask[l],
                }),
                _ => hp.push(HullPoint {
                    p,
                    key: c.key,
                    mask,
                }),
            }
            k = j;
        }
    }

    /// The root on a crossed edge. It is a function of the edge (its ends in canonical order
    /// and `f` there): computed once, by whichever cell gets there first; its evaluations are
    /// counted by the cell that stores it, so the total does not depend on the schedule.
    fn shared_root(&self, c: &Crossing, st: &mut ClipStats) -> DVec3 {
        let shard = shard(c.key);
        let known = self.roots[shard]
            .lock()
            .ok()
            .and_then(|m| m.get(&c.key).copied());
        if let Some(p) = known {
            return p;
        }
        let (p, e) = self.root(c.a, c.fa, c.b, c.fb);
        if let Ok(mut m) = self.roots[shard].lock() {
            if m.insert(c.key, p).is_none() {
                st.evaluations += e;
            }
        }
        p
    }

    /// The cell's sharp feature points, each on the faces shared with its tied sites.
    fn add_features(&self, v: &CellView<'_>, hp: &mut Vec<HullPoint>, st: &mut ClipStats) {
        let face_of = |w: u32| v.vc.faces.iter().position(|f| f.neighbor == w);
        for (fi, tied) in &self.features[v.i as usize] {
            let mut mask = 0u128;
            for &w in tied {
                if let Some(k) = face_of(w) {
                    mask |= bit(k);
                }
            }
            hp.push(HullPoint {
                p: self.opts.features[*fi as usize],
                key: VertexKey::Feature(*fi),
                mask,
            });
            st.feature_points += 1;
        }
    }

    /// What hull triangle `t` lies on. On a bisector when the three points share a face
    /// (combinatorial), or, for points whose face memberships are incomplete (coincident or
    /// nearly coincident circumcentres of co-spherical sites, each knowing only its own
    /// tetrahedron's faces), when they all lie on one bisector plane to within 1e-9 of the
    /// sites' distance (a classification of an output triangle, not a decision of the hull).
    fn classify(&self, v: &CellView<'_>, hp: &[HullPoint], t: [u32; 3]) -> Support {
        let common = hp[t[0] as usize].mask & hp[t[1] as usize].mask & hp[t[2] as usize].mask;
        if common != 0 {
            return Support::Bisector(v.vc.faces[common.trailing_zeros() as usize].neighbor);
        }
        let pts = self.tri.points();
        for f in &v.vc.faces {
            let w = pts[f.neighbor as usize];
            let d = w - v.site;
            let m = (v.site + w) * 0.5;
            let tol = 1e-9 * d.length_squared();
            if t.iter()
                .all(|&k| (hp[k as usize].p - m).dot(d).abs() <= tol)
            {
                return Support::Bisector(f.neighbor);
            }
        }
        Support::Surface
    }

    /// CVT2's rays `(origin, unit direction)` from the built hull's surface facets.
    fn cvt2_rays(
        &self,
        v: &CellView<'_>,
        hb: &HullBuilder,
        hp: &[HullPoint],
    ) -> Vec<(DVec3, DVec3)> {
        let mut rays: Vec<(DVec3, DVec3)> = Vec::new();
        let (mut ac, mut an, mut aw) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        for t in hb.triangles() {
            if self.classify(v, hp, t) != Support::Surface {
                continue;
            }
            let [a, b, c] = t.map(|k| hp[k as usize].p);
            let nv = (b - a).cross(c - a);
            let area = nv.length();
            let cen = (a + b + c) / 3.0;
            match self.opts.cvt2_rays {
                Cvt2Rays::PerFacet => {
                    if area > 0.0 {
                        rays.push((cen, nv / area));
                    }
                }
                Cvt2Rays::PerCell => {
                    ac += cen * area;
                    an += nv;
                    aw += area;
                }
            }
        }
        if self.opts.cvt2_rays == Cvt2Rays::PerCell && aw > 0.0 && an.length() > 0.0 {
            rays.push((ac / aw, an.normalize()));
        }
        rays
    }

    /// Adds the points where CVT2's rays meet `S` strictly inside the Voronoi cell (so the
    /// faces shared with the neighbours are unchanged); returns how many.
    fn add_cvt2_points(
        &self,
        v: &CellView<'_>,
        hb: &HullBuilder,
        hp: &mut Vec<HullPoint>,
        st: &mut ClipStats,
    ) -> u32 {
        let rays = self.cvt2_rays(v, hb, hp);
        let reach = hp
            .iter()
            .map(|h| (h.p - v.site).length())
            .fold(0.0f64, f64::max)
            * 2.0;
        let pts = self.tri.points();
        let mut added = 0u32;
        for (o, n) in rays {
            let Some((x, e)) = self.ray_hit(o, n, reach) else {
                continue;
            };
            st.evaluations += e;
            let strictly_inside = v.vc.faces.iter().all(|f| {
                let w = pts[f.neighbor as usize];
                let d = w - v.site;
                (x - (v.site + w) * 0.5).dot(d) < -1e-9 * d.length_squared()
            });
            if strictly_inside {
                hp.push(HullPoint {
                    p: x,
                    key: VertexKey::Cvt2 {
                        site: v.i,
                        k: added,
                    },
                    mask: 0,
                });
                added += 1;
            }
        }
        added
    }
}

//! Triangulated boundaries of clipped cells (for output and checks; the moments do not need
//! them). The pieces of the surface are convex polygons (fans); the pieces of the Voronoi faces
//! inside `V` are bounded by the chains of boundary segments that the moment computation
//! integrates, chained into loops by their end points and triangulated with spade's
//! constrained Delaunay triangulation.

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation as _};
use std::collections::HashMap;

/// The closed, outward-oriented boundary triangulation of one clipped cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellMesh {
    /// Vertex positions (each distinct position once).
    pub vertices: Vec<DVec3>,
    /// Triangles, counter-clockwise seen from outside the cell.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle: the Delaunay neighbour (input site index) whose bisector it lies on, or
    /// [`ON_SURFACE`] for a triangle on the mesh surface.
    pub support: Vec<u32>,
}

/// [`CellMesh::support`] of a triangle that lies on the surface `S`.
pub const ON_SURFACE: u32 = u32::MAX;

impl CellMesh {
    /// Volume by the divergence theorem (for checks against the cell's moments).
    pub fn volume(&self) -> f64 {
        let o = self.vertices.first().copied().unwrap_or_default();
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| self.vertices[v as usize] - o);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Is every edge used exactly once in each direction (closed, consistently oriented)?
    /// Returns the first offending directed edge otherwise.
    pub fn check_closed(&self) -> Result<(), [u32; 2]> {
        let mut e: Vec<(u32, u32)> = Vec::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for k in 0..3 {
                e.push((t[k], t[(k + 1) % 3]));
            }
        }
        e.sort_unstable();
        for w in e.windows(2) {
            if w[0] == w[1] {
                return Err([w[0].0, w[0].1]);
            }
        }
        for &(a, b) in &e {
            if e.binary_search(&(b, a)).is_err() {
                return Err([a, b]);
            }
        }
        Ok(())
    }
}

/// Collects triangles by position and deduplicates the vertices.
#[derive(Default)]
pub(crate) struct MeshBuilder {
    map: HashMap<[u64; 3], u32>,
    mesh: CellMesh,
}

fn key(p: DVec3) -> [u64; 3] {
    // +0.0 and -0.0 are the same point
    [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits)
}

impl MeshBuilder {
    fn vertex(&mut self, p: DVec3) -> u32 {
        let n = self.mesh.vertices.len() as u32;
        *self.map.entry(key(p)).or_insert_with(|| {
            self.mesh.vertices.push(p);
            n
        })
    }

    /// Adds triangle `(a, b, c)` (dropped when two corners coincide).
    pub(crate) fn triangle(&mut self, a: DVec3, b: DVec3, c: DVec3, support: u32) {
        let t = [self.vertex(a), self.vertex(b), self.vertex(c)];
        if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
            return;
        }
        self.mesh.triangles.push(t);
        self.mesh.support.push(support);
    }

    /// Adds the region of the plane with normal `n` bounded by the oriented segments `segs`
    /// (counter-clockwise about `n` around the region), triangulated.
    pub(crate) fn planar_region(&mut self, segs: &[(DVec3, DVec3)], n: DVec3, support: u32) {
        // chain the segments into loops by their end points
        let mut next: HashMap<[u64; 3], usize> = HashMap::with_capacity(segs.len());
        for (k, s) in segs.iter().enumerate() {
            if key(s.0) != key(s.1) {
                next.insert(key(s.0), k);
            }
        }
        let mut used = vec![false; segs.len()];
        let mut loops: Vec<Vec<DVec3>> = Vec::new();
        for k0 in 0..segs.len() {
            if used[k0] || key(segs[k0].0) == key(segs[k0].1) {
                continue;
            }
            let mut lp = Vec::new();
            let mut k = k0;
            loop {
                used[k] = true;
                lp.push(segs[k].0);
                match next.get(&key(segs[k].1)) {
                    Some(&nk) if !used[nk] => k = nk,
                    _ => break,
                }
            }
            if lp.len() >= 3 {
                loops.push(lp);
            }
        }
        if loops.is_empty() {
            return;
        }
        // a single convex loop: fan
        if loops.len() == 1 && convex(&loops[0], n) {
            let lp = &loops[0];
            for k in 1..lp.len() - 1 {
                self.triangle(lp[0], lp[k], lp[k + 1], support);
            }
            return;
        }
        // else: constrained Delaunay triangulation in the plane, keeping the triangles of
        // non-zero winding number
        let nn = n.normalize();
        let u = nn.any_orthonormal_vector();
        let v = nn.cross(u);
        let o = loops[0][0];
        let to2 = |p: DVec3| DVec2::new((p - o).dot(u), (p - o).dot(v));
        let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
            ConstrainedDelaunayTriangulation::new();
        let mut back: HashMap<u64, DVec3> = HashMap::new();
        for lp in &loops {
            let hs: Vec<_> = lp
                .iter()
                .map(|&p| {
                    let q = to2(p);
                    let h = cdt.insert(Point2::new(q.x, q.y));
                    if let Ok(h) = h {
                        back.entry(h.index() as u64).or_insert(p);
                    }
                    h
                })
                .collect();
            for k in 0..hs.len() {
                if let (Ok(a), Ok(b)) = (hs[k], hs[(k + 1) % hs.len()]) {
                    if a != b {
                        cdt.try_add_constraint(a, b);
                    }
                }
            }
        }
        // inside = odd number of constraint edges crossed from the outer face (a flood over
        // the faces; robust where a centroid test would misjudge slivers along the loops)
        let mut inside: HashMap<usize, bool> = HashMap::new();
        let mut queue = std::collections::VecDeque::new();
        for e in cdt.directed_edges() {
            if e.face().is_outer() {
                if let Some(f) = e.rev().face().as_inner() {
                    let s = e.is_constraint_edge();
                    if inside.insert(f.fix().index(), s).is_none() {
                        queue.push_back((f, s));
                    }
                }
            }
        }
        while let Some((f, s)) = queue.pop_front() {
            if s {
                let p3 = f.vertices().map(|h| {
                    back.get(&(h.fix().index() as u64))
                        .copied()
                        .unwrap_or_else(|| {
                            let p = h.position();
                            o + u * p.x + v * p.y
                        })
                });
                // spade's faces are counter-clockwise in (u, v), and (u, v, n) is right-handed
                self.triangle(p3[0], p3[1], p3[2], support);
            }
            for e in f.adjacent_edges() {
                if let Some(g) = e.rev().face().as_inner() {
                    let t = s ^ e.is_constraint_edge();
                    if let std::collections::hash_map::Entry::Vacant(x) =
                        inside.entry(g.fix().index())
                    {
                        x.insert(t);
                        queue.push_back((g, t));
                    }
                }
            }
        }
    }

    pub(crate) fn finish(self) -> CellMesh {
        self.mesh
    }
}

fn convex(lp: &[DVec3], n: DVec3) -> bool {
    let m = lp.len();
    (0..m).all(|k| {
        let (a, b, c) = (lp[k], lp[(k + 1) % m], lp[(k + 2) % m]);
        (b - a).cross(c - b).dot(n) >= 0.0
    })
}

//! Triangulated boundaries of clipped cells (for output and checks; the moments do not need
//! them). The pieces of the surface are convex polygons (fans); the pieces of the Voronoi faces
//! inside `V` are bounded by the chains of boundary segments that the moment computation
//! integrates, chained into loops by their end points and triangulated with spade's
//! constrained Delaunay triangulation.

use glam::DVec3;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation as _};
use std::collections::HashMap;

/// The closed, outward-oriented boundary triangulation of one clipped cell (the workspace's
/// one cell mesh type, from `tessellation`).
pub use tessellation::{CellMesh, Support};

/// [`CellMesh::support`] of a triangle that lies on the surface `S` (the old sentinel's path;
/// the support is typed now).
pub const ON_SURFACE: Support = Support::Surface;

/// The symbolic identity of a boundary vertex: coincident points with different identities
/// (degenerate input) stay distinct vertices, so that the boundary is closed exactly.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum VKey {
    /// A Voronoi vertex: the circumcentre of this tetrahedron.
    Tet(u32),
    /// A mesh vertex.
    Mesh(u32),
    /// Mesh edge `(lo, hi)` crossed by the bisector of this site.
    EdgeX(u32, u32, u32),
    /// Mesh triangle pierced by the Voronoi edge of these two sites (`j < k`).
    Pierce(u32, u32, u32),
}

/// Collects triangles and numbers their vertices by identity.
#[derive(Default)]
pub(crate) struct MeshBuilder {
    map: HashMap<VKey, u32>,
    mesh: CellMesh,
}

impl MeshBuilder {
    fn vertex(&mut self, k: VKey, p: DVec3) -> u32 {
        let n = self.mesh.vertices.len() as u32;
        *self.map.entry(k).or_insert_with(|| {
            self.mesh.vertices.push(p);
            n
        })
    }

    /// Adds a triangle.
    pub(crate) fn triangle(&mut self, k: [VKey; 3], p: [DVec3; 3], support: Support) {
        let t = [
            self.vertex(k[0], p[0]),
            self.vertex(k[1], p[1]),
            self.vertex(k[2], p[2]),
        ];
        self.mesh.triangles.push(t);
        self.mesh.support.push(support);
    }

    /// Adds the region of the plane with normal `n` bounded by the oriented segments `segs`
    /// (counter-clockwise about `n` around the region), triangulated: a convex loop by a fan,
    /// other regions by a constrained Delaunay triangulation, and regions whose loops have
    /// coincident points (degenerate input) by one fan per loop (exactly closed, signed areas
    /// still right, but overlapping triangles).
    pub(crate) fn planar_region(
        &mut self,
        segs: &[(VKey, DVec3, VKey, DVec3)],
        n: DVec3,
        support: Support,
    ) {
        let loops = chain_loops(segs);
        if loops.is_empty() {
            return;
        }
        if loops.len() == 1 && convex(&loops[0], n) {
            self.fan(&loops[0], support);
            return;
        }
        match cdt_region(&loops, n) {
            Some(tris) => {
                for t in tris {
                    self.triangle([t[0].0, t[1].0, t[2].0], [t[0].1, t[1].1, t[2].1], support);
                }
            }
            None => {
                for lp in &loops {
                    self.fan(lp, support);
                }
            }
        }
    }

    /// Adds the fan of a loop from its first point.
    fn fan(&mut self, lp: &[(VKey, DVec3)], support: Support) {
        for k in 1..lp.len() - 1 {
            self.triangle(
                [lp[0].0, lp[k].0, lp[k + 1].0],
                [lp[0].1, lp[k].1, lp[k + 1].1],
                support,
            );
        }
    }

    pub(crate) fn finish(self) -> CellMesh {
        self.mesh
    }
}

fn convex(lp: &[(VKey, DVec3)], n: DVec3) -> bool {
    let m = lp.len();
    (0..m).all(|k| {
        let (a, b, c) = (lp[k].1, lp[(k + 1) % m].1, lp[(k + 2) % m].1);
        (b - a).cross(c - b).dot(n) >= 0.0
    })
}

/// A loop's points: symbolic identity and position.
type Loop = Vec<(VKey, DVec3)>;

/// A triangle of a region, by its corners' identities and positions.
type Tri = [(VKey, DVec3); 3];

/// The oriented segments chained into loops by their end points' identities (loops of fewer
/// than three points dropped).
fn chain_loops(segs: &[(VKey, DVec3, VKey, DVec3)]) -> Vec<Loop> {
    let mut next: HashMap<VKey, usize> = HashMap::with_capacity(segs.len());
    for (k, s) in segs.iter().enumerate() {
        next.insert(s.0, k);
    }
    let mut used = vec![false; segs.len()];
    let mut loops: Vec<Loop> = Vec::new();
    for k0 in 0..segs.len() {
        if used[k0] {
            continue;
        }
        let mut lp = Vec::new();
        let mut k = k0;
        loop {
            used[k] = true;
            lp.push((segs[k].0, segs[k].1));
            match next.get(&segs[k].2) {
                Some(&nk) if !used[nk] => k = nk,
                _ => break,
            }
        }
        if lp.len() >= 3 {
            loops.push(lp);
        }
    }
    loops
}

/// The constrained Delaunay triangulation of a region, in the plane.
type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// Each vertex of a [`Cdt`] (by index) as the loop point it was inserted for.
type Back = HashMap<usize, (VKey, DVec3)>;

/// The region bounded by `loops` (in the plane with normal `n`) by a constrained Delaunay
/// triangulation; `None` where the floating-point triangulation cannot be trusted (coincident
/// points, crossing or split constraints, or a result that is not combinatorially the region).
fn cdt_region(loops: &[Loop], n: DVec3) -> Option<Vec<Tri>> {
    let (cdt, back) = constrained(loops, n)?;
    let tris = inside_faces(&cdt, &back);
    consistent(&tris, loops).then_some(tris)
}

/// The loops' points and edges inserted into a constrained Delaunay triangulation in the plane
/// (coordinates about the first point, on an orthonormal basis `(u, v)` with `(u, v, n)`
/// right-handed), with each vertex's identity; `None` when two points coincide or a
/// constraint crosses or splits another (numerically degenerate).
fn constrained(loops: &[Loop], n: DVec3) -> Option<(Cdt, Back)> {
    let nn = n.normalize();
    let u = nn.any_orthonormal_vector();
    let v = nn.cross(u);
    let o = loops[0][0].1;
    let to2 = |p: DVec3| Point2::new((p - o).dot(u), (p - o).dot(v));
    let mut cdt: Cdt = ConstrainedDelaunayTriangulation::new();
    let mut back: Back = HashMap::new();
    for lp in loops {
        let mut hs = Vec::with_capacity(lp.len());
        for &(k, p) in lp {
            let h = cdt.insert(to2(p)).ok()?;
            if back.insert(h.index(), (k, p)).is_some() {
                return None; // two loop points at one position
            }
            hs.push(h);
        }
        for k in 0..hs.len() {
            let (a, b) = (hs[k], hs[(k + 1) % hs.len()]);
            if cdt.try_add_constraint(a, b).is_empty() || cdt.num_vertices() != back.len() {
                return None; // a crossing or split constraint: numerically degenerate
            }
        }
    }
    Some((cdt, back))
}

/// The faces inside the constraint loops: inside = odd number of constraint edges crossed from
/// the outer face (a flood over the faces; robust where a centroid test would misjudge slivers
/// along the loops).
fn inside_faces(cdt: &Cdt, back: &Back) -> Vec<Tri> {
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
    let mut tris = Vec::new();
    while let Some((f, s)) = queue.pop_front() {
        if s {
            tris.push(f.vertices().map(|h| back[&h.fix().index()]));
        }
        for e in f.adjacent_edges() {
            if let Some(g) = e.rev().face().as_inner() {
                let t = s ^ e.is_constraint_edge();
                if let std::collections::hash_map::Entry::Vacant(x) = inside.entry(g.fix().index())
                {
                    x.insert(t);
                    queue.push_back((g, t));
                }
            }
        }
    }
    tris
}

/// Whether the triangles are combinatorially the region of the loops: every loop edge used
/// once in its direction, every other edge once in each direction (near-coincident points can
/// make the floating-point triangulation disagree with the exact loops). Spade's faces are
/// counter-clockwise in `(u, v)`, and `(u, v, n)` is right-handed.
fn consistent(tris: &[Tri], loops: &[Loop]) -> bool {
    let mut edges: Vec<(VKey, VKey)> = Vec::with_capacity(tris.len() * 3);
    for t in tris {
        for k in 0..3 {
            edges.push((t[k].0, t[(k + 1) % 3].0));
        }
    }
    let mut boundary: Vec<(VKey, VKey)> = loops
        .iter()
        .flat_map(|lp| (0..lp.len()).map(move |k| (lp[k].0, lp[(k + 1) % lp.len()].0)))
        .collect();
    boundary.sort_unstable();
    edges.sort_unstable();
    edges.windows(2).all(|w| w[0] != w[1])
        && edges.iter().all(|&(a, b)| {
            boundary.binary_search(&(a, b)).is_ok() || edges.binary_search(&(b, a)).is_ok()
        })
        && boundary.iter().all(|e| edges.binary_search(e).is_ok())
        && boundary
            .iter()
            .all(|&(a, b)| edges.binary_search(&(b, a)).is_err())
}

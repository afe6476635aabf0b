//! [`validate`]: is the mesh the boundary of a volume?

use super::{check_self_intersections, MeshError, MeshReport, Origin, TriMesh, ERROR_EXAMPLES};
use rayon::prelude::*;

/// The checks of [`validate_with`] that a caller may turn off (all on by default).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Checks {
    /// Refuse a surface that intersects itself ([`MeshError::SelfIntersection`], decided by
    /// exact predicates over a bounding-volume hierarchy, [`super::self_intersections`]).
    /// Turn it off only where the surface need not be embedded: the generalized winding
    /// number of a self-intersecting surface still defines an inside (`vcvt --sdf-mesh`).
    pub self_intersections: bool,
}

impl Default for Checks {
    fn default() -> Self {
        Checks {
            self_intersections: true,
        }
    }
}

/// [`validate_with`] and all its checks (the self-intersection test included).
pub fn validate(mesh: TriMesh) -> Result<(TriMesh, MeshReport), MeshError> {
    validate_with(mesh, Checks::default())
}

/// Checks that `mesh` bounds a volume and returns it cleaned, with a report ([`validate`]
/// runs every check).
///
/// In order:
/// 1. indices in range and coordinates admissible (as [`TriMesh::new`]); no triangles is
///    [`MeshError::Empty`];
/// 2. zero-area triangles (exactly collinear corners, [`geom_predicates::collinear3`]) are kept
///    but listed in [`MeshReport::degenerate_triangles`], with a warning;
/// 3. every edge must be used by exactly two triangles, in opposite directions:
///    [`MeshError::OpenBoundary`] (an edge used once), else [`MeshError::NonManifold`] (more
///    than twice), else [`MeshError::InconsistentOrientation`] (twice in the same direction),
///    each with the number of such edges and the first few (vertex indices of the input) and
///    a triangle of each ([`Origin`]);
/// 4. with [`Checks::self_intersections`]: no two triangles may intersect
///    ([`MeshError::SelfIntersection`] with the first pairs). It comes before the volume, so
///    that a closed surface pushed through itself is refused for what it is;
/// 5. the signed volume: negative, all triangles are reversed (`flipped`, warning
///    `"inward orientation: flipped"`); zero within rounding (below `1e-12` of the sum of the
///    absolute cone volumes, or `1e-14` of the bounding-box diagonal cubed) is
///    [`MeshError::ZeroVolume`];
/// 6. edge-connected components are counted (several are fine; one with negative volume, an
///    inner shell, gets a warning);
/// 7. vertices used by no triangle are dropped and the rest renumbered in order (a warning
///    with the count; not an error).
///
/// The triangles keep their order (and, unless flipped, their corner order). Runs in
/// `O(T log T)` (a parallel sort of the edge keys; the self-intersection test is a parallel
/// BVH search, see `docs/decisions/0004-mesh-input.md` for its cost).
pub fn validate_with(mesh: TriMesh, checks: Checks) -> Result<(TriMesh, MeshReport), MeshError> {
    let TriMesh {
        vertices,
        triangles,
    } = mesh;
    let mut mesh = TriMesh::new(vertices, triangles)?;
    if mesh.triangles.is_empty() {
        return Err(MeshError::Empty { path: None });
    }
    let mut report = MeshReport::default();
    note_degenerate_triangles(&mesh, &mut report);
    let mut uf = check_edges(&mesh)?;
    if checks.self_intersections {
        check_self_intersections(&mesh)?;
    }
    let cones = orient(&mut mesh, &mut report)?;
    count_components(&mut uf, &cones, &mut report);
    drop_unreferenced_vertices(&mut mesh, &mut report);
    Ok((mesh, report))
}

/// Step 2: lists the zero-area triangles, with a warning.
fn note_degenerate_triangles(mesh: &TriMesh, report: &mut MeshReport) {
    let v = &mesh.vertices;
    report.degenerate_triangles = mesh
        .triangles
        .par_iter()
        .enumerate()
        .filter(|(_, t)| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            geom_predicates::collinear3(a, b, c)
        })
        .map(|(i, _)| i as u32)
        .collect();
    if !report.degenerate_triangles.is_empty() {
        let d = &report.degenerate_triangles;
        report.warnings.push(format!(
            "{} zero-area triangle{} (kept): {}{}",
            d.len(),
            if d.len() == 1 { "" } else { "s" },
            d.iter()
                .take(ERROR_EXAMPLES)
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", "),
            if d.len() > ERROR_EXAMPLES {
                ", ..."
            } else {
                ""
            }
        ));
    }
}

/// Step 3: every edge used by exactly two triangles in opposite directions; returns the
/// triangles' edge-connected components.
fn check_edges(mesh: &TriMesh) -> Result<UnionFind, MeshError> {
    let edges = sorted_edges(mesh);
    let split = |key: u64| [(key >> 32) as u32, key as u32];
    let directed = |key: u64, payload: u64| {
        let [a, b] = split(key);
        if payload & 1 == 1 {
            [b, a]
        } else {
            [a, b]
        }
    };
    let mut open = Offenders::default();
    let mut nonmanifold = Offenders::default();
    let mut inconsistent = Offenders::default();
    let mut uf = UnionFind::new(mesh.triangles.len());
    let tri = |payload: u64| (payload >> 1) as u32;
    let mut i = 0;
    while i < edges.len() {
        let key = edges[i].0;
        let mut j = i + 1;
        while j < edges.len() && edges[j].0 == key {
            j += 1;
        }
        match j - i {
            1 => open.note(directed(key, edges[i].1), tri(edges[i].1)),
            2 => {
                let (p, q) = (edges[i].1, edges[i + 1].1);
                if (p & 1) == (q & 1) {
                    inconsistent.note(directed(key, p), tri(p));
                }
                uf.union(tri(p), tri(q));
            }
            _ => nonmanifold.note(split(key), tri(edges[i].1)),
        }
        i = j;
    }
    drop(edges);
    edge_errors(open, nonmanifold, inconsistent)?;
    Ok(uf)
}

/// The edges of the triangles: key (min, max) and payload (triangle, direction); sorted,
/// equal keys adjacent. Edges of a repeated vertex are left out.
fn sorted_edges(mesh: &TriMesh) -> Vec<(u64, u64)> {
    let mut edges: Vec<(u64, u64)> = mesh
        .triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, tri)| {
            (0..3).filter_map(move |k| {
                let (u, w) = (tri[k], tri[(k + 1) % 3]);
                (u != w).then(|| {
                    let key = (u64::from(u.min(w)) << 32) | u64::from(u.max(w));
                    (key, ((t as u64) << 1) | u64::from(u > w))
                })
            })
        })
        .collect();
    edges.par_sort_unstable();
    edges
}

/// The error of the first kind of bad edge found: open, else non-manifold, else inconsistent.
fn edge_errors(
    open: Offenders,
    nonmanifold: Offenders,
    inconsistent: Offenders,
) -> Result<(), MeshError> {
    if open.count > 0 {
        return Err(MeshError::OpenBoundary {
            path: None,
            count: open.count,
            first: open.edges,
            origin: Origin::of(open.triangles),
        });
    }
    if nonmanifold.count > 0 {
        return Err(MeshError::NonManifold {
            path: None,
            count: nonmanifold.count,
            first: nonmanifold.edges,
            origin: Origin::of(nonmanifold.triangles),
        });
    }
    if inconsistent.count > 0 {
        return Err(MeshError::InconsistentOrientation {
            path: None,
            count: inconsistent.count,
            first: inconsistent.edges,
            origin: Origin::of(inconsistent.triangles),
        });
    }
    Ok(())
}

/// Step 5: the signed volume; a zero one is an error, a negative one flips every triangle.
/// Returns the signed volume of each triangle's cone from the bounding box's centre (before
/// any flip).
fn orient(mesh: &mut TriMesh, report: &mut MeshReport) -> Result<Vec<f64>, MeshError> {
    let v = &mesh.vertices;
    let (lo, hi) = mesh.bbox();
    let centre = (lo + hi) * 0.5;
    let cones: Vec<f64> = mesh
        .triangles
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v[i as usize] - centre);
            a.dot(b.cross(c)) / 6.0
        })
        .collect();
    let volume = mesh.volume();
    let abs_sum: f64 = cones.iter().map(|x| x.abs()).sum();
    let diag = (hi - lo).length();
    if !(volume.abs() > 1e-12 * abs_sum && volume.abs() > 1e-14 * diag * diag * diag) {
        return Err(MeshError::ZeroVolume { path: None, volume });
    }
    if volume < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
        report.flipped = true;
        report
            .warnings
            .push("inward orientation: flipped".to_string());
    }
    report.volume = volume.abs();
    Ok(cones)
}

/// Step 6: counts the edge-connected components (`uf` over the triangles), warning about one
/// of negative volume (after the flip of [`orient`]) among several.
fn count_components(uf: &mut UnionFind, cones: &[f64], report: &mut MeshReport) {
    let sign = if report.flipped { -1.0 } else { 1.0 };
    let mut component_of = vec![u32::MAX; cones.len()];
    let mut comp_volume: Vec<f64> = Vec::new();
    let mut comp_size: Vec<usize> = Vec::new();
    for (t, &cone) in cones.iter().enumerate() {
        let r = uf.find(t as u32) as usize;
        if component_of[r] == u32::MAX {
            component_of[r] = comp_volume.len() as u32;
            comp_volume.push(0.0);
            comp_size.push(0);
        }
        let c = component_of[r] as usize;
        comp_volume[c] += sign * cone;
        comp_size[c] += 1;
    }
    report.components = comp_volume.len();
    if report.components > 1 {
        for (c, (&vol, &size)) in comp_volume.iter().zip(&comp_size).enumerate() {
            if vol < 0.0 {
                report.warnings.push(format!(
                    "component {c} ({size} triangles) has negative volume {vol:e}: an inner shell (cavity), valid only inside another component"
                ));
            }
        }
    }
}

/// Step 7: drops the vertices no triangle uses and renumbers the rest in order, with a
/// warning.
fn drop_unreferenced_vertices(mesh: &mut TriMesh, report: &mut MeshReport) {
    let mut new_index = vec![u32::MAX; mesh.vertices.len()];
    for t in &mesh.triangles {
        for &i in t {
            new_index[i as usize] = 0;
        }
    }
    let mut kept = 0u32;
    for slot in &mut new_index {
        if *slot == 0 {
            *slot = kept;
            kept += 1;
        }
    }
    let unused = mesh.vertices.len() - kept as usize;
    if unused > 0 {
        let mut k = 0;
        mesh.vertices.retain(|_| {
            let keep = new_index[k] != u32::MAX;
            k += 1;
            keep
        });
        for t in &mut mesh.triangles {
            *t = t.map(|i| new_index[i as usize]);
        }
        report.unreferenced_vertices = unused;
        report.warnings.push(format!(
            "{unused} unreferenced vertex{} dropped",
            if unused == 1 { "" } else { "es" }
        ));
    }
}

/// The offending edges of one kind: how many, and the first few with a triangle of each.
#[derive(Default)]
struct Offenders {
    count: usize,
    edges: Vec<[u32; 2]>,
    triangles: Vec<u32>,
}

impl Offenders {
    /// Counts the edge `e` of triangle `t`, keeping the first [`ERROR_EXAMPLES`].
    fn note(&mut self, e: [u32; 2], t: u32) {
        self.count += 1;
        if self.edges.len() < ERROR_EXAMPLES {
            self.edges.push(e);
            self.triangles.push(t);
        }
    }
}

/// Disjoint sets over `0..n` (union by size, path halving).
struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = p;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a as usize] < self.size[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
    }
}

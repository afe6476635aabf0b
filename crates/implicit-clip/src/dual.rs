//! The dual tetrahedralisation of a clipped CVT (thesis 5.3.4), to compare CVTs with Delaunay
//! refinement (CGAL Mesh_3) on tetrahedron (VQ1–VQ4) and boundary triangle (SQ1–SQ4) quality.
//!
//! The thesis computes it "by projecting the sites of the boundary Voronoi cells on the surface
//! and then optimizing their position as in [Yan et al., 2013]" (Yan, Wang, Lévy, Liu,
//! *Efficient computation of clipped Voronoi diagram for mesh generation*, CAD 2013, the
//! section on tetrahedral mesh generation). [`dual_tetrahedralisation_optimised`] does both;
//! [`dual_tetrahedralisation`] is the same with no optimisation ([`DualOptions::iterations`]
//! = 0):
//!
//! 1. **Projection.** The sites of boundary cells (cells that meet `S`, the
//!    [`crate::Cell::boundary`] flag of [`crate::clip_implicit`]) are moved onto `S` by Newton
//!    steps along the gradient, `p <- p - f(p) grad f(p) / |grad f(p)|^2` (the shape's gradient
//!    when it has one, central differences otherwise), [`project_to_surface`]. The sites so
//!    projected are the *surface sites*; this set is fixed from here on (a site that becomes, or
//!    stops being, a boundary cell during the optimisation keeps its role). A flagged site whose
//!    projection fails (zero gradient, no convergence, a non-finite or too long step) stays
//!    where it is, is counted in [`DualMesh::unprojected`], and is never moved afterwards.
//! 2. **Constrained Lloyd** (Yan et al. 2013), [`DualOptions::iterations`] times: the current
//!    vertices are clipped ([`crate::clip_implicit`] with [`DualOptions::clip`], meshes on);
//!    every other site moves to its clipped cell's centroid (a site with an empty cell stays);
//!    every surface site moves to the area centroid of its cell's triangles on `S`
//!    ([`crate::Support::Surface`], the CVT1 facets between surface points, i.e. its
//!    restricted Voronoi cell on `S` up to the chordal approximation of the hull), projected
//!    back onto `S` with [`project_to_surface`]. A surface site whose cell has no triangle on `S`
//!    (a duplicate site, whose cell is empty, or a degenerate hull) stays where it is (on `S`),
//!    counted in [`DualMesh::stuck`]; one whose re-projection fails stays too, counted in
//!    [`DualMesh::reprojection_failures`]. The loop stops early when no vertex moved by more than
//!    `1e-12` times the shape's bounding box diagonal ([`DualMesh::iterations`] says how many
//!    were done). All updates of one iteration use the same clip (Jacobi, not Gauss–Seidel), so
//!    the result does not depend on the number of threads.
//! 3. **Tetrahedralisation.** The Delaunay tetrahedralisation of the final vertices
//!    ([`delaunay3::Triangulation`]); the tetrahedra whose [`TetSelection`] point is inside
//!    the shape (`f < 0`) are kept: their centroid ([`TetSelection::Centroid`], the rule of
//!    [`dual_tetrahedralisation`]), or, for the tetrahedra whose four vertices are surface
//!    sites, their circumcentre, the Voronoi vertex dual to them
//!    ([`TetSelection::SurfaceCircumcentre`], the default of [`DualOptions`]). On a convex
//!    shape both keep these flat tetrahedra (centroid inside the convex hull, circumcentre near
//!    the centre of curvature); on a saddle (the inner half of a torus) the centroid of such a
//!    flat tetrahedron falls on either side of `S` almost at random, which leaves a jagged
//!    boundary of bad triangles, while the circumcentre says on which side of `S` the four
//!    cells meet (measured on the torus by `examples/dual_quality.rs`: SQ2 mean 102° with
//!    centroids, 72° with circumcentres). Tetrahedra with a vertex off `S` are judged by their
//!    centroid in both rules: by their circumcentre (the plain dual of the clipped Voronoi
//!    diagram) some near `S` are dropped and expose an interior vertex on the boundary. A
//!    circumcentre that is not finite (four coplanar vertices) falls back to the centroid.
//! 4. The boundary triangles are the faces of kept tetrahedra whose neighbour across the face is
//!    not kept (or is infinite), oriented outward.
//!
//! **Not done**: a quasi-Newton (L-BFGS) minimisation of the energy in place of the Lloyd fixed
//! point, and any sliver removal or exudation. Four surface vertices nearly cocircular on `S`
//! still form flat tetrahedra (kept, since their centroid, or circumcentre, is inside a convex
//! part of `S`), and the interior has the slivers of any Delaunay tetrahedralisation of a CVT,
//! which lowers VQ1 / raises VQ2 (the smallest dihedral angle stays below 1°). Dropping flat
//! tetrahedra would open or pinch the boundary, so they stay.
//!
//! The boundary is the boundary of a union of tetrahedra, so every edge is in an even number of
//! boundary triangles (two, unless the union pinches at that edge); on a non-convex shape a
//! tetrahedron that bridges a concavity and has its centroid inside stays.

use crate::{clip_implicit, ClipError, ClipOptions, Implicit, Support};
use delaunay3::{circumcenter, BuildError, BuildOptions, Triangulation, INF};
use glam::DVec3;
use rayon::prelude::*;
use std::fmt;

/// The face opposite vertex `f` of a positively oriented tetrahedron `(v0, v1, v2, v3)`,
/// counter-clockwise seen from outside (its normal points away from `v_f`).
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// Newton steps at most per projected site.
const MAX_NEWTON: usize = 50;

/// The dual tetrahedral mesh of a CVT.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DualMesh {
    /// One vertex per input site, in input order: the site itself, or for a boundary cell its
    /// projection onto `S`, after the optimisation when there was one (vertices of duplicate
    /// sites are in no tetrahedron).
    pub vertices: Vec<DVec3>,
    /// The kept Delaunay tetrahedra, positively oriented (`det(b - a, c - a, d - a) > 0`
    /// under exact predicates), indices into `vertices`.
    pub tets: Vec<[u32; 4]>,
    /// Faces of kept tetrahedra not shared with another kept tetrahedron, counter-clockwise
    /// seen from outside.
    pub boundary: Vec<[u32; 3]>,
    /// Boundary sites moved onto `S` (the surface sites of the optimisation).
    pub projected: usize,
    /// Boundary sites whose projection failed (zero gradient, no convergence or a non-finite
    /// step): they stay at the site, also during the optimisation.
    pub unprojected: usize,
    /// Finite Delaunay tetrahedra dropped because their [`TetSelection`] point is outside
    /// (`f >= 0`).
    pub dropped: usize,
    /// Constrained Lloyd iterations done (at most [`DualOptions::iterations`]; fewer when the
    /// vertices stopped moving).
    pub iterations: usize,
    /// Surface-site moves skipped, summed over the iterations, because the cell had no
    /// triangle on `S` (the site stayed).
    pub stuck: usize,
    /// Surface-site moves skipped, summed over the iterations, because the projection of the
    /// surface centroid onto `S` failed (the site stayed).
    pub reprojection_failures: usize,
}

/// Which Delaunay tetrahedra of the dual vertices are kept (step 3 of the module docs).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum TetSelection {
    /// Those whose centroid is inside (`f < 0`): [`dual_tetrahedralisation`]'s rule.
    Centroid,
    /// Those whose four vertices are surface sites by their circumcentre (dual Voronoi
    /// vertex) inside (`f < 0`), the others by their centroid inside. A non-finite
    /// circumcentre falls back to the centroid.
    #[default]
    SurfaceCircumcentre,
}

/// Options of [`dual_tetrahedralisation_optimised`].
#[derive(Clone, Debug)]
pub struct DualOptions {
    /// Constrained Lloyd iterations after the projection (0: the projected sites as they are,
    /// as [`dual_tetrahedralisation`]).
    pub iterations: usize,
    /// The clip of each iteration ([`ClipOptions::meshes`] is turned on whatever it says).
    pub clip: ClipOptions,
    /// Which tetrahedra are kept.
    pub keep: TetSelection,
    /// Whether the sites off `S` also take Lloyd steps (Yan et al.'s joint optimisation, the
    /// default); `false` moves the surface sites only, a control that tells the effect of the
    /// constrained surface step from that of further volume iterations.
    pub move_interior: bool,
}

impl Default for DualOptions {
    /// 10 iterations, default clip (CVT1), circumcentre selection.
    fn default() -> Self {
        DualOptions {
            iterations: 10,
            clip: ClipOptions::default(),
            keep: TetSelection::SurfaceCircumcentre,
            move_interior: true,
        }
    }
}

/// Why [`dual_tetrahedralisation`] or [`dual_tetrahedralisation_optimised`] failed.
#[derive(Clone, Debug, PartialEq)]
pub enum DualError {
    /// `boundary` does not have one flag per site.
    LengthMismatch {
        /// Number of sites.
        sites: usize,
        /// Number of flags.
        flags: usize,
    },
    /// Site `index` is not finite.
    NonFiniteSite {
        /// Its index.
        index: usize,
    },
    /// The Delaunay tetrahedralisation of the (projected) vertices failed.
    Delaunay(BuildError),
    /// The clip of optimisation iteration `iteration` (0-based) failed.
    Clip {
        /// The iteration.
        iteration: usize,
        /// The clip's error.
        error: ClipError,
    },
}

impl fmt::Display for DualError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DualError::LengthMismatch { sites, flags } => {
                write!(f, "{sites} sites but {flags} boundary flags")
            }
            DualError::NonFiniteSite { index } => write!(f, "site {index} is not finite"),
            DualError::Delaunay(e) => write!(f, "Delaunay tetrahedralisation failed: {e}"),
            DualError::Clip { iteration, error } => {
                write!(
                    f,
                    "clip of optimisation iteration {iteration} failed: {error}"
                )
            }
        }
    }
}

impl std::error::Error for DualError {}

/// The gradient of `shape` at `p`: its own, else central differences with step `h`.
fn gradient(shape: &dyn Implicit, p: DVec3, h: f64) -> DVec3 {
    if let Some(g) = shape.gradient(p) {
        if g.is_finite() {
            return g;
        }
    }
    let d = |e: DVec3| (shape.value(p + e) - shape.value(p - e)) / (2.0 * h);
    DVec3::new(d(DVec3::X * h), d(DVec3::Y * h), d(DVec3::Z * h))
}

/// `p` moved onto `f = 0` by Newton steps along the gradient, or `None` when the gradient
/// vanishes, a step is not finite or longer than `reach`, or `MAX_NEWTON` steps do not bring
/// `|f| / |grad f|` below `tol`.
pub fn project_to_surface(shape: &dyn Implicit, p: DVec3, tol: f64, reach: f64) -> Option<DVec3> {
    let h = (reach * 1e-7).max(f64::MIN_POSITIVE);
    let mut x = p;
    for _ in 0..MAX_NEWTON {
        let f = shape.value(x);
        let g = gradient(shape, x, h);
        let g2 = g.length_squared();
        if !(g2 > 0.0 && g2.is_finite() && f.is_finite()) {
            return None;
        }
        let step = g * (f / g2);
        if !(step.is_finite() && step.length() <= reach) {
            return None;
        }
        x -= step;
        if step.length() <= tol {
            return Some(x);
        }
    }
    let f = shape.value(x);
    let g = gradient(shape, x, h).length();
    (f.is_finite() && g > 0.0 && f.abs() / g <= tol).then_some(x)
}

/// The dual tetrahedralisation of the CVT `sites` of `shape` without optimisation (see the
/// module docs): `boundary[i]` says whether site `i`'s clipped cell meets `S` (as
/// [`crate::Cell::boundary`]); those sites are projected onto `S`. The Delaunay tetrahedra of
/// the projected points with their centroid inside (`f < 0`) are kept. The same as
/// [`dual_tetrahedralisation_optimised`] with 0 iterations and [`TetSelection::Centroid`].
///
/// Errors: a flag count different from the site count, a non-finite site, or a degenerate
/// point set (fewer than 4 distinct points, all coplanar).
pub fn dual_tetrahedralisation(
    shape: &dyn Implicit,
    sites: &[DVec3],
    boundary: &[bool],
) -> Result<DualMesh, DualError> {
    dual_tetrahedralisation_optimised(
        shape,
        sites,
        boundary,
        &DualOptions {
            iterations: 0,
            keep: TetSelection::Centroid,
            ..DualOptions::default()
        },
    )
}

/// The dual tetrahedralisation of the CVT `sites` of `shape` with the constrained Lloyd
/// optimisation of Yan et al. 2013 (thesis 5.3.4; see the module docs for the exact steps):
/// the sites flagged in `boundary` (as [`crate::Cell::boundary`]) are projected onto `S`, then
/// `opts.iterations` times every site moves to its clipped cell's centroid, the surface sites
/// to the centroid of their cell's part of `S` projected back onto `S`; the Delaunay
/// tetrahedra of the result with their centroid or circumcentre ([`DualOptions::keep`])
/// inside (`f < 0`) are kept.
///
/// Errors: a flag count different from the site count, a non-finite site, a failed clip
/// (e.g. the shape's bounding box is invalid, or the clip options are), or a degenerate point
/// set (fewer than 4 distinct points, all coplanar).
pub fn dual_tetrahedralisation_optimised(
    shape: &dyn Implicit,
    sites: &[DVec3],
    boundary: &[bool],
    opts: &DualOptions,
) -> Result<DualMesh, DualError> {
    if sites.len() != boundary.len() {
        return Err(DualError::LengthMismatch {
            sites: sites.len(),
            flags: boundary.len(),
        });
    }
    if let Some(index) = sites.iter().position(|p| !p.is_finite()) {
        return Err(DualError::NonFiniteSite { index });
    }
    let (lo, hi) = shape.bbox();
    let diag = (hi - lo).length();
    let diag = if diag.is_finite() && diag > 0.0 {
        diag
    } else {
        1.0
    };
    let tol = 1e-12 * diag;
    let mut vertices = sites.to_vec();
    // Role of each site in the optimisation.
    #[derive(Copy, Clone, PartialEq)]
    enum Role {
        Free,
        Surface,
        Fixed,
    }
    let mut roles = vec![Role::Free; sites.len()];
    let (mut projected, mut unprojected) = (0, 0);
    for ((v, &b), role) in vertices.iter_mut().zip(boundary).zip(&mut roles) {
        if !b {
            continue;
        }
        match project_to_surface(shape, *v, tol, diag) {
            Some(q) => {
                *v = q;
                *role = Role::Surface;
                projected += 1;
            }
            None => {
                *role = Role::Fixed;
                unprojected += 1;
            }
        }
    }
    let (mut iterations, mut stuck, mut reprojection_failures) = (0, 0, 0);
    if opts.iterations > 0 {
        let mut clip = opts.clip.clone();
        clip.meshes = true;
        for iteration in 0..opts.iterations {
            let c = clip_implicit(shape, &vertices, &clip)
                .map_err(|error| DualError::Clip { iteration, error })?;
            // (new position, stuck, reprojection failure) per site
            let moves: Vec<(DVec3, bool, bool)> = (0..vertices.len())
                .into_par_iter()
                .map(|i| {
                    let p = vertices[i];
                    match roles[i] {
                        Role::Fixed => (p, false, false),
                        Role::Free => {
                            let cell = &c.cells[i];
                            if opts.move_interior && cell.volume > 0.0 && cell.centroid.is_finite()
                            {
                                (cell.centroid, false, false)
                            } else {
                                (p, false, false)
                            }
                        }
                        Role::Surface => match surface_centroid(&c.meshes[i]) {
                            None => (p, true, false),
                            Some(g) => match project_to_surface(shape, g, tol, diag) {
                                Some(q) => (q, false, false),
                                None => (p, false, true),
                            },
                        },
                    }
                })
                .collect();
            let mut max_move: f64 = 0.0;
            for (v, (q, s, r)) in vertices.iter_mut().zip(moves) {
                max_move = max_move.max(v.distance(q));
                *v = q;
                stuck += s as usize;
                reprojection_failures += r as usize;
            }
            iterations += 1;
            if max_move <= tol {
                break;
            }
        }
    }
    let on_s: Vec<bool> = roles.iter().map(|&r| r == Role::Surface).collect();
    let (tets, faces, dropped) = tetrahedralise(shape, &vertices, &on_s, opts.keep)?;
    Ok(DualMesh {
        vertices,
        tets,
        boundary: faces,
        projected,
        unprojected,
        dropped,
        iterations,
        stuck,
        reprojection_failures,
    })
}

/// The area-weighted centroid of the triangles of `m` on `S`, or `None` when they have no
/// area (or the result is not finite).
fn surface_centroid(m: &crate::CellMesh) -> Option<DVec3> {
    let (mut area, mut moment) = (0.0, DVec3::ZERO);
    for (t, s) in m.triangles.iter().zip(&m.support) {
        if *s != Support::Surface {
            continue;
        }
        let [a, b, c] = t.map(|k| m.vertices[k as usize]);
        let w = 0.5 * (b - a).cross(c - a).length();
        area += w;
        moment += w * (a + b + c) / 3.0;
    }
    let g = moment / area;
    (area > 0.0 && g.is_finite()).then_some(g)
}

/// Kept tetrahedra, boundary faces and the count of dropped finite tetrahedra of the
/// Delaunay tetrahedralisation of `vertices` (steps 3–4 of the module docs).
#[allow(clippy::type_complexity)]
fn tetrahedralise(
    shape: &dyn Implicit,
    vertices: &[DVec3],
    on_s: &[bool],
    keep: TetSelection,
) -> Result<(Vec<[u32; 4]>, Vec<[u32; 3]>, usize), DualError> {
    let tri = Triangulation::from_slice(
        vertices,
        &BuildOptions {
            threads: 0,
            seed: 0,
        },
    )
    .map_err(DualError::Delaunay)?;
    let n = tri.num_tets();
    let mut kept = vec![false; n];
    let mut dropped = 0;
    let mut tets = Vec::new();
    for t in 0..n {
        let v = tri.tet(t as u32);
        if v.contains(&INF) {
            continue;
        }
        let p = v.map(|i| vertices[i as usize]);
        let centroid = (p[0] + p[1] + p[2] + p[3]) * 0.25;
        let c = match keep {
            TetSelection::SurfaceCircumcentre if v.iter().all(|&i| on_s[i as usize]) => {
                let c = circumcenter(p[0], p[1], p[2], p[3]);
                if c.is_finite() {
                    c
                } else {
                    centroid
                }
            }
            TetSelection::Centroid | TetSelection::SurfaceCircumcentre => centroid,
        };
        if shape.value(c) < 0.0 {
            kept[t] = true;
            tets.push(v);
        } else {
            dropped += 1;
        }
    }
    let mut faces = Vec::new();
    for t in 0..n {
        if !kept[t] {
            continue;
        }
        let v = tri.tet(t as u32);
        for (f, face) in TET_FACES.iter().enumerate() {
            let nb = tri.neighbor(t as u32, f) as usize;
            if !kept[nb] {
                faces.push(face.map(|k| v[k]));
            }
        }
    }
    Ok((tets, faces, dropped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{clip_implicit, sample_inside, ClipOptions, Sphere};
    use regularity::quality::{tet_mesh_quality, tri_mesh_quality};
    use std::collections::HashMap;

    fn signed_volume(v: &[DVec3], t: [u32; 4]) -> f64 {
        let [a, b, c, d] = t.map(|i| v[i as usize]);
        (b - a).cross(c - a).dot(d - a) / 6.0
    }

    /// 1000 random sites in the unit ball and 5 Lloyd iterations of the clipped CVT.
    fn sphere_cvt() -> (Sphere, Vec<DVec3>, Vec<bool>) {
        let shape = Sphere {
            center: DVec3::ZERO,
            r: 1.0,
        };
        let mut sites = sample_inside(&shape, 1000, 7, 1_000_000);
        let opts = ClipOptions::default();
        for _ in 0..5 {
            let c = clip_implicit(&shape, &sites, &opts).unwrap();
            for (s, cell) in sites.iter_mut().zip(&c.cells) {
                if cell.volume > 0.0 {
                    *s = cell.centroid;
                }
            }
        }
        let c = clip_implicit(&shape, &sites, &opts).unwrap();
        let flags = c.cells.iter().map(|c| c.boundary).collect();
        (shape, sites, flags)
    }

    /// Checks that `m` is a closed positive tetrahedralisation of the unit ball whose boundary
    /// vertices are the flagged sites, within `eps` of the sphere.
    fn assert_closed_positive(m: &DualMesh, flags: &[bool], eps: f64) {
        for (v, &b) in m.vertices.iter().zip(flags) {
            if b {
                assert!((v.length() - 1.0).abs() < eps, "{v} off the sphere");
            }
        }
        // Positive tetrahedra, volume near the ball's.
        let mut vol = 0.0;
        for &t in &m.tets {
            let s = signed_volume(&m.vertices, t);
            assert!(s > 0.0, "tet {t:?} has volume {s}");
            vol += s;
        }
        let ball = 4.0 / 3.0 * std::f64::consts::PI;
        assert!(
            (vol / ball - 1.0).abs() < 0.04,
            "volume {vol} against {ball}"
        );
        // Closed, consistently oriented boundary: each directed edge once, its reverse once.
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &m.boundary {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &c) in &edges {
            assert_eq!(c, 1, "directed edge {a}-{b} in {c} triangles");
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} open");
        }
        // Outward: the divergence theorem gives the enclosed volume from the boundary alone.
        let enclosed: f64 = m
            .boundary
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.vertices[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        assert!((enclosed - vol).abs() < 1e-9 * vol, "{enclosed} vs {vol}");
        // The ball is convex: the boundary vertices are the projected sites.
        for t in &m.boundary {
            for &i in t {
                assert!(flags[i as usize], "interior site {i} on the boundary");
                let d = (m.vertices[i as usize].length() - 1.0).abs();
                assert!(d < eps, "boundary vertex {i} at {d} from the sphere");
            }
        }
    }

    #[test]
    fn sphere_dual_is_a_closed_positive_tetrahedralisation() {
        let (shape, sites, flags) = sphere_cvt();
        let m = dual_tetrahedralisation(&shape, &sites, &flags).unwrap();
        let nb = flags.iter().filter(|&&b| b).count();
        assert!(nb > 100, "{nb} boundary cells");
        assert_eq!(m.projected, nb);
        assert_eq!(m.unprojected, 0);
        assert_eq!(m.iterations, 0);
        assert_closed_positive(&m, &flags, 1e-12);
    }

    #[test]
    fn optimised_sphere_dual_is_closed_and_has_better_triangles() {
        let (shape, sites, flags) = sphere_cvt();
        let plain = dual_tetrahedralisation(&shape, &sites, &flags).unwrap();
        let opts = DualOptions {
            iterations: 5,
            keep: TetSelection::Centroid,
            ..DualOptions::default()
        };
        let m = dual_tetrahedralisation_optimised(&shape, &sites, &flags, &opts).unwrap();
        let nb = flags.iter().filter(|&&b| b).count();
        assert_eq!(m.projected, nb);
        assert_eq!(m.unprojected, 0);
        assert_eq!(m.iterations, 5);
        assert_eq!(m.reprojection_failures, 0);
        assert_eq!(m.stuck, 0);
        assert_closed_positive(&m, &flags, 1e-9);
        // Every surface-site move is a projection: the vertices moved, and stayed on S.
        assert!(m.vertices.iter().zip(&plain.vertices).any(|(a, b)| a != b));
        let before = tri_mesh_quality(&plain.vertices, &plain.boundary).unwrap();
        let after = tri_mesh_quality(&m.vertices, &m.boundary).unwrap();
        let (b, a) = (before.q.map(|s| s.mean), after.q.map(|s| s.mean));
        // Better boundary triangles on all four metrics (SQ2: smaller is better).
        assert!(a[0] > b[0] + 0.5, "SQ1 {} -> {}", b[0], a[0]);
        assert!(a[1] < b[1] - 0.5, "SQ2 {} -> {}", b[1], a[1]);
        assert!(a[2] > b[2] && a[3] > b[3], "SQ3-4 {b:?} -> {a:?}");
        // The tetrahedra do not get worse on average.
        let tb = tet_mesh_quality(&plain.vertices, &plain.tets).unwrap();
        let ta = tet_mesh_quality(&m.vertices, &m.tets).unwrap();
        assert!(
            ta.q[3].mean > tb.q[3].mean,
            "VQ4 {} -> {}",
            tb.q[3].mean,
            ta.q[3].mean
        );
        // The circumcentre selection (the default) is also a closed positive tetrahedralisation
        // with the same vertices (the surface sites are a convex position set on the sphere).
        let cc = DualOptions {
            iterations: 5,
            ..DualOptions::default()
        };
        let mc = dual_tetrahedralisation_optimised(&shape, &sites, &flags, &cc).unwrap();
        assert_eq!(mc.vertices, m.vertices);
        assert_closed_positive(&mc, &flags, 1e-9);
        // The control: only the surface sites move; the interior vertices stay where they were.
        let surface_only = DualOptions {
            iterations: 5,
            move_interior: false,
            ..DualOptions::default()
        };
        let ms = dual_tetrahedralisation_optimised(&shape, &sites, &flags, &surface_only).unwrap();
        for ((a, b), &on_s) in ms.vertices.iter().zip(&plain.vertices).zip(&flags) {
            if !on_s {
                assert_eq!(a, b);
            }
        }
        assert_closed_positive(&ms, &flags, 1e-9);
        // 0 iterations is the plain dual.
        let zero = DualOptions {
            iterations: 0,
            keep: TetSelection::Centroid,
            ..DualOptions::default()
        };
        assert_eq!(
            dual_tetrahedralisation_optimised(&shape, &sites, &flags, &zero).unwrap(),
            plain
        );
    }

    #[test]
    fn numeric_gradient_and_errors() {
        struct NoGrad;
        impl Implicit for NoGrad {
            fn value(&self, p: DVec3) -> f64 {
                p.length_squared() - 4.0
            }
            fn bbox(&self) -> (DVec3, DVec3) {
                (DVec3::splat(-2.0), DVec3::splat(2.0))
            }
        }
        let q = project_to_surface(&NoGrad, DVec3::new(0.3, 0.2, 1.0), 1e-12, 10.0).unwrap();
        assert!((q.length() - 2.0).abs() < 1e-10, "{q}");
        assert!(project_to_surface(&NoGrad, DVec3::ZERO, 1e-12, 10.0).is_none());
        let s = [DVec3::ZERO; 3];
        assert_eq!(
            dual_tetrahedralisation(&NoGrad, &s, &[false]),
            Err(DualError::LengthMismatch { sites: 3, flags: 1 })
        );
        assert!(matches!(
            dual_tetrahedralisation(&NoGrad, &s, &[false; 3]),
            Err(DualError::Delaunay(_))
        ));
        let bad = [DVec3::ZERO, DVec3::NAN];
        assert_eq!(
            dual_tetrahedralisation(&NoGrad, &bad, &[false; 2]),
            Err(DualError::NonFiniteSite { index: 1 })
        );
        // A failing clip is reported with its iteration; 0 iterations never clips.
        struct BadBox;
        impl Implicit for BadBox {
            fn value(&self, p: DVec3) -> f64 {
                p.length_squared() - 1.0
            }
            fn bbox(&self) -> (DVec3, DVec3) {
                (DVec3::splat(f64::NAN), DVec3::ONE)
            }
        }
        let tet = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z * 0.5];
        let r =
            dual_tetrahedralisation_optimised(&BadBox, &tet, &[false; 4], &DualOptions::default());
        assert!(
            matches!(
                r,
                Err(DualError::Clip {
                    iteration: 0,
                    error: crate::ClipError::BadBox { .. }
                })
            ),
            "{r:?}"
        );
        assert!(dual_tetrahedralisation(&BadBox, &tet, &[false; 4]).is_ok());
        assert_eq!(
            dual_tetrahedralisation_optimised(&NoGrad, &s, &[true], &DualOptions::default()),
            Err(DualError::LengthMismatch { sites: 3, flags: 1 })
        );
    }
}

//! The dual tetrahedralisation of a clipped CVT (thesis 5.3.4), to compare CVTs with Delaunay
//! refinement (CGAL Mesh_3) on tetrahedron (VQ1–VQ4) and boundary triangle (SQ1–SQ4) quality.
//!
//! The thesis computes it "by projecting the sites of the boundary Voronoi cells on the surface
//! and then optimizing their position as in [Yan et al., 2013]". [`dual_tetrahedralisation`]
//! does the first part only:
//!
//! 1. the vertices are the sites, those of boundary cells (cells that meet `S`, the
//!    [`crate::Cell::boundary`] flag of [`crate::clip_implicit`]) moved onto `S` by Newton
//!    steps along the gradient, `p <- p - f(p) grad f(p) / |grad f(p)|^2` (the shape's gradient
//!    when it has one, central differences otherwise);
//! 2. the Delaunay tetrahedralisation of these vertices ([`delaunay3::Triangulation`]);
//! 3. the tetrahedra whose centroid is inside the shape (`f < 0`) are kept;
//! 4. the boundary triangles are the faces of kept tetrahedra whose neighbour across the face
//!    is not kept (or is infinite), oriented outward.
//!
//! **Not done**: the further optimisation of Yan et al. 2013 (moving the projected vertices on
//! `S` to improve the restricted triangulation) and any sliver removal. Four projected vertices
//! nearly coplanar on `S` can therefore form flat tetrahedra (kept, since their centroid is
//! just inside a convex part of `S`), which lowers VQ1 / raises VQ2.
//!
//! The boundary is the boundary of a union of tetrahedra, so every edge is in an even number of
//! boundary triangles (two, unless the union pinches at that edge); on a non-convex shape a
//! tetrahedron that bridges a concavity and has its centroid inside stays.

use crate::Implicit;
use delaunay3::{BuildError, BuildOptions, Triangulation, INF};
use glam::DVec3;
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
    /// projection onto `S` (vertices of duplicate sites are in no tetrahedron).
    pub vertices: Vec<DVec3>,
    /// The kept Delaunay tetrahedra, positively oriented (`det(b - a, c - a, d - a) > 0`
    /// under exact predicates), indices into `vertices`.
    pub tets: Vec<[u32; 4]>,
    /// Faces of kept tetrahedra not shared with another kept tetrahedron, counter-clockwise
    /// seen from outside.
    pub boundary: Vec<[u32; 3]>,
    /// Boundary sites moved onto `S`.
    pub projected: usize,
    /// Boundary sites whose projection failed (zero gradient, no convergence or a non-finite
    /// step): they stay at the site.
    pub unprojected: usize,
    /// Finite Delaunay tetrahedra dropped because their centroid is outside (`f >= 0`).
    pub dropped: usize,
}

/// Why [`dual_tetrahedralisation`] failed.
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
}

impl fmt::Display for DualError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DualError::LengthMismatch { sites, flags } => {
                write!(f, "{sites} sites but {flags} boundary flags")
            }
            DualError::NonFiniteSite { index } => write!(f, "site {index} is not finite"),
            DualError::Delaunay(e) => write!(f, "Delaunay tetrahedralisation failed: {e}"),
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

/// The dual tetrahedralisation of the CVT `sites` of `shape` (see the module docs):
/// `boundary[i]` says whether site `i`'s clipped cell meets `S` (as
/// [`crate::Cell::boundary`]); those sites are projected onto `S`. The Delaunay tetrahedra of
/// the projected points with their centroid inside (`f < 0`) are kept.
///
/// Errors: a flag count different from the site count, a non-finite site, or a degenerate
/// point set (fewer than 4 distinct points, all coplanar).
pub fn dual_tetrahedralisation(
    shape: &dyn Implicit,
    sites: &[DVec3],
    boundary: &[bool],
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
    let (mut projected, mut unprojected) = (0, 0);
    for (v, &b) in vertices.iter_mut().zip(boundary) {
        if !b {
            continue;
        }
        match project_to_surface(shape, *v, tol, diag) {
            Some(q) => {
                *v = q;
                projected += 1;
            }
            None => unprojected += 1,
        }
    }
    let tri = Triangulation::from_slice(
        &vertices,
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
        let c = v.iter().map(|&i| vertices[i as usize]).sum::<DVec3>() * 0.25;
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
    Ok(DualMesh {
        vertices,
        tets,
        boundary: faces,
        projected,
        unprojected,
        dropped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{clip_implicit, sample_inside, ClipOptions, Sphere};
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

    #[test]
    fn sphere_dual_is_a_closed_positive_tetrahedralisation() {
        let (shape, sites, flags) = sphere_cvt();
        let m = dual_tetrahedralisation(&shape, &sites, &flags).unwrap();
        let nb = flags.iter().filter(|&&b| b).count();
        assert!(nb > 100, "{nb} boundary cells");
        assert_eq!(m.projected, nb);
        assert_eq!(m.unprojected, 0);
        for (v, &b) in m.vertices.iter().zip(&flags) {
            if b {
                assert!((v.length() - 1.0).abs() < 1e-12);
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
            }
        }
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
    }
}

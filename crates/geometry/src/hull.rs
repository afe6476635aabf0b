//! Robust 3D convex hull (thesis 5.2.2.2: the clipped boundary cell `Ω'_j` is the convex hull
//! of its inside vertices and edge intersection points, Figure 5.1 Clipping (1)).
//!
//! Incremental construction whose only decisions are exact orientation predicates with
//! Simulation of Simplicity ([`geom_predicates::orient3d_sos`], perturbation by the points'
//! lexicographic rank, [`geom_predicates::lex_ranks`]):
//! the result is the exact hull of the symbolically perturbed points, so coplanar and
//! collinear points (lattices, grids) never make a decision ambiguous, and no epsilon enters.
//! Coincident points are merged first (the smallest index is kept). Faces of the true hull
//! that hold more than three points come out triangulated, possibly with zero-area triangles
//! (points on an edge of the true hull).

use geom_predicates::{
    check_point3, collinear3, lex_ranks, orient3d, orient3d_sos, InputError, Sign,
};
use glam::DVec3;
use std::fmt;

/// Why no hull was built.
#[derive(Clone, Debug, PartialEq)]
pub enum HullError {
    /// Point `index` has a coordinate the exact predicates do not accept (NaN, infinite, out of
    /// range) on `axis`.
    InvalidPoint {
        /// Index in the input.
        index: usize,
        /// Axis (0 = x).
        axis: usize,
        /// What is wrong.
        error: InputError,
    },
    /// Fewer than four distinct points.
    TooFewDistinct {
        /// Number of distinct points.
        distinct: usize,
    },
    /// All points on one line.
    Collinear,
    /// All points in one plane (a flat hull has no interior).
    Coplanar,
}

impl fmt::Display for HullError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HullError::InvalidPoint { index, axis, error } => {
                write!(f, "hull point {index}, axis {axis}: {error}")
            }
            HullError::TooFewDistinct { distinct } => {
                write!(f, "a 3D hull needs 4 distinct points, got {distinct}")
            }
            HullError::Collinear => write!(f, "all hull points are collinear"),
            HullError::Coplanar => write!(f, "all hull points are coplanar"),
        }
    }
}

impl std::error::Error for HullError {}

/// A convex hull: a closed, outward-oriented triangulated 2-manifold of genus 0.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Hull {
    /// Input indices of the hull's vertices, increasing.
    pub vertices: Vec<u32>,
    /// Triangles as input indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// The convex hull of `points` (see the module docs). Errors for invalid coordinates and for
/// input without a 3D interior; never panics.
pub fn convex_hull(points: &[DVec3]) -> Result<Hull, HullError> {
    let mut hb = HullBuilder::default();
    hb.build(points)?;
    Ok(hb.finish())
}

/// Reusable buffers for repeated hulls (one per worker thread in the clipper).
#[derive(Default)]
pub struct HullBuilder {
    faces: Vec<[u32; 3]>,
    alive: Vec<bool>,
    visible: Vec<usize>,
    edges: Vec<(u32, u32)>,
    ids: Vec<u32>,
}

/// Every point finite and in the exact predicates' range, or the first that is not, named.
pub(crate) fn check_points(points: &[DVec3]) -> Result<(), HullError> {
    for (index, &p) in points.iter().enumerate() {
        check_point3(p).map_err(|(axis, error)| HullError::InvalidPoint { index, axis, error })?;
    }
    Ok(())
}

impl HullBuilder {
    /// Builds the hull of `points` into the builder's face list.
    pub fn build(&mut self, points: &[DVec3]) -> Result<(), HullError> {
        self.faces.clear();
        self.alive.clear();
        check_points(points)?;
        if points.len() > u32::MAX as usize {
            return Err(HullError::TooFewDistinct { distinct: 0 });
        }
        // distinct points, smallest index of each
        let ids = &mut self.ids;
        ids.clear();
        ids.extend(0..points.len() as u32);
        let key = |i: u32| points[i as usize].to_array();
        ids.sort_by(|&a, &b| {
            let (pa, pb) = (key(a), key(b));
            pa.partial_cmp(&pb)
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.cmp(&b))
        });
        ids.dedup_by(|b, a| points[*a as usize] == points[*b as usize]);
        ids.sort_unstable();
        if ids.len() < 4 {
            return Err(HullError::TooFewDistinct {
                distinct: ids.len(),
            });
        }
        let p = |i: u32| points[i as usize];
        // initial tetrahedron, exactly non-degenerate
        let i0 = ids[0];
        let i1 = ids[1];
        let Some(k2) = (2..ids.len()).find(|&k| !collinear3(p(i0), p(i1), p(ids[k]))) else {
            return Err(HullError::Collinear);
        };
        let i2 = ids[k2];
        let Some(k3) =
            (k2 + 1..ids.len()).find(|&k| !orient3d(p(i0), p(i1), p(i2), p(ids[k])).is_zero())
        else {
            return Err(HullError::Coplanar);
        };
        let i3 = ids[k3];
        // Exact sign, and for exact zeros the symbolic perturbation by lexicographic rank of the
        // coordinates: the perturbed position of a point depends on its coordinates only, so
        // two hulls sharing points (neighbouring clipped cells) resolve degeneracies among
        // those points identically, whatever their indices.
        let sos = |a: u32, b: u32, c: u32, d: u32| {
            let q = [p(a), p(b), p(c), p(d)];
            match orient3d(q[0], q[1], q[2], q[3]) {
                Sign::Zero => orient3d_sos(q, lex_ranks(&q)).is_positive(),
                s => s.is_positive(),
            }
        };
        // outward faces: i3 must be behind each
        let (a, b, c) = if orient3d(p(i0), p(i1), p(i2), p(i3)).is_positive() {
            (i0, i2, i1)
        } else {
            (i0, i1, i2)
        };
        let d = i3;
        for f in [[a, b, c], [a, d, b], [b, d, c], [c, d, a]] {
            self.faces.push(f);
            self.alive.push(true);
        }
        for (k, &q) in ids.iter().enumerate() {
            if k == 0 || k == 1 || k == k2 || k == k3 {
                continue;
            }
            self.visible.clear();
            for (fi, f) in self.faces.iter().enumerate() {
                if self.alive[fi] && sos(f[0], f[1], f[2], q) {
                    self.visible.push(fi);
                }
            }
            if self.visible.is_empty() {
                continue;
            }
            self.edges.clear();
            for &fi in &self.visible {
                let f = self.faces[fi];
                self.edges
                    .extend([(f[0], f[1]), (f[1], f[2]), (f[2], f[0])]);
                self.alive[fi] = false;
            }
            self.edges.sort_unstable();
            let n_edges = self.edges.len();
            for e in 0..n_edges {
                let (u, v) = self.edges[e];
                if self.edges.binary_search(&(v, u)).is_err() {
                    self.faces.push([u, v, q]);
                    self.alive.push(true);
                }
            }
            // compact now and then so the scans stay proportional to the live hull
            if self.faces.len() > 64
                && self.faces.len() > 4 * self.alive.iter().filter(|&&x| x).count()
            {
                let mut w = 0;
                for r in 0..self.faces.len() {
                    if self.alive[r] {
                        self.faces[w] = self.faces[r];
                        w += 1;
                    }
                }
                self.faces.truncate(w);
                self.alive.clear();
                self.alive.resize(w, true);
            }
        }
        Ok(())
    }

    /// The live triangles of the last [`HullBuilder::build`].
    pub fn triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.faces
            .iter()
            .zip(&self.alive)
            .filter(|(_, &a)| a)
            .map(|(f, _)| *f)
    }

    fn finish(&self) -> Hull {
        let triangles: Vec<[u32; 3]> = self.triangles().collect();
        let mut vertices: Vec<u32> = triangles.iter().flatten().copied().collect();
        vertices.sort_unstable();
        vertices.dedup();
        Hull {
            vertices,
            triangles,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::HashMap;

    /// Closed 2-manifold, Euler characteristic 2, every point inside or on.
    fn check(points: &[DVec3], h: &Hull) {
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &h.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                assert_ne!(a, b);
                *edges.entry((a, b)).or_default() += 1;
            }
        }
        for (&(a, b), &c) in &edges {
            assert_eq!(c, 1, "directed edge {a}->{b} used {c} times");
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} not closed");
        }
        let v = h.vertices.len() as i64;
        let e = edges.len() as i64 / 2;
        let f = h.triangles.len() as i64;
        assert_eq!(v - e + f, 2, "Euler characteristic");
        for t in &h.triangles {
            let [a, b, c] = t.map(|i| points[i as usize]);
            for &q in points {
                assert_ne!(
                    orient3d(a, b, c, q),
                    Sign::Positive,
                    "point outside the hull"
                );
            }
        }
    }

    #[test]
    fn cube_corners_and_grid() {
        let mut pts = Vec::new();
        for i in 0..8 {
            pts.push(DVec3::new(
                (i & 1) as f64,
                ((i >> 1) & 1) as f64,
                (i >> 2) as f64,
            ));
        }
        let h = convex_hull(&pts).expect("cube");
        check(&pts, &h);
        assert_eq!(h.vertices.len(), 8);
        let mut grid = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                for k in 0..5 {
                    grid.push(DVec3::new(i as f64, j as f64, k as f64) * 0.25);
                }
            }
        }
        // duplicates too
        grid.extend_from_slice(&pts);
        let h = convex_hull(&grid).expect("grid");
        check(&grid, &h);
        // the volume of the hull is the cube's
        let m = crate::mesh_moments(&grid, &h.triangles, DVec3::splat(0.3));
        assert!((m.volume - 1.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        assert_eq!(
            convex_hull(&[DVec3::ZERO; 5]),
            Err(HullError::TooFewDistinct { distinct: 1 })
        );
        let line: Vec<DVec3> = (0..6).map(|i| DVec3::splat(i as f64)).collect();
        assert_eq!(convex_hull(&line), Err(HullError::Collinear));
        let flat: Vec<DVec3> = (0..9)
            .map(|i| DVec3::new((i % 3) as f64, (i / 3) as f64, 0.0))
            .collect();
        assert_eq!(convex_hull(&flat), Err(HullError::Coplanar));
        assert!(matches!(
            convex_hull(&[
                DVec3::ZERO,
                DVec3::X,
                DVec3::Y,
                DVec3::new(0.0, f64::NAN, 0.0)
            ]),
            Err(HullError::InvalidPoint {
                index: 3,
                axis: 1,
                ..
            })
        ));
        assert!(convex_hull(&[]).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_points(pts in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 4..60)) {
            let pts: Vec<DVec3> = pts.into_iter().map(|(x, y, z)| DVec3::new(x, y, z)).collect();
            if let Ok(h) = convex_hull(&pts) {
                check(&pts, &h);
            }
        }
        #[test]
        fn lattice_points(pts in prop::collection::vec((0i32..3, 0i32..3, 0i32..3), 4..40)) {
            let pts: Vec<DVec3> = pts.into_iter().map(|(x, y, z)| DVec3::new(x as f64, y as f64, z as f64) * 0.5).collect();
            match convex_hull(&pts) {
                Ok(h) => check(&pts, &h),
                Err(e) => {
                    let ok = matches!(e, HullError::TooFewDistinct { .. } | HullError::Collinear | HullError::Coplanar);
                    prop_assert!(ok);
                }
            }
        }
    }
}

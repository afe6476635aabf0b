//! The workspace's shared geometry, below every clipper and every metric: what more than one
//! crate needs of meshes, surfaces and regions, with no knowledge of Voronoi cells.
//!
//! - [`mesh`]: the triangle mesh [`TriMesh`] with its validation and topology
//!   ([`mesh::validate`], [`MeshError`]), exact inside tests ([`mesh::Inside`]),
//!   self-intersection ([`mesh::self_intersections`]), uniform sampling of the volume, and
//!   generated shapes; [`polytopes`]: the solids of thesis Table 3.1 as [`TriMesh`]es.
//! - [`surface`]: triangle-mesh and implicit surfaces with closest points (BVH, Ericson's
//!   closest point on a triangle, Newton projection) and regularly distributed evaluation
//!   points; [`bvh`]: the bounding-volume hierarchy.
//! - [`moments`]: volume, centroid and second moment of regions bounded by signed simplices
//!   ([`Moments3`], [`Moments2`], [`mesh_moments`], [`polygon_moments`]) and Neumaier's
//!   [`CompensatedSum`]; [`solid_angle`].
//! - [`implicit`]: the [`Implicit`] shape trait (negative inside) and [`Indicator`];
//!   [`hull`]: an exact-predicate incremental 3D convex hull; [`minkowski`]: the exact
//!   combinatorial structure of the Minkowski morph of two convex polyhedra.
//! - [`rng`]: SplitMix64, the workspace's one seeded generator.
//!
//! It depends only on `geom-predicates` (exact predicates), `glam` and `rayon`; the crates
//! that held these items before (`regularity`, `voronoi-clip`, `implicit-clip`) re-export them
//! at their old paths. Readers and writers of files are the `mesh-io` crate.

pub mod bvh;
pub mod hull;
pub mod implicit;
pub mod mesh;
pub mod minkowski;
pub mod moments;
pub mod polytopes;
pub mod rng;
pub mod surface;

pub use implicit::{Implicit, Indicator};
pub use mesh::{MeshError, MeshReport, TriMesh};
pub use moments::{
    mesh_moments, outer2, outer3, polygon_moments, CompensatedSum, Moments2, Moments3,
};

use glam::DVec3;

/// Solid angle of the triangle `(a, b, c)` seen from the origin (positions relative to the
/// viewpoint), by Van Oosterom–Strackee: `2 atan2(a · (b × c), |a||b||c| + (a · b)|c| +
/// (a · c)|b| + (b · c)|a|)`; positive when the triangle is counter-clockwise seen from the
/// origin (its normal `(b - a) × (c - a)` pointing away). Summed over a closed outward mesh it
/// is `4π` times the winding number of the origin (the inside tests of `voronoi-clip`, the
/// generalised winding numbers of `implicit-clip`).
#[inline]
pub fn solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

/// The generalised winding number of the triangles `tris` at `p`: the sum of their signed
/// solid angles seen from `p` ([`solid_angle`]) over `4 pi`; 1 inside a closed outward mesh, 0
/// outside (up to rounding), about 1/2 on a smooth part of its surface. `O(T)`, floating
/// point.
pub fn winding_number(tris: &[[DVec3; 3]], p: DVec3) -> f64 {
    let total: f64 = tris
        .iter()
        .map(|[a, b, c]| solid_angle(*a - p, *b - p, *c - p))
        .sum();
    total / (4.0 * std::f64::consts::PI)
}

/// The triangle of `tris` closest to `p` through `bvh` (built over the triangles' boxes, item
/// `k` the triangle `tris[k]`): `Some((k, point, d2))` with the closest point
/// ([`surface::closest_point_on_triangle`]) and its squared distance, ties towards the smaller
/// index; `None` without triangles or for a NaN `p` (see [`bvh::Bvh::nearest`]).
pub fn closest_on_triangles(
    bvh: &bvh::Bvh,
    tris: &[[DVec3; 3]],
    p: DVec3,
) -> Option<(u32, DVec3, f64)> {
    let foot = |k: u32| {
        let [a, b, c] = tris[k as usize];
        surface::closest_point_on_triangle(p, a, b, c)
    };
    let (k, d2) = bvh.nearest(p, |k| (foot(k) - p).length_squared())?;
    Some((k, foot(k), d2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensated_sum_cancels() {
        let s: CompensatedSum = [1e16, 1.0, -1e16, 1.0].into_iter().collect();
        assert_eq!(s.value(), 2.0);
    }

    #[test]
    fn solid_angle_of_an_octant() {
        // the triangle (x, y, z unit points) covers an eighth of the sphere seen from 0
        let w = solid_angle(DVec3::X, DVec3::Y, DVec3::Z);
        assert!((w - std::f64::consts::PI / 2.0).abs() < 1e-14, "{w}");
        assert!((solid_angle(DVec3::X, DVec3::Z, DVec3::Y) + w).abs() < 1e-14);
    }
}

//! [`Inside`]: exact point-in-volume queries.

use super::TriMesh;
use crate::bvh::Bvh;
use geom_predicates::{orient2d, orient3d, Sign};
use glam::{DVec2, DVec3};

/// Point-in-volume queries for a closed, consistently oriented mesh (a [`validate`]d one).
///
/// [`contains`](Inside::contains) is **exact**: it counts the crossings of the ray from `p`
/// along `+x` with the triangles, each decided by exact predicates
/// ([`geom_predicates::orient2d`] on the triangles projected onto the `yz` plane,
/// [`geom_predicates::orient3d`] for the side of the plane). Degenerate cases (the ray through
/// an edge or a vertex, along a face, `p` on the surface) are resolved by a symbolic
/// perturbation: the answer is the one for the point `p - (e, e^2, e^3)` with `e -> 0+`
/// (equivalently, for the mesh translated by `(e, e^2, e^3)`), for which the ray meets no edge
/// or vertex and the point lies on no face. So a point *on* the surface is inside exactly when
/// the points just below it along `-x` (then `-y`, then `-z`) are; for an axis-aligned box
/// `[lo, hi]` the inside set is exactly the half-open box `lo < p <= hi` (componentwise).
/// Every point gets an answer consistent with one closed set, so sampling, clipping and
/// tests agree on boundaries.
///
/// Exactness holds for admissible coordinates ([`geom_predicates::check_point3`]); a point
/// with a NaN coordinate is outside.
///
/// [`validate`]: super::validate
#[derive(Clone, Debug)]
pub struct Inside {
    bvh: Bvh,
    /// The triangles' corners in the hierarchy's leaf order.
    tris: Vec<[DVec3; 3]>,
    lo: DVec3,
    hi: DVec3,
}

/// `(y, z)`: the projection along the ray.
#[inline(always)]
fn yz(p: DVec3) -> DVec2 {
    DVec2::new(p.y, p.z)
}

/// Sign of `orient2d(a, b, q')` for `q' = q - (e^2, e^3)` (in `(y, z)`), `e -> 0+`:
/// `det[b - a, q - a] + e^2 (b.z - a.z) - e^3 (b.y - a.y)`. Zero only when `a == b`.
#[inline]
fn orient2d_perturbed(a: DVec2, b: DVec2, q: DVec2) -> Sign {
    match orient2d(a, b, q) {
        Sign::Zero => {
            if b.y != a.y {
                Sign::of(b.y - a.y)
            } else {
                Sign::of(a.x - b.x)
            }
        }
        s => s,
    }
}

/// Does the ray from `p - (e, e^2, e^3)` along `+x` cross the triangle `(a, b, c)`? `0` when
/// not, else the sign of the triangle's normal's `x` component: `+1` where the ray leaves the
/// volume of an outward mesh, `-1` where it enters.
#[inline]
fn crosses(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> i32 {
    let q = yz(p);
    let (a2, b2, c2) = (yz(a), yz(b), yz(c));
    let s = orient2d_perturbed(a2, b2, q);
    if s == Sign::Zero || orient2d_perturbed(b2, c2, q) != s || orient2d_perturbed(c2, a2, q) != s {
        return 0;
    }
    // q' is strictly inside the projected triangle, whose orientation, the sign of the normal's
    // x component, is `s`. The crossing lies ahead (x > p'.x) iff p' is on the negative side of
    // the plane relative to that component: orient3d(a, b, c, p') = -s. With p on the plane
    // the perturbation term -e n_x decides, and it is -s: the crossing counts.
    if orient3d(a, b, c, p) == s {
        return 0;
    }
    match s {
        Sign::Positive => 1,
        _ => -1,
    }
}

impl Inside {
    /// Builds the bounding-volume hierarchy over the mesh's triangles (`O(T log T)`).
    ///
    /// The mesh should be closed and consistently oriented for the answers to mean
    /// inside/outside.
    ///
    /// # Panics
    /// If a triangle has an index out of range (see [`TriMesh::volume`]).
    pub fn new(mesh: &TriMesh) -> Inside {
        let corners: Vec<[DVec3; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|i| mesh.vertices[i as usize]))
            .collect();
        let boxes: Vec<(DVec3, DVec3)> = corners
            .iter()
            .map(|[a, b, c]| (a.min(*b).min(*c), a.max(*b).max(*c)))
            .collect();
        // Rays are parallel to x: split in y and z only, so that a query prunes by its (y, z).
        let bvh = Bvh::build(&boxes, [false, true, true]);
        let tris: Vec<[DVec3; 3]> = bvh.order().iter().map(|&i| corners[i as usize]).collect();
        let (lo, hi) = bvh
            .bounds()
            .unwrap_or((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)));
        Inside { bvh, tris, lo, hi }
    }

    /// Bounding box of the triangles `(min, max)`.
    pub fn bbox(&self) -> (DVec3, DVec3) {
        (self.lo, self.hi)
    }

    /// Number of triangles.
    pub fn num_triangles(&self) -> usize {
        self.tris.len()
    }

    /// Is `p` inside the volume? Exact, with points on the surface decided by the symbolic
    /// perturbation described on [`Inside`]: `p` is classified as `p - (e, e^2, e^3)`. Inside
    /// means a nonzero [`winding`](Inside::winding) number: for a surface that does not
    /// intersect itself, the parity of the crossings; for a closed surface that does (a skinned
    /// frame), the union of the parts it winds around.
    pub fn contains(&self, p: DVec3) -> bool {
        self.winding(p) != 0
    }

    /// The exact winding number of the closed surface about `p` (perturbed as in
    /// [`contains`](Inside::contains)): the signed count of the crossings of the ray along
    /// `+x`, `+1` for each triangle it leaves through (normal along `+x`), `-1` for each it
    /// enters through. 1 inside and 0 outside an outward closed surface that does not
    /// intersect itself; where such a surface overlaps itself, the number of layers.
    pub fn winding(&self, p: DVec3) -> i32 {
        // The perturbed point lies in the closed box iff lo < p <= hi (false for NaN).
        let (lo, hi) = (self.lo, self.hi);
        if !(lo.x < p.x && p.x <= hi.x && lo.y < p.y && p.y <= hi.y && lo.z < p.z && p.z <= hi.z) {
            return 0;
        }
        let mut w = 0;
        let tris = &self.tris;
        // A box can hold a crossing of the perturbed ray only if lo.y < p.y <= hi.y,
        // lo.z < p.z <= hi.z and p.x <= hi.x.
        self.bvh.visit(
            |lo, hi| lo.y < p.y && p.y <= hi.y && lo.z < p.z && p.z <= hi.z && p.x <= hi.x,
            |range| {
                for [a, b, c] in &tris[range] {
                    let (ymin, ymax) = (a.y.min(b.y).min(c.y), a.y.max(b.y).max(c.y));
                    let (zmin, zmax) = (a.z.min(b.z).min(c.z), a.z.max(b.z).max(c.z));
                    let xmax = a.x.max(b.x).max(c.x);
                    if ymin < p.y && p.y <= ymax && zmin < p.z && p.z <= zmax && p.x <= xmax {
                        w += crosses(p, *a, *b, *c);
                    }
                }
            },
        );
        w
    }

    /// Does the surface point `p`, with outward `normal`, bound the volume? True when the point
    /// `eps` outside along the normal has winding number 0 ([`Inside::winding`]): false for
    /// the parts of a self-intersecting closed surface buried inside another part (a skinned
    /// leg pressed into the body). Every point of a surface that does not intersect itself
    /// bounds the volume (for `eps` below the distance to the next layer).
    pub fn bounds(&self, p: DVec3, normal: DVec3, eps: f64) -> bool {
        self.winding(p + normal * eps) == 0
    }

    /// The triangles of `triangles` (over `vertices`, any surface: the volume's own or pieces
    /// of it) whose centroid bounds the volume ([`Inside::bounds`], `eps` along the triangle's
    /// normal), by index; degenerate triangles are left out. A triangle crossed by an
    /// intersection curve is kept or dropped whole, by its centroid.
    pub fn bounding_triangles(
        &self,
        vertices: &[DVec3],
        triangles: &[[u32; 3]],
        eps: f64,
    ) -> Vec<u32> {
        use rayon::prelude::*;
        (0..triangles.len() as u32)
            .into_par_iter()
            .filter(|&k| {
                let [a, b, c] = triangles[k as usize].map(|i| vertices[i as usize]);
                let n = (b - a).cross(c - a).normalize_or_zero();
                n != DVec3::ZERO && self.bounds((a + b + c) / 3.0, n, eps)
            })
            .collect()
    }

    /// The generalized winding number at `p`: the sum of the signed solid angles of the
    /// triangles seen from `p`, over `4 pi` (Van Oosterom–Strackee formula). For a closed
    /// outward mesh it is 1 inside, 0 outside (up to rounding), about 1/2 on a smooth part of
    /// the surface (meaningless exactly on it); for an open or broken mesh it degrades
    /// gracefully. `O(T)`, floating point: a cross-check for [`contains`](Inside::contains),
    /// not a replacement.
    pub fn winding_number(&self, p: DVec3) -> f64 {
        crate::winding_number(&self.tris, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d2(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn perturbed_orientation_is_never_zero_and_antisymmetric() {
        let pts = [
            d2(0.0, 0.0),
            d2(1.0, 0.0),
            d2(0.0, 1.0),
            d2(1.0, 1.0),
            d2(2.0, 2.0),
        ];
        for &a in &pts {
            for &b in &pts {
                for &q in &pts {
                    let s = orient2d_perturbed(a, b, q);
                    assert_eq!(s == Sign::Zero, a == b, "{a} {b} {q}");
                    assert_eq!(orient2d_perturbed(b, a, q), s.reversed());
                }
            }
        }
        // q on the line: the e^2 term (the second coordinate, z) decides, then the first
        assert_eq!(
            orient2d_perturbed(d2(0.0, 0.0), d2(0.0, 1.0), d2(0.0, 0.5)),
            Sign::Positive
        );
        assert_eq!(
            orient2d_perturbed(d2(0.0, 0.0), d2(1.0, 0.0), d2(0.5, 0.0)),
            Sign::Negative
        );
    }

    #[test]
    fn crossing_of_a_single_triangle() {
        // triangle in the plane x = 1, normal +x (counter-clockwise in (y, z))
        let (a, b, c) = (
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 0.0, 1.0),
        );
        assert_eq!(crosses(DVec3::new(0.0, 0.25, 0.25), a, b, c), 1);
        assert_eq!(
            crosses(DVec3::new(2.0, 0.25, 0.25), a, b, c),
            0,
            "behind the ray"
        );
        assert_eq!(
            crosses(DVec3::new(1.0, 0.25, 0.25), a, b, c),
            1,
            "on the plane: counts"
        );
        assert_eq!(
            crosses(DVec3::new(0.0, 0.25, 0.25), a, c, b),
            -1,
            "either orientation, entering"
        );
        assert_eq!(crosses(DVec3::new(0.0, 2.0, 0.25), a, b, c), 0);
        // through the vertex a = (y, z) = (0, 0): p' = (-e^2, -e^3) is outside
        assert_eq!(crosses(DVec3::new(0.0, 0.0, 0.0), a, b, c), 0);
        // through the vertex b = (1, 0): p' lies just below z = 0: outside
        assert_eq!(crosses(DVec3::new(0.0, 1.0, 0.0), a, b, c), 0);
        // through the vertex c = (0, 1): p'.y < 0: outside
        assert_eq!(crosses(DVec3::new(0.0, 0.0, 1.0), a, b, c), 0);
        // on the hypotenuse y + z = 1: p' moves to y + z < 1: inside
        assert_eq!(crosses(DVec3::new(0.0, 0.5, 0.5), a, b, c), 1);
        // a triangle parallel to the ray is never crossed
        let (d, e, f) = (
            DVec3::new(0.0, 0.5, 0.0),
            DVec3::new(2.0, 0.5, 0.0),
            DVec3::new(0.0, 0.5, 1.0),
        );
        assert_eq!(crosses(DVec3::new(-1.0, 0.5, 0.5), d, e, f), 0);
    }
}

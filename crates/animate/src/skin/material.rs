//! Material points carried by the skinning: the true path of any point of the shape.

use super::merge::{blend, normalized, skin_point, Influence};
use super::Skinned;
use geometry::mesh::Inside;
use geometry::surface::TriSurface;
use geometry::TriMesh;
use glam::{DMat4, DVec3};
use rayon::prelude::*;

/// Material points of a [`Skinned`] shape: each with its influences and its rest position, so
/// that its position at any time is its blended matrix at that time applied to the rest
/// position (see [`Skinned::carry`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Each point's influences.
    influences: Vec<Influence>,
    /// Each point's rest position (the inverse of its blended matrix at `t0` applied to it).
    rest: Vec<DVec3>,
}

impl Material {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.rest.len()
    }

    /// No points?
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// Each point's influences (joint indices into [`Skinned::joint_matrices`]).
    pub fn influences(&self) -> &[Influence] {
        &self.influences
    }

    /// Each point's rest position.
    pub fn rest(&self) -> &[DVec3] {
        &self.rest
    }

    /// The points at time `t`: `(sum_k w_k J_k(t)) x_rest`, as [`Skinned::surface`] moves its
    /// vertices (`skinned` must be the shape that made them).
    pub fn at(&self, skinned: &Skinned, t: f64) -> Vec<DVec3> {
        let j = skinned.joint_matrices(t);
        self.rest
            .par_iter()
            .zip(self.influences.par_iter())
            .map(|(&x, inf)| skin_point(&j, inf, x))
            .collect()
    }
}

/// The barycentric coordinates of `q` (a point of the triangle's plane) in `[a, b, c]`; the
/// nearest corner's for a degenerate triangle.
fn barycentric(q: DVec3, [a, b, c]: [DVec3; 3]) -> [f64; 3] {
    let (v0, v1, v2) = (b - a, c - a, q - a);
    let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
    let (d20, d21) = (v2.dot(v0), v2.dot(v1));
    let den = d00 * d11 - d01 * d01;
    if den > 1e-30 * (d00 * d11).max(f64::MIN_POSITIVE) {
        let v = ((d11 * d20 - d01 * d21) / den).clamp(0.0, 1.0);
        let w = ((d00 * d21 - d01 * d20) / den).clamp(0.0, 1.0 - v);
        return [1.0 - v - w, v, w];
    }
    let d = [a, b, c].map(|p| (p - q).length_squared());
    let k = (0..3).min_by(|&i, &j| d[i].total_cmp(&d[j])).unwrap_or(0);
    let mut out = [0.0; 3];
    out[k] = 1.0;
    out
}

/// `m^-1 p`; where `m` is singular (determinant below `1e-12` of its scale cubed), the inverse
/// of the matrix of the heaviest joint instead (a blend of rotations far apart), else `p`.
fn unblend(m: DMat4, joints: &[DMat4], inf: &Influence, p: DVec3) -> DVec3 {
    let ok = |m: &DMat4| {
        let s = m.x_axis.length() * m.y_axis.length() * m.z_axis.length();
        m.determinant().abs() > 1e-12 * s && m.is_finite()
    };
    if ok(&m) {
        return m.inverse().transform_point3(p);
    }
    let heavy = inf
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .and_then(|&(j, _)| joints.get(j as usize));
    match heavy {
        Some(jm) if ok(jm) => jm.inverse().transform_point3(p),
        _ => p,
    }
}

impl Skinned {
    /// The material points at `points` at time `t0` (inside the shape or on it), to follow
    /// with [`Material::at`].
    ///
    /// Each point takes the influences of its closest point on the surface at `t0` (the
    /// barycentric blend of that triangle's vertex influences, renormalized: see the module
    /// docs for why), and its rest position is its blended matrix at `t0` inverted and applied
    /// to it. A surface vertex given at `t0` hence comes back at any `t` as
    /// [`Skinned::surface`]`(t)`'s vertex, up to rounding.
    pub fn carry(&self, t0: f64, points: &[DVec3]) -> Material {
        let posed = self.surface(t0);
        let near = Nearest::new(&posed);
        let joints = self.joint_matrices(t0);
        let (influences, rest): (Vec<Influence>, Vec<DVec3>) = points
            .par_iter()
            .map(|&p| {
                let inf = self.influence_near(&near, p);
                let m = blend(&joints, &inf);
                (inf.clone(), unblend(m, &joints, &inf, p))
            })
            .unzip();
        Material { influences, rest }
    }

    /// The influences of the surface point `near` picks for `p` (the barycentric blend of its
    /// triangle's vertex influences, renormalized); the first vertex's for a NaN `p`.
    fn influence_near(&self, near: &Nearest<'_>, p: DVec3) -> Influence {
        let Some((k, foot)) = near.foot(p) else {
            return self.influences.first().cloned().unwrap_or_default();
        };
        let corners = self.rest.triangles[k as usize];
        let tri = near.corners(k);
        let bary = barycentric(foot, tri);
        normalized((0..3).flat_map(|c| {
            self.influences[corners[c] as usize]
                .iter()
                .map(move |&(j, w)| (j, w * bary[c]))
        }))
    }
}

/// The surface point whose influences a material point takes: its closest point on the posed
/// surface; for a point off the surface of a frame that intersects itself, its closest point on
/// the triangles that bound the volume (a triangle whose centroid, moved a little along its
/// normal, has winding number 0): a leg pressed into the body puts leg triangles inside it,
/// and the body's interior there would otherwise follow the leg.
struct Nearest<'a> {
    mesh: &'a TriMesh,
    all: Option<TriSurface>,
    /// The bounding triangles' surface and their indices in `mesh`, when `mesh` intersects
    /// itself.
    outer: Option<(TriSurface, Vec<u32>)>,
    /// Distances up to this are on the surface (`1e-9` of the bounding-box diagonal).
    on: f64,
}

impl<'a> Nearest<'a> {
    fn new(mesh: &'a TriMesh) -> Nearest<'a> {
        let (lo, hi) = mesh.bbox();
        let diagonal = (hi - lo).length();
        let all = TriSurface::new(mesh.vertices.clone(), mesh.triangles.clone()).ok();
        let outer = if geometry::mesh::self_intersections(mesh, 1).is_empty() {
            None
        } else {
            bounding(mesh, 1e-6 * diagonal)
        };
        Nearest {
            mesh,
            all,
            outer,
            on: 1e-9 * diagonal,
        }
    }

    /// The triangle and the point `p` takes its influences from (`None` for a NaN `p`).
    fn foot(&self, p: DVec3) -> Option<(u32, DVec3)> {
        let (k, q) = self.all.as_ref()?.closest_face(p).ok()?;
        match &self.outer {
            Some((outer, index)) if q.distance(p) > self.on => {
                let (j, q) = outer.closest_face(p).ok()?;
                Some((index[j as usize], q))
            }
            _ => Some((k, q)),
        }
    }

    /// The posed corners of triangle `k`.
    fn corners(&self, k: u32) -> [DVec3; 3] {
        self.mesh.triangles[k as usize].map(|i| self.mesh.vertices[i as usize])
    }
}

/// The triangles of `mesh` that bound its volume ([`Inside::bounding_triangles`]) as a
/// surface, with their indices; `None` when none does or the surface cannot be built.
fn bounding(mesh: &TriMesh, eps: f64) -> Option<(TriSurface, Vec<u32>)> {
    let index = Inside::new(mesh).bounding_triangles(&mesh.vertices, &mesh.triangles, eps);
    if index.is_empty() {
        return None;
    }
    let triangles = index.iter().map(|&k| mesh.triangles[k as usize]).collect();
    let surface = TriSurface::new(mesh.vertices.clone(), triangles).ok()?;
    Some((surface, index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barycentric_of_corners_and_centroid() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        assert_eq!(barycentric(DVec3::X, t), [0.0, 1.0, 0.0]);
        let b = barycentric(DVec3::new(1.0, 1.0, 0.0) / 3.0, t);
        assert!(b.iter().all(|&x| (x - 1.0 / 3.0).abs() < 1e-15), "{b:?}");
        // degenerate: the nearest corner
        let d = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        assert_eq!(barycentric(DVec3::X * 1.9, d), [0.0, 0.0, 1.0]);
    }
}

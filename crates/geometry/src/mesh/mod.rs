//! Closed triangle meshes: the volume `V` of the clipped tessellations.
//!
//! - [`TriMesh`]: vertices and triangles, with generated test shapes ([`TriMesh::cube`],
//!   [`TriMesh::icosphere`], [`TriMesh::torus`], [`TriMesh::l_shape`]; the solids of
//!   [`crate::polytopes`]).
//! - [`validate`]: the checks that make a mesh the boundary of a volume (closed, manifold,
//!   consistently oriented, not self-intersecting, outward, non-zero volume).
//! - [`Inside`]: exact point-in-volume queries (ray parity with exact predicates and a symbolic
//!   perturbation) and the generalized winding number.
//! - [`sample_inside`]: uniform random points in the volume; [`self_intersections`]: exact
//!   triangle–triangle intersection tests.
//!
//! Every problem with a mesh is a [`MeshError`] that names the file (when it came from one, see
//! the `mesh-io` crate) and the line, element, vertices or triangles concerned; nothing here
//! panics on bad input.

mod error;
mod inside;
mod intersect;
mod sample;
mod shapes;
mod validate;

pub use error::{MeshError, Origin, ERROR_EXAMPLES};
pub use inside::Inside;
pub use intersect::{check_self_intersections, self_intersections};
pub use sample::{rejection_sample, sample_inside, unit_f64};
pub use validate::{validate, validate_with, Checks};

use glam::DVec3;

/// A triangle mesh: vertex positions and triangles of 0-based vertex indices.
///
/// A mesh that bounds a volume has each triangle counter-clockwise seen from outside (normal
/// `(b - a) x (c - a)` pointing out); [`validate`] checks that and fixes an inward mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<DVec3>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

/// What [`validate`] found and did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshReport {
    /// The triangles were all reversed because the signed volume was negative.
    pub flipped: bool,
    /// Vertices used by no triangle: dropped (the others renumbered in order).
    pub unreferenced_vertices: usize,
    /// Triangles of zero area (exactly collinear corners), kept: indices into the triangle list
    /// (unchanged by validation).
    pub degenerate_triangles: Vec<u32>,
    /// Edge-connected components of the surface.
    pub components: usize,
    /// Enclosed volume (positive after validation).
    pub volume: f64,
    /// Human-readable notes on what was found or changed (`"inward orientation: flipped"`,
    /// dropped vertices, zero-area triangles, ...).
    pub warnings: Vec<String>,
}

impl TriMesh {
    /// A mesh from its parts, checking that every index is in range and every coordinate is
    /// admissible for the exact predicates ([`geom_predicates::check_point3`]: finite, zero or
    /// of magnitude in `[2^-120, 2^120]`).
    ///
    /// Errors: [`MeshError::InvalidCoordinate`] naming the first bad vertex and axis,
    /// [`MeshError::IndexOutOfRange`] naming the first bad triangle. An empty mesh is accepted
    /// here ([`validate`] rejects it).
    pub fn new(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<TriMesh, MeshError> {
        for (vertex, &p) in vertices.iter().enumerate() {
            if let Err((axis, e)) = geom_predicates::check_point3(p) {
                return Err(MeshError::InvalidCoordinate {
                    path: None,
                    vertex,
                    axis,
                    message: e.to_string(),
                });
            }
        }
        let n = vertices.len();
        for (triangle, t) in triangles.iter().enumerate() {
            for &index in t {
                if index as usize >= n {
                    return Err(MeshError::IndexOutOfRange {
                        path: None,
                        triangle,
                        index,
                        vertices: n,
                    });
                }
            }
        }
        Ok(TriMesh {
            vertices,
            triangles,
        })
    }

    /// Signed enclosed volume by the divergence theorem (sum of the signed tetrahedra from the
    /// bounding-box centre, [`crate::mesh_moments`]): positive for a closed outward mesh.
    ///
    /// # Panics
    /// If a triangle has an index out of range (impossible for a mesh from [`TriMesh::new`],
    /// a reader or [`validate`]; the same holds for every function taking a `&TriMesh`).
    pub fn volume(&self) -> f64 {
        if self.triangles.is_empty() {
            return 0.0;
        }
        let (lo, hi) = self.bbox();
        crate::mesh_moments(&self.vertices, &self.triangles, (lo + hi) * 0.5).volume
    }

    /// Total surface area.
    ///
    /// # Panics
    /// If a triangle has an index out of range (see [`TriMesh::volume`]).
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Axis-aligned bounding box `(min, max)` of all vertices; `(+inf, -inf)` when there are
    /// none.
    pub fn bbox(&self) -> (DVec3, DVec3) {
        self.vertices.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// The same surface with every triangle reversed (inside out).
    #[must_use]
    pub fn flipped(&self) -> TriMesh {
        TriMesh {
            vertices: self.vertices.clone(),
            triangles: self.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        }
    }
}

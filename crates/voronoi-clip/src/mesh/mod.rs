//! Closed triangle meshes: the volume `V` of the clipped tessellations.
//!
//! - [`TriMesh`]: vertices and triangles, with generated test shapes ([`TriMesh::cube`],
//!   [`TriMesh::icosphere`], [`TriMesh::torus`], [`TriMesh::l_shape`]).
//! - [`load`]: OBJ, glTF/GLB, OFF and PLY files; [`validate`]: the checks that make a mesh the
//!   boundary of a volume (closed, manifold, consistently oriented, not self-intersecting,
//!   outward, non-zero volume); [`load_validated`] does both.
//! - [`ply`]: the PLY reader, also public for the scalar vertex properties of any PLY file
//!   ([`ply::read_vertex_properties`], [`ply::for_each_vertex`]: e.g. oriented point clouds).
//! - [`Inside`]: exact point-in-volume queries (ray parity with exact predicates and a symbolic
//!   perturbation) and the generalized winding number.
//! - [`sample_inside`]: uniform random points in the volume; [`self_intersections`]: exact
//!   triangle–triangle intersection tests.
//!
//! Every problem with the input is a [`MeshError`] that names the file and the line, element,
//! vertices or triangles concerned; nothing here panics on bad input.

mod error;
mod gltf_load;
mod inside;
mod intersect;
mod obj;
mod off;
pub mod ply;
mod sample;
mod shapes;
mod text;
mod validate;

pub use error::{MeshError, Origin, ERROR_EXAMPLES};
pub use inside::Inside;
pub use intersect::{check_self_intersections, self_intersections};
pub use sample::sample_inside;
pub(crate) use sample::{rejection_sample, unit_f64};
pub use validate::{validate, validate_with, Checks};

use glam::DVec3;
use std::path::Path;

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
                    message: text::coordinate_problem(e),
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
    /// bounding-box centre, [`regularity::mesh_moments`]): positive for a closed outward mesh.
    ///
    /// # Panics
    /// If a triangle has an index out of range (impossible for a mesh from [`TriMesh::new`],
    /// [`load`] or [`validate`]; the same holds for every function taking a `&TriMesh`).
    pub fn volume(&self) -> f64 {
        if self.triangles.is_empty() {
            return 0.0;
        }
        let (lo, hi) = self.bbox();
        regularity::mesh_moments(&self.vertices, &self.triangles, (lo + hi) * 0.5).volume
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

/// Loads a triangle mesh, by the file's extension (case-insensitive):
///
/// - `.obj`: `v` and `f` lines (`f` with `i`, `i/t`, `i//n`, `i/t/n`, negative indices relative
///   to the vertices so far); polygons are fan-triangulated, everything else is ignored.
/// - `.gltf` / `.glb`: every triangle primitive (modes triangles, strip, fan) of every mesh of
///   the default scene (else the first scene; else every root node; else every mesh), node
///   transforms applied (mirroring transforms reverse the triangles), vertices with identical
///   positions merged (glTF splits them for normals and texture coordinates).
/// - `.off`: `OFF` header (also `COFF`, `NOFF`, `CNOFF`, `STOFF`; counts on the header line or
///   the next), `#` comments, polygons fan-triangulated; indices 0-based.
/// - `.ply`: `ascii`, `binary_little_endian` and `binary_big_endian`; element `vertex` with
///   properties `x y z` of any numeric type, element `face` with a list property
///   `vertex_indices` (or `vertex_index`) of any integer types, fan-triangulated; other
///   elements and properties are skipped.
///
/// The mesh is not validated (see [`validate`], [`load_validated`]); coordinates and indices
/// are checked. Errors name the file and the line (text) or element (binary).
pub fn load(path: &Path) -> Result<TriMesh, MeshError> {
    load_lines(path).map(|read| read.mesh)
}

/// A mesh as read from its file, with what the validation's messages need to point into it.
struct Read {
    mesh: TriMesh,
    /// The 1-based line of each triangle's face (text formats; empty otherwise).
    lines: Vec<u32>,
    /// The file's number of its first vertex (1 for OBJ, else 0).
    vertex_base: u32,
}

/// [`load`], keeping the lines of the faces and the file's vertex numbering.
fn load_lines(path: &Path) -> Result<Read, MeshError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let no_lines =
        |path: &Path, bytes: &[u8]| gltf_load::parse(path, bytes).map(|m| (m, Vec::new()));
    type Reader = fn(&Path, &[u8]) -> Result<(TriMesh, Vec<u32>), MeshError>;
    let reader: Reader = match ext.as_str() {
        "obj" => obj::parse,
        "off" => off::parse,
        "ply" => ply::parse,
        "gltf" | "glb" => no_lines,
        _ => {
            return Err(MeshError::Unsupported {
                path: path.to_path_buf(),
                what: if ext.is_empty() {
                    "a file without an extension (expected .obj, .gltf, .glb, .off or .ply)"
                        .to_string()
                } else {
                    format!("the extension .{ext} (expected .obj, .gltf, .glb, .off or .ply)")
                },
            })
        }
    };
    let bytes = std::fs::read(path).map_err(|e| MeshError::Io {
        path: path.to_path_buf(),
        message: error::io_reason(&e),
    })?;
    let (mesh, lines) = reader(path, &bytes).map_err(|e| e.in_file(path))?;
    if mesh.triangles.is_empty() {
        return Err(MeshError::Empty {
            path: Some(path.to_path_buf()),
        });
    }
    Ok(Read {
        mesh,
        lines,
        vertex_base: u32::from(ext == "obj"),
    })
}

/// [`load`] then [`validate`] (every check, the self-intersection test included). Every
/// error names the file; the validation's errors number the vertices as the file does (from 1
/// in OBJ, from 0 in OFF, PLY and glTF) and give the line of an offending face where the
/// format has lines (OBJ, OFF, ASCII PLY; see [`Origin`]).
pub fn load_validated(path: &Path) -> Result<(TriMesh, MeshReport), MeshError> {
    load_validated_with(path, Checks::default())
}

/// [`load_validated`] with a choice of [`Checks`] (see [`validate_with`]).
pub fn load_validated_with(
    path: &Path,
    checks: Checks,
) -> Result<(TriMesh, MeshReport), MeshError> {
    let read = load_lines(path)?;
    validate_with(read.mesh, checks)
        .map_err(|e| e.in_file(path).locate(read.vertex_base, &read.lines))
}

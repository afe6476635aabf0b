//! Closed triangle meshes: the volume `V` of the clipped tessellations.
//!
//! The mesh type and its queries ([`TriMesh`], [`validate`], [`Inside`], [`sample_inside`],
//! [`self_intersections`], [`MeshError`]) live in `geometry::mesh`, re-exported here; this
//! module keeps the readers:
//!
//! - [`load`]: OBJ, glTF/GLB, OFF and PLY files; [`load_validated`] loads and validates.
//! - [`ply`]: the PLY reader, also public for the scalar vertex properties of any PLY file
//!   ([`ply::read_vertex_properties`], [`ply::for_each_vertex`]: e.g. oriented point clouds).
//!
//! Every problem with the input is a [`MeshError`] that names the file and the line, element,
//! vertices or triangles concerned; nothing here panics on bad input.

mod gltf_load;
mod obj;
mod off;
pub mod ply;
mod text;

pub use geometry::mesh::*;

use std::path::Path;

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
        message: io_reason(&e),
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

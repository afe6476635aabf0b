//! Every reader and writer of files in the workspace, shared by `vcvt`, `xtask`, the fuzz
//! targets and later `animate`. Every error names the file and the line (text formats) or the
//! element (binary formats); nothing here panics on bad input.
//!
//! - Triangle meshes: [`load`] (OBJ, OFF, PLY, glTF/GLB by the extension) and
//!   [`load_validated`] (load, then `geometry`'s validation, with errors pointing at the file's
//!   lines); [`ply`] also reads the scalar vertex properties of any PLY file
//!   ([`ply::read_vertex_properties`], [`ply::for_each_vertex`]: e.g. oriented point clouds).
//! - Skinning and animation data of a glTF: [`gltf_skin`] (nodes, skins, skinned
//!   primitives, animations; plain data, evaluated by `animate::skin`).
//! - Points files: [`xyz`] (`x y z` or `x y` a line, as `vcvt` reads sites).
//! - Oriented point clouds (points with normals): [`points`] (PLY, `.xyz`).
//! - Polygon files (`vcvt --polygon`): [`read_polygon`] (the vertices and their lines; the
//!   polygon type and its validation are `voronoi_clip::clip2`'s).
//! - The per-cell CSV of `vcvt clip --out`: [`cells_csv`] (its reader and [`CSV_HEADER`]).
//! - Every writer: [`write`] (the per-cell CSV, VTU polyhedra and polygons, OBJ groups of
//!   clipped cells, points files), over `tessellation`'s cell types; [`write::WriteError`]
//!   names the file.
//!
//! The mesh type and its errors are `geometry`'s ([`TriMesh`], [`MeshError`]); the cell types
//! are `tessellation`'s.

/// In a test module with a `parse(&str)`: `fn line_error(s) -> (line, problem, message)`, the
/// `$error::Line { line, problem, .. }` that parsing `s` must give, and its message.
#[cfg(test)]
macro_rules! line_error_fn {
    ($error:ident, $problem:ty) => {
        /// The line, problem and message of a parse that must fail on a line.
        fn line_error(s: &str) -> (usize, $problem, String) {
            match parse(s) {
                Err(e @ $error::Line { .. }) => {
                    let msg = e.to_string();
                    let $error::Line { line, problem, .. } = e else {
                        unreachable!()
                    };
                    (line, problem, msg)
                }
                other => panic!("expected a line error for {s:?}, got {other:?}"),
            }
        }
    };
}
#[cfg(test)]
pub(crate) use line_error_fn;

pub mod cells_csv;
mod gltf_load;
pub mod gltf_skin;
mod obj;
mod off;
pub mod ply;
pub mod points;
mod polygon;
pub mod poses_csv;
mod text;
pub mod write;
pub mod xyz;

pub use cells_csv::CSV_HEADER;
pub use polygon::{parse_polygon, read_polygon, PolygonFile};

use geometry::mesh::{validate_with, Checks, MeshReport};
use geometry::{MeshError, TriMesh};
use std::path::Path;

/// The operating system's message without the " (os error N)" suffix.
pub fn io_reason(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.rfind(" (os error ") {
        Some(k) if s.ends_with(')') => s[..k].to_string(),
        _ => s,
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
/// The mesh is not validated (see [`geometry::mesh::validate`], [`load_validated`]); coordinates and indices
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

/// [`load`] then [`geometry::mesh::validate`] (every check, the self-intersection test included). Every
/// error names the file; the validation's errors number the vertices as the file does (from 1
/// in OBJ, from 0 in OFF, PLY and glTF) and give the line of an offending face where the
/// format has lines (OBJ, OFF, ASCII PLY; see [`geometry::mesh::Origin`]).
pub fn load_validated(path: &Path) -> Result<(TriMesh, MeshReport), MeshError> {
    load_validated_with(path, Checks::default())
}

/// [`load_validated`] with a choice of [`Checks`] (see [`geometry::mesh::validate_with`]).
pub fn load_validated_with(
    path: &Path,
    checks: Checks,
) -> Result<(TriMesh, MeshReport), MeshError> {
    let read = load_lines(path)?;
    validate_with(read.mesh, checks)
        .map_err(|e| e.in_file(path).locate(read.vertex_base, &read.lines))
}

//! Wavefront OBJ: `v` and `f` lines.
//!
//! Read directly (not through `tobj`, which splits the vertices per object/group and reports
//! no line numbers): vertex indices stay global, so that groups sharing vertices stay
//! connected and unreferenced vertices are counted, and every error names its line.

use crate::text::{self, fields, lines, parse_i64, point_fields, show, strip_comment};
use geometry::{MeshError, TriMesh};
use std::path::Path;

/// Parses OBJ text (see [`crate::load`]): the mesh and the 1-based line of each triangle's
/// face.
pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<(TriMesh, Vec<u32>), MeshError> {
    let err = |line: usize, message: String| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut vertices = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // The line of each triangle, for the deferred check of forward references and for the
    // validation's messages.
    let mut tri_line: Vec<u32> = Vec::new();
    let mut poly: Vec<u32> = Vec::with_capacity(8);
    let mut joined: Vec<u8> = Vec::new();
    let mut start_line = 0usize;
    let mut pending = false;
    for (number, raw) in lines(bytes) {
        // `\` at the end of a line continues it on the next.
        let content: &[u8] = if pending || raw.ends_with(b"\\") {
            if !pending {
                joined.clear();
                start_line = number;
            }
            match raw.strip_suffix(b"\\") {
                Some(head) => {
                    joined.extend_from_slice(head);
                    joined.push(b' ');
                    pending = true;
                    continue;
                }
                None => {
                    joined.extend_from_slice(raw);
                    pending = false;
                    &joined
                }
            }
        } else {
            start_line = number;
            raw
        };
        let line = start_line;
        let mut it = fields(strip_comment(content));
        let Some(keyword) = it.next() else { continue };
        match keyword {
            b"v" => {
                let f: Vec<&[u8]> = it.take(3).collect();
                let p = point_fields(&f).map_err(|m| err(line, m))?;
                vertices.push(p);
            }
            b"f" | b"fo" => {
                poly.clear();
                for field in it {
                    let head = field.split(|&b| b == b'/').next().unwrap_or(field);
                    let i = parse_i64(head).map_err(|_| {
                        err(line, format!("'{}' is not a vertex reference", show(field)))
                    })?;
                    let index = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        let k = vertices.len() as i64 + i;
                        if k < 0 {
                            return Err(err(
                                line,
                                format!(
                                    "relative vertex index {i} reaches before the first vertex ({} defined so far)",
                                    vertices.len()
                                ),
                            ));
                        }
                        k
                    } else {
                        return Err(err(
                            line,
                            "vertex index 0 (OBJ indices start at 1)".to_string(),
                        ));
                    };
                    let index = u32::try_from(index)
                        .map_err(|_| err(line, format!("vertex index {i} is too large")))?;
                    poly.push(index);
                }
                if poly.len() < 3 {
                    return Err(err(
                        line,
                        format!("a face needs at least 3 vertices, found {}", poly.len()),
                    ));
                }
                let before = triangles.len();
                text::fan(&poly, &mut triangles);
                let l = u32::try_from(line).unwrap_or(u32::MAX);
                tri_line.resize(tri_line.len() + (triangles.len() - before), l);
            }
            // vt, vn, vp, g, o, s, usemtl, mtllib, l, p, curves ...: not part of the surface.
            _ => {}
        }
    }
    if pending {
        return Err(err(
            start_line,
            "the last line ends with a line continuation `\\`".to_string(),
        ));
    }
    let n = vertices.len();
    for (t, tri) in triangles.iter().enumerate() {
        if let Some(&bad) = tri.iter().find(|&&i| i as usize >= n) {
            return Err(err(
                tri_line[t] as usize,
                format!(
                    "vertex index {} is out of range: the file has {n} vertices",
                    u64::from(bad) + 1
                ),
            ));
        }
    }
    Ok((
        TriMesh {
            vertices,
            triangles,
        },
        tri_line,
    ))
}

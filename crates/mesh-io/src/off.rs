//! Object File Format (OFF, Geomview / Princeton benchmark), ASCII.
//!
//! ```text
//! OFF                 # header keyword (optional; COFF, NOFF, CNOFF, STOFF ... accepted)
//! 8 6 0               # vertices, faces, edges (may follow the keyword on its line)
//! x y z [extra ...]   # one vertex a line (colours, normals ... ignored)
//! n i1 ... in [rgb]   # one face a line, 0-based indices (trailing colour ignored)
//! ```
//! `#` starts a comment, blank lines are ignored. Polygons are fan-triangulated.

use crate::text::{self, fields, lines, parse_i64, point_fields, show, strip_comment};
use geometry::{MeshError, TriMesh};
use std::path::Path;

/// The non-empty records (comment-stripped fields) of the text, with the line of the last one.
struct Records<'a, I: Iterator<Item = (usize, Vec<&'a [u8]>)>> {
    it: I,
    last_line: usize,
}

impl<'a, I: Iterator<Item = (usize, Vec<&'a [u8]>)>> Records<'a, I> {
    fn next(&mut self) -> Option<(usize, Vec<&'a [u8]>)> {
        let r = self.it.next();
        if let Some((n, _)) = &r {
            self.last_line = *n;
        }
        r
    }
}

/// A parse error at `line` of `path`.
fn err(path: &Path, line: usize, message: String) -> MeshError {
    MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// Parses OFF text (see [`crate::load`]): the mesh and the 1-based line of each triangle's
/// face.
pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<(TriMesh, Vec<u32>), MeshError> {
    let mut rec = Records {
        it: lines(bytes).filter_map(|(n, l)| {
            let f: Vec<&[u8]> = fields(strip_comment(l)).collect();
            (!f.is_empty()).then_some((n, f))
        }),
        last_line: 0,
    };
    let (counts_line, counts) = header(path, &mut rec)?;
    let (nv, nf) = counts_of(path, counts_line, &counts)?;
    let mut vertices = Vec::with_capacity(nv.min(1 << 24));
    for k in 0..nv {
        let Some((line, f)) = rec.next() else {
            return Err(err(
                path,
                rec.last_line.max(counts_line),
                format!(
                    "the file ends after {k} of the {nv} vertices declared on line {counts_line}"
                ),
            ));
        };
        vertices.push(point_fields(&f).map_err(|m| err(path, line, m))?);
    }
    let mut triangles = Vec::with_capacity(nf.min(1 << 24) * 2);
    let mut tri_line: Vec<u32> = Vec::with_capacity(triangles.capacity());
    let mut poly: Vec<u32> = Vec::with_capacity(8);
    for k in 0..nf {
        let Some((line, f)) = rec.next() else {
            return Err(err(
                path,
                rec.last_line.max(counts_line),
                format!("the file ends after {k} of the {nf} faces declared on line {counts_line}"),
            ));
        };
        face(&f, nv, &mut poly).map_err(|m| err(path, line, m))?;
        text::fan(&poly, &mut triangles);
        let l = u32::try_from(line).unwrap_or(u32::MAX);
        tri_line.resize(triangles.len(), l);
    }
    if let Some((line, f)) = rec.next() {
        return Err(err(
            path,
            line,
            format!(
                "unexpected data '{}' after the {nf} faces declared on line {counts_line}",
                show(f[0])
            ),
        ));
    }
    Ok((
        TriMesh {
            vertices,
            triangles,
        },
        tri_line,
    ))
}

/// The header keyword, then the counts' record (on the keyword's line or the next record).
fn header<'a, I: Iterator<Item = (usize, Vec<&'a [u8]>)>>(
    path: &Path,
    rec: &mut Records<'a, I>,
) -> Result<(usize, Vec<&'a [u8]>), MeshError> {
    let Some((first_line, first)) = rec.next() else {
        return Err(err(
            path,
            1,
            "empty file: expected the OFF header".to_string(),
        ));
    };
    let keyword = first[0];
    if parse_i64(keyword).is_ok() {
        return Ok((first_line, first)); // no keyword: the counts come first
    }
    if !keyword.ends_with(b"OFF") {
        return Err(err(
            path,
            first_line,
            format!("expected the OFF header, found '{}'", show(keyword)),
        ));
    }
    let unsupported = |what: String| MeshError::Unsupported {
        path: path.to_path_buf(),
        what,
    };
    if !is_3d_prefix(&keyword[..keyword.len() - 3]) {
        return Err(unsupported(format!(
            "OFF variant '{}' (only 3D OFF, COFF, NOFF, CNOFF, STOFF ...)",
            show(keyword)
        )));
    }
    if first
        .get(1)
        .is_some_and(|f| f.eq_ignore_ascii_case(b"BINARY"))
    {
        return Err(unsupported("binary OFF".to_string()));
    }
    if first.len() > 1 {
        return Ok((first_line, first[1..].to_vec()));
    }
    rec.next().ok_or_else(|| {
        err(
            path,
            first_line,
            "the file ends after the header: expected the counts `vertices faces edges`"
                .to_string(),
        )
    })
}

/// The vertex and face counts of the counts' record (the edge count checked and ignored).
fn counts_of(path: &Path, line: usize, counts: &[&[u8]]) -> Result<(usize, usize), MeshError> {
    if counts.len() < 2 || counts.len() > 3 {
        return Err(err(
            path,
            line,
            format!(
                "expected the counts `vertices faces [edges]`, found {} fields",
                counts.len()
            ),
        ));
    }
    let count = |f: &[u8], what: &str| -> Result<usize, MeshError> {
        let k = parse_i64(f).map_err(|m| err(path, line, format!("{what} count: {m}")))?;
        usize::try_from(k)
            .ok()
            .filter(|&k| k <= u32::MAX as usize)
            .ok_or_else(|| err(path, line, format!("{what} count {k} is out of range")))
    };
    let nv = count(counts[0], "vertex")?;
    let nf = count(counts[1], "face")?;
    if let Some(&e) = counts.get(2) {
        count(e, "edge")?;
    }
    Ok((nv, nf))
}

/// One face record `n i1 ... in [colour]` into `poly` (0-based indices below `nv`).
fn face(f: &[&[u8]], nv: usize, poly: &mut Vec<u32>) -> Result<(), String> {
    let n = parse_i64(f[0]).map_err(|m| format!("face size: {m}"))?;
    if n < 3 {
        return Err(format!("a face needs at least 3 vertices, found {n}"));
    }
    let n = n as usize;
    if f.len() < n + 1 {
        return Err(format!(
            "a face of {n} vertices needs {n} indices, found {}",
            f.len() - 1
        ));
    }
    poly.clear();
    for field in &f[1..=n] {
        let i = parse_i64(field)?;
        if i < 0 || i as usize >= nv {
            return Err(format!(
                "vertex index {i} is out of range: the file has {nv} vertices (0-based indices)"
            ));
        }
        poly.push(i as u32);
    }
    Ok(())
}

/// Is `prefix` (before `OFF`) one of the 3D variants: optional `ST`, `C`, `N` in this order
/// (texture coordinates, colours, normals)?
fn is_3d_prefix(prefix: &[u8]) -> bool {
    let rest = prefix.strip_prefix(b"ST").unwrap_or(prefix);
    let rest = rest.strip_prefix(b"C").unwrap_or(rest);
    let rest = rest.strip_prefix(b"N").unwrap_or(rest);
    rest.is_empty()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_variants() {
        for ok in ["", "C", "N", "CN", "ST", "STC", "STCN"] {
            assert!(is_3d_prefix(ok.as_bytes()), "{ok}");
        }
        for bad in ["4", "n", "NC", "X", "4C"] {
            assert!(!is_3d_prefix(bad.as_bytes()), "{bad}");
        }
        let m = parse(
            Path::new("t.off"),
            b"COFF 3 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2\n",
        )
        .unwrap();
        assert_eq!(m.0.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.1, vec![5], "the face's line");
        let m = parse(Path::new("t.off"), b"3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 2 1\n").unwrap();
        assert_eq!(m.0.triangles, vec![[0, 2, 1]], "no keyword");
        assert!(matches!(
            parse(Path::new("t.off"), b"4OFF\n"),
            Err(MeshError::Unsupported { .. })
        ));
    }
}

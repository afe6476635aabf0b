//! Polygon files (`vcvt --polygon`, `docs/vcvt-cli.md`): one `x y` vertex per line (whitespace
//! separated), `#` starts a comment, blank lines are skipped; either orientation, the closing
//! edge implicit. The polygon itself (validation, orientation) is `voronoi_clip::clip2`'s
//! `Polygon`; this module only reads the vertices, keeping the line of each so that a
//! validation error can name it.

use geometry::MeshError;
use glam::DVec2;
use std::path::Path;

/// The vertices of a polygon file, in file order, with the 1-based line of each.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolygonFile {
    /// The vertices.
    pub vertices: Vec<DVec2>,
    /// The line of each vertex.
    pub lines: Vec<usize>,
}

/// Reads a polygon file (see the module documentation). Errors: the file cannot be read
/// ([`MeshError::Io`], displayed `cannot read PATH: REASON`), a line is not two numbers
/// ([`MeshError::Parse`], `PATH:LINE: problem`). The vertices are not validated.
pub fn read_polygon(path: &Path) -> Result<PolygonFile, MeshError> {
    let text = std::fs::read_to_string(path).map_err(|e| MeshError::Io {
        path: path.to_path_buf(),
        message: crate::io_reason(&e),
    })?;
    parse_polygon(&text).map_err(|(line, message)| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    })
}

/// Parses the text of a polygon file; an error is the 1-based line and what is wrong.
pub fn parse_polygon(text: &str) -> Result<PolygonFile, (usize, String)> {
    let mut file = PolygonFile::default();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != 2 {
            return Err((
                k + 1,
                format!(
                    "expected two numbers `x y`, found {} field(s): `{line}`",
                    fields.len()
                ),
            ));
        }
        let mut c = [0.0; 2];
        for (i, f) in fields.iter().enumerate() {
            c[i] = f
                .parse::<f64>()
                .map_err(|_| (k + 1, format!("`{f}` is not a number")))?;
        }
        file.vertices.push(DVec2::new(c[0], c[1]));
        file.lines.push(k + 1);
    }
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertices_with_their_lines() {
        let f = parse_polygon("# a square\n0 0\n1 0   # comment\n\n1 1\r\n0 1e-3\n").unwrap();
        assert_eq!(
            f.vertices,
            [DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::new(0.0, 1e-3)]
        );
        assert_eq!(f.lines, [2, 3, 5, 6]);
    }

    #[test]
    fn errors_name_the_line() {
        assert_eq!(
            parse_polygon("0 0\n1 x\n"),
            Err((2, "`x` is not a number".to_string()))
        );
        assert_eq!(
            parse_polygon("0 0\n\n1 0 2\n"),
            Err((
                3,
                "expected two numbers `x y`, found 3 field(s): `1 0 2`".to_string()
            ))
        );
        let path = Path::new("/nonexistent/polygon.txt");
        let e = read_polygon(path).unwrap_err();
        assert!(matches!(&e, MeshError::Io { .. }), "{e:?}");
        assert!(
            e.to_string()
                .starts_with("cannot read /nonexistent/polygon.txt: "),
            "{e}"
        );
        assert!(!e.to_string().contains("os error"), "{e}");
    }
}

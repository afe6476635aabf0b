//! Oriented point clouds (points with normals, e.g. for an implicit surface reconstruction):
//! [`read_points`] by the extension, PLY ([`parse_ply`]) and `.xyz` ([`parse_xyz`]).
//!
//! - PLY ([`parse_ply`]): `ascii`, `binary_little_endian` and `binary_big_endian`; the element
//!   `vertex` must have the properties `x y z nx ny nz`, of any scalar type (`float` and
//!   `double` in practice), in any order; other properties (colours, confidence, lists) and
//!   other elements (faces, ...) are skipped. ASCII bodies have one element instance a line.
//!   The reading is this crate's PLY reader ([`crate::ply::for_each_vertex`]).
//! - `.xyz` ([`parse_xyz`]): one point a line, `x y z nx ny nz` separated by white space;
//!   further numbers on a line are ignored; empty lines and lines starting with `#` skipped.
//!   (Not [`crate::xyz`]'s sites format: six or more numbers a line, whole-line comments only.)
//!
//! Every problem is a [`PointsError`] naming the file and the 1-based line (text) or the
//! element (binary, e.g. `vertex 17`). Nothing here panics on bad input. [`PointsError`] also
//! has the variants a consumer of a cloud reports (`implicit-clip`'s reconstruction:
//! [`PointsError::BadPoint`], [`PointsError::BadParameter`]).

use crate::ply;
use geometry::MeshError;
use glam::DVec3;
use std::fmt;
use std::path::{Path, PathBuf};

/// Why a point cloud could not be read or reconstructed.
#[derive(Clone, Debug, PartialEq)]
pub enum PointsError {
    /// The file could not be read at all.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The file is of a kind or uses a feature these readers do not read.
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported.
        what: String,
    },
    /// A line of a text file (`.xyz`, an ASCII PLY body, a PLY header) is malformed.
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A malformed element of a binary PLY body.
    Invalid {
        /// The file.
        path: PathBuf,
        /// The element, e.g. `vertex 17`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// The cloud has no points.
    Empty {
        /// The file, if the cloud was read from one.
        path: Option<PathBuf>,
    },
    /// A point of a cloud given to the reconstruction is unusable (non-finite position or
    /// normal, zero normal), or the points and normals differ in number.
    BadPoint {
        /// 0-based point index.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// A reconstruction parameter is out of range, or the cloud is degenerate for it.
    BadParameter {
        /// What is wrong.
        message: String,
    },
}

impl fmt::Display for PointsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PointsError::Io { path, message } => write!(f, "{}: {message}", path.display()),
            PointsError::Unsupported { path, what } => {
                write!(f, "{}: unsupported: {what}", path.display())
            }
            PointsError::Parse {
                path,
                line,
                message,
            } => write!(f, "{}:{line}: {message}", path.display()),
            PointsError::Invalid {
                path,
                element,
                message,
            } => write!(f, "{}: {element}: {message}", path.display()),
            PointsError::Empty { path: Some(path) } => {
                write!(f, "{}: the point cloud has no points", path.display())
            }
            PointsError::Empty { path: None } => write!(f, "the point cloud has no points"),
            PointsError::BadPoint { index, message } => write!(f, "point {index}: {message}"),
            PointsError::BadParameter { message } => {
                write!(f, "point reconstruction: {message}")
            }
        }
    }
}

impl std::error::Error for PointsError {}

/// Points with normals (outward for a reconstruction), index by index.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OrientedPoints {
    /// Positions.
    pub points: Vec<DVec3>,
    /// Normals, as read (not necessarily unit length).
    pub normals: Vec<DVec3>,
}

impl OrientedPoints {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// No points?
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Box `(min, max)` of the points; `(+inf, -inf)` without points.
    pub fn bbox(&self) -> (DVec3, DVec3) {
        self.points.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }
}

/// Reads an oriented point cloud by the file's extension (case-insensitive): `.ply`
/// ([`parse_ply`]) or `.xyz` ([`parse_xyz`]).
pub fn read_points(path: &Path) -> Result<OrientedPoints, PointsError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let parse: fn(&Path, &[u8]) -> Result<OrientedPoints, PointsError> = match ext.as_str() {
        "ply" => parse_ply,
        "xyz" => parse_xyz,
        _ => {
            return Err(PointsError::Unsupported {
                path: path.to_path_buf(),
                what: format!("the extension {ext:?} (expected .ply or .xyz)"),
            })
        }
    };
    let bytes = std::fs::read(path).map_err(|e| PointsError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    parse(path, &bytes)
}

/// Parses an `.xyz` file's bytes (`path` names it in errors): `x y z nx ny nz` a line.
pub fn parse_xyz(path: &Path, bytes: &[u8]) -> Result<OrientedPoints, PointsError> {
    let err = |line: usize, message: String| PointsError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut cloud = OrientedPoints::default();
    for (k, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = k + 1;
        let text = std::str::from_utf8(raw).map_err(|_| err(line, "not UTF-8 text".into()))?;
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let mut v = [0.0f64; 6];
        let mut found = 0;
        for (slot, token) in v.iter_mut().zip(text.split_whitespace()) {
            *slot = token
                .parse::<f64>()
                .map_err(|_| err(line, format!("{token:?} is not a number")))?;
            found += 1;
        }
        if found < 6 {
            return Err(err(
                line,
                format!("expected 6 numbers (x y z nx ny nz), found {found}"),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(err(
                line,
                format!("value {} ({}) is not finite", i + 1, v[i]),
            ));
        }
        cloud.points.push(DVec3::new(v[0], v[1], v[2]));
        cloud.normals.push(DVec3::new(v[3], v[4], v[5]));
    }
    if cloud.is_empty() {
        return Err(PointsError::Empty {
            path: Some(path.to_path_buf()),
        });
    }
    Ok(cloud)
}

/// The names of the six vertex properties a cloud needs.
const NEEDED: [&str; 6] = ["x", "y", "z", "nx", "ny", "nz"];

/// Parses a PLY file's bytes (`path` names it in errors); see the [module docs](self). The
/// reading is [`ply::for_each_vertex`]'s; its errors keep their file and
/// line or element ([`PointsError::Parse`], [`PointsError::Invalid`]).
pub fn parse_ply(path: &Path, bytes: &[u8]) -> Result<OrientedPoints, PointsError> {
    let mut cloud = OrientedPoints::default();
    let count = ply::for_each_vertex(path, bytes, &NEEDED, |_, v| {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("{} = {} is not finite", NEEDED[i], v[i]));
        }
        cloud.points.push(DVec3::new(v[0], v[1], v[2]));
        cloud.normals.push(DVec3::new(v[3], v[4], v[5]));
        Ok(())
    })
    .map_err(|e| from_mesh_error(path, e))?;
    if count == 0 {
        return Err(PointsError::Empty {
            path: Some(path.to_path_buf()),
        });
    }
    Ok(cloud)
}

/// The [`PointsError`] of a PLY reading error, keeping its file, line or element and message.
fn from_mesh_error(path: &Path, e: MeshError) -> PointsError {
    match e {
        MeshError::Io { path, message } => PointsError::Io { path, message },
        MeshError::Parse {
            path,
            line,
            message,
        } => PointsError::Parse {
            path,
            line,
            message,
        },
        MeshError::Invalid {
            path,
            element,
            message,
        } => PointsError::Invalid {
            path,
            element,
            message,
        },
        MeshError::Unsupported { path, what } => PointsError::Unsupported { path, what },
        // (not produced by the PLY reader)
        other => PointsError::Unsupported {
            path: path.to_path_buf(),
            what: other.to_string(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("test.ply")
    }

    #[test]
    fn ply_ascii_any_order_extra_properties() {
        let text = "ply\nformat ascii 1.0\ncomment hi\nelement camera 1\nproperty float a\n\
                    element vertex 2\nproperty double nz\nproperty float x\nproperty uchar red\n\
                    property float y\nproperty list uchar int idx\nproperty float z\n\
                    property float nx\nproperty float ny\nelement face 0\n\
                    property list uchar int vertex_indices\nend_header\n7\n\
                    1 0.5 255 0.25 2 9 9 0.125 0 0\n-1 1 0 2 0 3 0 0\n";
        let c = parse_ply(p(), text.as_bytes()).unwrap();
        assert_eq!(
            c.points,
            vec![DVec3::new(0.5, 0.25, 0.125), DVec3::new(1.0, 2.0, 3.0)]
        );
        assert_eq!(
            c.normals,
            vec![DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, 0.0, -1.0)]
        );
    }

    fn binary(little: bool) -> Vec<u8> {
        let fmt = if little {
            "binary_little_endian"
        } else {
            "binary_big_endian"
        };
        let mut b = format!(
            "ply\r\nformat {fmt} 1.0\r\nelement junk 2\r\nproperty list uchar short l\r\n\
             element vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty double z\r\n\
             property int conf\r\nproperty float nx\r\nproperty float ny\r\nproperty float nz\r\n\
             end_header\r\n"
        )
        .into_bytes();
        let f = |b: &mut Vec<u8>, x: f32| {
            b.extend(if little {
                x.to_le_bytes()
            } else {
                x.to_be_bytes()
            })
        };
        // junk: lists of 1 and 0 shorts
        b.extend([1u8, 0, 0, 0]);
        for k in 0..2 {
            let k = k as f32;
            f(&mut b, 1.0 + k);
            f(&mut b, 2.0);
            let z = 3.0f64 + f64::from(k);
            b.extend(if little {
                z.to_le_bytes()
            } else {
                z.to_be_bytes()
            });
            b.extend([0u8; 4]);
            f(&mut b, 0.0);
            f(&mut b, 1.0);
            f(&mut b, 0.0);
        }
        b
    }

    #[test]
    fn ply_binary_both_endians() {
        for little in [true, false] {
            let c = parse_ply(p(), &binary(little)).unwrap();
            assert_eq!(
                c.points,
                vec![DVec3::new(1.0, 2.0, 3.0), DVec3::new(2.0, 2.0, 4.0)]
            );
            assert_eq!(c.normals, vec![DVec3::Y, DVec3::Y]);
        }
    }

    #[test]
    fn ply_errors_name_the_place() {
        let mut b = binary(true);
        b.truncate(b.len() - 3);
        // (the declared count no longer fits: said at the header's line, with the count)
        let e = parse_ply(p(), &b).unwrap_err();
        assert!(matches!(e, PointsError::Parse { .. }), "{e}");
        assert!(
            e.to_string().contains(
                "element vertex declares 2 instances, but the body has room for at most 1"
            ),
            "{e}"
        );
        let e = parse_ply(
            p(),
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
        )
        .unwrap_err();
        assert!(matches!(e, PointsError::Parse { line: 3, .. }), "{e}");
        assert!(e.to_string().contains("no property y"), "{e}");
        let text = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
                    property float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
                    end_header\n0 0 0 1 0 0\n0 0 zz 1 0 0\n";
        let e = parse_ply(p(), text.as_bytes()).unwrap_err();
        assert!(matches!(e, PointsError::Parse { line: 12, .. }), "{e}");
        let e = parse_ply(p(), b"plx\n").unwrap_err();
        assert!(matches!(e, PointsError::Parse { line: 1, .. }), "{e}");
        let e = parse_ply(p(), b"ply\nformat ascii 1.0\n").unwrap_err();
        assert!(e.to_string().contains("end_header"), "{e}");
    }

    #[test]
    fn xyz() {
        let q = Path::new("a.xyz");
        let c = parse_xyz(q, b"# comment\n1 2 3 0 0 1\n\n4 5 6 1 0 0 99\n").unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c.points[1], DVec3::new(4.0, 5.0, 6.0));
        let e = parse_xyz(q, b"1 2 3 0 0 1\n1 2 3\n").unwrap_err();
        assert!(matches!(e, PointsError::Parse { line: 2, .. }), "{e}");
        let e = parse_xyz(q, b"1 2 3 0 0 nan\n").unwrap_err();
        assert!(matches!(e, PointsError::Parse { line: 1, .. }), "{e}");
        assert!(matches!(
            parse_xyz(q, b"\n"),
            Err(PointsError::Empty { .. })
        ));
        assert!(matches!(
            read_points(Path::new("nope.abc")),
            Err(PointsError::Unsupported { .. })
        ));
        assert!(matches!(
            read_points(Path::new("/nonexistent/x.xyz")),
            Err(PointsError::Io { .. })
        ));
    }
}

//! [`MeshError`]: why a mesh could not be loaded or is not a valid volume boundary.

use std::fmt;
use std::path::{Path, PathBuf};

/// How many offending edges, triangles or pairs an error keeps (its `count` has them all).
pub const ERROR_EXAMPLES: usize = 8;

/// Why a mesh file could not be read, or why a mesh does not bound a volume.
///
/// Every variant names where the problem is: the file (`path`; `None` for a mesh built in
/// memory and never loaded), the 1-based line (text formats), the element (binary formats,
/// glTF), or the vertices and triangles (0-based indices into the mesh's vertex and triangle
/// lists *as loaded*, i.e. before [`validate`](super::validate) drops unreferenced vertices;
/// an OBJ vertex `k` is vertex `k - 1` here). The `Display` text is one line and starts with the
/// file, e.g. `bunny.obj: the surface is not closed: 223 boundary edges ...`.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// The file could not be read at all.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// A line of a text file (OBJ, OFF, ASCII PLY or a PLY header, glTF JSON) is malformed.
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A malformed element of a binary file or of a glTF document (no line to name).
    Invalid {
        /// The file.
        path: PathBuf,
        /// The element, e.g. `face 17` or `mesh 0 primitive 2`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// The file is of a kind or uses a feature this loader does not read.
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported.
        what: String,
    },
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
        /// 0-based triangle index.
        triangle: usize,
        /// The offending vertex index (0-based).
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A vertex coordinate is NaN, infinite, or outside the exact predicates' range
    /// ([`geom_predicates::check_point3`]).
    InvalidCoordinate {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
        /// 0-based vertex index.
        vertex: usize,
        /// Axis of the coordinate (0 = x).
        axis: usize,
        /// What is wrong with it.
        message: String,
    },
    /// The mesh has no triangles.
    Empty {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
    },
    /// The surface is not closed: edges used by one triangle only.
    OpenBoundary {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
        /// Number of boundary edges.
        count: usize,
        /// The first few boundary edges (smallest vertex indices first), as `[from, to]` in
        /// the direction of the triangle that uses them.
        first: Vec<[u32; 2]>,
    },
    /// Edges shared by more than two triangles.
    NonManifold {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
        /// Number of such edges.
        count: usize,
        /// The first few of them, `[a, b]` with `a < b`.
        first: Vec<[u32; 2]>,
    },
    /// Neighbouring triangles with opposite orientations: an edge used twice in the same
    /// direction.
    InconsistentOrientation {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
        /// Number of such edges.
        count: usize,
        /// The first few of them, `[from, to]` as both triangles use them.
        first: Vec<[u32; 2]>,
    },
    /// The closed surface encloses no volume (within rounding).
    ZeroVolume {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
        /// The signed volume computed.
        volume: f64,
    },
    /// Triangles that intersect each other (see [`self_intersections`](super::self_intersections)).
    SelfIntersection {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
        /// The intersecting pairs found, `[i, j]` with `i < j`.
        pairs: Vec<[u32; 2]>,
    },
}

impl MeshError {
    /// The file the error is about, if any.
    pub fn path(&self) -> Option<&Path> {
        match self {
            MeshError::Io { path, .. }
            | MeshError::Parse { path, .. }
            | MeshError::Invalid { path, .. }
            | MeshError::Unsupported { path, .. } => Some(path),
            MeshError::IndexOutOfRange { path, .. }
            | MeshError::InvalidCoordinate { path, .. }
            | MeshError::Empty { path }
            | MeshError::OpenBoundary { path, .. }
            | MeshError::NonManifold { path, .. }
            | MeshError::InconsistentOrientation { path, .. }
            | MeshError::ZeroVolume { path, .. }
            | MeshError::SelfIntersection { path, .. } => path.as_deref(),
        }
    }

    /// The same error naming `file`, if it names no file yet.
    #[must_use]
    pub fn in_file(mut self, file: &Path) -> MeshError {
        match &mut self {
            MeshError::Io { .. }
            | MeshError::Parse { .. }
            | MeshError::Invalid { .. }
            | MeshError::Unsupported { .. } => {}
            MeshError::IndexOutOfRange { path, .. }
            | MeshError::InvalidCoordinate { path, .. }
            | MeshError::Empty { path }
            | MeshError::OpenBoundary { path, .. }
            | MeshError::NonManifold { path, .. }
            | MeshError::InconsistentOrientation { path, .. }
            | MeshError::ZeroVolume { path, .. }
            | MeshError::SelfIntersection { path, .. } => {
                if path.is_none() {
                    *path = Some(file.to_path_buf());
                }
            }
        }
        self
    }
}

/// `[a, b], [c, d]` as `a-b, c-d` with `...` when `count` exceeds the examples.
fn edges(first: &[[u32; 2]], count: usize) -> String {
    let mut s = first
        .iter()
        .map(|[a, b]| format!("{a}-{b}"))
        .collect::<Vec<_>>()
        .join(", ");
    if count > first.len() {
        s += ", ...";
    }
    s
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let MeshError::Io { path, message } = self {
            return write!(f, "cannot read {}: {message}", path.display());
        }
        match self.path() {
            Some(p) => write!(f, "{}", p.display())?,
            None => write!(f, "mesh")?,
        }
        match self {
            MeshError::Io { .. } => Ok(()),
            MeshError::Parse { line, message, .. } => write!(f, ":{line}: {message}"),
            MeshError::Invalid {
                element, message, ..
            } => write!(f, ": {element}: {message}"),
            MeshError::Unsupported { what, .. } => write!(f, ": unsupported: {what}"),
            MeshError::IndexOutOfRange {
                triangle,
                index,
                vertices,
                ..
            } => write!(
                f,
                ": triangle {triangle} refers to vertex {index}, but there are {vertices} vertices (0-based indices)"
            ),
            MeshError::InvalidCoordinate {
                vertex,
                axis,
                message,
                ..
            } => {
                let axis = ["x", "y", "z"].get(*axis).copied().unwrap_or("?");
                write!(f, ": vertex {vertex} (0-based): {axis} {message}")
            }
            MeshError::Empty { .. } => write!(f, ": no triangles"),
            MeshError::OpenBoundary { count, first, .. } => write!(
                f,
                ": the surface is not closed: {count} boundary edge{} (used by one triangle only), between vertices {} (0-based)",
                if *count == 1 { "" } else { "s" },
                edges(first, *count)
            ),
            MeshError::NonManifold { count, first, .. } => write!(
                f,
                ": {count} non-manifold edge{} (shared by more than two triangles), between vertices {} (0-based)",
                if *count == 1 { "" } else { "s" },
                edges(first, *count)
            ),
            MeshError::InconsistentOrientation { count, first, .. } => write!(
                f,
                ": inconsistent orientation: {count} edge{} used twice in the same direction (neighbouring triangles face opposite ways), between vertices {} (0-based)",
                if *count == 1 { "" } else { "s" },
                edges(first, *count)
            ),
            MeshError::ZeroVolume { volume, .. } => write!(
                f,
                ": the closed surface encloses no volume (signed volume {volume:e})"
            ),
            MeshError::SelfIntersection { pairs, .. } => write!(
                f,
                ": the surface intersects itself: triangles {} (0-based)",
                pairs
                    .iter()
                    .take(ERROR_EXAMPLES)
                    .map(|[a, b]| format!("{a} and {b}"))
                    .collect::<Vec<_>>()
                    .join(", ")
                    + if pairs.len() > ERROR_EXAMPLES { ", ..." } else { "" }
            ),
        }
    }
}

impl std::error::Error for MeshError {}

/// The operating system's message without the " (os error N)" suffix.
pub(crate) fn io_reason(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.rfind(" (os error ") {
        Some(k) if s.ends_with(')') => s[..k].to_string(),
        _ => s,
    }
}

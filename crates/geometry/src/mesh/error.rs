//! [`MeshError`]: why a mesh could not be loaded or is not a valid volume boundary.

use std::fmt;
use std::path::{Path, PathBuf};

/// How many offending edges, triangles or pairs an error keeps (its `count` has them all).
pub const ERROR_EXAMPLES: usize = 8;

/// Where the elements a validation error names come from: how the file numbers its vertices
/// and the lines of the faces concerned. [`validate`](super::validate) fills `triangles`;
/// the `mesh-io` crate's `load_validated` fills `vertex_base` and `lines`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Origin {
    /// The number of the first vertex in the file's own numbering, used for the vertex
    /// numbers in messages: 1 for OBJ, 0 for OFF, PLY, glTF and meshes built in memory. (The
    /// error's fields stay 0-based.)
    pub vertex_base: u32,
    /// The triangles (0-based, in the order loaded) of the examples: the triangle using each
    /// listed edge, or the two triangles of each intersecting pair.
    pub triangles: Vec<u32>,
    /// The 1-based file line of the face each of `triangles` comes from (text formats: OBJ,
    /// OFF, ASCII PLY); empty when the format has no lines or the mesh no file.
    pub lines: Vec<usize>,
}

impl Origin {
    /// An origin naming `triangles`, numbered as in memory (0-based, no lines).
    pub fn of(triangles: Vec<u32>) -> Origin {
        Origin {
            vertex_base: 0,
            triangles,
            lines: Vec::new(),
        }
    }

    /// How the vertex numbers of a message count: `from 0` or `from 1, as in the file`.
    fn numbering(&self) -> &'static str {
        if self.vertex_base == 1 {
            "numbered from 1 as in the file"
        } else {
            "0-based"
        }
    }

    /// `; the first in the face at line L` (or `in triangle T (0-based)` without lines).
    fn first_face(&self) -> String {
        match (self.lines.first(), self.triangles.first()) {
            (Some(l), _) => format!("; the first is in the face at line {l}"),
            (None, Some(t)) => format!("; the first is in triangle {t} (0-based)"),
            (None, None) => String::new(),
        }
    }
}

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
        /// The triangle of each edge in `first`, their lines and the file's vertex numbering.
        origin: Origin,
    },
    /// Edges shared by more than two triangles.
    NonManifold {
        /// The file, if the mesh was loaded from one.
        path: Option<PathBuf>,
        /// Number of such edges.
        count: usize,
        /// The first few of them, `[a, b]` with `a < b`.
        first: Vec<[u32; 2]>,
        /// A triangle of each edge in `first`, their lines and the file's vertex numbering.
        origin: Origin,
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
        /// A triangle of each edge in `first`, their lines and the file's vertex numbering.
        origin: Origin,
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
        /// The intersecting pairs found (the first [`ERROR_EXAMPLES`] in the order `(i, j)`),
        /// `[i, j]` with `i < j`, 0-based triangle indices in the order loaded.
        pairs: Vec<[u32; 2]>,
        /// The triangles of `pairs` flattened, their lines and the file's vertex numbering.
        origin: Origin,
    },
}

/// Matches a [`MeshError`] by where it keeps its file: the variants that always name one
/// bind its `PathBuf` to `$file` and give `$named`, the others (errors found in a mesh, which
/// may never have been loaded) bind their `Option<PathBuf>` to `$maybe` and give `$unnamed`.
macro_rules! by_path {
    ($e:expr, $file:pat => $named:expr, $maybe:pat => $unnamed:expr) => {
        match $e {
            MeshError::Io { path: $file, .. }
            | MeshError::Parse { path: $file, .. }
            | MeshError::Invalid { path: $file, .. }
            | MeshError::Unsupported { path: $file, .. } => $named,
            MeshError::IndexOutOfRange { path: $maybe, .. }
            | MeshError::InvalidCoordinate { path: $maybe, .. }
            | MeshError::Empty { path: $maybe }
            | MeshError::OpenBoundary { path: $maybe, .. }
            | MeshError::NonManifold { path: $maybe, .. }
            | MeshError::InconsistentOrientation { path: $maybe, .. }
            | MeshError::ZeroVolume { path: $maybe, .. }
            | MeshError::SelfIntersection { path: $maybe, .. } => $unnamed,
        }
    };
}

impl MeshError {
    /// The file the error is about, if any.
    pub fn path(&self) -> Option<&Path> {
        by_path!(self, path => Some(path), path => path.as_deref())
    }

    /// The same error naming `file`, if it names no file yet.
    #[must_use]
    pub fn in_file(mut self, file: &Path) -> MeshError {
        by_path!(&mut self, _ => {}, path => {
            if path.is_none() {
                *path = Some(file.to_path_buf());
            }
        });
        self
    }
}

impl MeshError {
    /// The same error with its [`Origin`] told how the file numbers vertices (`vertex_base`)
    /// and on which line each triangle's face is (`tri_lines[t]`, 1-based; empty: no lines).
    #[must_use]
    pub fn locate(mut self, vertex_base: u32, tri_lines: &[u32]) -> MeshError {
        if let MeshError::OpenBoundary { origin, .. }
        | MeshError::NonManifold { origin, .. }
        | MeshError::InconsistentOrientation { origin, .. }
        | MeshError::SelfIntersection { origin, .. } = &mut self
        {
            origin.vertex_base = vertex_base;
            origin.lines = origin
                .triangles
                .iter()
                .map_while(|&t| tri_lines.get(t as usize).map(|&l| l as usize))
                .collect();
            if origin.lines.len() != origin.triangles.len() {
                origin.lines.clear();
            }
        }
        self
    }
}

/// `[a, b], [c, d]` as `a-b, c-d` (vertex numbers from `base`) with `...` when `count`
/// exceeds the examples.
fn edges(first: &[[u32; 2]], count: usize, base: u32) -> String {
    let n = |i: u32| u64::from(i) + u64::from(base);
    let mut s = first
        .iter()
        .map(|&[a, b]| format!("{}-{}", n(a), n(b)))
        .collect::<Vec<_>>()
        .join(", ");
    if count > first.len() {
        s += ", ...";
    }
    s
}

/// How many intersecting pairs a message shows (the error keeps up to [`ERROR_EXAMPLES`]).
const SHOWN_PAIRS: usize = 2;

/// The intersecting pairs as `triangles 3 and 10 intersect (faces at lines 14 and 21); also
/// 4 and 11 (...) and 2 more pairs` (lines when known).
fn pairs_text(pairs: &[[u32; 2]], origin: &Origin) -> String {
    let pair = |k: usize| {
        let [a, b] = pairs[k];
        match origin.lines.get(2 * k..2 * k + 2) {
            Some([la, lb]) => (
                format!("{a} and {b}"),
                format!(" (faces at lines {la} and {lb})"),
            ),
            _ => (format!("{a} and {b}"), String::new()),
        }
    };
    let Some(first) = (!pairs.is_empty()).then(|| pair(0)) else {
        return "no pairs recorded".to_string();
    };
    let mut s = format!("triangles {} intersect{}", first.0, first.1);
    let shown = pairs.len().min(SHOWN_PAIRS);
    for k in 1..shown {
        let (p, at) = pair(k);
        s += &format!("; also {p}{at}");
    }
    let more = pairs.len() - shown;
    if more > 0 {
        let least = if pairs.len() >= ERROR_EXAMPLES {
            "at least "
        } else {
            ""
        };
        s += &format!(" and {least}{more} more pair{}", plural(more));
    }
    s
}

/// `s` unless `count` is 1.
fn plural(count: usize) -> &'static str {
    if count == 1 {
        ""
    } else {
        "s"
    }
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
            MeshError::OpenBoundary {
                count,
                first,
                origin,
            ..
            } => write!(
                f,
                ": the surface is not closed: {count} boundary edge{} (used by one triangle only), between vertices {} ({}){}",
                plural(*count),
                edges(first, *count, origin.vertex_base),
                origin.numbering(),
                origin.first_face()
            ),
            MeshError::NonManifold {
                count,
                first,
                origin,
                ..
            } => write!(
                f,
                ": {count} non-manifold edge{} (shared by more than two triangles), between vertices {} ({}){}",
                plural(*count),
                edges(first, *count, origin.vertex_base),
                origin.numbering(),
                origin.first_face()
            ),
            MeshError::InconsistentOrientation {
                count,
                first,
                origin,
                ..
            } => write!(
                f,
                ": inconsistent orientation: {count} edge{} used twice in the same direction (neighbouring triangles face opposite ways), between vertices {} ({}){}",
                plural(*count),
                edges(first, *count, origin.vertex_base),
                origin.numbering(),
                origin.first_face()
            ),
            MeshError::ZeroVolume { volume, .. } => write!(
                f,
                ": the closed surface encloses no volume (signed volume {volume:e})"
            ),
            MeshError::SelfIntersection { pairs, origin, .. } => write!(
                f,
                ": the surface intersects itself: {} (triangles numbered from 0 in the order loaded; exact test)",
                pairs_text(pairs, origin)
            ),
        }
    }
}

impl std::error::Error for MeshError {}

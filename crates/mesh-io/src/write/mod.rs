//! Writers of clipped Voronoi tessellations and of points: the per-cell CSV of the CLI
//! contract ([`write_csv`]), VTK XML UnstructuredGrid (`.vtu`, for ParaView: [`write_vtu3`],
//! [`write_vtu2`]), Wavefront OBJ groups (`.obj`, for Blender / MeshLab: [`write_obj3`],
//! [`write_obj2`]) and points files ([`write_points`], what [`crate::xyz`] reads).
//!
//! Floats are written with Rust's shortest round-trip formatting (`{:?}`: `0.015625`, `1e-7`),
//! so that reading a file back gives the same `f64` bit for bit; NaN is written `nan` (and the
//! infinities `inf`, `-inf`). All writers buffer internally: pass a plain `File`. They write to
//! any [`Write`] and return its [`io::Error`]; [`write_file`] creates a file and runs one of
//! them, its error ([`WriteError`]) naming the file.
//!
//! # CSV
//! Header `index,volume,cx,cy,cz,boundary,g` ([`CSV_HEADER`]), then one row per input site in
//! input order: the site's index, the cell's volume (the area in 2D), its centroid (`cz` is
//! `0.0` in 2D; the site itself for an empty cell), `boundary` 1 when the cell meets the
//! shape's boundary (else 0), and G (eq. 3.4; m = 2 in 2D), `nan` for an empty cell.
//! [`crate::cells_csv`] reads it back.
//!
//! # VTU
//! ASCII VTK XML UnstructuredGrid. In 3D one `VTK_POLYHEDRON` (type 42) cell per cell with a
//! boundary triangulation, in the legacy polyhedron layout that ParaView reads: `faces` holds,
//! for each cell, its number of faces, then for each face its number of points followed by the
//! point ids; `faceoffsets` is the end offset of each cell's face stream in `faces`. Each cell
//! has its own points (not merged with its neighbours'), each triangle of its
//! [`CellMesh`] is a face (outward). In 2D one `VTK_POLYGON` (type 7) cell per boundary loop of
//! a cell, at `z = 0`. Cell data: `site` (Int64), `volume` (Float64; the area in 2D, of the
//! whole cell), `g` (Float64), `boundary` (UInt8, 0/1).
//!
//! # OBJ
//! One object and group per non-empty cell (`o cell_<site>` and `g cell_<site>`: Blender splits
//! by objects, other tools by groups), its vertices shrunk towards the cell's centroid by a
//! factor `f` in `(0, 1]` (`c + f (v - c)`; 1 = no shrink) so that neighbouring cells do not
//! touch, and its triangles as faces (1-based, counter-clockwise seen from outside). In 2D each
//! boundary loop is one polygon face at `z = 0` (counter-clockwise, normal `+z`).
//!
//! # Points
//! One point a line, its `D` coordinates separated by one space.
//!
//! # Animation (`vcvt animate track`)
//! [`write_template_csv`]: the per-cell CSV with a last column `patch`
//! ([`TEMPLATE_HEADER`]); [`write_poses_csv`]: `frame,patch,qw,qx,qy,qz,tx,ty,tz`, the rigid
//! transform `x -> q x + t` of each patch from the template to frame `frame`
//! ([`POSES_HEADER`]); [`write_obj_mesh`]: a triangle mesh (or soup) as one OBJ object.
//!
//! # Animated glTF (`vcvt animate simulate`)
//! [`write_animated_glb`]: rigid pieces as nodes of a glTF 2.0 binary, each animated by
//! translation, rotation (and 1/0 scale for visibility) channels.

mod animation;
mod cells_csv;
mod glb;
mod obj;
mod points;
mod vtu;

pub use crate::CSV_HEADER;
pub use animation::{
    write_obj_mesh, write_poses_csv, write_template_csv, PoseRow, POSES_HEADER, TEMPLATE_HEADER,
};
pub use cells_csv::write_csv;
pub use glb::{write_animated_glb, RigidAnimation, RigidNode};
pub use obj::{write_obj2, write_obj3};
pub use points::write_points;
pub use vtu::{write_vtu2, write_vtu3};

use glam::{DVec2, DVec3};
use std::fmt;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use tessellation::{Cell, Cell2, CellMesh};

/// Buffer size of the writers.
const BUF: usize = 1 << 20;

/// An `f64` in shortest round-trip form, NaN as `nan`.
#[derive(Copy, Clone, Debug)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_nan() {
            f.write_str("nan")
        } else {
            write!(f, "{:?}", self.0)
        }
    }
}

/// One row of the per-cell CSV, in either dimension.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CellRow {
    /// Index of the site (input order).
    pub site: u32,
    /// Volume (area in 2D).
    pub volume: f64,
    /// Centroid (`z = 0` in 2D).
    pub centroid: DVec3,
    /// The cell meets the shape's boundary.
    pub boundary: bool,
    /// G (eq. 3.4) in the cell's dimension; NaN for an empty cell.
    pub g: f64,
}

impl From<&Cell> for CellRow {
    fn from(c: &Cell) -> CellRow {
        CellRow {
            site: c.site,
            volume: c.volume,
            centroid: c.centroid,
            boundary: c.boundary,
            g: c.g,
        }
    }
}

impl From<&Cell2> for CellRow {
    fn from(c: &Cell2) -> CellRow {
        CellRow {
            site: c.site,
            volume: c.area,
            centroid: c.centroid.extend(0.0),
            boundary: c.boundary,
            g: c.g,
        }
    }
}

/// Why a file could not be written: its path and the operating system's error (the
/// [`source`](std::error::Error::source)). Displayed `cannot write PATH: REASON`.
#[derive(Debug)]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong (also a writer called with cells and meshes that do not correspond:
    /// [`io::ErrorKind::InvalidInput`]).
    pub source: io::Error,
}

impl WriteError {
    /// The error `source` met while writing `path`.
    pub fn new(path: &Path, source: io::Error) -> WriteError {
        WriteError {
            path: path.to_path_buf(),
            source,
        }
    }
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "cannot write {}: {}",
            self.path.display(),
            crate::io_reason(&self.source)
        )
    }
}

impl std::error::Error for WriteError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// Creates (or truncates) the file `path` and writes it with `write` (one of this module's
/// writers), returning what `write` returns.
pub fn write_file<T>(
    path: &Path,
    write: impl FnOnce(std::fs::File) -> io::Result<T>,
) -> Result<T, WriteError> {
    std::fs::File::create(path)
        .and_then(write)
        .map_err(|e| WriteError::new(path, e))
}

/// The error of a writer called with cells and meshes that do not correspond.
fn mismatch(cells: usize, meshes: usize) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{cells} cells but {meshes} cell meshes"),
    )
}

/// The cells that have a boundary triangulation, with it.
fn solid_cells<'a>(
    cells: &'a [Cell],
    meshes: &'a [CellMesh],
) -> io::Result<Vec<(&'a Cell, &'a CellMesh)>> {
    if cells.len() != meshes.len() {
        return Err(mismatch(cells.len(), meshes.len()));
    }
    Ok(cells
        .iter()
        .zip(meshes)
        .filter(|(_, m)| !m.triangles.is_empty())
        .collect())
}

/// The polygons of 2D cells: (cell, loop) for each loop of at least three points.
fn polygons(cells: &[Cell2]) -> Vec<(&Cell2, &[DVec2])> {
    cells
        .iter()
        .flat_map(|c| {
            c.loops
                .iter()
                .filter(|l| l.len() >= 3)
                .map(move |l| (c, l.as_slice()))
        })
        .collect()
}

/// Writes `prefix` and the ids `base .. base + n`, space-separated, on one line.
fn ids(w: &mut impl Write, prefix: &str, base: usize, n: usize) -> io::Result<()> {
    w.write_all(prefix.as_bytes())?;
    for i in base..base + n {
        if i > base {
            w.write_all(b" ")?;
        }
        write!(w, "{i}")?;
    }
    writeln!(w)
}

#[cfg(test)]
pub(crate) mod fixtures {
    //! Cells for the writers' tests.
    use glam::{DMat3, DVec2, DVec3};
    use std::io;
    use tessellation::{Cell, Cell2, CellMesh, Support};

    /// The box `[offset, offset + 1]^3` as a closed outward cell mesh (12 triangles).
    pub fn cube_mesh(offset: DVec3) -> CellMesh {
        let box_ = geometry::polytopes::cuboid(offset, offset + DVec3::ONE);
        let (vertices, triangles) = (box_.vertices, box_.triangles);
        let support = vec![Support::Surface; triangles.len()];
        CellMesh {
            vertices,
            triangles,
            support,
        }
    }

    fn cell(site: u32, volume: f64, centroid: DVec3, g: f64) -> Cell {
        Cell {
            site,
            volume,
            centroid,
            second: DMat3::ZERO,
            surface_area: 0.0,
            faces: 0,
            boundary: site % 2 == 0,
            g,
        }
    }

    /// Two unit cubes and an empty cell between them.
    pub fn two_cubes() -> (Vec<Cell>, Vec<CellMesh>) {
        let cells = vec![
            cell(0, 1.0, DVec3::splat(0.5), 1.0 / 12.0),
            cell(1, 0.0, DVec3::new(9.0, 9.0, 9.0), f64::NAN),
            cell(2, 1.0, DVec3::new(2.5, 0.5, 0.5), 1.0 / 12.0),
        ];
        let meshes = vec![
            cube_mesh(DVec3::ZERO),
            CellMesh::default(),
            cube_mesh(DVec3::new(2.0, 0.0, 0.0)),
        ];
        (cells, meshes)
    }

    /// Cell 0: one unit square; cell 1: empty; cell 2: two loops (a non-convex shape's cell).
    pub fn square_cells() -> Vec<Cell2> {
        let sq = |x0: f64| {
            vec![
                DVec2::new(x0, 0.0),
                DVec2::new(x0 + 1.0, 0.0),
                DVec2::new(x0 + 1.0, 1.0),
                DVec2::new(x0, 1.0),
            ]
        };
        let c = |site: u32, loops: Vec<Vec<DVec2>>| Cell2 {
            site,
            area: loops.len() as f64,
            centroid: DVec2::new(0.5 + site as f64, 0.5),
            second: glam::DMat2::ZERO,
            boundary: true,
            g: if loops.is_empty() {
                f64::NAN
            } else {
                1.0 / 12.0
            },
            loops,
        };
        vec![
            c(0, vec![sq(0.0)]),
            c(1, vec![]),
            c(2, vec![sq(2.0), sq(4.0)]),
        ]
    }

    /// What `f` writes into a buffer, as text, with the count it returns.
    pub fn to_string(f: impl FnOnce(&mut Vec<u8>) -> io::Result<usize>) -> (usize, String) {
        let mut buf = Vec::new();
        let n = f(&mut buf).unwrap();
        (n, String::from_utf8(buf).unwrap())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_nan_is_lowercase() {
        for x in [0.1, 1.0 / 3.0, 1e-300, -2.5e17, 0.0, -0.0, f64::MAX] {
            let s = Num(x).to_string();
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(Num(f64::NAN).to_string(), "nan");
        assert_eq!(Num(f64::INFINITY).to_string(), "inf");
    }

    #[test]
    fn write_file_names_the_path_and_keeps_the_source() {
        let dir = std::env::temp_dir().join(format!("mesh-io-write-{}", std::process::id()));
        let path = dir.join("no-such-dir").join("cells.csv");
        let e = write_file(&path, |f| write_csv(f, [])).unwrap_err();
        assert_eq!(e.path, path);
        let text = e.to_string();
        assert!(text.starts_with("cannot write "), "{text}");
        assert!(text.contains("cells.csv: "), "{text}");
        assert!(!text.contains("os error"), "{text}");
        let source = std::error::Error::source(&e).expect("a source");
        assert!(source.downcast_ref::<io::Error>().is_some());
    }
}

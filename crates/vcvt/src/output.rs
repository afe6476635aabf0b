//! Writers of clipped Voronoi tessellations: the per-cell CSV of the CLI contract, VTK XML
//! UnstructuredGrid (`.vtu`, for ParaView) and Wavefront OBJ (`.obj`, for Blender / MeshLab).
//!
//! Floats are written with Rust's shortest round-trip formatting (`{:?}`: `0.015625`, `1e-7`),
//! so that reading a file back gives the same `f64` bit for bit; NaN is written `nan` (and the
//! infinities `inf`, `-inf`). All writers buffer internally: pass a plain `File`.
//!
//! # CSV
//! Header `index,volume,cx,cy,cz,boundary,g`, then one row per input site in input order:
//! the site's index, the cell's volume (the area in 2D), its centroid (`cz` is `0.0` in 2D;
//! the site itself for an empty cell), `boundary` 1 when the cell meets the shape's boundary
//! (else 0), and G (eq. 3.4; m = 2 in 2D), `nan` for an empty cell.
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

use glam::{DVec2, DVec3};
use std::fmt;
use std::io::{self, BufWriter, Write};
use voronoi_clip::clip2::Cell2;
use voronoi_clip::{Cell, CellMesh};

/// The header line of the per-cell CSV (without the line end), `mesh-io`'s.
pub use mesh_io::CSV_HEADER;

/// `VTK_POLYGON`.
const VTK_POLYGON: u8 = 7;
/// `VTK_POLYHEDRON`.
const VTK_POLYHEDRON: u8 = 42;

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

/// Writes the per-cell CSV (see the module documentation): the header, then one line per row.
pub fn write_csv(out: impl Write, rows: impl IntoIterator<Item = CellRow>) -> io::Result<()> {
    let mut w = BufWriter::with_capacity(BUF, out);
    writeln!(w, "{CSV_HEADER}")?;
    for r in rows {
        let c = r.centroid;
        writeln!(
            w,
            "{},{},{},{},{},{},{}",
            r.site,
            Num(r.volume),
            Num(c.x),
            Num(c.y),
            Num(c.z),
            u8::from(r.boundary),
            Num(r.g)
        )?;
    }
    w.flush()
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

fn vtu_head(w: &mut impl Write, points: usize, cells: usize) -> io::Result<()> {
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{points}" NumberOfCells="{cells}">"#
    )?;
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        r#"        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">"#
    )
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

fn array_open(w: &mut impl Write, ty: &str, name: &str) -> io::Result<()> {
    writeln!(
        w,
        r#"        <DataArray type="{ty}" Name="{name}" format="ascii">"#
    )
}

fn array_close(w: &mut impl Write) -> io::Result<()> {
    writeln!(w, "        </DataArray>")
}

/// The per-cell data arrays (`site`, `volume`, `g`, `boundary`) and the end of the file.
fn vtu_tail(w: &mut impl Write, rows: impl Iterator<Item = CellRow> + Clone) -> io::Result<()> {
    writeln!(w, r#"      <CellData Scalars="g">"#)?;
    array_open(w, "Int64", "site")?;
    for r in rows.clone() {
        writeln!(w, "{}", r.site)?;
    }
    array_close(w)?;
    array_open(w, "Float64", "volume")?;
    for r in rows.clone() {
        writeln!(w, "{}", Num(r.volume))?;
    }
    array_close(w)?;
    array_open(w, "Float64", "g")?;
    for r in rows.clone() {
        writeln!(w, "{}", Num(r.g))?;
    }
    array_close(w)?;
    array_open(w, "UInt8", "boundary")?;
    for r in rows {
        writeln!(w, "{}", u8::from(r.boundary))?;
    }
    array_close(w)?;
    writeln!(w, "      </CellData>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}

/// Writes the 3D cells that have a boundary triangulation as VTK polyhedra (see the module
/// documentation); `meshes[i]` is the triangulation of `cells[i]` (as in
/// [`voronoi_clip::Clipped`] with [`voronoi_clip::ClipOptions::meshes`]). Returns the number
/// of VTK cells written.
pub fn write_vtu3(out: impl Write, cells: &[Cell], meshes: &[CellMesh]) -> io::Result<usize> {
    let solid = solid_cells(cells, meshes)?;
    let mut w = BufWriter::with_capacity(BUF, out);
    let points: usize = solid.iter().map(|(_, m)| m.vertices.len()).sum();
    vtu_head(&mut w, points, solid.len())?;
    for (_, m) in &solid {
        for p in &m.vertices {
            writeln!(w, "{} {} {}", Num(p.x), Num(p.y), Num(p.z))?;
        }
    }
    array_close(&mut w)?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    // Each cell's points are its own consecutive range.
    array_open(&mut w, "Int64", "connectivity")?;
    let mut base = 0usize;
    for (_, m) in &solid {
        ids(&mut w, "", base, m.vertices.len())?;
        base += m.vertices.len();
    }
    array_close(&mut w)?;
    array_open(&mut w, "Int64", "offsets")?;
    let mut end = 0usize;
    for (_, m) in &solid {
        end += m.vertices.len();
        writeln!(w, "{end}")?;
    }
    array_close(&mut w)?;
    array_open(&mut w, "UInt8", "types")?;
    for _ in &solid {
        writeln!(w, "{VTK_POLYHEDRON}")?;
    }
    array_close(&mut w)?;
    array_open(&mut w, "Int64", "faces")?;
    let mut base = 0usize;
    for (_, m) in &solid {
        write!(w, "{}", m.triangles.len())?;
        for t in &m.triangles {
            let [a, b, c] = t.map(|v| base + v as usize);
            write!(w, " 3 {a} {b} {c}")?;
        }
        writeln!(w)?;
        base += m.vertices.len();
    }
    array_close(&mut w)?;
    array_open(&mut w, "Int64", "faceoffsets")?;
    let mut end = 0usize;
    for (_, m) in &solid {
        end += 1 + 4 * m.triangles.len();
        writeln!(w, "{end}")?;
    }
    array_close(&mut w)?;
    writeln!(w, "      </Cells>")?;
    vtu_tail(&mut w, solid.iter().map(|(c, _)| CellRow::from(*c)))?;
    w.flush()?;
    Ok(solid.len())
}

/// Writes the boundary loops of 2D cells as VTK polygons at `z = 0` (one per loop, see the
/// module documentation). Returns the number of VTK cells written.
pub fn write_vtu2(out: impl Write, cells: &[Cell2]) -> io::Result<usize> {
    let polys = polygons(cells);
    let mut w = BufWriter::with_capacity(BUF, out);
    let points: usize = polys.iter().map(|(_, l)| l.len()).sum();
    vtu_head(&mut w, points, polys.len())?;
    for (_, l) in &polys {
        for p in *l {
            writeln!(w, "{} {} 0.0", Num(p.x), Num(p.y))?;
        }
    }
    array_close(&mut w)?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    array_open(&mut w, "Int64", "connectivity")?;
    let mut base = 0usize;
    for (_, l) in &polys {
        ids(&mut w, "", base, l.len())?;
        base += l.len();
    }
    array_close(&mut w)?;
    array_open(&mut w, "Int64", "offsets")?;
    let mut end = 0usize;
    for (_, l) in &polys {
        end += l.len();
        writeln!(w, "{end}")?;
    }
    array_close(&mut w)?;
    array_open(&mut w, "UInt8", "types")?;
    for _ in &polys {
        writeln!(w, "{VTK_POLYGON}")?;
    }
    array_close(&mut w)?;
    writeln!(w, "      </Cells>")?;
    vtu_tail(&mut w, polys.iter().map(|(c, _)| CellRow::from(*c)))?;
    w.flush()?;
    Ok(polys.len())
}

/// Writes the 3D cells that have a boundary triangulation as OBJ groups, shrunk towards their
/// centroids by `shrink` (in `(0, 1]`; see the module documentation). Returns the number of
/// groups written.
pub fn write_obj3(
    out: impl Write,
    cells: &[Cell],
    meshes: &[CellMesh],
    shrink: f64,
) -> io::Result<usize> {
    let solid = solid_cells(cells, meshes)?;
    let mut w = BufWriter::with_capacity(BUF, out);
    writeln!(
        w,
        "# vcvt clip: {} clipped Voronoi cells, shrunk by {}",
        solid.len(),
        Num(shrink)
    )?;
    let mut base = 1usize;
    for (c, m) in &solid {
        writeln!(w, "o cell_{}\ng cell_{}", c.site, c.site)?;
        for &p in &m.vertices {
            let q = c.centroid + (p - c.centroid) * shrink;
            writeln!(w, "v {} {} {}", Num(q.x), Num(q.y), Num(q.z))?;
        }
        for t in &m.triangles {
            let [a, b, c] = t.map(|v| base + v as usize);
            writeln!(w, "f {a} {b} {c}")?;
        }
        base += m.vertices.len();
    }
    w.flush()?;
    Ok(solid.len())
}

/// Writes 2D cells as OBJ groups at `z = 0`, one polygon face per boundary loop, shrunk
/// towards the cell centroids by `shrink` (in `(0, 1]`). Returns the number of groups written.
pub fn write_obj2(out: impl Write, cells: &[Cell2], shrink: f64) -> io::Result<usize> {
    let mut w = BufWriter::with_capacity(BUF, out);
    let solid: Vec<&Cell2> = cells
        .iter()
        .filter(|c| c.loops.iter().any(|l| l.len() >= 3))
        .collect();
    writeln!(
        w,
        "# vcvt clip: {} clipped Voronoi cells (2D, z = 0), shrunk by {}",
        solid.len(),
        Num(shrink)
    )?;
    let mut base = 1usize;
    for c in &solid {
        writeln!(w, "o cell_{}\ng cell_{}", c.site, c.site)?;
        for l in c.loops.iter().filter(|l| l.len() >= 3) {
            for &p in l {
                let q = c.centroid + (p - c.centroid) * shrink;
                writeln!(w, "v {} {} 0.0", Num(q.x), Num(q.y))?;
            }
            ids(&mut w, "f ", base, l.len())?;
            base += l.len();
        }
    }
    w.flush()?;
    Ok(solid.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;
    use voronoi_clip::Support;

    /// The unit cube `[0, 1]^3` as a closed outward cell mesh (12 triangles).
    fn cube_mesh(offset: DVec3) -> CellMesh {
        // the box's 12 outward triangles, two per face (regularity owns the construction)
        let box_ = regularity::polytopes::cuboid(offset, offset + DVec3::ONE);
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
    fn two_cubes() -> (Vec<Cell>, Vec<CellMesh>) {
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

    fn to_string(f: impl FnOnce(&mut Vec<u8>) -> io::Result<usize>) -> (usize, String) {
        let mut buf = Vec::new();
        let n = f(&mut buf).unwrap();
        (n, String::from_utf8(buf).unwrap())
    }

    /// The whitespace-separated values of the DataArray named `name`.
    fn array(xml: &str, name: &str) -> Vec<f64> {
        let tag = format!(r#"Name="{name}""#);
        let start = xml.find(&tag).unwrap_or_else(|| panic!("no array {name}"));
        let body = &xml[start..];
        let body = &body[body.find('>').unwrap() + 1..];
        let body = &body[..body.find("</DataArray>").unwrap()];
        body.split_whitespace()
            .map(|s| s.parse().unwrap_or_else(|_| panic!("{name}: {s}")))
            .collect()
    }

    fn attr(xml: &str, name: &str) -> usize {
        let tag = format!(r#"{name}=""#);
        let s = &xml[xml.find(&tag).unwrap() + tag.len()..];
        s[..s.find('"').unwrap()].parse().unwrap()
    }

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
    fn csv_rows_in_order() {
        let (cells, _) = two_cubes();
        let mut buf = Vec::new();
        write_csv(&mut buf, cells.iter().map(CellRow::from)).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0], CSV_HEADER);
        assert_eq!(lines[1], format!("0,1.0,0.5,0.5,0.5,1,{:?}", 1.0 / 12.0));
        assert_eq!(lines[2], "1,0.0,9.0,9.0,9.0,0,nan");
        assert!(lines[3].starts_with("2,1.0,2.5,0.5,0.5,1,"));
        // 2D: area and cz = 0
        let c2 = Cell2 {
            site: 7,
            area: 0.25,
            centroid: DVec2::new(0.1, 0.2),
            second: glam::DMat2::ZERO,
            boundary: false,
            g: 0.08,
            loops: vec![],
        };
        let mut buf = Vec::new();
        write_csv(&mut buf, [CellRow::from(&c2)]).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert_eq!(text.lines().nth(1), Some("7,0.25,0.1,0.2,0.0,0,0.08"));
    }

    #[test]
    fn vtu_of_two_cubes_is_consistent() {
        let (cells, meshes) = two_cubes();
        let (n, xml) = to_string(|b| write_vtu3(b, &cells, &meshes));
        assert_eq!(n, 2, "the empty cell is skipped");
        assert!(xml.starts_with("<?xml") && xml.trim_end().ends_with("</VTKFile>"));
        assert_eq!(attr(&xml, "NumberOfCells"), 2);
        assert_eq!(attr(&xml, "NumberOfPoints"), 16);
        let points = array(&xml, "Points");
        assert_eq!(points.len(), 3 * 16);
        assert_eq!(
            points[3 * 9..3 * 10],
            [3.0, 0.0, 0.0],
            "second cube, vertex 1"
        );
        assert_eq!(
            array(&xml, "connectivity"),
            (0..16).map(f64::from).collect::<Vec<_>>()
        );
        assert_eq!(array(&xml, "offsets"), [8.0, 16.0]);
        assert_eq!(array(&xml, "types"), [42.0, 42.0]);
        // faces: per cell 12, then 12 x (3 a b c); ids of the second cell from 8.
        let faces = array(&xml, "faces");
        assert_eq!(faces.len(), 2 * (1 + 12 * 4));
        let offsets = array(&xml, "faceoffsets");
        assert_eq!(offsets, [49.0, 98.0]);
        let mut k = 0;
        for (cell, &end) in offsets.iter().enumerate() {
            assert_eq!(faces[k], 12.0);
            k += 1;
            for _ in 0..12 {
                assert_eq!(faces[k], 3.0);
                for &id in &faces[k + 1..k + 4] {
                    assert!((8.0 * cell as f64..8.0 * (cell + 1) as f64).contains(&id));
                }
                k += 4;
            }
            assert_eq!(k as f64, end);
        }
        assert_eq!(array(&xml, "site"), [0.0, 2.0]);
        assert_eq!(array(&xml, "volume"), [1.0, 1.0]);
        assert_eq!(array(&xml, "boundary"), [1.0, 1.0]);
        assert_eq!(array(&xml, "g").len(), 2);
        // Every opened tag is closed.
        assert_eq!(
            xml.matches("<DataArray").count(),
            xml.matches("</DataArray>").count()
        );
        assert_eq!(xml.matches("<DataArray").count(), 1 + 5 + 4);
    }

    #[test]
    fn mismatched_meshes_are_an_error_not_a_panic() {
        let (cells, meshes) = two_cubes();
        assert!(write_vtu3(Vec::new(), &cells, &meshes[..1]).is_err());
        assert!(write_obj3(Vec::new(), &cells[..2], &meshes, 0.9).is_err());
    }

    #[test]
    fn obj_groups_shrink_and_faces() {
        let (cells, meshes) = two_cubes();
        let (n, obj) = to_string(|b| write_obj3(b, &cells, &meshes, 0.5));
        assert_eq!(n, 2);
        let groups: Vec<&str> = obj.lines().filter(|l| l.starts_with("g ")).collect();
        assert_eq!(groups, ["g cell_0", "g cell_2"]);
        assert_eq!(obj.lines().filter(|l| l.starts_with("o ")).count(), 2);
        let v: Vec<Vec<f64>> = obj
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| l.split(' ').map(|s| s.parse().unwrap()).collect())
            .collect();
        assert_eq!(v.len(), 16);
        // shrunk by 1/2 towards the centroids
        assert_eq!(v[0], [0.25, 0.25, 0.25]);
        assert_eq!(v[15], [2.75, 0.75, 0.75]);
        let f: Vec<Vec<usize>> = obj
            .lines()
            .filter_map(|l| l.strip_prefix("f "))
            .map(|l| l.split(' ').map(|s| s.parse().unwrap()).collect())
            .collect();
        assert_eq!(f.len(), 24);
        assert!(f[..12].iter().flatten().all(|&i| (1..=8).contains(&i)));
        assert!(f[12..].iter().flatten().all(|&i| (9..=16).contains(&i)));
        // f = 1 keeps the vertices, and the faces stay outward: positive volume.
        let (_, obj) = to_string(|b| write_obj3(b, &cells, &meshes, 1.0));
        let v: Vec<DVec3> = obj
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split(' ').map(|s| s.parse().unwrap()).collect();
                DVec3::new(c[0], c[1], c[2])
            })
            .collect();
        let vol: f64 = f[..12]
            .iter()
            .map(|t| v[t[0] - 1].dot(v[t[1] - 1].cross(v[t[2] - 1])) / 6.0)
            .sum();
        assert!((vol - 1.0).abs() < 1e-15, "{vol}");
    }

    fn square_cells() -> Vec<Cell2> {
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
        // cell 0: one square; cell 1: empty; cell 2: two loops (a non-convex shape's cell)
        vec![
            c(0, vec![sq(0.0)]),
            c(1, vec![]),
            c(2, vec![sq(2.0), sq(4.0)]),
        ]
    }

    #[test]
    fn vtu2_one_polygon_per_loop() {
        let cells = square_cells();
        let (n, xml) = to_string(|b| write_vtu2(b, &cells));
        assert_eq!(n, 3);
        assert_eq!(attr(&xml, "NumberOfCells"), 3);
        assert_eq!(attr(&xml, "NumberOfPoints"), 12);
        assert_eq!(array(&xml, "Points").len(), 36);
        assert!(array(&xml, "Points").chunks(3).all(|p| p[2] == 0.0));
        assert_eq!(array(&xml, "offsets"), [4.0, 8.0, 12.0]);
        assert_eq!(array(&xml, "types"), [7.0, 7.0, 7.0]);
        assert_eq!(array(&xml, "site"), [0.0, 2.0, 2.0]);
        assert!(!xml.contains("faces"));
    }

    #[test]
    fn obj2_polygon_faces() {
        let cells = square_cells();
        let (n, obj) = to_string(|b| write_obj2(b, &cells, 1.0));
        assert_eq!(n, 2);
        assert_eq!(obj.lines().filter(|l| l.starts_with("g cell_")).count(), 2);
        let faces: Vec<&str> = obj.lines().filter(|l| l.starts_with("f ")).collect();
        assert_eq!(faces, ["f 1 2 3 4", "f 5 6 7 8", "f 9 10 11 12"]);
        assert!(obj.contains("v 5.0 1.0 0.0"));
    }
}

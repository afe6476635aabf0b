//! VTK XML UnstructuredGrid (see the parent module's documentation).

use super::{ids, polygons, solid_cells, CellRow, Num, BUF};
use std::io::{self, BufWriter, Write};
use tessellation::{Cell, Cell2, CellMesh};

/// `VTK_POLYGON`.
const VTK_POLYGON: u8 = 7;
/// `VTK_POLYHEDRON`.
const VTK_POLYHEDRON: u8 = 42;

/// Writes the 3D cells that have a boundary triangulation as VTK polyhedra (see the
/// [module documentation](super)); `meshes[i]` is the triangulation of `cells[i]` (as the mesh
/// clipper returns them when asked for meshes). Returns the number of VTK cells written.
pub fn write_vtu3(out: impl Write, cells: &[Cell], meshes: &[CellMesh]) -> io::Result<usize> {
    let solid = solid_cells(cells, meshes)?;
    let mut w = BufWriter::with_capacity(BUF, out);
    let sizes: Vec<usize> = solid.iter().map(|(_, m)| m.vertices.len()).collect();
    vtu_points(&mut w, &sizes, |w| {
        for (_, m) in &solid {
            for p in &m.vertices {
                writeln!(w, "{} {} {}", Num(p.x), Num(p.y), Num(p.z))?;
            }
        }
        Ok(())
    })?;
    vtu_cells(&mut w, &sizes, VTK_POLYHEDRON)?;
    polyhedron_faces(&mut w, &solid)?;
    writeln!(w, "      </Cells>")?;
    vtu_tail(&mut w, solid.iter().map(|(c, _)| CellRow::from(*c)))?;
    w.flush()?;
    Ok(solid.len())
}

/// Writes the boundary loops of 2D cells as VTK polygons at `z = 0` (one per loop, see the
/// [module documentation](super)). Returns the number of VTK cells written.
pub fn write_vtu2(out: impl Write, cells: &[Cell2]) -> io::Result<usize> {
    let polys = polygons(cells);
    let mut w = BufWriter::with_capacity(BUF, out);
    let sizes: Vec<usize> = polys.iter().map(|(_, l)| l.len()).collect();
    vtu_points(&mut w, &sizes, |w| {
        for (_, l) in &polys {
            for p in *l {
                writeln!(w, "{} {} 0.0", Num(p.x), Num(p.y))?;
            }
        }
        Ok(())
    })?;
    vtu_cells(&mut w, &sizes, VTK_POLYGON)?;
    writeln!(w, "      </Cells>")?;
    vtu_tail(&mut w, polys.iter().map(|(c, _)| CellRow::from(*c)))?;
    w.flush()?;
    Ok(polys.len())
}

/// The head of the file and the `Points` array (written by `points`), for cells of `sizes`
/// points each; opens `Cells`.
fn vtu_points<W: Write>(
    w: &mut W,
    sizes: &[usize],
    points: impl FnOnce(&mut W) -> io::Result<()>,
) -> io::Result<()> {
    let total: usize = sizes.iter().sum();
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{total}" NumberOfCells="{}">"#,
        sizes.len()
    )?;
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        r#"        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">"#
    )?;
    points(w)?;
    array_close(w)?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")
}

/// The `connectivity`, `offsets` and `types` arrays of cells of `sizes` points each, every
/// cell's points its own consecutive range, all of VTK type `ty`.
fn vtu_cells(w: &mut impl Write, sizes: &[usize], ty: u8) -> io::Result<()> {
    array_open(w, "Int64", "connectivity")?;
    let mut base = 0usize;
    for &n in sizes {
        ids(w, "", base, n)?;
        base += n;
    }
    array_close(w)?;
    array_open(w, "Int64", "offsets")?;
    let mut end = 0usize;
    for &n in sizes {
        end += n;
        writeln!(w, "{end}")?;
    }
    array_close(w)?;
    array_open(w, "UInt8", "types")?;
    for _ in sizes {
        writeln!(w, "{ty}")?;
    }
    array_close(w)
}

/// The `faces` and `faceoffsets` arrays of polyhedra (each triangle a face).
fn polyhedron_faces(w: &mut impl Write, solid: &[(&Cell, &CellMesh)]) -> io::Result<()> {
    array_open(w, "Int64", "faces")?;
    let mut base = 0usize;
    for (_, m) in solid {
        write!(w, "{}", m.triangles.len())?;
        for t in &m.triangles {
            let [a, b, c] = t.map(|v| base + v as usize);
            write!(w, " 3 {a} {b} {c}")?;
        }
        writeln!(w)?;
        base += m.vertices.len();
    }
    array_close(w)?;
    array_open(w, "Int64", "faceoffsets")?;
    let mut end = 0usize;
    for (_, m) in solid {
        end += 1 + 4 * m.triangles.len();
        writeln!(w, "{end}")?;
    }
    array_close(w)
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

#[cfg(test)]
mod tests {
    use super::super::fixtures::{square_cells, to_string, two_cubes};
    use super::*;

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

    /// Every element opened is closed, in order (a minimal well-formedness check: the writer
    /// emits no comments, CDATA or attributes with `>`).
    fn assert_well_formed(xml: &str) {
        let mut open: Vec<&str> = Vec::new();
        let mut rest = xml
            .strip_prefix(r#"<?xml version="1.0"?>"#)
            .expect("prolog");
        while let Some(k) = rest.find('<') {
            let end = rest[k..].find('>').expect("unclosed tag") + k;
            let tag = &rest[k + 1..end];
            let name = tag
                .trim_start_matches('/')
                .split_whitespace()
                .next()
                .unwrap();
            if tag.starts_with('/') {
                assert_eq!(open.pop(), Some(name), "closing {name}");
            } else if !tag.ends_with('/') {
                open.push(name);
            }
            rest = &rest[end + 1..];
        }
        assert!(open.is_empty(), "not closed: {open:?}");
        assert!(rest.trim().is_empty(), "text after the root: {rest:?}");
    }

    #[test]
    fn vtu_of_two_cubes_is_consistent() {
        let (cells, meshes) = two_cubes();
        let (n, xml) = to_string(|b| write_vtu3(b, &cells, &meshes));
        assert_eq!(n, 2, "the empty cell is skipped");
        assert_well_formed(&xml);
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
        assert_eq!(xml.matches("<DataArray").count(), 1 + 5 + 4);
    }

    #[test]
    fn mismatched_meshes_are_an_error_not_a_panic() {
        let (cells, meshes) = two_cubes();
        let e = write_vtu3(Vec::new(), &cells, &meshes[..1]).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert_eq!(e.to_string(), "3 cells but 1 cell meshes");
    }

    #[test]
    fn vtu2_one_polygon_per_loop() {
        let cells = square_cells();
        let (n, xml) = to_string(|b| write_vtu2(b, &cells));
        assert_eq!(n, 3);
        assert_well_formed(&xml);
        assert_eq!(attr(&xml, "NumberOfCells"), 3);
        assert_eq!(attr(&xml, "NumberOfPoints"), 12);
        assert_eq!(array(&xml, "Points").len(), 36);
        assert!(array(&xml, "Points").chunks(3).all(|p| p[2] == 0.0));
        assert_eq!(
            array(&xml, "connectivity"),
            (0..12).map(f64::from).collect::<Vec<_>>()
        );
        assert_eq!(array(&xml, "offsets"), [4.0, 8.0, 12.0]);
        assert_eq!(array(&xml, "types"), [7.0, 7.0, 7.0]);
        assert_eq!(array(&xml, "site"), [0.0, 2.0, 2.0]);
        assert_eq!(array(&xml, "volume"), [1.0, 2.0, 2.0]);
        assert!(!xml.contains("faces"));
    }
}

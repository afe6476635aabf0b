//! Wavefront OBJ groups (see the parent module's documentation).

use super::{ids, solid_cells, Num, BUF};
use std::io::{self, BufWriter, Write};
use tessellation::{Cell, Cell2, CellMesh};

/// Writes the 3D cells that have a boundary triangulation as OBJ groups, shrunk towards their
/// centroids by `shrink` (in `(0, 1]`; see the [module documentation](super)). Returns the
/// number of groups written.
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
    use super::super::fixtures::{square_cells, to_string, two_cubes};
    use super::*;
    use glam::DVec3;

    #[test]
    fn mismatched_meshes_are_an_error_not_a_panic() {
        let (cells, meshes) = two_cubes();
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

    #[test]
    fn written_obj_reads_back_through_the_obj_reader() {
        let (cells, meshes) = two_cubes();
        let (_, obj) = to_string(|b| write_obj3(b, &cells, &meshes, 1.0));
        let (mesh, _) = crate::obj::parse(std::path::Path::new("cells.obj"), obj.as_bytes())
            .expect("the reader takes what the writer writes");
        assert_eq!(mesh.vertices.len(), 16);
        assert_eq!(mesh.triangles.len(), 24);
        assert_eq!(mesh.vertices[9], DVec3::new(3.0, 0.0, 0.0));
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

//! The files of `vcvt animate track` (see the parent module's documentation): the template's
//! cells with their patch, the patches' poses per frame, a moved surface as an OBJ mesh.

use super::{CellRow, Num, BUF};
use glam::{DQuat, DVec3};
use std::io::{self, BufWriter, Write};

/// The header of [`write_template_csv`]: the per-cell CSV's columns and `patch`.
pub const TEMPLATE_HEADER: &str = "index,volume,cx,cy,cz,boundary,g,patch";

/// The header of [`write_poses_csv`].
pub const POSES_HEADER: &str = "frame,patch,qw,qx,qy,qz,tx,ty,tz";

/// One row of `poses.csv`: the rigid transform `x -> rot * x + trans` taking patch `patch` of
/// the template to frame `frame`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PoseRow {
    /// The frame number `k` (at time `k / fps`).
    pub frame: usize,
    /// The patch.
    pub patch: u32,
    /// The rotation (unit quaternion).
    pub rot: DQuat,
    /// The translation, applied after the rotation.
    pub trans: DVec3,
}

/// Writes the template's cells: the per-cell CSV's row and the cell's patch, header
/// [`TEMPLATE_HEADER`].
pub fn write_template_csv(
    out: impl Write,
    rows: impl IntoIterator<Item = (CellRow, u32)>,
) -> io::Result<()> {
    let mut w = BufWriter::with_capacity(BUF, out);
    writeln!(w, "{TEMPLATE_HEADER}")?;
    for (r, patch) in rows {
        super::cells_csv::write_fields(&mut w, &r)?;
        writeln!(w, ",{patch}")?;
    }
    w.flush()
}

/// Writes the poses, header [`POSES_HEADER`], one line a row (quaternion `w` first).
pub fn write_poses_csv(out: impl Write, rows: impl IntoIterator<Item = PoseRow>) -> io::Result<()> {
    let mut w = BufWriter::with_capacity(BUF, out);
    writeln!(w, "{POSES_HEADER}")?;
    for r in rows {
        let (q, t) = (r.rot, r.trans);
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{}",
            r.frame,
            r.patch,
            Num(q.w),
            Num(q.x),
            Num(q.y),
            Num(q.z),
            Num(t.x),
            Num(t.y),
            Num(t.z)
        )?;
    }
    w.flush()
}

/// Writes a triangle mesh (a soup is fine: pieces need not share vertices) as one OBJ object
/// with the comment line `# {comment}`; faces 1-based, in the given orientation.
pub fn write_obj_mesh(
    out: impl Write,
    comment: &str,
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
) -> io::Result<()> {
    if let Some(bad) = triangles
        .iter()
        .flatten()
        .find(|&&v| v as usize >= vertices.len())
    {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("vertex {bad} of {} referenced", vertices.len()),
        ));
    }
    let mut w = BufWriter::with_capacity(BUF, out);
    writeln!(w, "# {comment}")?;
    for p in vertices {
        writeln!(w, "v {} {} {}", Num(p.x), Num(p.y), Num(p.z))?;
    }
    for t in triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(f: impl FnOnce(&mut Vec<u8>) -> io::Result<()>) -> String {
        let mut buf = Vec::new();
        f(&mut buf).unwrap();
        String::from_utf8(buf).unwrap()
    }

    #[test]
    fn template_rows_carry_the_patch() {
        let row = CellRow {
            site: 3,
            volume: 0.5,
            centroid: DVec3::new(1.0, 2.0, 3.0),
            boundary: true,
            g: 0.08,
        };
        let s = text(|b| write_template_csv(b, [(row, 7)]));
        assert_eq!(
            s,
            format!("{TEMPLATE_HEADER}\n3,0.5,1.0,2.0,3.0,1,0.08,7\n")
        );
    }

    #[test]
    fn poses_round_trip_floats() {
        let rot = DQuat::from_rotation_z(0.3);
        let row = PoseRow {
            frame: 12,
            patch: 4,
            rot,
            trans: DVec3::new(0.1, -2.0, 1e-7),
        };
        let s = text(|b| write_poses_csv(b, [row]));
        let line = s.lines().nth(1).unwrap();
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[0], "12");
        assert_eq!(f[1], "4");
        assert_eq!(f[2].parse::<f64>().unwrap(), rot.w);
        assert_eq!(f[5].parse::<f64>().unwrap(), rot.z);
        assert_eq!(f[8], "1e-7");
    }

    #[test]
    fn obj_mesh_is_one_based_and_checked() {
        let v = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let s = text(|b| write_obj_mesh(b, "t", &v, &[[0, 1, 2]]));
        assert!(s.ends_with("f 1 2 3\n"), "{s}");
        let mut buf = Vec::new();
        let e = write_obj_mesh(&mut buf, "t", &v, &[[0, 1, 3]]).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    }
}

//! The per-cell CSV (see the parent module's documentation).

use super::{CellRow, Num, BUF};
use crate::CSV_HEADER;
use std::io::{self, BufWriter, Write};

/// Writes the per-cell CSV (see the [module documentation](super)): the header, then one line
/// per row.
pub fn write_csv(out: impl Write, rows: impl IntoIterator<Item = CellRow>) -> io::Result<()> {
    let mut w = BufWriter::with_capacity(BUF, out);
    writeln!(w, "{CSV_HEADER}")?;
    for r in rows {
        write_fields(&mut w, &r)?;
        writeln!(w)?;
    }
    w.flush()
}

/// One row's fields `index,volume,cx,cy,cz,boundary,g`, without the line end (the template
/// CSV of `vcvt animate track` appends its `patch`).
pub(crate) fn write_fields(w: &mut impl Write, r: &CellRow) -> io::Result<()> {
    let c = r.centroid;
    write!(
        w,
        "{},{},{},{},{},{},{}",
        r.site,
        Num(r.volume),
        Num(c.x),
        Num(c.y),
        Num(c.z),
        u8::from(r.boundary),
        Num(r.g)
    )
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::two_cubes;
    use super::*;
    use crate::cells_csv::{parse_cells_csv, Cz};
    use glam::DVec2;
    use tessellation::Cell2;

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
    fn written_csv_reads_back_bit_for_bit() {
        let (mut cells, _) = two_cubes();
        // awkward values: shortest round-trip forms with exponents, many digits
        cells[0].g = 0.1 + 0.2;
        cells[2].g = 1e-300;
        cells[2].centroid.z = -2.5e17;
        let mut buf = Vec::new();
        write_csv(&mut buf, cells.iter().map(CellRow::from)).unwrap();
        let back = parse_cells_csv(&buf, "cells.csv").unwrap();
        let g: Vec<u64> = back.g.iter().map(|g| g.to_bits()).collect();
        let want: Vec<u64> = cells.iter().map(|c| c.g.to_bits()).collect();
        assert_eq!(g, want);
        let boundary: Vec<bool> = cells.iter().map(|c| c.boundary).collect();
        assert_eq!(back.boundary, boundary);
        assert_eq!(
            back.cz,
            Cz::NonZero {
                line: 2,
                value: 0.5
            }
        );
        // 2D cells read back with every cz zero
        let cells2 = super::super::fixtures::square_cells();
        let mut buf = Vec::new();
        write_csv(&mut buf, cells2.iter().map(CellRow::from)).unwrap();
        let back = parse_cells_csv(&buf, "cells2.csv").unwrap();
        assert_eq!(back.cz, Cz::AllZero);
        assert_eq!(back.g.len(), 3);
        assert!(back.g[1].is_nan());
    }
}

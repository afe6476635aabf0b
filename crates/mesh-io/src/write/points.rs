//! Points files (see the parent module's documentation).

use std::io::{self, Write};

/// Buffer size of the points writer.
const BUF: usize = 1 << 16;

/// Writes points as lines of `D` coordinates separated by one space (shortest round-trip
/// formatting, `{:?}`), the format [`crate::xyz`] reads.
pub fn write_points<const D: usize>(
    out: impl Write,
    points: impl Iterator<Item = [f64; D]>,
) -> io::Result<()> {
    let mut w = io::BufWriter::with_capacity(BUF, out);
    for p in points {
        for (k, x) in p.iter().enumerate() {
            if k > 0 {
                write!(w, " ")?;
            }
            write!(w, "{x:?}")?;
        }
        writeln!(w)?;
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_one_a_line_shortest_form() {
        let mut buf = Vec::new();
        write_points(&mut buf, [[0.1, 1e-7, -2.0], [3.0, 0.0, 5e300]].into_iter()).unwrap();
        assert_eq!(
            String::from_utf8(buf).unwrap(),
            "0.1 1e-7 -2.0\n3.0 0.0 5e300\n"
        );
        let mut buf = Vec::new();
        write_points(&mut buf, [[0.5, 0.25]].into_iter()).unwrap();
        assert_eq!(String::from_utf8(buf).unwrap(), "0.5 0.25\n");
    }
}

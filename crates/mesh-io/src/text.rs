//! Shared helpers of the text parsers (OBJ, OFF, PLY): lines, tokens, numbers.

use geom_predicates::InputError;
use glam::DVec3;

/// The message for an inadmissible coordinate (without the axis).
pub(crate) fn coordinate_problem(e: InputError) -> String {
    e.to_string()
}

/// The lines of `bytes` as `(1-based number, content)`, without the line end (`\n` or `\r\n`)
/// and, on the first line, without a UTF-8 byte-order mark.
pub(crate) fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let trailing = bytes.is_empty() || bytes.last() == Some(&b'\n');
    let mut it = bytes.split(|&b| b == b'\n').enumerate().peekable();
    std::iter::from_fn(move || {
        let (k, line) = it.next()?;
        if trailing && it.peek().is_none() {
            return None; // the empty piece after the final newline
        }
        Some((k + 1, line.strip_suffix(b"\r").unwrap_or(line)))
    })
}

/// `line` up to a `#` comment.
pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(k) => &line[..k],
        None => line,
    }
}

/// The whitespace-separated fields of `line`.
pub(crate) fn fields(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|f| !f.is_empty())
}

/// A field for a message: lossy UTF-8, shortened to 40 characters.
pub(crate) fn show(field: &[u8]) -> String {
    let s = String::from_utf8_lossy(field);
    if s.chars().count() > 40 {
        let t: String = s.chars().take(37).collect();
        format!("{t}...")
    } else {
        s.into_owned()
    }
}

/// A floating-point field (`1`, `-2.5e3`, `inf`, `nan`, ...); `Err` is the message.
pub(crate) fn parse_f64(field: &[u8]) -> Result<f64, String> {
    std::str::from_utf8(field)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .ok_or_else(|| format!("'{}' is not a number", show(field)))
}

/// An integer field; `Err` is the message.
pub(crate) fn parse_i64(field: &[u8]) -> Result<i64, String> {
    std::str::from_utf8(field)
        .ok()
        .and_then(|s| s.parse::<i64>().ok())
        .ok_or_else(|| format!("'{}' is not an integer", show(field)))
}

/// A point from three coordinates, checked for the exact predicates; `Err` is the message.
pub(crate) fn point(x: f64, y: f64, z: f64) -> Result<DVec3, String> {
    let p = DVec3::new(x, y, z);
    geom_predicates::check_point3(p)
        .map(|()| p)
        .map_err(|(axis, e)| format!("{} {}", ["x", "y", "z"][axis], coordinate_problem(e)))
}

/// A point from the first three of `fields`; `Err` is the message.
pub(crate) fn point_fields(fields: &[&[u8]]) -> Result<DVec3, String> {
    if fields.len() < 3 {
        return Err(format!(
            "a vertex needs 3 coordinates, found {}",
            fields.len()
        ));
    }
    point(
        parse_f64(fields[0])?,
        parse_f64(fields[1])?,
        parse_f64(fields[2])?,
    )
}

/// Fan-triangulates the polygon `poly` (at least 3 corners) into `out`.
pub(crate) fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..poly.len().saturating_sub(1) {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_numbers_and_ends() {
        let got: Vec<(usize, &[u8])> = lines(b"\xEF\xBB\xBFa\r\nb\n\nc").collect();
        assert_eq!(got, vec![(1, &b"a"[..]), (2, b"b"), (3, b""), (4, b"c")]);
        let got: Vec<(usize, &[u8])> = lines(b"a\nb\n").collect();
        assert_eq!(got, vec![(1, &b"a"[..]), (2, b"b")]);
        assert_eq!(lines(b"").count(), 0);
    }

    #[test]
    fn numbers_and_points() {
        assert_eq!(parse_f64(b"-2.5e3"), Ok(-2500.0));
        assert!(parse_f64(b"1,5").unwrap_err().contains("'1,5'"));
        assert_eq!(parse_i64(b"-7"), Ok(-7));
        assert!(parse_i64(b"7.0").is_err());
        assert!(point(0.0, f64::NAN, 0.0)
            .unwrap_err()
            .starts_with("y coordinate is NaN"));
        assert!(point(0.0, 0.0, 1e-300)
            .unwrap_err()
            .starts_with("z coordinate"));
        assert_eq!(strip_comment(b"v 1 # c"), b"v 1 ");
        assert_eq!(show(&[b'x'; 50]).len(), 40);
        let mut out = Vec::new();
        fan(&[4, 5, 6, 7, 8], &mut out);
        assert_eq!(out, vec![[4, 5, 6], [4, 6, 7], [4, 7, 8]]);
    }
}

//! Reading points files (`.xyz`).
//!
//! Format: one point per line, whitespace-separated coordinates (`x y z` in 3D, `x y` in 2D),
//! `#` starts a comment (a whole line or the end of one), blank lines are ignored, `\r\n` line
//! ends and a leading UTF-8 byte-order mark are accepted. Every error names the file and the
//! line.
//!
//! The parser works on bytes (a non-UTF-8 byte in a comment is harmless). It counts the points
//! first, so that the output is allocated once and exactly: reading `n` points costs the file
//! text plus `24 n` bytes, and the text is freed before the caller goes on. Files of 1 MiB or more
//! are parsed in parallel (rayon's current pool), in chunks of whole lines.

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::fmt;
use std::path::Path;

/// Why a points file could not be read.
#[derive(Debug)]
pub enum InputError {
    /// The file could not be read at all.
    Read {
        /// The file, as given.
        file: String,
        /// The operating system's reason.
        error: std::io::Error,
    },
    /// A line of the file is malformed.
    Line {
        /// The file, as given.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        problem: LineProblem,
    },
}

/// What is wrong with one line of a points file.
#[derive(Clone, Debug, PartialEq)]
pub enum LineProblem {
    /// The line has the wrong number of coordinates.
    Arity {
        /// Coordinates a point has (the dimension).
        expected: usize,
        /// Coordinates found on the line.
        found: usize,
    },
    /// A field is not a number (the field, possibly shortened).
    NotANumber(String),
    /// Coordinate `axis` (0 = x) is NaN.
    NaN {
        /// Axis of the bad coordinate.
        axis: usize,
    },
    /// Coordinate `axis` is infinite (the field as written: `inf`, `1e999`, ...).
    Infinite {
        /// Axis of the bad coordinate.
        axis: usize,
        /// The field.
        field: String,
    },
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl fmt::Display for LineProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LineProblem::Arity { expected, found } => {
                write!(f, "expected {expected} coordinates, found {found}")?;
                if *found == 2 && *expected == 3 {
                    write!(f, " (this command needs 3D points `x y z`)")?;
                }
                if *found == 3 && *expected == 2 {
                    write!(f, " (this command needs 2D points `x y`)")?;
                }
                Ok(())
            }
            LineProblem::NotANumber(s) => write!(f, "'{s}' is not a number"),
            LineProblem::NaN { axis } => write!(f, "{} coordinate is NaN", AXES[*axis]),
            LineProblem::Infinite { axis, field } => {
                write!(f, "{} coordinate is infinite ('{field}')", AXES[*axis])
            }
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InputError::Read { file, error } => {
                write!(f, "cannot read {file}: {}", crate::io_reason(error))
            }
            InputError::Line {
                file,
                line,
                problem,
            } => write!(f, "{file}:{line}: {problem}"),
        }
    }
}

impl std::error::Error for InputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            InputError::Read { error, .. } => Some(error),
            InputError::Line { .. } => None,
        }
    }
}

/// Reads a 3D points file (`x y z` a line). See the module documentation for the format.
pub fn read_points3(path: impl AsRef<Path>) -> Result<Vec<DVec3>, InputError> {
    read_points(path.as_ref(), DVec3::from_array)
}

/// Reads a 2D points file (`x y` a line). See the module documentation for the format.
pub fn read_points2(path: impl AsRef<Path>) -> Result<Vec<DVec2>, InputError> {
    read_points(path.as_ref(), DVec2::from_array)
}

fn read_points<const D: usize, P: Copy + Default + Send>(
    path: &Path,
    make: fn([f64; D]) -> P,
) -> Result<Vec<P>, InputError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|error| InputError::Read {
        file: name.clone(),
        error,
    })?;
    let points = parse_bytes(&bytes, &name, make)?;
    drop(bytes);
    Ok(points)
}

/// Parses the text of a 3D points file; `name` is the file name used in error messages.
#[cfg_attr(not(test), allow(dead_code))] // API for the commands to come (and the tests)
pub fn parse_points3(text: &str, name: &str) -> Result<Vec<DVec3>, InputError> {
    parse_bytes(text.as_bytes(), name, DVec3::from_array)
}

/// Parses the text of a 2D points file; `name` is the file name used in error messages.
#[cfg_attr(not(test), allow(dead_code))] // API for the commands to come (and the tests)
pub fn parse_points2(text: &str, name: &str) -> Result<Vec<DVec2>, InputError> {
    parse_bytes(text.as_bytes(), name, DVec2::from_array)
}

/// Files smaller than this are parsed on one thread.
const PARALLEL_MIN_BYTES: usize = 1 << 20;

#[cfg(test)]
fn parse_bytes3(bytes: &[u8], name: &str) -> Result<Vec<DVec3>, InputError> {
    parse_bytes(bytes, name, DVec3::from_array)
}

/// Parses rows of `D` coordinates into points made by `make`.
fn parse_bytes<const D: usize, P: Copy + Default + Send>(
    bytes: &[u8],
    name: &str,
    make: fn([f64; D]) -> P,
) -> Result<Vec<P>, InputError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let threads = rayon::current_num_threads();
    let parallel = threads > 1 && bytes.len() >= PARALLEL_MIN_BYTES;
    let chunks = split_lines(bytes, if parallel { 4 * threads } else { 1 });
    // Pass 1: lines and points of each chunk, so that the output is allocated once, exactly.
    let counts: Vec<(usize, usize)> = if parallel {
        chunks.par_iter().map(|c| count_rows(c)).collect()
    } else {
        chunks.iter().map(|c| count_rows(c)).collect()
    };
    let total = counts.iter().map(|&(_, rows)| rows).sum();
    let mut points = vec![P::default(); total];
    // Pass 2: each chunk parses into its own part of the output.
    let mut jobs = Vec::with_capacity(chunks.len());
    let mut rest = points.as_mut_slice();
    let mut first_line = 0;
    for (&chunk, &(lines, rows)) in chunks.iter().zip(&counts) {
        let (out, tail) = std::mem::take(&mut rest).split_at_mut(rows);
        rest = tail;
        jobs.push((chunk, first_line, out));
        first_line += lines;
    }
    let parse = |(chunk, first_line, out): (&[u8], usize, &mut [P])| {
        let mut k = 0;
        parse_rows::<D>(chunk, first_line, name, |_, p| {
            // Pass 1 counted exactly these rows; `get_mut` only guards against a bug.
            if let Some(slot) = out.get_mut(k) {
                *slot = make(p);
            }
            k += 1;
        })
    };
    let results: Vec<Result<(), InputError>> = if parallel {
        jobs.into_par_iter().map(parse).collect()
    } else {
        jobs.into_iter().map(parse).collect()
    };
    // The first error in file order (each chunk stopped at its first one).
    results.into_iter().collect::<Result<(), _>>()?;
    Ok(points)
}

/// Cuts `bytes` into about `parts` pieces of whole lines.
fn split_lines(bytes: &[u8], parts: usize) -> Vec<&[u8]> {
    let size = bytes.len().div_ceil(parts.max(1)).max(1);
    let mut chunks = Vec::with_capacity(parts + 1);
    let mut start = 0;
    while start < bytes.len() {
        let end = (start + size).min(bytes.len());
        let end = match bytes[end..].iter().position(|&b| b == b'\n') {
            Some(k) => end + k + 1,
            None => bytes.len(),
        };
        chunks.push(&bytes[start..end]);
        start = end;
    }
    chunks
}

/// The number of `\n` and the number of lines that hold a point (a field before any `#`) of a
/// text: the same rule as [`parse_rows`].
fn count_rows(bytes: &[u8]) -> (usize, usize) {
    let (mut lines, mut rows) = (0, 0);
    let n = bytes.len();
    let mut i = 0;
    while i < n {
        while i < n && is_blank(bytes[i]) {
            i += 1;
        }
        if i < n && bytes[i] != b'\n' && bytes[i] != b'#' {
            rows += 1;
        }
        match bytes[i..].iter().position(|&b| b == b'\n') {
            Some(k) => {
                i += k + 1;
                lines += 1;
            }
            None => break,
        }
    }
    (lines, rows)
}

/// The line number (1-based) of the point `index` (0-based, in file order) of a points file
/// that parsed (in any dimension), to name it in a message; `None` if the file cannot be read
/// again or is shorter.
pub fn point_line(path: impl AsRef<Path>, index: usize) -> Option<usize> {
    let bytes = std::fs::read(path).ok()?;
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
    // The rule of `count_rows`: a line holds a point when a field comes before any `#`.
    bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .filter(|(_, line)| {
            line.iter()
                .find(|&&b| !is_blank(b))
                .is_some_and(|&b| b != b'#')
        })
        .nth(index)
        .map(|(k, _)| k + 1)
}

#[inline]
fn is_blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

/// A field for a message: lossy UTF-8, at most 40 characters.
fn show_field(field: &[u8]) -> String {
    let s = String::from_utf8_lossy(field);
    if s.chars().count() > 40 {
        let mut t: String = s.chars().take(40).collect();
        t.push_str("...");
        t
    } else {
        s.into_owned()
    }
}

/// Parses rows of `D` numbers, calling `row(line, coordinates)` for each in order; the text
/// starts after line `first_line` of the file (for line numbers).
fn parse_rows<const D: usize>(
    bytes: &[u8],
    first_line: usize,
    name: &str,
    mut row: impl FnMut(usize, [f64; D]),
) -> Result<(), InputError> {
    let err = |line: usize, problem: LineProblem| InputError::Line {
        file: name.to_string(),
        line,
        problem,
    };
    let n = bytes.len();
    let mut i = 0;
    let mut line = first_line;
    while i < n {
        line += 1;
        let mut vals = [0.0f64; D];
        let mut found = 0usize;
        loop {
            while i < n && is_blank(bytes[i]) {
                i += 1;
            }
            if i >= n || bytes[i] == b'\n' {
                break;
            }
            if bytes[i] == b'#' {
                while i < n && bytes[i] != b'\n' {
                    i += 1;
                }
                break;
            }
            let start = i;
            while i < n && !is_blank(bytes[i]) && bytes[i] != b'\n' && bytes[i] != b'#' {
                i += 1;
            }
            let field = &bytes[start..i];
            let x = std::str::from_utf8(field)
                .ok()
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| err(line, LineProblem::NotANumber(show_field(field))))?;
            if found < D {
                vals[found] = x;
            }
            found += 1;
        }
        i += 1; // the '\n'
        if found == 0 {
            continue;
        }
        if found != D {
            return Err(err(line, LineProblem::Arity { expected: D, found }));
        }
        for (axis, &x) in vals.iter().enumerate() {
            if x.is_nan() {
                return Err(err(line, LineProblem::NaN { axis }));
            }
            if x.is_infinite() {
                // Find the field again for the message (error path only).
                let field = field_of_line(bytes, line - first_line, axis);
                return Err(err(line, LineProblem::Infinite { axis, field }));
            }
        }
        row(line, vals);
    }
    Ok(())
}

/// Field `k` of line `line` (1-based), for messages.
fn field_of_line(bytes: &[u8], line: usize, k: usize) -> String {
    let text = bytes.split(|&b| b == b'\n').nth(line - 1).unwrap_or(&[]);
    let text = text.split(|&b| b == b'#').next().unwrap_or(&[]);
    text.split(|&b| is_blank(b))
        .filter(|f| !f.is_empty())
        .nth(k)
        .map(show_field)
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Vec<DVec3>, InputError> {
        parse_points3(s, "t.xyz")
    }

    crate::line_error_fn!(InputError, LineProblem);

    #[test]
    fn simple() {
        let p = parse("0 0 0\n1 2 3\n").unwrap();
        assert_eq!(p, vec![DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0)]);
        // No final newline, tabs and repeated blanks.
        let p = parse("  1\t2   3").unwrap();
        assert_eq!(p, vec![DVec3::new(1.0, 2.0, 3.0)]);
    }

    #[test]
    fn comments_and_blank_lines() {
        let text = "# header\n\n1 2 3 # trailing\n   \n\t# indented comment\n4 5 6#tight\n\n";
        let p = parse(text).unwrap();
        assert_eq!(
            p,
            vec![DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)]
        );
    }

    #[test]
    fn crlf_and_bom() {
        let p = parse("\u{feff}1 2 3\r\n4 5 6\r\n\r\n# c\r\n").unwrap();
        assert_eq!(
            p,
            vec![DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)]
        );
        // Line numbers count CRLF lines.
        let (line, _, msg) = line_error("1 2 3\r\n\r\n1 2\r\n");
        assert_eq!(line, 3);
        assert!(
            msg.starts_with("t.xyz:3: expected 3 coordinates, found 2"),
            "{msg}"
        );
    }

    #[test]
    fn scientific_notation() {
        let p = parse("1e3 -2.5E-2 +.5\n-0 1.e2 7E+1\n").unwrap();
        assert_eq!(p[0], DVec3::new(1000.0, -0.025, 0.5));
        assert_eq!(p[1], DVec3::new(0.0, 100.0, 70.0));
        assert!(p[1].x.is_sign_negative());
    }

    #[test]
    fn two_coordinates() {
        let (line, problem, msg) = line_error("1 2 3\n# c\n4 5\n");
        assert_eq!(line, 3);
        assert_eq!(
            problem,
            LineProblem::Arity {
                expected: 3,
                found: 2
            }
        );
        assert!(
            msg.starts_with("t.xyz:3: expected 3 coordinates, found 2"),
            "{msg}"
        );
    }

    #[test]
    fn four_coordinates() {
        let (line, problem, msg) = line_error("1 2 3\n1 2 3 4 # c\n");
        assert_eq!(line, 2);
        assert_eq!(
            problem,
            LineProblem::Arity {
                expected: 3,
                found: 4
            }
        );
        assert_eq!(msg, "t.xyz:2: expected 3 coordinates, found 4");
        let (line, _, _) = line_error("7\n");
        assert_eq!(line, 1);
    }

    #[test]
    fn not_a_number() {
        let (line, problem, msg) = line_error("1 2 3\n\n1 abc 3\n");
        assert_eq!(line, 3);
        assert_eq!(problem, LineProblem::NotANumber("abc".into()));
        assert_eq!(msg, "t.xyz:3: 'abc' is not a number");
        // Commas are not separators.
        let (_, problem, _) = line_error("1,2,3\n");
        assert_eq!(problem, LineProblem::NotANumber("1,2,3".into()));
        // Long garbage is shortened; invalid UTF-8 does not fail the parser.
        let e = parse_bytes3(b"1 2 \xff\xfe\n", "b.xyz").unwrap_err();
        assert!(e.to_string().starts_with("b.xyz:1: '"), "{e}");
        let long = "x".repeat(1000);
        let (_, problem, _) = line_error(&format!("1 2 {long}"));
        let LineProblem::NotANumber(s) = problem else {
            panic!()
        };
        assert!(s.len() < 50);
    }

    #[test]
    fn nan_and_infinity() {
        let (line, problem, msg) = line_error("1 2 3\n1 2 3\n0 0 0\n1 1 1\n1 NaN 2\n");
        assert_eq!(line, 5);
        assert_eq!(problem, LineProblem::NaN { axis: 1 });
        assert!(
            msg.contains("t.xyz:5:") && msg.contains("coordinate is NaN"),
            "{msg}"
        );
        let (line, problem, msg) = line_error("1 2 3\n1 2 inf\n");
        assert_eq!(line, 2);
        assert_eq!(
            problem,
            LineProblem::Infinite {
                axis: 2,
                field: "inf".into()
            }
        );
        assert!(
            msg.contains("t.xyz:2:") && msg.contains("infinite"),
            "{msg}"
        );
        // Overflow to infinity is named as written.
        let (line, problem, _) = line_error("# c\n-1e999 0 0\n");
        assert_eq!(line, 2);
        assert_eq!(
            problem,
            LineProblem::Infinite {
                axis: 0,
                field: "-1e999".into()
            }
        );
    }

    #[test]
    fn empty_file() {
        assert!(parse("").unwrap().is_empty());
        assert!(parse("\n\n# only comments\n  \n").unwrap().is_empty());
    }

    #[test]
    fn missing_file_message() {
        let e = read_points3("/nonexistent/dir/bad.xyz").unwrap_err();
        assert_eq!(
            e.to_string(),
            "cannot read /nonexistent/dir/bad.xyz: No such file or directory"
        );
    }

    /// A text of about 1.5 MiB with comments, blank lines, CRLF and lines of every kind.
    fn big_text(rows: usize) -> String {
        let mut s = String::from("\u{feff}# big\n");
        for i in 0..rows {
            match i % 7 {
                0 => s += &format!("{i} {}.5 -{i}e-3 # row\n", i + 1),
                1 => s += "\n   \t\n# comment only\r\n",
                2 => s += &format!("\t{i}.25\t1e2 3 \r\n"),
                _ => s += &format!("{} {} {}\n", i as f64 * 0.1, i, 2 * i),
            }
        }
        s
    }

    fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    #[test]
    fn parallel_parse_matches_sequential() {
        let text = big_text(120_000);
        assert!(text.len() > 2 * PARALLEL_MIN_BYTES);
        let one = in_pool(1, || parse(&text).unwrap());
        let four = in_pool(4, || parse(&text).unwrap());
        let rows = (0..120_000).filter(|i| i % 7 != 1).count();
        assert_eq!(one.len(), rows);
        assert_eq!(one, four);
        assert_eq!(one[0], DVec3::new(0.0, 1.5, -0.0));
        // Chunks are whole lines and cover the text.
        let b = text.as_bytes();
        for parts in [1, 2, 3, 7, 64, 10_000] {
            let chunks = split_lines(b, parts);
            assert_eq!(chunks.iter().map(|c| c.len()).sum::<usize>(), b.len());
            assert!(chunks[..chunks.len() - 1]
                .iter()
                .all(|c| c.ends_with(b"\n")));
            let lines: usize = chunks.iter().map(|c| count_rows(c).0).sum();
            assert_eq!(lines, b.iter().filter(|&&c| c == b'\n').count());
        }
    }

    #[test]
    fn parallel_parse_reports_the_first_error_by_line() {
        let text = big_text(120_000);
        let lines: Vec<&str> = text.split('\n').collect();
        // Errors near the end and in the middle: the earliest one is reported.
        let mut bad = lines.clone();
        let (early, late) = (lines.len() / 2 + 3, lines.len() - 10);
        bad[late - 1] = "1 2";
        bad[early - 1] = "1 2 x";
        let bad = bad.join("\n");
        for threads in [1, 4] {
            let e = in_pool(threads, || parse(&bad).unwrap_err());
            assert_eq!(e.to_string(), format!("t.xyz:{early}: 'x' is not a number"));
        }
        let mut inf = lines.clone();
        inf[late - 1] = "1 2 -inf";
        let inf = inf.join("\n");
        let e = in_pool(4, || parse(&inf).unwrap_err());
        assert_eq!(
            e.to_string(),
            format!("t.xyz:{late}: z coordinate is infinite ('-inf')")
        );
    }

    #[test]
    fn two_dimensional_points() {
        let p = parse_points2("# xy\n1 2\n\n-3.5 4e1 # c\n", "s.xy").unwrap();
        assert_eq!(p, vec![DVec2::new(1.0, 2.0), DVec2::new(-3.5, 40.0)]);
        let e = parse_points2("1 2\n1 2 3\n", "s.xy").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.xy:2: expected 2 coordinates, found 3 (this command needs 2D points `x y`)"
        );
        let e = parse_points2("1 2\n7\n", "s.xy").unwrap_err();
        assert_eq!(e.to_string(), "s.xy:2: expected 2 coordinates, found 1");
        let e = parse_points2("1 nan\n", "s.xy").unwrap_err();
        assert_eq!(e.to_string(), "s.xy:1: y coordinate is NaN");
        // The parallel path gives the same points.
        let text: String = (0..100_000).map(|i| format!("{i} {}.5\n", 2 * i)).collect();
        assert!(text.len() > PARALLEL_MIN_BYTES);
        let seq = in_pool(1, || parse_points2(&text, "s.xy").unwrap());
        let par = in_pool(4, || parse_points2(&text, "s.xy").unwrap());
        assert_eq!(seq.len(), 100_000);
        assert_eq!(seq, par);
        assert_eq!(par[99_999], DVec2::new(99_999.0, 199_998.5));
    }

    #[test]
    fn point_lines() {
        let dir = std::env::temp_dir().join(format!("vcvt-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("p.xyz");
        std::fs::write(&f, "# c\n1 2 3\n\n4 5 6 # x\n7 8 9\n").unwrap();
        assert_eq!(point_line(&f, 0), Some(2));
        assert_eq!(point_line(&f, 1), Some(4));
        assert_eq!(point_line(&f, 2), Some(5));
        assert_eq!(point_line(&f, 3), None);
        // any dimension
        std::fs::write(&f, "\u{feff}# c\n1 2\n  \t\n  # 4 5\n4 5\n").unwrap();
        assert_eq!(point_line(&f, 0), Some(2));
        assert_eq!(point_line(&f, 1), Some(5));
        assert_eq!(point_line(&f, 2), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! Reading the per-cell CSV that `vcvt clip --out` writes (`index,volume,cx,cy,cz,boundary,g`,
//! written by [`crate::write::write_csv`]), for `vcvt regularity`.
//!
//! # What is accepted
//! - The first non-blank line is the header: comma-separated column names (blanks around a
//!   name are ignored, names are case-sensitive). It must name the columns `boundary` and `g`;
//!   no name may appear twice. The contract's header `index,volume,cx,cy,cz,boundary,g` is the
//!   usual one, but the columns may come in any order and other columns may be added (an
//!   unknown column is carried along unchecked), so that a script can filter or extend the
//!   file. Without a `cz` column the dimension cannot be detected and must be given.
//! - Every later non-blank line is one cell, with exactly as many comma-separated fields as the
//!   header. Checked fields: `boundary` is `0` or `1`; `g` is a positive number, or NaN for an
//!   empty cell (`nan` is what `vcvt clip` writes for one) — an infinite `g` is an error, and so
//!   is a NaN `g` on a row whose `volume` is positive (a cell with volume has a G; a NaN there
//!   is a broken computation, not an empty cell); `index` is a non-negative integer; `volume`,
//!   `cx`, `cy` and `cz` are numbers (Rust's `f64` syntax: `0.5`, `1e-7`, `nan`, `inf`).
//! - `\r\n` line ends and a leading UTF-8 byte-order mark are accepted; there are no comments
//!   and no quoted fields.
//!
//! At least one cell row is required. Every error names the file and, where it applies, the
//! line (`FILE:LINE: problem`).

use std::fmt;
use std::path::Path;

/// The header line of the per-cell CSV (without the line end), as `vcvt clip --out` writes it.
pub const CSV_HEADER: &str = "index,volume,cx,cy,cz,boundary,g";

/// The cells of a per-cell CSV, as `vcvt regularity` needs them: one entry per row, in file
/// order.
#[derive(Clone, Debug, PartialEq)]
pub struct CellsCsv {
    /// G of each cell (NaN for an empty cell; never infinite).
    pub g: Vec<f64>,
    /// Whether each cell meets the shape's boundary.
    pub boundary: Vec<bool>,
    /// What the `cz` column says about the dimension.
    pub cz: Cz,
}

/// What the `cz` column of a per-cell CSV says about the dimension of the tessellation.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Cz {
    /// The file has no `cz` column.
    Missing,
    /// Every row has `cz == 0` exactly (`0`, `0.0`, `-0.0`), as in every 2D file.
    AllZero,
    /// The first row with another `cz`.
    NonZero {
        /// Its 1-based line.
        line: usize,
        /// Its `cz`.
        value: f64,
    },
}

/// Why a per-cell CSV could not be read.
#[derive(Debug)]
pub enum CsvError {
    /// The file could not be read at all.
    Read {
        /// The file, as given.
        file: String,
        /// The operating system's reason.
        error: std::io::Error,
    },
    /// A line of the file is malformed (the header included).
    Line {
        /// The file, as given.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        problem: CsvProblem,
    },
    /// The file has a header but no cell row.
    NoCells {
        /// The file, as given.
        file: String,
    },
}

/// What is wrong with one line of a per-cell CSV.
#[derive(Clone, Debug, PartialEq)]
pub enum CsvProblem {
    /// The file holds no line at all (no header).
    NoHeader,
    /// The header does not name a required column.
    MissingColumn(&'static str),
    /// The header names a column twice.
    DuplicateColumn(String),
    /// A row has the wrong number of fields.
    Fields {
        /// Fields of the header.
        expected: usize,
        /// Fields found on the line.
        found: usize,
    },
    /// A field of a number column is not a number.
    NotANumber {
        /// The column.
        column: &'static str,
        /// The field (possibly shortened).
        field: String,
    },
    /// The `index` field is not a non-negative integer.
    NotAnIndex(String),
    /// The `boundary` field is not `0` or `1`.
    Boundary(String),
    /// A finite `g` that is zero or negative (G of a cell is at least the ball's 0.0770).
    NonPositiveG(String),
    /// An infinite `g` (no cell has one; an empty cell's is `nan`).
    InfiniteG(String),
    /// A NaN `g` on a row whose volume is positive (only an empty cell has no G).
    NanG {
        /// The row's volume.
        volume: f64,
    },
    /// The line is not UTF-8 text.
    NotUtf8,
}

impl fmt::Display for CsvProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CsvProblem::NoHeader => write!(
                f,
                "empty file: expected the per-cell CSV header `{CSV_HEADER}`"
            ),
            CsvProblem::MissingColumn(c) => write!(
                f,
                "the header has no column `{c}` (the per-cell CSV header is `{CSV_HEADER}`)"
            ),
            CsvProblem::DuplicateColumn(c) => write!(f, "the header names column `{c}` twice"),
            CsvProblem::Fields { expected, found } => write!(
                f,
                "expected {expected} comma-separated fields (as in the header), found {found}"
            ),
            CsvProblem::NotANumber { column, field } => {
                write!(f, "{column}: '{field}' is not a number")
            }
            CsvProblem::NotAnIndex(s) => write!(f, "index: '{s}' is not a non-negative integer"),
            CsvProblem::Boundary(s) => write!(f, "boundary: '{s}' is not 0 or 1"),
            CsvProblem::NonPositiveG(s) => write!(
                f,
                "g: {s} is not positive (G of a cell is positive; nan marks an empty cell)"
            ),
            CsvProblem::InfiniteG(s) => write!(
                f,
                "g: {s} is infinite (G of a cell is finite; nan marks an empty cell)"
            ),
            CsvProblem::NanG { volume } => write!(
                f,
                "g: nan on a cell of volume {volume:e} (only an empty cell, of volume 0, has no G)"
            ),
            CsvProblem::NotUtf8 => write!(f, "not UTF-8 text"),
        }
    }
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CsvError::Read { file, error } => {
                write!(f, "cannot read {file}: {}", crate::io_reason(error))
            }
            CsvError::Line {
                file,
                line,
                problem,
            } => write!(f, "{file}:{line}: {problem}"),
            CsvError::NoCells { file } => write!(f, "{file}: no cell rows after the header"),
        }
    }
}

impl std::error::Error for CsvError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CsvError::Read { error, .. } => Some(error),
            _ => None,
        }
    }
}

/// Reads a per-cell CSV (see the module documentation).
pub fn read_cells_csv(path: impl AsRef<Path>) -> Result<CellsCsv, CsvError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|error| CsvError::Read {
        file: name.clone(),
        error,
    })?;
    parse_cells_csv(&bytes, &name)
}

/// The known columns, in the contract's order.
const COLUMNS: [&str; 7] = ["index", "volume", "cx", "cy", "cz", "boundary", "g"];
const INDEX: usize = 0;
const VOLUME: usize = 1;
const CZ: usize = 4;
const BOUNDARY: usize = 5;
const G: usize = 6;

/// A field for a message: at most 40 characters.
fn show(field: &str) -> String {
    if field.chars().count() > 40 {
        let mut t: String = field.chars().take(40).collect();
        t.push_str("...");
        t
    } else {
        field.to_string()
    }
}

/// Parses the text of a per-cell CSV; `name` is the file's name for messages.
pub fn parse_cells_csv(bytes: &[u8], name: &str) -> Result<CellsCsv, CsvError> {
    let err = |line: usize, problem: CsvProblem| CsvError::Line {
        file: name.to_string(),
        line,
        problem,
    };
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    // Non-blank lines, numbered from 1, as text.
    let mut lines = bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .map(|(k, l)| (k + 1, l.strip_suffix(b"\r").unwrap_or(l)))
        .filter(|(_, l)| !l.iter().all(u8::is_ascii_whitespace))
        .map(|(k, l)| {
            std::str::from_utf8(l)
                .map(|s| (k, s))
                .map_err(|_| err(k, CsvProblem::NotUtf8))
        });
    let (header_line, header) = match lines.next() {
        Some(h) => h?,
        None => return Err(err(1, CsvProblem::NoHeader)),
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    for (k, n) in names.iter().enumerate() {
        if !n.is_empty() && names[..k].contains(n) {
            return Err(err(header_line, CsvProblem::DuplicateColumn(show(n))));
        }
    }
    // `position[c]`: the field of known column `c`, if the header has it.
    let position: [Option<usize>; 7] = COLUMNS.map(|c| names.iter().position(|n| *n == c));
    for required in [BOUNDARY, G] {
        if position[required].is_none() {
            return Err(err(
                header_line,
                CsvProblem::MissingColumn(COLUMNS[required]),
            ));
        }
    }
    let mut cells = CellsCsv {
        g: Vec::new(),
        boundary: Vec::new(),
        cz: if position[CZ].is_some() {
            Cz::AllZero
        } else {
            Cz::Missing
        },
    };
    for row in lines {
        let (line, text) = row?;
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(err(
                line,
                CsvProblem::Fields {
                    expected: names.len(),
                    found: fields.len(),
                },
            ));
        }
        let (mut g, mut boundary, mut volume) = (f64::NAN, false, None);
        for (c, &column) in COLUMNS.iter().enumerate() {
            let Some(field) = position[c].and_then(|k| fields.get(k).copied()) else {
                continue;
            };
            match c {
                INDEX => {
                    field
                        .parse::<u64>()
                        .map_err(|_| err(line, CsvProblem::NotAnIndex(show(field))))?;
                }
                BOUNDARY => {
                    boundary = match field {
                        "0" => false,
                        "1" => true,
                        _ => return Err(err(line, CsvProblem::Boundary(show(field)))),
                    }
                }
                _ => {
                    let x = field.parse::<f64>().map_err(|_| {
                        err(
                            line,
                            CsvProblem::NotANumber {
                                column,
                                field: show(field),
                            },
                        )
                    })?;
                    if c == G {
                        if x.is_infinite() {
                            return Err(err(line, CsvProblem::InfiniteG(show(field))));
                        }
                        if x.is_finite() && x <= 0.0 {
                            return Err(err(line, CsvProblem::NonPositiveG(show(field))));
                        }
                        if let Some(v) = volume.filter(|v: &f64| x.is_nan() && *v > 0.0) {
                            return Err(err(line, CsvProblem::NanG { volume: v }));
                        }
                        g = x;
                    } else if c == VOLUME {
                        volume = Some(x);
                    } else if c == CZ && x != 0.0 && cells.cz == Cz::AllZero {
                        cells.cz = Cz::NonZero { line, value: x };
                    }
                }
            }
        }
        cells.g.push(g);
        cells.boundary.push(boundary);
    }
    if cells.g.is_empty() {
        return Err(CsvError::NoCells {
            file: name.to_string(),
        });
    }
    Ok(cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<CellsCsv, CsvError> {
        parse_cells_csv(s.as_bytes(), "c.csv")
    }

    crate::line_error_fn!(CsvError, CsvProblem);

    #[test]
    fn contract_file() {
        let c = parse(
            "index,volume,cx,cy,cz,boundary,g\n\
             0,0.5,0.1,0.2,0.3,1,0.08\n\
             1,0.0,9.0,9.0,9.0,0,nan\n\
             2,0.5,0.1,0.2,0.0,0,0.079\n",
        )
        .unwrap();
        assert_eq!(c.g.len(), 3);
        assert_eq!(c.g[0], 0.08);
        assert!(c.g[1].is_nan());
        assert_eq!(c.g[2], 0.079);
        assert_eq!(c.boundary, [true, false, false]);
        assert_eq!(
            c.cz,
            Cz::NonZero {
                line: 2,
                value: 0.3
            }
        );
    }

    #[test]
    fn two_dimensional_file_has_all_cz_zero() {
        let c = parse(
            "index,volume,cx,cy,cz,boundary,g\r\n0,1,0,0,0.0,0,0.08\r\n1,1,0,0,-0.0,1,0.09\r\n",
        )
        .unwrap();
        assert_eq!(c.cz, Cz::AllZero);
        assert_eq!(c.boundary, [false, true]);
    }

    #[test]
    fn other_column_orders_and_extra_columns() {
        // BOM, blanks around names and fields, blank lines, an unknown column, no cz.
        let c = parse("\u{feff} g , boundary ,note\n\n0.08, 0 ,anything\n  \n0.09,1,x\n").unwrap();
        assert_eq!(c.g, [0.08, 0.09]);
        assert_eq!(c.boundary, [false, true]);
        assert_eq!(c.cz, Cz::Missing);
    }

    #[test]
    fn header_problems() {
        let (line, p, msg) = line_error("index,volume,cx,cy,cz,boundary\n0,1,0,0,0,0\n");
        assert_eq!((line, p), (1, CsvProblem::MissingColumn("g")));
        assert!(
            msg.starts_with("c.csv:1: ") && msg.contains(CSV_HEADER),
            "{msg}"
        );
        let (line, p, _) = line_error("\n\ng,g,boundary\n");
        assert_eq!((line, p), (3, CsvProblem::DuplicateColumn("g".into())));
        let (line, p, _) = line_error("");
        assert_eq!((line, p), (1, CsvProblem::NoHeader));
        let (line, p, _) = line_error(" \n\r\n");
        assert_eq!((line, p), (1, CsvProblem::NoHeader));
        // a points file given by mistake
        let (_, p, _) = line_error("0.5 0.5 0.5\n");
        assert_eq!(p, CsvProblem::MissingColumn("boundary"));
        assert!(matches!(
            parse("index,volume,cx,cy,cz,boundary,g\n"),
            Err(CsvError::NoCells { .. })
        ));
    }

    #[test]
    fn row_problems_name_their_line() {
        let h = "index,volume,cx,cy,cz,boundary,g\n0,1,0,0,0,0,0.08\n";
        let (line, p, msg) = line_error(&format!("{h}1,1,0,0,0,0\n"));
        assert_eq!(
            (line, p),
            (
                3,
                CsvProblem::Fields {
                    expected: 7,
                    found: 6
                }
            )
        );
        assert!(msg.starts_with("c.csv:3: expected 7"), "{msg}");
        let (line, p, _) = line_error(&format!("{h}\n1,1,0,0,0,0,0.08,5\n"));
        assert_eq!(
            (line, p),
            (
                4,
                CsvProblem::Fields {
                    expected: 7,
                    found: 8
                }
            )
        );
        let (line, p, msg) = line_error(&format!("{h}1,1,0,zero,0,0,0.08\n"));
        assert_eq!(
            (line, p),
            (
                3,
                CsvProblem::NotANumber {
                    column: "cy",
                    field: "zero".into()
                }
            )
        );
        assert!(msg.contains("cy: 'zero' is not a number"), "{msg}");
        let (_, p, _) = line_error(&format!("{h}1,1,0,0,0,0,0.08x\n"));
        assert!(matches!(p, CsvProblem::NotANumber { column: "g", .. }));
        let (_, p, _) = line_error(&format!("{h}-1,1,0,0,0,0,0.08\n"));
        assert_eq!(p, CsvProblem::NotAnIndex("-1".into()));
        let (_, p, _) = line_error(&format!("{h}1,1,0,0,0,2,0.08\n"));
        assert_eq!(p, CsvProblem::Boundary("2".into()));
        let (_, p, _) = line_error(&format!("{h}1,1,0,0,0,true,0.08\n"));
        assert_eq!(p, CsvProblem::Boundary("true".into()));
        let (_, p, _) = line_error(&format!("{h}1,1,0,0,0,0,-0.08\n"));
        assert_eq!(p, CsvProblem::NonPositiveG("-0.08".into()));
        let (_, p, _) = line_error(&format!("{h}1,1,0,0,0,0,0\n"));
        assert_eq!(p, CsvProblem::NonPositiveG("0".into()));
        let mut bad = h.as_bytes().to_vec();
        bad.extend_from_slice(b"1,1,0,0,0,0,0.0\xff8\n");
        match parse_cells_csv(&bad, "c.csv") {
            Err(CsvError::Line { line, problem, .. }) => {
                assert_eq!((line, problem), (3, CsvProblem::NotUtf8))
            }
            other => panic!("{other:?}"),
        }
        // a long field is shortened in the message
        let long = "y".repeat(100);
        let (_, _, msg) = line_error(&format!("{h}1,1,{long},0,0,0,0.08\n"));
        assert!(msg.len() < 120, "{msg}");
    }

    #[test]
    fn infinite_g_is_an_error_and_nan_marks_an_empty_cell() {
        let c = parse("boundary,g\n0,NaN\n1,nan\n").unwrap();
        assert!(c.g.iter().all(|g| g.is_nan()));
        let (line, p, msg) = line_error("boundary,g\n0,0.08\n1,inf\n");
        assert_eq!((line, p), (3, CsvProblem::InfiniteG("inf".into())));
        assert!(msg.starts_with("c.csv:3: g: inf is infinite"), "{msg}");
        let (line, p, _) = line_error("boundary,g\n1,-inf\n");
        assert_eq!((line, p), (2, CsvProblem::InfiniteG("-inf".into())));
        // nan on a cell with a volume: not an empty cell
        let (line, p, msg) = line_error("volume,boundary,g\n0,0,nan\n0.5,1,nan\n");
        assert_eq!((line, p), (3, CsvProblem::NanG { volume: 0.5 }));
        assert!(
            msg.starts_with("c.csv:3: g: nan on a cell of volume 5e-1"),
            "{msg}"
        );
        // a huge finite G is a value
        let c = parse("boundary,g\n0,1e308\n").unwrap();
        assert_eq!(c.g, vec![1e308]);
    }

    #[test]
    fn missing_file_names_it() {
        let e = read_cells_csv("/nonexistent/cells.csv").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("cannot read /nonexistent/cells.csv: "),
            "{msg}"
        );
        assert!(!msg.contains("os error"), "{msg}");
    }
}

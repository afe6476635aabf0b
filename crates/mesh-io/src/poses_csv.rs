//! Reading `poses.csv` of `vcvt animate track` (`frame,patch,qw,qx,qy,qz,tx,ty,tz`, written by
//! [`crate::write::write_poses_csv`]), for `vcvt animate simulate`.
//!
//! The first non-blank line is the header, exactly [`crate::write::POSES_HEADER`]; every later
//! non-blank line one pose: a frame and a patch (non-negative integers), a quaternion of
//! finite components, not zero (it is normalised), and a finite translation. Every error names
//! the file and the line.

use crate::write::{PoseRow, POSES_HEADER};
use glam::{DQuat, DVec3};
use std::fmt;
use std::path::{Path, PathBuf};

/// A `poses.csv` that cannot be read: `FILE:LINE: problem` (line 0: the whole file).
#[derive(Debug, Clone, PartialEq)]
pub struct PosesError {
    /// The file.
    pub path: PathBuf,
    /// The 1-based line (0 for the file as a whole).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for PosesError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.path.display(), self.message)
        } else {
            write!(f, "{}:{}: {}", self.path.display(), self.line, self.message)
        }
    }
}

impl std::error::Error for PosesError {}

/// Reads a `poses.csv` file.
pub fn read_poses_csv(path: impl AsRef<Path>) -> Result<Vec<PoseRow>, PosesError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| PosesError {
        path: path.to_path_buf(),
        line: 0,
        message: e.to_string(),
    })?;
    parse_poses_csv(&bytes, path)
}

/// Parses `poses.csv` text (`path` names it in errors).
pub fn parse_poses_csv(bytes: &[u8], path: &Path) -> Result<Vec<PoseRow>, PosesError> {
    let err = |line: usize, message: String| PosesError {
        path: path.to_path_buf(),
        line,
        message,
    };
    let text = std::str::from_utf8(bytes).map_err(|e| err(0, format!("not UTF-8: {e}")))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut rows = Vec::new();
    let mut header = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if !header {
            if line != POSES_HEADER {
                return Err(err(
                    i + 1,
                    format!("the header is '{line}', not '{POSES_HEADER}'"),
                ));
            }
            header = true;
            continue;
        }
        rows.push(parse_row(line).map_err(|m| err(i + 1, m))?);
    }
    if rows.is_empty() {
        return Err(err(0, "no pose rows".into()));
    }
    Ok(rows)
}

/// One row.
fn parse_row(line: &str) -> Result<PoseRow, String> {
    let f: Vec<&str> = line.split(',').map(str::trim).collect();
    if f.len() != 9 {
        return Err(format!(
            "{} fields, not 9 (frame,patch,qw,qx,qy,qz,tx,ty,tz)",
            f.len()
        ));
    }
    let int = |k: usize, name: &str| {
        f[k].parse::<u64>()
            .map_err(|_| format!("{name} '{}' is not a non-negative integer", f[k]))
    };
    let num = |k: usize| match f[k].parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("field {} '{}' is not a finite number", k + 1, f[k])),
    };
    let frame = int(0, "frame")? as usize;
    let patch = u32::try_from(int(1, "patch")?).map_err(|_| "patch too large".to_string())?;
    let q = DQuat::from_xyzw(num(3)?, num(4)?, num(5)?, num(2)?);
    if q.length() == 0.0 {
        return Err("the quaternion is zero".into());
    }
    Ok(PoseRow {
        frame,
        patch,
        rot: q.normalize(),
        trans: DVec3::new(num(6)?, num(7)?, num(8)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::write::write_poses_csv;

    #[test]
    fn round_trip_and_errors_name_the_line() {
        let rows = [
            PoseRow {
                frame: 3,
                patch: 1,
                rot: DQuat::from_rotation_x(0.3),
                trans: DVec3::new(1.0, -2.0, 1e-7),
            },
            PoseRow {
                frame: 4,
                patch: 0,
                rot: DQuat::IDENTITY,
                trans: DVec3::ZERO,
            },
        ];
        let mut out = Vec::new();
        write_poses_csv(&mut out, rows.iter().copied()).unwrap();
        let back = parse_poses_csv(&out, Path::new("p.csv")).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[0].trans, rows[0].trans);
        assert!(back[0].rot.angle_between(rows[0].rot) < 1e-15);
        let bad = format!("{POSES_HEADER}\n0,0,1,0,0,0,0,0,0\n1,x,1,0,0,0,0,0,0\n");
        let e = parse_poses_csv(bad.as_bytes(), Path::new("p.csv")).unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.to_string().starts_with("p.csv:3: patch 'x'"), "{e}");
        let e = parse_poses_csv(b"frame,patch\n", Path::new("p.csv")).unwrap_err();
        assert!(e.to_string().contains("header"), "{e}");
        let nan = format!("{POSES_HEADER}\n0,0,nan,0,0,0,0,0,0\n");
        assert!(parse_poses_csv(nan.as_bytes(), Path::new("p.csv")).is_err());
    }
}

//! A reader of the oriented point clouds of `../shared/pointclouds` for the tests and the
//! example (the crate sits below `mesh-io` in the layering, so it cannot use that reader even
//! as a dev-dependency): PLY, ascii or binary little-endian, vertex properties `x y z nx ny nz`
//! as float or double, other vertex properties skipped.

use glam::DVec3;
use std::path::Path;

/// Points and normals of `path`.
pub fn read_oriented_ply(path: &Path) -> Result<(Vec<DVec3>, Vec<DVec3>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .ok_or("no end_header")?
        + 11;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|e| e.to_string())?;
    let (mut binary, mut count, mut in_vertex) = (false, 0usize, false);
    let mut props: Vec<(String, usize)> = Vec::new();
    for line in header.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["format", f, ..] => binary = *f == "binary_little_endian",
            ["element", what, n] => {
                in_vertex = *what == "vertex";
                if in_vertex {
                    count = n.parse().map_err(|_| "bad vertex count")?;
                }
            }
            ["property", ty, name] if in_vertex => {
                let size = if matches!(*ty, "double" | "float64") {
                    8
                } else {
                    4
                };
                props.push((name.to_string(), size));
            }
            _ => {}
        }
    }
    let index = |n: &str| {
        props
            .iter()
            .position(|p| p.0 == n)
            .ok_or(format!("no property {n}"))
    };
    let idx = [
        index("x")?,
        index("y")?,
        index("z")?,
        index("nx")?,
        index("ny")?,
        index("nz")?,
    ];
    let mut values = vec![0.0; props.len()];
    let (mut pts, mut nrm) = (Vec::with_capacity(count), Vec::with_capacity(count));
    let text = if binary {
        ""
    } else {
        std::str::from_utf8(&bytes[end..]).map_err(|e| e.to_string())?
    };
    let mut words = text.split_whitespace();
    let mut at = end;
    for _ in 0..count {
        for (k, (_, size)) in props.iter().enumerate() {
            values[k] = if binary {
                let b = bytes.get(at..at + size).ok_or("truncated")?;
                at += size;
                if *size == 8 {
                    f64::from_le_bytes(b.try_into().expect("8 bytes"))
                } else {
                    f32::from_le_bytes(b.try_into().expect("4 bytes")) as f64
                }
            } else {
                words
                    .next()
                    .ok_or("truncated")?
                    .parse()
                    .map_err(|_| "bad number")?
            };
        }
        pts.push(DVec3::new(values[idx[0]], values[idx[1]], values[idx[2]]));
        nrm.push(DVec3::new(values[idx[3]], values[idx[4]], values[idx[5]]));
    }
    Ok((pts, nrm))
}

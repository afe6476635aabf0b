//! Our Marching Cubes beside scikit-image's.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::time::Instant;

use crate::harness::{workspace_root, Result};

pub(super) fn mc_speed(sizes: &[usize]) -> Result<String> {
    let mut md = String::new();
    let mut ours: HashMap<(String, usize), (f64, usize)> = HashMap::new();
    for shape in ["sphere", "torus"] {
        for &n in sizes {
            let (v, o, h) = marching_cubes::sdf::chapter5_grid(shape, n);
            let g = marching_cubes::Grid::new(&v, [n; 3]).with_frame(o, h);
            let mut ts = Vec::new();
            let mut tris = 0;
            for _ in 0..5 {
                let t0 = Instant::now();
                let m = marching_cubes::marching_cubes(&g, 0.0)?;
                ts.push(t0.elapsed().as_secs_f64());
                tris = m.triangles.len();
            }
            ts.sort_by(f64::total_cmp);
            ours.insert((shape.to_string(), n), (ts[2], tris));
        }
    }
    let script = workspace_root().join("crates/marching-cubes/tools/skimage_bench.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .args(sizes.iter().map(|n| n.to_string()))
        .output();
    let mut theirs: HashMap<(String, usize), (f64, usize)> = HashMap::new();
    let mut version = String::new();
    match out {
        Ok(o) if o.status.success() => {
            for l in String::from_utf8_lossy(&o.stdout).lines() {
                // RESULT skimage_mc sphere n=100^3 median=0.1234 runs=[...] verts=.. tris=.. (scikit-image X, ...)
                let w: Vec<&str> = l.split_whitespace().collect();
                if w.len() < 8 || w[0] != "RESULT" {
                    continue;
                }
                let n = w[3]
                    .trim_start_matches("n=")
                    .trim_end_matches("^3")
                    .parse::<usize>();
                let t = w[4].trim_start_matches("median=").parse::<f64>();
                let tris = w
                    .iter()
                    .find_map(|x| x.strip_prefix("tris=")?.parse::<usize>().ok());
                if let (Ok(n), Ok(t), Some(tris)) = (n, t, tris) {
                    theirs.insert((w[2].to_string(), n), (t, tris));
                }
                if let Some(i) = l.find("(scikit-image") {
                    version = l[i + 1..]
                        .split(',')
                        .next()
                        .unwrap_or("")
                        .trim_start_matches("scikit-image ")
                        .to_string();
                }
            }
        }
        Ok(o) => {
            writeln!(
                md,
                "scikit-image run failed: {}",
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            )?;
        }
        Err(e) => writeln!(md, "python3 not run: {e}")?,
    }
    writeln!(md, "Median of 5 runs each, the same grids (the chapter 5 signed distances over [-1.5, 1.5]^3), one after the other on {}; ours with {} rayon threads, scikit-image {}:\n", crate::reproduce_ch4::machine(), std::thread::available_parallelism().map_or(1, |n| n.get()), if version.is_empty() { "(not run)".into() } else { version })?;
    writeln!(
        md,
        "| grid | ours (s) | scikit-image (s) | speed-up | triangles (ours / theirs) |"
    )?;
    writeln!(md, "|---|---|---|---|---|")?;
    let mut held = true;
    for shape in ["sphere", "torus"] {
        for &n in sizes {
            let k = (shape.to_string(), n);
            let (t, tris) = ours[&k];
            match theirs.get(&k) {
                Some(&(s, st)) => {
                    held &= t <= s;
                    writeln!(
                        md,
                        "| {shape} {n}^3 | {t:.4} | {s:.4} | {:.2}x | {tris} / {st} |",
                        s / t
                    )?;
                }
                None => {
                    held = false;
                    writeln!(md, "| {shape} {n}^3 | {t:.4} | – | – | {tris} / – |")?;
                }
            }
        }
    }
    writeln!(
        md,
        "\n- Our MC is at least as fast as scikit-image's on these grids: **{}**.",
        if held { "held" } else { "not held" }
    )?;
    Ok(md)
}

//! Implicit surface reconstruction of an oriented point cloud ([`ImlsSurface`]): load, build,
//! evaluate on a 100^3 grid, and check the sign at points pushed in and out along the normals.
//!
//! ```text
//! cargo run -p implicit-clip --release --example reconstruct -- [cloud.ply|cloud.xyz] [h_factor]
//! ```
//!
//! The default cloud is `../shared/pointclouds/gargoyle.ply` (relative to the workspace).

use glam::DVec3;
use implicit_clip::points::{read_points, ImlsParams, ImlsSurface};
use implicit_clip::Implicit;
use rayon::prelude::*;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().map_or_else(
        || {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../../shared/pointclouds/gargoyle.ply"
            ))
        },
        PathBuf::from,
    );
    let mut params = ImlsParams::default();
    if let Some(h) = args.get(1) {
        match h.parse::<f64>() {
            Ok(h) => params.h_factor = h,
            Err(_) => {
                eprintln!("h_factor {h:?} is not a number");
                return ExitCode::FAILURE;
            }
        }
    }
    let t = Instant::now();
    let cloud = match read_points(&path) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::FAILURE;
        }
    };
    let read = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let f = match ImlsSurface::with_params(&cloud, params) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("{}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    };
    let build = t.elapsed().as_secs_f64();
    println!(
        "{}: {} points, read {:.0} ms; IMLS build {:.0} ms (spacing {:.4}, h = {} x spacing = \
         {:.4}, normals flipped: {}) on {} threads",
        path.display(),
        cloud.len(),
        read * 1e3,
        build * 1e3,
        f.spacing(),
        params.h_factor,
        f.h(),
        f.flipped(),
        rayon::current_num_threads()
    );

    // a 100^3 grid over the box
    let n = 100usize;
    let (lo, hi) = f.bbox();
    let step = (hi - lo) / (n - 1) as f64;
    let t = Instant::now();
    let inside = (0..n * n * n)
        .into_par_iter()
        .map(|m| {
            let p =
                lo + DVec3::new((m % n) as f64, ((m / n) % n) as f64, (m / (n * n)) as f64) * step;
            usize::from(f.value(p) < 0.0)
        })
        .sum::<usize>();
    let grid = t.elapsed().as_secs_f64();
    println!(
        "grid {n}^3: {:.2} s, {:.2} M evaluations/s, {:.1} % of the nodes inside",
        grid,
        (n * n * n) as f64 / grid / 1e6,
        100.0 * inside as f64 / (n * n * n) as f64
    );

    // near-surface evaluations (the expensive ones): the in/out test
    let normals = f.normals();
    for k in [0.25, 0.5, 1.0, 2.0] {
        let delta = k * f.spacing();
        let t = Instant::now();
        let (ins, outs) = cloud
            .points
            .par_iter()
            .zip(normals)
            .map(|(&p, &nm)| {
                (
                    usize::from(f.value(p - nm * delta) < 0.0),
                    usize::from(f.value(p + nm * delta) > 0.0),
                )
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        let dt = t.elapsed().as_secs_f64();
        let m = cloud.len() as f64;
        println!(
            "pushed by {k} x spacing ({delta:.4}) along the normals: inside {:.3} %, outside \
             {:.3} % ({:.2} M near-surface evaluations/s)",
            100.0 * ins as f64 / m,
            100.0 * outs as f64 / m,
            2.0 * m / dt / 1e6
        );
    }
    ExitCode::SUCCESS
}

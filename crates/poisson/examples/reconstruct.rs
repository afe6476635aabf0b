//! `cargo run --release -p poisson --example reconstruct -- POINTS.ply [DEPTH] [RUNS]`: times the
//! reconstruction of an oriented point cloud and prints the phases, the node counts per depth
//! and the iso-value (one JSON line per run).

use geometry::Implicit;
use poisson::{PoissonParams, PoissonSurface};
use std::path::Path;

#[path = "../tests/common/mod.rs"]
mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map_or("../shared/pointclouds/gargoyle.ply", |s| s.as_str());
    let depth: u32 = args.get(2).map_or(Ok(8), |s| s.parse())?;
    let runs: usize = args.get(3).map_or(Ok(1), |s| s.parse())?;
    let (points, normals) = common::read_oriented_ply(Path::new(path))?;
    let params = PoissonParams {
        depth,
        ..Default::default()
    };
    for _ in 0..runs {
        let t = std::time::Instant::now();
        let s = PoissonSurface::new(&points, &normals, &params)?;
        let secs = t.elapsed().as_secs_f64();
        // Point queries: one million values near the samples (single thread).
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for k in 0..1_000_000usize {
            let p = points[k % points.len()];
            acc += s.value(p + 1e-3 * (k % 7) as f64 * normals[k % normals.len()]);
        }
        let per_query_ns = t.elapsed().as_secs_f64() * 1e3;
        std::hint::black_box(acc);
        let tm = s.timings();
        // Sample value at the points (should be near zero) as a sanity figure.
        let mean_abs: f64 =
            points.iter().map(|p| s.value(*p).abs()).sum::<f64>() / points.len() as f64;
        println!(
            "{{\"seconds\":{secs:.4},\"tree\":{:.4},\"divergence\":{:.4},\"solve\":{:.4},\"iso\":{:.4},\"iso_value\":{:.6},\"nodes\":{},\"per_depth\":{:?},\"mean_abs_value_at_points\":{mean_abs:.5},\"ns_per_value\":{per_query_ns:.0}}}",
            tm.tree.as_secs_f64(),
            tm.divergence.as_secs_f64(),
            tm.solve.as_secs_f64(),
            tm.iso.as_secs_f64(),
            s.iso_value(),
            s.node_count(),
            s.nodes_per_depth()
        );
    }
    Ok(())
}

//! Times `marching_cubes` (median of 5) on the chapter 5 sphere and torus SDF grids
//! (50^3, 100^3, 200^3 over [-1.5, 1.5]^3, torus R = 1, r = 0.4): the same grids as
//! `tools/skimage_bench.py` (and `../shared/anchors/skimage_mc.py`), for side-by-side runs.
//!
//! `cargo run -p marching-cubes --release --example mc_bench`

use marching_cubes::{marching_cubes, sdf, Grid};
use std::time::Instant;

fn main() {
    println!("rayon threads: {}", rayon::current_num_threads());
    for shape in ["sphere", "torus"] {
        for n in [50, 100, 200] {
            let (v, o, h) = sdf::chapter5_grid(shape, n);
            let g = Grid::new(&v, [n, n, n]).with_frame(o, h);
            let mut ts = Vec::new();
            let mut tris = 0;
            let mut verts = 0;
            for _ in 0..5 {
                let t0 = Instant::now();
                let m = marching_cubes(&g, 0.0).expect("valid grid");
                ts.push(t0.elapsed().as_secs_f64());
                tris = m.triangles.len();
                verts = m.vertices.len();
            }
            ts.sort_by(f64::total_cmp);
            println!(
                "RESULT ours_mc {shape} n={n}^3 median={:.4} runs={:?} verts={verts} tris={tris}",
                ts[2],
                ts.iter()
                    .map(|t| (t * 1e4).round() / 1e4)
                    .collect::<Vec<_>>()
            );
        }
    }
}

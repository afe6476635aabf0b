//! Where a frame's decomposition spends its time: `cargo run --release -p animate --example
//! decompose_timing -- MODEL [CELLS] [ITERATIONS] [THREADS] [RUNS]`.

use animate::decompose::{decompose, DecomposeOptions};
use std::path::PathBuf;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().expect("MODEL"));
    let num = |a: Option<String>, d: usize| a.and_then(|s| s.parse().ok()).unwrap_or(d);
    let cells = num(args.next(), 5000);
    let iterations = num(args.next(), 10);
    let threads = num(args.next(), 2);
    let runs = num(args.next(), 3);
    let (mesh, _) = mesh_io::load_validated(&path).expect("mesh");
    println!(
        "{}: {} vertices, {} triangles, volume {:.6e}",
        path.display(),
        mesh.vertices.len(),
        mesh.triangles.len(),
        mesh.volume()
    );
    for run in 0..runs {
        let opts = DecomposeOptions {
            cells,
            iterations,
            seed: run as u64,
            threads,
            meshes: false,
        };
        let f = decompose(&mesh, &opts).expect("decompose");
        let t = &f.times;
        let p = &t.optimiser_clip_phases;
        println!(
            "  optimiser clips: delaunay {:.3} surface {:.3} flags {:.3} cells {:.3} = {:.3}; optimiser's own {:.3}",
            p.delaunay,
            p.surface,
            p.flags,
            p.cells,
            p.delaunay + p.surface + p.flags + p.cells,
            t.optimise - (p.delaunay + p.surface + p.flags + p.cells)
        );
        println!(
            "run {run}: {:.3} s  (domain {:.3}, init {:.3}, optimise {:.3} [{} evals, {:.4} s/eval], final {:.3} [delaunay {:.3} surface {:.3} flags {:.3} cells {:.3}]); {} iterations, E {:.6e}",
            f.seconds,
            t.domain,
            t.init,
            t.optimise,
            f.evaluations,
            t.optimise / f.evaluations as f64,
            t.final_clip,
            t.final_clip_phases.delaunay,
            t.final_clip_phases.surface,
            t.final_clip_phases.flags,
            t.final_clip_phases.cells,
            f.iterations,
            f.energy
        );
        if run == 0 {
            stats(&mesh, &f.sites);
        }
    }
}

/// The counters of one clip of the optimised sites.
fn stats(mesh: &geometry::TriMesh, sites: &[glam::DVec3]) {
    let c = voronoi_clip::clip(mesh, sites, &voronoi_clip::ClipOptions::default()).expect("clip");
    println!("{:?}", c.stats);
}

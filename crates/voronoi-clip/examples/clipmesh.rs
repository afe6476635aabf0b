//! Times the clip of N sites sampled inside a mesh: `clipmesh MESH.obj N [threads] [runs]`;
//! `cube` as the mesh is the unit cube as 12 triangles.
use voronoi_clip::mesh::{load_validated, sample_inside};
use voronoi_clip::{clip, ClipOptions};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let path = std::path::Path::new(&a[1]);
    let n: usize = a.get(2).map(|s| s.parse().unwrap()).unwrap_or(100_000);
    let threads: usize = a.get(3).map(|s| s.parse().unwrap()).unwrap_or(0);
    let runs: usize = a.get(4).map(|s| s.parse().unwrap()).unwrap_or(3);
    let mesh = if a[1] == "cube" {
        voronoi_clip::mesh::TriMesh::cube(glam::DVec3::ZERO, glam::DVec3::ONE)
    } else {
        load_validated(path).unwrap().0
    };
    let sites = sample_inside(&mesh, n, 7);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..runs {
            let t0 = std::time::Instant::now();
            let c = clip(
                &mesh,
                &sites,
                &ClipOptions {
                    threads,
                    meshes: false,
                    winding: false,
                },
            )
            .unwrap();
            let dt = t0.elapsed().as_secs_f64();
            let vol: f64 = c.cells.iter().map(|c| c.volume).sum();
            println!(
                "{} tris={} n={n} time={dt:.3}s rel={:.1e} {:?} {:?}",
                path.display(),
                mesh.triangles.len(),
                (vol - mesh.volume()).abs() / mesh.volume(),
                c.stats,
                c.times
            );
        }
    });
}

//! Times one clip of N uniform random sites in the unit cube (a 12-triangle mesh):
//! `cliptime N [threads]`.
use glam::DVec3;
use voronoi_clip::{clip_mesh, ClipOptions};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map(|s| s.parse().unwrap()).unwrap_or(100_000);
    let threads: usize = a.get(2).map(|s| s.parse().unwrap()).unwrap_or(0);
    let mut s = 0x1234_5678_9abc_def1u64;
    let mut f = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let sites: Vec<DVec3> = (0..n).map(|_| DVec3::new(f(), f(), f())).collect();
    let cube = voronoi_clip::mesh::TriMesh::cube(DVec3::ZERO, DVec3::ONE);
    let (v, t) = (&cube.vertices, &cube.triangles);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..3 {
            let t0 = std::time::Instant::now();
            let c = clip_mesh(
                v,
                t,
                &sites,
                &ClipOptions {
                    threads,
                    meshes: false,
                },
            )
            .unwrap();
            let dt = t0.elapsed().as_secs_f64();
            let vol: f64 = c.cells.iter().map(|c| c.volume).sum();
            println!(
                "n={n} time={dt:.3}s volume-1={:.2e} stats={:?} {:?}",
                vol - 1.0,
                c.stats,
                c.times
            );
        }
    });
}

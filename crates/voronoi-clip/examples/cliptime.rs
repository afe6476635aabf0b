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
    let v: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64))
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let t: Vec<[u32; 3]> = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..3 {
            let t0 = std::time::Instant::now();
            let c = clip_mesh(
                &v,
                &t,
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

//! Times the clip of a k^3 cubic lattice of sites in the box [0, k]^3 (every box face on
//! bisector planes, every boundary Voronoi vertex on the surface): `cliplattice K`.
use glam::DVec3;
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{clip, ClipOptions};

fn main() {
    let k: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(20);
    let mesh = TriMesh::cube(DVec3::ZERO, DVec3::splat(k as f64));
    let mut sites = Vec::new();
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                sites.push(DVec3::new(x as f64, y as f64, z as f64) + 0.5);
            }
        }
    }
    for _ in 0..2 {
        let t0 = std::time::Instant::now();
        let c = clip(&mesh, &sites, &ClipOptions::default()).unwrap();
        let worst = c
            .cells
            .iter()
            .map(|c| (c.volume - 1.0).abs())
            .fold(0.0, f64::max);
        println!(
            "k={k} n={} time={:.3}s worst |vol-1|={worst:.1e} {:?} {:?}",
            sites.len(),
            t0.elapsed().as_secs_f64(),
            c.stats,
            c.times
        );
    }
}

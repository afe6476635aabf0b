//! Times `geometry::minkowski` on 5000 random cell-like pairs of convex polyhedra (hulls of 27
//! perturbed points on a sphere), median µs per morph, beside the reference: the exact hull of
//! all `|A| · |B|` pair sums.
//!
//! `cargo run --release -p geometry --example minkowski_speed`

use geometry::hull::convex_hull;
use geometry::minkowski::MorphBuilder;
use geometry::rng::SplitMix64;
use glam::DVec3;
use std::time::Instant;

/// 27 points on a sphere of radius about 1 around a random centre, radii perturbed by 10 %.
fn cell(rng: &mut SplitMix64) -> Vec<DVec3> {
    let centre = rng.in_box(DVec3::splat(-0.5), DVec3::splat(0.5));
    (0..27)
        .map(|_| centre + rng.direction() * rng.range(0.9, 1.1))
        .collect()
}

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() {
    let mut rng = SplitMix64::new(7);
    let inputs: Vec<(Vec<DVec3>, Vec<DVec3>)> = (0..5000)
        .map(|_| (cell(&mut rng), cell(&mut rng)))
        .collect();
    let mut builder = MorphBuilder::default();
    let mut times = Vec::with_capacity(inputs.len());
    let (mut verts, mut tris, mut cands) = (0usize, 0usize, 0usize);
    let all = Instant::now();
    for (a, b) in &inputs {
        let t = Instant::now();
        match builder.build(a, b) {
            Ok(m) => {
                verts += m.pairs.len();
                tris += m.triangles.len();
                cands += builder.candidates_len();
            }
            Err(e) => eprintln!("morph failed: {e}"),
        }
        times.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let total = all.elapsed().as_secs_f64();
    let n = inputs.len() as f64;
    println!(
        "minkowski_morph: {} morphs in {total:.3} s, median {:.1} µs, mean {:.1} vertices, {:.1} triangles, {:.1} candidates after pruning",
        inputs.len(),
        median(times),
        verts as f64 / n,
        tris as f64 / n,
        cands as f64 / n
    );
    let mut times = Vec::new();
    for (a, b) in inputs.iter().take(1000) {
        let t = Instant::now();
        let h = (convex_hull(a).ok(), convex_hull(b).ok());
        times.push(t.elapsed().as_secs_f64() * 1e6);
        std::hint::black_box(h);
    }
    println!("the two input hulls alone: median {:.1} µs", median(times));
    let mut times = Vec::new();
    for (a, b) in inputs.iter().take(200) {
        let t = Instant::now();
        let sums: Vec<DVec3> = a
            .iter()
            .flat_map(|&p| b.iter().map(move |&q| p + q))
            .collect();
        let h = convex_hull(&sums);
        times.push(t.elapsed().as_secs_f64() * 1e6);
        std::hint::black_box(h.ok());
    }
    println!(
        "reference (hull of all pair sums): median {:.1} µs over {} morphs",
        median(times),
        times.len()
    );
}

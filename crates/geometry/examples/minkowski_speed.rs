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

fn median(t: &[f64]) -> f64 {
    quantile(t, 0.5)
}

fn quantile(t: &[f64], q: f64) -> f64 {
    let mut t = t.to_vec();
    t.sort_by(f64::total_cmp);
    t.get(((t.len() as f64 * q) as usize).min(t.len().saturating_sub(1)))
        .copied()
        .unwrap_or(f64::NAN)
}

/// A Voronoi cell of a random point set: the cell of the origin among 40 random sites in a
/// ball, as the polar dual of the hull of the sites' inverted points `2 x / |x|^2` (one
/// vertex `n / h` per hull triangle `n · x = h`): faces with many, rounded, nearly coplanar
/// vertices, as the clippers give them.
fn voronoi_cell(rng: &mut SplitMix64) -> Vec<DVec3> {
    loop {
        let q: Vec<DVec3> = (0..40)
            .map(|_| {
                let x = rng.direction() * rng.range(0.6, 2.5);
                2.0 * x / x.length_squared()
            })
            .collect();
        let Ok(h) = convex_hull(&q) else { continue };
        let verts: Vec<DVec3> = h
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| q[k as usize]);
                let n = (b - a).cross(c - a);
                n / n.dot(a)
            })
            .collect();
        if verts.iter().all(|v| v.is_finite() && v.length() < 10.0) {
            return verts;
        }
    }
}

/// Times the morphs of `inputs`; prints the median and the sizes, then the median of each
/// morph's fastest of three runs.
fn time_morphs(name: &str, inputs: &[(Vec<DVec3>, Vec<DVec3>)]) {
    let mut builder = MorphBuilder::default();
    let mut times = Vec::with_capacity(inputs.len());
    let (mut verts, mut tris, mut cands) = (0usize, 0usize, 0usize);
    let all = Instant::now();
    for (a, b) in inputs {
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
    let nin = inputs.iter().map(|(a, b)| a.len() + b.len()).sum::<usize>() as f64 / (2.0 * n);
    println!(
        "{name}: {} morphs ({nin:.1} input points each) in {total:.3} s, median {:.1} µs, \
         90 % {:.1} µs; mean {:.1} vertices, {:.1} triangles, {:.1} candidates after pruning",
        inputs.len(),
        median(&times),
        quantile(&times, 0.9),
        verts as f64 / n,
        tris as f64 / n,
        cands as f64 / n
    );
    // the same morphs twice more, each at its fastest of the three: robust to a loaded machine
    for _ in 0..2 {
        for ((a, b), best) in inputs.iter().zip(&mut times) {
            let t = Instant::now();
            std::hint::black_box(builder.build(a, b).ok());
            *best = best.min(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    println!(
        "{name}: best of 3 runs per morph: median {:.1} µs, 90 % {:.1} µs",
        median(&times),
        quantile(&times, 0.9)
    );
}

/// Times the reference on the first `k` of `inputs`: the exact hull of all pair sums.
fn time_reference(name: &str, inputs: &[(Vec<DVec3>, Vec<DVec3>)], k: usize) {
    let mut times = Vec::new();
    for (a, b) in inputs.iter().take(k) {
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
        "{name}: reference (hull of all pair sums): median {:.1} µs over {} morphs",
        median(&times),
        times.len()
    );
}

fn main() {
    let mut rng = SplitMix64::new(7);
    let sphere: Vec<(Vec<DVec3>, Vec<DVec3>)> = (0..5000)
        .map(|_| (cell(&mut rng), cell(&mut rng)))
        .collect();
    time_morphs("sphere cells", &sphere);
    time_reference("sphere cells", &sphere, 200);
    let voronoi: Vec<(Vec<DVec3>, Vec<DVec3>)> = (0..5000)
        .map(|_| (voronoi_cell(&mut rng), voronoi_cell(&mut rng)))
        .collect();
    time_morphs("Voronoi cells", &voronoi);
    time_reference("Voronoi cells", &voronoi, 200);
}

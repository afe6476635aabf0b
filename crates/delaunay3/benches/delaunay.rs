#![allow(missing_docs)]
//! Criterion benchmarks of the triangulation: uniform random points, an exactly degenerate grid
//! and a BCC lattice (co-spherical everywhere), sequential and parallel, and a rebuild after a
//! small motion (the CVT inner loop). The side-by-side comparison with CGAL is
//! `cargo xtask bench delaunay`.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use delaunay3::{sort::Rng, BuildOptions, Triangulation};
use glam::DVec3;

fn uniform(n: usize, seed: u64) -> Vec<DVec3> {
    let mut r = Rng::new(seed);
    let mut f = || (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (0..n).map(|_| DVec3::new(f(), f(), f())).collect()
}

fn shuffled(mut v: Vec<DVec3>) -> Vec<DVec3> {
    let mut r = Rng::new(3);
    for i in (1..v.len()).rev() {
        let j = r.below(i + 1);
        v.swap(i, j);
    }
    v
}

fn grid(m: usize) -> Vec<DVec3> {
    let s = 1.0 / 64.0;
    shuffled(
        (0..m * m * m)
            .map(|i| DVec3::new((i % m) as f64, (i / m % m) as f64, (i / m / m) as f64) * s)
            .collect(),
    )
}

fn bcc(m: usize) -> Vec<DVec3> {
    let s = 1.0 / 64.0;
    let mut v = Vec::with_capacity(2 * m * m * m);
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                let p = DVec3::new(i as f64, j as f64, k as f64);
                v.push(p * s);
                v.push((p + 0.5) * s);
            }
        }
    }
    shuffled(v)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("delaunay3");
    g.sample_size(10);
    let sets = [
        ("uniform", uniform(100_000, 1)),
        ("grid-46^3", grid(46)),
        ("bcc-2x37^3", bcc(37)),
    ];
    for (name, pts) in &sets {
        for threads in [1usize, 2] {
            g.bench_with_input(BenchmarkId::new(*name, threads), pts, |b, pts| {
                b.iter(|| {
                    Triangulation::from_slice(pts, &BuildOptions { threads, seed: 0 }).unwrap()
                })
            });
        }
    }
    let pts = uniform(100_000, 1);
    let moved: Vec<DVec3> = pts.iter().map(|p| *p * 0.999 + 0.0005).collect();
    let mut t = Triangulation::from_slice(&pts, &BuildOptions::default()).unwrap();
    g.bench_function("rebuild-100k", |b| b.iter(|| t.rebuild(&moved).unwrap()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

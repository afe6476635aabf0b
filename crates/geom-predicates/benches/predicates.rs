#![allow(missing_docs)]
//! Criterion benchmarks of the predicate cascade: the filtered path and the exact path.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use geom_predicates::{insphere, insphere_sos, orient3d, LatticeScale};
use glam::DVec3;

fn bench(c: &mut Criterion) {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let pts: Vec<DVec3> = (0..1024).map(|_| DVec3::new(r(), r(), r())).collect();
    c.bench_function("orient3d random (filtered)", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 4) & 1019;
            orient3d(black_box(pts[i]), pts[i + 1], pts[i + 2], pts[i + 3])
        })
    });
    c.bench_function("insphere random (filtered)", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 5) & 1018;
            insphere(
                black_box(pts[i]),
                pts[i + 1],
                pts[i + 2],
                pts[i + 3],
                pts[i + 4],
            )
        })
    });
    let cube: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    c.bench_function("insphere_sos co-spherical (exact + SoS)", |b| {
        b.iter(|| {
            insphere_sos(
                black_box([cube[0], cube[1], cube[2], cube[4], cube[7]]),
                [0, 1, 2, 4, 7],
            )
        })
    });
    let ls = LatticeScale::detect(&cube).unwrap();
    c.bench_function("lattice insphere_sos co-spherical (i64 + SoS)", |b| {
        b.iter(|| {
            ls.insphere_sos(
                black_box([cube[0], cube[1], cube[2], cube[4], cube[7]]),
                [0, 1, 2, 4, 7],
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

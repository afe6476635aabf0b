//! Times one triangulation: `dtime N [threads] [x|grid|bcc] [validate] [hash]`.
//!
//! `x` = N uniform random points, `grid` = a shuffled integer grid of about N points, `bcc` = a
//! shuffled BCC lattice of about N points. `validate` runs the exhaustive check, `hash` prints a
//! hash of the sorted tetrahedra (compare runs with `SEED=...` or other thread counts). `DUMP=F`
//! writes the points as F in the CGAL peer's `.bin` format.
use delaunay3::{sort::Rng, BuildOptions, Triangulation};
use glam::DVec3;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map(|s| s.parse().unwrap()).unwrap_or(100_000);
    let threads: usize = a.get(2).map(|s| s.parse().unwrap()).unwrap_or(1);
    let kind = a.get(3).cloned().unwrap_or_default();
    let mut r = Rng::new(7);
    let mut f = || (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let pts: Vec<DVec3> = match kind.as_str() {
        "grid" => {
            let m = (n as f64).cbrt().round() as usize;
            let mut v: Vec<DVec3> = (0..m * m * m)
                .map(|i| DVec3::new((i % m) as f64, (i / m % m) as f64, (i / m / m) as f64))
                .collect();
            let mut rr = Rng::new(3);
            for i in (1..v.len()).rev() {
                let j = rr.below(i + 1);
                v.swap(i, j);
            }
            v
        }
        "bcc" => {
            let m = ((n / 2) as f64).cbrt().round() as usize;
            let mut v = Vec::new();
            for i in 0..m {
                for j in 0..m {
                    for k in 0..m {
                        v.push(DVec3::new(i as f64, j as f64, k as f64));
                        v.push(DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5));
                    }
                }
            }
            let mut rr = Rng::new(3);
            for i in (1..v.len()).rev() {
                let j = rr.below(i + 1);
                v.swap(i, j);
            }
            v
        }
        _ => (0..n).map(|_| DVec3::new(f(), f(), f())).collect(),
    };
    if let Ok(path) = std::env::var("DUMP") {
        let mut b = Vec::with_capacity(8 + pts.len() * 24);
        b.extend_from_slice(&(pts.len() as u64).to_le_bytes());
        for p in &pts {
            for x in p.to_array() {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        std::fs::write(path, b).unwrap();
    }
    let t0 = std::time::Instant::now();
    let seed: u64 = std::env::var("SEED")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(0);
    let t = Triangulation::build(pts, &BuildOptions { threads, seed }).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "n={} distinct={} tets={} finite={} time={:.3}s stats={:?}",
        t.num_points(),
        t.num_distinct(),
        t.num_tets(),
        t.num_finite_tets(),
        dt,
        t.stats()
    );
    if a.iter().any(|s| s == "hash") {
        let mut v: Vec<[u32; 4]> = t
            .finite_tets()
            .map(|mut q| {
                q.sort();
                q
            })
            .collect();
        v.sort();
        let mut h = 0xcbf29ce484222325u64;
        for q in v {
            for x in q {
                h = (h ^ x as u64).wrapping_mul(0x100000001b3);
            }
        }
        println!("hash {h:016x}");
    }
    if a.iter().any(|s| s == "validate") {
        let t1 = std::time::Instant::now();
        println!(
            "validate: {:?} ({:.2}s)",
            t.validate(),
            t1.elapsed().as_secs_f64()
        );
    }
}

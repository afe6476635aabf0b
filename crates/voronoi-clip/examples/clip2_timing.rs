//! Times `voronoi_clip::clip2::clip_voronoi_2d` on the thesis's five-branch star (section
//! 4.2.3) with uniform random sites: `cargo run --release -p voronoi-clip --example
//! clip2_timing [n ...]` (default 10000 100000). Prints the best of 5 runs per size.

use glam::DVec2;
use std::time::Instant;
use voronoi_clip::clip2::{clip_voronoi_2d, Polygon};

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![10_000, 100_000]
    } else {
        sizes
    };
    let star = match Polygon::try_star(5, 1.0, 0.382) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for n in sizes {
        let mut sites = Vec::with_capacity(n);
        while sites.len() < n {
            let p = DVec2::new(rnd() * 2.0 - 1.0, rnd() * 2.0 - 1.0);
            if star.contains(p) {
                sites.push(p);
            }
        }
        let mut best = f64::INFINITY;
        let mut area = 0.0;
        for _ in 0..5 {
            let t = Instant::now();
            let cells = match clip_voronoi_2d(&star, &sites) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{e}");
                    std::process::exit(1);
                }
            };
            best = best.min(t.elapsed().as_secs_f64());
            area = cells.iter().map(|c| c.area).sum::<f64>();
        }
        println!(
            "star, {n} sites: {:.2} ms (best of 5, {} threads), area sum rel. error {:.1e}",
            best * 1e3,
            rayon::current_num_threads(),
            (area - star.area()).abs() / star.area()
        );
    }
}

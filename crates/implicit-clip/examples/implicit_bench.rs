//! Times one clip of an implicit shape (thesis 5.2.2) for CVT1 and CVT2, and 10 Lloyd
//! iterations (site <- centroid) with CVT1, to compare with thesis Table 5.4 (CVT1, 10
//! iterations: 2365 sites 4.9 s, 14474 sites 25 s, 64588 sites 135 s, 225034 sites 342 s).
//!
//! ```text
//! cargo run --release -p implicit-clip --example implicit_bench -- 'sphere(1)' 2365 [reps] [threads]
//! ```
//!
//! Sites: `n` points sampled uniformly inside the shape (seed 1). Each clip is timed `reps`
//! times (default 5) and the median printed; the Delaunay triangulation is included.

use implicit_clip::{clip_implicit, parse, ClipOptions, Method};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: implicit_bench SPEC N [REPS] [THREADS]");
        std::process::exit(2);
    }
    let shape = match parse(&args[1]) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let parse_num = |i: usize, default: usize| -> usize {
        match args.get(i) {
            None => default,
            Some(s) => s.parse().unwrap_or_else(|_| {
                eprintln!("argument {i} ({s:?}) is not a count");
                std::process::exit(2)
            }),
        }
    };
    let n = parse_num(2, 0);
    let reps = parse_num(3, 5).max(1);
    let threads = parse_num(4, 0);
    let sites = implicit_clip::sample_inside(&shape, n, 1, n.saturating_mul(10_000));
    if sites.len() < n {
        eprintln!("only {} of {n} sites could be sampled inside", sites.len());
    }
    let exact = shape.exact_volume();
    for method in [Method::Cvt1, Method::Cvt2] {
        let opts = ClipOptions {
            method,
            threads,
            ..Default::default()
        };
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..reps {
            let t = Instant::now();
            match clip_implicit(&shape, &sites, &opts) {
                Ok(c) => last = Some(c),
                Err(e) => {
                    eprintln!("clip: {e}");
                    std::process::exit(1);
                }
            }
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let Some(c) = last else { return };
        let v = c.volume();
        println!(
            "{} {method:?} n={} clip median {:.4} s (min {:.4}, max {:.4}, {reps} runs) volume {v:.6}{} boundary cells {} evaluations {}",
            args[1],
            sites.len(),
            times[times.len() / 2],
            times[0],
            times[times.len() - 1],
            exact.map_or(String::new(), |e| format!(" (rel. error {:+.2e})", (v - e) / e)),
            c.stats.boundary_cells,
            c.stats.evaluations,
        );
    }
    // 10 Lloyd iterations with CVT1 (the thesis' Table 5.4 setting)
    let opts = ClipOptions {
        threads,
        ..Default::default()
    };
    let mut x = sites.clone();
    let t = Instant::now();
    let mut g_mean = f64::NAN;
    for _ in 0..10 {
        let c = match clip_implicit(&shape, &x, &opts) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("clip: {e}");
                std::process::exit(1);
            }
        };
        let mut sum = 0.0;
        let mut k = 0usize;
        for (s, cell) in x.iter_mut().zip(&c.cells) {
            if cell.volume > 0.0 {
                *s = cell.centroid;
                sum += cell.g;
                k += 1;
            }
        }
        g_mean = sum / k.max(1) as f64;
    }
    println!(
        "{} Cvt1 n={} 10 Lloyd iterations {:.3} s, Gmean after {g_mean:.5}",
        args[1],
        x.len(),
        t.elapsed().as_secs_f64()
    );
}

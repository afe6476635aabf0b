//! `hier square|star|MESH.obj N [random|lattice] [s] [seed]`: a hierarchical CVT; prints each
//! level (thesis Table 4.1 columns, iterations, clips, Gmean) and the total time.
use hier_cvt::{hierarchical, HierOptions, Start};

#[path = "shape/mod.rs"]
mod shape;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(2).map_or(1000, |s| s.parse().unwrap());
    let start = match a.get(3).map(String::as_str) {
        Some("lattice") => Start::Lattice,
        _ => Start::Random,
    };
    let s: u32 = a.get(4).map_or(u32::MAX, |s| s.parse().unwrap());
    let seed: u64 = a.get(5).map_or(0, |s| s.parse().unwrap());
    let d = shape::domain(&a[1]);
    let t0 = std::time::Instant::now();
    let h = hierarchical(
        d.as_ref(),
        n,
        HierOptions {
            subdivisions: s,
            start,
            seed,
            ..HierOptions::default()
        },
        |_, _| true,
    )
    .unwrap();
    for l in &h.levels {
        println!(
            "level {} target {} k {} added {} dropped {} outside {} iters {} clips {} Gmean {:.5e} {:.3}s",
            l.level,
            l.target,
            l.subdivided,
            l.added,
            l.dropped,
            l.outside,
            l.iterations,
            l.clips,
            l.criteria.map_or(f64::NAN, |c| c.g_mean),
            l.seconds
        );
    }
    let c = h.levels.last().unwrap().criteria.unwrap();
    println!(
        "{} n={} s={} start={start:?} seconds={:.3} clips={} reason={:?} grad_rel={:.3e} Gmean={:.5e} Gstd={:.3e} Grmse={:.3e} Gmax={:.4e}",
        a[1],
        h.outcome.sites.len() / d.dim().m() as usize,
        h.subdivisions,
        t0.elapsed().as_secs_f64(),
        h.clips,
        h.outcome.reason,
        h.outcome.progress.grad_rel,
        c.g_mean,
        c.g_std,
        c.g_rmse,
        c.g_max
    );
}

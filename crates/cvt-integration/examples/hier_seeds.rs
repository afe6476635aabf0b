//! `hier_seeds SHAPE N SEEDS [s] [tol] [coarse_iters] [largest|random] [lattice|random]`: the
//! hierarchical CVT over seeds, to see why our hierarchical + lattice rows of Tables 4.4-4.6 were
//! less regular than the thesis's (issue 21, item 5). For seeds `0..SEEDS` (with a lattice start
//! each a different shift of the coarse lattice, `cvt_opt::Init::Lattice`), runs the hierarchy
//! with `s` subdivisions (default 1, `ch4.ron`'s `lattice_levels`; `max` for the most) to
//! `||g||/||X|| < tol` (default the thesis's 1e-10), and prints per seed the coarse lattice
//! (sites asked / obtained, spacing), the coarse CVT's Gmean, the subdivision (midpoints, top-up
//! in boundary cells), the final Gmean, Gstd and iterations; then the plain lattice of N sites
//! optimised the same way, for the same seed; then the median, minimum and maximum.
//! `coarse_iters` caps the L-BFGS iterations of the coarse levels (0: the raw lattice is
//! subdivided). The last argument picks the top-up's cells (`hier_cvt::TopUp`, default largest).
use cvt_opt::{initial_sites, lbfgs, GradStop, Init, Stop};
use hier_cvt::{hierarchical, HierOptions, Start, TopUp};
use regularity::Criteria;

#[path = "shape/mod.rs"]
mod shape;

fn stats(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(2).map_or(1033, |s| s.parse().unwrap());
    let seeds: u64 = a.get(3).map_or(10, |s| s.parse().unwrap());
    let s: u32 = match a.get(4).map(String::as_str) {
        Some("max") => u32::MAX,
        Some(k) => k.parse().unwrap(),
        None => 1,
    };
    let start = match a.get(8).map(String::as_str) {
        Some("random") => Start::Random,
        _ => Start::Lattice,
    };
    let tol: f64 = a
        .get(5)
        .filter(|k| k.as_str() != "-")
        .map_or(cvt_opt::THESIS_TOL, |s| s.parse().unwrap());
    let stop = Stop {
        max_iters: 100_000,
        grad: GradStop::Thesis(tol),
        rel_error: None,
    };
    let top_up = match a.get(7).map(String::as_str) {
        Some("random") => TopUp::Random,
        _ => TopUp::Largest,
    };
    let coarse = match a.get(6).filter(|k| k.as_str() != "-") {
        Some(k) => Stop {
            max_iters: k.parse().unwrap(),
            ..stop
        },
        None => stop,
    };
    let d = shape::domain(&a[1]);
    let (mut hier, mut plain) = (Vec::new(), Vec::new());
    for seed in 0..seeds {
        let t0 = std::time::Instant::now();
        let h = hierarchical(
            d.as_ref(),
            n,
            HierOptions {
                subdivisions: s,
                start,
                seed,
                coarse,
                last: stop,
                top_up,
            },
            |_, _| true,
        )
        .unwrap();
        let l0 = &h.levels[0];
        let last = h.levels.last().unwrap();
        let c = last.criteria.unwrap();
        let x = initial_sites(d.as_ref(), n, Init::Lattice, seed).unwrap();
        let p = lbfgs(d.as_ref(), &x.sites, stop, |_| true).unwrap();
        let gs: Vec<f64> = p.eval.cells.iter().map(|c| c.g).collect();
        let pc = Criteria::of(&gs, d.dim()).unwrap();
        println!(
            "seed {seed}: coarse {} sites, Gmean {:.5e} ({} it.); last: k {} + top-up {} (outside {}, dropped {}), {} it., Gmean {:.5e} Gstd {:.3e} Grmse {:.3e} Gmax {:.4e}; plain lattice {} sites: Gmean {:.5e} Gstd {:.3e}; {:.2} s",
            l0.target,
            l0.criteria.map_or(f64::NAN, |c| c.g_mean),
            l0.iterations,
            last.subdivided,
            last.added,
            last.outside,
            last.dropped,
            last.iterations,
            c.g_mean,
            c.g_std,
            c.g_rmse,
            c.g_max,
            x.n_obtained,
            pc.g_mean,
            pc.g_std,
            t0.elapsed().as_secs_f64()
        );
        hier.push(c.g_mean);
        plain.push(pc.g_mean);
    }
    let (hm, hl, hh) = stats(&mut hier);
    let (pm, pl, ph) = stats(&mut plain);
    println!(
        "{} n={n} s={s} tol={tol:e} top-up {top_up:?} start {start:?}: hierarchical Gmean median {hm:.5e} min {hl:.5e} max {hh:.5e}; lattice median {pm:.5e} min {pl:.5e} max {ph:.5e}",
        a[1]
    );
}

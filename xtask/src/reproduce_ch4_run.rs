//! One seeded run of a chapter-4 method (`reproduce ch4`), apart from the chapter's page code:
//! this file is part of the run cache's code key ([`crate::run_cache`]), so any change here
//! starts an empty cache, and a change to how the page is written does not.

use std::time::Instant;

use cvt_opt::{initial_sites, lbfgs, monte_carlo, Domain, GradStop, Init, MonteCarlo, Stop};
use hier_cvt::{hierarchical, HierOptions, Start, TopUp};
use regularity::Criteria;
use serde::{Deserialize, Serialize};

use crate::harness::Result;

/// Every CVT of the chapter stops at the thesis's `||g||/||X|| < 1e-10`.
pub(crate) const STOP: Stop = Stop {
    max_iters: 100_000,
    grad: GradStop::Thesis(cvt_opt::THESIS_TOL),
    rel_error: None,
};

/// One run's result.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct RunOut {
    pub(crate) criteria: Criteria,
    pub(crate) energy: f64,
    pub(crate) rel_error: f64,
    pub(crate) clips: usize,
    /// Sites obtained (the lattice and Hammersley counts may differ from n).
    pub(crate) n: usize,
    /// The final sites, flat.
    pub(crate) sites: Vec<f64>,
    /// (iteration, Gmean, energy) of the final L-BFGS run (the last level of a hierarchy).
    pub(crate) trace: Vec<(f64, f64, f64)>,
    /// The levels of a hierarchy (empty otherwise).
    pub(crate) levels: Vec<hier_cvt::Level>,
    /// The sites of each level (their count: `levels[i].sites` is empty in a compact result).
    pub(crate) level_counts: Vec<usize>,
    pub(crate) seconds: f64,
    /// The seed of the run.
    pub(crate) seed: u64,
}

impl RunOut {
    /// This result without its sites (the final ones and each level's), as the run cache keeps
    /// it across checkouts ([`crate::run_cache`]): a few kB instead of up to megabytes. The
    /// trace is kept whole for seed 0 (Figure 4.10 draws seed 0's), else its last point (the
    /// iteration count).
    pub(crate) fn compact(&self) -> RunOut {
        let mut c = self.clone();
        c.sites = Vec::new();
        for l in &mut c.levels {
            l.sites = Vec::new();
        }
        if c.seed != 0 {
            c.trace = c.trace.last().copied().into_iter().collect();
        }
        c
    }

    /// Whether the sites are here (a whole result, not a compact one).
    pub(crate) fn has_sites(&self) -> bool {
        !self.sites.is_empty()
    }
}

/// The configuration a run depends on beyond its method, size and seed.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Params {
    /// Monte Carlo perturbations (Lu et al.'s K).
    pub perturbations: usize,
    /// Subdivisions of "hier-lattice".
    pub lattice_levels: u32,
}

/// One run of `method` with `seed`; `subdivisions` overrides the hierarchy's depth.
pub(crate) fn run_method(
    d: &dyn Domain,
    method: &str,
    n: usize,
    seed: u64,
    p: Params,
    subdivisions: Option<u32>,
) -> Result<RunOut> {
    let t0 = Instant::now();
    let init = |how: Init| -> Result<Vec<f64>> { Ok(initial_sites(d, n, how, seed)?.sites) };
    let mut trace = Vec::new();
    let mut record = |q: &cvt_opt::Progress| {
        trace.push((q.iter as f64, q.g_mean, q.energy));
        true
    };
    let m = d.dim().m() as usize;
    let mut levels = Vec::new();
    let out = match method {
        "random" => lbfgs(d, &init(Init::Random)?, STOP, &mut record)?,
        "hammersley" => lbfgs(d, &init(Init::Hammersley)?, STOP, &mut record)?,
        // the hexagonal / BCC lattice with n sites, then L-BFGS (the thesis's (f) / (i): its
        // Gmax shows optimised boundary cells, not the raw clipped lattice)
        "lattice" => lbfgs(d, &init(Init::Lattice)?, STOP, &mut record)?,
        "montecarlo" => {
            let x = init(Init::Random)?;
            let mc = monte_carlo(
                d,
                &x,
                MonteCarlo {
                    perturbations: p.perturbations,
                    seed,
                    local: STOP,
                    ..MonteCarlo::default()
                },
                |_| true,
            )?;
            let e_m = regularity::optimal_energy(d.dim(), mc.sites.len() / m, d.volume());
            let gs: Vec<f64> = mc.eval.cells.iter().map(|c| c.g).collect();
            let e = mc.eval.energy;
            return Ok(RunOut {
                criteria: Criteria::of(&gs, d.dim()).ok_or("no cell")?,
                energy: e,
                rel_error: regularity::relative_error(e, e_m),
                clips: mc.evals,
                n: mc.sites.len() / m,
                sites: mc.sites,
                trace: Vec::new(),
                levels: Vec::new(),
                level_counts: Vec::new(),
                seconds: t0.elapsed().as_secs_f64(),
                seed,
            });
        }
        "hier-random" | "hier-lattice" => {
            let (start, s) = if method == "hier-random" {
                (Start::Random, u32::MAX)
            } else {
                (Start::Lattice, p.lattice_levels)
            };
            let mut last = usize::MAX;
            let h = hierarchical(
                d,
                n,
                HierOptions {
                    subdivisions: subdivisions.unwrap_or(s),
                    start,
                    seed,
                    coarse: STOP,
                    last: STOP,
                    top_up: TopUp::Largest,
                },
                |level, q| {
                    if level != last {
                        trace.clear();
                        last = level;
                    }
                    trace.push((q.iter as f64, q.g_mean, q.energy));
                    true
                },
            )?;
            levels = h.levels;
            let mut o = h.outcome;
            o.progress.evals = h.clips;
            o
        }
        other => return Err(format!("ch4.ron: unknown method {other:?}").into()),
    };
    let gs: Vec<f64> = out.eval.cells.iter().map(|c| c.g).collect();
    Ok(RunOut {
        criteria: Criteria::of(&gs, d.dim()).ok_or("no cell")?,
        energy: out.eval.energy,
        rel_error: out.progress.rel_error,
        clips: out.progress.evals,
        n: out.sites.len() / m,
        sites: out.sites,
        trace,
        level_counts: levels.iter().map(|l| l.sites.len() / m).collect(),
        levels,
        seconds: t0.elapsed().as_secs_f64(),
        seed,
    })
}

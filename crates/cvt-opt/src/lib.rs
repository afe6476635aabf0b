//! Centroidal Voronoi tessellation by optimisation (thesis 2.4.1.2, 2.4.4, 3.4).
//!
//! - [`Domain`]: what is clipped (a triangle mesh, a polygon, an implicit shape:
//!   [`ImplicitDomain`]); the optimiser only sees cell moments.
//! - [`evaluate`]: the CVT energy `E(X) = Σ_i ∫_{Ω_i} |x - x_i|^2` (eq. 2.12, uniform density)
//!   and its gradient `dE/dx_i = 2 m_i (x_i - c_i)` (`m_i` the cell's mass, `c_i` its centroid).
//! - [`lloyd`] (each site moved to its cell's centroid) and [`lbfgs`] (Liu et al. 2009), with
//!   the stop rules of [`Stop`]: iteration count, `||g|| / ||X|| < eps` (Quinn et al. 2012;
//!   1e-10 in the thesis), and the relative error to the optimal energy `E_m` (eq. 3.5,
//!   Algorithm 1).
//! - A [`Progress`] callback per iteration (energy, `||g||`, Gmean, time).
//!
//! Sites are flat `f64` slices, `m` coordinates per site, in the domain's dimension.

mod domain;
mod implicit;
mod init;
mod lbfgs;
mod montecarlo;
mod rng;

pub use domain::{CellMoments, Density, Domain, MeshDomain, PolygonDomain};
pub use implicit::{ImplicitDomain, REFERENCE_SITES};
pub use init::{
    initial_sites, Init, InitResult, HAMMERSLEY_MARGIN, HAMMERSLEY_MAX_TRIES, HAMMERSLEY_ROTATIONS,
    LATTICE_BISECTIONS, LATTICE_OFFSETS,
};
pub use lbfgs::lbfgs;
pub use montecarlo::{
    monte_carlo, MonteCarlo, MonteCarloOutcome, MonteCarloStep, SAME_MINIMUM_REL,
};

use regularity::{optimal_energy, relative_error, CompensatedSum, Criteria};
use std::time::Instant;

/// Why an optimisation stopped early.
#[derive(Clone, Debug, PartialEq)]
pub enum CvtError {
    /// The clipper failed (its message, naming the element).
    Clip(String),
    /// The site array's length is not a multiple of the dimension, or is empty.
    BadSites {
        /// What is wrong.
        message: String,
    },
    /// A parameter is not admissible (zero sites requested, a negative or NaN amplitude, a
    /// domain without volume, ...).
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
}

impl std::fmt::Display for CvtError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CvtError::Clip(m) => write!(f, "clip: {m}"),
            CvtError::BadSites { message } => write!(f, "sites: {message}"),
            CvtError::BadParameter { name, problem } => write!(f, "{name}: {problem}"),
        }
    }
}

impl std::error::Error for CvtError {}

/// Energy, gradient and cells of one configuration.
#[derive(Clone, Debug)]
pub struct Eval {
    /// `E(X)`, eq. 2.12.
    pub energy: f64,
    /// `dE/dX`, flat like the sites: `2 m_i (x_i - c_i)`.
    pub grad: Vec<f64>,
    /// The cells, one per site.
    pub cells: Vec<CellMoments>,
}

impl Eval {
    /// `||g||`.
    pub fn grad_norm(&self) -> f64 {
        norm(&self.grad)
    }
    /// Gmean over the non-empty cells (NaN when all are empty).
    pub fn g_mean(&self, dim: regularity::Dim) -> f64 {
        let gs: Vec<f64> = self.cells.iter().map(|c| c.g).collect();
        Criteria::of(&gs, dim).map_or(f64::NAN, |c| c.g_mean)
    }
}

/// The Euclidean norm.
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The floor `sqrt(n) (V/n)^(1/m)` of `||X||` in the gradient rule (see [`Stop::grad_rel`]).
pub fn x_floor(domain: &dyn Domain, n: usize) -> f64 {
    (n as f64).sqrt() * (domain.volume() / n.max(1) as f64).powf(1.0 / domain.dim().m() as f64)
}

/// `||g|| / ||X||` of the gradient rule, `||X||` floored by [`x_floor`].
pub fn grad_rel(domain: &dyn Domain, x: &[f64], grad_norm: f64) -> f64 {
    let n = x.len() / domain.dim().m() as usize;
    grad_norm / norm(x).max(x_floor(domain, n)).max(f64::MIN_POSITIVE)
}

fn check_sites(domain: &dyn Domain, x: &[f64]) -> Result<usize, CvtError> {
    let m = domain.dim().m() as usize;
    if x.is_empty() || x.len() % m != 0 {
        return Err(CvtError::BadSites {
            message: format!(
                "{} coordinates is not a positive multiple of the dimension {m}",
                x.len()
            ),
        });
    }
    Ok(m)
}

/// `E(X)` and its gradient from the domain's cells: per cell
/// `∫ |x - x_i|^2 = ∫ |x - c_i|^2 + m_i |c_i - x_i|^2`, `dE/dx_i = 2 m_i (x_i - c_i)` (eq. 2.12;
/// the boundary terms of the moving cells cancel, Du et al. 1999).
pub fn evaluate(domain: &dyn Domain, x: &[f64]) -> Result<Eval, CvtError> {
    let m = check_sites(domain, x)?;
    let cells = domain.cells(x)?;
    let mut energy = CompensatedSum::ZERO;
    let mut grad = vec![0.0; x.len()];
    for (i, c) in cells.iter().enumerate() {
        if c.mass <= 0.0 {
            continue;
        }
        let mut d2 = 0.0;
        for k in 0..m {
            let d = x[m * i + k] - c.centroid[k];
            d2 += d * d;
            grad[m * i + k] = 2.0 * c.mass * d;
        }
        energy.add(c.polar + c.mass * d2);
    }
    Ok(Eval {
        energy: energy.value(),
        grad,
        cells,
    })
}

/// When to stop iterating; the first rule met stops.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Stop {
    /// At most this many iterations.
    pub max_iters: usize,
    /// Stop when `||g|| / ||X|| < grad_rel` (0 disables; the thesis uses 1e-10). `||X||` is
    /// taken as at least `sqrt(n) (V/n)^(1/m)` (n sites each a mean spacing from the origin):
    /// the thesis's ratio is undefined when the sites converge to the origin, e.g. one site in
    /// a ball centred there, and this floor (scaling with the shape) only acts in such cases.
    pub grad_rel: f64,
    /// Stop when `(E - E_m) / E_m <= rel_error` (Algorithm 1; `None` disables).
    pub rel_error: Option<f64>,
}

impl Default for Stop {
    fn default() -> Self {
        Stop {
            max_iters: 1000,
            grad_rel: 1e-10,
            rel_error: None,
        }
    }
}

/// Why an iteration loop ended.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// [`Stop::max_iters`] reached.
    MaxIters,
    /// `||g|| / ||X||` fell below [`Stop::grad_rel`].
    Gradient,
    /// The relative error to `E_m` reached [`Stop::rel_error`].
    RelError,
    /// The callback asked to stop.
    Callback,
    /// The line search found no decrease (converged to rounding).
    NoDecrease,
}

/// What the callback sees after each iteration.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Progress {
    /// Iterations done.
    pub iter: usize,
    /// Energy evaluations (clips) done.
    pub evals: usize,
    /// `E(X)`.
    pub energy: f64,
    /// `||g||`.
    pub grad_norm: f64,
    /// `||g|| / ||X||` (`||X||` floored, see [`Stop::grad_rel`]).
    pub grad_rel: f64,
    /// `(E - E_m) / E_m`.
    pub rel_error: f64,
    /// Gmean of the non-empty cells.
    pub g_mean: f64,
    /// Seconds since the start.
    pub seconds: f64,
}

/// The result of an optimisation.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The final sites.
    pub sites: Vec<f64>,
    /// The evaluation at the final sites.
    pub eval: Eval,
    /// The last progress report.
    pub progress: Progress,
    /// Why it stopped.
    pub reason: StopReason,
}

/// Shared bookkeeping of the iteration loops.
pub(crate) struct Tracker<'a> {
    pub(crate) domain: &'a dyn Domain,
    pub(crate) stop: Stop,
    pub(crate) e_m: f64,
    pub(crate) start: Instant,
    pub(crate) evals: usize,
}

impl<'a> Tracker<'a> {
    pub(crate) fn new(domain: &'a dyn Domain, n: usize, stop: Stop) -> Tracker<'a> {
        Tracker {
            domain,
            stop,
            e_m: optimal_energy(domain.dim(), n, domain.volume()),
            start: Instant::now(),
            evals: 0,
        }
    }

    pub(crate) fn eval(&mut self, x: &[f64]) -> Result<Eval, CvtError> {
        self.evals += 1;
        evaluate(self.domain, x)
    }

    pub(crate) fn progress(&self, iter: usize, x: &[f64], e: &Eval) -> Progress {
        let gn = e.grad_norm();
        Progress {
            iter,
            evals: self.evals,
            energy: e.energy,
            grad_norm: gn,
            grad_rel: grad_rel(self.domain, x, gn),
            rel_error: relative_error(e.energy, self.e_m),
            g_mean: e.g_mean(self.domain.dim()),
            seconds: self.start.elapsed().as_secs_f64(),
        }
    }

    /// The progress after `iter` iterations, shown to `callback`, and the stop rule it meets
    /// (the callback's `false` included), if any.
    pub(crate) fn report(
        &self,
        iter: usize,
        x: &[f64],
        e: &Eval,
        callback: &mut impl FnMut(&Progress) -> bool,
    ) -> (Progress, Option<StopReason>) {
        let p = self.progress(iter, x, e);
        let reason = if !callback(&p) {
            Some(StopReason::Callback)
        } else {
            self.done(&p)
        };
        (p, reason)
    }

    /// The stop rule met by `p`, if any.
    pub(crate) fn done(&self, p: &Progress) -> Option<StopReason> {
        if self.stop.grad_rel > 0.0 && p.grad_rel < self.stop.grad_rel {
            return Some(StopReason::Gradient);
        }
        if let Some(r) = self.stop.rel_error {
            if p.rel_error <= r {
                return Some(StopReason::RelError);
            }
        }
        if p.iter >= self.stop.max_iters {
            return Some(StopReason::MaxIters);
        }
        None
    }
}

/// Lloyd's algorithm (thesis 2.4.4): every site moves to its cell's centroid (a site with an
/// empty cell stays). The energy never increases. `callback` sees each iteration and returns
/// `false` to stop.
pub fn lloyd(
    domain: &dyn Domain,
    sites: &[f64],
    stop: Stop,
    mut callback: impl FnMut(&Progress) -> bool,
) -> Result<Outcome, CvtError> {
    let m = check_sites(domain, sites)?;
    let mut t = Tracker::new(domain, sites.len() / m, stop);
    let mut x = sites.to_vec();
    let mut e = t.eval(&x)?;
    let mut iter = 0;
    loop {
        let (p, reason) = t.report(iter, &x, &e, &mut callback);
        if let Some(reason) = reason {
            return Ok(Outcome {
                sites: x,
                eval: e,
                progress: p,
                reason,
            });
        }
        for (i, c) in e.cells.iter().enumerate() {
            if c.mass > 0.0 {
                for k in 0..m {
                    x[m * i + k] = c.centroid[k];
                }
            }
        }
        e = t.eval(&x)?;
        iter += 1;
    }
}

//! Centroidal Voronoi tessellation by optimisation (thesis 2.4.1.2, 2.4.4, 3.4).
//!
//! - [`Domain`]: what is clipped (a triangle mesh, a polygon, an implicit shape: any
//!   [`tessellation::Tessellator`], through [`Tessellated`]); the optimiser only sees cell
//!   moments and depends on no clipper.
//! - [`evaluate`]: the CVT energy `E(X) = Σ_i ∫_{Ω_i} |x - x_i|^2` (eq. 2.12, uniform density)
//!   and its gradient `dE/dx_i = 2 m_i (x_i - c_i)` (`m_i` the cell's mass, `c_i` its centroid).
//! - [`lloyd`] (each site moved to its cell's centroid) and [`lbfgs`] (Liu et al. 2009), with
//!   the stop rules of [`Stop`]: iteration count, a gradient rule ([`GradStop`]: the
//!   dimensionless `||g|| / (2 sqrt(n) (V/n)^((m+1)/m)) < eps` by default, or the thesis's
//!   `||g|| / ||X|| < 1e-10` of Quinn et al. 2012, [`Stop::THESIS`]), and the relative error to
//!   the optimal energy `E_m` (eq. 3.5, Algorithm 1).
//! - A [`Progress`] callback per iteration (energy, `||g||`, both gradient measures, Gmean,
//!   time).
//!
//! Every default stop rule is dimensionless: a CVT of a shape scaled by any factor takes the
//! same iterations to the same (scaled) sites, up to rounding. The thesis's gradient rule is
//! not (its ratio has the units of `length^m`, see [`GradStop::Thesis`]); it is kept for the
//! reproductions of the thesis's tables.
//!
//! Sites are flat `f64` slices, `m` coordinates per site, in the domain's dimension.

mod domain;
mod init;
mod lbfgs;
mod montecarlo;
mod rng;

pub use domain::{CellMoments, Density, Domain, Tessellated};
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
#[derive(Clone, Debug)]
pub enum CvtError {
    /// The tessellator failed (its typed error, naming the element; also the
    /// [`std::error::Error::source`]).
    Clip(std::sync::Arc<dyn std::error::Error + Send + Sync>),
    /// The Delaunay triangulation of the sites failed (the triangulator's typed error; also
    /// the [`std::error::Error::source`]).
    Triangulation(std::sync::Arc<dyn std::error::Error + Send + Sync>),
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
            CvtError::Triangulation(e) => write!(f, "sites: Delaunay triangulation: {e}"),
            CvtError::BadSites { message } => write!(f, "sites: {message}"),
            CvtError::BadParameter { name, problem } => write!(f, "{name}: {problem}"),
        }
    }
}

impl std::error::Error for CvtError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CvtError::Clip(e) | CvtError::Triangulation(e) => Some(&**e),
            _ => None,
        }
    }
}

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

/// The floor `sqrt(n) (V/n)^(1/m)` of `||X||` in the thesis's gradient rule (see
/// [`GradStop::Thesis`]).
pub fn x_floor(domain: &dyn Domain, n: usize) -> f64 {
    (n as f64).sqrt() * (domain.volume() / n.max(1) as f64).powf(1.0 / domain.dim().m() as f64)
}

/// `||g|| / ||X||` of the thesis's gradient rule ([`GradStop::Thesis`]), `||X||` floored by
/// [`x_floor`]. Not dimensionless: see [`GradStop::Thesis`].
pub fn grad_rel(domain: &dyn Domain, x: &[f64], grad_norm: f64) -> f64 {
    let n = x.len() / domain.dim().m() as usize;
    grad_norm / norm(x).max(x_floor(domain, n)).max(f64::MIN_POSITIVE)
}

/// The gradient norm of `n` sites each a mean spacing `h = (V/n)^(1/m)` from its centroid,
/// every cell of mass `V/n`: `2 sqrt(n) (V/n) h = 2 sqrt(n) (V/n)^((m+1)/m)`, the unit of
/// [`grad_scaled`] (it has the units of `g`, `length^(m+1)`).
pub fn grad_scale(domain: &dyn Domain, n: usize) -> f64 {
    let n = n.max(1) as f64;
    let cell = domain.volume().abs() / n;
    2.0 * n.sqrt() * cell * cell.powf(1.0 / domain.dim().m() as f64)
}

/// The dimensionless gradient `||g|| / (2 sqrt(n) (V/n)^((m+1)/m))` of the default rule
/// ([`GradStop::Scaled`]): since `g_i = 2 m_i (x_i - c_i)`, it is the root mean square of
/// `(m_i / (V/n)) |x_i - c_i| / h`, the distance of each site to its cell's centroid in units
/// of the mean spacing `h = (V/n)^(1/m)`, weighted by its cell's mass relative to the mean.
pub fn grad_scaled(domain: &dyn Domain, n: usize, grad_norm: f64) -> f64 {
    grad_norm / grad_scale(domain, n).max(f64::MIN_POSITIVE)
}

pub(crate) fn check_sites(domain: &dyn Domain, x: &[f64]) -> Result<usize, CvtError> {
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

/// The gradient rule of a [`Stop`].
///
/// # Why the default is [`GradStop::Scaled`]
///
/// The gradient `g_i = 2 m_i (x_i - c_i)` has the units of `length^(m+1)` and `||X||` those of
/// a length, so the thesis's `||g|| / ||X||` (Quinn et al. 2012) scales with `length^m`: the
/// same configuration of a shape scaled by `s` has a ratio `s^m` times larger. On the bunny of
/// `../shared/models/bunny-3k.obj` (0.15 units across) 20000 sites met `1e-10` after 4
/// iterations at Gmean 0.0829, while the same mesh scaled by 100 ran 100+ iterations to 0.0797.
/// The ratio also depends on where the origin is (`||X||` is not translation-invariant) and on
/// the site count (`||X||` grows like `sqrt(n)`, `||g||` falls like `n^(-1/m)` per site).
///
/// Two dimensionless candidates:
/// - `||g|| / ||g_0||`, relative to the initial gradient: it measures the progress of one run,
///   not the configuration, so the same sites pass or fail depending on the start (a lattice
///   or a hierarchy level starts close to a CVT and would be driven far past what a random
///   start stops at, a Monte Carlo round from a perturbed minimum stops elsewhere again);
/// - `||g||` divided by the quantity of the same units built from the problem, the gradient
///   norm of `n` sites each a mean spacing `h = (V/n)^(1/m)` from their centroids in cells of
///   mass `V/n`: `2 sqrt(n) (V/n) h` ([`grad_scale`]). The ratio ([`grad_scaled`]) is the mass-
///   weighted RMS distance of the sites to their centroids in units of `h`: a property of the
///   configuration alone, invariant under scaling, translation and rotation of the shape, and
///   comparable across site counts and dimensions.
///
/// We take the second. Its default threshold [`SCALED_TOL`] = `1e-7` (sites within about
/// `1e-7 h` of their centroids, RMS) is met where L-BFGS still makes progress above the
/// rounding of the energy, and is about as strict as the thesis's `1e-10` on its own test
/// shapes: 1000 sites in the unit cube meet `1e-10` at about `5e-7` scaled, 5000 in the
/// unit ball at about `5e-7`, 200 in the unit square at about `1e-7` (see decision 0006).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum GradStop {
    /// No gradient rule (iterations and the relative error only).
    Off,
    /// Stop when [`grad_scaled`] `< eps`: the dimensionless rule, the default (`1e-7`,
    /// [`SCALED_TOL`]).
    Scaled(f64),
    /// Stop when `||g|| / ||X|| < eps`, the thesis's rule (1e-10; Quinn et al. 2012), as
    /// [`grad_rel`] computes it. `||X||` is taken as at least `sqrt(n) (V/n)^(1/m)` (n sites
    /// each a mean spacing from the origin): the thesis's ratio is undefined when the sites
    /// converge to the origin, e.g. one site in a ball centred there, and this floor (scaling
    /// with the shape) only acts in such cases. **Not dimensionless**: the ratio scales with
    /// `length^m`, so a small shape stops too early and a large one too late (see the type's
    /// documentation); kept to reproduce the thesis (`cargo xtask reproduce`).
    Thesis(f64),
}

/// The default threshold of [`GradStop::Scaled`].
pub const SCALED_TOL: f64 = 1e-7;

/// The threshold of the thesis's [`GradStop::Thesis`] rule.
pub const THESIS_TOL: f64 = 1e-10;

impl GradStop {
    /// Is the rule met by `p`?
    pub fn met(self, p: &Progress) -> bool {
        match self {
            GradStop::Off => false,
            GradStop::Scaled(eps) => p.grad_scaled < eps,
            GradStop::Thesis(eps) => p.grad_rel < eps,
        }
    }
}

/// When to stop iterating; the first rule met stops.
///
/// The default ([`Stop::default`]) is dimensionless: at most 1000 iterations and
/// [`GradStop::Scaled`]`(1e-7)`. [`Stop::THESIS`] is the thesis's rule.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Stop {
    /// At most this many iterations.
    pub max_iters: usize,
    /// The gradient rule.
    pub grad: GradStop,
    /// Stop when `(E - E_m) / E_m <= rel_error` (Algorithm 1; `None` disables).
    pub rel_error: Option<f64>,
}

impl Stop {
    /// The thesis's rule: at most 1000 iterations, `||g|| / ||X|| < 1e-10`
    /// ([`GradStop::Thesis`]); what `cargo xtask reproduce` uses.
    pub const THESIS: Stop = Stop {
        max_iters: 1000,
        grad: GradStop::Thesis(THESIS_TOL),
        rel_error: None,
    };

    /// Exactly `max_iters` iterations: no gradient or energy rule (a fixed number of Lloyd
    /// steps, as the thesis's tables time them).
    pub const fn iterations(max_iters: usize) -> Stop {
        Stop {
            max_iters,
            grad: GradStop::Off,
            rel_error: None,
        }
    }
}

impl Default for Stop {
    fn default() -> Self {
        Stop {
            max_iters: 1000,
            grad: GradStop::Scaled(SCALED_TOL),
            rel_error: None,
        }
    }
}

/// Why an iteration loop ended.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// [`Stop::max_iters`] reached.
    MaxIters,
    /// The gradient rule ([`Stop::grad`]) was met.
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
    /// `||g|| / ||X||` of the thesis's rule (`||X||` floored, see [`GradStop::Thesis`]).
    pub grad_rel: f64,
    /// The dimensionless gradient of the default rule ([`grad_scaled`]).
    pub grad_scaled: f64,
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

/// Why and where an iteration loop stopped: the last progress report and the rule it met.
pub(crate) struct Stopped {
    pub(crate) progress: Progress,
    pub(crate) reason: StopReason,
}

impl Stopped {
    /// The outcome at the final sites `x` and their evaluation `e`.
    pub(crate) fn outcome(self, x: Vec<f64>, e: Eval) -> Outcome {
        Outcome {
            sites: x,
            eval: e,
            progress: self.progress,
            reason: self.reason,
        }
    }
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
            grad_scaled: grad_scaled(self.domain, x.len() / self.domain.dim().m() as usize, gn),
            rel_error: relative_error(e.energy, self.e_m),
            g_mean: e.g_mean(self.domain.dim()),
            seconds: self.start.elapsed().as_secs_f64(),
        }
    }

    /// The progress after `iter` iterations, shown to `callback`; `Some` with the stop rule it
    /// meets (the callback's `false` included), if any.
    pub(crate) fn report(
        &self,
        iter: usize,
        x: &[f64],
        e: &Eval,
        callback: &mut impl FnMut(&Progress) -> bool,
    ) -> Option<Stopped> {
        let progress = self.progress(iter, x, e);
        let reason = if !callback(&progress) {
            Some(StopReason::Callback)
        } else {
            self.done(&progress)
        };
        reason.map(|reason| Stopped { progress, reason })
    }

    /// The stop rule met by `p`, if any.
    pub(crate) fn done(&self, p: &Progress) -> Option<StopReason> {
        if self.stop.grad.met(p) {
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
        if let Some(stopped) = t.report(iter, &x, &e, &mut callback) {
            return Ok(stopped.outcome(x, e));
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

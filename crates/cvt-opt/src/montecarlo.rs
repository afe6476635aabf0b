//! The global Monte-Carlo minimisation of Lu et al. 2012 (thesis 2.4.4: "the site positions
//! are perturbed once a local minimum of the energy function is reached and the algorithm is
//! then launched again"; compared in 4.2.3 with "200 updates", timed in 4.2.4).
//!
//! [`monte_carlo`]: a local minimisation by [`lbfgs`] to [`MonteCarlo::local`], then
//! [`MonteCarlo::perturbations`] rounds of: perturb every site of the best configuration,
//! minimise again, keep the new local minimum when its energy is lower, else revert
//! (Monte-Carlo with minimisation at zero temperature). The energy of the kept configuration
//! never increases.

use crate::rng::SplitMix;
use crate::{lbfgs, CvtError, Domain, Eval, Progress, Stop};

/// Draws of a displacement for one site before the site is left unperturbed in that round.
const MAX_DRAWS: usize = 64;

/// A round's minimum is kept only when its energy is below the kept one by more than this
/// relative amount: a lower energy within `1e-12` is the same local minimum reached again
/// (rounding and the local stop rule's tolerance), not an improvement.
pub const SAME_MINIMUM_REL: f64 = 1e-12;

/// Parameters of [`monte_carlo`].
///
/// Defaults: `K = 200` perturbations (thesis 4.2.3, 4.2.4: "the parameter values advised in
/// [Lu et al., 2012]. In particular, 200 updates"), amplitude `0.5` of the mean spacing, seed
/// 0, the local stop rule [`Stop::default`] (the dimensionless gradient rule; the thesis's
/// `||g|| / ||X|| < 1e-10` of 4.2.4 is [`Stop::THESIS`], which `cargo xtask reproduce ch4`
/// passes).
///
/// The paper's advised amplitude could not be checked here (its text was not available), so
/// `0.5` is our choice, measured on the unit square with 50 random sites and `K = 20` (four
/// starts): amplitude `0.1` lowered the energy in none of the four runs (L-BFGS falls back
/// into the same minimum), `0.25` in two, `0.5` in all four (and in 12 of 12 starts, by
/// `3e-4` to `1.1e-2` relative), `1.0` in all four but by less on average (the perturbed
/// configuration is nearly a random restart). Half the spacing keeps most of the structure
/// and still leaves the basin.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// `K`, the number of perturb-and-minimise rounds.
    pub perturbations: usize,
    /// The perturbation radius relative to the mean spacing `(V / n)^(1/m)`: each site moves
    /// by a displacement uniform in the ball of radius `amplitude * (V / n)^(1/m)`. Finite
    /// and positive.
    pub amplitude: f64,
    /// Seed of the perturbations (round `k` draws from its own stream of the seed).
    pub seed: u64,
    /// The stop rule of every local minimisation.
    pub local: Stop,
}

impl Default for MonteCarlo {
    fn default() -> Self {
        MonteCarlo {
            perturbations: 200,
            amplitude: 0.5,
            seed: 0,
            local: Stop::default(),
        }
    }
}

/// What the callback of [`monte_carlo`] sees after each round.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct MonteCarloStep {
    /// Rounds done (1 after the first perturbation).
    pub round: usize,
    /// The energy of this round's local minimum.
    pub trial_energy: f64,
    /// The lowest energy so far (the kept configuration's).
    pub best_energy: f64,
    /// Whether this round's minimum was kept.
    pub accepted: bool,
    /// Rounds kept so far.
    pub accepted_total: usize,
    /// The last progress report of this round's local minimisation.
    pub local: Progress,
    /// Energy evaluations (clips) so far, all minimisations together.
    pub evals: usize,
}

/// The result of [`monte_carlo`].
#[derive(Clone, Debug)]
pub struct MonteCarloOutcome {
    /// The sites of the lowest energy found.
    pub sites: Vec<f64>,
    /// The evaluation at [`sites`](Self::sites).
    pub eval: Eval,
    /// The energy after the first local minimisation (before any perturbation).
    pub first_energy: f64,
    /// The energy of each round's local minimum, in order.
    pub trial_energies: Vec<f64>,
    /// The lowest energy after each round (non-increasing, starting below or at
    /// [`first_energy`](Self::first_energy)).
    pub best_energies: Vec<f64>,
    /// Rounds whose minimum was kept.
    pub accepted: usize,
    /// Rounds done (less than [`MonteCarlo::perturbations`] when the callback stopped).
    pub rounds: usize,
    /// Energy evaluations (clips), all minimisations together.
    pub evals: usize,
    /// Sites left unperturbed in some round because all 64 displacements drawn left the shape.
    pub unperturbed: usize,
}

/// The global Monte-Carlo minimisation of Lu et al. 2012 (thesis 2.4.4, 4.2.3): see the module
/// documentation. `callback` sees each round and returns `false` to stop.
///
/// Perturbation: site `i` moves to `x_i + r d`, `d` uniform in the unit ball, `r = amplitude *
/// (V / n)^(1/m)`; a displacement that takes the site out of the shape ([`Domain::contains`])
/// is drawn again (the perturbed site stays uniform on the part of the ball inside the shape),
/// and a site whose `64` draws all leave is not moved that round (counted in
/// [`MonteCarloOutcome::unperturbed`]; sites that L-BFGS left outside can be among them).
/// Acceptance: a lower energy by more than [`SAME_MINIMUM_REL`] (relative). Deterministic for
/// a seed.
///
/// Errors: those of [`lbfgs`] (bad sites, clipping), and [`CvtError::BadParameter`] for an
/// amplitude that is not finite and positive.
pub fn monte_carlo(
    domain: &dyn Domain,
    sites: &[f64],
    opts: MonteCarlo,
    mut callback: impl FnMut(&MonteCarloStep) -> bool,
) -> Result<MonteCarloOutcome, CvtError> {
    if !(opts.amplitude.is_finite() && opts.amplitude > 0.0) {
        return Err(CvtError::BadParameter {
            name: "amplitude",
            problem: format!("{} is not finite and positive", opts.amplitude),
        });
    }
    let first = lbfgs(domain, sites, opts.local, |_| true)?;
    let m = domain.dim().m() as usize;
    let n = sites.len() / m;
    let radius = opts.amplitude * (domain.volume().abs() / n as f64).powf(1.0 / m as f64);
    let first_energy = first.eval.energy;
    let mut evals = first.progress.evals;
    let mut best_x = first.sites;
    let mut best_e = first.eval;
    let mut trial_energies = Vec::with_capacity(opts.perturbations);
    let mut best_energies = Vec::with_capacity(opts.perturbations);
    let mut accepted = 0;
    let mut unperturbed = 0;
    let mut rounds = 0;
    let mut p = vec![0.0; m];
    for round in 0..opts.perturbations {
        let mut rng = SplitMix::new(opts.seed, round as u64);
        let mut x = best_x.clone();
        for site in x.chunks_exact_mut(m) {
            let mut moved = false;
            for _ in 0..MAX_DRAWS {
                let d = rng.in_ball(m);
                for k in 0..m {
                    p[k] = site[k] + radius * d[k];
                }
                if domain.contains(&p) {
                    site.copy_from_slice(&p);
                    moved = true;
                    break;
                }
            }
            if !moved {
                unperturbed += 1;
            }
        }
        let out = lbfgs(domain, &x, opts.local, |_| true)?;
        evals += out.progress.evals;
        rounds = round + 1;
        let trial = out.eval.energy;
        let keep = trial < best_e.energy * (1.0 - SAME_MINIMUM_REL);
        if keep {
            accepted += 1;
            best_x = out.sites;
            best_e = out.eval;
        }
        trial_energies.push(trial);
        best_energies.push(best_e.energy);
        let step = MonteCarloStep {
            round: rounds,
            trial_energy: trial,
            best_energy: best_e.energy,
            accepted: keep,
            accepted_total: accepted,
            local: out.progress,
            evals,
        };
        if !callback(&step) {
            break;
        }
    }
    Ok(MonteCarloOutcome {
        sites: best_x,
        eval: best_e,
        first_energy,
        trial_energies,
        best_energies,
        accepted,
        rounds,
        evals,
        unperturbed,
    })
}

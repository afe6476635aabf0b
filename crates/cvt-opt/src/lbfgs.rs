//! L-BFGS for the CVT energy (Liu et al. 2009, thesis 2.4.4): two-loop recursion over the last
//! [`MEMORY`] steps, Armijo backtracking with quadratic interpolation, and Hager and Zhang's
//! approximate Wolfe test once the energy's decrease falls below its rounding (near the
//! thesis's `||g|| / ||X|| < 1e-10` with few sites, where Armijo alone stalls).
//!
//! The first direction (and any restart) is the Lloyd step scaled to the whole gradient:
//! `-g / (2 V/n)`, since `dE/dx_i = 2 m_i (x_i - c_i)` and `m_i ≈ V/n`, so a unit step moves each
//! site about to its centroid. Later steps use the usual `H0 = (s·y / y·y) I`.
//!
//! Sites leaving the shape during a line search: the energy stays defined (a site outside
//! keeps its clipped cell, possibly empty, with zero gradient) and continuous in the sites,
//! so a trial step that moves a site out is kept only when it lowers the energy by the Armijo
//! amount, like any other step.

use crate::{check_sites, norm, CvtError, Domain, Outcome, Stop, StopReason, Stopped, Tracker};

/// Pairs `(s, y)` kept.
pub const MEMORY: usize = 7;
/// Armijo constant.
const C1: f64 = 1e-4;
/// Relative rounding of the energy (a sum of many cell terms), below which its changes are
/// not decisions.
const ROUNDING: f64 = 1e-13;
/// Backtracking steps before giving up (the step is then below `2^-30` of the first).
const MAX_BACKTRACK: usize = 30;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Minimises `E(X)` from `sites` by L-BFGS; `callback` sees each iteration and returns `false`
/// to stop.
pub fn lbfgs(
    domain: &dyn Domain,
    sites: &[f64],
    stop: Stop,
    mut callback: impl FnMut(&crate::Progress) -> bool,
) -> Result<Outcome, CvtError> {
    let m = check_sites(domain, sites)?;
    let n = sites.len() / m;
    let mut t = Tracker::new(domain, n, stop);
    let gamma0 = 1.0 / (2.0 * domain.volume() / n as f64);
    let mut x = sites.to_vec();
    let mut e = t.eval(&x)?;
    let mut hist: std::collections::VecDeque<(Vec<f64>, Vec<f64>, f64)> =
        std::collections::VecDeque::with_capacity(MEMORY);
    let mut iter = 0;
    loop {
        if let Some(stopped) = t.report(iter, &x, &e, &mut callback) {
            return Ok(stopped.outcome(x, e));
        }
        // two-loop recursion: d = -H g
        let g = &e.grad;
        let mut q = g.clone();
        let mut alpha = Vec::with_capacity(hist.len());
        for (s, y, rho) in hist.iter().rev() {
            let a = rho * dot(s, &q);
            q.iter_mut().zip(y).for_each(|(qi, yi)| *qi -= a * yi);
            alpha.push(a);
        }
        let h0 = match hist.back() {
            Some((s, y, _)) => dot(s, y) / dot(y, y),
            None => gamma0,
        };
        q.iter_mut().for_each(|v| *v *= h0);
        for ((s, y, rho), a) in hist.iter().zip(alpha.iter().rev()) {
            let b = rho * dot(y, &q);
            q.iter_mut().zip(s).for_each(|(qi, si)| *qi += (a - b) * si);
        }
        let mut d: Vec<f64> = q.iter().map(|v| -v).collect();
        let mut slope = dot(g, &d);
        if slope.is_nan() || slope >= 0.0 {
            // not a descent direction: restart from the scaled gradient
            hist.clear();
            d = g.iter().map(|v| -gamma0 * v).collect();
            slope = dot(g, &d);
        }
        // Armijo backtracking with quadratic interpolation
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_BACKTRACK {
            let xt: Vec<f64> = x.iter().zip(&d).map(|(xi, di)| xi + step * di).collect();
            let et = t.eval(&xt)?;
            // Armijo; or, once the decrease is below the rounding of E, the approximate Wolfe
            // condition of Hager and Zhang (2005): no increase beyond rounding and the slope
            // along d shrunk to at most 0.9 of the initial one, so that the last digits of E
            // do not stall the convergence of the gradient
            let armijo = et.energy <= e.energy + C1 * step * slope;
            let noise = ROUNDING * e.energy.abs().max(et.energy.abs());
            let approx_wolfe =
                et.energy <= e.energy + noise && dot(&et.grad, &d).abs() <= -0.9 * slope;
            if armijo || approx_wolfe {
                accepted = Some((xt, et));
                break;
            }
            // minimiser of the quadratic through f(0), f'(0), f(step), kept in [0.1, 0.5] step
            let q = -slope * step * step / (2.0 * (et.energy - e.energy - slope * step));
            step = if q.is_finite() {
                q.clamp(0.1 * step, 0.5 * step)
            } else {
                0.5 * step
            };
        }
        let Some((xn, en)) = accepted else {
            let stopped = Stopped {
                progress: t.progress(iter, &x, &e),
                reason: StopReason::NoDecrease,
            };
            return Ok(stopped.outcome(x, e));
        };
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = en.grad.iter().zip(&e.grad).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        // keep the pair only with positive curvature (the inverse Hessian stays positive)
        if sy > 1e-16 * norm(&s) * norm(&y) {
            if hist.len() == MEMORY {
                hist.pop_front();
            }
            hist.push_back((s, y, 1.0 / sy));
        }
        x = xn;
        e = en;
        iter += 1;
    }
}

//! `cvt`: a CVT of a shape (thesis chapters 2-4), the callback seeing every iteration.

use std::time::Instant;

use cvt_opt::{Domain, GradStop, Init, Outcome, Progress, Stop, StopReason, Tessellated};
use hier_cvt::{HierOptions, Start, TopUp};
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use voronoi_clip::{MeshDomain, PolygonDomain};

use crate::arrays::array2;
use crate::shape::{Kind, Shape};
use crate::tess::{clip_shape, implicit_options, Tessellation};
use crate::{runtime_error, value_error};

/// What `cvt` was asked for.
struct Job {
    n: usize,
    init: Init,
    method: &'static str,
    hierarchical: bool,
    stop: Stop,
    seed: u64,
}

/// The optimisation's result before the final clip.
struct Done {
    outcome: Outcome,
    levels: usize,
}

/// The callback's verdict on one iteration: go on, stop, or stop because it raised.
struct Watcher {
    callback: Option<Py<PyAny>>,
    error: Option<PyErr>,
}

impl Watcher {
    /// Calls the callback (with the GIL) with the iteration's numbers; `false` stops the run:
    /// the callback returned `False`, or raised (the exception is re-raised by `cvt`).
    fn see(&mut self, level: Option<usize>, p: &Progress) -> bool {
        let Some(cb) = &self.callback else {
            return true;
        };
        Python::attach(|py| {
            let info = PyDict::new(py);
            let set = || -> PyResult<()> {
                info.set_item("iteration", p.iter)?;
                info.set_item("evaluations", p.evals)?;
                info.set_item("energy", p.energy)?;
                info.set_item("g_mean", p.g_mean)?;
                info.set_item("grad_scaled", p.grad_scaled)?;
                info.set_item("rel_error", p.rel_error)?;
                info.set_item("seconds", p.seconds)?;
                info.set_item("level", level)?;
                Ok(())
            };
            let verdict = set().and_then(|_| cb.call1(py, (info,)));
            match verdict {
                Ok(v) => !matches!(v.extract::<bool>(py), Ok(false)),
                Err(e) => {
                    self.error = Some(e);
                    false
                }
            }
        })
    }
}

/// The optimiser of `job` in `d` from its initial sites.
fn optimise(d: &dyn Domain, job: &Job, w: &mut Watcher) -> Result<Done, String> {
    if job.hierarchical {
        let start = match job.init {
            Init::Lattice => Start::Lattice,
            _ => Start::Random,
        };
        let opts = HierOptions {
            start,
            seed: job.seed,
            coarse: job.stop,
            last: job.stop,
            top_up: TopUp::Largest,
            ..HierOptions::default()
        };
        let h = hier_cvt::hierarchical(d, job.n, opts, |level, p| w.see(Some(level), p))
            .map_err(|e| e.to_string())?;
        return Ok(Done {
            levels: h.levels.len(),
            outcome: h.outcome,
        });
    }
    let x = cvt_opt::initial_sites(d, job.n, job.init, job.seed).map_err(|e| e.to_string())?;
    let outcome = match job.method {
        "lloyd" => cvt_opt::lloyd(d, &x.sites, job.stop, |p| w.see(None, p)),
        _ => cvt_opt::lbfgs(d, &x.sites, job.stop, |p| w.see(None, p)),
    }
    .map_err(|e| e.to_string())?;
    Ok(Done { outcome, levels: 1 })
}

/// The optimisation in the tessellator of `shape`.
fn optimise_in(shape: &Shape, job: &Job, w: &mut Watcher, threads: usize) -> Result<Done, String> {
    let named = |e: String| format!("{}: {e}", shape.name);
    match &shape.kind {
        Kind::Mesh { mesh, .. } => {
            let d = Tessellated::new(MeshDomain::new(mesh.clone(), threads));
            optimise(&d, job, w).map_err(named)
        }
        Kind::Polygon(p) => {
            let d = Tessellated::new(PolygonDomain::new(p.clone()));
            optimise(&d, job, w).map_err(named)
        }
        Kind::Implicit { f, analytic } => {
            let opts = implicit_options(f.as_ref(), false);
            let domain =
                implicit_clip::ImplicitDomain::new(f.clone(), opts, analytic.exact_volume())
                    .map_err(|e| named(e.to_string()))?;
            optimise(&Tessellated::new(domain), job, w).map_err(named)
        }
    }
}

/// The name of a stop reason.
fn reason(r: StopReason) -> &'static str {
    match r {
        StopReason::Gradient => "gradient",
        StopReason::MaxIters => "max_iters",
        StopReason::RelError => "rel_error",
        StopReason::NoDecrease => "no_decrease",
        StopReason::Callback => "callback",
    }
}

/// Parses `init` and `method`.
fn parse_job(init: &str, method: &str) -> PyResult<(Init, &'static str)> {
    let init = match init {
        "random" => Init::Random,
        "hammersley" => Init::Hammersley,
        "lattice" => Init::Lattice,
        o => {
            return Err(value_error(format!(
                "init {o:?}: expected \"random\", \"hammersley\" or \"lattice\""
            )))
        }
    };
    let method = match method {
        "lloyd" => "lloyd",
        "lbfgs" => "lbfgs",
        o => {
            return Err(value_error(format!(
                "method {o:?}: expected \"lbfgs\" or \"lloyd\""
            )))
        }
    };
    Ok((init, method))
}

/// A CVT of `n` sites in `shape`: the initial sites (`init`: random, Hammersley or lattice,
/// reproducible for `seed`), then `method` (`"lbfgs"` or `"lloyd"`) until the dimensionless
/// gradient falls below `tol` or `iters` iterations; `hierarchical` runs the thesis's
/// hierarchical CVT instead (chapter 4; `init` random or lattice). `callback(info)` sees every
/// iteration (`info`: iteration, evaluations, energy, g_mean, grad_scaled, rel_error, seconds,
/// level) and stops the run by returning `False` (an exception it raises stops the run and is
/// re-raised). Returns `(sites, tessellation, info)`; the tessellation keeps the cells'
/// closed boundaries when `cells`. `threads`: the computation's own pool of that many threads
/// (0: every core).
#[pyfunction]
#[pyo3(signature = (shape, n, init = "random", method = "lbfgs", hierarchical = false,
                    iters = 1000, tol = cvt_opt::SCALED_TOL, seed = 0, callback = None,
                    cells = false, threads = 0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn cvt<'py>(
    py: Python<'py>,
    shape: &Shape,
    n: usize,
    init: &str,
    method: &str,
    hierarchical: bool,
    iters: usize,
    tol: f64,
    seed: u64,
    callback: Option<Py<PyAny>>,
    cells: bool,
    threads: usize,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Tessellation, Bound<'py, PyDict>)> {
    let (init, method) = parse_job(init, method)?;
    if n == 0 {
        return Err(value_error("n: at least one site"));
    }
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(value_error(format!("tol {tol}: must be finite and >= 0")));
    }
    let job = Job {
        n,
        init,
        method,
        hierarchical,
        stop: Stop {
            max_iters: iters,
            grad: if tol == 0.0 {
                GradStop::Off
            } else {
                GradStop::Scaled(tol)
            },
            rel_error: None,
        },
        seed,
    };
    let mut w = Watcher {
        callback,
        error: None,
    };
    let t0 = Instant::now();
    let result = py.detach(|| {
        crate::in_pool(threads, || {
            let done = optimise_in(shape, &job, &mut w, threads)?;
            let tess = clip_shape(shape, &done.outcome.sites, cells)?;
            Ok::<_, String>((done, tess))
        })
        .and_then(|r| r)
    });
    if let Some(e) = w.error.take() {
        return Err(e);
    }
    let (done, tess) = result.map_err(value_error)?;
    let o = &done.outcome;
    let info = PyDict::new(py);
    info.set_item("iterations", o.progress.iter)?;
    info.set_item("evaluations", o.progress.evals)?;
    info.set_item("energy", o.eval.energy)?;
    info.set_item("g_mean", o.progress.g_mean)?;
    info.set_item("rel_error", o.progress.rel_error)?;
    info.set_item("reason", reason(o.reason))?;
    info.set_item("levels", done.levels)?;
    info.set_item("seconds", t0.elapsed().as_secs_f64())?;
    // a site the optimiser moved where its cell is empty still counts in `n` (its energy term
    // is 0): said, not hidden
    let empty = tess
        .moments
        .iter()
        .filter(|c| c.mass.is_nan() || c.mass <= 0.0)
        .count();
    info.set_item("empty_cells", empty)?;
    let m = shape.m();
    if tess.cells.len() * m != o.sites.len() {
        return Err(runtime_error("the final clip lost cells"));
    }
    let sites = array2(py, done.outcome.sites, m);
    Ok((
        sites.clone(),
        Tessellation {
            inner: tess,
            sites: sites.unbind(),
            m,
        },
        info,
    ))
}

//! Our L-BFGS (`cvt_opt::lbfgs`) against `liblbfgs` (a Rust port of libLBFGS, the library the
//! thesis used, with its default More–Thuente line search) on the same CVT problem, from the
//! same random sites, to the same stop rule `||g|| / ||X|| < 1e-10`:
//! `lbfgs_compare square|star|MESH.obj N [seed]`. Prints iterations, energy evaluations (clips),
//! seconds, final energy and Gmean of each (decision 0006).
use cvt_opt::{evaluate, lbfgs, Domain, Stop};

mod shape;

fn g_mean(d: &dyn Domain, x: &[f64]) -> f64 {
    evaluate(d, x).unwrap().g_mean(d.dim())
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(2).map_or(1000, |s| s.parse().unwrap());
    let seed: u64 = a.get(3).map_or(0, |s| s.parse().unwrap());
    let d = shape::domain(&a[1]);
    let x0 = d.sample(n, seed);

    let t0 = std::time::Instant::now();
    let ours = lbfgs(d.as_ref(), &x0, Stop::THESIS, |_| true).unwrap();
    println!(
        "ours     iters={} clips={} seconds={:.3} energy={:.12e} grad_rel={:.2e} g_mean={:.5e} stop={:?}",
        ours.progress.iter,
        ours.progress.evals,
        t0.elapsed().as_secs_f64(),
        ours.eval.energy,
        ours.progress.grad_rel,
        ours.eval.g_mean(d.dim()),
        ours.reason
    );

    let mut x = x0.clone();
    let mut evals = 0usize;
    let t0 = std::time::Instant::now();
    let report = liblbfgs::lbfgs()
        .with_epsilon(1e-10)
        .with_max_iterations(100_000)
        .minimize(
            &mut x,
            |x: &[f64], gx: &mut [f64]| {
                evals += 1;
                let e = evaluate(d.as_ref(), x).map_err(|e| anyhow_like(e.to_string()))?;
                gx.copy_from_slice(&e.grad);
                Ok(e.energy)
            },
            |_| false,
        );
    let secs = t0.elapsed().as_secs_f64();
    match report {
        Ok(r) => {
            let e = evaluate(d.as_ref(), &x).unwrap();
            let gr = e.grad_norm() / cvt_opt::norm(&x);
            println!(
                "liblbfgs iters=? clips={evals} seconds={secs:.3} energy={:.12e} grad_rel={gr:.2e} g_mean={:.5e} fx={:.12e}",
                e.energy,
                g_mean(d.as_ref(), &x),
                r.fx
            );
        }
        Err(e) => {
            let ee = evaluate(d.as_ref(), &x).unwrap();
            println!(
                "liblbfgs stopped with an error after clips={evals} seconds={secs:.3}: {e}; energy={:.12e} grad_rel={:.2e} g_mean={:.5e}",
                ee.energy,
                ee.grad_norm() / cvt_opt::norm(&x),
                ee.g_mean(d.dim())
            );
        }
    }
}

/// liblbfgs's closures return `anyhow::Result`; build its error from a message without naming
/// the crate (it is liblbfgs's dependency, re-exported through `?`).
fn anyhow_like(msg: String) -> impl std::error::Error + Send + Sync + 'static {
    std::io::Error::other(msg)
}

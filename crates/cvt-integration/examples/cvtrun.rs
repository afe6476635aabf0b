//! Runs random initialisation + L-BFGS to a gradient rule (or `max_iters`):
//! `cvtrun square|star|MESH.obj N [max_iters] [seed] [scaled|thesis|scaled=EPS|thesis=EPS]
//! [SCALE]`; the default rule is the dimensionless `scaled` (1e-7), `thesis` is
//! `||g||/||X|| < 1e-10`; `SCALE` multiplies the shape's coordinates (and so the initial
//! sites). Prints iterations, clips, time, both gradient measures, Gmean.
use cvt_opt::{lbfgs, Domain, GradStop, Stop, Tessellated};
use voronoi_clip::clip2::Polygon;
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{MeshDomain, PolygonDomain};

/// The gradient rule of its command-line word.
fn rule(word: &str) -> GradStop {
    let (name, eps) = word.split_once('=').unwrap_or((word, ""));
    let eps = |default: f64| eps.parse().unwrap_or(default);
    match name {
        "thesis" => GradStop::Thesis(eps(cvt_opt::THESIS_TOL)),
        "off" => GradStop::Off,
        _ => GradStop::Scaled(eps(cvt_opt::SCALED_TOL)),
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(2).map_or(1000, |s| s.parse().unwrap());
    let max_iters: usize = a.get(3).map_or(100_000, |s| s.parse().unwrap());
    let seed: u64 = a.get(4).map_or(0, |s| s.parse().unwrap());
    let grad = rule(a.get(5).map_or("scaled", |s| s.as_str()));
    let scale: f64 = a.get(6).map_or(1.0, |s| s.parse().unwrap());
    let d: Box<dyn Domain> = match a[1].as_str() {
        "square" => Box::new(Tessellated::new(PolygonDomain::new(
            Polygon::try_square(scale).unwrap(),
        ))),
        "star" => Box::new(Tessellated::new(PolygonDomain::new(
            Polygon::try_star(5, scale, 0.4 * scale).unwrap(),
        ))),
        path => {
            let m = voronoi_clip::mesh::load_validated(std::path::Path::new(path))
                .unwrap()
                .0;
            let v = m.vertices.iter().map(|p| *p * scale).collect();
            Box::new(Tessellated::new(MeshDomain::new(
                TriMesh::new(v, m.triangles).unwrap(),
                0,
            )))
        }
    };
    let x = d.sample(n, seed);
    let t0 = std::time::Instant::now();
    let stop = Stop {
        max_iters,
        grad,
        rel_error: None,
    };
    let out = lbfgs(d.as_ref(), &x, stop, |_| true).unwrap();
    let gs: Vec<f64> = out.eval.cells.iter().map(|c| c.g).collect();
    let c = regularity::Criteria::of(&gs, d.dim()).unwrap();
    println!(
        "{} n={n} scale={scale} rule={grad:?} reason={:?} iters={} clips={} seconds={:.3} grad_rel={:.2e} grad_scaled={:.2e} rel_error={:.4e} g_mean={:.4e} g_std={:.3e} g_rmse={:.3e}",
        a[1],
        out.reason,
        out.progress.iter,
        out.progress.evals,
        t0.elapsed().as_secs_f64(),
        out.progress.grad_rel,
        out.progress.grad_scaled,
        out.progress.rel_error,
        c.g_mean,
        c.g_std,
        c.g_rmse
    );
}

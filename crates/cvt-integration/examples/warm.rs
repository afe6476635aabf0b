//! The warm-started tessellation against clips from scratch (issue 20, decision 0019):
//! `warm MESH N [iterations] [runs]` runs L-BFGS from the same random sites with a warm and a
//! cold [`MeshDomain`], alternately, and prints each run's seconds, how many clips kept the
//! triangulation, the clip phases, and whether the two trajectories are bitwise equal.
use cvt_opt::{lbfgs, Domain, GradStop, Stop, Tessellated};
use voronoi_clip::mesh::load_validated;
use voronoi_clip::MeshDomain;

fn run(d: &Tessellated<MeshDomain>, x0: &[f64], iters: usize) -> (f64, Vec<u64>) {
    let mut trace = vec![];
    let t0 = std::time::Instant::now();
    let stop = Stop {
        max_iters: iters,
        grad: GradStop::Off,
        rel_error: None,
    };
    lbfgs(d, x0, stop, |p| {
        trace.push(p.energy.to_bits());
        true
    })
    .unwrap();
    (t0.elapsed().as_secs_f64(), trace)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let path = std::path::Path::new(&a[1]);
    let n: usize = a.get(2).map_or(5000, |s| s.parse().unwrap());
    let iters: usize = a.get(3).map_or(300, |s| s.parse().unwrap());
    let runs: usize = a.get(4).map_or(1, |s| s.parse().unwrap());
    let mesh = load_validated(path).unwrap().0;
    for r in 0..runs {
        let warm = Tessellated::new(MeshDomain::new(mesh.clone(), 0));
        let cold = Tessellated::new(MeshDomain::new(mesh.clone(), 0).cold());
        let x0 = warm.sample(n, 7);
        let (tw, ew) = run(&warm, &x0, iters);
        if a.get(5).is_some_and(|s| s == "warm") {
            println!(
                "warm {tw:.3} s: {:?} {:?}",
                warm.lock().warm_start(),
                warm.lock().clip_times()
            );
            continue;
        }
        let (tc, ec) = run(&cold, &x0, iters);
        let w = warm.lock();
        let ws = w.warm_start().unwrap();
        println!(
            "run {r}: warm {tw:.3} s ({} kept, {} repaired, {} rebuilt; {:?}), cold {tc:.3} s ({:?}); \
             trajectories bitwise equal: {}",
            ws.kept,
            ws.repaired,
            ws.rebuilt,
            w.clip_times(),
            cold.lock().clip_times(),
            ew == ec
        );
    }
}

//! Energy against evaluations of our optimiser variants from geogram's initial sampling
//! (issue 20, item 3): `vs_geogram MESH RECORD.bin [evals]` where RECORD is a
//! `bench-out/geogram_cvt` record (its iterate 0 is the start). Prints, for each variant, the
//! energy after 50, 100, ..., evals evaluations.
use cvt_opt::{lbfgs, lloyd, GradStop, Stop, Tessellated};
use voronoi_clip::mesh::load_validated;
use voronoi_clip::MeshDomain;

fn start(record: &std::path::Path) -> Vec<f64> {
    let b = std::fs::read(record).unwrap();
    let n = u64::from_le_bytes(b[0..8].try_into().unwrap()) as usize;
    (0..3 * n)
        .map(|i| f64::from_le_bytes(b[24 + 8 * i..32 + 8 * i].try_into().unwrap()))
        .collect()
}

fn stop(k: usize) -> Stop {
    Stop {
        max_iters: k,
        grad: GradStop::Off,
        rel_error: None,
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mesh = load_validated(std::path::Path::new(&a[1])).unwrap().0;
    let x0 = start(std::path::Path::new(&a[2]));
    let evals: usize = a.get(3).map_or(500, |s| s.parse().unwrap());
    let lloyd_first: Vec<usize> = vec![0, 10];
    for &l in &lloyd_first {
        let d = Tessellated::new(MeshDomain::new(mesh.clone(), 0));
        let mut trace: Vec<(usize, f64, f64)> = vec![];
        let mut x = x0.clone();
        let mut base = 0;
        if l > 0 {
            let o = lloyd(&d, &x, stop(l), |p| {
                trace.push((p.evals, p.energy, p.g_mean));
                true
            })
            .unwrap();
            x = o.sites;
            base = o.progress.evals;
        }
        lbfgs(&d, &x, stop(evals - base), |p| {
            trace.push((base + p.evals, p.energy, p.g_mean));
            true
        })
        .unwrap();
        let at: Vec<String> = (1..=evals / 50)
            .map(|k| {
                let e = trace.iter().rev().find(|t| t.0 <= 50 * k).unwrap();
                format!("{}:{:.6e}/{:.5e}", 50 * k, e.1, e.2)
            })
            .collect();
        println!("lloyd {l}: {}", at.join(" "));
    }
}

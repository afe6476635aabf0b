//! Quality of the dual tetrahedralisation of a clipped CVT (thesis 5.3.4) without and with the
//! constrained Lloyd optimisation of Yan et al. 2013
//! ([`implicit_clip::dual::dual_tetrahedralisation_optimised`]), against CGAL Mesh_3 + 10 Lloyd
//! on the same shapes and sizes.
//!
//! ```text
//! cargo run --release -p implicit-clip --example dual_quality [-- ITERATIONS,...]
//! ```
//!
//! For the unit sphere (28551 sites) and the torus `R = 1, r = 0.4` (19892 sites): sites
//! sampled uniformly inside (seed 0), 10 Lloyd iterations of the CVT1 clip (site <- centroid of
//! its clipped cell), then the dual with 0, 5, 10 and 20 optimisation iterations (or the given
//! list), keeping the Delaunay tetrahedra whose centroid (`cen`, the rule of
//! `dual_tetrahedralisation`) or circumcentre (`cc`, the default of `DualOptions`) is inside.
//! Prints VQ1–VQ4 of the tetrahedra and SQ1–SQ4 of the boundary triangles (means), the
//! time of the dual, and mesh checks: closed and consistently oriented boundary (every directed
//! edge once and its reverse once), no non-positive tetrahedron, largest `|f|` at a boundary
//! vertex.

use glam::DVec3;
use implicit_clip::dual::{dual_tetrahedralisation_optimised, DualMesh, DualOptions, TetSelection};
use implicit_clip::{clip_implicit, sample_inside, ClipOptions, Implicit, Sphere, Torus};
use regularity::quality::{tet_mesh_quality, tri_mesh_quality};
use std::collections::HashMap;
use std::time::Instant;

/// CGAL Mesh_3 + 10 Lloyd on the same shapes and sizes: VQ1–4, SQ1–4.
const CGAL_SPHERE: [f64; 8] = [50.37, 98.25, 0.847, 0.873, 49.15, 73.39, 0.940, 0.949];
const CGAL_TORUS: [f64; 8] = [50.03, 98.63, 0.844, 0.870, 49.27, 73.22, 0.941, 0.950];

/// Bad directed edges (not exactly once, or reverse missing), non-positive tetrahedra, largest
/// `|f|` at a boundary vertex.
fn check(shape: &dyn Implicit, m: &DualMesh) -> (usize, usize, f64) {
    let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
    for t in &m.boundary {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let bad_edges = edges
        .iter()
        .filter(|(&(a, b), &c)| c != 1 || edges.get(&(b, a)) != Some(&1))
        .count();
    let bad_tets = m
        .tets
        .iter()
        .filter(|t| {
            let [a, b, c, d] = t.map(|i| m.vertices[i as usize]);
            (b - a).cross(c - a).dot(d - a) <= 0.0
        })
        .count();
    let max_f = m
        .boundary
        .iter()
        .flatten()
        .map(|&i| shape.value(m.vertices[i as usize]).abs())
        .fold(0.0, f64::max);
    (bad_edges, bad_tets, max_f)
}

fn run(name: &str, shape: &dyn Implicit, n: usize, cgal: [f64; 8], its: &[usize]) {
    let t0 = Instant::now();
    let mut sites = sample_inside(shape, n, 0, n * 10_000);
    let opts = ClipOptions::default();
    for _ in 0..10 {
        let c = clip_implicit(shape, &sites, &opts).expect("clip");
        for (s, cell) in sites.iter_mut().zip(&c.cells) {
            if cell.volume > 0.0 {
                *s = cell.centroid;
            }
        }
    }
    let c = clip_implicit(shape, &sites, &opts).expect("clip");
    let flags: Vec<bool> = c.cells.iter().map(|c| c.boundary).collect();
    println!(
        "{name}: {} sites, {} boundary cells, CVT1 10 Lloyd iterations {:.2} s",
        sites.len(),
        flags.iter().filter(|&&b| b).count(),
        t0.elapsed().as_secs_f64()
    );
    println!(
        "| {:<8} | {:>6} | {:>6} | {:>6} | {:>6} | {:>6} | {:>6} | {:>6} | {:>6} | {:>7} | checks",
        "it.", "VQ1", "VQ2", "VQ3", "VQ4", "SQ1", "SQ2", "SQ3", "SQ4", "s"
    );
    for (keep, it) in [TetSelection::Centroid, TetSelection::SurfaceCircumcentre]
        .into_iter()
        .flat_map(|k| its.iter().map(move |&it| (k, it)))
    {
        let t = Instant::now();
        let m = dual_tetrahedralisation_optimised(
            shape,
            &sites,
            &flags,
            &DualOptions {
                iterations: it,
                clip: ClipOptions::default(),
                keep,
                move_interior: true,
            },
        )
        .expect("dual");
        let secs = t.elapsed().as_secs_f64();
        let vq = tet_mesh_quality(&m.vertices, &m.tets).expect("tets");
        let sq = tri_mesh_quality(&m.vertices, &m.boundary).expect("triangles");
        let (bad_edges, bad_tets, max_f) = check(shape, &m);
        let ours = [
            vq.q[0].mean,
            vq.q[1].mean,
            vq.q[2].mean,
            vq.q[3].mean,
            sq.q[0].mean,
            sq.q[1].mean,
            sq.q[2].mean,
            sq.q[3].mean,
        ];
        println!(
            "| {:<8} | {:>6.2} | {:>6.2} | {:>6.3} | {:>6.3} | {:>6.2} | {:>6.2} | {:>6.3} | {:>6.3} | {:>7.2} | \
             done {} tets {} tris {} bad edges {bad_edges} bad tets {bad_tets} max|f| {max_f:.1e} \
             unprojected {} stuck {} reproj. failures {} VQ1 min {:.2} VQ2 max {:.2}",
            format!("{it} {}", if keep == TetSelection::Centroid { "cen" } else { "cc" }),
            ours[0],
            ours[1],
            ours[2],
            ours[3],
            ours[4],
            ours[5],
            ours[6],
            ours[7],
            secs,
            m.iterations,
            m.tets.len(),
            m.boundary.len(),
            m.unprojected,
            m.stuck,
            m.reprojection_failures,
            vq.q[0].min,
            vq.q[1].max,
        );
        // Q2 (largest angle): smaller is better; the others: larger is better.
        let beats: Vec<&str> = ours
            .iter()
            .zip(&cgal)
            .enumerate()
            .map(|(k, (o, g))| {
                let better = if k % 4 == 1 { o < g } else { o > g };
                if better {
                    "yes"
                } else {
                    "no"
                }
            })
            .collect();
        println!(
            "|   beats CGAL: VQ1-4 {:?} SQ1-4 {:?}",
            &beats[..4],
            &beats[4..]
        );
    }
    println!(
        "| {:<8} | {:>6.2} | {:>6.2} | {:>6.3} | {:>6.3} | {:>6.2} | {:>6.2} | {:>6.3} | {:>6.3} | {:>7} |",
        "CGAL", cgal[0], cgal[1], cgal[2], cgal[3], cgal[4], cgal[5], cgal[6], cgal[7], "-"
    );
}

fn main() {
    let its: Vec<usize> = match std::env::args().nth(1) {
        None => vec![0, 5, 10, 20],
        Some(s) => s
            .split(',')
            .map(|w| {
                w.trim().parse().unwrap_or_else(|_| {
                    eprintln!("{w:?} is not an iteration count");
                    std::process::exit(2)
                })
            })
            .collect(),
    };
    let sphere = Sphere {
        center: DVec3::ZERO,
        r: 1.0,
    };
    run("sphere r=1", &sphere, 28551, CGAL_SPHERE, &its);
    let torus = Torus { big_r: 1.0, r: 0.4 };
    run("torus R=1 r=0.4", &torus, 19892, CGAL_TORUS, &its);
}

//! The schedule of thesis 4.1.2, the subdivision of optimal lattices, and whole hierarchies in
//! 2D and 3D on generated shapes.

use cvt_opt::{lbfgs, Domain, GradStop, Stop, Tessellated};
use hier_cvt::{delaunay_edges, hierarchical, schedule, HierOptions, Start};
use regularity::Dim;
use voronoi_clip::clip2::Polygon;
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{MeshDomain, PolygonDomain};

#[test]
fn schedule_of_the_thesis() {
    // b_s = n, b_i = floor(b_{i+1} / a), k_0 = floor(b_1 / a); the k_0 of thesis Table 4.1
    assert_eq!(schedule(1033, 4, Dim::Two), (4, 4, vec![16, 64, 258, 1033]));
    assert_eq!(
        schedule(2560, 4, Dim::Two),
        (4, 10, vec![40, 160, 640, 2560])
    );
    assert_eq!(
        schedule(10025, 5, Dim::Two),
        (5, 9, vec![39, 156, 626, 2506, 10025])
    );
    // s capped at floor(log_a n): log_8 1000 = 3.32, log_4 1000 = 4.98
    assert_eq!(schedule(1000, 10, Dim::Three).0, 3);
    assert_eq!(schedule(1000, 10, Dim::Two).0, 4);
    assert_eq!(schedule(4096, 10, Dim::Two).0, 6);
    assert_eq!(schedule(3, 2, Dim::Two), (0, 3, vec![]));
    assert_eq!(schedule(5000, 0, Dim::Three), (0, 5000, vec![]));
}

/// Interior points of `pts` (flat, m = 2) and their nearest-neighbour distances.
fn nearest_distances(pts: &[f64], keep: impl Fn(f64, f64) -> bool) -> Vec<f64> {
    let p: Vec<(f64, f64)> = pts.chunks_exact(2).map(|c| (c[0], c[1])).collect();
    p.iter()
        .filter(|&&(x, y)| keep(x, y))
        .map(|&(x, y)| {
            p.iter()
                .filter(|&&q| q != (x, y))
                .map(|&(u, v)| ((u - x).powi(2) + (v - y).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

#[test]
fn subdividing_a_hexagonal_lattice_gives_a_hexagonal_lattice() {
    // thesis Figure 4.2: the midpoints of the Delaunay edges of a hexagonal lattice of spacing
    // 1, with it, form the hexagonal lattice of spacing 1/2
    let h = 0.75f64.sqrt();
    let mut x = Vec::new();
    for j in -6i32..=6 {
        for i in -6i32..=6 {
            x.push(i as f64 + 0.5 * (j.rem_euclid(2)) as f64);
            x.push(j as f64 * h);
        }
    }
    let e = delaunay_edges(&x, 2).unwrap();
    let mut deg = vec![0usize; x.len() / 2];
    for [a, b] in &e {
        deg[*a as usize] += 1;
        deg[*b as usize] += 1;
    }
    let inner = |i: usize| x[2 * i].abs() < 4.0 && x[2 * i + 1].abs() < 4.0;
    assert!((0..deg.len()).filter(|&i| inner(i)).all(|i| deg[i] == 6));
    let mut y = x.clone();
    for [a, b] in &e {
        let (a, b) = (*a as usize, *b as usize);
        y.push(0.5 * (x[2 * a] + x[2 * b]));
        y.push(0.5 * (x[2 * a + 1] + x[2 * b + 1]));
    }
    let d = nearest_distances(&y, |u, v| u.abs() < 3.0 && v.abs() < 3.0);
    assert!(d.len() > 80);
    assert!(d.iter().all(|&t| (t - 0.5).abs() < 1e-12), "{d:?}");
}

#[test]
fn bcc_sites_have_fourteen_delaunay_edges() {
    // thesis Figure 4.3: a = 8 because a BCC site has 14 Delaunay edges (14 cell faces)
    let mut x = Vec::new();
    for i in -3i32..=3 {
        for j in -3i32..=3 {
            for k in -3i32..=3 {
                x.extend([i as f64, j as f64, k as f64]);
                x.extend([i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5]);
            }
        }
    }
    let e = delaunay_edges(&x, 3).unwrap();
    let mut deg = vec![0usize; x.len() / 3];
    for [a, b] in &e {
        deg[*a as usize] += 1;
        deg[*b as usize] += 1;
    }
    let inner: Vec<usize> = (0..deg.len())
        .filter(|&i| (0..3).all(|c| x[3 * i + c].abs() <= 1.5))
        .collect();
    assert!(inner.len() > 50);
    assert!(
        inner.iter().all(|&i| deg[i] == 14),
        "{:?}",
        inner.iter().map(|&i| deg[i]).collect::<Vec<_>>()
    );
}

#[test]
fn a_square_hierarchy_reaches_n_with_its_schedule() {
    let d = Tessellated::new(PolygonDomain::new(Polygon::try_square(1.0).unwrap()));
    let h = hierarchical(
        &d,
        1033,
        HierOptions {
            subdivisions: 4,
            ..HierOptions::default()
        },
        |_, _| true,
    )
    .unwrap();
    assert_eq!(h.subdivisions, 4);
    assert_eq!(h.outcome.sites.len(), 2 * 1033);
    let (_, k0, b) = schedule(1033, 4, Dim::Two);
    assert_eq!(h.levels[0].target, k0);
    for (l, &bi) in h.levels[1..].iter().zip(&b) {
        assert_eq!(l.target, bi);
        // k_i + (b_i - k_i) = b_i, and the subdivision gives at most b_i
        assert_eq!(l.subdivided + l.added, bi, "{l:?}");
        assert!(l.subdivided <= bi);
        assert!(
            l.subdivided > bi / 2,
            "most sites come from the subdivision: {l:?}"
        );
    }
    // converged, and all sites inside
    assert!(h.outcome.progress.grad_rel < 1e-10);
    assert!(h.outcome.sites.chunks_exact(2).all(|p| d.contains(p)));
    let c = h.levels.last().unwrap().criteria.unwrap();
    assert!(c.g_mean < 0.0815, "{c:?}");
}

#[test]
fn a_ball_hierarchy_in_3d() {
    let d = Tessellated::new(MeshDomain::new(TriMesh::icosphere(2, 1.0), 0));
    let n = 300;
    // a looser stop than the thesis's 1e-10 keeps the test short
    let stop = Stop {
        max_iters: 2000,
        grad: GradStop::Thesis(1e-7),
        rel_error: None,
    };
    let opts = HierOptions {
        coarse: stop,
        last: stop,
        ..HierOptions::default()
    };
    let h = hierarchical(&d, n, opts, |_, _| true).unwrap();
    assert_eq!(h.subdivisions, 2);
    assert_eq!(h.outcome.sites.len(), 3 * n);
    for l in &h.levels[1..] {
        assert_eq!(l.subdivided + l.added, l.target, "{l:?}");
    }
    assert!(h.outcome.progress.grad_rel < 1e-7);
    // as regular as random + L-BFGS from n random sites, within a small margin
    let x = d.sample(n, 1);
    let flat = lbfgs(&d, &x, stop, |_| true).unwrap();
    let (gh, gf) = (
        h.outcome.eval.g_mean(Dim::Three),
        flat.eval.g_mean(Dim::Three),
    );
    assert!(gh < gf + 5e-4, "hierarchical {gh} vs random {gf}");
    // the lattice start
    let hl = hierarchical(
        &d,
        n,
        HierOptions {
            subdivisions: 1,
            start: Start::Lattice,
            ..opts
        },
        |_, _| true,
    )
    .unwrap();
    assert_eq!(hl.outcome.sites.len(), 3 * n);
}

#[test]
fn zero_sites_is_an_error() {
    let d = Tessellated::new(PolygonDomain::new(Polygon::try_square(1.0).unwrap()));
    assert!(hierarchical(&d, 0, HierOptions::default(), |_, _| true).is_err());
}

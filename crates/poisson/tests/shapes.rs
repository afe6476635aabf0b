//! Analytic shapes: the reconstructed zero set against the truth, the sign of the function,
//! its gradient, and invariance under moving and scaling the cloud.

use geometry::Implicit;
use glam::DVec3;
use poisson::{PoissonParams, PoissonSurface};

mod common;

/// `n` points of the sphere of radius `r` about `c` (Fibonacci spiral), exact outward normals.
fn sphere(n: usize, r: f64, c: DVec3) -> (Vec<DVec3>, Vec<DVec3>) {
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let a = i as f64 * 2.399_963_229_728_653;
            let s = (1.0 - z * z).sqrt();
            let u = DVec3::new(s * a.cos(), s * a.sin(), z);
            (c + r * u, u)
        })
        .unzip()
}

/// The point of the torus (major radius `big`, minor `small`, axis z) at angles `(t, p)`, and
/// its outward normal.
fn torus_point(big: f64, small: f64, t: f64, p: f64) -> (DVec3, DVec3) {
    let radial = DVec3::new(t.cos(), t.sin(), 0.0);
    let n = p.cos() * radial + DVec3::new(0.0, 0.0, p.sin());
    (big * radial + small * n, n)
}

/// About `n` torus points, area-uniform in a golden-ratio lattice.
fn torus(n: usize, big: f64, small: f64) -> (Vec<DVec3>, Vec<DVec3>) {
    let mut out = Vec::with_capacity(n);
    let mut k = 0usize;
    while out.len() < n {
        let t = 2.0 * std::f64::consts::PI * (k as f64 * 0.618_033_988_749_895).fract();
        let p = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
        k += 1;
        // Rejection on the area element (big + small cos p) / (big + small).
        let keep = (big + small * p.cos()) / (big + small);
        if (k as f64 * 0.754_877_666_246_692_7).fract() < keep {
            out.push(torus_point(big, small, t, p));
        }
        if k > 10 * n {
            break;
        }
    }
    out.into_iter().unzip()
}

/// The root of `f` on the segment `[a, b]` (`f(a) < 0 < f(b)`), by bisection.
fn root(f: &dyn Implicit, a: DVec3, b: DVec3) -> DVec3 {
    assert!(
        f.value(a) < 0.0,
        "inside point {a} has value {}",
        f.value(a)
    );
    assert!(
        f.value(b) > 0.0,
        "outside point {b} has value {}",
        f.value(b)
    );
    let (mut lo, mut hi) = (a, b);
    for _ in 0..60 {
        let m = (lo + hi) / 2.0;
        if f.value(m) < 0.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    (lo + hi) / 2.0
}

fn stats(errs: &[f64]) -> (f64, f64) {
    let max = errs.iter().cloned().fold(0.0, f64::max);
    (max, errs.iter().sum::<f64>() / errs.len() as f64)
}

/// Radial error of the zero set of a sphere reconstruction along 400 directions, relative
/// to the radius: (max, mean).
fn sphere_error(s: &PoissonSurface, c: DVec3, r: f64) -> (f64, f64) {
    let (dirs, _) = sphere(400, 1.0, DVec3::ZERO);
    let errs: Vec<f64> = dirs
        .iter()
        .map(|u| ((root(s, c, c + 1.4 * r * *u) - c).length() - r).abs() / r)
        .collect();
    stats(&errs)
}

// Measured (this commit): 8000 points, depth 8 -> the density puts the splats at depth 5-6
// (finest level 6, cell 2.2 r / 64 = 0.034 r); radial error max 0.0023 r, mean 0.0014 r (the
// reconstruction is slightly smaller than the sphere, Poisson's smoothing). The bounds 0.005 r
// (a seventh of a finest cell) and 0.003 r leave a factor 2 over the measurement and still fail
// for a shifted surface (an iso-value off by a tenth of the jump moves it ~0.1 cell) or a
// wrong sign convention.
#[test]
fn sphere_zero_set_is_within_half_a_percent_of_the_radius() {
    let (p, n) = sphere(8000, 1.0, DVec3::ZERO);
    let s = PoissonSurface::new(&p, &n, &PoissonParams::default()).unwrap();
    let (max, mean) = sphere_error(&s, DVec3::ZERO, 1.0);
    println!(
        "sphere: finest depth {}, nodes {:?}, iso {:.4}, radial error max {max:.5} mean {mean:.5}",
        s.finest_depth(),
        s.nodes_per_depth(),
        s.iso_value()
    );
    assert!(max < 5e-3, "max radial error {max}");
    assert!(mean < 3e-3, "mean radial error {mean}");
    assert!((s.iso_value() - 0.5).abs() < 0.1, "iso {}", s.iso_value());
}

// Measured: 12000 points of a torus R = 1, r = 0.35, depth 8 (finest level 6); error of the
// zero set along the tube's normals, relative to r: max 0.0057, mean 0.0024. Bounds: 0.03 r
// and 0.01 r (a quarter of a finest cell of 2.97 / 64 = 0.046 = 0.13 r), a factor 4-5 over the
// measurement.
#[test]
fn torus_zero_set_is_close_to_the_torus() {
    let (big, small) = (1.0, 0.35);
    let (p, n) = torus(12_000, big, small);
    let s = PoissonSurface::new(&p, &n, &PoissonParams::default()).unwrap();
    let mut errs = Vec::new();
    for i in 0..40 {
        for j in 0..12 {
            let t = 2.0 * std::f64::consts::PI * (i as f64 + 0.25) / 40.0;
            let ph = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / 12.0;
            let (on, nn) = torus_point(big, small, t, ph);
            let core = on - small * nn;
            let x = root(&s, core, core + 1.8 * small * nn);
            let rad = DVec3::new(x.x, x.y, 0.0).length();
            let d = (DVec3::new(rad - big, x.z, 0.0).length() - small).abs();
            errs.push(d / small);
        }
    }
    let (max, mean) = stats(&errs);
    println!(
        "torus: {} points, finest depth {}, iso {:.4}, error max {max:.5} mean {mean:.5}",
        p.len(),
        s.finest_depth(),
        s.iso_value()
    );
    assert!(max < 0.03, "max error {max}");
    assert!(mean < 0.01, "mean error {mean}");
    // The hole is outside, the tube's core inside.
    assert!(s.value(DVec3::ZERO) > 0.0);
    assert!(s.value(DVec3::new(big, 0.0, 0.0)) < 0.0);
}

#[test]
fn sign_inside_outside_and_far_away() {
    let (p, n) = sphere(4000, 2.0, DVec3::new(1.0, -3.0, 0.5));
    let c = DVec3::new(1.0, -3.0, 0.5);
    let s = PoissonSurface::new(
        &p,
        &n,
        &PoissonParams {
            depth: 6,
            ..Default::default()
        },
    )
    .unwrap();
    for k in 0..50 {
        let u = sphere(50, 1.0, DVec3::ZERO).0[k];
        assert!(s.value(c + 1.6 * u) < 0.0, "inside at 0.8 r");
        assert!(s.value(c + 2.4 * u) > 0.0, "outside at 1.2 r");
        assert!(s.value(c + 1e3 * u) > 0.0, "far away");
    }
    assert!(s.value(c) < 0.0);
    let (lo, hi) = s.bbox();
    assert!(p.iter().all(|q| q.cmpge(lo).all() && q.cmple(hi).all()));
    // Outside the box, positive.
    assert!(s.value(hi + DVec3::splat(1e-3)) > 0.0 && s.value(lo - DVec3::ONE) > 0.0);
}

#[test]
fn gradient_matches_finite_differences_and_points_outward() {
    let (p, n) = sphere(4000, 1.0, DVec3::ZERO);
    let s = PoissonSurface::new(
        &p,
        &n,
        &PoissonParams {
            depth: 6,
            ..Default::default()
        },
    )
    .unwrap();
    let h = 1e-6;
    for (k, q) in sphere(30, 1.0, DVec3::ZERO).0.iter().enumerate() {
        let x = *q * (0.9 + 0.006 * k as f64); // inside the cube (edge 2.2)
        let g = s.gradient(x).unwrap();
        let fd = DVec3::new(
            s.value(x + DVec3::X * h) - s.value(x - DVec3::X * h),
            s.value(x + DVec3::Y * h) - s.value(x - DVec3::Y * h),
            s.value(x + DVec3::Z * h) - s.value(x - DVec3::Z * h),
        ) / (2.0 * h);
        assert!(
            (g - fd).length() <= 1e-5 * g.length().max(1.0),
            "{g} vs {fd} at {x}"
        );
        assert!(g.dot(x) > 0.0, "the gradient of value points outward");
    }
}

#[test]
fn moving_and_scaling_the_cloud_moves_the_surface_with_it() {
    let (p, n) = torus(3000, 1.0, 0.4);
    let a = PoissonSurface::new(
        &p,
        &n,
        &PoissonParams {
            depth: 6,
            ..Default::default()
        },
    )
    .unwrap();
    let (t, k) = (DVec3::new(-40.0, 7.5, 1000.0), 3.7);
    let moved: Vec<DVec3> = p.iter().map(|q| k * *q + t).collect();
    let b = PoissonSurface::new(
        &moved,
        &n,
        &PoissonParams {
            depth: 6,
            ..Default::default()
        },
    )
    .unwrap();
    assert!((a.iso_value() - b.iso_value()).abs() < 1e-9);
    for (i, q) in p.iter().enumerate().step_by(37) {
        let x = *q * 1.05 + DVec3::new(0.01, -0.02, 0.03) * (i % 5) as f64;
        let (va, vb) = (a.value(x), b.value(k * x + t));
        assert!((va - vb).abs() < 1e-7, "{va} vs {vb}");
    }
    let (c, o) = (DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.6, 0.0, 0.0));
    let (ra, rb) = (root(&a, c, o), root(&b, k * c + t, k * o + t));
    assert!(
        (k * ra + t - rb).length() < 1e-6 * k,
        "{ra} maps to {}, not {rb}",
        k * ra + t
    );
}

#[test]
fn gargoyle_reconstructs_when_present() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/pointclouds/gargoyle.ply");
    if !path.exists() {
        test_skip::skip_or_fail("shared", &format!("{} is absent", path.display()));
        return;
    }
    let (points, normals) = common::read_oriented_ply(&path).unwrap();
    let s = PoissonSurface::new(
        &points,
        &normals,
        &PoissonParams {
            depth: 7,
            ..Default::default()
        },
    )
    .unwrap();
    let (lo, hi) = s.bbox();
    let scale = (hi - lo).max_element();
    // The samples lie on the zero set: |value| there is a small fraction of the unit jump.
    let mean: f64 = points.iter().map(|q| s.value(*q).abs()).sum::<f64>() / points.len() as f64;
    println!(
        "gargoyle depth 7: nodes {}, iso {:.4}, mean |value| at the samples {mean:.4}",
        s.node_count(),
        s.iso_value()
    );
    assert!(mean < 0.15, "mean |value| at the samples {mean}");
    assert!(s.value(lo - DVec3::splat(scale)) > 0.0);
    assert!(
        s.value((lo + hi) / 2.0 + DVec3::splat(0.49 * scale)) > 0.0,
        "cube corner is outside"
    );
}

/// The octree is adaptive: complete to the full depth, below it only near the samples.
#[test]
fn octree_is_refined_only_near_the_samples() {
    let (p, n) = sphere(20_000, 1.0, DVec3::ZERO);
    let s = PoissonSurface::new(&p, &n, &PoissonParams::default()).unwrap();
    let per = s.nodes_per_depth();
    println!("nodes per depth {per:?}");
    assert_eq!(per[5], 32 * 32 * 32, "complete at the full depth 5");
    let fin = s.finest_depth();
    assert!(fin > 5, "refined below the full depth");
    let full = 1usize << (3 * fin);
    assert!(
        per[fin as usize] * 3 < full,
        "{} of {full} nodes at depth {fin}",
        per[fin as usize]
    );
    // Every finest node lies within a few of its cells of the sphere: the splat's 3x3x3
    // block, its siblings and the overlap neighbourhood of radius 2 of refined parents.
    let cell = 2.2 / (1u64 << fin) as f64;
    let far = s
        .node_centres(fin)
        .iter()
        .map(|c| (c.length() - 1.0).abs() / cell)
        .fold(0.0, f64::max);
    assert!(far < 8.0, "a finest node {far} cells from the surface");
}

/// The screening term is in the system: without it (point weight 0, plain Poisson) the zero
/// set of a noisy-normal sphere sits farther from the samples.
#[test]
fn screening_pulls_the_surface_to_the_samples() {
    let (p, n) = sphere(6000, 1.0, DVec3::ZERO);
    // Perturb the normals (a deterministic tilt of up to ~25 degrees): the normal field then
    // misplaces the surface, the screening pulls it back to the samples.
    let n: Vec<DVec3> = n
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let t = DVec3::new((i as f64 * 0.37).sin(), (i as f64 * 0.61).cos(), 0.3);
            (*u + 0.45 * t.reject_from(*u)).normalize()
        })
        .collect();
    let at_samples = |w: f64| {
        let params = PoissonParams {
            point_weight: w,
            depth: 7,
            ..Default::default()
        };
        let s = PoissonSurface::new(&p, &n, &params).unwrap();
        let e: Vec<f64> = sphere(300, 1.0, DVec3::ZERO)
            .0
            .iter()
            .map(|u| ((root(&s, DVec3::ZERO, 1.4 * *u)).length() - 1.0).abs())
            .collect();
        stats(&e).1
    };
    let (screened, plain) = (at_samples(4.0), at_samples(0.0));
    println!("mean radial error: screened {screened:.5}, unscreened {plain:.5}");
    assert!(
        screened < plain,
        "screened {screened} vs unscreened {plain}"
    );
}

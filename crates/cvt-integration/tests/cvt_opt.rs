//! The energy's gradient against finite differences, Lloyd's monotone descent and L-BFGS
//! convergence, in 2D and 3D, on shapes the code generates.

use cvt_opt::{evaluate, lbfgs, lloyd, Domain, GradStop, Stop, StopReason, Tessellated};
use voronoi_clip::clip2::Polygon;
use voronoi_clip::mesh::TriMesh;
use voronoi_clip::{MeshDomain, PolygonDomain};

fn square() -> Tessellated<PolygonDomain> {
    Tessellated::new(PolygonDomain::new(Polygon::try_square(1.0).unwrap()))
}

fn star() -> Tessellated<PolygonDomain> {
    Tessellated::new(PolygonDomain::new(Polygon::try_star(5, 1.0, 0.4).unwrap()))
}

fn cube() -> Tessellated<MeshDomain> {
    Tessellated::new(MeshDomain::new(
        TriMesh::cube(glam::DVec3::ZERO, glam::DVec3::ONE),
        1,
    ))
}

fn l_shape() -> Tessellated<MeshDomain> {
    Tessellated::new(MeshDomain::new(TriMesh::l_shape(), 1))
}

/// Central differences on `k` coordinates of a random configuration: relative error of each
/// gradient component against `|g|_inf`.
fn check_gradient(d: &dyn Domain, n: usize, seed: u64) {
    let x = d.sample(n, seed);
    let e = evaluate(d, &x).unwrap();
    let gmax = e.grad.iter().fold(0.0f64, |a, g| a.max(g.abs()));
    let scale = (d.volume() / n as f64).powf(1.0 / d.dim().m() as f64);
    let h = 1e-6 * scale;
    let mut worst = 0.0f64;
    for j in (0..x.len()).step_by(x.len() / 12 + 1) {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[j] += h;
        xm[j] -= h;
        let fd = (evaluate(d, &xp).unwrap().energy - evaluate(d, &xm).unwrap().energy) / (2.0 * h);
        worst = worst.max((fd - e.grad[j]).abs() / gmax);
    }
    assert!(
        worst < 1e-6,
        "{:?} n={n}: worst relative error {worst:e}",
        d.dim()
    );
}

#[test]
fn gradient_matches_finite_differences() {
    for seed in [1, 2] {
        check_gradient(&square(), 200, seed);
        check_gradient(&star(), 200, seed);
        check_gradient(&cube(), 150, seed);
        check_gradient(&l_shape(), 150, seed);
    }
}

#[test]
fn lloyd_never_raises_the_energy() {
    for d in [&square() as &dyn Domain, &star(), &cube(), &l_shape()] {
        let x = d.sample(300, 5);
        let mut energies = Vec::new();
        let out = lloyd(d, &x, Stop::iterations(25), |p| {
            energies.push(p.energy);
            true
        })
        .unwrap();
        assert_eq!(out.reason, StopReason::MaxIters);
        assert_eq!(energies.len(), 26);
        for w in energies.windows(2) {
            assert!(w[1] <= w[0] * (1.0 + 1e-14), "{:?}: {w:?}", d.dim());
        }
        assert!(energies[25] < 0.9 * energies[0]);
    }
}

#[test]
fn lbfgs_converges_on_the_square() {
    let d = square();
    let x = d.sample(300, 3);
    let out = lbfgs(&d, &x, Stop::default(), |_| true).unwrap();
    assert_eq!(out.reason, StopReason::Gradient, "{:?}", out.progress);
    assert!(out.progress.grad_scaled < cvt_opt::SCALED_TOL);
    // a CVT: every site at its centroid, |x_i - c_i| = |g_i| / (2 m_i) <= ||g|| / (2 m_i)
    let gn = out.eval.grad_norm();
    for (i, c) in out.eval.cells.iter().enumerate() {
        let s = glam::DVec2::new(out.sites[2 * i], out.sites[2 * i + 1]);
        let off = (s - c.centroid.truncate()).length();
        assert!(
            off <= gn / (2.0 * c.mass) * (1.0 + 1e-9),
            "site {i}: {off:e}"
        );
        assert!(off < 1e-6, "site {i}: {off:e}");
    }
    // and better than 25 Lloyd steps from the same start
    let l = lloyd(&d, &x, Stop::iterations(25), |_| true).unwrap();
    assert!(out.eval.energy < l.eval.energy);
    // close to the optimal energy of eq. 3.5: a few per cent above it
    assert!(
        out.progress.rel_error > 0.0 && out.progress.rel_error < 0.05,
        "{:?}",
        out.progress
    );
}

#[test]
fn relative_error_stop_rule() {
    let d = cube();
    let x = d.sample(200, 9);
    let out = lbfgs(
        &d,
        &x,
        Stop {
            max_iters: 500,
            grad: GradStop::Off,
            rel_error: Some(0.08),
        },
        |_| true,
    )
    .unwrap();
    assert_eq!(out.reason, StopReason::RelError);
    assert!(out.progress.rel_error <= 0.08);
    let e_m = regularity::optimal_energy(regularity::Dim::Three, 200, 1.0);
    assert!((out.progress.rel_error - (out.eval.energy - e_m) / e_m).abs() < 1e-15);
}

#[test]
fn bad_sites_are_errors() {
    let d = square();
    assert!(evaluate(&d, &[0.1, 0.2, 0.3]).is_err());
    assert!(lloyd(&d, &[], Stop::default(), |_| true).is_err());
    assert!(lbfgs(&d, &[f64::NAN, 0.0], Stop::default(), |_| true).is_err());
}

#[test]
fn density_moments_and_gradient() {
    use std::sync::Arc;
    // rho = 1: the quadrature path gives the clipper's own moments
    let one: cvt_opt::Density = Arc::new(|_| 1.0);
    let sq = square();
    let sq1 = Tessellated::new(
        PolygonDomain::new(Polygon::try_square(1.0).unwrap()).with_density(one.clone()),
    );
    let cu = cube();
    let cu1 = Tessellated::new(
        MeshDomain::new(TriMesh::cube(glam::DVec3::ZERO, glam::DVec3::ONE), 1)
            .with_density(one.clone()),
    );
    for (a, b, n) in [
        (&sq as &dyn Domain, &sq1 as &dyn Domain, 100),
        (&cu, &cu1, 80),
    ] {
        let x = a.sample(n, 4);
        let (ea, eb) = (evaluate(a, &x).unwrap(), evaluate(b, &x).unwrap());
        assert!(
            (ea.energy - eb.energy).abs() < 1e-12 * ea.energy,
            "{} {}",
            ea.energy,
            eb.energy
        );
        for (ca, cb) in ea.cells.iter().zip(&eb.cells) {
            assert!((ca.mass - cb.mass).abs() < 1e-13);
            assert!((ca.centroid - cb.centroid).length() < 1e-12);
        }
    }
    // a linear density: the degree-3 rules are exact for rho |x - x_i|^2, so the gradient
    // 2 m_i (x_i - c_i) must match finite differences; the mass is the integral of rho
    let lin: cvt_opt::Density = Arc::new(|p: glam::DVec3| 1.0 + 0.8 * p.x + 0.3 * p.y);
    let sq_l = Tessellated::new(
        PolygonDomain::new(Polygon::try_square(1.0).unwrap()).with_density(lin.clone()),
    );
    check_gradient(&sq_l, 150, 8);
    let e = evaluate(&sq_l, &sq_l.sample(150, 8)).unwrap();
    let mass: f64 = e.cells.iter().map(|c| c.mass).sum();
    assert!(
        (mass - 1.0).abs() < 1e-12,
        "∫ rho over the centred square = 1: {mass}"
    );
    let cu_l = Tessellated::new(
        MeshDomain::new(TriMesh::cube(glam::DVec3::ZERO, glam::DVec3::ONE), 1).with_density(lin),
    );
    check_gradient(&cu_l, 100, 8);
    let e = evaluate(&cu_l, &cu_l.sample(100, 8)).unwrap();
    let mass: f64 = e.cells.iter().map(|c| c.mass).sum();
    assert!(
        (mass - 1.55).abs() < 1e-12,
        "∫ rho over the unit cube = 1.55: {mass}"
    );
    // Lloyd with a density: cells get smaller where rho is larger (x near 1)
    let out = lloyd(&cu_l, &cu_l.sample(200, 2), Stop::iterations(30), |_| true).unwrap();
    let (mut lo, mut hi) = (0, 0);
    for i in 0..200 {
        if out.sites[3 * i] < 0.5 {
            lo += 1
        } else {
            hi += 1
        }
    }
    assert!(hi > lo + 10, "more sites where rho is larger: {lo} / {hi}");
}

/// `Error(X)` of `sites` in `d`.
fn rel_error_of(d: &dyn Domain, x: &[f64]) -> f64 {
    let n = x.len() / d.dim().m() as usize;
    let e = evaluate(d, x).unwrap();
    regularity::relative_error(e.energy, regularity::optimal_energy(d.dim(), n, d.volume()))
}

#[test]
fn lattice_energy_tends_to_the_optimum() {
    // E_m (eq. 3.5) is the energy of an unbounded optimal lattice; a lattice sample of a
    // bounded domain loses only at its boundary cells, a fraction ~ n^(-1/m). With samples
    // that are the same pattern at every scale (the domain a whole number of lattice periods)
    // the relative error must fall steadily towards 0 as n grows.
    let h = 0.75f64.sqrt(); // hexagonal row spacing for unit spacing
    let rect = Tessellated::new(PolygonDomain::new(
        Polygon::new(vec![
            glam::DVec2::new(0.0, 0.0),
            glam::DVec2::new(1.0, 0.0),
            glam::DVec2::new(1.0, h),
            glam::DVec2::new(0.0, h),
        ])
        .unwrap(),
    ));
    let mut errs = Vec::new();
    for k in [4usize, 8, 16, 32, 64] {
        let s = 1.0 / k as f64;
        let mut x = Vec::new();
        for j in 0..k {
            for i in 0..k {
                x.push((i as f64 + 0.25 + 0.5 * (j % 2) as f64) * s);
                x.push((j as f64 + 0.5) * h * s);
            }
        }
        errs.push((k * k, rel_error_of(&rect, &x)));
    }
    for w in errs.windows(2) {
        assert!(w[1].1 > 0.0 && w[1].1 < w[0].1, "{errs:?}");
    }
    assert!(errs.last().unwrap().1 < 0.01, "{errs:?}");
    // BCC: two interleaved cubic lattices of constant 1/k in the unit cube
    let cu = cube();
    let mut errs3 = Vec::new();
    for k in [2usize, 4, 8, 16] {
        let a = 1.0 / k as f64;
        let mut x = Vec::new();
        for off in [0.25, 0.75] {
            for i in 0..k {
                for j in 0..k {
                    for l in 0..k {
                        x.extend([i, j, l].map(|c| (c as f64 + off) * a));
                    }
                }
            }
        }
        errs3.push((2 * k * k * k, rel_error_of(&cu, &x)));
    }
    for w in errs3.windows(2) {
        assert!(w[1].1 > 0.0 && w[1].1 < w[0].1, "{errs3:?}");
    }
    assert!(errs3.last().unwrap().1 < 0.05, "{errs3:?}");
    eprintln!("hexagonal: {errs:?}\nBCC: {errs3:?}");
}

/// `TriMesh::l_shape` with every coordinate multiplied by `s`.
fn l_shape_scaled(s: f64) -> Tessellated<MeshDomain> {
    let m = TriMesh::l_shape();
    let v = m.vertices.iter().map(|p| *p * s).collect();
    Tessellated::new(MeshDomain::new(TriMesh::new(v, m.triangles).unwrap(), 1))
}

/// Issue 16, class 3: the default stop rule is dimensionless. A CVT of the L-shaped prism and
/// of the same mesh scaled by 1e-3 and by 1e3 (also the unit square in 2D) takes the same
/// iterations to the same Gmean and relative error, up to rounding; the thesis's
/// `||g|| / ||X||` does not (it scales with `length^m`).
#[test]
fn the_default_stop_rule_is_dimensionless() {
    let run = |d: &dyn Domain, stop: Stop| {
        let x = d.sample(120, 7);
        let out = lbfgs(d, &x, stop, |_| true).unwrap();
        let g_mean = out.eval.g_mean(d.dim());
        (
            out.reason,
            out.progress.iter,
            g_mean,
            out.progress.rel_error,
        )
    };
    for (name, a, b, c) in [
        (
            "L-shape",
            &l_shape_scaled(1.0) as &dyn Domain,
            &l_shape_scaled(1e-3) as &dyn Domain,
            &l_shape_scaled(1e3) as &dyn Domain,
        ),
        (
            "square",
            &Tessellated::new(PolygonDomain::new(Polygon::try_square(1.0).unwrap())),
            &Tessellated::new(PolygonDomain::new(Polygon::try_square(1e-3).unwrap())),
            &Tessellated::new(PolygonDomain::new(Polygon::try_square(1e3).unwrap())),
        ),
    ] {
        let base = run(a, Stop::default());
        assert_eq!(base.0, StopReason::Gradient, "{name}: {base:?}");
        assert!(base.1 > 10, "{name}: {base:?}");
        for (scale, d) in [(1e-3, b), (1e3, c)] {
            let r = run(d, Stop::default());
            assert_eq!(
                (r.0, r.1),
                (base.0, base.1),
                "{name} x{scale}: {r:?} vs {base:?}"
            );
            assert!(
                (r.2 - base.2).abs() < 1e-9 * base.2,
                "{name} x{scale}: {r:?} vs {base:?}"
            );
            assert!(
                (r.3 - base.3).abs() < 1e-7 * base.3,
                "{name} x{scale}: {r:?} vs {base:?}"
            );
        }
        // the thesis's rule: the small copy stops (much) earlier than the large one
        let small = run(b, Stop::THESIS);
        let large = run(c, Stop::THESIS);
        assert!(small.1 + 10 < large.1, "{name}: {small:?} vs {large:?}");
    }
}

//! Integration tests of the implicit clipper (thesis 5.2.2): volume convergence, topology of
//! the reconstructed surface, CVT1 vs CVT2 accuracy, sharp features, degenerate sites and
//! conservation. Sizes are kept small (2k-8k sites) so the suite runs in seconds.

use glam::DVec3;
use implicit_clip::{
    boundary_surface, clip_implicit, AnalyticShape, BoxShape, ClipOptions, Cvt2Rays, Implicit,
    Method, RootFinder, Sphere, SplitMix64, Torus,
};
use regularity::surface::{accuracy, ImplicitSurface, Surface, TriSurface};
use std::collections::HashMap;

fn sites_in_bbox(shape: &dyn Implicit, n: usize, seed: u64) -> Vec<DVec3> {
    let (lo, hi) = shape.bbox();
    let pad = (hi - lo) * 0.05;
    let mut r = SplitMix64::new(seed);
    (0..n).map(|_| r.in_box(lo - pad, hi + pad)).collect()
}

/// Euler characteristic of a closed 2-manifold triangle mesh (panics if it is not one).
fn closed_manifold_euler(v: &[DVec3], t: &[[u32; 3]]) -> i64 {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for tr in t {
        for k in 0..3 {
            let (a, b) = (tr[k], tr[(k + 1) % 3]);
            assert_ne!(a, b, "degenerate triangle {tr:?}");
            *directed.entry((a, b)).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &directed {
        assert_eq!(c, 1, "edge {a}->{b} used {c} times");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "edge {a}-{b} in one triangle only"
        );
    }
    // vertex manifold: the link of every vertex is one cycle (no pinched vertices)
    let mut next: HashMap<(u32, u32), u32> = HashMap::new();
    let mut used = vec![false; v.len()];
    for tr in t {
        for k in 0..3 {
            used[tr[k] as usize] = true;
            next.insert((tr[k], tr[(k + 1) % 3]), tr[(k + 2) % 3]);
        }
    }
    let mut fans = vec![0u32; v.len()];
    let mut seen = std::collections::HashSet::new();
    for &(c, a) in next.keys() {
        if seen.contains(&(c, a)) {
            continue;
        }
        fans[c as usize] += 1;
        let mut x = a;
        while seen.insert((c, x)) {
            x = next[&(c, x)];
        }
    }
    assert!(fans.iter().all(|&f| f <= 1), "a pinched vertex");
    let nv = used.iter().filter(|&&u| u).count() as i64;
    nv - directed.len() as i64 / 2 + t.len() as i64
}

/// Connected components of a triangle mesh (by shared vertices).
fn components(nv: usize, t: &[[u32; 3]]) -> usize {
    let mut parent: Vec<usize> = (0..nv).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for tr in t {
        let a = find(&mut parent, tr[0] as usize);
        for &o in &tr[1..] {
            let b = find(&mut parent, o as usize);
            parent[b] = a;
        }
    }
    let mut roots: Vec<usize> = t
        .iter()
        .map(|tr| find(&mut parent, tr[0] as usize))
        .collect();
    roots.sort_unstable();
    roots.dedup();
    roots.len()
}

fn sphere() -> Sphere {
    Sphere {
        center: DVec3::ZERO,
        r: 1.0,
    }
}

#[test]
fn volume_converges_with_tolerance() {
    // (a) the sphere, 4000 sites in its (padded) box: about 1700 inside, spacing
    // h = (V / n_in)^(1/3) ~ 0.135. The hull of surface points lies inside the sphere by about
    // its sagitta, ~ rho^2 / (2R) for facets of circumradius rho ~ h / 2: a relative volume
    // error of ~ 3 * rho^2 / (4 R^2) ~ 0.3-1.5 % (CVT1 is O(h^2) accurate), plus the cells that
    // meet V only through a face (missed).
    let s = sphere();
    let exact = s.exact_volume().expect("volume");
    let sites = sites_in_bbox(&s, 4000, 11);
    let mut seq = Vec::new();
    for tol in [3e-1, 1e-1, 3e-2, 1e-2, 1e-3, 1e-5, 1e-8, 1e-12] {
        let c = clip_implicit(
            &s,
            &sites,
            &ClipOptions {
                tolerance: tol,
                ..Default::default()
            },
        )
        .expect("clip");
        let v = c.volume();
        println!(
            "tolerance {tol:e}: volume {v:.10}  rel. error vs exact {:+.3e}  ({} evaluations)",
            (v - exact) / exact,
            c.stats.evaluations
        );
        seq.push((tol, v));
    }
    let limit = seq.last().expect("seq").1;
    // the distance to the limit shrinks monotonically (measured: 5.8e-2, 5.8e-2, 4.8e-2,
    // 1.4e-2, 1.1e-3, 2.3e-6, 1.5e-9, 0), the last steps about tolerance x area
    let errs: Vec<f64> = seq.iter().map(|&(_, v)| (v - limit).abs()).collect();
    println!("distance to the limit: {errs:?}");
    for k in 0..errs.len() - 1 {
        assert!(errs[k + 1] <= errs[k], "not monotone: {errs:?}");
    }
    assert!(errs[errs.len() - 2] < 1e-7, "{errs:?}");
    let rel = (limit - exact).abs() / exact;
    assert!(
        limit < exact,
        "the inscribed hulls underestimate a convex shape"
    );
    assert!(rel < 0.02, "relative volume error {rel}");
}

#[test]
fn boundary_surfaces_are_closed_manifolds_of_the_right_genus() {
    // (b) sphere (chi 2), torus (chi 0), box (chi 2); (c) |f| at the boundary vertices
    let tol = 1e-9;
    let cases: Vec<(Box<dyn AnalyticShape>, usize, i64)> = vec![
        (Box::new(sphere()), 3000, 2),
        (Box::new(Torus { big_r: 1.0, r: 0.4 }), 8000, 0),
        (
            Box::new(BoxShape {
                half: DVec3::new(0.8, 0.6, 0.5),
            }),
            3000,
            2,
        ),
    ];
    for (k, (shape, n, chi)) in cases.into_iter().enumerate() {
        // Random sites in the padded box can leave a handle along a sharp edge of the box
        // (measured: 2 of 7 seeds at 3000 sites, a cell's surface patch split by inside
        // Voronoi vertices close to the edge); sites inside the box, as a CVT has them, do not
        // in these seeds.
        let sites = if k == 2 {
            implicit_clip::sample_inside(&shape, n, 5, 1_000_000)
        } else {
            sites_in_bbox(&shape, n, 5)
        };
        for method in [Method::Cvt1, Method::Cvt2] {
            let (v, t) = boundary_surface(
                &shape,
                &sites,
                &ClipOptions {
                    tolerance: tol,
                    method,
                    ..Default::default()
                },
            )
            .expect("clip");
            let e = closed_manifold_euler(&v, &t);
            let comps = components(v.len(), &t);
            println!(
                "{method:?}: {} vertices, {} triangles, chi {e}, {comps} component(s)",
                v.len(),
                t.len()
            );
            assert_eq!(e, chi);
            assert_eq!(comps, 1);
            let worst = v.iter().map(|&p| shape.value(p).abs()).fold(0.0, f64::max);
            assert!(worst <= tol, "|f| = {worst} at a boundary vertex");
        }
    }
}

#[test]
fn cvt2_is_at_least_as_accurate_as_cvt1() {
    // (d) Dmean (thesis 5.3.3) of the reconstructed sphere and torus against the exact ones
    let shapes: Vec<(Box<dyn AnalyticShape>, ImplicitSurface, usize)> = vec![
        (
            Box::new(sphere()),
            ImplicitSurface::sphere(DVec3::ZERO, 1.0).expect("sphere"),
            3000,
        ),
        (
            Box::new(Torus { big_r: 1.0, r: 0.4 }),
            ImplicitSurface::torus(DVec3::ZERO, 1.0, 0.4).expect("torus"),
            6000,
        ),
    ];
    for (shape, reference, n) in shapes {
        let sites = sites_in_bbox(&shape, n, 9);
        let mut d = Vec::new();
        for (method, cvt2_rays) in [
            (Method::Cvt1, Cvt2Rays::PerCell),
            (Method::Cvt2, Cvt2Rays::PerCell),
            (Method::Cvt2, Cvt2Rays::PerFacet),
        ] {
            let (v, t) = boundary_surface(
                &shape,
                &sites,
                &ClipOptions {
                    method,
                    cvt2_rays,
                    root: RootFinder::BisectionThenHermite,
                    ..Default::default()
                },
            )
            .expect("clip");
            let rec = TriSurface::new(v, t).expect("mesh");
            let a = accuracy(&rec, &reference, 2000, 3).expect("accuracy");
            println!(
                "{method:?} ({cvt2_rays:?}): Dmean {:.3e}  Drmse {:.3e}  Nmean {:.2} deg",
                a.d_mean, a.d_rmse, a.n_mean
            );
            d.push(a.d_mean);
        }
        assert!(d[1] <= d[0], "CVT2 Dmean {} > CVT1 {}", d[1], d[0]);
        assert!(
            d[2] <= d[1],
            "per-facet CVT2 Dmean {} > per-cell {}",
            d[2],
            d[1]
        );
    }
}

#[test]
fn box_features_reproduce_the_edges() {
    // (e) sites inside the box (as a CVT has them); feature points along the 12 edges every
    // 0.05 (about h / 2) and the 8 corners. Without them CVT1 chamfers every edge; with them
    // each feature point becomes a vertex of the reconstructed surface (except in a cell that
    // has no inside Voronoi vertex, which is empty: the documented limitation), and the mean
    // distance from dense edge probes to the surface drops by an order of magnitude (between
    // two feature points in different cells the edge is still cut by the chord on their
    // common Voronoi face).
    let b = BoxShape {
        half: DVec3::new(0.8, 0.6, 0.5),
    };
    let sites = implicit_clip::sample_inside(&b, 3000, 21, 1_000_000);
    let features = b.feature_points(0.05);
    let probes = b.feature_points(0.013);
    let mut stats = Vec::new();
    for with in [false, true] {
        let opts = ClipOptions {
            features: if with { features.clone() } else { Vec::new() },
            ..Default::default()
        };
        let (v, t) = boundary_surface(&b, &sites, &opts).expect("clip");
        assert_eq!(closed_manifold_euler(&v, &t), 2);
        let rec = TriSurface::new(v, t).expect("mesh");
        let dist = |p: DVec3| (rec.closest(p).expect("closest").point - p).length();
        let d: Vec<f64> = probes.iter().map(|&p| dist(p)).collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let max = d.iter().copied().fold(0.0, f64::max);
        let on = features.iter().filter(|&&p| dist(p) < 1e-12).count();
        let c = clip_implicit(&b, &sites, &opts).expect("clip");
        let exact = b.exact_volume().expect("volume");
        println!(
            "features {with}: edge probes -> surface mean {mean:.3e} max {max:.3e}; \
             {on}/{} feature points on the surface; volume rel. error {:+.3e}",
            features.len(),
            (c.volume() - exact) / exact
        );
        stats.push((mean, on));
    }
    assert!(stats[1].0 * 5.0 < stats[0].0, "{stats:?}");
    assert!(stats[1].1 * 100 >= features.len() * 95, "{stats:?}");
}

#[test]
fn degenerate_sites() {
    // (f) a regular grid (co-spherical sites, duplicated circumcentres), sites exactly on the
    // sphere, a site at the centre, duplicates
    let s = Sphere {
        center: DVec3::ZERO,
        r: 0.9,
    };
    let exact = s.exact_volume().expect("volume");
    let mut grid = Vec::new();
    for i in 0..14 {
        for j in 0..14 {
            for k in 0..14 {
                grid.push(DVec3::new(i as f64, j as f64, k as f64) / 6.5 - DVec3::ONE);
            }
        }
    }
    let mut on_surface: Vec<DVec3> = Vec::new();
    let mut r = SplitMix64::new(4);
    while on_surface.len() < 1500 {
        let p = DVec3::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0));
        let l = p.length();
        if l > 0.1 && l < 1.0 {
            on_surface.push(p / l * 0.9);
        }
    }
    let mut mixed = sites_in_bbox(&s, 1500, 8);
    mixed.push(DVec3::ZERO);
    mixed.extend_from_slice(&on_surface[..500]);
    mixed.push(mixed[3]);
    let grid_on_sphere: Vec<DVec3> = {
        // the grid plus its points scaled onto the sphere
        let mut g = grid.clone();
        g.extend(
            grid.iter()
                .filter(|p| p.length() > 0.2)
                .map(|p| p.normalize() * 0.9),
        );
        g
    };
    // the projections without their near-duplicates: the projections of grid points on one
    // ray from the centre land on the same point up to a few ulps (68 such points here)
    let projections_apart: Vec<DVec3> = {
        let mut out: Vec<DVec3> = Vec::new();
        for &p in &grid_on_sphere[grid.len()..] {
            if !out.iter().any(|q| q.distance(p) < 1e-15) {
                out.push(p);
            }
        }
        out
    };
    for (name, sites) in [
        ("grid", grid),
        ("on the surface", on_surface),
        ("centre + surface + duplicate", mixed),
        ("projections, no near-duplicates", projections_apart),
        ("grid + its projection", grid_on_sphere),
    ] {
        for method in [Method::Cvt1, Method::Cvt2] {
            let c = clip_implicit(
                &s,
                &sites,
                &ClipOptions {
                    method,
                    meshes: true,
                    ..Default::default()
                },
            )
            .expect("clip");
            let v = c.volume();
            // the cells tile the volume of their boundary surface, and the surface is closed:
            // degenerate Voronoi vertices and flat pieces of the hull are computed once for
            // all cells (canonical representatives), circumcentres from the shortest edge.
            // Sites a few ulps apart on S (the last case), whose roots on the Voronoi edges
            // between them coincide up to rounding but not exactly, are merged by the
            // near-duplicate rule (`merge_near_duplicates`).
            let (bv, bt) = c.boundary_surface();
            let mv = regularity::mesh_moments(&bv, &bt, DVec3::ZERO).volume;
            let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
            for t in &bt {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    *edges.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
            let open = edges.values().filter(|&&m| m != 2).count();
            println!("  cells {v:.12} boundary surface {mv:.12}, {open} edges not in two faces");
            assert!(
                (v - mv).abs() <= 1e-10 * mv,
                "{name}: cells {v} vs surface {mv}"
            );
            assert_eq!(open, 0, "{name}: open edges, {:?}", c.stats);
            let near = c.stats.near_duplicate_sites;
            if name == "grid + its projection" {
                // the projections of grid points on one ray from the centre
                assert!(near > 0, "{name}: no near-duplicates merged");
            } else {
                assert_eq!(near, 0, "{name}: near-duplicates merged");
            }
            println!(
                "{name} {method:?}: {} sites, volume rel. error {:+.3e}, {:?}",
                sites.len(),
                (v - exact) / exact,
                c.stats
            );
            assert!(c
                .cells
                .iter()
                .all(|c| c.volume >= 0.0 && c.volume.is_finite()));
            assert!(
                (v - exact).abs() < 0.05 * exact,
                "{name}: volume {v} vs {exact}"
            );
        }
    }
}

#[test]
fn cell_volumes_sum_to_the_surface_volume() {
    // (g) conservation: the cells tile the volume bounded by the reconstructed surface
    let shapes: Vec<Box<dyn AnalyticShape>> = vec![
        Box::new(sphere()),
        Box::new(Torus { big_r: 1.0, r: 0.4 }),
        Box::new(BoxShape {
            half: DVec3::new(0.8, 0.6, 0.5),
        }),
    ];
    for shape in shapes {
        let sites = sites_in_bbox(&shape, 3000, 2);
        for method in [Method::Cvt1, Method::Cvt2] {
            let mut opts = ClipOptions {
                method,
                meshes: true,
                features: shape.feature_points(0.1),
                ..Default::default()
            };
            let c = clip_implicit(&shape, &sites, &opts).expect("clip");
            let (v, t) = c.boundary_surface();
            let mv = regularity::mesh_moments(&v, &t, DVec3::ZERO).volume;
            let cv = c.volume();
            println!("{method:?}: cells {cv:.15} surface {mv:.15}");
            assert!((cv - mv).abs() <= 1e-12 * mv, "{cv} vs {mv}");
            // the meshes agree with the cells
            opts.meshes = false;
            let d = clip_implicit(&shape, &sites, &opts).expect("clip");
            assert_eq!(d.volume(), cv);
        }
    }
}

#[test]
fn volume_converges_with_tolerance_10k_sites() {
    // (a) as the issue asks: sphere, torus and box, 10k sites sampled inside each; the volume
    // sequence over shrinking tolerances is printed, its distance to the limit must shrink
    // monotonically, and the limit sits below the exact volume by the hull's O(h^2) error
    // (the box: the cells along its edges and corners are cut off without feature points)
    let cases: Vec<(&str, Box<dyn AnalyticShape>)> = vec![
        ("sphere", Box::new(sphere())),
        ("torus", Box::new(Torus { big_r: 1.0, r: 0.4 })),
        (
            "box",
            Box::new(implicit_clip::BoxShape {
                half: DVec3::new(1.0, 0.7, 0.5),
            }),
        ),
    ];
    for (name, s) in cases {
        let exact = s.exact_volume().expect("volume");
        let sites = implicit_clip::sample_inside(s.as_ref(), 10_000, 5, 100_000_000);
        assert_eq!(sites.len(), 10_000);
        let mut seq = Vec::new();
        for tol in [1e-1, 1e-2, 1e-3, 1e-5, 1e-8, 1e-12] {
            let c = clip_implicit(
                s.as_ref(),
                &sites,
                &ClipOptions {
                    tolerance: tol,
                    ..Default::default()
                },
            )
            .expect("clip");
            seq.push(c.volume());
        }
        let limit = *seq.last().expect("seq");
        let errs: Vec<f64> = seq.iter().map(|v| (v - limit).abs()).collect();
        let rel = (limit - exact) / exact;
        println!(
            "{name}: volumes {seq:?}, distance to the limit {errs:?}, limit vs exact {rel:+.3e}"
        );
        for k in 0..errs.len() - 1 {
            assert!(errs[k + 1] <= errs[k], "{name}: not monotone: {errs:?}");
        }
        assert!(errs[errs.len() - 2] < 1e-7, "{name}: {errs:?}");
        assert!(
            rel < 0.0 && rel > -0.03,
            "{name}: limit {limit} vs exact {exact}"
        );
    }
}

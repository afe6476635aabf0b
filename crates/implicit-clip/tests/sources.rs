//! Implicit inputs: grids, mesh signed distances, point-cloud reconstruction.

use glam::DVec3;
use implicit_clip::grid::GridField;
use implicit_clip::mesh_sdf::MeshSdf;
use implicit_clip::points::{read_points, ImlsSurface, OrientedPoints};
use implicit_clip::Implicit;
use regularity::surface::closest_point_on_triangle;
use std::path::PathBuf;
use std::time::Instant;

/// The workspace's SplitMix64, with the draws these tests use.
struct Rng(implicit_clip::SplitMix64);
impl Rng {
    fn in_box(&mut self, lo: DVec3, hi: DVec3) -> DVec3 {
        self.0.in_box(lo, hi)
    }
    fn direction(&mut self) -> DVec3 {
        self.0.direction()
    }
}

/// A file of the shared data set, relative to the workspace's parent directory.
fn shared(rel: &str) -> Option<PathBuf> {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")).join(rel);
    if p.exists() {
        Some(p)
    } else {
        test_skip::skip_or_fail("shared", &format!("{} is absent", p.display()));
        None
    }
}

struct Func<F>(F, (DVec3, DVec3));
impl<F: Fn(DVec3) -> f64 + Send + Sync> Implicit for Func<F> {
    fn value(&self, p: DVec3) -> f64 {
        (self.0)(p)
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        self.1
    }
}

// ------------------------------------------------------------------------------------------
// grid

#[test]
fn trilinear_reproduces_linear_functions() {
    let a = DVec3::new(0.3, -1.7, 2.1);
    let lin = Func(move |p: DVec3| a.dot(p) + 0.25, (DVec3::ZERO, DVec3::ONE));
    let (lo, hi) = (DVec3::new(-1.0, -0.5, 0.0), DVec3::new(1.0, 2.0, 1.5));
    let g = GridField::sample(&lin, lo, hi, [5, 7, 4]).unwrap();
    assert_eq!(g.bbox(), (lo, hi));
    let mut rng = Rng(implicit_clip::SplitMix64(1));
    for _ in 0..1000 {
        let p = rng.in_box(lo, hi);
        assert!((g.value(p) - lin.value(p)).abs() < 1e-12, "{p}");
        let grad = g.gradient(p).unwrap();
        assert!((grad - a).length() < 1e-12, "{grad}");
    }
    // nodes and corners exactly
    assert!((g.value(hi) - lin.value(hi)).abs() < 1e-12);
    // and the trilinear term x y z too
    let tri = Func(|p: DVec3| p.x * p.y * p.z - p.y, (lo, hi));
    let g = GridField::sample(&tri, lo, hi, [3, 3, 3]).unwrap();
    for _ in 0..200 {
        let p = rng.in_box(lo, hi);
        assert!((g.value(p) - tri.value(p)).abs() < 1e-12);
    }
    // outside: positive
    assert!(g.value(hi + DVec3::X * 1e-9) > 0.0);
}

#[test]
fn tabulated_sphere_converges() {
    let r = 0.8;
    let sphere = Func(
        move |p: DVec3| p.length() - r,
        (DVec3::splat(-r), DVec3::splat(r)),
    );
    let mut rng = Rng(implicit_clip::SplitMix64(2));
    let dirs: Vec<DVec3> = (0..2000).map(|_| rng.direction()).collect();
    let mut errs = Vec::new();
    for n in [9usize, 17, 33, 65, 129] {
        let g = GridField::sample(&sphere, DVec3::splat(-1.0), DVec3::ONE, [n; 3]).unwrap();
        // the zero level along each ray from the centre, by bisection
        let mut worst = 0.0f64;
        for &d in &dirs {
            let (mut a, mut b) = (0.0, 1.0);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if g.value(d * m) < 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
            worst = worst.max((0.5 * (a + b) - r).abs());
        }
        errs.push(worst);
    }
    println!("tabulated sphere: max radial error of the zero level per grid: {errs:?}");
    for w in errs.windows(2) {
        assert!(w[1] < w[0] / 2.5, "{errs:?}");
    }
    assert!(errs[errs.len() - 1] < 2e-4, "{errs:?}");
}

// ------------------------------------------------------------------------------------------
// mesh signed distance

fn icosphere(s: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let p = regularity::polytopes::icosphere(s, 1.0);
    (p.vertices, p.triangles)
}

/// The largest distance from the unit sphere to the inscribed mesh (at the face centres).
fn discretisation_error(v: &[DVec3], t: &[[u32; 3]]) -> f64 {
    t.iter()
        .map(|&[a, b, c]| {
            let q =
                closest_point_on_triangle(DVec3::ZERO, v[a as usize], v[b as usize], v[c as usize]);
            1.0 - q.length()
        })
        .fold(0.0, f64::max)
}

#[test]
fn icosphere_sdf_matches_the_sphere() {
    for s in [2u32, 4] {
        let (v, t) = icosphere(s);
        let eps = discretisation_error(&v, &t);
        let sdf = MeshSdf::new(&v, &t).unwrap();
        let mut rng = Rng(implicit_clip::SplitMix64(3));
        let mut worst = 0.0f64;
        let mut worst_grad = 0.0f64;
        for _ in 0..5000 {
            let p = rng.in_box(DVec3::splat(-1.6), DVec3::splat(1.6));
            let want = p.length() - 1.0;
            let got = sdf.value(p);
            worst = worst.max((got - want).abs());
            assert!(
                (got - want).abs() <= eps + 1e-12,
                "s = {s}, p = {p}: {got} vs {want}"
            );
            if p.length() > 0.2 && want.abs() > 0.05 {
                let g = sdf.gradient(p).unwrap();
                worst_grad = worst_grad.max((g - p / p.length()).length());
            }
        }
        println!(
            "icosphere({s}), {} triangles: discretisation error {eps:.3e}, max |sdf - (|p| - 1)| \
             {worst:.3e}, max gradient deviation {worst_grad:.3e}",
            t.len()
        );
        assert!(worst_grad < 0.3, "{worst_grad}");
    }
}

#[test]
fn winding_numbers_exact_and_fast_agree() {
    let (v, t) = icosphere(3);
    let sdf = MeshSdf::new(&v, &t).unwrap();
    let mut rng = Rng(implicit_clip::SplitMix64(4));
    let (mut worst_exact, mut worst_fast) = (0.0f64, 0.0f64);
    let mut n = 0;
    while n < 3000 {
        let p = rng.in_box(DVec3::splat(-2.0), DVec3::splat(2.0));
        if (p.length() - 1.0).abs() < 0.05 {
            continue;
        }
        n += 1;
        let want = if p.length() < 1.0 { 1.0 } else { 0.0 };
        let exact = sdf.winding_number_exact(p);
        let fast = sdf.winding_number(p);
        worst_exact = worst_exact.max((exact - want).abs());
        worst_fast = worst_fast.max((fast - exact).abs());
    }
    println!(
        "icosphere(3) winding numbers: max |exact - 0/1| {worst_exact:.2e}, max |fast - exact| \
         {worst_fast:.2e} (beta = {})",
        sdf.beta()
    );
    assert!(worst_exact < 1e-9);
    assert!(worst_fast < 1e-2);
    // a larger beta is more accurate
    let tight = MeshSdf::with_beta(&v, &t, 4.0).unwrap();
    let p = DVec3::new(0.3, -0.2, 0.5);
    assert!((tight.winding_number(p) - 1.0).abs() <= worst_fast);
}

#[test]
fn sign_survives_a_hole_and_flipped_triangles() {
    let (v, t) = icosphere(3);
    // remove triangle 0; flip three others on the far side
    let hole = (v[t[0][0] as usize] + v[t[0][1] as usize] + v[t[0][2] as usize]) / 3.0;
    let mut broken: Vec<[u32; 3]> = t[1..].to_vec();
    let mut flipped_at = Vec::new();
    for tri in broken.iter_mut() {
        let c = (v[tri[0] as usize] + v[tri[1] as usize] + v[tri[2] as usize]) / 3.0;
        if c.dot(hole) < -0.95 && flipped_at.len() < 3 {
            flipped_at.push(c);
            tri.swap(1, 2);
        }
    }
    assert_eq!(flipped_at.len(), 3);
    let sdf = MeshSdf::new(&v, &broken).unwrap();
    let mut rng = Rng(implicit_clip::SplitMix64(5));
    let mut checked = 0;
    let mut worst = 0.0f64;
    while checked < 3000 {
        let p = rng.in_box(DVec3::splat(-1.5), DVec3::splat(1.5));
        let near_defect =
            (p - hole).length() < 0.4 || flipped_at.iter().any(|c| (p - *c).length() < 0.4);
        if near_defect || (p.length() - 1.0).abs() < 0.02 {
            continue;
        }
        checked += 1;
        let want = p.length() < 1.0;
        assert_eq!(sdf.value(p) < 0.0, want, "p = {p}");
        let w = sdf.winding_number(p);
        worst = worst.max((w - if want { 1.0 } else { 0.0 }).abs());
    }
    println!("icosphere(3) minus a triangle, 3 flipped: max |w - 0/1| away from them {worst:.3}");
}

#[test]
fn shared_meshes() {
    use geometry::mesh::Inside;
    use mesh_io::load;
    for name in ["bunny-3k.obj", "spot.obj", "3holes.obj"] {
        let Some(path) = shared(&format!("models/{name}")) else {
            continue;
        };
        let mesh = load(&path).unwrap();
        let t0 = Instant::now();
        let sdf = MeshSdf::new(&mesh.vertices, &mesh.triangles).unwrap();
        let build = t0.elapsed().as_secs_f64();
        let inside = Inside::new(&mesh);
        let (lo, hi) = mesh.bbox();
        let pad = (hi - lo) * 0.05;
        let mut rng = Rng(implicit_clip::SplitMix64(6));
        let pts: Vec<DVec3> = (0..20_000)
            .map(|_| rng.in_box(lo - pad, hi + pad))
            .collect();
        let t1 = Instant::now();
        let vals: Vec<f64> = pts.iter().map(|&p| sdf.value(p)).collect();
        let per = t1.elapsed().as_secs_f64() / pts.len() as f64;
        let wrong = pts
            .iter()
            .zip(&vals)
            .filter(|(p, v)| (**v < 0.0) != inside.contains(**p))
            .count();
        println!(
            "{name}: {} triangles, build {:.1} ms, {:.2} us per value, sign disagrees with the \
             exact inside test at {wrong} of {} points",
            mesh.triangles.len(),
            build * 1e3,
            per * 1e6,
            pts.len()
        );
        assert!(wrong <= pts.len() / 1000, "{name}: {wrong}");
        // fast vs exact winding numbers away from the surface; the cost of the two parts
        let diag = (hi - lo).length();
        let far: Vec<DVec3> = pts
            .iter()
            .copied()
            .filter(|&p| sdf.unsigned_distance(p) > 0.01 * diag)
            .take(500)
            .collect();
        let worst = far
            .iter()
            .map(|&p| (sdf.winding_number(p) - sdf.winding_number_exact(p)).abs())
            .fold(0.0, f64::max);
        let t2 = Instant::now();
        let s1: f64 = pts.iter().map(|&p| sdf.unsigned_distance(p)).sum();
        let dist_us = t2.elapsed().as_secs_f64() / pts.len() as f64 * 1e6;
        let t3 = Instant::now();
        let s2: f64 = pts.iter().map(|&p| sdf.winding_number(p)).sum();
        let wn_us = t3.elapsed().as_secs_f64() / pts.len() as f64 * 1e6;
        println!(
            "{name}: max |fast - exact winding number| {worst:.2e} at {} points farther than 1% \
             of the diagonal; {dist_us:.2} us per distance, {wn_us:.2} us per fast winding number \
             ({:.0})",
            far.len(),
            s1 + s2
        );
        assert!(worst < 1e-2, "{name}: {worst}");
    }
    // the original Stanford bunny has holes at its base: compare with the closed decimated one
    let (Some(holey), Some(closed)) = (
        shared("models/stanford-bunny.obj"),
        shared("models/bunny-3k.obj"),
    ) else {
        return;
    };
    let holey = load(&holey).unwrap();
    let closed = load(&closed).unwrap();
    let sdf = MeshSdf::new(&holey.vertices, &holey.triangles).unwrap();
    let closed_sdf = MeshSdf::new(&closed.vertices, &closed.triangles).unwrap();
    let inside = Inside::new(&closed);
    let (lo, hi) = closed.bbox();
    let diag = (hi - lo).length();
    let mut rng = Rng(implicit_clip::SplitMix64(7));
    let (mut n, mut wrong) = (0usize, 0usize);
    while n < 10_000 {
        let p = rng.in_box(lo, hi);
        // away from both surfaces (they differ by the decimation)
        if closed_sdf.unsigned_distance(p) < 0.01 * diag || sdf.unsigned_distance(p) < 0.01 * diag {
            continue;
        }
        n += 1;
        if (sdf.value(p) < 0.0) != inside.contains(p) {
            wrong += 1;
        }
    }
    println!(
        "stanford-bunny.obj (holes): sign disagrees with the closed bunny at {wrong} of {n} points \
         farther than 1% of the diagonal from both"
    );
    assert!(wrong <= n / 100, "{wrong}");
}

// ------------------------------------------------------------------------------------------
// point clouds

fn sphere_cloud(n: usize) -> OrientedPoints {
    // Fibonacci sphere, exact normals
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let points: Vec<DVec3> = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            DVec3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect();
    OrientedPoints {
        normals: points.clone(),
        points,
    }
}

#[test]
fn imls_reconstructs_a_sphere() {
    let cloud = sphere_cloud(4000);
    let f = ImlsSurface::new(&cloud).unwrap();
    assert!(!f.flipped());
    let mut rng = Rng(implicit_clip::SplitMix64(8));
    let mut worst = 0.0f64;
    let mut worst_grad = 0.0f64;
    for _ in 0..2000 {
        let d = rng.direction();
        worst = worst.max(f.value(d).abs());
        let g = f.gradient(d).unwrap();
        worst_grad = worst_grad.max((g.normalize() - d).length());
        assert!(f.value(d * 0.9) < 0.0);
        assert!(f.value(d * 1.1) > 0.0);
        assert!(f.value(d * 0.3) < 0.0, "fallback inside");
        assert!(f.value(d * 1.5) > 0.0, "fallback outside");
    }
    println!(
        "IMLS sphere (4000 points, h = {:.4}): max |f| on the sphere {worst:.2e}, max normal \
         deviation {worst_grad:.2e}",
        f.h()
    );
    assert!(worst < 0.1 * f.h(), "{worst}");
    assert!(worst_grad < 0.05);
    assert!(f.value(DVec3::ZERO) < 0.0);
    assert!(f.value(DVec3::new(5.0, 1.0, 0.0)) > 0.0);
    let (lo, hi) = f.bbox();
    assert!(lo.cmple(DVec3::splat(-1.0)).all() && hi.cmpge(DVec3::ONE).all());
    // the analytic gradient matches central differences
    let p = DVec3::new(0.3, 0.8, -0.45);
    let e = 1e-6;
    let fd = DVec3::new(
        f.value(p + DVec3::X * e) - f.value(p - DVec3::X * e),
        f.value(p + DVec3::Y * e) - f.value(p - DVec3::Y * e),
        f.value(p + DVec3::Z * e) - f.value(p - DVec3::Z * e),
    ) / (2.0 * e);
    let g = f.gradient(p).unwrap();
    assert!(
        (g - fd).length() < 1e-5 * g.length().max(1.0),
        "{g} vs {fd}"
    );
    // inward normals are detected and reversed
    let inward = OrientedPoints {
        points: cloud.points.clone(),
        normals: cloud.normals.iter().map(|n| -*n).collect(),
    };
    let fi = ImlsSurface::new(&inward).unwrap();
    assert!(fi.flipped());
    assert!((fi.value(p) - f.value(p)).abs() < 1e-12);
}

/// Fraction of points `p_i -/+ delta n_i` classified inside / outside.
fn in_out_fractions(f: &ImlsSurface, cloud: &OrientedPoints, delta: f64) -> (f64, f64) {
    use rayon::prelude::*;
    let normals = f.normals();
    let (ins, outs) = cloud
        .points
        .par_iter()
        .zip(normals)
        .map(|(&p, &n)| {
            (
                usize::from(f.value(p - n * delta) < 0.0),
                usize::from(f.value(p + n * delta) > 0.0),
            )
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    let m = cloud.len() as f64;
    (ins as f64 / m, outs as f64 / m)
}

#[test]
fn gargoyle_in_out() {
    let Some(path) = shared("pointclouds/gargoyle.ply") else {
        return;
    };
    let t0 = Instant::now();
    let cloud = read_points(&path).unwrap();
    let read = t0.elapsed().as_secs_f64();
    assert_eq!(cloud.len(), 95_435);
    if let Some(xyz) = shared("pointclouds/gargoyle.xyz") {
        let c2 = read_points(&xyz).unwrap();
        assert_eq!(c2.len(), cloud.len());
        let worst = cloud
            .points
            .iter()
            .zip(&c2.points)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "ply vs xyz: {worst}");
    }
    let t1 = Instant::now();
    let f = ImlsSurface::new(&cloud).unwrap();
    let build = t1.elapsed().as_secs_f64();
    println!(
        "gargoyle: read {:.0} ms, build {:.0} ms, spacing {:.4}, h {:.4}, flipped {}",
        read * 1e3,
        build * 1e3,
        f.spacing(),
        f.h(),
        f.flipped()
    );
    for k in [0.25, 0.5, 1.0, 2.0] {
        let delta = k * f.spacing();
        let (fin, fout) = in_out_fractions(&f, &cloud, delta);
        println!(
            "gargoyle: pushed by {k} x spacing ({delta:.4}): inside {:.4} %, outside {:.4} %",
            fin * 100.0,
            fout * 100.0
        );
        // a quarter of the spacing is below the smoothing bias on the finest details
        if k >= 0.5 {
            assert!(fin > 0.99 && fout > 0.99, "delta {delta}: {fin} {fout}");
        }
    }
}

// ------------------------------------------------------------------------------------------
// readers never panic on damaged files

mod damaged {
    use implicit_clip::points::{parse_ply, parse_xyz};
    use proptest::prelude::*;
    use std::path::Path;

    fn valid_ply(binary: bool) -> Vec<u8> {
        let fmt = if binary {
            "binary_little_endian"
        } else {
            "ascii"
        };
        let mut b = format!(
            "ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty list uchar int l\nproperty double nx\n\
             property float ny\nproperty float nz\nend_header\n"
        )
        .into_bytes();
        for k in 0..3u8 {
            if binary {
                for v in [1.0f32, 2.0, f32::from(k)] {
                    b.extend(v.to_le_bytes());
                }
                b.push(1);
                b.extend(7i32.to_le_bytes());
                b.extend(0.0f64.to_le_bytes());
                b.extend(1.0f32.to_le_bytes());
                b.extend(0.0f32.to_le_bytes());
            } else {
                b.extend(format!("1 2 {k} 1 7 0 1 0\n").into_bytes());
            }
        }
        b
    }

    proptest! {
        #[test]
        fn mutated_files_give_errors_not_panics(
            binary in any::<bool>(),
            edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..6),
            cut in any::<usize>(),
        ) {
            let mut b = valid_ply(binary);
            prop_assert_eq!(parse_ply(Path::new("v.ply"), &b).map(|c| c.len()), Ok(3));
            for (at, byte) in edits {
                let n = b.len();
                b[at % n] = byte;
            }
            let n = b.len();
            b.truncate(cut % (n + 1));
            let _ = parse_ply(Path::new("v.ply"), &b);
            let _ = parse_xyz(Path::new("v.xyz"), &b);
        }
    }
}

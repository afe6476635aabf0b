//! Validity suite for `delaunay3`: random, lattice, co-spherical, duplicate and error inputs.
//!
//! Every successful build is checked with [`Triangulation::validate`] (the exhaustive exact
//! check: orientation, mutual neighbours, empty perturbed circumspheres, hull convexity, every
//! non-duplicate point a vertex, Euler characteristic), plus the geometric and combinatorial
//! checks of each test. The symbolic perturbation is by input index, so the triangulation of a
//! given input must not depend on the insertion order (seed) or the number of threads: most tests
//! compare the sorted tetrahedra of several builds.

use delaunay3::{BuildError, BuildOptions, Triangulation, VoronoiCell, INF};
use geom_predicates::{orient3d, InputError, Sign};
use glam::DVec3;
use std::collections::{BTreeSet, HashMap};

// ---------------------------------------------------------------------------------- helpers

/// splitmix64: deterministic test data without extra dependencies.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed)
    }
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    fn point(&mut self) -> DVec3 {
        DVec3::new(self.f64(), self.f64(), self.f64())
    }
}

fn shuffle<T>(v: &mut [T], seed: u64) {
    let mut r = Rng::new(seed);
    for i in (1..v.len()).rev() {
        let j = r.below(i + 1);
        v.swap(i, j);
    }
}

fn random_points(n: usize, seed: u64) -> Vec<DVec3> {
    let mut r = Rng::new(seed);
    (0..n).map(|_| r.point()).collect()
}

fn opts(threads: usize, seed: u64) -> BuildOptions {
    BuildOptions { threads, seed }
}

/// Builds and validates (with a message naming the configuration).
fn build_valid(pts: &[DVec3], threads: usize, seed: u64) -> Triangulation {
    let t = Triangulation::from_slice(pts, &opts(threads, seed))
        .unwrap_or_else(|e| panic!("build (threads {threads}, seed {seed}) failed: {e}"));
    if let Err(e) = t.validate() {
        panic!("threads {threads}, seed {seed}: {e}");
    }
    t
}

/// The finite tetrahedra as sorted vertex quadruples, sorted.
fn tet_set(t: &Triangulation) -> Vec<[u32; 4]> {
    let mut v: Vec<[u32; 4]> = t
        .finite_tets()
        .map(|mut q| {
            q.sort_unstable();
            q
        })
        .collect();
    v.sort_unstable();
    v
}

/// Builds `pts` with every configuration, validates each, and checks that all give the same
/// tetrahedra as `base`.
fn assert_invariant(pts: &[DVec3], base: &Triangulation, configs: &[(usize, u64)]) {
    let want = tet_set(base);
    for &(threads, seed) in configs {
        let t = build_valid(pts, threads, seed);
        assert_eq!(
            t.num_finite_tets(),
            base.num_finite_tets(),
            "threads {threads}, seed {seed}: different number of tetrahedra"
        );
        assert!(
            tet_set(&t) == want,
            "threads {threads}, seed {seed}: different tetrahedra"
        );
        assert_eq!(t.duplicates(), base.duplicates());
    }
}

fn det(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    a.dot(b.cross(c))
}

fn tet_volume(p: &[DVec3], q: [u32; 4]) -> f64 {
    let a = p[q[0] as usize];
    det(
        p[q[1] as usize] - a,
        p[q[2] as usize] - a,
        p[q[3] as usize] - a,
    ) / 6.0
}

/// Sum of the (signed) volumes of the finite tetrahedra, in f64.
fn total_volume(t: &Triangulation) -> f64 {
    let p = t.points();
    t.finite_tets().map(|q| tet_volume(p, q)).sum()
}

fn bbox_volume(pts: &[DVec3]) -> f64 {
    let lo = pts
        .iter()
        .fold(DVec3::splat(f64::INFINITY), |a, &b| a.min(b));
    let hi = pts
        .iter()
        .fold(DVec3::splat(f64::NEG_INFINITY), |a, &b| a.max(b));
    let d = hi - lo;
    d.x * d.y * d.z
}

fn assert_rel_eq(got: f64, want: f64, tol: f64, what: &str) {
    let rel = (got - want).abs() / want.abs();
    assert!(
        rel <= tol,
        "{what}: got {got}, want {want} (relative error {rel:e} > {tol:e})"
    );
}

/// Integer lattice points `(a, b, c)` in `[0, 2m]^3` passing `keep`, scaled by `s`.
fn lattice(m: i32, s: f64, keep: impl Fn(i32, i32, i32) -> bool) -> Vec<DVec3> {
    let mut v = Vec::new();
    for a in 0..=2 * m {
        for b in 0..=2 * m {
            for c in 0..=2 * m {
                if keep(a, b, c) {
                    v.push(DVec3::new(a as f64 * s, b as f64 * s, c as f64 * s));
                }
            }
        }
    }
    v
}

/// Cubic grid `{0..k}^3`, scaled by `s` (`s` applied to the integer, one rounding).
fn cubic_grid(k: i32, s: f64) -> Vec<DVec3> {
    let mut v = Vec::new();
    for i in 0..k {
        for j in 0..k {
            for l in 0..k {
                v.push(DVec3::new(i as f64 * s, j as f64 * s, l as f64 * s));
            }
        }
    }
    v
}

/// BCC lattice on `[0, m]^3` with unit cubes: the cube corners and centres, each coordinate
/// `(integer / 2) * s`, i.e. the half-integer points with all-even or all-odd doubled
/// coordinates. Every corner of the box is included, so the hull is the box.
fn bcc(m: i32, s: f64) -> Vec<DVec3> {
    lattice(m, 0.5 * s, |a, b, c| {
        (a % 2 == 0 && b % 2 == 0 && c % 2 == 0) || (a % 2 == 1 && b % 2 == 1 && c % 2 == 1)
    })
}

/// FCC lattice on `[0, m]^3`: cube corners and face centres (doubled coordinates with an even
/// sum). Every corner of the box is included, so the hull is the box.
fn fcc(m: i32) -> Vec<DVec3> {
    lattice(m, 0.5, |a, b, c| (a + b + c) % 2 == 0)
}

// ------------------------------------------------------------------------ 1. random points

/// 10^5 uniform random points: valid sequentially and with 2 threads, 6.5n..6.9n tetrahedra,
/// identical tetrahedra for threads 1/2 and two seeds, volume = hull volume (close to 1).
#[test]
fn random_1e5_valid_and_invariant() {
    let n = 100_000;
    let pts = random_points(n, 1);
    let t = build_valid(&pts, 1, 0);
    let nt = t.num_finite_tets();
    assert!(
        (6.5 * n as f64..=6.9 * n as f64).contains(&(nt as f64)),
        "{nt} finite tetrahedra for {n} points ({:.3} n)",
        nt as f64 / n as f64
    );
    assert_eq!(t.num_distinct(), n);
    assert!(t.duplicates().is_empty());
    assert_eq!(t.finite_tets().count(), nt);
    // the hull of 10^5 uniform points fills the cube up to a thin shell
    let vol = total_volume(&t);
    assert!(vol > 0.99 && vol < 1.0, "volume {vol}");
    let par = build_valid(&pts, 2, 0);
    assert!(
        par.stats().parallel_inserted > 0,
        "threads = 2 did not use the parallel phase: {:?}",
        par.stats()
    );
    assert!(tet_set(&par) == tet_set(&t), "threads 2 differs");
    assert_invariant(&pts, &t, &[(1, 12345), (2, 987_654_321)]);
}

// --------------------------------------------------------------------------- 2. cubic grid

/// Integer cubic grid 28^3 (21952 points: large enough for the parallel phase with 2 threads;
/// the lattice fast path), shuffled: valid, volume = box, invariant.
#[test]
fn cubic_grid_integer() {
    let mut g = cubic_grid(28, 1.0);
    shuffle(&mut g, 2);
    let t = build_valid(&g, 1, 0);
    assert_rel_eq(total_volume(&t), 27f64.powi(3), 1e-9, "grid 28^3 volume");
    assert_rel_eq(total_volume(&t), bbox_volume(&g), 1e-9, "grid 28^3 volume");
    assert_eq!(t.num_distinct(), g.len());
    assert_invariant(&g, &t, &[(2, 0), (1, 77)]);
}

/// Cubic grid 20^3 scaled by 1/64 (exact, lattice fast path with a power-of-two scale),
/// shuffled: valid, volume = box, invariant.
#[test]
fn cubic_grid_scaled_1_64() {
    let mut g = cubic_grid(20, 1.0 / 64.0);
    shuffle(&mut g, 3);
    let t = build_valid(&g, 1, 5);
    assert_rel_eq(total_volume(&t), (19.0f64 / 64.0).powi(3), 1e-9, "grid /64");
    assert_invariant(&g, &t, &[(2, 5), (1, 6), (2, 7)]);
}

/// Cubic grid 26^3 with spacing 0.1 (not exact: nearly, not exactly, co-spherical; exact
/// expansions decide; 17576 points, so the parallel phase runs on it), shuffled: valid,
/// volume = box, invariant.
#[test]
fn cubic_grid_near_degenerate_0_1() {
    let mut g = cubic_grid(26, 0.1);
    shuffle(&mut g, 4);
    let t = build_valid(&g, 1, 1);
    assert_rel_eq(total_volume(&t), bbox_volume(&g), 1e-9, "grid *0.1");
    assert_invariant(&g, &t, &[(2, 2)]);
}

// ------------------------------------------------------------------------ 3. BCC and FCC

/// BCC lattice (2 x ~15^3 points), shuffled: valid, volume = box, invariant. (BCC is not
/// degenerate in the interior, every Voronoi vertex has degree 4, but its boundary faces are
/// degenerate square grids.)
#[test]
fn bcc_lattice_valid_volume_invariant() {
    // corners 16^3 + centres 15^3 = 7471 points
    let mut p = bcc(15, 1.0);
    shuffle(&mut p, 5);
    assert_eq!(p.len(), 16 * 16 * 16 + 15 * 15 * 15);
    let t = build_valid(&p, 1, 0);
    assert_rel_eq(total_volume(&t), 15f64.powi(3), 1e-9, "BCC volume");
    assert_invariant(&p, &t, &[(2, 0), (1, 31), (2, 32)]);

    // larger, for the parallel phase: 23^3 + 22^3 = 22815 points
    let mut p = bcc(22, 1.0);
    shuffle(&mut p, 6);
    let t = build_valid(&p, 2, 1);
    assert_rel_eq(total_volume(&t), 22f64.powi(3), 1e-9, "BCC 22 volume");
    assert_invariant(&p, &t, &[(1, 1), (2, 3)]);
}

/// FCC lattice (corners + face centres), shuffled: every octahedral hole has 6 co-spherical
/// points, so the perturbation decides; valid, volume = box, invariant.
#[test]
fn fcc_lattice_valid_volume_invariant() {
    let mut p = fcc(12); // 25^3 / 2 rounded up = 7813 points
    shuffle(&mut p, 7);
    assert_eq!(p.len(), (25 * 25 * 25usize).div_ceil(2));
    let t = build_valid(&p, 1, 0);
    assert_rel_eq(total_volume(&t), 12f64.powi(3), 1e-9, "FCC volume");
    assert_invariant(&p, &t, &[(2, 0), (1, 41), (2, 42)]);
}

/// BCC with coordinates i / 62 (not representable: nearly co-spherical, rounding decides, exact
/// expansions, no lattice fast path): valid, volume = box, invariant.
#[test]
fn bcc_near_degenerate_i_over_62() {
    // doubled coordinates a in 0..=30, point a / 62
    let mut p = lattice(15, 1.0, |a, b, c| {
        (a % 2 == 0 && b % 2 == 0 && c % 2 == 0) || (a % 2 == 1 && b % 2 == 1 && c % 2 == 1)
    });
    for q in p.iter_mut() {
        *q = DVec3::new(q.x / 62.0, q.y / 62.0, q.z / 62.0);
    }
    shuffle(&mut p, 8);
    let t = build_valid(&p, 1, 0);
    assert_rel_eq(total_volume(&t), bbox_volume(&p), 1e-9, "BCC /62 volume");
    assert_invariant(&p, &t, &[(2, 0), (1, 9)]);
}

// ------------------------------------------------------------------- 4. co-spherical input

/// All integer points on x^2 + y^2 + z^2 = 174929 (10320 points; the largest count for r <= 200
/// is 4368, at r^2 = 38246, so a larger sphere is used): every point is a hull vertex.
#[test]
fn cospherical_lattice_points() {
    const R2: i64 = 174_929;
    let r = (R2 as f64).sqrt() as i64 + 1;
    let mut p = Vec::new();
    for x in -r..=r {
        for y in -r..=r {
            let rest = R2 - x * x - y * y;
            if rest < 0 {
                continue;
            }
            let z = (rest as f64).sqrt().round() as i64;
            if z * z == rest {
                p.push(DVec3::new(x as f64, y as f64, z as f64));
                if z != 0 {
                    p.push(DVec3::new(x as f64, y as f64, -z as f64));
                }
            }
        }
    }
    assert_eq!(p.len(), 10_320);
    assert!(p.len() >= 10_000);
    shuffle(&mut p, 9);
    let t = build_valid(&p, 1, 0);
    assert!(t.duplicates().is_empty());
    assert_eq!(t.num_distinct(), p.len());
    for v in 0..p.len() as u32 {
        assert!(t.is_vertex(v));
        assert!(
            t.is_hull_vertex(v),
            "point {v} {:?} is not on the hull",
            p[v as usize]
        );
    }
    let mut nb = Vec::new();
    for v in 0..p.len() as u32 {
        nb.clear();
        assert!(t.vertex_neighbors(v, &mut nb), "vertex {v} interior");
    }
    assert_invariant(&p, &t, &[(2, 3)]);
}

// ---------------------------------------------------------------------------- 5. duplicates

/// 2000 random points, each present 3 times (exact copies), shuffled; plus a -0.0 / +0.0 pair.
#[test]
fn many_duplicates() {
    let base = random_points(2000, 10);
    let mut p: Vec<DVec3> = base.iter().flat_map(|&q| [q, q, q]).collect();
    shuffle(&mut p, 11);
    for (threads, seed) in [(1, 0), (2, 1), (1, 2)] {
        let t = build_valid(&p, threads, seed);
        assert_eq!(t.num_distinct(), 2000);
        assert_eq!(t.duplicates().len(), 4000);
        let mut is_dup = vec![false; p.len()];
        for d in t.duplicates() {
            assert_eq!(p[d.index as usize], p[d.of as usize]);
            assert_ne!(d.index, d.of);
            assert!(t.is_vertex(d.of), "duplicate {d:?} points at a non-vertex");
            assert!(!t.is_vertex(d.index));
            assert!(!is_dup[d.index as usize], "{d:?} listed twice");
            is_dup[d.index as usize] = true;
        }
        assert!(t.duplicates().windows(2).all(|w| w[0].index < w[1].index));
        // exactly one vertex per group of three
        let mut groups: HashMap<[u64; 3], Vec<u32>> = HashMap::new();
        for (i, q) in p.iter().enumerate() {
            groups
                .entry([q.x.to_bits(), q.y.to_bits(), q.z.to_bits()])
                .or_default()
                .push(i as u32);
        }
        assert_eq!(groups.len(), 2000);
        for g in groups.values() {
            assert_eq!(g.len(), 3);
            assert_eq!(g.iter().filter(|&&i| t.is_vertex(i)).count(), 1);
        }
        // the same tetrahedra up to the choice of representative (general position)
        let canon = |i: u32| {
            let q = p[i as usize];
            groups[&[q.x.to_bits(), q.y.to_bits(), q.z.to_bits()]][0]
        };
        let mut tets: Vec<[u32; 4]> = t
            .finite_tets()
            .map(|q| {
                let mut c = q.map(canon);
                c.sort_unstable();
                c
            })
            .collect();
        tets.sort_unstable();
        let mut want: Vec<[u32; 4]> = tet_set(&build_valid(&base, 1, 0))
            .into_iter()
            .map(|q| {
                let mut c = q.map(|i| {
                    let b = base[i as usize];
                    groups[&[b.x.to_bits(), b.y.to_bits(), b.z.to_bits()]][0]
                });
                c.sort_unstable();
                c
            })
            .collect();
        want.sort_unstable();
        assert!(
            tets == want,
            "threads {threads}, seed {seed}: differs from the dedup'ed build"
        );
    }

    // -0.0 and +0.0 are the same coordinate
    let mut p = random_points(20, 12);
    p.push(DVec3::new(0.0, 0.5, -0.0));
    p.push(DVec3::new(-0.0, 0.5, 0.0));
    let t = build_valid(&p, 1, 0);
    assert_eq!(t.num_distinct(), 21);
    assert_eq!(t.duplicates().len(), 1);
}

// ------------------------------------------------------------------ 6. 9-point symmetric sets

/// Two symmetric 9-point sets.
///
/// (a) The octahedron (+-1,0,0), (0,+-1,0), (0,0,+-1), the origin, and (0,0,+-2) (symmetry group
/// D4h). The Delaunay triangulation is unique (no 5 co-spherical points): the 8 tetrahedra from
/// the origin to the octahedron's faces, and above and below the octahedron the 4 tetrahedra
/// (e_i, e_j, e_3, 2 e_3) filling the space up to the bipyramid: 16 in all, volume 8/3.
///
/// (b) The cube corners (+-1,+-1,+-1) and the origin (Oh): all corners are co-spherical about the
/// origin, so every tetrahedron has the origin as a vertex and the perturbation picks one
/// diagonal per square face: 12 tetrahedra, volume 8, and the same choice for every seed.
#[test]
fn nine_point_symmetric_sets() {
    let v = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let a = vec![
        v(1., 0., 0.),
        v(-1., 0., 0.),
        v(0., 1., 0.),
        v(0., -1., 0.),
        v(0., 0., 1.),
        v(0., 0., -1.),
        v(0., 0., 0.),
        v(0., 0., 2.),
        v(0., 0., -2.),
    ];
    let t = build_valid(&a, 1, 0);
    assert_eq!(t.num_finite_tets(), 16);
    assert_rel_eq(total_volume(&t), 8.0 / 3.0, 1e-12, "bipyramid volume");
    let origin = 6;
    assert_eq!(t.finite_tets().filter(|q| q.contains(&origin)).count(), 8);
    for q in t.finite_tets() {
        if !q.contains(&origin) {
            // the shell tetrahedra contain the axis edge (0,0,1)-(0,0,2) or its mirror
            assert!((q.contains(&4) && q.contains(&7)) || (q.contains(&5) && q.contains(&8)));
        }
    }
    assert!(!t.is_hull_vertex(origin) && !t.is_hull_vertex(4) && !t.is_hull_vertex(5));
    let seeds: Vec<(usize, u64)> = (1..20).map(|s| (1 + s % 2, s as u64)).collect();
    assert_invariant(&a, &t, &seeds);

    let mut b = vec![v(0., 0., 0.)];
    for x in [-1., 1.] {
        for y in [-1., 1.] {
            for z in [-1., 1.] {
                b.push(v(x, y, z));
            }
        }
    }
    let t = build_valid(&b, 1, 0);
    assert_eq!(t.num_finite_tets(), 12);
    assert!(t.finite_tets().all(|q| q.contains(&0)));
    assert_rel_eq(total_volume(&t), 8.0, 1e-12, "cube volume");
    assert!(!t.is_hull_vertex(0));
    assert!((1..9).all(|v| t.is_hull_vertex(v)));
    assert_invariant(&b, &t, &seeds);
}

// -------------------------------------------------------------------------------- 7. errors

#[test]
fn build_errors() {
    let o = BuildOptions::default();
    let v = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let err = |p: Vec<DVec3>| Triangulation::build(p, &o).err();
    assert_eq!(
        err(vec![]),
        Some(BuildError::TooFewDistinct { distinct: 0 })
    );
    assert_eq!(
        err(vec![v(0., 0., 0.)]),
        Some(BuildError::TooFewDistinct { distinct: 1 })
    );
    assert_eq!(
        err(vec![v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.)]),
        Some(BuildError::TooFewDistinct { distinct: 3 })
    );
    assert_eq!(
        err(vec![v(1., 2., 3.); 1000]),
        Some(BuildError::TooFewDistinct { distinct: 1 })
    );
    // 3 distinct (non-collinear) points, many copies
    let mut p = Vec::new();
    for i in 0..300 {
        p.push([v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.)][i % 3]);
    }
    assert_eq!(err(p), Some(BuildError::TooFewDistinct { distinct: 3 }));
    // 2 distinct, many copies
    let p: Vec<DVec3> = (0..50).map(|i| v((i % 2) as f64, 0., 0.)).collect();
    assert_eq!(err(p), Some(BuildError::TooFewDistinct { distinct: 2 }));
    // collinear: 3 distinct points on a line is still "too few"
    assert_eq!(
        err(vec![v(0., 0., 0.), v(1., 2., 3.), v(2., 4., 6.)]),
        Some(BuildError::TooFewDistinct { distinct: 3 })
    );
    let line: Vec<DVec3> = (0..100)
        .map(|i| v(i as f64, 2.0 * i as f64 - 7.0, -3.0 * i as f64 + 1.0))
        .collect();
    assert_eq!(err(line.clone()), Some(BuildError::AllCollinear));
    let mut line2 = line.clone();
    line2.extend_from_slice(&line);
    shuffle(&mut line2, 13);
    assert_eq!(err(line2), Some(BuildError::AllCollinear));
    // axis-parallel line
    let line3: Vec<DVec3> = (0..10).map(|i| v(0.5, i as f64 * 0.25, 3.0)).collect();
    assert_eq!(err(line3), Some(BuildError::AllCollinear));
    // coplanar: a 2D grid, and a tilted exact plane x + y - z = 0
    let mut grid = Vec::new();
    let mut tilted = Vec::new();
    for i in 0..20 {
        for j in 0..20 {
            grid.push(v(i as f64, j as f64, 0.0));
            tilted.push(v(i as f64, j as f64, (i + j) as f64));
        }
    }
    assert_eq!(err(grid.clone()), Some(BuildError::AllCoplanar));
    assert_eq!(err(tilted), Some(BuildError::AllCoplanar));
    // four coplanar points
    assert_eq!(
        err(vec![
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(0., 1., 0.),
            v(1., 1., 0.)
        ]),
        Some(BuildError::AllCoplanar)
    );
    // threads = 2 and other seeds give the same errors
    for s in 0..4 {
        assert_eq!(
            Triangulation::from_slice(&grid, &opts(2, s)).err(),
            Some(BuildError::AllCoplanar)
        );
        assert_eq!(
            Triangulation::from_slice(&line, &opts(2, s)).err(),
            Some(BuildError::AllCollinear)
        );
    }

    // invalid coordinates: the lowest bad index, its first bad axis, the right error
    let good = random_points(50, 14);
    let with = |i: usize, axis: usize, x: f64| {
        let mut p = good.clone();
        let mut a = p[i].to_array();
        a[axis] = x;
        p[i] = DVec3::from_array(a);
        p
    };
    let inv = |index, axis, error| Some(BuildError::InvalidCoordinate { index, axis, error });
    assert_eq!(err(with(5, 1, f64::NAN)), inv(5, 1, InputError::NaN));
    assert_eq!(err(with(0, 0, f64::NAN)), inv(0, 0, InputError::NaN));
    assert_eq!(
        err(with(49, 2, f64::INFINITY)),
        inv(49, 2, InputError::Infinite(f64::INFINITY))
    );
    assert_eq!(
        err(with(17, 0, f64::NEG_INFINITY)),
        inv(17, 0, InputError::Infinite(f64::NEG_INFINITY))
    );
    assert_eq!(
        err(with(33, 2, 1e300)),
        inv(33, 2, InputError::TooLarge(1e300))
    );
    assert_eq!(
        err(with(33, 1, -1e300)),
        inv(33, 1, InputError::TooLarge(-1e300))
    );
    assert_eq!(
        err(with(8, 2, 1e-300)),
        inv(8, 2, InputError::TooSmall(1e-300))
    );
    // several bad points: the lowest index wins; within a point, the lowest axis
    let mut p = with(40, 0, f64::NAN);
    p[12] = v(0.5, f64::INFINITY, f64::NAN);
    p[30] = v(1e300, 0.5, 0.5);
    assert_eq!(
        err(p.clone()),
        inv(12, 1, InputError::Infinite(f64::INFINITY))
    );
    assert_eq!(
        Triangulation::from_slice(&p, &opts(2, 3)).err(),
        inv(12, 1, InputError::Infinite(f64::INFINITY))
    );
    // invalid coordinates are reported before "too few points"
    assert_eq!(err(vec![v(f64::NAN, 0., 0.)]), inv(0, 0, InputError::NaN));
    // admissible extremes are accepted
    let mut p = good.clone();
    p.push(v(0.0, -0.0, 0.0));
    p.push(v(1e-30, 0.5, 0.5));
    build_valid(&p, 1, 0);

    // rebuild reports the same errors, and the triangulation is usable afterwards
    let mut t = build_valid(&good, 1, 0);
    let want = tet_set(&t);
    assert_eq!(
        t.rebuild(&with(7, 2, f64::NAN)).err(),
        inv(7, 2, InputError::NaN)
    );
    assert_eq!(
        t.rebuild(&grid[..good.len()]).err(),
        Some(BuildError::AllCoplanar)
    );
    assert_eq!(
        t.rebuild(&vec![v(1., 1., 1.); good.len()]).err(),
        Some(BuildError::TooFewDistinct { distinct: 1 })
    );
    assert_eq!(
        t.rebuild(&[]).err(),
        Some(BuildError::TooFewDistinct { distinct: 0 })
    );
    t.rebuild(&good).unwrap();
    t.validate().unwrap();
    assert!(tet_set(&t) == want);
}

// ------------------------------------------------------------------------ 8. Voronoi cells

/// Volume of a bounded cell by the divergence theorem: fan triangles of every face coned to the
/// site (faces counter-clockwise from outside give positive volumes).
fn cell_volume(cell: &VoronoiCell, site: DVec3) -> f64 {
    let mut v = 0.0;
    for f in &cell.faces {
        let q = |i: usize| cell.vertices[f.vertices[i] as usize] - site;
        for i in 1..f.vertices.len().saturating_sub(1) {
            v += det(q(0), q(i), q(i + 1)) / 6.0;
        }
    }
    v
}

/// Twice the area vector of a face polygon (Newell).
fn face_normal(cell: &VoronoiCell, f: &delaunay3::VoronoiFace) -> DVec3 {
    let q = |i: usize| cell.vertices[f.vertices[i] as usize];
    let mut n = DVec3::ZERO;
    for i in 1..f.vertices.len().saturating_sub(1) {
        n += (q(i) - q(0)).cross(q(i + 1) - q(0));
    }
    n
}

fn key(p: DVec3) -> [i64; 3] {
    [
        (p.x * 1e9).round() as i64,
        (p.y * 1e9).round() as i64,
        (p.z * 1e9).round() as i64,
    ]
}

/// Checks a bounded cell: every vertex is a circumcentre equidistant to the site and (for face
/// vertices) the neighbour, face normals point from the site to the neighbour. Returns the
/// geometric faces (neighbour, distinct vertex count) with non-zero area and the distinct cell
/// vertices.
fn check_cell(t: &Triangulation, v: u32) -> (VoronoiCell, Vec<(u32, usize)>, BTreeSet<[i64; 3]>) {
    let p = t.points();
    let cell = t.voronoi_cell(v).expect("vertex");
    assert_eq!(cell.site, v);
    assert!(cell.bounded);
    let s = p[v as usize];
    let mut nb = Vec::new();
    t.vertex_neighbors(v, &mut nb);
    nb.sort_unstable();
    let mut fnb: Vec<u32> = cell.faces.iter().map(|f| f.neighbor).collect();
    fnb.sort_unstable();
    assert_eq!(fnb, nb, "one face per Delaunay neighbour");
    assert_eq!(cell.vertices.len(), cell.tets.len());
    for (c, &tt) in cell.vertices.iter().zip(&cell.tets) {
        assert!(t.tet(tt).contains(&v) && !t.is_infinite(tt));
        for &w in &t.tet(tt) {
            let d = (p[w as usize] - *c).length() - (s - *c).length();
            assert!(d.abs() < 1e-9, "circumcentre not equidistant");
        }
    }
    let mut geo = Vec::new();
    for f in &cell.faces {
        assert!(f.bounded);
        assert!(f.vertices.len() >= 3);
        let w = p[f.neighbor as usize];
        for &i in &f.vertices {
            let c = cell.vertices[i as usize];
            assert!(
                ((c - s).length() - (c - w).length()).abs() < 1e-9,
                "not on the bisector"
            );
        }
        let n = face_normal(&cell, f);
        if n.length() > 1e-9 {
            let d = w - s;
            assert!(
                n.dot(d) > 0.999 * n.length() * d.length(),
                "face to {} is not counter-clockwise from outside",
                f.neighbor
            );
            let distinct: BTreeSet<[i64; 3]> = f
                .vertices
                .iter()
                .map(|&i| key(cell.vertices[i as usize]))
                .collect();
            geo.push((f.neighbor, distinct.len()));
        }
    }
    let verts = cell.vertices.iter().map(|&c| key(c)).collect();
    (cell, geo, verts)
}

#[test]
fn voronoi_cells_bcc_and_cubic() {
    // BCC, unit cubes: the cell is a truncated octahedron (8 hexagons, 6 squares, 24 vertices)
    // of volume 1/2
    let mut p = bcc(6, 1.0);
    shuffle(&mut p, 15);
    let t = build_valid(&p, 1, 0);
    let mut interior = 0;
    for v in 0..p.len() as u32 {
        let q = p[v as usize];
        let cell = t.voronoi_cell(v).unwrap();
        assert_eq!(cell.bounded, !t.is_hull_vertex(v));
        if !cell.bounded {
            assert!(cell.faces.iter().any(|f| !f.bounded));
            continue;
        }
        if q.min_element() < 1.5 || q.max_element() > 4.5 {
            continue; // near the (degenerate) boundary
        }
        interior += 1;
        let (cell, geo, verts) = check_cell(&t, v);
        assert_eq!(verts.len(), 24, "truncated octahedron vertices at {q:?}");
        assert_eq!(geo.len(), 14, "faces at {q:?}");
        let hex = geo.iter().filter(|g| g.1 == 6).count();
        let sq = geo.iter().filter(|g| g.1 == 4).count();
        assert_eq!((hex, sq), (8, 6), "face shapes at {q:?}");
        for &(w, k) in &geo {
            let d = (p[w as usize] - q).length();
            let want = if k == 6 { 0.75f64.sqrt() } else { 1.0 };
            assert!((d - want).abs() < 1e-12);
        }
        assert_rel_eq(cell_volume(&cell, q), 0.5, 1e-9, "BCC cell volume");
    }
    assert!(interior > 50, "{interior}");

    // cubic grid, unit spacing: the cell is the unit cube about the site
    let mut g = cubic_grid(7, 1.0);
    shuffle(&mut g, 16);
    let t = build_valid(&g, 1, 0);
    let mut interior = 0;
    for v in 0..g.len() as u32 {
        let q = g[v as usize];
        let cell = t.voronoi_cell(v).unwrap();
        assert_eq!(cell.bounded, !t.is_hull_vertex(v));
        let on_boundary = q.min_element() == 0.0 || q.max_element() == 6.0;
        assert_eq!(cell.bounded, !on_boundary, "{q:?}");
        if !cell.bounded {
            continue;
        }
        interior += 1;
        let (cell, geo, verts) = check_cell(&t, v);
        let corners: BTreeSet<[i64; 3]> = (0..8)
            .map(|k| {
                let d = DVec3::new(
                    if k & 1 == 0 { -0.5 } else { 0.5 },
                    if k & 2 == 0 { -0.5 } else { 0.5 },
                    if k & 4 == 0 { -0.5 } else { 0.5 },
                );
                key(q + d)
            })
            .collect();
        assert_eq!(verts, corners, "cube cell at {q:?}");
        // the 6 axis neighbours carry the square faces; diagonal ones degenerate to zero area
        assert_eq!(geo.len(), 6, "{q:?}: {geo:?}");
        for &(w, k) in &geo {
            assert_eq!(k, 4);
            assert_eq!((g[w as usize] - q).length(), 1.0);
        }
        assert_rel_eq(cell_volume(&cell, q), 1.0, 1e-9, "cube cell volume");
    }
    assert_eq!(interior, 125);
    // duplicates have no cell
    let mut d = g.clone();
    d.push(g[0]);
    let t = build_valid(&d, 1, 0);
    assert!(t.voronoi_cell(g.len() as u32).is_none());
}

/// Random points: every bounded cell passes `check_cell` (equidistance, face orientation) and
/// has a positive volume; the unbounded cells are exactly those of the hull sites. The cells
/// that lie inside the unit cube have disjoint interiors: their volumes sum to at most 1 (and
/// they cover most of it).
#[test]
fn voronoi_cells_random() {
    let p = random_points(3000, 17);
    let t = build_valid(&p, 1, 0);
    let mut sum = 0.0;
    for v in 0..p.len() as u32 {
        let cell = t.voronoi_cell(v).unwrap();
        assert_eq!(cell.bounded, !t.is_hull_vertex(v));
        if cell.bounded {
            let (cell, _, _) = check_cell(&t, v);
            let vol = cell_volume(&cell, p[v as usize]);
            assert!(vol > 0.0);
            let inside = cell
                .vertices
                .iter()
                .all(|c| c.min_element() >= 0.0 && c.max_element() <= 1.0);
            if inside {
                sum += vol;
            }
        } else {
            // unbounded faces are open chains; at least one face is unbounded
            assert!(cell.faces.iter().any(|f| !f.bounded));
        }
    }
    assert!(sum > 0.5 && sum <= 1.0 + 1e-9, "{sum}");
}

// ------------------------------------------------------------------------------ 9. rebuild

#[test]
fn rebuild_matches_fresh_build() {
    let p = random_points(30_000, 18);
    for threads in [1, 2] {
        let mut t = build_valid(&p, threads, 3);
        let moved: Vec<DVec3> = p.iter().map(|&x| x * 0.99 + DVec3::splat(0.005)).collect();
        t.rebuild(&moved).unwrap();
        t.validate().unwrap();
        let fresh = build_valid(&moved, threads, 3);
        assert!(tet_set(&t) == tet_set(&fresh), "threads {threads}");
        assert_eq!(t.points(), &moved[..]);
        // a second move
        let moved2: Vec<DVec3> = moved
            .iter()
            .map(|&x| x * 0.99 + DVec3::splat(0.005))
            .collect();
        t.rebuild(&moved2).unwrap();
        t.validate().unwrap();
        assert!(tet_set(&t) == tet_set(&build_valid(&moved2, 1, 0)));
        // a different number of points (new insertion order)
        let fewer = random_points(10_000, 19);
        t.rebuild(&fewer).unwrap();
        t.validate().unwrap();
        assert!(tet_set(&t) == tet_set(&build_valid(&fewer, 1, 9)));
        // same count, degenerate input with duplicates (a grid, shuffled, each twice)
        let mut g: Vec<DVec3> = cubic_grid(18, 0.25)
            .into_iter()
            .flat_map(|q| [q, q])
            .collect();
        g.truncate(fewer.len());
        shuffle(&mut g, 20);
        t.rebuild(&g).unwrap();
        t.validate().unwrap();
        let fresh = build_valid(&g, 1, 4);
        assert_eq!(t.num_distinct(), fresh.num_distinct());
        // back to random points
        t.rebuild(&fewer).unwrap();
        t.validate().unwrap();
        assert!(tet_set(&t) == tet_set(&build_valid(&fewer, 2, 9)));
    }
}

// --------------------------------------------------------------------- 10. adjacency, edges

fn check_graph(t: &Triangulation) {
    let n = t.num_points();
    let adj = t.adjacency();
    assert_eq!(adj.offsets.len(), n + 1);
    assert_eq!(adj.offsets[0], 0);
    assert_eq!(*adj.offsets.last().unwrap() as usize, adj.neighbors.len());
    let mut nb = Vec::new();
    for v in 0..n as u32 {
        let l = adj.of(v);
        assert!(l.windows(2).all(|w| w[0] < w[1]), "not sorted/unique");
        assert!(!l.contains(&v));
        if !t.is_vertex(v) {
            assert!(l.is_empty(), "duplicate {v} has neighbours");
            continue;
        }
        for &w in l {
            assert!(
                adj.of(w).binary_search(&v).is_ok(),
                "not symmetric: {v} {w}"
            );
        }
        nb.clear();
        let hull = t.vertex_neighbors(v, &mut nb);
        assert_eq!(hull, t.is_hull_vertex(v));
        nb.sort_unstable();
        assert_eq!(nb, l);
    }
    // edges of the finite tetrahedra
    let mut want = BTreeSet::new();
    let mut faces = BTreeSet::new();
    for q in t.finite_tets() {
        for i in 0..4 {
            for j in i + 1..4 {
                want.insert([q[i].min(q[j]), q[i].max(q[j])]);
            }
            let mut f: Vec<u32> = (0..4).filter(|&k| k != i).map(|k| q[k]).collect();
            f.sort_unstable();
            faces.insert([f[0], f[1], f[2]]);
        }
    }
    let edges = t.edges();
    assert!(
        edges.windows(2).all(|w| w[0] < w[1]),
        "edges not sorted/unique"
    );
    assert!(edges.iter().all(|e| e[0] < e[1] && e[1] != INF));
    let want: Vec<[u32; 2]> = want.into_iter().collect();
    assert!(
        edges == want,
        "edges() differs from the finite tetrahedra's edges"
    );
    assert_eq!(edges.len() * 2, adj.neighbors.len());
    // Euler characteristic of a triangulated ball: V - E + F - T = 1
    let (v, e, f, tt) = (
        t.num_distinct() as i64,
        edges.len() as i64,
        faces.len() as i64,
        t.num_finite_tets() as i64,
    );
    assert_eq!(v - e + f - tt, 1, "V {v} E {e} F {f} T {tt}");
    // incident_tets: every tetrahedron containing v, once
    let mut inc = Vec::new();
    let mut count = vec![0usize; n];
    for q in t.finite_tets() {
        for &x in &q {
            count[x as usize] += 1;
        }
    }
    for v in 0..n as u32 {
        inc.clear();
        t.incident_tets(v, &mut inc);
        let mut s = inc.clone();
        s.sort_unstable();
        s.dedup();
        assert_eq!(s.len(), inc.len());
        assert!(inc.iter().all(|&x| t.tet(x).contains(&v)));
        assert_eq!(
            inc.iter().filter(|&&x| !t.is_infinite(x)).count(),
            count[v as usize]
        );
    }
}

#[test]
fn adjacency_and_edges() {
    check_graph(&build_valid(&random_points(5000, 21), 1, 0));
    // degenerate, with duplicates
    let mut g: Vec<DVec3> = cubic_grid(9, 1.0)
        .into_iter()
        .flat_map(|q| [q, q])
        .collect();
    shuffle(&mut g, 22);
    let t = build_valid(&g, 2, 0);
    assert_eq!(t.num_distinct(), 729);
    check_graph(&t);
    let mut p = fcc(4);
    shuffle(&mut p, 23);
    check_graph(&build_valid(&p, 1, 0));
    // the doc example
    let v = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let t = build_valid(
        &[
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(0., 1., 0.),
            v(0., 0., 1.),
            v(1., 1., 1.),
        ],
        1,
        0,
    );
    assert_eq!(t.num_finite_tets(), 2);
    check_graph(&t);
}

// ------------------------------------------------------- magnitudes and the lattice limits

/// Inputs at the edges of the admissible range and of the integer lattice fast path (numerators
/// up to 2^23 - 1, differences up to 2^24): valid, volume = box for the grids, invariant.
#[test]
fn extreme_magnitudes_and_lattice_limits() {
    let m = ((1i64 << 23) - 1) as f64;
    let mut r = Rng::new(26);
    let mut cases: Vec<(&str, Vec<DVec3>, bool)> = Vec::new();
    let offset = |g: Vec<DVec3>, o: f64| g.into_iter().map(|q| q + DVec3::splat(o)).collect();
    // integer grid just below 2^23 (lattice path, numerators near the limit)
    cases.push((
        "grid below 2^23",
        offset(cubic_grid(10, 1.0), m - 20.0),
        true,
    ));
    // a grid with the 8 corners at +-(2^23 - 1): differences up to 2^24 - 2
    let mut g = cubic_grid(8, 1.0);
    for k in 0..8 {
        let c = |b: i32| if k & b == 0 { -m } else { m };
        g.push(DVec3::new(c(1), c(2), c(4)));
    }
    cases.push(("grid + corners at +-(2^23 - 1)", g, true));
    // random integers of magnitude below 2^23 (lattice path, generic)
    let ri: Vec<DVec3> = (0..3000)
        .map(|_| {
            DVec3::new(
                (r.f64() * 2.0 * m - m).round(),
                (r.f64() * 2.0 * m - m).round(),
                (r.f64() * 2.0 * m - m).round(),
            )
        })
        .collect();
    cases.push(("random integers below 2^23", ri, false));
    // half-integer grid offset by 2^23: 25 significant bits, no lattice path
    cases.push((
        "half-integer grid at 2^23",
        offset(cubic_grid(10, 0.5), 8_388_608.0),
        true,
    ));
    // huge and tiny magnitudes (admissible range is 2^-120..2^120; the random points are in
    // [1, 2)^3 before scaling, so that no coordinate falls below 2^-120)
    for sc in [1e35, 1e-30, 2f64.powi(100), 2f64.powi(-116)] {
        let rp: Vec<DVec3> = (0..2000).map(|_| (r.point() + DVec3::ONE) * sc).collect();
        cases.push(("random, scaled", rp, false));
        cases.push(("grid, scaled", cubic_grid(9, sc), true));
        cases.push((
            "grid, scaled, offset",
            offset(cubic_grid(9, sc), 3.0 * sc),
            true,
        ));
    }
    for (k, (name, mut p, is_box)) in cases.into_iter().enumerate() {
        shuffle(&mut p, 27 + k as u64);
        let t = build_valid(&p, 1, 0);
        let vol = total_volume(&t);
        assert!(vol > 0.0, "{name}");
        if is_box {
            assert_rel_eq(vol, bbox_volume(&p), 1e-9, name);
        }
        assert_invariant(&p, &t, &[(2, 1), (1, 2)]);
    }
}

// ------------------------------------------------------------------- small exact sanity

/// Every finite tetrahedron is positively oriented by the crate's predicate (independent of
/// `validate`), for one mixed input.
#[test]
fn orientation_independent_check() {
    let mut p = random_points(2000, 24);
    p.extend(cubic_grid(6, 0.2));
    let t = build_valid(&p, 2, 0);
    for q in t.finite_tets() {
        let a = |i: usize| p[q[i] as usize];
        assert_eq!(orient3d(a(0), a(1), a(2), a(3)), Sign::Positive);
    }
}

// ------------------------------------------- duplicates in degenerate input, several rounds

/// Degenerate input with duplicates must give the same triangulation (up to which copy is the
/// vertex) for every seed and thread count.
///
/// Regression test: the perturbation used to follow the index of the copy inserted first, which
/// depends on the BRIO order; seeds 0 and 1 gave different (each valid) triangulations of this
/// input: `cubic_grid(8, 1.0)` (integer points 0..8 cubed), every point twice, shuffled by
/// `shuffle(_, 25)`. The perturbation is now by lexicographic rank of the coordinates, and the
/// lowest index of each group of equal points is its vertex.
#[test]
fn duplicates_degenerate_order_independent() {
    let mut p: Vec<DVec3> = cubic_grid(8, 1.0)
        .into_iter()
        .flat_map(|q| [q, q])
        .collect();
    shuffle(&mut p, 25);
    assert_eq!(p.len(), 1024);
    let mut first: HashMap<[u64; 3], u32> = HashMap::new();
    let canon: Vec<u32> = p
        .iter()
        .enumerate()
        .map(|(i, q)| {
            *first
                .entry([q.x.to_bits(), q.y.to_bits(), q.z.to_bits()])
                .or_insert(i as u32)
        })
        .collect();
    let geometric = |t: &Triangulation| {
        let mut v: Vec<[u32; 4]> = t
            .finite_tets()
            .map(|q| {
                let mut c = q.map(|x| canon[x as usize]);
                c.sort_unstable();
                c
            })
            .collect();
        v.sort_unstable();
        v
    };
    let want = geometric(&build_valid(&p, 1, 0));
    for (threads, seed) in [(1, 1), (1, 2), (2, 0), (2, 3)] {
        let t = build_valid(&p, threads, seed);
        assert_eq!(t.num_distinct(), 512);
        assert!(
            geometric(&t) == want,
            "threads {threads}, seed {seed}: a different triangulation"
        );
    }
}

#[test]
fn stars_adjacency_and_around_edges_agree_with_the_direct_queries() {
    let mut r = delaunay3::sort::Rng::new(99);
    let mut f = || (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let pts: Vec<glam::DVec3> = (0..3000).map(|_| glam::DVec3::new(f(), f(), f())).collect();
    let tri = delaunay3::Triangulation::from_slice(&pts, &Default::default()).unwrap();
    let stars = tri.stars();
    let a1 = tri.adjacency();
    let a2 = tri.adjacency_from_stars(&stars);
    assert_eq!(a1.offsets, a2.offsets);
    assert_eq!(a1.neighbors, a2.neighbors);
    let mut inc = Vec::new();
    for v in 0..pts.len() as u32 {
        inc.clear();
        tri.incident_tets(v, &mut inc);
        inc.sort_unstable();
        assert_eq!(inc.as_slice(), stars.of(v));
        for &t in stars.of(v) {
            for (w, next, k) in tri.around_edges(t, v) {
                assert_eq!(next, tri.next_around_edge(t, v, w));
                let (a, b) = (tri.tet(t), tri.tet(next));
                assert!(a.contains(&k) && b.contains(&k) && k != v && k != w);
            }
        }
    }
}

/// `sort_tets` keeps a valid triangulation and numbers the tetrahedra by their sorted vertex
/// ids, identically whatever the insertion schedule (thread count, BRIO seed) that built them.
#[test]
fn sort_tets_is_canonical_and_valid() {
    // enough points for parallel insertion rounds (4096 a thread); a lattice part as well
    let mut pts = random_points(30_000, 17);
    pts.extend(bcc(6, 0.05).into_iter().map(|p| p + DVec3::splat(0.3)));
    let sorted_keys = |t: &Triangulation| -> Vec<[u32; 4]> {
        (0..t.num_tets() as u32)
            .map(|i| {
                let mut q = t.tet(i);
                q.sort_unstable();
                q
            })
            .collect()
    };
    type Numbering = (Vec<[u32; 4]>, Vec<[u32; 4]>);
    let mut first: Option<Numbering> = None;
    for (threads, seed) in [(1, 0), (3, 0), (2, 9)] {
        let mut t = build_valid(&pts, threads, seed);
        t.sort_tets();
        if let Err(e) = t.validate() {
            panic!("after sort_tets (threads {threads}, seed {seed}): {e}");
        }
        let keys = sorted_keys(&t);
        assert!(
            keys.windows(2).all(|w| w[0] < w[1]),
            "threads {threads}, seed {seed}: tetrahedra not in increasing key order"
        );
        // every vertex's recorded incident tetrahedron was renumbered with it
        let mut inc = Vec::new();
        for v in 0..pts.len() as u32 {
            if t.is_vertex(v) {
                inc.clear();
                t.incident_tets(v, &mut inc);
                assert!(!inc.is_empty() && inc.iter().all(|&x| t.tet(x).contains(&v)));
            }
        }
        // the neighbours (as key pairs) are the same for every schedule
        let nbrs: Vec<[u32; 4]> = (0..t.num_tets() as u32)
            .map(|i| [0, 1, 2, 3].map(|f| t.neighbor(i, f)))
            .map(|mut n| {
                n.sort_unstable();
                n
            })
            .collect();
        match &first {
            None => first = Some((keys, nbrs)),
            Some((k0, n0)) => {
                assert!(
                    *k0 == keys,
                    "threads {threads}, seed {seed}: other numbering"
                );
                assert!(
                    *n0 == nbrs,
                    "threads {threads}, seed {seed}: other neighbours"
                );
            }
        }
    }
}

/// `circumcenter_stable` from the shortest edge: with two corners one ulp apart, the centre
/// still lies on their bisector, equidistant from all four corners to rounding; and
/// `voronoi_cell_with` given the cells' own circumcentres is `voronoi_cell`.
#[test]
fn stable_circumcentre_and_cells_with_given_centres() {
    // random corners with one pair one ulp apart, the pair in the middle of the corner order
    // (as a sorted quadruple may put it). On a similar sample (100,000 such needles from
    // another generator, measured once by hand) the plain formula from the first corner gave
    // non-finite centres and the stable one a spread below 2e-14.
    let mut r = Rng::new(12345);
    let mut f = || r.point() * 2.0 - DVec3::ONE;
    for _ in 0..10_000 {
        let p = f();
        let q = DVec3::new(f64::from_bits(p.x.to_bits() + 1), p.y, p.z);
        let (c, d) = (f(), f());
        let x = delaunay3::circumcenter_stable([c, p, q, d]);
        let r: Vec<f64> = [c, p, q, d].iter().map(|v| v.distance(x)).collect();
        let (lo, hi) = r
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
        assert!(hi - lo <= 1e-12 * lo, "distances {r:?} from {x}");
    }
    // clusters: three corners a few ulps apart, and two separate pairs (one base corner
    // cannot take every short difference exactly; the shortest spanning tree does)
    let mut r = Rng::new(777);
    let mut f = || r.point() * 2.0 - DVec3::ONE;
    let up = |x: f64, k: u64| f64::from_bits(x.to_bits() + k);
    for _ in 0..10_000 {
        let (p, s) = (f(), f());
        let tri = [
            p,
            DVec3::new(up(p.x, 2), p.y, p.z),
            DVec3::new(p.x, up(p.y, 3), p.z),
        ];
        let pairs = [
            p,
            DVec3::new(p.x, p.y, up(p.z, 1)),
            s,
            DVec3::new(up(s.x, 1), s.y, s.z),
        ];
        for q in [
            [tri[1], s, tri[0], tri[2]],
            [pairs[2], pairs[0], pairs[3], pairs[1]],
        ] {
            let x = delaunay3::circumcenter_stable(q);
            let r: Vec<f64> = q.iter().map(|v| v.distance(x)).collect();
            let (lo, hi) = r
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
            assert!(
                x.is_finite() && hi - lo <= 1e-12 * lo,
                "distances {r:?} from {x}"
            );
        }
    }
    // cells with precomputed centres
    let pts = random_points(500, 3);
    let t = build_valid(&pts, 1, 0);
    let centres: Vec<DVec3> = (0..t.num_tets() as u32)
        .map(|i| {
            let v = t.tet(i);
            if v.contains(&INF) {
                DVec3::NAN
            } else {
                let p = v.map(|k| pts[k as usize]);
                delaunay3::circumcenter(p[0], p[1], p[2], p[3])
            }
        })
        .collect();
    for v in 0..pts.len() as u32 {
        assert_eq!(t.voronoi_cell(v), t.voronoi_cell_with(v, &centres));
    }
}

/// `circumcenter_accurate`: on 10^5 random sites the `f64` filter certifies almost every
/// tetrahedron (the exact path is for slivers), and every centre, certified or exact, agrees
/// with the exact one to the filter's accuracy.
#[test]
fn filter_rarely_fails() {
    use delaunay3::construct::{circumcenter_exact, FILTER_REL};
    let pts = random_points(100_000, 11);
    let t = Triangulation::from_slice(&pts, &opts(0, 0)).unwrap();
    let (mut finite, mut exact) = (0usize, 0usize);
    for k in 0..t.num_tets() as u32 {
        let v = t.tet(k);
        if v.contains(&INF) {
            continue;
        }
        finite += 1;
        let p = v.map(|i| pts[i as usize]);
        let e = circumcenter_exact(p).expect("a finite tetrahedron is not flat");
        let size = p.iter().map(|q| q.distance(e)).fold(0.0, f64::max) * 3.0;
        match delaunay3::circumcenter_certified(p) {
            Some(x) => assert!(x.distance(e) <= FILTER_REL * size, "{x} vs exact {e}"),
            None => exact += 1,
        }
        assert!(delaunay3::circumcenter_accurate(p).distance(e) <= FILTER_REL * size);
    }
    println!("exact circumcentres: {exact} of {finite} tetrahedra");
    assert!(
        exact * 100 < finite,
        "{exact} of {finite} took the exact path"
    );
}

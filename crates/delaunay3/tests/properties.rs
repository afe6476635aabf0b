//! Property tests for `delaunay3` on small point sets (5..200 points): general position, points
//! snapped to tiny grids (heavy degeneracy and duplicates), nearly coplanar sets and random
//! subsets of a BCC lattice.
//!
//! For every input the build either fails with exactly the error an independent check predicts
//! (too few distinct points, all collinear, all coplanar), or succeeds, and then:
//! * `validate()` passes;
//! * every boundary facet has every input point on its inner side (global convexity, exact);
//! * every input point lies in a finite tetrahedron (brute force, exact `orient3d`);
//! * the tetrahedra's volume sum equals the volume of the convex hull computed independently
//!   (brute-force hull: every supporting plane through three points, its facet polygon by a 2D
//!   hull, volume by the divergence theorem);
//! * the Euler characteristic of the finite part is 1 (a ball);
//! * the result (up to the representative chosen among duplicates) is the same for threads
//!   1 / 2 / 0 and different seeds, and after a `rebuild`.

use delaunay3::{BuildError, BuildOptions, Triangulation};
use geom_predicates::{orient2d, orient3d, Sign};
use glam::{DVec2, DVec3};
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::collections::{BTreeSet, HashMap, HashSet};

fn opts(threads: usize, seed: u64) -> BuildOptions {
    BuildOptions { threads, seed }
}

/// Coordinates as bits, with -0.0 = +0.0.
fn bits(p: DVec3) -> [u64; 3] {
    p.to_array().map(|x| if x == 0.0 { 0 } else { x.to_bits() })
}

/// The distinct points, and for every input point the index of the first one equal to it.
fn distinct(pts: &[DVec3]) -> (Vec<DVec3>, Vec<u32>) {
    let mut first: HashMap<[u64; 3], u32> = HashMap::new();
    let mut u = Vec::new();
    let canon = pts
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            *first.entry(bits(p)).or_insert_with(|| {
                u.push(p);
                i as u32
            })
        })
        .collect();
    (u, canon)
}

fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    let xy = |p: DVec3| DVec2::new(p.x, p.y);
    let yz = |p: DVec3| DVec2::new(p.y, p.z);
    let zx = |p: DVec3| DVec2::new(p.z, p.x);
    orient2d(xy(a), xy(b), xy(c)).is_zero()
        && orient2d(yz(a), yz(b), yz(c)).is_zero()
        && orient2d(zx(a), zx(b), zx(c)).is_zero()
}

/// The error a build must report, or `None` when it must succeed.
fn expected_error(pts: &[DVec3]) -> Option<BuildError> {
    let (u, _) = distinct(pts);
    if u.len() < 4 {
        return Some(BuildError::TooFewDistinct { distinct: u.len() });
    }
    let (a, b) = (u[0], u[1]);
    let Some(&c) = u.iter().find(|&&c| !collinear(a, b, c)) else {
        return Some(BuildError::AllCollinear);
    };
    if u.iter().all(|&d| orient3d(a, b, c, d).is_zero()) {
        return Some(BuildError::AllCoplanar);
    }
    None
}

fn det(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    a.dot(b.cross(c))
}

/// Volume of the convex hull by brute force, independent of the triangulation: every plane
/// through three distinct points that has all points on one side is a facet plane; its facet is
/// the 2D convex hull of the points on it, counter-clockwise from outside; the volume is the sum
/// of the cones from the centroid (all non-negative, so no cancellation).
fn hull_volume(u: &[DVec3]) -> f64 {
    let m = u.len();
    let o = u.iter().fold(DVec3::ZERO, |s, &p| s + p) / m as f64;
    let mut seen: HashSet<Vec<u32>> = HashSet::new();
    let mut vol = 0.0;
    let mut on = Vec::new();
    for i in 0..m {
        for j in i + 1..m {
            for k in j + 1..m {
                let (a, b, c) = (u[i], u[j], u[k]);
                if collinear(a, b, c) {
                    continue;
                }
                let (mut pos, mut neg) = (false, false);
                on.clear();
                for (l, &d) in u.iter().enumerate() {
                    match orient3d(a, b, c, d) {
                        Sign::Positive => pos = true,
                        Sign::Negative => neg = true,
                        Sign::Zero => on.push(l as u32),
                    }
                    if pos && neg {
                        break;
                    }
                }
                if pos && neg {
                    continue;
                }
                assert!(pos || neg, "all points coplanar");
                if !seen.insert(on.clone()) {
                    continue;
                }
                // outward normal: the side with no points
                let mut n = (b - a).cross(c - a);
                if !neg {
                    n = -n;
                }
                vol += facet_cone_volume(u, &on, n, o);
            }
        }
    }
    vol
}

/// Volume of the cone from `o` over the convex polygon spanned by the coplanar points `on`, whose
/// outward normal is (approximately) `n`.
fn facet_cone_volume(u: &[DVec3], on: &[u32], n: DVec3, o: DVec3) -> f64 {
    // project along the dominant axis; (y, z), (z, x), (x, y) are counter-clockwise seen from
    // the positive axis
    let a = n.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    let proj = |p: DVec3| match axis {
        0 => DVec2::new(p.y, p.z),
        1 => DVec2::new(p.z, p.x),
        _ => DVec2::new(p.x, p.y),
    };
    let mut q: Vec<u32> = on.to_vec();
    q.sort_by(|&i, &j| {
        let (a, b) = (proj(u[i as usize]), proj(u[j as usize]));
        a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y))
    });
    // Andrew's monotone chain, exact, collinear points dropped
    let mut hull: Vec<u32> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let it: Box<dyn Iterator<Item = &u32>> = if pass == 0 {
            Box::new(q.iter())
        } else {
            Box::new(q.iter().rev())
        };
        for &i in it {
            while hull.len() >= start + 2 {
                let (x, y) = (hull[hull.len() - 2], hull[hull.len() - 1]);
                let s = orient2d(
                    proj(u[x as usize]),
                    proj(u[y as usize]),
                    proj(u[i as usize]),
                );
                if s == Sign::Positive {
                    break;
                }
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    assert!(hull.len() >= 3, "degenerate facet");
    if n.to_array()[axis] < 0.0 {
        hull.reverse();
    }
    let p = |i: usize| u[hull[i] as usize] - o;
    (1..hull.len() - 1)
        .map(|i| det(p(0), p(i), p(i + 1)) / 6.0)
        .sum()
}

/// Finite tetrahedra with vertices mapped to the first equal input point, sorted.
fn canonical_tets(t: &Triangulation, canon: &[u32]) -> Vec<[u32; 4]> {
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
}

/// The full check of one input.
fn check(pts: &[DVec3], seed: u64) {
    let want_err = expected_error(pts);
    let configs = [
        (1, seed),
        (2, seed.wrapping_add(1)),
        (0, seed ^ 0x5555),
        (1, !seed),
    ];
    let builds: Vec<Result<Triangulation, BuildError>> = configs
        .iter()
        .map(|&(th, s)| Triangulation::from_slice(pts, &opts(th, s)))
        .collect();
    if let Some(e) = want_err {
        for (r, c) in builds.iter().zip(&configs) {
            assert_eq!(r.as_ref().err(), Some(&e), "config {c:?}");
        }
        return;
    }
    let builds: Vec<Triangulation> = builds
        .into_iter()
        .zip(&configs)
        .map(|(r, c)| r.unwrap_or_else(|e| panic!("config {c:?}: unexpected error {e}")))
        .collect();
    let (u, canon) = distinct(pts);
    let t = &builds[0];
    t.validate().unwrap();
    assert_eq!(t.num_distinct(), u.len());
    for d in t.duplicates() {
        assert_eq!(bits(pts[d.index as usize]), bits(pts[d.of as usize]));
        assert!(t.is_vertex(d.of));
    }
    assert_eq!(t.finite_tets().count(), t.num_finite_tets());

    // global convexity: every input point on the inner side of every boundary facet
    let mut hull_facets = 0;
    for ti in 0..t.num_tets() as u32 {
        if !t.is_infinite(ti) {
            continue;
        }
        hull_facets += 1;
        let v = t.tet(ti);
        let k = v.iter().position(|&x| x == delaunay3::INF).unwrap();
        for &q in pts {
            let mut c = [DVec3::ZERO; 4];
            for i in 0..4 {
                c[i] = if i == k { q } else { pts[v[i] as usize] };
            }
            assert_ne!(
                orient3d(c[0], c[1], c[2], c[3]),
                Sign::Positive,
                "point {q:?} outside hull facet {v:?}"
            );
        }
    }
    // coverage: every input point lies in a closed finite tetrahedron
    let tets: Vec<[u32; 4]> = t.finite_tets().collect();
    for (i, &q) in pts.iter().enumerate() {
        let inside = tets.iter().any(|v| {
            (0..4).all(|f| {
                let mut c = [DVec3::ZERO; 4];
                for j in 0..4 {
                    c[j] = if j == f { q } else { pts[v[j] as usize] };
                }
                orient3d(c[0], c[1], c[2], c[3]) != Sign::Negative
            })
        });
        assert!(inside, "point {i} {q:?} is in no tetrahedron");
    }
    // volume: the tetrahedra vs the brute-force hull
    let vol: f64 = tets
        .iter()
        .map(|v| {
            let a = pts[v[0] as usize];
            let d = |i: usize| pts[v[i] as usize] - a;
            let x = det(d(1), d(2), d(3)) / 6.0;
            assert!(x > 0.0, "tetrahedron {v:?} of volume {x}");
            x
        })
        .sum();
    let hv = hull_volume(&u);
    assert!(
        (vol - hv).abs() <= 1e-9 * hv,
        "tetrahedra volume {vol} vs hull volume {hv}"
    );
    // Euler characteristic of the ball, and the hull surface (a sphere: F = 2V - 4)
    let mut edges = BTreeSet::new();
    let mut faces = BTreeSet::new();
    for q in &tets {
        for i in 0..4 {
            for j in i + 1..4 {
                edges.insert([q[i].min(q[j]), q[i].max(q[j])]);
            }
            let mut f = [q[(i + 1) % 4], q[(i + 2) % 4], q[(i + 3) % 4]];
            f.sort_unstable();
            faces.insert(f);
        }
    }
    assert_eq!(
        u.len() as i64 - edges.len() as i64 + faces.len() as i64 - tets.len() as i64,
        1
    );
    assert!(t.edges().iter().copied().eq(edges.iter().copied()));
    let hull_verts = (0..pts.len() as u32)
        .filter(|&v| t.is_vertex(v) && t.is_hull_vertex(v))
        .count();
    assert_eq!(hull_facets, 2 * hull_verts - 4);
    // the same triangulation for every configuration
    let want = canonical_tets(t, &canon);
    for (b, c) in builds.iter().zip(&configs).skip(1) {
        b.validate().unwrap();
        assert_eq!(b.num_distinct(), u.len());
        assert!(canonical_tets(b, &canon) == want, "config {c:?} differs");
    }
    // rebuild on the same points, and after a detour through other points
    let mut r = builds.into_iter().nth(1).unwrap();
    r.rebuild(pts).unwrap();
    r.validate().unwrap();
    assert!(canonical_tets(&r, &canon) == want, "rebuild differs");
    let other: Vec<DVec3> = pts.iter().map(|&p| p * 2.0 + DVec3::X).collect();
    if r.rebuild(&other).is_ok() {
        r.validate().unwrap();
    }
    r.rebuild(pts).unwrap();
    r.validate().unwrap();
    assert!(
        canonical_tets(&r, &canon) == want,
        "rebuild after detour differs"
    );
}

/// `cases` per property, unless `PROPTEST_CASES` asks for more (a longer hunt).
fn config(cases: u32) -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(cases);
    Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    }
}

fn shuffled(mut v: Vec<DVec3>, seed: u64) -> Vec<DVec3> {
    let mut s = seed | 1;
    for i in (1..v.len()).rev() {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        v.swap(i, (s % (i as u64 + 1)) as usize);
    }
    v
}

/// BCC lattice on [0, 4]^3: doubled coordinates all even or all odd (125 + 64 points).
fn bcc_points() -> Vec<DVec3> {
    let mut v = Vec::new();
    for a in 0..=8 {
        for b in 0..=8 {
            for c in 0..=8 {
                if (a % 2 == b % 2) && (b % 2 == c % 2) {
                    v.push(DVec3::new(a as f64, b as f64, c as f64) * 0.5);
                }
            }
        }
    }
    v
}

fn point(r: std::ops::Range<f64>) -> impl Strategy<Value = DVec3> {
    (r.clone(), r.clone(), r).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn snapped(k: i32, den: f64) -> impl Strategy<Value = DVec3> {
    (-k..=k, -k..=k, -k..=k)
        .prop_map(move |(x, y, z)| DVec3::new(x as f64 / den, y as f64 / den, z as f64 / den))
}

proptest! {
    #![proptest_config(config(40))]

    /// General position.
    #[test]
    fn random_points(pts in prop::collection::vec(point(-1.0..1.0), 5..200), seed in any::<u64>()) {
        check(&pts, seed);
    }

    /// Coordinates k/4, k in -4..=4: 729 possible points, so many duplicates, co-spherical and
    /// coplanar subsets.
    #[test]
    fn grid_snapped(pts in prop::collection::vec(snapped(4, 4.0), 5..200), seed in any::<u64>()) {
        check(&pts, seed);
    }

    /// z = 1e-12 * noise: nearly coplanar slivers (continuous noise), or exactly three planes
    /// (noise in {-1, 0, 1}). At most 120 points: almost every `orient3d` of the cubic
    /// brute-force hull needs exact arithmetic here.
    #[test]
    fn nearly_coplanar(
        xy in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1i32..=1), 5..120),
        discrete in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let pts: Vec<DVec3> = xy
            .iter()
            .map(|&(x, y, n, k)| DVec3::new(x, y, 1e-12 * if discrete { k as f64 } else { n }))
            .collect();
        check(&pts, seed);
    }

    /// Random subsets of a BCC lattice, shuffled (plus a few repeated points).
    #[test]
    fn bcc_subsets(
        sub in prop::sample::subsequence(bcc_points(), 5..189),
        dups in prop::collection::vec(any::<prop::sample::Index>(), 0..10),
        seed in any::<u64>(),
    ) {
        let mut pts = sub.clone();
        for d in &dups {
            pts.push(*d.get(&sub));
        }
        check(&shuffled(pts, seed), seed);
    }
}

proptest! {
    #![proptest_config(config(256))]

    /// Very small sets on the 3x3x3 grid: mostly errors (too few, collinear, coplanar) and
    /// tiny degenerate triangulations.
    #[test]
    fn tiny_grid(pts in prop::collection::vec(snapped(1, 1.0), 0..12), seed in any::<u64>()) {
        check(&pts, seed);
    }
}

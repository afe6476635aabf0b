//! Initialisations of thesis 2.4.2 / 4.1 / 4.2.3: exact counts where reachable, honest counts
//! where not, every site inside, the low discrepancy of the Hammersley set, the lattice's
//! nearest-neighbour structure, determinism and typed errors.

use cvt_opt::{initial_sites, CellMoments, CvtError, Domain, Init, InitResult, Tessellated};
use glam::DVec3;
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
    Tessellated::new(MeshDomain::new(TriMesh::cube(DVec3::ZERO, DVec3::ONE), 1))
}

fn ball() -> Tessellated<MeshDomain> {
    Tessellated::new(MeshDomain::new(TriMesh::icosphere(3, 1.0), 1))
}

/// The invariants of every result: the count it claims, all sites inside, "closest" in the
/// detail exactly when the count differs from the request.
fn check_result(d: &dyn Domain, r: &InitResult, n: usize, what: &str) {
    let m = d.dim().m() as usize;
    assert_eq!(r.n_requested, n, "{what}");
    assert_eq!(r.sites.len(), r.n_obtained * m, "{what}: {}", r.detail);
    assert!(r.tried >= 1, "{what}");
    for (i, p) in r.sites.chunks_exact(m).enumerate() {
        assert!(d.contains(p), "{what}: site {i} {p:?} outside");
    }
    assert_eq!(
        r.n_obtained != n,
        r.detail.contains("closest"),
        "{what}: {}",
        r.detail
    );
}

#[test]
fn counts_are_exact_when_reachable() {
    let (sq, st, cu, ba) = (square(), star(), cube(), ball());
    // (domain, n, init): the thesis's square of 1033 lattice sites (4.2.3), a BCC lattice of
    // 2 * 8^3 sites in the cube
    let cases: [(&str, &dyn Domain, usize, Init); 12] = [
        ("square", &sq, 1000, Init::Hammersley),
        ("star", &st, 1000, Init::Hammersley),
        ("cube", &cu, 1000, Init::Hammersley),
        ("ball", &ba, 1000, Init::Hammersley),
        ("square", &sq, 1033, Init::Lattice),
        ("star", &st, 1000, Init::Lattice),
        ("cube", &cu, 1024, Init::Lattice),
        ("ball", &ba, 1000, Init::Lattice),
        ("square", &sq, 1000, Init::Random),
        ("star", &st, 1000, Init::Random),
        ("cube", &cu, 1000, Init::Random),
        ("ball", &ba, 1000, Init::Random),
    ];
    for (name, d, n, init) in cases {
        for seed in [0, 1, 2] {
            let r = initial_sites(d, n, init, seed).unwrap();
            let what = format!("{name} {n} {init:?} seed {seed}");
            check_result(d, &r, n, &what);
            assert_eq!(r.n_obtained, n, "{what}: {}", r.detail);
            assert_eq!(r.spacing.is_some(), init == Init::Lattice, "{what}");
            assert_eq!(r.box_points.is_some(), init == Init::Hammersley, "{what}");
            if let Some(big_n) = r.box_points {
                // the box holds at least the sites, and about box / shape volume times more
                let (lo, hi) = d.bbox();
                let size = hi - lo;
                let ratio = if d.dim().m() == 2 {
                    size.x * size.y
                } else {
                    size.x * size.y * size.z
                } / d.volume();
                assert!(big_n >= n, "{what}");
                assert!(
                    (big_n as f64 / (n as f64 * ratio) - 1.0).abs() < 0.05,
                    "{what}: N = {big_n}"
                );
            }
        }
    }
}

/// The BCC lattice in a unit cube is two interpenetrating cubic lattices of edge `a`, each
/// with `q` or `q + 1` points per axis (`q = floor(1 / a)`): its possible counts are
/// `a1 a2 a3 + b1 b2 b3`, `a_i, b_i` in `{q, q + 1}`. 1000 is not one of them; the closest is
/// what the search must return.
#[test]
fn unreachable_counts_return_the_closest() {
    let d = cube();
    let n = 1000usize;
    let mut possible = Vec::new();
    for q in 1usize..20 {
        for bits in 0u32..64 {
            let c: Vec<usize> = (0..6).map(|k| q + ((bits >> k) & 1) as usize).collect();
            possible.push(c[0] * c[1] * c[2] + c[3] * c[4] * c[5]);
        }
    }
    assert!(!possible.contains(&n));
    let closest = *possible.iter().min_by_key(|&&c| c.abs_diff(n)).unwrap();
    for seed in [0, 1, 2] {
        let r = initial_sites(&d, n, Init::Lattice, seed).unwrap();
        check_result(&d, &r, n, &format!("cube lattice seed {seed}"));
        assert_eq!(r.n_obtained, closest, "{}", r.detail);
        assert!(r.detail.contains("closest"));
    }
    // the hexagonal lattice in the square: rows and half-shifted rows cross the sides together,
    // so not every count is reachable either; whatever comes back is reported as it is
    let d = square();
    for seed in [0, 1, 2] {
        let r = initial_sites(&d, n, Init::Lattice, seed).unwrap();
        check_result(&d, &r, n, &format!("square lattice seed {seed}"));
        assert!(r.n_obtained.abs_diff(n) <= n / 100, "{}", r.detail);
    }
}

/// Star discrepancy of `pts` (unit coordinates of the shape's bounding box, `m` each) against
/// `vol(q)`, the normalised volume of the shape in the anchored box `[0, q)`, over the grid
/// `q in {1/g, ..., 1}^m`.
fn star_discrepancy(pts: &[f64], m: usize, g: usize, vol: impl Fn(&[usize]) -> f64) -> f64 {
    let n = pts.len() / m;
    let mut worst = 0.0f64;
    let total = g.pow(m as u32);
    for idx in 0..total {
        let k: Vec<usize> = (0..m).map(|a| (idx / g.pow(a as u32)) % g + 1).collect();
        let inside = pts
            .chunks_exact(m)
            .filter(|p| (0..m).all(|a| p[a] < k[a] as f64 / g as f64))
            .count();
        worst = worst.max((inside as f64 / n as f64 - vol(&k)).abs());
    }
    worst
}

fn unit_coords(d: &dyn Domain, sites: &[f64]) -> Vec<f64> {
    let m = d.dim().m() as usize;
    let (lo, hi) = d.bbox();
    sites
        .chunks_exact(m)
        .flat_map(|p| (0..m).map(move |a| (p[a] - lo[a]) / (hi[a] - lo[a])))
        .collect()
}

#[test]
fn hammersley_discrepancy_is_below_random() {
    let n = 1000;
    // the square and the cube are their own boxes: vol of [0, q) is the product
    let sq = square();
    let cu = cube();
    for (d, g) in [(&sq as &dyn Domain, 50usize), (&cu, 12)] {
        let m = d.dim().m() as usize;
        let vol = |k: &[usize]| k.iter().map(|&v| v as f64 / g as f64).product::<f64>();
        let disc = |init, seed| {
            let r = initial_sites(d, n, init, seed).unwrap();
            assert_eq!(r.n_obtained, n);
            star_discrepancy(&unit_coords(d, &r.sites), m, g, vol)
        };
        let ham: Vec<f64> = (0..3).map(|s| disc(Init::Hammersley, s)).collect();
        let rnd: Vec<f64> = (0..3).map(|s| disc(Init::Random, s)).collect();
        let worst_ham = ham.iter().cloned().fold(0.0, f64::max);
        let best_rnd = rnd.iter().cloned().fold(f64::INFINITY, f64::min);
        eprintln!("{:?}: D* Hammersley {ham:?}, random {rnd:?}", d.dim());
        assert!(worst_ham < 0.5 * best_rnd, "{ham:?} vs {rnd:?}");
    }
    // the star: the shape's share of each anchored box from a 1000 x 1000 cell-centre grid
    let st = star();
    let (lo, hi) = st.bbox();
    const R: usize = 1000;
    let g = 40usize;
    // prefix[i][j]: grid points inside with column < i and row < j
    let mut prefix = vec![vec![0u32; R + 1]; R + 1];
    for i in 0..R {
        for j in 0..R {
            let x = lo.x + (hi.x - lo.x) * (i as f64 + 0.5) / R as f64;
            let y = lo.y + (hi.y - lo.y) * (j as f64 + 0.5) / R as f64;
            let inside = st.contains(&[x, y]) as u32;
            prefix[i + 1][j + 1] = prefix[i][j + 1] + prefix[i + 1][j] - prefix[i][j] + inside;
        }
    }
    let total = prefix[R][R] as f64;
    let vol = |k: &[usize]| prefix[k[0] * R / g][k[1] * R / g] as f64 / total;
    let disc = |init, seed| {
        let r = initial_sites(&st, n, init, seed).unwrap();
        assert_eq!(r.n_obtained, n);
        star_discrepancy(&unit_coords(&st, &r.sites), 2, g, vol)
    };
    let ham: Vec<f64> = (0..3).map(|s| disc(Init::Hammersley, s)).collect();
    let rnd: Vec<f64> = (0..3).map(|s| disc(Init::Random, s)).collect();
    eprintln!("star: D* Hammersley {ham:?}, random {rnd:?}");
    let worst_ham = ham.iter().cloned().fold(0.0, f64::max);
    let best_rnd = rnd.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(worst_ham < 0.5 * best_rnd, "{ham:?} vs {rnd:?}");
}

/// Distances from site `i` to all others.
fn distances(sites: &[f64], m: usize, i: usize) -> Vec<f64> {
    let p = &sites[m * i..m * i + m];
    sites
        .chunks_exact(m)
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(_, q)| (0..m).map(|a| (p[a] - q[a]).powi(2)).sum::<f64>().sqrt())
        .collect()
}

#[test]
fn hexagonal_lattice_has_six_neighbours_at_the_spacing() {
    let (sq, st) = (square(), star());
    for (d, n) in [(&sq as &dyn Domain, 1033usize), (&st, 1000)] {
        let r = initial_sites(d, n, Init::Lattice, 7).unwrap();
        let s = r.spacing.unwrap();
        let mut interior = 0;
        for i in 0..r.n_obtained {
            let dist = distances(&r.sites, 2, i);
            let nearest = dist.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(nearest >= s * (1.0 - 1e-9), "site {i}: {nearest} < {s}");
            // interior: the six lattice neighbours' positions are inside the shape
            let p = &r.sites[2 * i..2 * i + 2];
            let all_in = (0..6).all(|k| {
                let a = std::f64::consts::FRAC_PI_3 * k as f64;
                d.contains(&[p[0] + s * a.cos(), p[1] + s * a.sin()])
            });
            if all_in {
                interior += 1;
                let at_s = dist.iter().filter(|&&x| x <= s * (1.0 + 1e-9)).count();
                assert_eq!(at_s, 6, "site {i}");
                // the next shell is at sqrt(3) s
                let next = dist
                    .iter()
                    .cloned()
                    .filter(|&x| x > s * (1.0 + 1e-9))
                    .fold(f64::INFINITY, f64::min);
                assert!((next / s - 3f64.sqrt()).abs() < 1e-9, "site {i}: {next}");
            }
        }
        assert!(interior > n / 2, "{interior} interior sites of {n}");
    }
}

#[test]
fn bcc_lattice_has_eight_then_six_neighbours() {
    let d = ball();
    let r = initial_sites(&d, 1000, Init::Lattice, 3).unwrap();
    let s = r.spacing.unwrap();
    let second = 2.0 * s / 3f64.sqrt();
    // the 14 neighbours of the BCC lattice: 8 at s along the cube diagonals, 6 at 2 s / sqrt 3
    let mut nbrs = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                nbrs.push(DVec3::new(sx, sy, sz) * (s / 3f64.sqrt()));
            }
        }
    }
    for a in 0..3 {
        for sg in [-1.0, 1.0] {
            let mut v = DVec3::ZERO;
            v[a] = sg * second;
            nbrs.push(v);
        }
    }
    let mut interior = 0;
    for i in 0..r.n_obtained {
        let dist = distances(&r.sites, 3, i);
        let nearest = dist.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(nearest >= s * (1.0 - 1e-9), "site {i}: {nearest} < {s}");
        let p = DVec3::from_slice(&r.sites[3 * i..3 * i + 3]);
        if nbrs.iter().all(|&v| d.contains(&(p + v).to_array())) {
            interior += 1;
            let first = dist.iter().filter(|&&x| x <= s * (1.0 + 1e-9)).count();
            let upto2 = dist.iter().filter(|&&x| x <= second * (1.0 + 1e-9)).count();
            assert_eq!((first, upto2), (8, 14), "site {i}");
        }
    }
    assert!(interior > 200, "{interior} interior sites");
}

#[test]
fn initialisations_are_deterministic() {
    let (st, ba) = (star(), ball());
    for (d, n) in [(&st as &dyn Domain, 500usize), (&ba, 400)] {
        for init in [Init::Random, Init::Hammersley, Init::Lattice] {
            let a = initial_sites(d, n, init, 11).unwrap();
            let b = initial_sites(d, n, init, 11).unwrap();
            assert_eq!(a, b, "{init:?}");
            let c = initial_sites(d, n, init, 12).unwrap();
            assert_ne!(a.sites, c.sites, "{init:?}: another seed, another set");
        }
    }
}

/// A domain that is not one: no volume, or a box with a NaN.
struct Broken {
    volume: f64,
    lo: DVec3,
}

impl Domain for Broken {
    fn dim(&self) -> regularity::Dim {
        regularity::Dim::Two
    }
    fn volume(&self) -> f64 {
        self.volume
    }
    fn cells(&self, sites: &[f64]) -> Result<Vec<CellMoments>, CvtError> {
        Err(CvtError::BadSites {
            message: format!("{} coordinates", sites.len()),
        })
    }
    fn sample(&self, _n: usize, _seed: u64) -> Vec<f64> {
        Vec::new()
    }
    fn contains(&self, _p: &[f64]) -> bool {
        false
    }
    fn bbox(&self) -> (DVec3, DVec3) {
        (self.lo, DVec3::ONE)
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let d = square();
    for init in [Init::Random, Init::Hammersley, Init::Lattice] {
        assert!(matches!(
            initial_sites(&d, 0, init, 0),
            Err(CvtError::BadParameter { name: "n", .. })
        ));
        for b in [
            Broken {
                volume: 0.0,
                lo: DVec3::ZERO,
            },
            Broken {
                volume: f64::NAN,
                lo: DVec3::ZERO,
            },
            Broken {
                volume: 1.0,
                lo: DVec3::new(f64::NAN, 0.0, 0.0),
            },
            Broken {
                volume: 1.0,
                lo: DVec3::new(2.0, 0.0, 0.0),
            },
        ] {
            assert!(matches!(
                initial_sites(&b, 10, init, 0),
                Err(CvtError::BadParameter { name: "domain", .. })
            ));
        }
    }
    // a shape with nothing inside: no error, and the zero count is reported, not hidden
    let empty = Broken {
        volume: 1.0,
        lo: DVec3::ZERO,
    };
    for init in [Init::Random, Init::Hammersley, Init::Lattice] {
        let r = initial_sites(&empty, 10, init, 0).unwrap();
        assert_eq!(r.n_obtained, 0, "{init:?}");
        assert!(r.sites.is_empty());
        assert!(r.detail.contains("closest"), "{init:?}: {}", r.detail);
    }
}
